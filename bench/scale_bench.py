#!/usr/bin/env python3
"""Benchmark direct light on dense meshes (issue 12): a real 100k-triangle scan against
Mitsuba 3 at equal error, and how the bundle integrator's cost grows when the same surfaces
are cut into more triangles. Writes the section between the "scale" markers of
docs/performance.md.

usage: DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 \\
       bench/.venv/bin/python bench/scale_bench.py [--runs 3] [--max-subdivide 6] [--limit 600]

Needs numpy and mitsuba (bench/setup_venv.sh) and libLLVM 19 (`apt-get install -y libllvm19`)
for Mitsuba's fast CPU variant. Everything runs in this one invocation, one thing after another.

* nefertiti (scenes/nefertiti, 99,938 triangles, smooth vertex normals computed as Mitsuba
  does): the converged reference is Mitsuba 3 `llvm_ad_rgb` with the `stratified` sampler at
  --ref-spp; the bundle integrator at its default quality, 256² (median of --runs) and --big²
  (one run; --big sets the size); Mitsuba at 16…1024 spp (medians of --runs) gives its RMSE curve, from which the
  time to reach the bundle image's RMSE is read (interpolated in 1/√spp between measured
  points, extrapolated beyond them and marked so); the same at `--quality low`. A second
  truth, the exact one, is bundletrace's own reference path tracer (the oracle, unbiased:
  --oracle-spp, two seeds, their difference giving its noise, which is taken out of every
  RMSE against it): the bundle images' error and Mitsuba's curve against it, whose floor is
  the converged Mitsuba image's own error (Mitsuba offsets its shadow rays from the surface,
  which lets light through where a scan's surface folds at grazing angles; measured with
  Mitsuba's own ray tests by bench/mitsuba_offset.py).
* pillars subdivided 4^k (bench/make_pillars.py: every triangle split into 4^k, the same
  surfaces), 256², low and default quality: time after the scene's preparation, the
  preparation (flattening, merging flat regions, connectivity, BSP build) and the BSP build
  alone, the triangles left after merging, peak memory (the process's maximum resident set),
  shading points, cutting edges tested per point, and the image's RMSE against k = 0. A level
  whose predicted time exceeds --limit seconds is not run (said so in the table).
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchlib import machine, mitsuba_render, read_pfm, replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "bundletrace")
sys.path.insert(0, os.path.join(ROOT, "bench"))
import make_pillars  # noqa: E402


def render(scene, out, args):
    """(seconds of load + render, stats, peak resident KB) of one bundletrace run."""
    stats = out + ".json"
    cmd = ["/usr/bin/time", "-f", "%M", EXE, "render", scene, "-q", "-o", out, "--stats", stats] + args
    p = subprocess.run(cmd, check=True, capture_output=True, text=True)
    peak = int(p.stderr.strip().splitlines()[-1])
    with open(stats) as f:
        s = json.load(f)
    return s["time_s"]["render"] + s["time_s"].get("load", 0.0), s, peak


def stratified_xml(scene, size, tmp):
    """A copy of a Mitsuba scene at size², with the stratified sampler and absolute paths."""
    text = open(scene).read()
    text = re.sub(r'(<integer name="width" value=")\d+', rf"\g<1>{size}", text)
    text = re.sub(r'(<integer name="height" value=")\d+', rf"\g<1>{size}", text)
    text = re.sub(r'<sampler type="\w+">', '<sampler type="stratified">', text)
    text = text.replace('value="meshes/', f'value="{os.path.join(os.path.dirname(scene), "meshes")}/')
    out = os.path.join(tmp, f"{os.path.basename(os.path.dirname(scene))}_{size}.xml")
    with open(out, "w") as f:
        f.write(text)
    return out


def mitsuba(xml, spp):
    """Mitsuba 3's render time (loading and kernel compilation excluded) and image:
    benchlib.mitsuba_render (llvm_ad_rgb, stratified)."""
    return mitsuba_render(xml, spp, seed=spp)


def rmse(a, b):
    return float(np.sqrt(((a - b) ** 2).mean()))


def time_to(curve, target):
    """(spp, seconds, measured?) for Mitsuba to reach RMSE `target`: its RMSE falls as
    1/√spp, so between two measured points spp is interpolated in log-log; past the last,
    extrapolated."""
    for (s0, t0, e0), (s1, t1, e1) in zip(curve, curve[1:]):
        if e1 <= target <= e0:
            f = np.log(e0 / target) / np.log(e0 / e1) if e0 > e1 else 1.0
            spp = s0 * (s1 / s0) ** f
            return spp, t0 * (t1 / t0) ** f, True
    s, t, e = curve[0] if target > curve[0][2] else curve[-1]
    need = s * (e / target) ** 2
    return need, t * need / s, False


def time_to_exact(curve, target):
    """(spp, seconds) for Mitsuba to reach RMSE `target` against the exact image, or None if it
    never does, with the fitted floor: against an unbiased truth its squared error is
    b² + c/spp (b its converged image's own error), fitted by least squares (relative) over the
    curve's points of 256 spp and more (below, the stratified sampler converges faster);
    time grows with spp from the curve's largest point below the reference."""
    fit = [p for p in curve if p[0] >= 256]
    x = np.array([1.0 / s for s, _, _ in fit])
    y = np.array([e * e for _, _, e in fit])
    c, b2 = np.polyfit(x, y, 1, w=1.0 / y)
    b2 = max(b2, 0.0)
    floor = b2 ** 0.5
    if target * target <= b2:
        return None, floor
    spp = c / (target * target - b2)
    s, t, _ = curve[-2]
    return (spp, t * spp / s), floor


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--ref-spp", type=int, default=16384)
    ap.add_argument("--max-subdivide", type=int, default=6)
    ap.add_argument("--limit", type=float, default=600.0, help="seconds one scaling render may take")
    ap.add_argument("--oracle-spp", type=int, default=1024, help="per seed (two seeds) of the path tracer's image")
    ap.add_argument("--big", type=int, default=1024, help="the larger image size (0: not run)")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(ROOT, "scenes", "nefertiti", "scene.xml")
        xml = stratified_xml(scene, 256, tmp)
        t_ref, ref = mitsuba(xml, a.ref_spp)
        print("reference", t_ref, file=sys.stderr)
        path = os.path.join(tmp, "n.pfm")
        runs = [render(scene, path, ["--width", "256", "--height", "256"]) for _ in range(a.runs)]
        t_b = statistics.median(r[0] for r in runs)
        img = read_pfm(path)
        e_b = rmse(img, ref)
        out["nefertiti"] = {
            "time": t_b,
            "rmse": e_b,
            "stats": runs[-1][1],
            "peak": runs[-1][2],
            "mean": float(img.mean()),
            "ref_mean": float(ref.mean()),
            "ref_spp": a.ref_spp,
            "ref_time": t_ref,
        }
        print("bundle 256", t_b, e_b, file=sys.stderr)
        seeds = []
        for seed in (0, 1):
            p = os.path.join(tmp, f"oracle{seed}.pfm")
            subprocess.run([EXE, "render", scene, "-q", "-o", p, "--integrator", "reference", "--width", "256",
                            "--height", "256", "--spp", str(a.oracle_spp), "--seed", str(seed)], check=True)
            seeds.append(read_pfm(p))
        oracle = (seeds[0] + seeds[1]) / 2
        noise2 = float(((seeds[0] - seeds[1]) ** 2).mean()) / 4

        def vs_oracle(im):
            return float(np.sqrt(max(((im - oracle) ** 2).mean() - noise2, 0.0)))
        path_low = os.path.join(tmp, "nlow.pfm")
        runs_low = [render(scene, path_low, ["--width", "256", "--height", "256", "--quality", "low"])
                    for _ in range(a.runs)]
        img_low = read_pfm(path_low)
        out["nefertiti"]["low"] = {"time": statistics.median(r[0] for r in runs_low), "rmse": rmse(img_low, ref),
                                   "oracle": vs_oracle(img_low)}
        out["nefertiti"]["oracle"] = {"spp": 2 * a.oracle_spp, "noise": noise2 ** 0.5, "bundle": vs_oracle(img),
                                      "mitsuba": vs_oracle(ref), "mean": float(oracle.mean())}
        print("oracle", out["nefertiti"]["oracle"], out["nefertiti"]["low"], file=sys.stderr)
        import mitsuba_offset
        own, near = mitsuba_offset.direct_light_pair(xml, eps=1e-5, spp=128)
        out["nefertiti"]["offset"] = {
            "effect": rmse(own, near), "own_mean": float(own.mean()), "near_mean": float(near.mean()),
            "ref_less_effect": vs_oracle(ref - (own - near)), "probe": mitsuba_offset.probe(xml, 132, 30)}
        print("offset", out["nefertiti"]["offset"], file=sys.stderr)
        curve, curve_exact = [], []
        for spp in [16, 64, 256, 1024]:
            ts, last = [], None
            for _ in range(a.runs):
                dt, last = mitsuba(xml, spp)
                ts.append(dt)
            curve.append((spp, statistics.median(ts), rmse(last, ref)))
            curve_exact.append((spp, statistics.median(ts), vs_oracle(last)))
            print("mitsuba", curve[-1], curve_exact[-1], file=sys.stderr)
        curve_exact.append((a.ref_spp, t_ref, vs_oracle(ref)))
        out["nefertiti"]["mitsuba"] = curve
        out["nefertiti"]["mitsuba_exact"] = curve_exact
        if a.big:
            path = os.path.join(tmp, "nbig.pfm")
            t, s, peak = render(scene, path, ["--width", str(a.big), "--height", str(a.big)])
            out["nefertiti"]["big"] = (a.big, t, s, peak)
            print("bundle big", a.big, t, file=sys.stderr)
        scaling = {}
        for q in ["low", "default"]:
            rows, base = [], None
            for k in range(a.max_subdivide + 1):
                d = os.path.join(tmp, f"pillars_{k}")
                toml, count = make_pillars.write_toml(d, 5, k)
                if len(rows) >= 2 and rows[-1]["time"] is not None:
                    growth = rows[-1]["time"] / max(rows[-2]["time"], 1e-9)
                    if rows[-1]["time"] * growth > a.limit:
                        rows.append({"k": k, "triangles": count, "time": None,
                                     "note": f"not run: k = {k - 1} took {rows[-1]['time']:.0f} s, growing "
                                             f"{growth:.1f}× per level, so about {rows[-1]['time'] * growth:.0f} s "
                                             f"(over the {a.limit:.0f} s limit)"})
                        break
                p = os.path.join(d, "b.pfm")
                n = 1 if k >= 4 else a.runs
                rs = [render(toml, p, ["--quality", q, "--width", "256", "--height", "256"]) for _ in range(n)]
                t = statistics.median(r[0] for r in rs)
                s = rs[-1][1]
                im = read_pfm(p)
                if base is None:
                    base = im
                rows.append({"k": k, "triangles": count, "time": t, "stats": s, "peak": rs[-1][2],
                             "rmse": rmse(im, base), "runs": n})
                print("pillars", q, k, count, t, file=sys.stderr)
            scaling[q] = rows
        out["scaling"] = scaling
    write_section(out, a)


def write_section(out, a):
    n = out["nefertiti"]
    s = n["stats"]
    lb, ts = s["light_bundles"], s["time_s"]
    spp, t_m, measured = time_to(n["mitsuba"], n["rmse"])
    reach = f"{spp:,.0f} spp, {t_m:.2f} s" if measured else f"≈{spp:,.0f} spp, ≈{t_m:.1f} s (extrapolated)"
    L = [
        "<!-- scale: written by bench/scale_bench.py; do not edit by hand -->",
        "## Dense meshes: direct light at 10⁵–10⁶ triangles (issue 12)",
        "",
        f"On {machine()}, all runs in one invocation. Mitsuba 3 runs its fast CPU variant, `llvm_ad_rgb`, "
        "with the `stratified` sampler; its time excludes scene loading, ours includes loading and the BSP build.",
        "",
        f"**nefertiti** ({s['triangles']:,} triangles, a real scan; smooth vertex normals as Mitsuba computes them), "
        f"256², default quality, median of {a.runs} runs. Reference: Mitsuba at {n['ref_spp']} spp "
        f"({n['ref_time']:.1f} s). RMSE over every pixel.",
        "",
        "| renderer | time | RMSE | mean |",
        "|---|---|---|---|",
        f"| bundletrace, default | {n['time']:.1f} s | {n['rmse']:.2e} | {n['mean']:.5f} (reference {n['ref_mean']:.5f}, "
        f"{(n['mean'] - n['ref_mean']) / n['ref_mean']:+.2%}) |",
    ]
    for sp, t, e in n["mitsuba"]:
        L.append(f"| Mitsuba 3, {sp} spp | {t:.2f} s | {e:.2e} | |")
    L += [
        "",
        f"Mitsuba reaches the bundle image's RMSE at {reach}: bundletrace takes "
        f"**{n['time'] / t_m:.1f}×** Mitsuba's time at equal error. Peak memory {n['peak'] / 1024:.0f} MiB.",
    ]
    if "oracle" in n:
        o, lo = n["oracle"], n["low"]
        spp_l, t_ml, measured_l = time_to(n["mitsuba"], lo["rmse"])
        L += [
            "",
            f"At `--quality low` bundletrace takes {lo['time']:.1f} s (RMSE {lo['rmse']:.2e}); Mitsuba reaches that "
            f"at {spp_l:,.0f} spp, {t_ml:.2f} s{'' if measured_l else ' (extrapolated)'}: **{lo['time'] / t_ml:.1f}×** "
            "Mitsuba's time.",
            "",
            f"**Against the exact image.** Mitsuba's converged image is not the exact one: bundletrace's reference path "
            f"tracer ({o['spp']:,} spp in two seeds; its noise, {o['noise']:.1e} RMSE, taken out of every figure "
            f"below) differs from it by {o['mitsuba']:.2e} RMSE (means {n['ref_mean']:.5f} and {o['mean']:.5f}), "
            "almost all of it Mitsuba brighter where the scan shadows itself at grazing angles: its shadow rays start "
            "off the surface and pass over the fold that hides the light (measured with Mitsuba's own ray tests: "
            "\"Mitsuba's shadow-ray offset\" below). Against the path tracer:",
            "",
            "| renderer | time | RMSE against the path tracer |",
            "|---|---|---|",
            f"| bundletrace, default | {n['time']:.1f} s | {o['bundle']:.2e} |",
            f"| bundletrace, low | {lo['time']:.1f} s | {lo['oracle']:.2e} |",
        ]
        for sp, t, e in n["mitsuba_exact"]:
            L.append(f"| Mitsuba 3, {sp} spp | {t:.2f} s | {e:.2e} |")
        floor = time_to_exact(n["mitsuba_exact"], 1.0)[1]
        said = []
        for name, t_b, e in [("default", n["time"], o["bundle"]), ("low", lo["time"], lo["oracle"])]:
            r, _ = time_to_exact(n["mitsuba_exact"], e)
            if r is None:
                said.append(f"at {name} quality ({e:.2e}) Mitsuba does not reach the bundle image's error at any "
                            "sample count")
            else:
                said.append(f"at {name} quality ({e:.2e}) it needs ≈{r[0]:,.0f} spp, ≈{r[1]:.1f} s: bundletrace "
                            f"takes **{t_b / r[1]:.1f}×** its time")
        L += ["", f"Mitsuba's squared error against it falls as b² + c/spp with a floor b = {floor:.2e} (fitted "
              f"over its images of 256 spp and more): " + "; ".join(said) + "."]
    if "offset" in n:
        f = n["offset"]
        L += [
            "",
            "**Mitsuba's shadow-ray offset** (`bench/mitsuba_offset.py`): the direct light rendered with Mitsuba's own "
            "geometry and ray tests, 128 samples per pixel, twice with the same samples — once with Mitsuba's shadow rays "
            "(`spawn_ray_to`, origin ≈2.6e-4 off the surface here), once with origins 1e-5 off — differs by "
            f"{f['effect']:.2e} RMSE; the means are {f['own_mean']:.5f} and {f['near_mean']:.5f} (Mitsuba's "
            f"path tracer {n['ref_mean']:.5f}, bundletrace's {n['oracle']['mean']:.5f}). Mitsuba's converged image less "
            f"that difference is {f['ref_less_effect']:.2e} from the path tracer's (the rest is mostly the 128-sample "
            "difference's own noise). At one pixel on the crown's fold (132, 30), the light's visible fraction: "
            + ", ".join(f"{k} rays {v:.4f}" for k, v in f["probe"]) + ".",
        ]
    L += [
        "",
        f"Its statistics: {s['camera_bundles']['confined']:,} confined bundles, {lb['area_bundles']:,} area bundles "
        f"({lb['area_fully_lit']:,} fully lit, {lb['area_penumbra']:,} penumbra), candidates per area bundle "
        f"{lb['candidates_mean']:.0f} (max {lb['candidates_max']:,}), {lb['shading_points']:,} shading points "
        f"({lb.get('pixel_groups', 0):,} pixel groups of {lb.get('pixel_pieces', 0):,} pieces; {lb['pieces_refined']:,} refined), "
        f"cutting-edge lines tested per point {lb['edges_tested_mean']:.0f}; CPU seconds: camera bundles "
        f"{ts['camera_bundles_cpu']:.1f}, area bundles {ts['area_bundles_cpu']:.1f}, light bundles and shading "
        f"{ts['light_bundles_and_shading_cpu']:.1f}; BSP build {s['bsp']['build_seconds']:.1f} s.",
    ]
    if "big" in n:
        big, t, s2, peak = n["big"]
        L += ["", f"At {big}² (one run): {t:.1f} s, {t / n['time']:.1f}× the 256² time "
              f"({s2['light_bundles']['shading_points']:,} shading points), peak memory {peak / 1024:.0f} MiB."]
    for q, rows in out["scaling"].items():
        L += ["", f"**pillars subdivided 4^k** (the same surfaces), 256², `--quality {q}`; medians of {a.runs} runs "
              "below k = 4, one run from k = 4:", "",
              "| k | triangles | after merging | time after preparation (s) | preparation (s) | BSP build (s) | peak memory (MiB) | shading points | pixel groups / pieces | edges tested per point | RMSE against k = 0 |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if r["time"] is None:
                L.append(f"| {r['k']} | {r['triangles']:,} | | {r['note']} | | | | | | | |")
                continue
            s = r["stats"]
            lb = s["light_bundles"]
            after = r["time"] - s["time_s"]["bsp"] - s["time_s"].get("load", 0.0)
            merged = s.get("remesh", {}).get("triangles_out", s["triangles"])
            L.append(f"| {r['k']} | {r['triangles']:,} | {merged:,} | {after:.2f} | {s['time_s']['bsp']:.2f} | {s['bsp']['build_seconds']:.2f} | "
                     f"{r['peak'] / 1024:.0f} | {lb['shading_points']:,} | {lb.get('pixel_groups', 0):,} / {lb.get('pixel_pieces', 0):,} | "
                     f"{lb['edges_tested_mean']:.0f} | {r['rmse']:.1e} |")
        done = [r for r in rows if r["time"] is not None]
        if len(done) > 1:
            def after(r):
                return r["time"] - r["stats"]["time_s"]["bsp"] - r["stats"]["time_s"].get("load", 0.0)
            L += ["", f"At k = {done[-1]['k']} ({done[-1]['triangles']:,} triangles) the time after preparation is "
                  f"{after(done[-1]) / max(after(done[0]), 1e-9):.2f}× that at k = 0."]
    L += ["", "<!-- /scale -->"]
    path = os.path.join(ROOT, "docs", "performance.md")
    replace_section(path, "scale", "\n".join(L) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()

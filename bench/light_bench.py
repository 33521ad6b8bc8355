#!/usr/bin/env python3
"""Benchmark the light bundles (issue 4): the bundle integrator's direct light with soft
shadows against the reference path tracer and Mitsuba 3, and how bundle time scales with
triangle count and image size. Writes the section between the "light-bundles" markers of
docs/performance.md.

usage: bench/.venv/bin/python bench/light_bench.py [--runs 3] [--size 512] [--no-mitsuba]
                                                   [--max-subdivide 6] [--scaling-quality low]

Needs numpy (and mitsuba unless --no-mitsuba): bench/setup_venv.sh makes bench/.venv.
Everything runs in this one invocation, one thing after another, on the same machine.

For each scene (cornell, box_in_box, pillars; all Mitsuba 3 XML):
  * the converged reference is the bundle integrator at quality 2,128,8,5 (which the test
    suite checks against the path tracer pixel by pixel);
  * the bundle integrator at --quality low and default: median time over --runs, RMSE;
  * the path tracer (ours, and Mitsuba 3's `path`, max_depth 2, in its fast CPU variant
    `llvm_ad_rgb` with the `stratified` sampler: benchlib.mitsuba_render) at a few spp: median time over --runs, RMSE. Both are unbiased, so their
    RMSE falls as 1/sqrt(spp): the spp and time they need to reach the bundle integrator's
    RMSE are extrapolated from the largest spp measured (and marked as such);
  * RMSE is over every pixel except those within 3 pixels of a light seen directly (a light's
    rim is a coverage estimate of a radiance up to 300, whose sampling error would swamp the
    shading being compared).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchlib import MITSUBA_VARIANT, machine, mitsuba_render, read_pfm, replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "bundletrace")
sys.path.insert(0, os.path.join(ROOT, "bench"))
import make_pillars  # noqa: E402

REFERENCE_QUALITY = "2,128,8,5"


def render(scene, out, args):
    stats = out + ".json"
    cmd = [EXE, "render", scene, "-q", "-o", out, "--stats", stats] + args
    subprocess.run(cmd, check=True)
    with open(stats) as f:
        s = json.load(f)
    return s["time_s"]["render"] + s["time_s"].get("load", 0.0), s


def timed(fn, runs):
    ts, last = [], None
    for _ in range(runs):
        t, last = fn()
        ts.append(t)
    return statistics.median(ts), last


def light_mask(ref, scene_lights_max):
    """Pixels within 3 px of a pixel brighter than 90% of the dimmest light's radiance."""
    bright = ref.max(axis=2) >= 0.9 * scene_lights_max
    m = bright.copy()
    for _ in range(3):
        m = m | np.roll(m, 1, 0) | np.roll(m, -1, 0) | np.roll(m, 1, 1) | np.roll(m, -1, 1)
    return ~m


def rmse(a, b, keep):
    return float(np.sqrt(((a - b)[keep] ** 2).mean()))



def sized_xml(scene, size, tmp):
    """A copy of a Mitsuba XML scene whose film is size × size (Mitsuba reads it directly)."""
    import re

    text = open(scene).read()
    text = re.sub(r'(<integer name="width" value=")\d+', rf"\g<1>{size}", text)
    text = re.sub(r'(<integer name="height" value=")\d+', rf"\g<1>{size}", text)
    text = text.replace('value="meshes/', f'value="{os.path.join(os.path.dirname(scene), "meshes")}/')
    out = os.path.join(tmp, os.path.basename(os.path.dirname(scene)) + f"_{size}.xml")
    with open(out, "w") as f:
        f.write(text)
    return out


def extrapolate(curve, target):
    """(spp, seconds, measured?) for an unbiased estimator to reach RMSE `target`."""
    for spp, t, e in curve:
        if e <= target:
            return spp, t, True
    spp, t, e = curve[-1]
    need = spp * (e / target) ** 2
    return need, t * need / spp, False


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--spp", default="4,16,64")
    ap.add_argument("--no-mitsuba", action="store_true")
    ap.add_argument("--max-subdivide", type=int, default=6)
    ap.add_argument("--scaling-quality", default="low")
    ap.add_argument("--scaling-size", type=int, default=256)
    ap.add_argument("--scaling-limit", type=float, default=600.0, help="seconds one scaling render may take")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    size = ["--width", str(a.size), "--height", str(a.size)]
    spps = [int(s) for s in a.spp.split(",")]
    rows, scaling, sizes = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ["cornell", "box_in_box", "pillars"]:
            scene = os.path.join(ROOT, "scenes", name, "scene.xml")
            ref_path = os.path.join(tmp, "ref.pfm")
            t_ref, s_ref = render(scene, ref_path, ["--quality", REFERENCE_QUALITY] + size)
            ref = read_pfm(ref_path)
            lights_max = min(max(l) for l in light_radiances(scene))
            keep = light_mask(ref, lights_max)
            row = {"name": name, "triangles": s_ref["triangles"], "ref_time": t_ref, "masked": int((~keep).sum())}
            for q in ["low", "default"]:
                out = os.path.join(tmp, f"b_{q}.pfm")
                t, s = timed(lambda: render(scene, out, ["--quality", q] + size), a.runs)
                row[q] = (t, rmse(read_pfm(out), ref, keep), s)
                print(name, q, row[q][:2], file=sys.stderr)
            curve = []
            for spp in spps:
                out = os.path.join(tmp, "o.pfm")
                t, _ = timed(lambda: render(scene, out, ["--integrator", "reference", "--spp", str(spp)] + size), a.runs)
                img = read_pfm(out)
                curve.append((spp, t, rmse(img, ref, keep)))
                print(name, "oracle", curve[-1], file=sys.stderr)
            row["oracle"] = curve
            row["oracle_mean_bias"] = float((img[keep].mean() - ref[keep].mean()) / ref[keep].mean())
            if not a.no_mitsuba:
                xml = sized_xml(scene, a.size, tmp)
                mcurve = []
                for spp in spps:
                    ts = []
                    for _ in range(a.runs):
                        dt, img = mitsuba_render(xml, spp)
                        ts.append(dt)
                    mcurve.append((spp, statistics.median(ts), rmse(img, ref, keep)))
                    print(name, "mitsuba", mcurve[-1], file=sys.stderr)
                row["mitsuba"] = mcurve
                row["mitsuba_mean_bias"] = float((img[keep].mean() - ref[keep].mean()) / ref[keep].mean())
            rows.append(row)
        # Triangle count: the pillars scene with every triangle split into 4^k.
        base = None
        for k in range(a.max_subdivide + 1):
            d = os.path.join(tmp, f"pillars_{k}")
            toml, count = make_pillars.write_toml(d, 5, k)
            out = os.path.join(d, "b.pfm")
            args = ["--quality", a.scaling_quality, "--width", str(a.scaling_size), "--height", str(a.scaling_size)]
            if len(scaling) >= 2 and scaling[-1][2] is not None:
                # Time grows about as fast per level as it did last level: skip what would
                # take longer than the limit.
                growth = scaling[-1][2] / max(scaling[-2][2], 1e-9)
                if scaling[-1][2] * growth > a.scaling_limit:
                    scaling.append((k, count, None, f"not run: k = {k - 1} took {scaling[-1][2]:.0f} s and time grew "
                                    f"{growth:.1f}× per level, so about {scaling[-1][2] * growth:.0f} s, over the "
                                    f"{a.scaling_limit:.0f} s limit", None))
                    break
            try:
                t, s = timed(lambda: render(toml, out, args), 1 if k >= 4 else a.runs)
            except subprocess.CalledProcessError as e:
                scaling.append((k, count, None, f"failed: {e}", None))
                break
            img = read_pfm(out)
            if base is None:
                base = img
            scaling.append((k, count, t, s, float(np.sqrt(((img - base) ** 2).mean()))))
            print("scaling", k, count, t, file=sys.stderr)
            if t > a.scaling_limit:
                break
        # Image size, pillars at the default quality.
        scene = os.path.join(ROOT, "scenes", "pillars", "scene.xml")
        for px in [128, 256, 512, 1024]:
            out = os.path.join(tmp, "s.pfm")
            t, s = timed(lambda: render(scene, out, ["--width", str(px), "--height", str(px)]), 1 if px >= 1024 else a.runs)
            sizes.append((px, t, s))
            print("size", px, t, file=sys.stderr)
    write_section(rows, scaling, sizes, a)


def light_radiances(scene):
    import re

    text = open(scene).read()
    out = []
    for m in re.finditer(r'<emitter type="area">\s*<rgb name="radiance" value="([^"]+)"', text):
        out.append([float(v) for v in m.group(1).split(",")])
    return out or [[1.0]]


def fmt_extra(curve, target):
    spp, t, measured = extrapolate(curve, target)
    if measured:
        return f"{spp} spp, {t:.1f} s"
    return f"≈{spp:,.0f} spp, ≈{t:,.0f} s (extrapolated)"


def write_section(rows, scaling, sizes, a):
    L = [
        "<!-- light-bundles: written by bench/light_bench.py; do not edit by hand -->",
        "## Light bundles: direct light with soft shadows (issue 4)",
        "",
        f"{a.size}×{a.size}, on {machine()}, all runs in one invocation, times are medians of {a.runs} runs, "
        f"Mitsuba 3 runs `{MITSUBA_VARIANT}` with the `stratified` sampler; our times "
        "include scene loading and the BSP build. Reference: the bundle integrator at quality "
        f"`{REFERENCE_QUALITY}` (checked against the path tracer pixel by pixel in `crates/core/tests/light_bundles.rs`). "
        "RMSE over all pixels except those within 3 px of a light seen directly. The path tracers' spp and time to "
        "reach the bundle integrator's RMSE are extrapolated from their largest measured spp (RMSE ∝ 1/√spp; they are unbiased) "
        "where they did not reach it.",
        "",
        "| scene | triangles | bundle low: time, RMSE | bundle default: time, RMSE | oracle to default's RMSE | speed-up | Mitsuba 3 to default's RMSE | speed-up |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        tl, el, _ = r["low"]
        td, ed, _ = r["default"]
        o = extrapolate(r["oracle"], ed)
        line = f"| {r['name']} | {r['triangles']} | {tl:.2f} s, {el:.1e} | {td:.2f} s, {ed:.1e} | {fmt_extra(r['oracle'], ed)} | {o[1] / td:,.0f}× |"
        if "mitsuba" in r:
            m = extrapolate(r["mitsuba"], ed)
            line += f" {fmt_extra(r['mitsuba'], ed)} | {m[1] / td:,.0f}× |"
        else:
            line += " not run | — |"
        L.append(line)
    L += ["", "Equal error at the *low* quality (the cheapest bundle image):", "",
          "| scene | bundle low | oracle to its RMSE | speed-up | Mitsuba 3 to its RMSE | speed-up |", "|---|---|---|---|---|---|"]
    for r in rows:
        tl, el, _ = r["low"]
        o = extrapolate(r["oracle"], el)
        line = f"| {r['name']} | {tl:.2f} s, {el:.1e} | {fmt_extra(r['oracle'], el)} | {o[1] / tl:,.0f}× |"
        if "mitsuba" in r:
            m = extrapolate(r["mitsuba"], el)
            line += f" {fmt_extra(r['mitsuba'], el)} | {m[1] / tl:,.0f}× |"
        else:
            line += " not run | — |"
        L.append(line)
    L += ["", "Measured path-tracer points (spp: time, RMSE), and the relative difference of the mean over the compared pixels from the reference at the largest spp:", ""]
    for r in rows:
        L.append(f"* {r['name']}, oracle: " + ", ".join(f"{s}: {t:.2f} s, {e:.1e}" for s, t, e in r["oracle"])
                 + f"; mean {r['oracle_mean_bias']:+.1e}")
        if "mitsuba" in r:
            L.append(f"* {r['name']}, Mitsuba 3 {MITSUBA_VARIANT} (stratified): " + ", ".join(f"{s}: {t:.2f} s, {e:.1e}" for s, t, e in r["mitsuba"])
                     + f"; mean {r['mitsuba_mean_bias']:+.1e}")
    L += ["", "Bundle statistics at the default quality:", "",
          "| scene | confined bundles | area bundles lit / penumbra / empty | candidates per area bundle (mean, max) | shading points | cutting edges tested per point (mean, max) | scene edges | camera / area / light+shading CPU s |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s = r["default"][2]
        lb, ts = s["light_bundles"], s["time_s"]
        L.append(
            f"| {r['name']} | {s['camera_bundles']['confined']} | {lb['area_fully_lit']} / {lb['area_penumbra']} / {lb['area_empty']} | "
            f"{lb['candidates_mean']:.1f}, {lb['candidates_max']} | {lb['shading_points']} | {lb['edges_tested_mean']:.1f}, {lb['edges_tested_max']} | "
            f"{lb['scene_triangle_edges']} | {ts['camera_bundles_cpu']:.2f} / {ts['area_bundles_cpu']:.2f} / {ts['light_bundles_and_shading_cpu']:.2f} |")
    L += ["", f"Triangle count: the pillars scene with every triangle split into 4^k (the same surfaces), {a.scaling_size}², "
          f"`--quality {a.scaling_quality}`, one run from k = 4:", "",
          "| k | triangles | time (s) | BSP build (s) | confined bundles | shading points | edges tested per point | RMSE against k = 0 |",
          "|---|---|---|---|---|---|---|---|"]
    for k, n, t, s, e in scaling:
        if t is None:
            L.append(f"| {k} | {n} | {s} | | | | | |")
            continue
        L.append(f"| {k} | {n} | {t:.2f} | {s['bsp']['build_seconds']:.2f} | {s['camera_bundles']['confined']} | "
                 f"{s['light_bundles']['shading_points']} | {s['light_bundles']['edges_tested_mean']:.1f} | {e:.1e} |")
    L += ["", "Image size: pillars at the default quality:", "", "| size | time (s) | shading points | time per pixel (µs) |", "|---|---|---|---|"]
    for px, t, s in sizes:
        L.append(f"| {px}² | {t:.2f} | {s['light_bundles']['shading_points']} | {1e6 * t / px / px:.1f} |")
    L += ["", "<!-- /light-bundles -->"]
    path = os.path.join(ROOT, "docs", "performance.md")
    replace_section(path, "light-bundles", "\n".join(L) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()

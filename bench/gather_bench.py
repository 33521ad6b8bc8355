#!/usr/bin/env python3
"""Benchmark interreflection (issue 5): the bundle integrator's gather bundles at max_bounces
2 and 3 against the reference path tracer and Mitsuba 3, and how cost grows per bounce and
with the gather settings. Writes the section between the "gather-bundles" markers of
docs/performance.md.

usage: bench/.venv/bin/python bench/gather_bench.py [--runs 3] [--size 256] [--ref-spp 1024]
                                                    [--mitsuba-spp 64] [--no-mitsuba]

Needs numpy (and mitsuba unless --no-mitsuba): bench/setup_venv.sh makes bench/.venv.
Everything runs in this one invocation, one thing after another, on the same machine.

With interreflection there is no converged bundle image to measure against (the gather grid
is the error being measured), so the truth is the path tracer's:
  * the oracle renders each scene twice at --ref-spp with two seeds; their mean is the
    reference, and half their difference measures its noise: one image's noise variance is
    v = mean((o1 - o2)^2) / 2, the reference's v / 2;
  * the bundle integrator's error is its bias: RMSE^2 = mean((b - ref)^2) - v / 2 (what
    is left after the reference's own noise; reported as "< noise" when not resolved);
  * a path tracer is unbiased, with noise variance falling as 1/spp: the spp it needs to
    match the bundle's RMSE e is spp * v_spp / e^2, and its time grows with spp. The oracle's
    v is measured at --ref-spp, Mitsuba's from two seeds at --mitsuba-spp (max_depth = N + 1);
    the times at equal error are extrapolations and are marked as such;
  * pixels within 3 pixels of a light seen directly are left out (as in light_bench.py).
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchlib import MITSUBA_VARIANT, machine, mitsuba_render, noise_var, replace_section
from light_bench import ROOT, light_mask, light_radiances, read_pfm, render, timed

SCENES = ["cornell", "glossy"]
GRIDS = [("4", "8"), ("8", "16"), ("16", "16"), ("8", "32")]


def mitsuba_xml(scene, size, bounces, tmp):
    """A copy of a Mitsuba XML scene at size × size with max_depth = bounces + 1."""
    text = open(scene).read()
    text = re.sub(r'(<integer name="width" value=")\d+', rf"\g<1>{size}", text)
    text = re.sub(r'(<integer name="height" value=")\d+', rf"\g<1>{size}", text)
    text = re.sub(r'(<integer name="max_depth" value=")\d+', rf"\g<1>{bounces + 1}", text)
    text = text.replace('value="meshes/', f'value="{os.path.join(os.path.dirname(scene), "meshes")}/')
    out = os.path.join(tmp, f"{os.path.basename(os.path.dirname(scene))}_{size}_{bounces}.xml")
    with open(out, "w") as f:
        f.write(text)
    return out



def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--ref-spp", type=int, default=1024)
    ap.add_argument("--mitsuba-spp", type=int, default=64)
    ap.add_argument("--no-mitsuba", action="store_true")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    size = ["--width", str(a.size), "--height", str(a.size)]
    rows, grids = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in SCENES:
            scene = os.path.join(ROOT, "scenes", name, "scene.xml")
            lights_max = min(max(l) for l in light_radiances(scene))
            for bounces in [2, 3]:
                nb = ["--max-bounces", str(bounces)]
                imgs, times = [], []
                for seed in [1, 2]:
                    out = os.path.join(tmp, f"o{seed}.pfm")
                    t, _ = render(scene, out, ["--integrator", "reference", "--spp", str(a.ref_spp),
                                               "--seed", str(seed)] + nb + size)
                    imgs.append(read_pfm(out))
                    times.append(t)
                ref = (imgs[0] + imgs[1]) / 2.0
                keep = light_mask(ref, lights_max)
                v = noise_var(imgs[0], imgs[1], keep)
                row = {"name": name, "bounces": bounces, "oracle_t": statistics.median(times), "v": v,
                       "ref_mean": float(ref[keep].mean())}
                print(name, bounces, "oracle", row["oracle_t"], v, file=sys.stderr)
                for q in ["low", "default"]:
                    out = os.path.join(tmp, f"b_{q}.pfm")
                    t, s = timed(lambda: render(scene, out, ["--quality", q] + nb + size), a.runs)
                    b = read_pfm(out)
                    d2 = float((((b - ref)[keep]) ** 2).mean())
                    bias2 = d2 - v / 2.0
                    row[q] = {"t": t, "rmse": float(np.sqrt(max(bias2, 0.0))), "resolved": bias2 > 0.25 * v / 2.0,
                              "floor": float(np.sqrt(v / 2.0)),
                              "mean_rel": float((b[keep].mean() - ref[keep].mean()) / ref[keep].mean()),
                              "gather": s.get("gather_bundles", {})}
                    print(name, bounces, q, row[q]["t"], row[q]["rmse"], row[q]["mean_rel"], file=sys.stderr)
                if not a.no_mitsuba:
                    xml = mitsuba_xml(scene, a.size, bounces, tmp)
                    ms = []
                    for seed in [1, 2]:
                        ts = []
                        for _ in range(a.runs):
                            dt, img = mitsuba_render(xml, a.mitsuba_spp, seed)
                            ts.append(dt)
                        ms.append((statistics.median(ts), img))
                    row["mitsuba_t"] = statistics.median([m[0] for m in ms])
                    row["mitsuba_v"] = noise_var(ms[0][1], ms[1][1], keep)
                    mm = (ms[0][1] + ms[1][1]) / 2.0
                    row["mitsuba_mean_rel"] = float((mm[keep].mean() - ref[keep].mean()) / ref[keep].mean())
                    print(name, bounces, "mitsuba", row["mitsuba_t"], row["mitsuba_v"], file=sys.stderr)
                rows.append(row)
                if name == "cornell" and bounces == 2:
                    for g, n in GRIDS:
                        out = os.path.join(tmp, "g.pfm")
                        qual = f"1,32,4,2,{g},{n}"
                        t, s = timed(lambda: render(scene, out, ["--quality", qual] + nb + size), a.runs)
                        b = read_pfm(out)
                        bias2 = float((((b - ref)[keep]) ** 2).mean()) - v / 2.0
                        grids.append((g, n, t, float(np.sqrt(max(bias2, 0.0))),
                                      float((b[keep].mean() - ref[keep].mean()) / ref[keep].mean()),
                                      s.get("gather_bundles", {})))
                        print("grid", g, n, t, file=sys.stderr)
    write_section(rows, grids, a)


def at_equal_error(t, spp, v, e):
    """(spp, seconds) an unbiased tracer with noise variance v at spp needs for RMSE e."""
    need = spp * v / (e * e)
    return need, t * need / spp


def write_section(rows, grids, a):
    L = ["<!-- gather-bundles: written by bench/gather_bench.py; do not edit by hand -->",
         "## Interreflection (gather bundles, issue 5)", "",
         f"Machine: {machine()}. {a.size}×{a.size}, medians of {a.runs} runs; the oracle at "
         f"{a.ref_spp} spp with two seeds (its time is the median of the two); Mitsuba 3 "
         f"`{MITSUBA_VARIANT}` with the `stratified` sampler (its strongest CPU configuration here).",
         "The truth is the oracle's (the gather grid's error is what is measured): bundle RMSE is "
         "the bias left after the reference's own noise; the path tracers' spp and time at equal "
         "error are extrapolated from their measured noise (RMSE ∝ 1/√spp; marked ≈).", ""]
    head = "| scene | max_bounces | bundle | RMSE | mean | oracle to equal RMSE | ratio |"
    sep = "|---|---|---|---|---|---|---|"
    if not a.no_mitsuba:
        head += " Mitsuba 3 to equal RMSE | ratio | Mitsuba mean |"
        sep += "---|---|---|"
    for q in ["low", "default"]:
        L += [f"**Bundle integrator at `--quality {q}`**", "", head, sep]
        for r in rows:
            b = r[q]
            e = b["rmse"] if b["resolved"] else b["floor"]
            err = f"{b['rmse']:.2e}" if b["resolved"] else f"< {b['floor']:.1e} (noise)"
            spp, t = at_equal_error(r["oracle_t"], a.ref_spp, r["v"], e)
            line = (f"| {r['name']} | {r['bounces']} | {b['t']:.2f} s | {err} | {b['mean_rel']:+.1e} | "
                    f"≈{spp:,.0f} spp, ≈{t:,.0f} s | {t / b['t']:,.0f}× |")
            if not a.no_mitsuba:
                ms, mt = at_equal_error(r["mitsuba_t"], a.mitsuba_spp, r["mitsuba_v"], e)
                line += f" ≈{ms:,.0f} spp, ≈{mt:,.0f} s | {mt / b['t']:,.0f}× | {r['mitsuba_mean_rel']:+.1e} |"
            L.append(line)
        L.append("")
    L += ["Where the bundle's RMSE is below the reference's noise (\"< noise\"), the noise floor is "
          "used for the equal-error columns, which then understate the ratio.", "",
          "**Cost per bounce** (default quality): gather bundles, their confined bundles and "
          "shading points per level (level 0 gathers for what the camera sees).", "",
          "| scene | max_bounces | time | gathers per level | confined per level | shading points per level | own gathers |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        g = r["default"]["gather"]
        L.append(f"| {r['name']} | {r['bounces']} | {r['default']['t']:.2f} s | {g.get('gathers_per_level')} | "
                 f"{g.get('confined_per_level')} | {g.get('shading_points_per_level')} | {g.get('own_gathers')} |")
    L += ["", "**Gather settings** (Cornell, max_bounces 2, `--quality 1,32,4,2,GATHER,NODES`):", "",
          "| GATHER | NODES | time | RMSE | mean | gathers |", "|---|---|---|---|---|---|"]
    for g, n, t, e, m, s in grids:
        L.append(f"| {g} | {n} | {t:.2f} s | {e:.2e} | {m:+.1e} | {s.get('gathers_per_level')} |")
    L += ["", "<!-- /gather-bundles -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "gather-bundles", "\n".join(L))


if __name__ == "__main__":
    main()

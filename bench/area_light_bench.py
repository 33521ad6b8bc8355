#!/usr/bin/env python3
"""Mitsuba 3's own Cornell box, as it is written (issue 14: a quad `area` emitter on an OBJ
mesh, shared by `<ref>`, built with `<include>`): the bundle integrator against Mitsuba 3 at
one, two and three bounces. Writes the section between the "area-lights" markers of
docs/performance.md.

usage: bench/.venv/bin/python bench/area_light_bench.py [--runs 3] [--ref-spp 4096]
                                                        [--mitsuba-spp 64]

Everything runs in this one invocation, one after the other, on one machine:

  * the truth is Mitsuba itself (`llvm_ad_rgb`, stratified sampler: benchlib.mitsuba_render)
    at --ref-spp with two seeds: their mean is the reference, half their difference its noise;
  * the bundle integrator at `--quality low` and `default`: median time of --runs, RMSE = the
    bias left after the reference's noise, and the mean against the reference's;
  * Mitsuba at --mitsuba-spp with two seeds: median time of --runs, its noise variance, and
    from it the spp and time it needs to reach the bundle's RMSE (RMSE ∝ 1/√spp, marked ≈);
  * pixels within 3 px of the light seen directly are left out (its rim is a coverage
    estimate of radiance 18 whose sampling noise would swamp the shading compared).
"""
import argparse
import os
import statistics
import sys
import tempfile

import numpy as np

from benchlib import MITSUBA_VARIANT, machine, mitsuba_render, noise_var, read_pfm, replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from light_bench import light_mask, render, timed  # noqa: E402

SCENE = os.path.join(ROOT, "scenes", "mitsuba_cbox", "cbox-rgb.xml")


def depth_xml(scene, bounces):
    """A Cornell-box file with its `$max_depth` default set to bounces + 1, beside the original
    (so that its includes and meshes resolve)."""
    folder = os.path.dirname(scene)
    text = open(scene).read()
    base = open(os.path.join(folder, "fragments", "base.xml")).read()
    base = base.replace('name="max_depth" value="6"', f'name="max_depth" value="{bounces + 1}"')
    frag = os.path.join(folder, "fragments", f".bench_base_{bounces}.xml")
    with open(frag, "w") as f:
        f.write(base)
    text = text.replace("fragments/base.xml", "fragments/" + os.path.basename(frag))
    out = os.path.join(folder, f".bench_{os.path.basename(scene)[:-4]}_{bounces}.xml")
    with open(out, "w") as f:
        f.write(text)
    return out, frag


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--mitsuba-spp", type=int, default=64)
    a = ap.parse_args()
    rows = []
    cases = [("cbox-rgb.xml", SCENE, b, 2.75357) for b in [1, 2, 3]]
    cases.append(("cbox-roughplastic.xml", os.path.join(os.path.dirname(SCENE), "cbox-roughplastic.xml"), 1, 2.75357))
    cases += [("cbox-plastic.xml", os.path.join(os.path.dirname(SCENE), "cbox-plastic.xml"), b, 2.75357) for b in [1, 2]]
    cases.append(("punctual/scene.xml", os.path.join(ROOT, "scenes", "punctual", "scene.xml"), 1, float("inf")))
    with tempfile.TemporaryDirectory() as tmp:
        for label, scene, bounces, lights_max in cases:
            # The Cornell boxes take max_depth from fragments/base.xml; the others say it.
            if os.path.isdir(os.path.join(os.path.dirname(scene), "fragments")):
                xml, frag = depth_xml(scene, bounces)
            else:
                xml, frag = scene, None
            try:
                refs = []
                for seed in [101, 102]:
                    img = None
                    chunks = max(1, a.ref_spp // 1024)
                    for c in range(chunks):
                        _, part = mitsuba_render(xml, a.ref_spp // chunks, seed * 100 + c)
                        img = part if img is None else img + part
                    refs.append(img / chunks)
                ref = (refs[0] + refs[1]) / 2.0
                keep = light_mask(ref, lights_max)
                v_ref = noise_var(refs[0], refs[1], keep)
                row = {"scene": label, "bounces": bounces, "ref_mean": float(ref[keep].mean()), "v_ref": v_ref}
                nb = ["--max-bounces", str(bounces)]
                for q in ["low", "default"]:
                    out = os.path.join(tmp, f"b_{q}.pfm")
                    t, _ = timed(lambda: render(xml, out, ["--quality", q] + nb), a.runs)
                    b = read_pfm(out)
                    bias2 = float((((b - ref)[keep]) ** 2).mean()) - v_ref / 2.0
                    row[q] = {"t": t, "rmse": float(np.sqrt(max(bias2, 0.0))),
                              "resolved": bias2 > 0.25 * v_ref / 2.0, "floor": float(np.sqrt(v_ref / 2.0)),
                              "mean_rel": float((b[keep].mean() - ref[keep].mean()) / ref[keep].mean())}
                    print(label, bounces, q, row[q], file=sys.stderr)
                ms = []
                for seed in [1, 2]:
                    ts = []
                    for _ in range(a.runs):
                        dt, img = mitsuba_render(xml, a.mitsuba_spp, seed)
                        ts.append(dt)
                    ms.append((statistics.median(ts), img))
                row["mitsuba_t"] = statistics.median([m[0] for m in ms])
                row["mitsuba_v"] = noise_var(ms[0][1], ms[1][1], keep)
                print(label, bounces, "mitsuba", row["mitsuba_t"], row["mitsuba_v"], file=sys.stderr)
                rows.append(row)
            finally:
                if frag:
                    os.remove(xml)
                    os.remove(frag)
    write_section(rows, a)


def write_section(rows, a):
    L = ["<!-- area-lights: written by bench/area_light_bench.py; do not edit by hand -->",
         "## Lights of any shape: Mitsuba's own Cornell box, plastic, point lights (issue 14)", "",
         f"Machine: {machine()}. `scenes/mitsuba_cbox/cbox-rgb.xml` as Mitsuba ships it (256×256, a "
         "quad `area` emitter on an OBJ mesh); `cbox-roughplastic.xml` and `cbox-plastic.xml`, the same box in "
         "`roughplastic` and in smooth `plastic` (its coats reflect the light and, with two bounces, the room); "
         "`scenes/punctual/scene.xml`, a point, a spot and a directional light (hard shadows). Medians of "
         f"{a.runs} runs in one invocation. The truth is Mitsuba 3 itself (`{MITSUBA_VARIANT}`, "
         f"`stratified` sampler) at {a.ref_spp} spp, two seeds; bundle RMSE is the bias left after "
         "that reference's noise; Mitsuba's spp and time at equal RMSE are extrapolated from its "
         f"noise at {a.mitsuba_spp} spp (RMSE ∝ 1/√spp, ≈). Pixels within 3 px of the light seen "
         "directly are left out.", "",
         "| scene | max_bounces | quality | bundle | RMSE | mean vs Mitsuba | Mitsuba to equal RMSE | ratio |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        for q in ["low", "default"]:
            b = r[q]
            e = b["rmse"] if b["resolved"] else b["floor"]
            err = f"{b['rmse']:.2e}" if b["resolved"] else f"< {b['floor']:.1e} (noise)"
            need = a.mitsuba_spp * r["mitsuba_v"] / (e * e)
            mt = r["mitsuba_t"] * need / a.mitsuba_spp
            L.append(f"| {r['scene']} | {r['bounces']} | {q} | {b['t']:.2f} s | {err} | {b['mean_rel']:+.2%} | "
                     f"≈{need:,.0f} spp, ≈{mt:,.1f} s | {mt / b['t']:,.0f}× |")
    L += ["", "Where the bundle's RMSE is below the reference's noise (\"< noise\"), the noise floor "
          "is used for the equal-error columns, which then understate the ratio.", "",
          "<!-- /area-lights -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "area-lights", "\n".join(L))


if __name__ == "__main__":
    main()

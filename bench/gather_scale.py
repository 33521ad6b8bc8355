#!/usr/bin/env python3
"""Interreflection on smooth meshes (issue 15): a smooth model in a closed room (two bounces),
tessellated 20·4^LEVEL times, against Mitsuba 3 in one run; the pillars subdivided 4^k at two
bounces (cost against k = 0, the image against k = 0's); nefertiti (a 100k-triangle scan) at two
bounces against Mitsuba. Writes the "gather-scaling" section of docs/performance.md. With
--glossy, the glossy + mirror scene (scenes/glossy) at those bounce counts against a converged
Mitsuba image, which the oracle's 2 × 1,024 spp in bench/gather_bench.py cannot resolve at two
bounces; it writes the "gather-glossy" section, and alone (--levels "" --pillars ""
--nefertiti 0) leaves "gather-scaling" as it is.

usage: bench/.venv/bin/python bench/gather_scale.py [--runs 1] [--levels 2,4] [--pillars 0,2,4]
                                                  [--nefertiti 256] [--ref-spp 8192]
                                                  [--glossy 2,3] [--glossy-ref-spp 8192]

The scene is bench/make_smooth_room.py's Mitsuba XML (both renderers read it). The truth is
Mitsuba (llvm_ad_rgb, stratified) at --ref-spp × 2 seeds; the bundle RMSE is the bias left
after the reference's noise, and Mitsuba's time at equal RMSE is extrapolated from its noise at
--mitsuba-spp (RMSE ∝ 1/√spp).
"""
import argparse
import os
import sys
import tempfile

import numpy as np

from benchlib import (MITSUBA_VARIANT, machine, mitsuba_at_equal_rmse, mitsuba_render, noise_var, read_pfm,
                      replace_section)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from light_bench import light_mask, light_radiances, render, sized_xml, timed  # noqa: E402
import make_pillars  # noqa: E402
from gather_bench import mitsuba_xml  # noqa: E402

CASES = [(64, "low"), (128, "default"), (256, "default")]


def against_mitsuba(xml, args, ref_spp, a, tmp, lights_max=None):
    """The bundle render of `xml` with `args` (median time of a.runs) against Mitsuba: the truth
    is Mitsuba at `ref_spp` × 2 seeds, the RMSE the bias left after its noise, and Mitsuba's
    time at that RMSE extrapolated from its noise at a.mitsuba_spp. With `lights_max`, pixels
    within 3 px of a light seen directly are left out (as in bench/gather_bench.py)."""
    refs = [mitsuba_render(xml, ref_spp, seed)[1] for seed in (101, 102)]
    ref = (refs[0] + refs[1]) / 2.0
    keep = np.ones(ref.shape[:2], bool) if lights_max is None else light_mask(ref, lights_max)
    v_ref = noise_var(refs[0], refs[1], keep)
    out = os.path.join(tmp, "b.pfm")
    t, s = timed(lambda: render(xml, out, args), a.runs)
    b = read_pfm(out)
    bias2 = float(((b - ref)[keep] ** 2).mean()) - v_ref / 2.0
    e = np.sqrt(max(bias2, v_ref / 2.0))
    eq, need, _ = mitsuba_at_equal_rmse(xml, e, a.mitsuba_spp, 3, keep)
    g = s["gather_bundles"]
    mean = float((b[keep].mean() - ref[keep].mean()) / ref[keep].mean())
    return {"t": t, "rmse": float(np.sqrt(max(bias2, 0.0))), "resolved": bias2 > 0.25 * v_ref / 2.0,
            "floor": float(np.sqrt(v_ref / 2.0)), "mean": mean,
            "mitsuba_eq": eq, "spp_eq": need, "faces": sum(g["gathers_per_level"]),
            "confined": sum(g["confined_per_level"]), "points": sum(g["shading_points_per_level"]),
            "sampled": sum(g.get("sampled_per_level", [])), "tris": s["triangles"],
            "light_points": s["light_bundles"]["shading_points"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--levels", default="2,4")
    ap.add_argument("--ref-spp", type=int, default=8192)
    ap.add_argument("--mitsuba-spp", type=int, default=64)
    ap.add_argument("--pillars", default="0,2,4")
    ap.add_argument("--nefertiti", type=int, default=256, help="image size (0: skip)")
    ap.add_argument("--nefertiti-ref-spp", type=int, default=4096)
    ap.add_argument("--glossy", default="", help="bounce counts for the glossy scene (empty: skip)")
    ap.add_argument("--glossy-ref-spp", type=int, default=8192)
    a = ap.parse_args()
    rows, pillars, nef, glossy = [], [], None, []
    with tempfile.TemporaryDirectory() as tmp:
        for level in [int(x) for x in a.levels.split(",") if x]:
            folder = os.path.join(tmp, f"room{level}")
            os.system(f"{sys.executable} {ROOT}/bench/make_smooth_room.py {folder} {level} > /dev/null")
            for size, quality in CASES:
                xml = sized_xml(os.path.join(folder, "scene.xml"), size, folder)
                r = against_mitsuba(xml, ["--quality", quality], a.ref_spp, a, tmp)
                rows.append({**r, "tris": 20 * 4 ** level, "size": size, "quality": quality})
                print(rows[-1], file=sys.stderr)
        # The pillars subdivided 4^k: flat faces merge back, so gathers see the same surfaces.
        base = None
        for k in [int(x) for x in a.pillars.split(",") if x]:
            d = os.path.join(tmp, f"pillars_{k}")
            toml, count = make_pillars.write_toml(d, 5, k)
            out = os.path.join(d, "b.pfm")
            args = ["--quality", "default", "--width", "256", "--height", "256", "--max-bounces", "2"]
            t, s = timed(lambda: render(toml, out, args), a.runs)
            im = read_pfm(out)
            base = im if base is None else base
            g = s["gather_bundles"]
            pillars.append({"k": k, "tris": count, "t": t, "bsp": s["time_s"]["bsp"],
                            "diff": float(np.sqrt(((im - base) ** 2).mean()) / base.mean()),
                            "max": float(np.abs(im - base).max()), "faces": sum(g["gathers_per_level"]),
                            "sampled": sum(g.get("sampled_per_level", []))})
            print(pillars[-1], file=sys.stderr)
        if a.nefertiti:
            scene = os.path.join(ROOT, "scenes", "nefertiti", "scene.xml")
            xml = sized_xml(scene, a.nefertiti, tmp)
            with open(xml) as f:
                text = f.read()
            with open(xml, "w") as f:
                f.write(text.replace('<integer name="max_depth" value="2"/>', '<integer name="max_depth" value="3"/>'))
            nef = {"size": a.nefertiti,
                   **against_mitsuba(xml, ["--quality", "default"], a.nefertiti_ref_spp, a, tmp)}
            print(nef, file=sys.stderr)
        scene = os.path.join(ROOT, "scenes", "glossy", "scene.xml")
        lights_max = min(max(l) for l in light_radiances(scene)) if a.glossy else None
        for bounces in [int(x) for x in a.glossy.split(",") if x]:
            xml = mitsuba_xml(scene, 256, bounces, tmp)  # one file per depth: Mitsuba caches scenes by path
            args = ["--quality", "default", "--max-bounces", str(bounces)]
            glossy.append({"bounces": bounces, **against_mitsuba(xml, args, a.glossy_ref_spp, a, tmp, lights_max)})
            print(glossy[-1], file=sys.stderr)
    if glossy:
        write_glossy(glossy, a)
    if not (rows or pillars or nef):
        return
    L = ["<!-- gather-scaling: written by bench/gather_scale.py; do not edit by hand -->",
         "## Interreflection on smooth meshes (issue 15)", "",
         f"Machine: {machine()}. A smooth model (a lumpy icosphere, `bench/make_smooth_room.py`) "
         "on the floor of a closed room, one sphere light, two bounces (Mitsuba `max_depth` 3); "
         f"bundle times are medians of {a.runs} in one run. The truth is Mitsuba 3 "
         f"(`{MITSUBA_VARIANT}`, stratified) at {a.ref_spp} spp × 2 seeds; its time at equal RMSE "
         f"is extrapolated from its noise at {a.mitsuba_spp} spp.", "",
         "| model triangles | size, quality | bundle | RMSE | mean | gather faces / confined / shading points | Mitsuba at equal RMSE | ratio |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        err = f"{r['rmse']:.2e}" if r["resolved"] else f"< {r['floor']:.1e} (noise)"
        ratio = r["mitsuba_eq"] / r["t"]
        rtxt = f"{ratio:.1f}×" if ratio >= 0.5 else f"1/{1 / ratio:.0f}×"
        L.append(f"| {r['tris']:,} | {r['size']}², {r['quality']} | {r['t']:.1f} s | {err} | {r['mean']:+.2%} | "
                 f"{r['faces']:,} / {r['confined']:,} / {r['points']:,} | ≈{r['spp_eq']:,.0f} spp, ≈{r['mitsuba_eq']:.1f} s | {rtxt} |")
    if pillars:
        t0 = pillars[0]["t"]
        L += ["", "**The pillars subdivided 4^k at two bounces** (256², default; `bench/make_pillars.py`, "
              "every triangle split into 4^k; flat faces merge back, so the image should not change): time "
              "against k = 0, and the image's RMS and largest difference from k = 0's.", "",
              "| k | triangles | bundle | of k = 0 | BSP build | gather faces (sampled) | RMS vs k = 0 (of the mean) | max |",
              "|---|---|---|---|---|---|---|---|"]
        for r in pillars:
            L.append(f"| {r['k']} | {r['tris']:,} | {r['t']:.1f} s | {r['t'] / t0:.2f}× | {r['bsp']:.2f} s | "
                     f"{r['faces']:,} ({r['sampled']:,}) | {r['diff']:.1e} | {r['max']:.1e} |")
    if nef:
        ratio = nef["mitsuba_eq"] / nef["t"]
        rtxt = f"{ratio:.1f}×" if ratio >= 0.5 else f"1/{1 / ratio:.0f}×"
        err = f"{nef['rmse']:.2e}" if nef["rmse"] > 0.5 * nef["floor"] else f"< {nef['floor']:.1e} (noise)"
        L += ["", f"**nefertiti at two bounces** ({nef['tris']:,} triangles, {nef['size']}², default; Mitsuba "
              f"`max_depth` 3 at {a.nefertiti_ref_spp} spp × 2 seeds as the truth): {nef['t']:.1f} s, RMSE {err}, "
              f"mean {nef['mean']:+.2%}; {nef['faces']:,} gather faces, {nef['sampled']:,} of them sampled. "
              f"Mitsuba at equal RMSE ≈{nef['spp_eq']:,.0f} spp, ≈{nef['mitsuba_eq']:.1f} s: {rtxt}."]
    L += ["", "<!-- /gather-scaling -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "gather-scaling", "\n".join(L))


def write_glossy(glossy, a):
    """The "gather-glossy" section: the glossy + mirror scene against a converged Mitsuba image."""
    L = ["<!-- gather-glossy: written by bench/gather_scale.py --glossy; do not edit by hand -->",
         "### The glossy + mirror scene against a converged Mitsuba image (issue 15)", "",
         f"Machine: {machine()}. `scenes/glossy` at 256², default quality; bundle times are medians of "
         f"{a.runs}. The truth is Mitsuba 3 (`{MITSUBA_VARIANT}`, stratified, `max_depth` = bounces + 1) at "
         f"{a.glossy_ref_spp} spp × 2 seeds, the bundle RMSE the bias left after its noise, pixels within 3 px "
         f"of the light seen directly left out; Mitsuba's time at equal RMSE is extrapolated from its noise at "
         f"{a.mitsuba_spp} spp.", "",
         "| bounces | bundle | RMSE | mean | truth's noise | Mitsuba at equal RMSE | ratio |",
         "|---|---|---|---|---|---|---|"]
    for r in glossy:
        err = f"{r['rmse']:.2e}" if r["resolved"] else f"< {r['floor']:.1e} (noise)"
        L.append(f"| {r['bounces']} | {r['t']:.1f} s | {err} | {r['mean']:+.2%} | {r['floor']:.1e} | "
                 f"≈{r['spp_eq']:,.0f} spp, ≈{r['mitsuba_eq']:.0f} s | {r['mitsuba_eq'] / r['t']:.0f}× |")
    L += ["", "<!-- /gather-glossy -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "gather-glossy", "\n".join(L))


if __name__ == "__main__":
    main()

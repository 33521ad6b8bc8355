#!/usr/bin/env python3
"""Direct light on a generated outdoor scene of about 100k triangles (issue 12): a 200 × 200
height field, a level-5 icosphere and three boxes under two sphere lights of very different
size (bench/make_terrain.py), with the ball diffuse and glossy (a rough gold conductor), against
Mitsuba 3 in one run. Writes the "terrain" section of docs/performance.md.

usage: DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 \\
       bench/.venv/bin/python bench/terrain_bench.py [--runs 3] [--ref-spp 4096] [--size 256]

Both renderers read the same Mitsuba XML. The truth is Mitsuba (llvm_ad_rgb, stratified) at
--ref-spp × 2 seeds; the bundle image's RMSE is what is left after the truth's noise (where it
is below that noise, the table says so and the ratio is a lower bound), and Mitsuba's time at
that RMSE is extrapolated from its noise at --mitsuba-spp (RMSE ∝ 1/√spp), as in
bench/gather_scale.py.
"""
import argparse
import os
import subprocess
import sys
import tempfile

from benchlib import MITSUBA_VARIANT, machine, replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from gather_scale import against_mitsuba  # noqa: E402
from light_bench import sized_xml  # noqa: E402

DIFFUSE_BALL = '<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.72"/></bsdf>'
GLOSSY_BALL = ('<bsdf type="roughconductor"><string name="material" value="Au"/>'
               '<float name="alpha" value="0.15"/></bsdf>')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--mitsuba-spp", type=int, default=64)
    ap.add_argument("--size", type=int, default=256)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "bundletrace"], cwd=ROOT, check=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = os.path.join(tmp, "terrain")
        subprocess.run([sys.executable, os.path.join(ROOT, "bench", "make_terrain.py"), folder], check=True,
                       capture_output=True)
        scene = os.path.join(folder, "scene.xml")
        text = open(scene).read()
        assert DIFFUSE_BALL in text
        for name, ball in [("diffuse ball", DIFFUSE_BALL), ("glossy ball (rough gold, α 0.15)", GLOSSY_BALL)]:
            path = os.path.join(folder, f"{len(rows)}.xml")
            with open(path, "w") as f:
                f.write(text.replace(DIFFUSE_BALL, ball))
            # Its own file name: Mitsuba's scenes are cached by path (benchlib.mitsuba_render).
            xml = os.path.join(folder, f"{len(rows)}_{a.size}.xml")
            os.replace(sized_xml(path, a.size, folder), xml)
            r = against_mitsuba(xml, ["--quality", "default"], a.ref_spp, a, tmp)
            rows.append({**r, "name": name})
            print(rows[-1], file=sys.stderr)
    L = ["<!-- terrain: written by bench/terrain_bench.py; do not edit by hand -->",
         "## A generated outdoor scene: height field, ball, boxes, two lights (issue 12)", "",
         f"Machine: {machine()}. `bench/make_terrain.py`: a 200 × 200 height field (80,000 triangles, "
         "smooth), a level-5 icosphere (20,480, smooth), three boxes, lit by two sphere lights of "
         "very different size (radius 1.2 and 0.08, the small one at 50–90× the radiance); direct light only. "
         f"{a.size}², default quality; bundle times are medians of {a.runs} in one run and include loading "
         f"and the BSP build. The truth is Mitsuba 3 (`{MITSUBA_VARIANT}`, stratified) at {a.ref_spp} spp × 2 "
         f"seeds; its time at equal RMSE is extrapolated from its noise at {a.mitsuba_spp} spp.", "",
         "| ball | triangles | bundle | RMSE | mean | shading points | Mitsuba at equal RMSE | ratio |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        resolved = r["resolved"]
        err = f"{r['rmse']:.2e}" if resolved else f"< {r['floor']:.1e} (the truth's noise)"
        ratio = r["mitsuba_eq"] / r["t"]
        rtxt = f"{ratio:.1f}×" if ratio >= 0.5 else f"1/{1 / ratio:.0f}×"
        rtxt = rtxt if resolved else "≥ " + rtxt
        L.append(f"| {r['name']} | {r['tris']:,} | {r['t']:.1f} s | {err} | {r['mean']:+.2%} | {r['light_points']:,} | "
                 f"≈{r['spp_eq']:,.0f} spp, ≈{r['mitsuba_eq']:.0f} s | {rtxt} |")
    L += ["", "Where the bundle image's error is below the truth's noise, Mitsuba's time is that for the "
          "noise itself, so the ratio is a lower bound.", "", "<!-- /terrain -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "terrain", "\n".join(L))


if __name__ == "__main__":
    main()

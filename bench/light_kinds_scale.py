#!/usr/bin/env python3
"""How the cost of the new light kinds (issue 14) grows: the pillars subdivided 4^k times (the
same surfaces, 302 → 77k triangles), lit by an emitting quad (area light) and a point light,
and the image size, against Mitsuba 3 in one run. Writes the "light-kinds-scaling" section of
docs/performance.md.

usage: bench/.venv/bin/python bench/light_kinds_scale.py [--runs 3] [--max-subdivide 4]

Both renderers read the same OBJ files (bench/make_pillars.py). The surfaces are the same at
every k, so one Mitsuba reference (llvm_ad_rgb, stratified, --ref-spp, two seeds) serves all
of them; the bundle RMSE is the bias left after its noise, and Mitsuba's time at equal RMSE is
extrapolated from its noise at --mitsuba-spp (RMSE ∝ 1/√spp).
"""
import argparse
import os
import statistics
import sys
import tempfile

import numpy as np

from benchlib import (MITSUBA_VARIANT, machine, mitsuba_at_equal_rmse, mitsuba_render, noise_var, read_pfm,
                      replace_section)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import make_pillars  # noqa: E402
from light_bench import render, timed  # noqa: E402

QUAD = [(-0.3, 2.5, -0.3), (0.3, 2.5, -0.3), (0.3, 2.5, 0.3), (-0.3, 2.5, 0.3)]
QUAD_L = (20.0, 17.0, 12.0)
POINT = ((1.2, 2.0, 0.8), (3.0, 3.0, 3.0))


def scenes(folder, k, size):
    """The pillars at subdivision k with the quad and point light: (TOML, XML) paths."""
    toml, count = make_pillars.write_toml(folder, subdivide=k)
    text = open(toml).read()
    text = text[: text.index("[[light]]")]
    text = text.replace("width = 256", f"width = {size}").replace("height = 256", f"height = {size}")
    quad = ", ".join(f"[{x}, {y}, {z}]" for x, y, z in QUAD)
    (px, py, pz), (ir, ig, ib) = POINT
    text += f"""[material.lamp]
type = "diffuse"
reflectance = [0, 0, 0]

[[mesh]]
material = "lamp"
emission = [{QUAD_L[0]}, {QUAD_L[1]}, {QUAD_L[2]}]
positions = [{quad}]
triangles = [[0, 1, 2], [0, 2, 3]]

[[point_light]]
position = [{px}, {py}, {pz}]
intensity = [{ir}, {ig}, {ib}]
"""
    tpath = os.path.join(folder, f"kinds_{size}.toml")
    with open(tpath, "w") as f:
        f.write(text)
    s = make_pillars.layout()
    (ex, ey, ez), _, fov = s["camera"]
    xml = f"""<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="2"/></integrator>
  <sensor type="perspective"><float name="fov" value="{fov}"/><string name="fov_axis" value="x"/>
    <transform name="to_world"><lookat origin="{ex}, {ey}, {ez}" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="stratified"><integer name="sample_count" value="64"/></sampler>
    <film type="hdrfilm"><integer name="width" value="{size}"/><integer name="height" value="{size}"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj"><string name="filename" value="{folder}/floor.obj"/><boolean name="face_normals" value="true"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.7"/></bsdf></shape>
  <shape type="obj"><string name="filename" value="{folder}/pillars.obj"/><boolean name="face_normals" value="true"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.55, 0.5"/></bsdf></shape>
  <shape type="rectangle">
    <transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="2.5"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
    <emitter type="area"><rgb name="radiance" value="{QUAD_L[0]}, {QUAD_L[1]}, {QUAD_L[2]}"/></emitter>
  </shape>
  <emitter type="point"><point name="position" x="{px}" y="{py}" z="{pz}"/><rgb name="intensity" value="{ir}, {ig}, {ib}"/></emitter>
</scene>"""
    xpath = os.path.join(folder, f"kinds_{size}.xml")
    with open(xpath, "w") as f:
        f.write(xml)
    return tpath, xpath, count


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--max-subdivide", type=int, default=4)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--mitsuba-spp", type=int, default=64)
    a = ap.parse_args()
    rows, sizes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        ref = None
        for k in range(a.max_subdivide + 1):
            folder = os.path.join(tmp, f"k{k}")
            toml, xml, count = scenes(folder, k, 256)
            if ref is None:
                refs = [mitsuba_render(xml, a.ref_spp, seed)[1] for seed in (101, 102)]
                ref = (refs[0] + refs[1]) / 2.0
                keep = np.ones(ref.shape, bool)
                v_ref = noise_var(refs[0], refs[1], keep)
            out = os.path.join(tmp, "b.pfm")
            t, s = timed(lambda: render(toml, out, ["--quality", "default"]), a.runs)
            b = read_pfm(out)
            bias2 = float(((b - ref) ** 2).mean()) - v_ref / 2.0
            e = np.sqrt(max(bias2, v_ref / 2.0))
            eq, _, mt = mitsuba_at_equal_rmse(xml, e, a.mitsuba_spp, a.runs, keep)
            rows.append({"k": k, "tris": count, "t": t, "rmse": float(np.sqrt(max(bias2, 0.0))),
                         "resolved": bias2 > 0.25 * v_ref / 2.0, "floor": float(np.sqrt(v_ref / 2.0)),
                         "mean": float((b.mean() - ref.mean()) / ref.mean()),
                         "mitsuba_t": mt, "mitsuba_eq": eq,
                         "points": s["light_bundles"]["shading_points"]})
            print(rows[-1], file=sys.stderr)
        folder = os.path.join(tmp, "k0")
        for size in (128, 256, 512):
            toml, xml, _ = scenes(folder, 0, size)
            out = os.path.join(tmp, "s.pfm")
            t, _ = timed(lambda: render(toml, out, ["--quality", "default"]), a.runs)
            ts = [mitsuba_render(xml, a.mitsuba_spp, 1)[0] for _ in range(a.runs)]
            sizes.append((size, t, statistics.median(ts)))
            print(sizes[-1], file=sys.stderr)
    L = ["<!-- light-kinds-scaling: written by bench/light_kinds_scale.py; do not edit by hand -->",
         "## Cost growth with lights of other kinds (issue 14)", "",
         f"Machine: {machine()}. The pillars subdivided 4^k times (the same surfaces) lit by an "
         "emitting quad (an area light) and a point light, 256², default quality, medians of "
         f"{a.runs} in one run. The truth is Mitsuba 3 (`{MITSUBA_VARIANT}`, stratified) at "
         f"{a.ref_spp} spp × 2 seeds on the same OBJ files; its time at equal RMSE is extrapolated "
         f"from its noise at {a.mitsuba_spp} spp.", "",
         "| k | triangles | bundle | shading points | RMSE | mean | Mitsuba at equal RMSE | ratio |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        err = f"{r['rmse']:.2e}" if r["resolved"] else f"< {r['floor']:.1e} (noise)"
        L.append(f"| {r['k']} | {r['tris']:,} | {r['t']:.2f} s | {r['points']:,} | {err} | {r['mean']:+.2%} | "
                 f"≈{r['mitsuba_eq']:.1f} s | {r['mitsuba_eq'] / r['t']:.0f}× |")
    L += ["", "Image size (k = 0): bundle time against Mitsuba's at "
          f"{a.mitsuba_spp} spp (the same noise per pixel at every size).", "",
          "| size | bundle | Mitsuba, 64 spp |", "|---|---|---|"]
    for size, t, mt in sizes:
        L.append(f"| {size}² | {t:.2f} s | {mt:.2f} s |")
    L += ["", "<!-- /light-kinds-scaling -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "light-kinds-scaling", "\n".join(L))


if __name__ == "__main__":
    main()

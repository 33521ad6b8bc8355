#!/usr/bin/env python3
"""Flat faces as files store them (issue 12, "flat is flat"): the pillars scene turned about an
oblique axis, so that no face is axis-aligned, its triangles cut into 4^k and its OBJ files
written as exporters write coordinates — nine significant digits, six decimals (Blender's OBJ
export), 32-bit floats (binary PLY, glTF) — rendered against the uncut scene. Writes the section
between the "flat" markers of docs/performance.md.

usage: bench/.venv/bin/python bench/flat_bench.py [--runs 3] [--subdivide 5]

Needs numpy (bench/setup_venv.sh). One invocation, one thing after another: for `--quality low`
and `default`, 256², the uncut scene (k = 0, nine digits) and the cut one (k = --subdivide) in
each format, medians of --runs of the whole run's wall time (loading the OBJ files, preparing the
scene — merging flat regions, connectivity, BSP — and rendering), the triangles left after
merging, and the image's RMSE and largest pixel difference against the uncut scene's.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "bundletrace")
sys.path.insert(0, os.path.join(ROOT, "bench"))
import make_pillars  # noqa: E402
from benchlib import machine, read_pfm, replace_section  # noqa: E402

NAMES = {"9g": "nine digits", "6f": "six decimals", "f32": "32-bit floats"}


def run(scene, out, quality):
    """(wall seconds, stats) of one bundletrace run."""
    stats = out + ".json"
    t = time.perf_counter()
    subprocess.run([EXE, "render", scene, "-q", "-o", out, "--stats", stats, "--quality", quality,
                    "--width", "256", "--height", "256"], check=True)
    wall = time.perf_counter() - t
    with open(stats) as f:
        return wall, json.load(f)


def _subdivided(t, k):
    """Triangle `t` cut into 4^k at its edges' midpoints."""
    if k == 0:
        return [t]
    a, b, c = t
    m = lambda p, q: tuple((p[i] + q[i]) / 2 for i in range(3))  # noqa: E731
    ab, bc, ca = m(a, b), m(b, c), m(c, a)
    return [s for u in [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)] for s in _subdivided(u, k - 1)]


def write_cbox(out_dir, k):
    """Mitsuba's Cornell box (scenes/mitsuba_cbox/cbox-rgb.xml and its fragments) with each OBJ
    mesh's triangles cut into 4^k, written with nine digits: (path, triangle count)."""
    src = os.path.join(ROOT, "scenes", "mitsuba_cbox")
    shutil.copytree(os.path.join(src, "fragments"), os.path.join(out_dir, "fragments"))
    shutil.copy(os.path.join(src, "cbox-rgb.xml"), out_dir)
    os.makedirs(os.path.join(out_dir, "meshes"))
    count = 0
    for f in sorted(os.listdir(os.path.join(src, "meshes"))):
        vs, tris = [], []
        for line in open(os.path.join(src, "meshes", f)):
            p = line.split()
            if p and p[0] == "v":
                vs.append(tuple(map(float, p[1:4])))
            elif p and p[0] == "f":
                idx = [int(x.split("/")[0]) - 1 for x in p[1:]]
                tris += [(vs[idx[0]], vs[idx[i]], vs[idx[i + 1]]) for i in range(1, len(idx) - 1)]
        with open(os.path.join(out_dir, "meshes", f), "w") as o:
            n = 0
            for t in tris:
                for s in _subdivided(t, k):
                    for p in s:
                        o.write("v %.9g %.9g %.9g\n" % p)
                    o.write(f"f {n + 1} {n + 2} {n + 3}\n")
                    n += 3
            count += n // 3
    return os.path.join(out_dir, "cbox-rgb.xml"), count


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--subdivide", type=int, default=5)
    a = ap.parse_args()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        # (name, k, digits, group): each group's k = 0 scene is the others' reference image.
        scenes = [("uncut", 0, "9g", "pillars")] + [(d, a.subdivide, d, "pillars") for d in NAMES]
        scenes += [("holes uncut", 0, "9g", "holes"), ("holes", a.subdivide, "9g", "holes")]
        scenes += [("cbox uncut", 0, "9g", "cbox"), ("cbox", a.subdivide, "9g", "cbox")]
        paths = {}
        for name, k, digits, group in scenes:
            d = os.path.join(tmp, name.replace(" ", "_"))
            paths[name] = (write_cbox(d, k) if group == "cbox" else
                           make_pillars.write_toml(d, 5, k, turn=True, digits=digits, holes=group == "holes"))
        for q in ["low", "default"]:
            base = None
            for name, k, digits, group in scenes:
                toml, count = paths[name]
                out = os.path.join(tmp, f"{name}_{q}.pfm")
                rs = [run(toml, out, q) for _ in range(a.runs)]
                wall = statistics.median(r[0] for r in rs)
                s = rs[-1][1]
                im = read_pfm(out)
                if k == 0:
                    base = im
                rows[(q, name)] = {
                    "k": k, "digits": digits, "group": group, "triangles": count, "wall": wall,
                    "load": s["time_s"]["load"], "prepare": s["time_s"]["bsp"],
                    "merged": s["remesh"]["triangles_out"], "rmse": float(np.sqrt(((im - base) ** 2).mean())),
                    "max": float(np.abs(im - base).max()), "mean": float(im.mean()),
                }
                print(q, name, count, f"{wall:.2f} s", rows[(q, name)]["merged"], file=sys.stderr)
    write_section(rows, a)


def write_section(rows, a):
    L = ["<!-- flat: written by bench/flat_bench.py; do not edit by hand -->",
         "## Flat faces as files store them (issue 12)", "",
         f"Machine: {machine()}. `bench/flat_bench.py`: the pillars scene (302 triangles) turned 25° about "
         "the axis (1, 2, 3), so that no face is axis-aligned, camera and lights with it; cut into "
         f"4^{a.subdivide} triangles per triangle and written as exporters write coordinates. \"Floor with "
         "holes\": the pillars pass through square holes in the floor instead of standing on it (a "
         "floor of 192 triangles that merges to one polygon with 25 holes). \"Mitsuba's Cornell box\": "
         "`scenes/mitsuba_cbox/cbox-rgb.xml` as Mitsuba ships it (38 triangles), its OBJ meshes cut and "
         "written with nine digits. 256², "
         f"medians of {a.runs} runs of the whole run (loading the OBJ files, preparing the scene, "
         "rendering); differences against the uncut scene's image (of the same floor) at the same quality.", ""]
    for q in ["low", "default"]:
        L += [f"`--quality {q}`:", "",
              "| scene | coordinates | triangles | after merging | load (s) | preparation (s) | time (s) | × uncut | RMSE | largest difference |",
              "|---|---|---|---|---|---|---|---|---|---|"]
        for name in ["uncut"] + list(NAMES) + ["holes uncut", "holes", "cbox uncut", "cbox"]:
            r = rows[(q, name)]
            base = rows[(q, {"pillars": "uncut", "holes": "holes uncut", "cbox": "cbox uncut"}[r["group"]])]
            label = {"pillars": "", "holes": "floor with holes, ", "cbox": "Mitsuba's Cornell box, "}[r["group"]]
            label += "uncut" if r["k"] == 0 else f"cut 4^{r['k']}"
            L.append(f"| {label} | {NAMES[r['digits']]} | {r['triangles']:,} | {r['merged']:,} | {r['load']:.2f} | "
                     f"{r['prepare']:.2f} | {r['wall']:.2f} | {r['wall'] / base['wall']:.1f}× | {r['rmse']:.1e} | "
                     f"{r['max']:.1e} |")
        L.append("")
    L += ["Nine digits and 32-bit floats keep every corner within 1e-7 of its face (relative), six decimals "
          "within 5e-7 (absolute): the merged faces are the uncut ones to that, and the differences are where "
          "the rounded corners move an edge or a shading point.", "", "<!-- /flat -->", ""]
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "flat", "\n".join(L))


if __name__ == "__main__":
    main()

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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--subdivide", type=int, default=5)
    a = ap.parse_args()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        scenes = [("uncut", 0, "9g", False)] + [(d, a.subdivide, d, False) for d in NAMES]
        scenes += [("holes uncut", 0, "9g", True), ("holes", a.subdivide, "9g", True)]
        paths = {}
        for name, k, digits, holes in scenes:
            paths[name] = make_pillars.write_toml(os.path.join(tmp, name.replace(" ", "_")), 5, k, turn=True,
                                                  digits=digits, holes=holes)
        for q in ["low", "default"]:
            base = None
            for name, k, digits, holes in scenes:
                toml, count = paths[name]
                out = os.path.join(tmp, f"{name}_{q}.pfm")
                rs = [run(toml, out, q) for _ in range(a.runs)]
                wall = statistics.median(r[0] for r in rs)
                s = rs[-1][1]
                im = read_pfm(out)
                if k == 0:
                    base = im
                rows[(q, name)] = {
                    "k": k, "digits": digits, "holes": holes, "triangles": count, "wall": wall,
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
         "floor of 192 triangles that merges to one polygon with 25 holes). 256², "
         f"medians of {a.runs} runs of the whole run (loading the OBJ files, preparing the scene, "
         "rendering); differences against the uncut scene's image (of the same floor) at the same quality.", ""]
    for q in ["low", "default"]:
        L += [f"`--quality {q}`:", "",
              "| scene | coordinates | triangles | after merging | load (s) | preparation (s) | time (s) | × uncut | RMSE | largest difference |",
              "|---|---|---|---|---|---|---|---|---|---|"]
        for name in ["uncut"] + list(NAMES) + ["holes uncut", "holes"]:
            r = rows[(q, name)]
            base = rows[(q, "holes uncut" if r["holes"] else "uncut")]
            label = ("floor with holes, " if r["holes"] else "") + ("uncut" if r["k"] == 0 else f"cut 4^{r['k']}")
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

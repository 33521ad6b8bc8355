#!/usr/bin/env python3
"""Benchmark the camera bundles (issue 3): the bundle integrator's exact albedo AOV against the
reference path tracer's stochastic albedo, at 512x512, and write the table into
docs/performance.md (the section between the "camera-bundles" markers).

usage: python3 bench/camera_bench.py [--runs 3] [--max-spp 1024] [--size 512]

Needs only the Python standard library and a Rust toolchain. For each scene:
  * the bundle integrator renders `--aov albedo` (median time over --runs runs); that image is
    exact up to float32 storage, and is taken as the reference;
  * the path tracer renders the same AOV at 1, 2, 4, ... spp (median over --runs runs each),
    and its RMSE against the exact image is measured over every pixel (both see lights black);
  * the table gives the oracle's time to reach RMSE 1e-3 and 1e-2, beside the bundle time.
All runs happen in this one invocation, one after another, on the same machine.
"""
import argparse
import array
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

from benchlib import machine, replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "bundletrace")


def read_pfm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    w, h = map(int, parts[1].split())
    vals = array.array("f")
    vals.frombytes(parts[3][: w * h * 12])
    if sys.byteorder != "little":
        vals.byteswap()
    return w, h, vals


def render(scene, out, args):
    stats = out + ".json"
    cmd = [EXE, "render", scene, "-q", "-o", out, "--stats", stats] + args
    subprocess.run(cmd, check=True)
    with open(stats) as f:
        s = json.load(f)
    return s["time_s"]["render"] + s["time_s"].get("load", 0.0), s


def rmse(a, b):
    s = sum((x - y) * (x - y) for x, y in zip(a, b))
    return math.sqrt(s / max(len(a), 1))


def terrain_scene(tmp, n=220, boxes=6):
    """A displaced grid with boxes on it: about 100,000 triangles."""
    obj = os.path.join(tmp, "terrain.obj")
    with open(obj, "w") as f:
        for j in range(n + 1):
            for i in range(n + 1):
                x, z = -1 + 2 * i / n, -1 + 2 * j / n
                y = 0.08 * math.sin(5 * x) * math.cos(4 * z) + 0.03 * math.sin(17 * x + 3 * z)
                f.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for j in range(n):
            for i in range(n):
                a = j * (n + 1) + i + 1
                b, c, d = a + 1, a + n + 2, a + n + 1
                f.write(f"f {a} {d} {c}\nf {a} {c} {b}\n")
    box_obj = os.path.join(tmp, "boxes.obj")
    with open(box_obj, "w") as f:
        k = 0
        for bi in range(boxes):
            for bj in range(boxes):
                cx, cz, s = -0.8 + 1.6 * bi / (boxes - 1), -0.8 + 1.6 * bj / (boxes - 1), 0.05
                y0, y1 = 0.1, 0.1 + 0.1 * (1 + (bi + bj) % 3)
                for (x, y, z) in [(cx - s, y0, cz - s), (cx + s, y0, cz - s), (cx + s, y0, cz + s), (cx - s, y0, cz + s),
                                  (cx - s, y1, cz - s), (cx + s, y1, cz - s), (cx + s, y1, cz + s), (cx - s, y1, cz + s)]:
                    f.write(f"v {x} {y} {z}\n")
                o = 8 * k + 1
                for q in [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]:
                    a, b, c, d = (o + t for t in q)
                    f.write(f"f {a} {b} {c}\nf {a} {c} {d}\n")
                k += 1
    toml = os.path.join(tmp, "terrain.toml")
    with open(toml, "w") as f:
        f.write("""[camera]
position = [0.0, 1.2, 2.0]
look_at = [0, 0, 0]
fov = 60
width = 512
height = 512
[material.ground]
type = "diffuse"
reflectance = [0.6, 0.6, 0.6]
[material.box]
type = "diffuse"
reflectance = [0.8, 0.3, 0.2]
[[mesh]]
file = "terrain.obj"
material = "ground"
[[mesh]]
file = "boxes.obj"
material = "box"
[[light]]
center = [0.5, 2.0, 0.5]
radius = 0.1
radiance = [50, 50, 50]
""")
    return toml


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--max-spp", type=int, default=1024)
    ap.add_argument("--size", type=int, default=512)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    size = ["--width", str(a.size), "--height", str(a.size)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        scenes = [
            ("cornell", os.path.join(ROOT, "scenes", "cornell", "scene.xml")),
            ("box_in_box", os.path.join(ROOT, "scenes", "box_in_box", "scene.xml")),
            ("terrain (generated)", terrain_scene(tmp)),
        ]
        for name, scene in scenes:
            exact = os.path.join(tmp, "exact.pfm")
            times, stats = [], None
            for _ in range(a.runs):
                t, stats = render(scene, exact, ["--integrator", "bundle", "--aov", "albedo"] + size)
                times.append(t)
            t_bundle = statistics.median(times)
            _, _, ex = read_pfm(exact)
            curve = []
            spp = 1
            while spp <= a.max_spp:
                out = os.path.join(tmp, "oracle.pfm")
                ts = []
                for _ in range(a.runs if spp <= 64 else 1):
                    t, _ = render(scene, out, ["--integrator", "reference", "--aov", "albedo", "--spp", str(spp)] + size)
                    ts.append(t)
                _, _, im = read_pfm(out)
                curve.append((spp, statistics.median(ts), rmse(im, ex)))
                print(name, curve[-1], file=sys.stderr)
                if curve[-1][2] < 1e-3:
                    break
                spp *= 2

            def time_to(target):
                for s, t, e in curve:
                    if e <= target:
                        return s, t
                return None

            rows.append((name, stats, t_bundle, curve, time_to(1e-2), time_to(1e-3)))
    write_table(rows, a)


def write_table(rows, a):
    lines = [
        "<!-- camera-bundles: written by bench/camera_bench.py; do not edit by hand -->",
        "## Camera bundles: exact albedo against the path tracer (issue 3)",
        "",
        f"{a.size}×{a.size}, `--aov albedo`, on {machine()}, all runs in one invocation; "
        f"times are medians of {a.runs} runs (1 run above 64 spp) and include scene loading and, for the bundle "
        "integrator, the BSP build. The bundle image is exact (float32; light silhouettes are 64-gons), so it is "
        "the reference: the path tracer's RMSE is measured against it over every pixel.",
        "",
        "| scene | triangles | BSP fragments | confined bundles | bundle time (s) | of which BSP build (s) | oracle 1 spp (s) | oracle RMSE at 1 spp | oracle to RMSE 1e-2 | oracle to RMSE 1e-3 | speed-up at 1e-3 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, stats, tb, curve, t2, t3 in rows:
        s1, t1, e1 = curve[0]
        fmt = lambda r: f"{r[0]} spp, {r[1]:.2f} s" if r else f"not reached by {curve[-1][0]} spp (RMSE {curve[-1][2]:.1e})"
        speed = f"{t3[1] / tb:.1f}×" if t3 else f"> {curve[-1][1] / tb:.1f}×"
        lines.append(
            f"| {name} | {stats['triangles']} | {stats['bsp']['fragments']} | {stats['camera_bundles']['confined']} | "
            f"{tb:.2f} | {stats['time_s']['bsp']:.2f} | {t1:.2f} | {e1:.1e} | {fmt(t2)} | {fmt(t3)} | {speed} |"
        )
    lines += ["", "Oracle RMSE by samples per pixel:", ""]
    for name, _, tb, curve, _, _ in rows:
        lines.append(f"* {name}: " + ", ".join(f"{s} spp {e:.1e} ({t:.2f} s)" for s, t, e in curve))
    lines += ["", "<!-- /camera-bundles -->"]
    path = os.path.join(ROOT, "docs", "performance.md")
    replace_section(path, "camera-bundles", "\n".join(lines) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()

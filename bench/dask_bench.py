#!/usr/bin/env python3
"""Benchmark bundletrace.distributed (issue 16): one image rendered by two Dask worker
processes of one thread each against one process with two threads, on this machine, side by
side in one invocation. Writes the "distributed" section of docs/performance.md.

usage: bench/.venv/bin/python bench/dask_bench.py [--runs 3] [--sizes 512,2048]

Needs the bundletrace package with its dask extra in the interpreter that runs it
(`bench/.venv/bin/pip install './crates/python[dask]'`). For each scene (Cornell, pillars) and
size: the single-process time (bt.render, 2 threads; the scene's BSP tree built inside, as a
worker builds its own) and the Dask time (a LocalCluster of 2 worker processes x 1 thread,
started before the clock; the clock covers sending the scene, every tile and stitching), the
overhead (Dask / single - 1), the bytes sent with the scene (once per worker), and whether
the two images are bit-identical. Medians of --runs.
"""
import argparse
import os
import pickle
import statistics
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from benchlib import machine, replace_section  # noqa: E402

import bundletrace as bt  # noqa: E402
from bundletrace import distributed  # noqa: E402


def scene_at(name, size):
    s = bt.load_scene(os.path.join(ROOT, "scenes", name, "scene.xml"))
    if name == "cornell":
        s.set_camera([278, 273, -800], [278, 273, -799], fov=39.3076, width=size, height=size)
    else:
        s.set_camera([0, 4.7, 8], [0, 0, 0], fov=55, width=size, height=size)
    return s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="512,2048")
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    sizes = [int(x) for x in a.sizes.split(",")]
    rows = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            for name in ["cornell", "pillars"]:
                for size in sizes:
                    tile = 128 if size <= 512 else 256
                    singles, dasks, same, sent, tasks = [], [], True, 0, 0
                    for _ in range(a.runs):
                        # A fresh scene each run: its BSP tree is built inside the timed render.
                        s = scene_at(name, size)
                        t = time.perf_counter()
                        one = bt.render(s, threads=2)
                        singles.append(time.perf_counter() - t)
                        s = scene_at(name, size)
                        info = {}
                        t = time.perf_counter()
                        many = distributed.render_tiles(client, s, tile=tile, stats=info, threads=1)
                        dasks.append(time.perf_counter() - t)
                        same &= bool(np.array_equal(one, many))
                        sent, tasks = info["scene_bytes_sent"], info["tasks"]
                    t1, td = statistics.median(singles), statistics.median(dasks)
                    rows.append(dict(scene=name, size=size, tile=tile, tasks=tasks, single=t1,
                                     dask=td, overhead=td / t1 - 1, sent=sent,
                                     scene_bytes=len(pickle.dumps(scene_at(name, 8))), same=same))
                    print(rows[-1], file=sys.stderr)
    L = [
        "<!-- distributed: written by bench/dask_bench.py; do not edit by hand -->",
        "## Distributed: tiles on Dask (issue 16)",
        "",
        f"On {machine()}: one image rendered by `bundletrace.distributed.render_tiles` on a Dask "
        "`LocalCluster` of 2 worker processes with 1 thread each, against `bt.render` in one process with "
        f"2 threads; medians of {a.runs} runs, one invocation. The Dask time covers sending the scene "
        "(once per worker), every tile (each worker builds its BSP tree on its first tile) and stitching; the "
        "cluster is started before the clock.",
        "",
        "| scene | size | tasks (tiles of tile², the last two per worker quartered) | one process, 2 threads | Dask, 2 × 1 thread | overhead | scene sent | bit-identical |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        L.append(f"| {r['scene']} | {r['size']}² | {r['tasks']} ({r['tile']}²) | {r['single']:.2f} s | "
                 f"{r['dask']:.2f} s | {r['overhead']:+.1%} | {r['sent']:,} bytes ({r['sent'] // max(r['scene_bytes'], 1)} × "
                 f"{r['scene_bytes']:,}) | {'yes' if r['same'] else '**no**'} |")
    L += ["", "<!-- /distributed -->"]
    path = os.path.join(ROOT, "docs", "performance.md")
    replace_section(path, "distributed", "\n".join(L) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()

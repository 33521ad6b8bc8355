#!/usr/bin/env python3
"""Render a Mitsuba 3 XML scene with Mitsuba itself (for comparisons in bench/).

usage: mitsuba_render.py SCENE.xml OUT.exr [--spp N] [--variant V]
Prints the render time in seconds on the last line. Uses scalar_rgb unless --variant is
given: on this machine the llvm_ad_rgb variant aborts inside LLVM's code generator
("Cannot select: fmaximum") on the first render, and an abort cannot be caught here.
"""
import argparse
import sys
import time

import mitsuba as mi


def pick_variant(requested):
    for v in [requested or "scalar_rgb"]:
        try:
            mi.set_variant(v)
            mi.load_dict({"type": "scene"})
            return v
        except Exception:  # noqa: BLE001 - a variant that cannot start is skipped
            continue
    sys.exit("no usable Mitsuba variant")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--variant")
    a = ap.parse_args()
    v = pick_variant(a.variant)
    scene = mi.load_file(a.scene)
    t = time.perf_counter()
    img = mi.render(scene, spp=a.spp)
    mi.Bitmap(img).write(a.out)
    dt = time.perf_counter() - t
    print(f"variant {v}")
    print(f"{dt:.3f}")


if __name__ == "__main__":
    main()

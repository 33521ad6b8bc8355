#!/usr/bin/env python3
"""Compare two linear EXR renders of the same scene (e.g. ours against Mitsuba 3).

usage: compare_exr.py A.exr B.exr [--block K]
Prints per-channel means, the relative difference of the means, the relative RMSE, and the
same after averaging K×K blocks (which averages Monte Carlo noise away, leaving bias).
Needs mitsuba (for EXR reading) and numpy.
"""
import argparse

import mitsuba as mi
import numpy as np


def load(p):
    return np.array(mi.Bitmap(p).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32), dtype=np.float64)


def blocks(img, k):
    h, w, c = img.shape
    h2, w2 = h // k * k, w // k * k
    return img[:h2, :w2].reshape(h2 // k, k, w2 // k, k, c).mean(axis=(1, 3))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--block", type=int, default=8)
    a = ap.parse_args()
    mi.set_variant("scalar_rgb")
    x, y = load(a.a), load(a.b)
    print("mean A", x.mean(axis=(0, 1)), "mean B", y.mean(axis=(0, 1)))
    print("relative difference of means", (x.mean() - y.mean()) / y.mean())
    print("relative RMSE", np.sqrt(((x - y) ** 2).mean()) / y.mean())
    bx, by = blocks(x, a.block), blocks(y, a.block)
    print(f"{a.block}x{a.block} block relative RMSE", np.sqrt(((bx - by) ** 2).mean()) / by.mean())
    print(f"{a.block}x{a.block} block max relative error", (np.abs(bx - by) / np.maximum(by, 1e-3 * by.mean())).max())


if __name__ == "__main__":
    mi.set_variant("scalar_rgb")
    main()

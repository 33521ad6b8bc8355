#!/usr/bin/env python3
"""Writes crates/scene/src/cie_tables.rs: the CIE 1931 2° colour-matching functions and the D65
illuminant as Mitsuba 3 evaluates them (its `cie1931_xyz`, `cie_d65`, linear between samples
every 5 nm from 360 to 830 nm), and its XYZ → linear sRGB matrix, so that
`scene::spectrum::to_srgb` converts wavelength:value lists as Mitsuba's RGB variants do.
Checks that linear interpolation of the 5 nm samples reproduces Mitsuba's functions.

usage: DRJIT_LIBLLVM_PATH=... bench/.venv/bin/python bench/gen_cie.py
"""
import os
import random

import mitsuba as mi

mi.set_variant("scalar_rgb")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
lo, hi, step = float(mi.MI_CIE_MIN), float(mi.MI_CIE_MAX), 5.0
n = int(round((hi - lo) / step)) + 1
ws = [lo + k * step for k in range(n)]
xyz = [[float(c) for c in mi.cie1931_xyz(w)] for w in ws]
d65 = [float(mi.cie_d65(w)) for w in ws]


def interp(table, w):
    t = (w - lo) / step
    k = min(int(t), n - 2)
    f = t - k
    if isinstance(table[0], list):
        return [table[k][i] * (1 - f) + table[k + 1][i] * f for i in range(3)]
    return table[k] * (1 - f) + table[k + 1] * f


random.seed(1)
worst = 0.0
for _ in range(2000):
    w = random.uniform(lo, hi)
    a, b = interp(xyz, w), [float(c) for c in mi.cie1931_xyz(w)]
    worst = max(worst, max(abs(p - q) for p, q in zip(a, b)), abs(interp(d65, w) - float(mi.cie_d65(w))))
assert worst < 1e-5, worst
m = [[float(c) for c in mi.xyz_to_srgb(mi.Color3f(*e))] for e in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
with open(os.path.join(ROOT, "crates", "scene", "src", "cie_tables.rs"), "w") as f:
    f.write("//! CIE 1931 2° colour matching and D65 as Mitsuba 3 evaluates them, every 5 nm from\n")
    f.write(f"//! {lo:.0f} to {hi:.0f} nm (linear between samples: largest difference to Mitsuba's functions {worst:.1e}).\n")
    f.write("//! Written by bench/gen_cie.py from Mitsuba's own `cie1931_xyz`, `cie_d65` and `xyz_to_srgb`.\n\n")
    f.write(f"/// First wavelength, nm.\npub const MIN: f64 = {lo!r};\n/// Last wavelength, nm.\npub const MAX: f64 = {hi!r};\n")
    f.write(f"/// Spacing, nm.\npub const STEP: f64 = {step!r};\n")
    f.write(f"/// Mitsuba's MI_CIE_Y_NORMALIZATION: 1 / ∫ ȳ dλ, the factor of every integral.\n"
            f"pub const Y_NORMALIZATION: f64 = {float(mi.MI_CIE_Y_NORMALIZATION)!r};\n\n")
    f.write(f"/// x̄, ȳ, z̄ at MIN + k·STEP.\npub const XYZ: [[f64; 3]; {n}] = [\n")
    for r in xyz:
        f.write(f"    [{r[0]!r}, {r[1]!r}, {r[2]!r}],\n")
    f.write("];\n\n")
    f.write(f"/// The D65 illuminant at MIN + k·STEP (Mitsuba's normalisation).\npub const D65: [f64; {n}] = [\n")
    for k in range(0, n, 6):
        f.write("    " + " ".join(f"{v!r}," for v in d65[k:k + 6]) + "\n")
    f.write("];\n\n")
    f.write("/// XYZ → linear sRGB, by column: the images of X, Y and Z.\n")
    f.write(f"pub const XYZ_TO_SRGB_COLUMNS: [[f64; 3]; 3] = [\n")
    for c in m:
        f.write(f"    [{c[0]!r}, {c[1]!r}, {c[2]!r}],\n")
    f.write("];\n")
print("max interpolation difference", worst)

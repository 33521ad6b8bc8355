#!/usr/bin/env python3
"""The oracle (reference path tracer) against Mitsuba 3's stratified sampler where pixel
sampling is hardest: the silhouette of a small, bright light in view (scenes/small_light,
radiance 200). Writes the "near lights" section of docs/validation.md.

usage: bench/.venv/bin/python bench/oracle_near_lights.py [--spp 64] [--seeds 5]
Needs bench/setup_venv.sh (mitsuba, numpy) and Mitsuba's LLVM variant: `apt-get install -y
libllvm19` (the script sets DRJIT_LIBLLVM_PATH). The truth is Mitsuba `llvm_ad_rgb` with the
stratified sampler at 32 passes of 1024 samples per pixel (32768 spp). Pixels are classed by
the truth: *full* (the pixel sees only the light), the *silhouette* (not full, within one
pixel of a pixel that sees the light), and *3 px away* (at least three pixels from both).
Errors are RMSEs of the 64-spp images against the truth, medians over the seeds.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

from benchlib import MITSUBA_VARIANT, machine, mitsuba_render, read_pfm, replace_section  # noqa: E402

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
XML = os.path.join(ROOT, "scenes", "small_light", "scene.xml")


def dilate(mask, r):
    out = mask.copy()
    h, w = mask.shape
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            sh = np.zeros_like(mask)
            sh[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] = \
                mask[max(-dy, 0):h + min(-dy, 0), max(-dx, 0):w + min(-dx, 0)]
            out |= sh
    return out


def rmse(a, b, m):
    return float(np.sqrt(((a - b)[m] ** 2).mean()))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--before-label", default="before",
                    help="what to call --before in the table (a commit)")
    ap.add_argument("--before", help="another bundletrace binary (an older build) to measure "
                    "beside this one, e.g. the oracle before the jittered grid")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "bundletrace")
    t = time.perf_counter()
    passes = 32
    truth = sum(mitsuba_render(XML, 1024, 1000 + k)[1] for k in range(passes)) / passes
    print(f"truth: {time.perf_counter() - t:.1f} s", file=sys.stderr)
    lum = truth.mean(axis=2)
    full = lum >= 0.999 * 200.0
    touched = dilate(lum > 15.0, 1)  # the floor under the light reaches about 10
    sil = touched & ~full
    far = ~dilate(touched, 2)
    rows = {"oracle": [], "mitsuba": [], "before": []}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(a.seeds):
            out = os.path.join(tmp, f"ours_{seed}.pfm")
            subprocess.run([exe, "render", XML, "--integrator", "reference", "--spp", str(a.spp),
                            "--seed", str(seed), "-q", "-o", out], check=True)
            ours = read_pfm(out)
            theirs = mitsuba_render(XML, a.spp, seed)[1]
            imgs = [("oracle", ours), ("mitsuba", theirs)]
            if a.before:
                subprocess.run([a.before, "render", XML, "--integrator", "reference", "--spp",
                                str(a.spp), "--seed", str(seed), "-q", "-o", out], check=True)
                imgs.append(("before", read_pfm(out)))
            for name, img in imgs:
                rows[name].append((rmse(img, truth, sil), rmse(img, truth, far),
                                   float(np.abs(img - truth)[sil].max())))
        bundle = os.path.join(tmp, "bundle.pfm")
        subprocess.run([exe, "render", XML, "-q", "-o", bundle], check=True)
        b = read_pfm(bundle)
        b_sil, b_far = rmse(b, truth, sil), rmse(b, truth, far)
    med = {k: np.median(np.array(v), axis=0) for k, v in rows.items() if v}
    for k, v in med.items():
        print(k, v, file=sys.stderr)
    ratio = med["oracle"][0] / med["mitsuba"][0]
    section = (
        "<!-- near-lights: written by bench/oracle_near_lights.py; do not edit by hand -->\n"
        "## Near lights: the silhouette of a light in view\n\n"
        f"`scenes/small_light` (128×128, a sphere light of radiance 200 in view, direct light), "
        f"{a.spp} samples per pixel, {a.seeds} seeds each, in one run on {machine()}. Truth: "
        f"Mitsuba {mi.__version__} `{MITSUBA_VARIANT}`, stratified sampler, {passes}×1024 spp. "
        f"Silhouette: {int(sil.sum())} pixels that see the light in part (or lie within a pixel of "
        f"it); 3 px away: {int(far.sum())} pixels. RMSE against the truth, median over the seeds.\n\n"
        "| | silhouette RMSE | silhouette max error | 3 px away RMSE |\n|---|---|---|---|\n"
        f"| oracle, stratified (a jittered grid per dimension) | {med['oracle'][0]:.4f} | {med['oracle'][2]:.3f} | {med['oracle'][1]:.5f} |\n"
        f"| Mitsuba 3, `stratified` | {med['mitsuba'][0]:.4f} | {med['mitsuba'][2]:.3f} | {med['mitsuba'][1]:.5f} |\n"
        + (f"| oracle before (`{a.before_label}`) | {med['before'][0]:.4f} | {med['before'][2]:.3f} | {med['before'][1]:.5f} |\n"
           if a.before else "")
        + f"| bundle integrator (exact, noise-free) | {b_sil:.4f} | — | {b_far:.5f} |\n\n"
        f"Oracle / Mitsuba on the silhouette: **{ratio:.2f}×** (the target is at most 2×). "
        "`crates/reference/tests/stratification.rs` checks the variance of two "
        "seeds' difference against the exact jittered-grid variance and the mean over 48 seeds "
        "against a brute-force integral of the light's pixel coverage. The bundle integrator's "
        "rows are the truth's own noise plus its finite-sum shading error.\n"
        "<!-- /near-lights -->\n")
    replace_section(os.path.join(ROOT, "docs", "validation.md"), "near-lights", section)
    print("wrote docs/validation.md", file=sys.stderr)


if __name__ == "__main__":
    main()

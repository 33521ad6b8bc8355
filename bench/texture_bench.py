#!/usr/bin/env python3
"""Textured surfaces (issue 17): what textures cost and how the exact footprint filtering
compares. Writes the section between the "textures" markers of docs/performance.md, the
gallery's checkerboard images (docs/images/checker_*.png) and, with --refs, the Mitsuba
renders the tests compare with (scenes/textures/mitsuba_d1.exr, mitsuba_d2.exr).

usage: bench/.venv/bin/python bench/texture_bench.py [--runs 3] [--refs]

Everything runs in this one invocation, one after the other, on one machine:

  * scenes/textures/textured.xml (bitmaps, checkerboards, a textured rough conductor) at
    320 × 240, direct light: the truth is Mitsuba (`llvm_ad_rgb`, stratified) at 16,384 spp
    with two seeds; the bundle integrator's time (median of --runs) and RMSE against it, and
    Mitsuba's time at equal RMSE (RMSE ∝ 1/√spp from two seeds at 64 spp);
  * the same scene with every texture replaced by a constant colour: the bundle time, so the
    ratio is what texturing costs;
  * scenes/textures/checker_horizon.xml at 192 × 108: the bundle image against the reference
    path tracer at 4,096 spp (two seeds): the largest per-pixel error in % of the checkers'
    contrast, beside the reference's own;
  * with --refs: Mitsuba at 16,384 spp, 160 × 120, one and two bounces, stored as EXR.
"""
import argparse
import os
import re
import statistics
import sys
import tempfile

import numpy as np

from benchlib import MITSUBA_VARIANT, machine, mitsuba_render, mitsuba_at_equal_rmse, noise_var, read_pfm, replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from light_bench import render, timed  # noqa: E402

TEX = os.path.join(ROOT, "scenes", "textures")


def sized(xml, w, h, tmp, name, depth=None, plain=False):
    """A copy of `xml` beside it (so that its files resolve) with a w × h film, optionally
    another max_depth, optionally with every texture replaced by a constant colour."""
    t = open(xml).read()
    t = re.sub(r'name="width" value="\d+"', f'name="width" value="{w}"', t)
    t = re.sub(r'name="height" value="\d+"', f'name="height" value="{h}"', t)
    if depth is not None:
        t = re.sub(r'name="max_depth" value="\d+"', f'name="max_depth" value="{depth}"', t)
    if plain:
        t = re.sub(r'<ref name="(\w+)" id="stripes"/>', r'<rgb name="\1" value="0.45, 0.35, 0.5"/>', t)
        t = re.sub(r'<texture type="\w+" name="(\w+)">.*?</texture>', r'<rgb name="\1" value="0.5, 0.3, 0.4"/>', t, flags=re.S)
    path = os.path.join(TEX, f".bench_{name}.xml")
    with open(path, "w") as f:
        f.write(t)
    return path


def write_exr(path, img):
    import mitsuba as mi

    mi.set_variant(MITSUBA_VARIANT)
    mi.Bitmap(np.ascontiguousarray(img[:, :, :3].astype(np.float32))).write(path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--refs", action="store_true")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    made = []
    xml = os.path.join(TEX, "textured.xml")
    if a.refs:
        for depth, name in [(2, "mitsuba_d1.exr"), (3, "mitsuba_d2.exr")]:
            f = sized(xml, 160, 120, tmp, f"ref{depth}", depth)
            made.append(f)
            imgs = [mitsuba_render(f, 8192, seed)[1] for seed in (11, 12)]
            write_exr(os.path.join(TEX, name), (imgs[0] + imgs[1]) / 2)
            print("wrote", name, flush=True)

    # Textured scene, 320 × 240, direct light.
    big = sized(xml, 320, 240, tmp, "big", 2)
    plain = sized(xml, 320, 240, tmp, "plain", 2, plain=True)
    made += [big, plain]
    refs = [mitsuba_render(big, 16384, seed)[1] for seed in (21, 22)]
    ref = (refs[0] + refs[1]) / 2
    keep = np.ones(ref.shape, bool)
    ref_noise = noise_var(refs[0], refs[1], keep) / 2
    rows = []
    for q in ("low", "default"):
        out = os.path.join(tmp, f"t_{q}.pfm")
        t, _ = timed(lambda: render(big, out, ["--quality", q]), a.runs)
        img = read_pfm(out)
        err = float(np.sqrt(max(((img - ref) ** 2).mean() - ref_noise, 0.0)))
        outp = os.path.join(tmp, f"p_{q}.pfm")
        tp, _ = timed(lambda: render(plain, outp, ["--quality", q]), a.runs)
        mt, need, _ = mitsuba_at_equal_rmse(big, err, 64, a.runs, keep)
        rows.append((q, t, tp, err, img.mean() / ref.mean() - 1, mt, need))
        print(rows[-1], flush=True)

    # Checkerboard to the horizon.
    ch = os.path.join(TEX, "checker_horizon.xml")
    out = os.path.join(tmp, "ch.pfm")
    render(ch, out, [])
    b = read_pfm(out)
    o = []
    for seed in (1, 2):
        p = os.path.join(tmp, f"chr{seed}.pfm")
        render(ch, p, ["--integrator", "reference", "--spp", "4096", "--seed", str(seed)])
        o.append(read_pfm(p))
    e = 3.0 / np.linalg.norm([0.3, -1.0, -0.4])
    contrast = 0.7 * e / np.pi
    m = (o[0] + o[1]) / 2
    ours = float(np.abs(b - m).max() / contrast * 100)
    theirs = float(np.abs(o[0] - o[1]).max() / 2 / contrast * 100)
    ours_rms = float(np.sqrt(((b - m) ** 2).mean()) / contrast * 100)
    theirs_rms = float(np.sqrt((((o[0] - o[1]) / 2) ** 2).mean()) / contrast * 100)
    print("checker", ours, theirs, ours_rms, theirs_rms, flush=True)

    # Gallery: the bundle image and a 1-spp path-traced one, 384 × 216.
    gal = sized(ch, 384, 216, tmp, "gallery")
    made.append(gal)
    exe_out = os.path.join(ROOT, "docs", "images", "checker_bundle.png")
    render(gal, exe_out, [])
    render(gal, os.path.join(ROOT, "docs", "images", "checker_1spp.png"), ["--integrator", "reference", "--spp", "1"])
    for f in made + [exe_out + ".json", os.path.join(ROOT, "docs", "images", "checker_1spp.png.json")]:
        if os.path.exists(f):
            os.remove(f)
    write_section(rows, (ours, theirs, ours_rms, theirs_rms), a)


def write_section(rows, checker, a):
    lines = [
        "<!-- textures: written by bench/texture_bench.py; do not edit by hand -->",
        "## Textures (issue 17)",
        "",
        f"On {machine()}, all runs in one invocation (`bench/texture_bench.py`). Mitsuba 3 runs "
        f"`{MITSUBA_VARIANT}` with the `stratified` sampler; its time excludes loading.",
        "",
        "**scenes/textures/textured.xml** (bitmaps bilinear and nearest, repeating and mirrored, "
        "`to_uv`; a checkerboard on an OBJ's `vt`; a rough conductor with a checkerboard "
        "specular reflectance), 320 × 240, direct light, medians of "
        f"{a.runs}. Truth: Mitsuba at 2 × 16,384 spp. \"Untextured\" is the same file with every "
        "texture replaced by one colour.",
        "",
        "| quality | bundletrace | untextured | textured / untextured | RMSE | mean vs Mitsuba | Mitsuba at equal RMSE | ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for q, t, tp, err, mean, mt, need in rows:
        lines.append(
            f"| {q} | {t:.2f} s | {tp:.2f} s | {t / tp:.2f}× | {err:.2e} | {mean * 100:+.3f}% | "
            f"{mt:.2f} s ({need:.0f} spp) | {mt / t:.1f}× |"
        )
    ours, theirs, ours_rms, theirs_rms = checker
    lines += [
        "",
        "**scenes/textures/checker_horizon.xml** (checks of one unit to the horizon under a "
        "directional light), 192 × 108, against the reference path tracer at 2 × 4,096 spp: "
        f"the bundle image's largest per-pixel difference from the tracers' mean is {ours:.2f}% "
        f"of the checkers' contrast (RMS {ours_rms:.3f}%), the tracers' own (half their "
        f"difference) {theirs:.2f}% (RMS {theirs_rms:.3f}%): what remains is the reference's "
        "noise. Against an independent 160 × 160-ray supersampling of every pixel's footprint "
        "the largest error is under 1% of the contrast (`crates/core/tests/textures.rs`).",
    ]
    lines.append("")
    lines.append("<!-- /textures -->")
    replace_section(os.path.join(ROOT, "docs", "performance.md"), "textures", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

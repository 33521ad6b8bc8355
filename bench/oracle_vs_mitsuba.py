#!/usr/bin/env python3
"""Check the reference path tracer (the oracle) against Mitsuba 3 on the public scenes, and
write the table into docs/validation.md.

usage: python3 bench/oracle_vs_mitsuba.py [--spp 1024]
Needs `pip install mitsuba numpy` (bench/setup_venv.sh makes bench/.venv with them). Both
renderers run on the same XML file with the same spp, one after the other in this run.
The comparison reports the relative difference of the image means, the relative RMSE per
pixel (Monte Carlo noise of both), and the RMSE after averaging 8×8 blocks, which shrinks
noise eightfold and leaves any bias.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from benchlib import MITSUBA_VARIANT, machine, mitsuba_render, replace_section  # noqa: E402

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = ["cornell", "box_in_box"]


def load(p):
    b = mi.Bitmap(p).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32)
    return np.array(b, dtype=np.float64)


def blocks(img, k):
    h, w, c = img.shape
    return img[: h // k * k, : w // k * k].reshape(h // k, k, w // k, k, c).mean(axis=(1, 3))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=1024)
    a = ap.parse_args()
    mi.set_variant(MITSUBA_VARIANT)
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "bundletrace")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for s in SCENES:
            xml = os.path.join(ROOT, "scenes", s, "scene.xml")
            ours = os.path.join(tmp, f"{s}_ours.exr")
            stats = os.path.join(tmp, f"{s}.json")
            subprocess.run([exe, "render", xml, "--integrator", "reference", "--spp", str(a.spp), "-q", "-o", ours, "--stats", stats], check=True)
            t_ours = json.load(open(stats))["time_s"]["render"]
            t_mts, img = mitsuba_render(xml, a.spp)
            theirs = os.path.join(tmp, f"{s}_mitsuba.exr")
            mi.Bitmap(img.astype(np.float32)).write(theirs)
            x, y = load(ours), load(theirs)
            m = y.mean()
            bx, by = blocks(x, 8), blocks(y, 8)
            rows.append((s, (x.mean() - m) / m, np.sqrt(((x - y) ** 2).mean()) / m,
                         np.sqrt(((bx - by) ** 2).mean()) / m, t_ours, t_mts))
            print(rows[-1], file=sys.stderr)
    out = os.path.join(ROOT, "docs", "validation.md")
    lines = ["<!-- scenes: written by bench/oracle_vs_mitsuba.py; do not edit by hand -->\n",
             "## The public scenes\n\n",
             f"Both renderers on the same Mitsuba XML files, {a.spp} samples per pixel, 256×256, "
             f"`max_depth` 2 (direct light), in one run on {machine()}, "
             f"Mitsuba {mi.__version__} `{MITSUBA_VARIANT}` with the `stratified` sampler.\n\n",
             "| scene | mean: relative difference | per-pixel relative RMSE | 8×8-block relative RMSE | oracle time (s) | Mitsuba time (s) |\n",
             "|---|---|---|---|---|---|\n"]
    for s, dm, rm, br, to, tm in rows:
        lines.append(f"| {s} | {dm:+.2e} | {rm:.4f} | {br:.4f} | {to:.2f} | {tm:.2f} |\n")
    lines.append("\nThe per-pixel RMSE is the Monte Carlo noise of the two images together; averaging 8×8 "
                 "blocks divides pure noise by 8, so a block RMSE near an eighth of the per-pixel RMSE "
                 "means no measurable bias. Relative values are divided by the mean of the Mitsuba image.\n"
                 "<!-- /scenes -->\n")
    if not os.path.exists(out):
        with open(out, "w") as f:
            f.write("# The oracle against Mitsuba 3\n\nSections written by the scripts in `bench/` "
                    "that each names.\n\n")
    replace_section(out, "scenes", "".join(lines))
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()

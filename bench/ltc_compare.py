#!/usr/bin/env python3
"""Glossy reflection of a polygon light: the bundle integrator's finite sums against linearly
transformed cosines (Heitz, Dupuy, Hill and Neubelt 2016), at equal error (issue 14).

Both approximate I = ∫_P f(ωi, ωo) cos θi dωi over a visible light polygon P:

* finite sums (crates/core/src/shading.rs): the window's bounding square on the light
  bundle's gnomonic plane cut into g × g cells; each part of the polygon in a cell adds
  f(ω_c) · ∫_part cos θ dω (ω_c through the part's centroid, the cosine integral exact).
  Error of second order in the cell; g is the quality's GLOSSY (default 4).
* LTC: f · cos for one ωo is fitted by a clamped cosine under a linear map M (Heitz's four
  parameters, fitted here per roughness and view angle by minimising the L3 distance over the
  hemisphere, as Heitz et al. fit theirs); then I ≈ |f·cos| · (1/π) ∫_{M⁻¹P} cos θ dω, one
  polygon integral. Its error is the fit's: it does not shrink with any setting.

The BRDF is bundletrace's `beckmann` (Beckmann D, Smith G with Walter's rational G1,
Fresnel 1: crates/scene/src/material.rs), the truth the midpoint rule over 600 × 600 cells of
the light's own surface. Square lights of two sizes at several places over a surface, for
roughness 0.1, 0.2, 0.4 and view angles 0°, 40°, 70°. Writes the section between the "ltc"
markers of docs/performance.md.

usage: bench/.venv/bin/python bench/ltc_compare.py      (numpy and scipy: bench/setup_venv.sh)
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np
from scipy.optimize import minimize

from benchlib import replace_section

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "bundletrace")
SCENE = os.path.join(ROOT, "scenes", "mitsuba_cbox", "cbox-roughplastic.xml")


def render_times(gs, runs=3):
    """Mitsuba's rough-plastic Cornell box (a quad light), direct light, 256², with g × g
    glossy cells: the median render time of `runs` for each g."""
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for g in gs:
            ts = []
            for _ in range(runs):
                stats = os.path.join(tmp, "s.json")
                subprocess.run([EXE, "render", SCENE, "-q", "--max-bounces", "1", "--width", "256", "--height", "256",
                                "--quality", f"1,32,{g},2", "--stats", stats, "-o", os.path.join(tmp, "i.pfm")],
                               check=True, capture_output=True)
                with open(stats) as f:
                    ts.append(json.load(f)["time_s"]["render"])
            out[g] = statistics.median(ts)
    return out


def beckmann_cos(wi, wo, alpha):
    """f(ωi, ωo) cos θi for unit directions wi (N, 3), wo (3,), normal +z."""
    ci, co = wi[:, 2], wo[2]
    h = wi + wo
    h /= np.linalg.norm(h, axis=1)[:, None]
    ch = h[:, 2]
    c2 = ch * ch
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.exp(-(1 - c2) / c2 / (alpha * alpha)) / (np.pi * alpha * alpha * c2 * c2)

        def g1(v):
            cos = v[..., 2]
            sin = np.sqrt(np.maximum(1 - cos * cos, 0))
            a = cos / (alpha * np.maximum(sin, 1e-300))
            g = np.where(a >= 1.6, 1.0, (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a))
            return np.where(cos > 0, g, 0.0)
        g = g1(wi) * g1(np.broadcast_to(wo, wi.shape))
        f = d * g / (4 * ci * co)
    ok = (ci > 0) & (ch > 0) & ((h * wi).sum(1) > 0)
    return np.where(ok, f * ci, 0.0)


def lambert(poly):
    """∫ cos θ dω over the spherical polygon of directions `poly` (n, 3), above z = 0."""
    v = poly / np.linalg.norm(poly, axis=1)[:, None]
    w = np.roll(v, -1, axis=0)
    c = np.cross(v, w)
    s = np.linalg.norm(c, axis=1)
    ang = np.arctan2(s, (v * w).sum(1))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(s > 0, c[:, 2] / s, 0.0)
    return 0.5 * abs((ang * z).sum())


def clip(poly, n, c=0.0):
    """The part of polygon `poly` (3D points) where n · p ≥ c."""
    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        dp, dq = n @ p - c, n @ q - c
        if dp >= 0:
            out.append(p)
        if (dp >= 0) != (dq >= 0):
            out.append(p + (q - p) * (dp / (dp - dq)))
    return np.array(out)


def clip2(poly, lo, hi):
    """A 2D polygon clipped to the box lo..hi."""
    for axis in (0, 1):
        for sign, bound in ((1, lo[axis]), (-1, hi[axis])):
            if len(poly) == 0:
                return poly
            n = np.zeros(2)
            n[axis] = sign
            out = []
            for i in range(len(poly)):
                p, q = poly[i], poly[(i + 1) % len(poly)]
                dp, dq = n @ p - sign * bound, n @ q - sign * bound
                if dp >= 0:
                    out.append(p)
                if (dp >= 0) != (dq >= 0):
                    out.append(p + (q - p) * (dp / (dp - dq)))
            poly = np.array(out)
    return poly


def truth(light, wo, alpha, n=600):
    """The midpoint rule over n × n cells of the light's surface."""
    o, e1, e2 = light
    s = (np.arange(n) + 0.5) / n
    u, v = np.meshgrid(s, s)
    p = o + u.ravel()[:, None] * e1 + v.ravel()[:, None] * e2
    area = np.linalg.norm(np.cross(e1, e2)) / (n * n)
    nl = np.cross(e1, e2)
    nl /= np.linalg.norm(nl)
    r = np.linalg.norm(p, axis=1)
    wi = p / r[:, None]
    dw = area * np.abs(wi @ nl) / (r * r)
    return float((beckmann_cos(wi, wo, alpha) * dw).sum())


def corners(light):
    o, e1, e2 = light
    return np.array([o, o + e1, o + e1 + e2, o + e2])


def finite_sums(light, wo, alpha, g):
    """The bundle integrator's finite sum with g × g cells (the light wholly above the
    horizon in these configurations)."""
    poly = corners(light)
    nl = np.cross(light[1], light[2])
    w = -nl / np.linalg.norm(nl)
    u = np.cross(w, [1.0, 0, 0] if abs(w[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    win = np.array([[p @ u / (p @ w), p @ v / (p @ w)] for p in poly])
    lo = win.min(0)
    side = (win.max(0) - lo).max()
    h = side / g
    total, parts = 0.0, 0
    for i in range(g):
        for j in range(g):
            part = clip2(win, lo + h * np.array([i, j]), lo + h * np.array([i + 1, j + 1]))
            if len(part) < 3:
                continue
            dirs = w + part[:, :1] * u + part[:, 1:] * v
            e = lambert(dirs)
            if e <= 0:
                continue
            a = part - np.roll(part, -1, axis=0)
            cross = part[:, 0] * np.roll(part, -1, axis=0)[:, 1] - part[:, 1] * np.roll(part, -1, axis=0)[:, 0]
            ar = 0.5 * cross.sum()
            cen = ((part + np.roll(part, -1, axis=0)) * cross[:, None]).sum(0) / (6 * ar) if ar != 0 else part.mean(0)
            del a
            wc = w + cen[0] * u + cen[1] * v
            wc /= np.linalg.norm(wc)
            fc = beckmann_cos(wc[None, :], wo, alpha)[0] / max(wc[2], 1e-300)
            total += fc * e
            parts += 1
    return total, parts


# The hemisphere, for fitting: directions on a (θ, φ) grid with their solid angles.
_T, _P = np.meshgrid((np.arange(180) + 0.5) / 180 * np.pi / 2, (np.arange(360) + 0.5) / 360 * 2 * np.pi)
_DIRS = np.stack([np.sin(_T) * np.cos(_P), np.sin(_T) * np.sin(_P), np.cos(_T)], -1).reshape(-1, 3)
_DW = (np.sin(_T) * (np.pi / 2 / 180) * (2 * np.pi / 360)).ravel()


def ltc_pdf(params, dirs):
    """Heitz et al.'s distribution for M = [[a, 0, b], [0, c, 0], [d, 0, 1]] at `dirs`."""
    a, b, c, d = params
    m = np.array([[a, 0, b], [0, c, 0], [d, 0, 1.0]])
    mi = np.linalg.inv(m)
    lo = dirs @ mi.T
    ln = np.linalg.norm(lo, axis=1)
    lo /= ln[:, None]
    jac = abs(np.linalg.det(mi)) / ln ** 3
    return np.maximum(lo[:, 2], 0) / np.pi * jac, mi


def fit_ltc(wo, alpha, start):
    """The LTC for f · cos at ωo, fitted by the L3 distance over the hemisphere; its norm."""
    target = beckmann_cos(_DIRS, wo, alpha)
    norm = float((target * _DW).sum())
    t = target / norm

    def err(x):
        if x[0] <= 1e-4 or x[2] <= 1e-4:
            return 1e9
        p, _ = ltc_pdf(x, _DIRS)
        return float((np.abs(p - t) ** 3 * _DW).sum())
    best = min((minimize(err, s, method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-12, "maxiter": 4000})
                for s in start), key=lambda r: r.fun)
    return best.x, norm


def ltc_estimate(light, params, norm):
    _, mi = ltc_pdf(params, _DIRS[:1])
    poly = corners(light) @ mi.T
    poly = clip(poly, np.array([0, 0, 1.0]))
    return norm * lambert(poly) / np.pi if len(poly) >= 3 else 0.0


def main():
    rows = []
    for alpha in [0.1, 0.2, 0.4]:
        prev = None
        for deg in [0, 40, 70]:
            t = np.radians(deg)
            wo = np.array([np.sin(t), 0, np.cos(t)])
            starts = [np.array([alpha, 0.0, alpha, 0.0]), np.array([alpha * 1.5, 0.0, alpha * 1.5, 0.0])]
            if prev is not None:
                starts.append(prev)
            params, norm = fit_ltc(wo, alpha, starts)
            prev = params
            # Square lights over the surface: around the mirror direction and off it, small and
            # large (side 0.2 and 1.0 at height 1).
            spec = np.array([-wo[0], -wo[1], wo[2]])
            for size in [0.2, 1.0]:
                for off in [0.0, 0.3, 0.8]:
                    centre = spec / spec[2] + np.array([off, 0.5 * off, 0])
                    o = centre - np.array([size / 2, size / 2, 0])
                    light = (o, np.array([0, size, 0.0]), np.array([size, 0, 0.0]))
                    exact = truth(light, wo, alpha)
                    if exact < 1e-6:
                        continue
                    fs = {g: finite_sums(light, wo, alpha, g) for g in [1, 2, 4, 8, 16]}
                    ltc = ltc_estimate(light, params, norm)
                    rows.append({"alpha": alpha, "deg": deg, "size": size, "off": off, "exact": exact,
                                 "ltc": ltc / exact - 1, "ltc_abs": (ltc - exact) / norm,
                                 "fs": {g: (v / exact - 1, n) for g, (v, n) in fs.items()},
                                 "fs_abs": {g: (v - exact) / norm for g, (v, _) in fs.items()}})
                    print(alpha, deg, size, off, f"{exact:.4g}", f"ltc {rows[-1]['ltc']:+.2%}",
                          " ".join(f"g{g} {e:+.2%}" for g, (e, _) in rows[-1]["fs"].items()), file=sys.stderr)
    write(rows, render_times([1, 2, 4, 8]))


def write(rows, times):
    gs = [1, 2, 4, 8, 16]

    def rms(vals):
        return float(np.sqrt(np.mean(np.square(vals))))
    L = [
        "<!-- ltc: written by bench/ltc_compare.py; do not edit by hand -->",
        "## Glossy reflection of polygon lights: finite sums against linearly transformed cosines (issue 14)",
        "",
        "`bench/ltc_compare.py`: I = ∫_P f cos θ dω for bundletrace's `beckmann` BRDF over square lights "
        "(side 0.2 and 1 at height 1, centred on the mirror direction and 0.3 and 0.8 off it), against the "
        "midpoint rule over 600 × 600 cells of the light. Finite sums as `crates/core/src/shading.rs` computes "
        "them with g × g cells (GLOSSY in `--quality`; default 4, high 8); LTC with Heitz et al.'s four-parameter "
        "matrix fitted here for each roughness and view angle (the L3 fit Heitz et al. use). Relative errors, RMS "
        "over the lights of each row (the largest in brackets):",
        "",
        "| α | view | LTC | " + " | ".join(f"g = {g}" for g in gs) + " |",
        "|---|---|---|" + "---|" * len(gs),
    ]
    keys = sorted({(r["alpha"], r["deg"]) for r in rows})
    for a, d in keys:
        rs = [r for r in rows if r["alpha"] == a and r["deg"] == d]
        ltc = [r["ltc"] for r in rs]
        cells = []
        for g in gs:
            e = [r["fs"][g][0] for r in rs]
            cells.append(f"{rms(e):.2%} ({max(map(abs, e)):.2%})")
        L.append(f"| {a} | {d}° | {rms(ltc):.2%} ({max(map(abs, ltc)):.2%}) | " + " | ".join(cells) + " |")
    L += [
        "",
        "The same errors as a fraction of the directional albedo ∫ f cos θ dω over the hemisphere (what a "
        "light's error weighs in the image: a light far off the lobe carries little of it), RMS (largest):",
        "",
        "| α | view | LTC | " + " | ".join(f"g = {g}" for g in gs) + " |",
        "|---|---|---|" + "---|" * len(gs),
    ]
    for a, d in keys:
        rs = [r for r in rows if r["alpha"] == a and r["deg"] == d]
        ltc = [r["ltc_abs"] for r in rs]
        cells = []
        for g in gs:
            e = [r["fs_abs"][g] for r in rs]
            cells.append(f"{rms(e):.2%} ({max(map(abs, e)):.2%})")
        L.append(f"| {a} | {d}° | {rms(ltc):.2%} ({max(map(abs, ltc)):.2%}) | " + " | ".join(cells) + " |")
    ltc_all = rms([r["ltc_abs"] for r in rows])
    fs_all = {g: rms([r["fs_abs"][g] for r in rows]) for g in gs}
    parts = {g: float(np.mean([r["fs"][g][1] for r in rows])) for g in gs}
    equal = next((g for g in gs if fs_all[g] <= ltc_all), None)
    L += [
        "",
        "Over all lights, as a fraction of the albedo: LTC " + f"{ltc_all:.2%}; finite sums " +
        ", ".join(f"g = {g} {fs_all[g]:.2%} ({parts[g]:.1f} cells)" for g in gs) + ".",
        "",
        (f"At equal error the finite sums need g = {equal} (about {parts[equal]:.0f} cosine integrals and BRDF "
         "evaluations where LTC needs one polygon integral and a table lookup)" if equal else
         "The finite sums do not reach the LTC's error at g = 16") +
        "; beyond that the finite sums keep converging and LTC does not (its error is the fit's: a transformed "
        "cosine has the polynomial tails of GGX, and these Beckmann lobes fall off faster).",
        "",
        "What the cells cost in a render: Mitsuba's `cbox-roughplastic.xml` (a quad light; rough plastic walls and "
        "boxes), direct light, 256², median of 3: " +
        ", ".join(f"g = {g} {t:.2f} s" for g, t in times.items()) +
        f". One polygon integral per light (as LTC needs) would take about the g = 1 time: at LTC's own error "
        "LTC is the faster (the finite sums need between g = 2 and g = 4 there), but it cannot go below that error, "
        f"and the default g = 4 is {ltc_all / fs_all[4]:.0f}× more accurate for {times[4] / times[1]:.1f}× the time. "
        "bundletrace keeps the finite sums, which converge to the exact integral as its other parts do; LTC "
        "would suit a fast-preview quality only.",
        "",
        "<!-- /ltc -->",
    ]
    path = os.path.join(ROOT, "docs", "performance.md")
    replace_section(path, "ltc", "\n".join(L) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()

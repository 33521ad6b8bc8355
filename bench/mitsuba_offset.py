#!/usr/bin/env python3
"""How much light Mitsuba 3's shadow-ray offset lets through, measured with Mitsuba's own
geometry and ray tests (used by bench/scale_bench.py; runnable alone for one pixel).

A renderer in single precision starts a shadow ray a little off the surface, so that it does
not hit the triangle it starts on: Mitsuba 3's `SurfaceInteraction.spawn_ray_to` moves the
origin along the geometric normal by about `(1 + max|p|) · 8.9e-5` (2.6e-4 on nefertiti).
Where a scanned surface folds at a grazing angle to the light, that is enough for the ray to
pass over the fold that hides the light: the converged image is brighter there than the exact
one. This module renders the direct light of one sphere light twice with the same samples
(camera rays, light directions): once with Mitsuba's own shadow rays (`spawn_ray_to`) and once
with rays whose origin is `eps` off the surface, so that their difference is the offset's
effect alone, without the two images' noise.

usage: DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 \\
       bench/.venv/bin/python bench/mitsuba_offset.py SCENE.xml X Y
prints, for pixel (X, Y) of SCENE at 256², the visible fraction of the light with Mitsuba's
rays and with origins 1e-6 … 1e-3 off the surface.
"""
import os
import re
import sys

import numpy as np

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")


def _scene(xml):
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    mi.file_resolver().append(os.path.dirname(os.path.abspath(xml)))
    sc = mi.load_file(xml)
    (light,) = [s for s in sc.shapes() if s.is_emitter()]
    box = light.bbox()
    lo, hi = np.array(box.min, dtype=np.float64), np.array(box.max, dtype=np.float64)
    rgb = re.search(r'name="radiance" value="([^"]+)"', open(xml).read())
    radiance = np.array([float(v) for v in rgb.group(1).split(",")])
    return mi, sc, (lo + hi) / 2, float((hi - lo).max() / 2), radiance


def _samples(mi, sc, xs, ys, w, h, u, centre, radius):
    """Camera hits for pixel samples (xs, ys, u[:, :2]) and light directions (u[:, 2:]) uniform
    over the sphere's cone from each hit."""
    ray, _ = sc.sensors()[0].sample_ray(0.0, 0.5, mi.Point2f((xs + u[:, 0]) / w, (ys + u[:, 1]) / h),
                                        mi.Point2f(0.5, 0.5))
    si = sc.ray_intersect(ray)
    p = np.array(si.p, dtype=np.float64).T
    tc = centre - p
    dc = np.linalg.norm(tc, axis=1)
    a = tc / dc[:, None]
    cmax = np.sqrt(np.clip(1 - radius * radius / dc ** 2, 0, 1))
    ct = 1 - u[:, 2] * (1 - cmax)
    st = np.sqrt(np.clip(1 - ct * ct, 0, 1))
    ph = 2 * np.pi * u[:, 3]
    t1 = np.cross(a, np.where(np.abs(a[:, :1]) > 0.5, [[0.0, 1, 0]], [[1.0, 0, 0]]))
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(a, t1)
    wl = a * ct[:, None] + t1 * (st * np.cos(ph))[:, None] + t2 * (st * np.sin(ph))[:, None]
    return ray, si, p, wl, 2 * np.pi * (1 - cmax)


def _to_sphere(o, wl, centre, radius):
    """Distance along wl from o to the sphere's near side."""
    tc = centre - o
    b = (wl * tc).sum(1)
    disc = b * b - ((tc * tc).sum(1) - radius * radius)
    return b - np.sqrt(np.clip(disc, 0, None))


def _blocked(mi, sc, si, p, wl, centre, radius, eps):
    """Shadow-ray results: Mitsuba's own rays (eps None) or origins eps off the surface."""
    n = np.array(si.n, dtype=np.float64).T
    if eps is None:
        q = p + wl * _to_sphere(p, wl, centre, radius)[:, None]
        return np.array(sc.ray_test(si.spawn_ray_to(mi.Point3f(q.T))))
    o = p + n * (eps * np.sign((wl * n).sum(1)))[:, None]
    r = mi.Ray3f(mi.Point3f(o.T), mi.Vector3f(wl.T))
    r.maxt = mi.Float(_to_sphere(o, wl, centre, radius) - 2e-3)
    return np.array(sc.ray_test(r))


def direct_light_pair(xml, eps=1e-5, spp=128, size=256, seed=5):
    """The scene's direct light from its one sphere light, at size², twice with the same
    samples: (Mitsuba's shadow rays, shadow rays eps off the surface), row 0 at the top."""
    mi, sc, centre, radius, radiance = _scene(xml)
    rng = np.random.default_rng(seed)
    imgs = [np.zeros((size, size, 3)), np.zeros((size, size, 3))]
    rows = max(1, 16384 // (size * spp))
    for y0 in range(0, size, rows):
        ys, xs = np.mgrid[y0:min(y0 + rows, size), 0:size]
        nr = ys.shape[0]
        xs, ys = np.repeat(xs.ravel(), spp), np.repeat(ys.ravel(), spp)
        ray, si, p, wl, omega = _samples(mi, sc, xs, ys, size, size, rng.random((len(xs), 4)), centre, radius)
        sn = np.array(si.sh_frame.n, dtype=np.float64).T
        wi = -np.array(ray.d, dtype=np.float64).T
        refl = np.array(si.bsdf().eval_diffuse_reflectance(si), dtype=np.float64).T
        cos = (wl * sn).sum(1)
        ok = np.array(si.is_valid()) & (cos > 0) & ((wi * sn).sum(1) > 0)
        for img, e in zip(imgs, [None, eps]):
            lit = ok & ~_blocked(mi, sc, si, p, wl, centre, radius, e)
            val = np.where(lit[:, None], refl / np.pi * radiance[None, :] * (cos * omega)[:, None], 0.0)
            img[y0:y0 + nr] = val.reshape(nr, size, spp, 3).mean(2)
    return imgs


def probe(xml, x, y, size=256, n=1 << 16):
    """The light's visible fraction (cosine-weighted) over pixel (x, y): Mitsuba's rays, then
    origins 1e-6 … 1e-3 off the surface."""
    mi, sc, centre, radius, _ = _scene(xml)
    u = np.random.default_rng(1).random((n, 4))
    ray, si, p, wl, _ = _samples(mi, sc, np.full(n, x), np.full(n, y), size, size, u, centre, radius)
    cos = (wl * np.array(si.sh_frame.n, dtype=np.float64).T).sum(1)
    ok = cos > 0
    out = []
    for e in [None, 1e-6, 1e-5, 1e-4, 1e-3]:
        lit = ok & ~_blocked(mi, sc, si, p, wl, centre, radius, e)
        out.append(("Mitsuba's" if e is None else f"{e:.0e}", float(cos[lit].sum() / cos[ok].sum())))
    return out


if __name__ == "__main__":
    for name, frac in probe(sys.argv[1], int(sys.argv[2]), int(sys.argv[3])):
        print(f"{name:>10}: visible fraction {frac:.4f}")

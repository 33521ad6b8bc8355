//! Hard shadows of lights without extent, exact in film space (thesis §2.5, the cutting edges
//! that "separate the fully lit areas from the penumbra", here with no penumbra between them;
//! docs/design.md, "Lights of any shape").
//!
//! A point or directional light lights a point of a surface or not: its light bundle is a
//! visibility test ([`crate::light_bundle`]), and a pixel piece shaded at a few points would
//! place the shadow's edge only to the refinement's resolution. So the camera's pieces are cut
//! along the shadows' edges first. For a confined bundle on triangle `T`, each candidate
//! occluder of the area bundle to the light casts on `T`'s plane the central projection from
//! the light (or the parallel projection along a directional light) of its part between that
//! plane and the light: a convex polygon. Each of its edges lies on a plane through the eye,
//! which is a line on the film ([`Frame::film_line`]); a piece is split along them into parts
//! wholly inside or wholly outside the shadow, and each part carries a mask of the lights it is
//! hidden from. Its shading then takes that mask instead of testing visibility at its
//! shading points: the shadow's edge is anti-aliased exactly, like a triangle's.

use glam::{DVec2, DVec3};

use crate::area_bundle::{area_bundle, AreaClass};
use crate::camera_bundles::Frame;
use crate::light::Shape;
use crate::prepared::PreparedScene;
use crate::window::{signed_area, split, Line2, Window, BORDER};

/// The lights whose shadows are cut exactly: those without extent, among the first 64.
#[must_use]
pub fn exact_lights(scene: &PreparedScene) -> u64 {
    scene
        .lights
        .iter()
        .take(64)
        .enumerate()
        .filter(|(_, l)| matches!(l.shape, Shape::Point { .. } | Shape::Directional { .. }))
        .fold(0, |m, (i, _)| m | 1 << i)
}

/// The shadows on triangle `tri` of region `region` (seen from `frame`'s eye) of each light of
/// `lights` (a mask, [`exact_lights`]): per light, its shadow polygons as film lines, each
/// positive inside.
#[must_use]
pub fn shadows(
    scene: &PreparedScene,
    frame: &Frame,
    tri: u32,
    region: &[DVec3],
    lights: u64,
) -> Vec<(u32, Vec<Vec<Line2>>)> {
    let eye = frame.lens.apex;
    let t = &scene.triangles[tri as usize];
    let mut out = Vec::new();
    for l in (0..64u32).filter(|&l| lights >> l & 1 == 1) {
        let b = area_bundle(scene, tri, region, eye, l);
        if b.class != AreaClass::Penumbra {
            continue;
        }
        let (n, a) = (b.normal, t.v[0]);
        let light = &scene.lights[l as usize];
        let mut polys = Vec::new();
        for c in &b.candidates {
            let shadow = match light.shape {
                Shape::Point { position, .. } => {
                    // A closed mesh's faces turned away from the light are inside the shadow
                    // of those turned towards it.
                    if c.cull_back && c.normal.dot(position - c.v[0]) <= 0.0 {
                        continue;
                    }
                    point_shadow(&c.v, position, n, a)
                }
                Shape::Directional { direction, .. } => {
                    if c.cull_back && c.normal.dot(direction) >= 0.0 {
                        continue;
                    }
                    directional_shadow(&c.v, direction, n, a)
                }
                _ => None,
            };
            if let Some(lines) = shadow.and_then(|s| film_lines(frame, eye, &s)) {
                polys.push(lines);
            }
        }
        if !polys.is_empty() {
            out.push((l, polys));
        }
    }
    out
}

/// The part of polygon `poly` where `d ≥ lo` and `d ≤ hi` for `d(q) = n · (q − a)`
/// (Sutherland–Hodgman, twice).
fn clip_slab(poly: &[DVec3], n: DVec3, a: DVec3, lo: f64, hi: f64) -> Vec<DVec3> {
    let clip = |poly: &[DVec3], keep: &dyn Fn(f64) -> f64| {
        let mut out = Vec::with_capacity(poly.len() + 1);
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            let (fp, fq) = (keep(n.dot(p - a)), keep(n.dot(q - a)));
            if fp >= 0.0 {
                out.push(p);
            }
            if (fp >= 0.0) != (fq >= 0.0) {
                out.push(p + (q - p) * (fp / (fp - fq)));
            }
        }
        out
    };
    let low = clip(poly, &|d| d - lo);
    clip(&low, &|d| hi - d)
}

/// The shadow on the plane `n · (y − a) = 0` of triangle `v` lit from point `p` (on the
/// plane's positive side): the part of `v` between the plane and `p` projected from `p`.
fn point_shadow(v: &[DVec3; 3], p: DVec3, n: DVec3, a: DVec3) -> Option<Vec<DVec3>> {
    let dp = n.dot(p - a);
    if dp <= 0.0 {
        return None;
    }
    // Just short of the light's height: what lies above it casts no shadow, and what lies
    // level with it casts one at infinity (cut off here, far beyond any region).
    let part = clip_slab(v, n, a, 0.0, dp * (1.0 - 1e-9));
    (part.len() >= 3).then(|| {
        part.iter()
            .map(|&q| p + (q - p) * (dp / (dp - n.dot(q - a))))
            .collect()
    })
}

/// The shadow on the plane `n · (y − a) = 0` of triangle `v` lit along unit `direction`.
fn directional_shadow(v: &[DVec3; 3], direction: DVec3, n: DVec3, a: DVec3) -> Option<Vec<DVec3>> {
    let k = -n.dot(direction);
    if k <= 0.0 {
        return None;
    }
    let part = clip_slab(v, n, a, 0.0, f64::MAX);
    (part.len() >= 3).then(|| {
        part.iter()
            .map(|&q| q + direction * (n.dot(q - a) / k))
            .collect()
    })
}

/// The film lines of a convex polygon `s` on a plane (not through the eye), each positive on
/// the polygon's side; `None` if it has no area.
fn film_lines(frame: &Frame, eye: DVec3, s: &[DVec3]) -> Option<Vec<Line2>> {
    let centre = s.iter().copied().sum::<DVec3>() / s.len() as f64;
    let mut lines = Vec::with_capacity(s.len());
    for i in 0..s.len() {
        let (p, q) = (s[i] - eye, s[(i + 1) % s.len()] - eye);
        let m = p.cross(q);
        let side = m.dot(centre - eye);
        if m.length_squared() == 0.0 || side == 0.0 || !side.is_finite() {
            // A repeated corner (a clipped sliver): no edge here.
            continue;
        }
        let l = frame.film_line(if side > 0.0 { m } else { -m });
        lines.push(l);
    }
    (lines.len() >= 3).then_some(lines)
}

/// Film polygon `part` cut along `shadows` ([`shadows`]): convex parts wholly inside or
/// outside each shadow, with the mask of the lights each is hidden from. Parts below
/// `sliver` in area are dropped.
#[must_use]
pub fn split_part(
    part: &[DVec2],
    shadows: &[(u32, Vec<Vec<Line2>>)],
    sliver: f64,
) -> Vec<(Vec<DVec2>, u64)> {
    let mut pieces = vec![(
        Window {
            edges: vec![BORDER; part.len()],
            verts: part.to_vec(),
        },
        0u64,
    )];
    for (l, polys) in shadows {
        let bit = 1u64 << l;
        for lines in polys {
            let mut next = Vec::with_capacity(pieces.len() + 1);
            for (w, mask) in pieces {
                // Hidden already, or wholly outside one of the lines: as it is.
                if mask & bit != 0
                    || lines.iter().any(|l| {
                        let scale = l.a.abs() + l.b.abs() + l.c.abs();
                        w.verts.iter().all(|&p| l.eval(p) < -1e-12 * scale)
                    })
                {
                    next.push((w, mask));
                    continue;
                }
                let mut inside = w;
                for line in lines {
                    let (pos, neg) = split(&inside, line, u32::MAX - 64 - l);
                    if !neg.is_empty() && signed_area(&neg.verts).abs() >= sliver {
                        next.push((neg, mask));
                    }
                    inside = pos;
                    if inside.is_empty() {
                        break;
                    }
                }
                if !inside.is_empty() && signed_area(&inside.verts).abs() >= sliver {
                    next.push((inside, mask | bit));
                }
            }
            pieces = next;
        }
    }
    pieces.into_iter().map(|(w, m)| (w.verts, m)).collect()
}

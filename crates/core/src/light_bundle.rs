//! Light bundles per shading point (thesis §2.3, "light sources"; §2.5, cutting edges that
//! "separate the fully lit areas from the penumbra"; DESIGN.md, "Lights and soft shadows").
//!
//! A light bundle has the shading point `x` as its apex and the light's silhouette as its
//! window. Every plane through `x` is a line on the *gnomonic plane* of the light (the plane
//! at distance 1 from `x` along the direction `w` to the light's centre, with coordinates
//! `(s, t)` along `u` and `v`), exactly as every plane through the eye is a line on the film.
//! So the bundle is subdivided by the same kernel as the camera's ([`crate::window::split`]):
//!
//! 1. the window starts as the silhouette: the tangent-cone circle, radius `tan α` with
//!    `sin α = r/d`, replaced by the regular polygon of the same area whose vertex count is the
//!    quality setting's;
//! 2. it is clipped by the tangent planes of the surface (the horizon): the geometric one,
//!    below which the surface itself blocks the light, and the shading normal's, below which
//!    the cosine is zero;
//! 3. each candidate occluder (the area bundle's cutting edges, [`crate::area_bundle`]) cuts
//!    the pieces left into the part inside its pyramid from `x`, which is dropped, and the
//!    parts outside each of its edges, which are kept (the thesis's Figure 5 with the
//!    confined part thrown away).
//!
//! What is left is the exactly visible part of the polygon. An occluder only counts in front
//! of the silhouette's plane (the plane of the tangent circle): a triangle that pierces the
//! light is cut there, and what lies behind the tangent circle cannot hide the light's near
//! side from `x` (lights are not obstacles, so nothing else is needed).
//!
//! [`cosine_integral`] is Lambert's closed form, `∫_P cos θ dω = ½ Σ Θ_i (n · γ_i)`, exact for
//! the polygon; [`solid_angle`] is the spherical polygon's area.

use glam::{DVec2, DVec3};
use pga::predicates::orient3d;
use pga::Sign;

use crate::window::{split, Line2, Window, BORDER};

/// The frame of a light bundle: apex `x`, and the orthonormal `u, v, w` with `w` towards the
/// light's centre. A direction `w + s u + t v` has gnomonic coordinates `(s, t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightFrame {
    /// The apex: the shading point.
    pub apex: DVec3,
    /// First axis of the gnomonic plane.
    pub u: DVec3,
    /// Second axis of the gnomonic plane, `w × u`.
    pub v: DVec3,
    /// The unit direction from the apex to the light's centre.
    pub w: DVec3,
}

impl LightFrame {
    /// The frame at `apex` looking along the unit direction `w`.
    #[must_use]
    pub fn new(apex: DVec3, w: DVec3) -> Self {
        let u = w.any_orthonormal_vector();
        Self {
            apex,
            u,
            v: w.cross(u),
            w,
        }
    }

    /// The gnomonic line of the plane through the apex with normal `m`, positive where
    /// `m · d > 0`.
    #[must_use]
    pub fn line(&self, m: DVec3) -> Line2 {
        Line2 {
            a: m.dot(self.u),
            b: m.dot(self.v),
            c: m.dot(self.w),
        }
    }

    /// The direction (not unit) through gnomonic point `p`.
    #[must_use]
    pub fn direction(&self, p: DVec2) -> DVec3 {
        self.w + self.u * p.x + self.v * p.y
    }
}

/// The regular `sides`-gon of the same area as the circle of radius `rho` centred at the
/// origin, counter-clockwise (DESIGN.md: the silhouette as an area-preserving polygon).
#[must_use]
pub fn area_preserving_polygon(rho: f64, sides: usize) -> Vec<DVec2> {
    let n = sides as f64;
    let tau = std::f64::consts::TAU;
    let big = rho * (tau / (n * (tau / n).sin())).sqrt();
    (0..sides)
        .map(|i| {
            let t = tau * i as f64 / n;
            DVec2::new(t.cos(), t.sin()) * big
        })
        .collect()
}

/// What a light bundle leaves of one light, seen from its apex.
#[derive(Clone, Debug, Default)]
pub struct VisibleLight {
    /// The silhouette clipped by the horizon: what would be seen without occluders (at most
    /// one window).
    pub unoccluded: Vec<Window>,
    /// The exactly visible part: disjoint convex windows.
    pub visible: Vec<Window>,
    /// Cutting-edge lines tested (three or four per occluder that was not skipped).
    pub edges_tested: u64,
}

/// The light bundle from `frame.apex` to a sphere light of radius `radius` whose centre lies
/// at distance `dist` along `frame.w`: the silhouette (`sides` vertices), clipped by the
/// planes through the apex with normals `horizons` (kept where `n · d > 0`), minus the
/// pyramids of `occluders`. `None` when the apex is inside the light.
pub fn trace<'a>(
    frame: &LightFrame,
    dist: f64,
    radius: f64,
    sides: usize,
    horizons: &[DVec3],
    occluders: impl IntoIterator<Item = &'a [DVec3; 3]>,
) -> Option<VisibleLight> {
    if dist <= radius {
        return None;
    }
    let tan_alpha = radius / (dist * dist - radius * radius).sqrt();
    let verts = area_preserving_polygon(tan_alpha, sides);
    let mut window = Window {
        edges: vec![BORDER; verts.len()],
        verts,
    };
    for (k, &n) in horizons.iter().enumerate() {
        let (pos, _) = split(&window, &frame.line(n), u32::MAX - 1 - k as u32);
        window = pos;
        if window.is_empty() {
            return Some(VisibleLight::default());
        }
    }
    let mut out = VisibleLight {
        unoccluded: vec![window.clone()],
        visible: vec![window],
        edges_tested: 0,
    };
    // The silhouette's plane: the tangent circle lies at depth (d² − r²)/d along w.
    let depth = (dist * dist - radius * radius) / dist;
    let mut lines: Vec<Line2> = Vec::with_capacity(4);
    for (id, tri) in occluders.into_iter().enumerate() {
        if out.visible.is_empty() {
            break;
        }
        if !occluder_lines(frame, depth, tri, &mut lines) {
            continue;
        }
        out.edges_tested += lines.len() as u64;
        subtract(&mut out.visible, &lines, id as u32);
    }
    Some(out)
}

/// The gnomonic lines bounding the pyramid from the apex through the part of `tri` in front
/// of depth `depth`, each positive inside; `false` when that part is empty or seen edge-on.
fn occluder_lines(
    frame: &LightFrame,
    depth: f64,
    tri: &[DVec3; 3],
    lines: &mut Vec<Line2>,
) -> bool {
    lines.clear();
    let x = frame.apex;
    if orient3d(x, tri[0], tri[1], tri[2]) == Sign::Zero {
        return false;
    }
    let z: [f64; 3] = tri.map(|p| (p - x).dot(frame.w) - depth);
    if z.iter().all(|&d| d >= 0.0) {
        return false;
    }
    // The polygon in front of the silhouette's plane, relative to the apex (Sutherland–Hodgman).
    let mut poly: [DVec3; 4] = [DVec3::ZERO; 4];
    let mut n = 0;
    for i in 0..3 {
        let j = (i + 1) % 3;
        let (a, b) = (tri[i] - x, tri[j] - x);
        if z[i] < 0.0 {
            poly[n] = a;
            n += 1;
        }
        if (z[i] < 0.0) != (z[j] < 0.0) {
            let t = z[i] / (z[i] - z[j]);
            poly[n] = a + (b - a) * t;
            n += 1;
        }
    }
    if n < 3 {
        return false;
    }
    // Every edge plane holds the apex; the inside is the side of the vertex farthest from it.
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let m = a.cross(b);
        let far = (0..n)
            .map(|k| m.dot(poly[k]))
            .max_by(|p, q| p.abs().total_cmp(&q.abs()))
            .unwrap_or(0.0);
        if far == 0.0 || !far.is_finite() {
            lines.clear();
            return false;
        }
        let l = frame.line(m);
        lines.push(if far > 0.0 { l } else { l.flipped() });
    }
    true
}

/// Removes from `pieces` the convex region where every line of `lines` is positive.
fn subtract(pieces: &mut Vec<Window>, lines: &[Line2], id: u32) {
    let mut kept = Vec::with_capacity(pieces.len() + lines.len());
    for piece in pieces.drain(..) {
        if lines
            .iter()
            .any(|l| piece.verts.iter().all(|&p| l.side(p) != Sign::Positive))
        {
            kept.push(piece);
            continue;
        }
        let mut inside = piece;
        for l in lines {
            let (pos, neg) = split(&inside, l, id);
            if !neg.is_empty() {
                kept.push(neg);
            }
            inside = pos;
            if inside.is_empty() {
                break;
            }
        }
    }
    *pieces = kept;
}

/// Unit directions of a gnomonic polygon's vertices.
fn directions(frame: &LightFrame, poly: &[DVec2]) -> Vec<DVec3> {
    poly.iter()
        .map(|&p| frame.direction(p).normalize())
        .collect()
}

/// Lambert's closed form (Lambert 1760; Arvo 1995): the integral of `n · ω` over the spherical
/// polygon that the convex gnomonic polygon `poly` subtends, `½ |Σ Θ_i (n · γ_i)|`, with `Θ_i`
/// the angle between consecutive vertex directions and `γ_i` the unit normal of the plane
/// through them. Exact for the polygon; `poly` must lie where `n · ω ≥ 0`.
#[must_use]
pub fn cosine_integral(frame: &LightFrame, poly: &[DVec2], n: DVec3) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let d = directions(frame, poly);
    let mut sum = 0.0;
    for i in 0..d.len() {
        let (a, b) = (d[i], d[(i + 1) % d.len()]);
        let c = a.cross(b);
        let s = c.length();
        if s == 0.0 {
            continue;
        }
        sum += s.atan2(a.dot(b)) * n.dot(c) / s;
    }
    0.5 * sum.abs()
}

/// The solid angle of the spherical polygon that the convex gnomonic polygon `poly`
/// subtends: a fan of spherical triangles, each by Van Oosterom and Strackee's formula.
#[must_use]
pub fn solid_angle(frame: &LightFrame, poly: &[DVec2]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let d = directions(frame, poly);
    let mut sum = 0.0;
    for i in 1..d.len() - 1 {
        let (a, b, c) = (d[0], d[i], d[i + 1]);
        let num = a.dot(b.cross(c)).abs();
        let den = 1.0 + a.dot(b) + a.dot(c) + b.dot(c);
        sum += 2.0 * num.atan2(den);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_preserving_polygon_has_the_circle_area() {
        for sides in [3, 8, 64] {
            let p = area_preserving_polygon(0.3, sides);
            let a = crate::window::signed_area(&p);
            assert!(
                (a - std::f64::consts::PI * 0.09).abs() < 1e-14,
                "{sides}: {a}"
            );
        }
    }

    #[test]
    fn small_square_solid_angle_and_cosine() {
        let f = LightFrame::new(DVec3::ZERO, DVec3::Z);
        let h = 1e-3;
        let sq = crate::window::rect(-h, -h, h, h);
        let omega = solid_angle(&f, &sq);
        assert!((omega - 4.0 * h * h).abs() < 1e-11);
        // Seen along the normal, the cosine integral equals the solid angle to first order.
        let e = cosine_integral(&f, &sq, DVec3::Z);
        assert!((e - omega).abs() < 1e-11);
        // A whole hemisphere's worth: the gnomonic square of half-side 1e6 is almost all of it.
        let big = crate::window::rect(-1e6, -1e6, 1e6, 1e6);
        assert!((cosine_integral(&f, &big, DVec3::Z) - std::f64::consts::PI).abs() < 1e-5);
        assert!((solid_angle(&f, &big) - std::f64::consts::TAU).abs() < 1e-5);
    }
}

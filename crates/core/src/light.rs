//! Lights (thesis §2.3, "light sources"; docs/design.md, "Lights of any shape").
//!
//! Every stage asks the same few things of a light, and asks them here:
//!
//! * its **bounds** — the points whose convex hull, grown by a radius, holds it — for the
//!   area bundles' hulls ([`crate::area_bundle`]) and the BSP tree;
//! * its **view** from a point ([`Light::view`]): the frame of the light bundle, the
//!   silhouette as a convex polygon on the frame's gnomonic plane, and the depth of the plane
//!   behind which nothing can hide it ([`crate::light_bundle`]);
//! * its **radiance**, uniform over its surface and the directions it emits in.
//!
//! Two shapes:
//!
//! * a **sphere** (the thesis's lights): emits from every point in every outward direction;
//!   not an obstacle and not a scene triangle, so the camera sees it through its own
//!   silhouette at the BSP tree's leaves ([`crate::camera_bundles`]). Its silhouette seen from
//!   `x` is the tangent-cone circle, replaced by the area-preserving polygon of the quality's
//!   vertex count;
//! * a **polygon**: a convex planar polygon made of emitting scene triangles (an `area`
//!   emitter on a mesh, as Mitsuba's), emitting from its front face only. Its triangles are
//!   ordinary scene triangles — the camera, mirrors and gathers see them, and they hide other
//!   lights — so only its light bundles need it as a light. Its silhouette is itself, exactly:
//!   the frame looks along the polygon's normal (`w = −n`), so every point of the polygon lies
//!   at the same depth, the polygon's distance `h` from the apex, and projects to a polygon.
//!
//! Coplanar emitting triangles of one mesh sharing edges are joined into convex polygons
//! ([`polygon_lights`]), so a quad light is one light bundle, not two.

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use scene::Rgb;

use crate::light_bundle::{distance_to_triangle, LightFrame};
use crate::prepared::Triangle;

/// A light: a shape that emits a uniform radiance.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Its shape.
    pub shape: Shape,
    /// Emitted radiance `L` per channel, the same at every point and emitted direction.
    pub radiance: Rgb,
}

/// The shapes of lights.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere emitting outwards everywhere; not an obstacle.
    Sphere {
        /// The centre.
        center: DVec3,
        /// The radius, positive.
        radius: f64,
    },
    /// A convex planar polygon of emitting scene triangles, emitting from its front.
    Polygon(Polygon),
    /// A point emitting the light's `radiance` as its intensity (W sr⁻¹), in every direction
    /// or, with `spot`, into a cone (`scene::PunctualLight::Spot`'s falloff).
    Point {
        /// Where it is.
        position: DVec3,
        /// The spot's cone, if it is one.
        spot: Option<scene::PunctualLight>,
    },
    /// Light from infinitely far along `direction` (unit, the way it travels), the light's
    /// `radiance` being the irradiance it gives a surface facing it.
    Directional {
        /// The unit direction the light travels in.
        direction: DVec3,
        /// Points whose hull holds every segment from the scene towards the light: the
        /// scene's bounding box moved against `direction` by twice its diagonal.
        far: Vec<DVec3>,
    },
}

/// A convex planar polygon light ([`Shape::Polygon`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Corners, counter-clockwise seen from the front.
    pub verts: Vec<DVec3>,
    /// Unit normal of the front (the emitting side).
    pub normal: DVec3,
    /// The mean of the corners.
    pub centroid: DVec3,
    /// The scene triangles it is made of.
    pub triangles: Vec<u32>,
}

/// A light seen from one point: the frame and window of its light bundle.
#[derive(Clone, Debug, PartialEq)]
pub struct LightView {
    /// The frame: apex at the point, `w` towards the light.
    pub frame: LightFrame,
    /// The silhouette on the gnomonic plane, convex, counter-clockwise.
    pub window: Vec<DVec2>,
    /// The largest distance of a window vertex from the gnomonic origin: the window lies in
    /// the circle of this radius.
    pub bound: f64,
    /// Occluders count only in front of this depth along `w`: what lies behind it cannot hide
    /// the part of the light the apex sees.
    pub depth: f64,
    /// A lower bound on the distance from the apex to the light, and on how far the apex must
    /// move for the window's directions to turn by one radian (infinite for a directional
    /// light).
    pub dist: f64,
    /// For a light without extent (an empty `window`): what reaches the apex from the
    /// direction `w` when nothing hides it — `I / d²` (times a spot's falloff) for a point,
    /// the irradiance for a directional light — per unit of the light's `radiance`.
    pub point_weight: f64,
    /// Points whose convex hull, grown by `radius`, holds the light.
    pub hull: Vec<DVec3>,
    /// See `hull`.
    pub radius: f64,
}

impl LightView {
    /// The view of a sphere of radius `radius` whose centre lies at distance `dist` along
    /// `frame.w`, with `unit` the area-preserving polygon of the unit circle (`None` when the
    /// apex is inside the sphere).
    #[must_use]
    pub fn sphere(frame: &LightFrame, dist: f64, radius: f64, unit: &[DVec2]) -> Option<Self> {
        if dist <= radius {
            return None;
        }
        let tan_alpha = radius / (dist * dist - radius * radius).sqrt();
        let window: Vec<DVec2> = unit.iter().map(|&p| p * tan_alpha).collect();
        Some(Self {
            frame: *frame,
            bound: window[0].length(),
            window,
            // The tangent circle lies at depth (d² − r²)/d along w.
            depth: (dist * dist - radius * radius) / dist,
            dist,
            hull: vec![frame.apex + frame.w * dist],
            radius,
            point_weight: 0.0,
        })
    }

    /// Whether the light has no extent (a point or directional light: a visibility test).
    #[must_use]
    pub fn is_point(&self) -> bool {
        self.window.is_empty()
    }
}

impl Light {
    /// A sphere light.
    #[must_use]
    pub fn sphere(center: DVec3, radius: f64, radiance: Rgb) -> Self {
        Self {
            shape: Shape::Sphere { center, radius },
            radiance,
        }
    }

    /// A point light (`spot`: a `scene::PunctualLight::Spot`, for its cone).
    #[must_use]
    pub fn point(position: DVec3, intensity: Rgb, spot: Option<scene::PunctualLight>) -> Self {
        Self {
            shape: Shape::Point { position, spot },
            radiance: intensity,
        }
    }

    /// A directional light in a scene with bounds `lo..hi`.
    #[must_use]
    pub fn directional(direction: DVec3, irradiance: Rgb, lo: DVec3, hi: DVec3) -> Self {
        let reach = 2.0 * (hi - lo).length().max(1e-300);
        let far = (0..8)
            .map(|k| {
                let c = DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                );
                c - direction * reach
            })
            .collect();
        Self {
            shape: Shape::Directional { direction, far },
            radiance: irradiance,
        }
    }

    /// The centre of a sphere, the centroid of a polygon, a point light's position, the
    /// centre of a directional light's far points.
    #[must_use]
    pub fn centre(&self) -> DVec3 {
        match &self.shape {
            Shape::Sphere { center, .. } => *center,
            Shape::Polygon(p) => p.centroid,
            Shape::Point { position, .. } => *position,
            Shape::Directional { far, .. } => far.iter().copied().sum::<DVec3>() / far.len() as f64,
        }
    }

    /// Points whose convex hull, grown by the radius returned, holds the light (for a
    /// directional light: every segment from the scene towards it).
    #[must_use]
    pub fn hull(&self) -> (&[DVec3], f64) {
        match &self.shape {
            Shape::Sphere { center, radius } => (std::slice::from_ref(center), *radius),
            Shape::Polygon(p) => (&p.verts, 0.0),
            Shape::Point { position, .. } => (std::slice::from_ref(position), 0.0),
            Shape::Directional { far, .. } => (far, 0.0),
        }
    }

    /// The axis-aligned bounds `(min, max)`.
    #[must_use]
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let (points, r) = self.hull();
        let lo = points.iter().copied().fold(DVec3::INFINITY, DVec3::min);
        let hi = points.iter().copied().fold(DVec3::NEG_INFINITY, DVec3::max);
        (lo - DVec3::splat(r), hi + DVec3::splat(r))
    }

    /// The scene triangles the light is made of (none but for a polygon).
    #[must_use]
    pub fn triangles(&self) -> &[u32] {
        match &self.shape {
            Shape::Polygon(p) => &p.triangles,
            _ => &[],
        }
    }

    /// Whether no point of the light lies strictly above the plane through `a` with unit
    /// normal `n`: a surface there facing `n` receives nothing from it.
    #[must_use]
    pub fn wholly_below(&self, n: DVec3, a: DVec3) -> bool {
        self.side_of_plane(n, a) == 1
    }

    /// Which side of the plane through `a` with unit normal `n` the light lies on: 0 wholly
    /// above (strictly), 1 wholly below or level (no point strictly above), 2 on both sides.
    #[must_use]
    pub fn side_of_plane(&self, n: DVec3, a: DVec3) -> u8 {
        if let Shape::Directional { direction, .. } = self.shape {
            return u8::from(n.dot(direction) >= 0.0);
        }
        let (points, r) = self.hull();
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
                let h = n.dot(p - a);
                (lo.min(h), hi.max(h))
            });
        if lo > r {
            0
        } else if hi <= -r {
            1
        } else {
            2
        }
    }

    /// Whether the light sends nothing to any point of `region`: a polygon whose front every
    /// point of the region is behind or level with.
    #[must_use]
    pub fn faces_away_from(&self, region: &[DVec3]) -> bool {
        match &self.shape {
            Shape::Sphere { .. } | Shape::Point { .. } | Shape::Directional { .. } => false,
            Shape::Polygon(p) => region.iter().all(|&q| p.normal.dot(q - p.centroid) <= 0.0),
        }
    }

    /// The distance from `x` to the light's surface (a lower bound).
    #[must_use]
    pub fn distance(&self, x: DVec3) -> f64 {
        match &self.shape {
            Shape::Sphere { center, radius } => (*center - x).length() - radius,
            Shape::Polygon(p) => p.distance(x),
            Shape::Point { position, .. } => (*position - x).length(),
            Shape::Directional { .. } => f64::INFINITY,
        }
    }

    /// The light seen from `apex` (`unit`: the area-preserving polygon of the unit circle that
    /// stands for a sphere's silhouette); `None` when the apex is inside a sphere, or not in
    /// front of a polygon.
    #[must_use]
    pub fn view(&self, apex: DVec3, unit: &[DVec2]) -> Option<LightView> {
        match &self.shape {
            Shape::Sphere { center, radius } => {
                let to = *center - apex;
                let dist = to.length();
                if dist <= *radius {
                    return None;
                }
                LightView::sphere(&LightFrame::new(apex, to / dist), dist, *radius, unit)
            }
            Shape::Polygon(p) => p.view(apex),
            Shape::Point { position, spot } => {
                let to = *position - apex;
                let d = to.length();
                if d <= 0.0 {
                    return None;
                }
                let w = to / d;
                let falloff = spot.as_ref().map_or(1.0, |s| match s {
                    scene::PunctualLight::Spot { axis, .. } => s.falloff(-w.dot(*axis)),
                    _ => 1.0,
                });
                if falloff <= 0.0 {
                    return None;
                }
                Some(LightView {
                    frame: LightFrame::new(apex, w),
                    window: Vec::new(),
                    bound: 0.0,
                    depth: d,
                    dist: d,
                    hull: vec![*position],
                    radius: 0.0,
                    point_weight: falloff / (d * d),
                })
            }
            Shape::Directional { direction, far } => Some(LightView {
                frame: LightFrame::new(apex, -*direction),
                window: Vec::new(),
                bound: 0.0,
                depth: f64::MAX,
                dist: f64::INFINITY,
                hull: far.clone(),
                radius: 0.0,
                point_weight: 1.0,
            }),
        }
    }
}

impl Polygon {
    /// The distance from `x` to the polygon.
    #[must_use]
    pub fn distance(&self, x: DVec3) -> f64 {
        (1..self.verts.len() - 1)
            .map(|i| distance_to_triangle(x, &[self.verts[0], self.verts[i], self.verts[i + 1]]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The polygon seen from `apex`, looking along its normal.
    #[must_use]
    pub fn view(&self, apex: DVec3) -> Option<LightView> {
        let h = self.normal.dot(apex - self.centroid);
        let scale = self
            .verts
            .iter()
            .map(|p| p.abs().max_element())
            .fold(apex.abs().max_element(), f64::max);
        // Level with the plane (to rounding) or behind it, the apex receives nothing.
        if h.is_nan() || h <= 1e-12 * scale {
            return None;
        }
        let w = -self.normal;
        let frame = LightFrame::new(apex, w);
        let mut window: Vec<DVec2> = self
            .verts
            .iter()
            .map(|&p| {
                let r = p - apex;
                let z = r.dot(w).max(h * 0.5);
                DVec2::new(r.dot(frame.u) / z, r.dot(frame.v) / z)
            })
            .collect();
        if crate::window::signed_area(&window) < 0.0 {
            window.reverse();
        }
        let bound = window.iter().map(|p| p.length()).fold(0.0, f64::max);
        Some(LightView {
            frame,
            window,
            bound,
            depth: h,
            dist: self.distance(apex).max(h),
            hull: self.verts.clone(),
            radius: 0.0,
            point_weight: 0.0,
        })
    }
}

/// The polygon lights of the emitting triangles: `emission[t]` is triangle `t`'s emitted
/// radiance (or `None`), `mesh[t]` its mesh. Triangles of one mesh and radiance with the same
/// normal that share edges (the same two corners, run the other way) and lie in one plane
/// form regions; a region whose outline is one convex loop is one light (corners where the
/// outline runs straight on are dropped), and any other region is cut greedily into convex
/// parts, a light each. The result depends only on the triangles, in their order.
#[must_use]
pub fn polygon_lights(
    triangles: &[Triangle],
    emission: &[Option<Rgb>],
    mesh: &[u32],
) -> Vec<Light> {
    // Directed edge → the emitting triangle that runs it.
    let mut edges: EdgeMap = HashMap::new();
    for (t, tri) in triangles.iter().enumerate() {
        if emission[t].is_some() {
            for i in 0..3 {
                edges.insert((bits(tri.v[i]), bits(tri.v[(i + 1) % 3])), t as u32);
            }
        }
    }
    // Whether triangle `o` may join a region grown from `t`, across edge a → b of it.
    let joins = |t: usize, o: usize, a: DVec3, b: DVec3| {
        let (tri, other) = (&triangles[t], &triangles[o]);
        let far = other
            .v
            .into_iter()
            .find(|&p| p != a && p != b)
            .unwrap_or(other.v[0]);
        let scale = tri
            .v
            .iter()
            .map(|p| p.abs().max_element())
            .fold(far.abs().max_element(), f64::max);
        emission[o] == emission[t]
            && mesh[o] == mesh[t]
            && (other.ng - tri.ng).length() <= 1e-12
            && tri.ng.dot(far - a).abs() <= 1e-12 * scale
    };
    let mut used = vec![false; triangles.len()];
    let mut lights = Vec::new();
    for t in 0..triangles.len() {
        let Some(radiance) = emission[t] else {
            continue;
        };
        if used[t] {
            continue;
        }
        // The region: flood fill across joinable shared edges.
        let mut region = vec![t];
        used[t] = true;
        let mut k = 0;
        while k < region.len() {
            let r = region[k];
            k += 1;
            let v = triangles[r].v;
            for i in 0..3 {
                let (a, b) = (v[i], v[(i + 1) % 3]);
                if let Some(&o) = edges.get(&(bits(b), bits(a))) {
                    let o = o as usize;
                    if !used[o] && joins(r, o, a, b) {
                        used[o] = true;
                        region.push(o);
                    }
                }
            }
        }
        region.sort_unstable();
        let normal = triangles[t].ng;
        let parts = match convex_outline(triangles, &region, &edges, normal) {
            Some(outline) => vec![(outline, region.iter().map(|&r| r as u32).collect())],
            None => convex_parts(triangles, &region, &edges, normal),
        };
        for (verts, members) in parts {
            let centroid = verts.iter().copied().sum::<DVec3>() / verts.len() as f64;
            lights.push(Light {
                shape: Shape::Polygon(Polygon {
                    verts,
                    normal,
                    centroid,
                    triangles: members,
                }),
                radiance,
            });
        }
    }
    lights
}

type EdgeMap = HashMap<([u64; 3], [u64; 3]), u32>;

fn bits(p: DVec3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// The outline of `region` (sorted triangle indices) when it is one convex loop, with the
/// corners where it runs straight on dropped.
fn convex_outline(
    triangles: &[Triangle],
    region: &[usize],
    edges: &EdgeMap,
    normal: DVec3,
) -> Option<Vec<DVec3>> {
    let inside = |t: u32| region.binary_search(&(t as usize)).is_ok();
    // Boundary edges: the reverse is not run by a triangle of the region.
    let mut next: HashMap<[u64; 3], DVec3> = HashMap::new();
    let mut start = None;
    for &r in region {
        let v = triangles[r].v;
        for i in 0..3 {
            let (a, b) = (v[i], v[(i + 1) % 3]);
            if edges.get(&(bits(b), bits(a))).is_some_and(|&o| inside(o)) {
                continue;
            }
            // Two boundary edges from one corner: not one simple loop.
            if next.insert(bits(a), b).is_some() {
                return None;
            }
            start.get_or_insert(a);
        }
    }
    let start = start?;
    let mut loop_ = vec![start];
    let mut p = start;
    loop {
        let q = *next.get(&bits(p))?;
        if q == start {
            break;
        }
        if loop_.len() > next.len() {
            return None;
        }
        loop_.push(q);
        p = q;
    }
    if loop_.len() != next.len() {
        return None;
    }
    let n = loop_.len();
    let turn = |i: usize| {
        let (a, b, c) = (loop_[(i + n - 1) % n], loop_[i], loop_[(i + 1) % n]);
        (
            (b - a).cross(c - b).dot(normal),
            (b - a).length() * (c - b).length(),
        )
    };
    let mut kept = Vec::with_capacity(n);
    for (i, &corner) in loop_.iter().enumerate() {
        let (t, scale) = turn(i);
        if t < -1e-12 * scale {
            return None;
        }
        if t > 1e-12 * scale {
            kept.push(corner);
        }
    }
    (kept.len() >= 3).then_some(kept)
}

/// A region that is not one convex loop, cut into convex parts: each grows from its first
/// free triangle across shared edges while the union stays convex.
fn convex_parts(
    triangles: &[Triangle],
    region: &[usize],
    edges: &EdgeMap,
    normal: DVec3,
) -> Vec<(Vec<DVec3>, Vec<u32>)> {
    let inside = |t: u32| region.binary_search(&(t as usize)).is_ok();
    let mut used: HashMap<usize, bool> = region.iter().map(|&r| (r, false)).collect();
    let mut out = Vec::new();
    for &t in region {
        if used[&t] {
            continue;
        }
        used.insert(t, true);
        let mut verts: Vec<DVec3> = triangles[t].v.to_vec();
        let mut members = vec![t as u32];
        let mut grew = true;
        while grew {
            grew = false;
            for i in 0..verts.len() {
                let (a, b) = (verts[i], verts[(i + 1) % verts.len()]);
                let Some(&o) = edges.get(&(bits(b), bits(a))) else {
                    continue;
                };
                if !inside(o) || used[&(o as usize)] {
                    continue;
                }
                let other = &triangles[o as usize];
                let far = other
                    .v
                    .into_iter()
                    .find(|&p| p != a && p != b)
                    .unwrap_or(other.v[0]);
                let mut grown = verts.clone();
                grown.insert(i + 1, far);
                if convex(&grown, normal) {
                    verts = grown;
                    members.push(o);
                    used.insert(o as usize, true);
                    grew = true;
                    break;
                }
            }
        }
        members.sort_unstable();
        out.push((verts, members));
    }
    out
}

/// Whether the polygon `verts` (counter-clockwise about `normal`) is convex: every corner
/// turns left or runs straight on.
fn convex(verts: &[DVec3], normal: DVec3) -> bool {
    let n = verts.len();
    (0..n).all(|i| {
        let (a, b, c) = (verts[i], verts[(i + 1) % n], verts[(i + 2) % n]);
        let turn = (b - a).cross(c - b).dot(normal);
        turn >= -1e-12 * (b - a).length() * (c - b).length()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(v: [DVec3; 3]) -> Triangle {
        Triangle {
            v,
            n: None,
            ng: (v[1] - v[0]).cross(v[2] - v[0]).normalize(),
            material: 0,
            uv: None,
        }
    }

    #[test]
    fn a_quad_of_two_triangles_is_one_light_and_an_l_shape_two() {
        let p = |x: f64, z: f64| DVec3::new(x, 1.0, z);
        // Facing down (-y): counter-clockwise seen from below.
        let quad = [
            tri([p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)]),
            tri([p(0.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]),
        ];
        assert!(quad[0].ng.y < 0.0);
        let e = [Some(Rgb::ONE); 2];
        let lights = polygon_lights(&quad, &e, &[0, 0]);
        assert_eq!(lights.len(), 1);
        let Shape::Polygon(poly) = &lights[0].shape else {
            panic!()
        };
        assert_eq!(poly.verts.len(), 4);
        assert_eq!(poly.triangles, vec![0, 1]);
        // Other meshes or radiances do not join.
        assert_eq!(polygon_lights(&quad, &e, &[0, 1]).len(), 2);
        assert_eq!(
            polygon_lights(&quad, &[Some(Rgb::ONE), Some(Rgb::ZERO)], &[0, 0]).len(),
            2
        );
        // An L of three unit squares (six triangles) is not convex: at least two lights, which
        // together hold all six triangles once.
        let sq = |x: f64, z: f64| {
            [
                tri([p(x, z), p(x + 1.0, z), p(x + 1.0, z + 1.0)]),
                tri([p(x, z), p(x + 1.0, z + 1.0), p(x, z + 1.0)]),
            ]
        };
        let l: Vec<Triangle> = [sq(0.0, 0.0), sq(1.0, 0.0), sq(0.0, 1.0)].concat();
        let lights = polygon_lights(&l, &[Some(Rgb::ONE); 6], &[0; 6]);
        assert!(lights.len() >= 2);
        let mut all: Vec<u32> = lights.iter().flat_map(|l| l.triangles().to_vec()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..6).collect::<Vec<u32>>());
        for light in &lights {
            let Shape::Polygon(poly) = &light.shape else {
                panic!()
            };
            assert!(convex(&poly.verts, poly.normal));
        }
    }

    #[test]
    fn a_fan_is_one_light_of_its_outline() {
        // A disk of 16 fan triangles around its centre, facing +z: the centre and no other
        // corner is dropped.
        let n = 16;
        let rim = |i: u32| {
            let t = std::f64::consts::TAU * f64::from(i % n) / f64::from(n);
            DVec3::new(t.cos(), t.sin(), 0.0)
        };
        let fan: Vec<Triangle> = (0..n)
            .map(|i| tri([DVec3::ZERO, rim(i), rim(i + 1)]))
            .collect();
        let lights = polygon_lights(
            &fan,
            &vec![Some(Rgb::ONE); n as usize],
            &vec![0; n as usize],
        );
        assert_eq!(lights.len(), 1);
        let Shape::Polygon(poly) = &lights[0].shape else {
            panic!()
        };
        assert_eq!(poly.verts.len(), n as usize);
        assert!(!poly.verts.contains(&DVec3::ZERO));
        assert_eq!(poly.triangles.len(), n as usize);
    }

    #[test]
    fn a_square_seen_from_its_axis_is_a_centred_square() {
        let poly = Polygon {
            verts: vec![
                DVec3::new(-1.0, 0.0, -1.0),
                DVec3::new(-1.0, 0.0, 1.0),
                DVec3::new(1.0, 0.0, 1.0),
                DVec3::new(1.0, 0.0, -1.0),
            ],
            normal: DVec3::NEG_Y,
            centroid: DVec3::ZERO,
            triangles: vec![],
        };
        let v = poly.view(DVec3::new(0.0, -2.0, 0.0)).unwrap();
        assert_eq!(v.depth, 2.0);
        assert!(crate::window::signed_area(&v.window) > 0.0);
        assert!((crate::window::signed_area(&v.window) - 1.0).abs() < 1e-12);
        assert!((v.bound - 0.5f64.sqrt()).abs() < 1e-12);
        // Behind or level with it: nothing.
        assert!(poly.view(DVec3::new(0.0, 1.0, 0.0)).is_none());
        assert!(poly.view(DVec3::new(3.0, 0.0, 0.0)).is_none());
    }
}

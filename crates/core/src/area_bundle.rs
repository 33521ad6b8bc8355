//! Area bundles to lights (thesis §2.2, bundles from a source triangle; §2.5, cutting edges;
//! docs/design.md, "Lights and soft shadows").
//!
//! A confined camera bundle sees a convex region `Q` of its triangle. The child bundle
//! `Q → S` to a sphere light `S` holds every segment from a point of `Q` to a point of `S`,
//! so it lies in the convex hull of `Q ∪ S`, and its cutting edges are the edges of the
//! triangles that meet that hull. They are found through the BSP tree's subtree bounds with
//! a conservative separating-axis test: a box or fragment is left out only when some axis
//! separates it from the hull, whose extent along any axis `a` is known exactly,
//! `[min(min q·a, c·a − r), max(max q·a, c·a + r)]`. The axes are the coordinate axes, the
//! source triangle's normal, the direction from `Q` to the light, one per edge of `Q` (the
//! normal of the plane through the edge and the light's centre) and, for a fragment, its own
//! plane's normal.
//!
//! Then, exactly: a triangle none of whose corners lies strictly on the lit side of the
//! source triangle's plane cannot block a ray that leaves `Q` towards that side (it is
//! dropped, which also drops coplanar neighbours); the source triangle itself never blocks.
//!
//! No candidate: the area bundle is **fully lit** and its shading points do no shadow work.
//! Candidates: it is a **penumbra** bundle, and each shading point subtracts their projections
//! ([`crate::light_bundle`]). A light wholly below the lit side gives no bundle (**empty**).

use glam::DVec3;
use pga::predicates::orient3d;
use pga::Sign;

use crate::bsp::{Aabb, Item};
use crate::prepared::PreparedScene;

/// The kinds of area bundle, as counted by the statistics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AreaClass {
    /// The light is wholly behind the source surface: no bundle.
    Empty,
    /// No triangle meets the hull of `Q ∪ S`: every point of `Q` sees the whole light (up to
    /// its horizon).
    FullyLit,
    /// Some triangles may hide part of the light from some points of `Q`.
    Penumbra,
}

/// A candidate occluder of an area bundle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Its corners, counter-clockwise seen from its front.
    pub v: [DVec3; 3],
    /// Its unit normal.
    pub normal: DVec3,
    /// Whether it belongs to a closed mesh, so that a light bundle whose apex lies behind it
    /// may skip it ([`PreparedScene::closed`]).
    pub cull_back: bool,
    /// Its triangle's index in the scene (`u32::MAX` if it is none of the scene's).
    pub id: u32,
    /// Its corners' welded vertex ids ([`crate::connectivity::Connectivity::corners`]), so
    /// that light bundles cancel the edges it shares; `[u32::MAX; 3]`: shares none.
    pub corners: [u32; 3],
    /// A bound on how far `normal` may turn from the exact normal of the plane through `v`
    /// (radians, from rounding; [`normal_error`]): where `normal · (x − v[0])` is clear of
    /// what that allows, its sign is the exact side of `x` without the exact predicate.
    pub tilt: f32,
}

impl Candidate {
    /// A candidate that is never skipped.
    #[must_use]
    pub fn new(v: [DVec3; 3]) -> Self {
        let normal = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
        Self {
            v,
            normal,
            cull_back: false,
            id: u32::MAX,
            corners: [u32::MAX; 3],
            tilt: normal_error(&v, normal),
        }
    }

    /// The exact side of `x` against its plane: [`Sign::Positive`] in front (where its
    /// counter-clockwise normal points), by the floating-point distance where that is clear
    /// of the rounding [`Candidate::tilt`] bounds, else by the exact predicate.
    #[inline]
    #[must_use]
    pub fn side(&self, x: DVec3) -> Sign {
        let a = self.v[0];
        let d = self.normal.dot(x - a);
        // |x − a| ≤ |x|₁ + |a|₁; the distance's own rounding is below 1e-15 of that.
        let reach = x.abs().element_sum() + a.abs().element_sum();
        let tol = (2.0 * f64::from(self.tilt) + 1e-13) * reach;
        if d > tol {
            Sign::Positive
        } else if d < -tol {
            Sign::Negative
        } else {
            orient3d(a, self.v[1], self.v[2], x)
        }
    }
}

/// A bound on the angle between `normal` (a unit normal of triangle `v`'s front, computed in
/// floating point from any of its plane's points) and the exact normal of its plane: the
/// triangle's own cross product's components are rounded by a few ulps of `|b − a| |c − a|`,
/// which turns it by that over its length, normalising adds a few ulps more, and `normal`
/// lies that far (measured, with a margin) from it. Infinite (never trusted) for a degenerate
/// triangle or a `normal` not of unit length.
#[must_use]
pub fn normal_error(v: &[DVec3; 3], normal: DVec3) -> f32 {
    let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
    let n = e1.cross(e2);
    let cross = n.length();
    if cross.is_nan() || cross <= 0.0 || (normal.length() - 1.0).abs() > 1e-12 {
        return f32::INFINITY;
    }
    let own = 8.0 * f64::EPSILON * e1.length() * e2.length() / cross + 8.0 * f64::EPSILON;
    let apart = (normal - n / cross).length() * (1.0 + 1e-6) + 4.0 * f64::EPSILON;
    let turn = own + apart;
    // Rounded up to f32.
    let t = turn as f32;
    if f64::from(t) < turn {
        t * (1.0 + f32::EPSILON)
    } else {
        t
    }
}

/// The area bundle from a region of one triangle to one light.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaBundle {
    /// The light, by index.
    pub light: u32,
    /// Its class.
    pub class: AreaClass,
    /// The candidate occluders (empty unless [`AreaClass::Penumbra`]), nearest first.
    pub candidates: Vec<Candidate>,
    /// The unit normal of the source triangle on its lit side.
    pub normal: DVec3,
}

impl AreaBundle {
    /// Whether a point takes this bundle's occluders from its region's prepared list
    /// ([`crate::light_bundle::SharedEdges`]) rather than from the bundle itself: a penumbra
    /// bundle of more candidates than [`RESTRICT_MAX`], which is not restricted to parts.
    #[must_use]
    pub fn uses_shared(&self) -> bool {
        self.class == AreaClass::Penumbra && self.candidates.len() > RESTRICT_MAX
    }

    /// The area bundle from `part`, a convex part of this bundle's region, to the same light:
    /// the candidates that meet the hull of `part` and the light (a subset of these).
    #[must_use]
    pub fn restrict(&self, scene: &PreparedScene, part: &[DVec3]) -> AreaBundle {
        // Many candidates: a part rarely leaves out enough of them to pay for the test.
        if self.class != AreaClass::Penumbra || self.candidates.len() > RESTRICT_MAX {
            return self.clone();
        }
        let (points, radius) = scene.lights[self.light as usize].hull();
        let hull = Hull::new(part, points, radius, self.normal);
        let candidates: Vec<Candidate> = self
            .candidates
            .iter()
            .filter(|c| !hull.misses_polygon(&c.v[..], Some(c.normal)))
            .copied()
            .collect();
        AreaBundle {
            light: self.light,
            class: if candidates.is_empty() {
                AreaClass::FullyLit
            } else {
                AreaClass::Penumbra
            },
            candidates,
            normal: self.normal,
        }
    }
}

/// Area bundles with more candidates than this are not restricted to parts of their region
/// ([`AreaBundle::restrict`] returns them whole, which is sound).
pub const RESTRICT_MAX: usize = 256;

/// The most edges of a region's outline whose planes serve as separating axes.
const MAX_RING_AXES: usize = 12;

/// The hull of a region and a light (points grown by a radius: a sphere's centre and radius,
/// a polygon's corners), by its exact extent along a set of axes.
pub(crate) struct Hull<'a> {
    region: &'a [DVec3],
    /// A ball holding the region: centre and radius.
    ball: (DVec3, f64),
    light: Vec<DVec3>,
    radius: f64,
    axes: Vec<(DVec3, f64, f64)>,
    margin: f64,
}

impl<'a> Hull<'a> {
    /// The hull of `region` (points) and the light `light` (points, each grown by `radius`);
    /// `normal` is one more separating axis (any is sound).
    pub(crate) fn new(region: &'a [DVec3], light: &[DVec3], radius: f64, normal: DVec3) -> Self {
        let centre = light.iter().copied().sum::<DVec3>() / light.len() as f64;
        let qc = region.iter().copied().sum::<DVec3>() / region.len() as f64;
        let reach = region
            .iter()
            .map(|q| (*q - qc).length())
            .fold(0.0, f64::max);
        let mut h = Self {
            region,
            ball: (qc, reach * (1.0 + 1e-12)),
            light: light.to_vec(),
            radius,
            axes: Vec::with_capacity(6 + region.len()),
            margin: 0.0,
        };
        // The tight axes first, so that a miss is found soon: towards the light, a sphere's
        // tangent planes along the region's outline, the outline's planes through the
        // light's centre, then its normal and the coordinate axes.
        let mut axes = Vec::with_capacity(6 + region.len());
        if let Some(w) = (centre - qc).try_normalize() {
            axes.push(w);
        }
        // A region of many points (pieces of several triangles) is ringed by its outline
        // seen from the light: the convex hull of its points projected along the direction
        // to the light. Any axis separates soundly; these are the tight ones.
        let ring: Vec<DVec3> = if region.len() > 8 {
            outline(region, centre - qc)
        } else {
            region.to_vec()
        };
        let mut edges: Vec<(f64, DVec3)> = (0..ring.len())
            .filter_map(|i| {
                let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                let n = (b - a).cross(centre - (a + b) * 0.5).try_normalize()?;
                Some(((b - a).length(), if n.dot(qc - a) > 0.0 { -n } else { n }))
            })
            .collect();
        // Any subset of axes separates soundly: a long outline keeps its longest edges.
        if edges.len() > MAX_RING_AXES {
            edges.sort_by(|p, q| q.0.total_cmp(&p.0));
            edges.truncate(MAX_RING_AXES);
        }
        // A sphere's tangent planes through the outline's edges bound the hull tightly near
        // the region, where the planes through the edges and the centre (grown by the
        // radius) leave a band as wide as the light (on a scan, that band held half of an
        // area bundle's candidates). Each is the unit `n ⊥ b − a` with `n · (c − a) = −r`
        // that has the region's centroid on its inner side.
        if radius > 0.0 && light.len() == 1 {
            for i in 0..ring.len() {
                let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                let Some(e) = (b - a).try_normalize() else {
                    continue;
                };
                let d = (centre - a) - e * (centre - a).dot(e);
                let l = d.length();
                if l <= radius * (1.0 + 1e-9) {
                    continue;
                }
                let (u, alpha) = (d / l, -radius / l);
                let v = e.cross(u);
                let beta = (1.0 - alpha * alpha).max(0.0).sqrt();
                for n in [u * alpha + v * beta, u * alpha - v * beta] {
                    if n.dot(qc - a) < 0.0 {
                        axes.push(n);
                    }
                }
            }
        }
        axes.extend(edges.into_iter().map(|(_, n)| n));
        axes.extend([normal, DVec3::X, DVec3::Y, DVec3::Z]);
        let scale = region.iter().map(|q| q.abs().max_element()).fold(
            light
                .iter()
                .map(|p| p.abs().max_element())
                .fold(0.0, f64::max)
                + radius,
            f64::max,
        );
        h.margin = 1e-9 * scale;
        h.axes = axes
            .into_iter()
            .map(|a| {
                let (lo, hi) = h.extent(a);
                (a, lo, hi)
            })
            .collect();
        h
    }

    /// The hull's extent along `a` (unit), exactly for a region of a few points, else
    /// bounded through the region's bounding sphere (wider, so still sound).
    fn extent_bound(&self, a: DVec3) -> (f64, f64) {
        if self.region.len() <= 8 {
            return self.extent(a);
        }
        let (lo, hi) = self.light_extent(a);
        let m = self.ball.0.dot(a);
        (lo.min(m - self.ball.1), hi.max(m + self.ball.1))
    }

    /// The light's extent along `a` (unit).
    fn light_extent(&self, a: DVec3) -> (f64, f64) {
        let (lo, hi) = self
            .light
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let d = p.dot(a);
                (lo.min(d), hi.max(d))
            });
        (lo - self.radius, hi + self.radius)
    }

    /// The hull's exact extent along `a` (unit).
    fn extent(&self, a: DVec3) -> (f64, f64) {
        self.region
            .iter()
            .fold(self.light_extent(a), |(lo, hi), q| {
                let d = q.dot(a);
                (lo.min(d), hi.max(d))
            })
    }

    fn separates(&self, lo: f64, hi: f64, h_lo: f64, h_hi: f64) -> bool {
        hi < h_lo - self.margin || lo > h_hi + self.margin
    }

    /// Whether the hull misses the box from `lo` to `hi` (soundly: `false` when unsure).
    pub(crate) fn misses_bounds(&self, lo: DVec3, hi: DVec3) -> bool {
        self.misses_box(&Aabb { lo, hi })
    }

    fn misses_box(&self, b: &Aabb) -> bool {
        if b.lo.x > b.hi.x {
            return true;
        }
        let (c, e) = ((b.lo + b.hi) * 0.5, (b.hi - b.lo) * 0.5);
        self.axes.iter().any(|&(a, h_lo, h_hi)| {
            let (m, r) = (c.dot(a), e.dot(a.abs()));
            self.separates(m - r, m + r, h_lo, h_hi)
        })
    }

    /// Whether the hull misses the convex polygon `poly` (with its unit `normal`, if known;
    /// soundly: `false` when unsure).
    pub(crate) fn misses_polygon(&self, poly: &[DVec3], normal: Option<DVec3>) -> bool {
        let range = |a: DVec3| {
            poly.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let d = p.dot(a);
                    (lo.min(d), hi.max(d))
                })
        };
        if self.axes.iter().any(|&(a, h_lo, h_hi)| {
            let (lo, hi) = range(a);
            self.separates(lo, hi, h_lo, h_hi)
        }) {
            return true;
        }
        normal.is_some_and(|n| {
            let (lo, hi) = range(n);
            let (h_lo, h_hi) = self.extent_bound(n);
            self.separates(lo, hi, h_lo, h_hi)
        })
    }
}

/// The points of `points` on the convex hull of their projections along `w`, in order
/// around it.
fn outline(points: &[DVec3], w: DVec3) -> Vec<DVec3> {
    let w = w.normalize_or_zero();
    if w == DVec3::ZERO {
        return points.to_vec();
    }
    let u = w.any_orthonormal_vector();
    let v = w.cross(u);
    let flat: Vec<glam::DVec2> = points
        .iter()
        .map(|p| glam::DVec2::new(p.dot(u), p.dot(v)))
        .collect();
    let hull = crate::window::convex_hull(&flat);
    hull.iter()
        .filter_map(|h| flat.iter().position(|f| f == h).map(|i| points[i]))
        .collect()
}

/// The area bundles `bundles` restricted to `region` ([`AreaBundle::restrict`]), lent as they
/// are where restricting would change none of them (no penumbra bundle with at most
/// [`RESTRICT_MAX`] candidates); `region` is only made then.
#[must_use]
pub fn restrict_all<'b>(
    scene: &PreparedScene,
    bundles: &'b [AreaBundle],
    region: impl FnOnce() -> Option<Vec<DVec3>>,
) -> std::borrow::Cow<'b, [AreaBundle]> {
    use std::borrow::Cow;
    if bundles
        .iter()
        .all(|b| b.class != AreaClass::Penumbra || b.candidates.len() > RESTRICT_MAX)
    {
        return Cow::Borrowed(bundles);
    }
    match region() {
        Some(r) => Cow::Owned(bundles.iter().map(|b| b.restrict(scene, &r)).collect()),
        None => Cow::Borrowed(bundles),
    }
}

/// The area bundle from region `region` (a convex polygon on triangle `source`, in 3D) to
/// light `light`, where the lit side of the source's plane is the side of point `viewer`
/// (the eye that sees the region). `viewer` must not lie in the source's plane.
#[must_use]
pub fn area_bundle(
    scene: &PreparedScene,
    source: u32,
    region: &[DVec3],
    viewer: DVec3,
    light: u32,
) -> AreaBundle {
    let tri = &scene.triangles[source as usize];
    let [a, b, c] = tri.v;
    let lit = orient3d(a, b, c, viewer);
    // orient3d(a, b, c, p) > 0 on the side the counter-clockwise normal points to.
    let normal = if lit == Sign::Positive {
        tri.ng
    } else {
        -tri.ng
    };
    if lit == Sign::Zero {
        return AreaBundle {
            light,
            class: AreaClass::Empty,
            candidates: Vec::new(),
            normal,
        };
    }
    collect(
        scene,
        &[Source {
            triangle: source,
            lit,
            normal,
        }],
        true,
        region,
        light,
    )
}

/// The area bundle to light `light` from `region`, points on several triangles of one
/// surface (a pixel's pieces on a smooth or flat mesh), each given with its unit normal on
/// the side the camera sees: the triangles that can hide part of the light from a ray that
/// leaves any of them on its lit side. The sources themselves are candidates (one may hide
/// light from another's points); a light bundle skips a point's own triangle
/// ([`crate::shading::Shading::shade_point_shared`]).
#[must_use]
pub fn area_bundle_of_surface(
    scene: &PreparedScene,
    sources: &[(u32, DVec3)],
    region: &[DVec3],
    light: u32,
) -> AreaBundle {
    let mut list: Vec<Source> = sources
        .iter()
        .map(|&(t, normal)| Source {
            triangle: t,
            lit: if normal.dot(scene.triangles[t as usize].ng) > 0.0 {
                Sign::Positive
            } else {
                Sign::Negative
            },
            normal,
        })
        .collect();
    list.sort_by_key(|s| s.triangle);
    list.dedup_by_key(|s| s.triangle);
    collect(scene, &list, false, region, light)
}

thread_local! {
    /// Per thread: a query's stamp, and per triangle the stamp of the last query that took it.
    static SEEN: std::cell::RefCell<(u32, Vec<u32>)> = const { std::cell::RefCell::new((0, Vec::new())) };
}

/// A source triangle of an area bundle, with the side it is lit on.
#[derive(Clone, Copy)]
struct Source {
    triangle: u32,
    /// `orient3d` of its corners with a point on the lit side.
    lit: Sign,
    /// Its unit normal on the lit side.
    normal: DVec3,
}

/// The candidates of the area bundle from `region` (points on the `sources`) to `light`;
/// `skip_sources`: whether the sources are left out (one source: it never blocks its own
/// points).
fn collect(
    scene: &PreparedScene,
    sources: &[Source],
    skip_sources: bool,
    region: &[DVec3],
    light: u32,
) -> AreaBundle {
    let l = &scene.lights[light as usize];
    let (points, radius) = l.hull();
    let first = sources[0];
    let empty = AreaBundle {
        light,
        class: AreaClass::Empty,
        candidates: Vec::new(),
        normal: first.normal,
    };
    // No bundle when the light lies wholly behind every source, or the region behind the
    // front of a one-sided light.
    if sources.iter().all(|s| {
        let a = scene.triangles[s.triangle as usize].v[0];
        l.wholly_below(s.normal, a)
    }) || l.faces_away_from(region)
    {
        return empty;
    }
    let hull = Hull::new(region, points, radius, first.normal);
    // A polygon light's own triangles never hide it, nor does what lies behind or level with
    // its plane (a segment from a point in front of it to a point of it is in front).
    let behind_light = |t: u32| match &l.shape {
        crate::light::Shape::Sphere { .. }
        | crate::light::Shape::Point { .. }
        | crate::light::Shape::Directional { .. } => false,
        crate::light::Shape::Polygon(p) => {
            scene.emitter[t as usize] == light || {
                let [a, b, c] = scene.triangles[p.triangles[0] as usize].v;
                scene.triangles[t as usize]
                    .v
                    .iter()
                    .all(|&q| orient3d(a, b, c, q) != Sign::Positive)
            }
        }
    };
    let mut ids: Vec<u32> = Vec::new();
    // A triangle that rises above every source's plane by no more than rounding can only
    // hide rays that leave within rounding of those planes: none that carry light. Coplanar
    // neighbours (a floor of many triangles) go here, before their exact test, which would be
    // slow for exactly coplanar points.
    let bases: Vec<f64> = sources
        .iter()
        .map(|s| s.normal.dot(scene.triangles[s.triangle as usize].v[0]))
        .collect();
    let is_source = |t: u32| sources.iter().any(|s| s.triangle == t);
    // A triangle already taken through another of its fragments is not tested again.
    SEEN.with_borrow_mut(|(stamp, seen)| {
        *stamp = stamp.wrapping_add(1);
        if *stamp == 0 || seen.len() < scene.triangles.len() {
            seen.clear();
            seen.resize(scene.triangles.len(), 0);
            *stamp = 1;
        }
    });
    scene.bsp.query(
        |bounds| !hull.misses_box(bounds),
        |item| {
            if let Item::Fragment(f) = item {
                let frag = &scene.bsp.fragments[f as usize];
                let taken =
                    SEEN.with_borrow(|(stamp, seen)| seen[frag.triangle as usize] == *stamp);
                if !(taken
                    || (skip_sources && is_source(frag.triangle))
                    || behind_light(frag.triangle))
                {
                    let t = &scene.triangles[frag.triangle as usize];
                    let rises = sources.iter().zip(&bases).any(|(s, base)| {
                        t.v.iter()
                            .map(|p| s.normal.dot(*p))
                            .fold(f64::NEG_INFINITY, f64::max)
                            - base
                            > hull.margin
                    });
                    if rises && !hull.misses_polygon(&frag.polygon, Some(t.ng)) {
                        ids.push(frag.triangle);
                        SEEN.with_borrow_mut(|(stamp, seen)| seen[frag.triangle as usize] = *stamp);
                    }
                }
            }
            true
        },
    );
    ids.sort_unstable();
    ids.dedup();
    let mut candidates: Vec<Candidate> = ids
        .into_iter()
        .filter(|&i| {
            let v = &scene.triangles[i as usize].v;
            sources.iter().any(|s| {
                let [a, b, c] = scene.triangles[s.triangle as usize].v;
                v.iter().any(|&p| {
                    // Clearly on one side in floating point, or else by the exact predicate.
                    let d = s.normal.dot(p - a);
                    let tol = 1e-9 * (p.abs().max_element() + a.abs().max_element());
                    if d > tol {
                        true
                    } else if d < -tol {
                        false
                    } else {
                        orient3d(a, b, c, p) == s.lit
                    }
                })
            })
        })
        .map(|i| Candidate {
            v: scene.triangles[i as usize].v,
            normal: scene.triangles[i as usize].ng,
            cull_back: scene.closed[i as usize],
            id: i,
            corners: scene.connectivity.corners[i as usize],
            tilt: normal_error(
                &scene.triangles[i as usize].v,
                scene.triangles[i as usize].ng,
            ),
        })
        .collect();
    // Nearest first, so that a light bundle meets the occluders that hide most (and can end
    // it) early.
    let qc = region.iter().copied().sum::<DVec3>() / region.len() as f64;
    let dist = |c: &Candidate| (c.v[0] + c.v[1] + c.v[2] - qc * 3.0).length_squared();
    candidates.sort_by(|p, q| dist(p).total_cmp(&dist(q)));
    AreaBundle {
        light,
        class: if candidates.is_empty() {
            AreaClass::FullyLit
        } else {
            AreaClass::Penumbra
        },
        candidates,
        normal: first.normal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn point() -> impl Strategy<Value = DVec3> {
        (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    proptest! {
        /// The filtered side agrees with the exact predicate, for well-shaped triangles and
        /// slivers, for points far from the plane, near it and on it (rounded), and with a
        /// normal computed from other points of the plane or turned the wrong way.
        #[test]
        fn the_filtered_side_is_the_exact_side(
            a in point(), b in point(), c in point(), x in point(),
            sliver in 0u32..4, near in 0u32..3, t in 0.0..1.0f64, s in 0.0..1.0f64,
            off in -1.0..1.0f64, flip in 0u32..4,
        ) {
            // A sliver: c moved onto the line through a and b, but for 10^-(3k).
            let c = if sliver == 0 { c } else {
                let on = a + (b - a) * t;
                on + (c - on) * 10f64.powi(-3 * sliver as i32)
            };
            // A point on the plane (rounded) or a hair off it.
            let x = match near {
                0 => x,
                _ => {
                    let p = a + (b - a) * t + (c - a) * s;
                    let n = (b - a).cross(c - a).normalize_or_zero();
                    p + n * off * if near == 1 { 0.0 } else { 1e-12 }
                }
            };
            let mut cand = Candidate::new([a, b, c]);
            match flip {
                // The plane's normal from other points of it (as merged flat regions give).
                1 => {
                    let (p, q, r) = (a + (b - a) * 0.3, b + (c - b) * 0.6, c + (a - c) * 0.2);
                    let n = (q - p).cross(r - p).normalize_or_zero();
                    cand.normal = n;
                    cand.tilt = normal_error(&cand.v, n);
                }
                // Turned the wrong way: never trusted.
                2 => {
                    cand.normal = -cand.normal;
                    cand.tilt = normal_error(&cand.v, cand.normal);
                }
                _ => {}
            }
            prop_assert_eq!(cand.side(x), orient3d(a, b, c, x));
        }
    }

    #[test]
    fn a_sliver_is_decided_exactly() {
        // c lies 1e-15 off the line through a and b: the computed normal may point anywhere.
        let (a, b) = (DVec3::new(0.1, 0.2, 0.3), DVec3::new(7.3, -2.9, 1.7));
        let c = a + (b - a) * 0.37 + DVec3::new(0.0, 0.0, 1e-15);
        let cand = Candidate::new([a, b, c]);
        for x in [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(-3.0, 2.0, -1.0),
            a + (b - a) * 2.0,
        ] {
            assert_eq!(cand.side(x), orient3d(a, b, c, x));
        }
    }
}

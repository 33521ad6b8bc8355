//! Subdividing a camera bundle along cutting edges (thesis §2.4, Figure 5; §4.1, the first
//! loop of Algorithm 1).
//!
//! One unconfined bundle leaves the eye through each image tile. Triangles (BSP fragments)
//! come in front-to-back order; each unconfined piece `R` that fragment `T` hits becomes the
//! confined bundle `R ∩ T` and the unconfined pieces `R ∩ out(e_i) ∩ in(e_1 … e_{i−1})`, one
//! per edge `e_i` of `T` (at most three for a whole triangle). Empty pieces are dropped, found
//! exactly by the sign of each window vertex. The tile is done when no unconfined piece is
//! left; BSP subtrees whose bounds miss every remaining piece are skipped.
//!
//! A cutting edge is built from its two points in canonical order ([`EdgeLine`]), and the
//! original triangle's edges stay its fragments' edges, so two triangles that share an edge
//! cut along the bit-identical line: no crack, no overlap. Triangles behind the eye or across
//! the eye's plane need no special case: the planes through the eye and the triangle's edges
//! bound exactly the rays that hit it in front of the eye.

use std::cell::Cell;

use glam::{DVec2, DVec3};
use pga::predicates::orient3d;
use pga::Sign;
use scene::Camera;

use crate::bsp::{Aabb, Item};
use crate::bundle::{CuttingEdge, GenericBundle, LensBundle, SensorBundle, Source, Target};
use crate::polygon::EdgeLine;
use crate::prepared::PreparedScene;
use crate::window::{split, Line2, Window, BORDER};

/// Fragments narrower than this (the sine of the angle they subtend across one of their edges,
/// seen from the eye) are slivers that cover nothing and are skipped.
const SLIVER_SINE: f64 = 1e-10;

/// The camera's frame, with the map from planes through the eye to film-coordinate lines.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// The lens bundle: a pinhole, whose apex is the eye.
    pub lens: LensBundle,
    /// The sensor bundle: its cells are the pixels.
    pub sensor: SensorBundle,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_x: f64,
    tan_y: f64,
    width: f64,
    height: f64,
}

impl Frame {
    /// The frame of `camera`.
    #[must_use]
    pub fn new(camera: &Camera) -> Self {
        Self {
            lens: LensBundle {
                apex: camera.position,
            },
            sensor: SensorBundle {
                width: camera.width,
                height: camera.height,
            },
            forward: camera.forward,
            right: camera.right,
            up: camera.up,
            tan_x: camera.tan_half_x(),
            tan_y: camera.tan_half_y(),
            width: f64::from(camera.width),
            height: f64::from(camera.height),
        }
    }

    /// A frame at `apex` looking along unit `forward`, with unit `right` and `up` orthogonal
    /// to it and to each other; the film is `width × height` cells and spans
    /// `[-tan_x, tan_x] × [-tan_y, tan_y]` on the plane at distance 1 (a gather bundle's
    /// face, [`crate::gather`]).
    #[allow(clippy::too_many_arguments)]
    #[must_use]
    pub fn looking(
        apex: DVec3,
        forward: DVec3,
        right: DVec3,
        up: DVec3,
        tan_x: f64,
        tan_y: f64,
        width: u32,
        height: u32,
    ) -> Frame {
        Frame {
            lens: LensBundle { apex },
            sensor: SensorBundle { width, height },
            forward,
            right,
            up,
            tan_x,
            tan_y,
            width: f64::from(width),
            height: f64::from(height),
        }
    }

    /// The frame of the rays this frame's rays become after reflection in the plane through
    /// `p` with unit normal `m` (thesis §2.6: a reflected bundle's apex is the mirrored eye,
    /// `a' = n a n⁻¹`): the apex and the axes are reflected, the film is the same, so a film
    /// point's reflected ray is this frame's ray through it. The mirrored frame is
    /// left-handed, which nothing here depends on.
    #[must_use]
    pub fn mirrored(&self, p: DVec3, m: DVec3) -> Frame {
        let reflect_v = |v: DVec3| v - m * (2.0 * v.dot(m));
        let apex = self.lens.apex - m * (2.0 * (self.lens.apex - p).dot(m));
        Frame {
            lens: LensBundle { apex },
            forward: reflect_v(self.forward),
            right: reflect_v(self.right),
            up: reflect_v(self.up),
            ..*self
        }
    }

    /// Where the ray through film point `p` meets the plane of `tri` (`None` when parallel
    /// or behind the apex).
    #[must_use]
    pub fn on_plane(&self, tri: &scene::flat::Triangle, p: DVec2) -> Option<DVec3> {
        let eye = self.lens.apex;
        let d = self.direction(p);
        let t = tri.ng.dot(tri.v[0] - eye) / tri.ng.dot(d);
        (t.is_finite() && t > 0.0).then(|| eye + d * t)
    }

    /// The points of `tri`'s plane seen through film polygon `poly`, or `None` when a
    /// corner's ray misses the plane (rounding can put it parallel).
    #[must_use]
    pub fn region_on(&self, tri: &scene::flat::Triangle, poly: &[DVec2]) -> Option<Vec<DVec3>> {
        poly.iter().map(|&p| self.on_plane(tri, p)).collect()
    }

    /// The frame of this frame's rays reflected in mirror triangle `tri` (index `id`), with
    /// the clip that keeps its subdivision on the mirror's reflecting side; `None` when the
    /// apex lies in the mirror's plane.
    #[must_use]
    pub fn reflected_in(
        &self,
        tri: &scene::flat::Triangle,
        id: u32,
    ) -> Option<(Frame, MirrorClip)> {
        let [a, b, c] = tri.v;
        let side = orient3d(a, b, c, self.lens.apex);
        (side != Sign::Zero).then(|| {
            let clip = MirrorClip {
                triangle: id,
                verts: tri.v,
                side,
            };
            (self.mirrored(a, tri.ng), clip)
        })
    }

    /// The film line of the plane through the eye with normal `n`: a ray through film point
    /// `(u, v)` has direction `d = f + r (2u/W − 1) tx + up (1 − 2v/H) ty`, so `n · d` is
    /// `a u + b v + c`.
    #[must_use]
    pub fn film_line(&self, n: DVec3) -> Line2 {
        let (nr, nu, nf) = (n.dot(self.right), n.dot(self.up), n.dot(self.forward));
        Line2 {
            a: 2.0 * self.tan_x * nr / self.width,
            b: -2.0 * self.tan_y * nu / self.height,
            c: nf - self.tan_x * nr + self.tan_y * nu,
        }
    }

    /// The film line of cutting edge `e`, positive where rays pass on its positive side,
    /// `(Λ ∨ eye) ∨ p > 0`.
    #[must_use]
    pub fn edge_line(&self, e: &EdgeLine) -> Line2 {
        self.film_line(e.plane_normal_through(self.lens.apex))
    }

    /// The direction (not normalised) of the ray through film point `p`.
    #[must_use]
    pub fn direction(&self, p: DVec2) -> DVec3 {
        let sx = (2.0 * p.x / self.width - 1.0) * self.tan_x;
        let sy = (1.0 - 2.0 * p.y / self.height) * self.tan_y;
        self.forward + self.right * sx + self.up * sy
    }

    /// Film coordinates of `p`, `None` unless it lies strictly in front of the eye.
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        let d = p - self.lens.apex;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let sx = d.dot(self.right) / (z * self.tan_x);
        let sy = d.dot(self.up) / (z * self.tan_y);
        Some(DVec2::new(
            (sx + 1.0) * 0.5 * self.width,
            (1.0 - sy) * 0.5 * self.height,
        ))
    }

    /// Whether no point of the convex hull of `points` can be seen through the film
    /// rectangle `r`: all of them lie behind the eye's plane, or all beyond one side of the
    /// pyramid from the eye through `r` (each side is a plane through the eye, so the hull's
    /// part in front of the eye lies beyond it too). Conservative: a point within rounding
    /// of a side counts as inside. For bounds that reach the eye's plane, where
    /// [`Frame::film_bounds`] cannot say (a gather's apex lies among the scene's boxes).
    fn outside(&self, points: &[DVec3], r: &[f64; 4]) -> bool {
        // The pyramid's sides as linear functions of the camera-space point, ≥ 0 inside:
        // sx = x / (z tan_x) ≥ a₀ ⇔ x − a₀ tan_x z ≥ 0, and so on.
        let (a0, a1) = (2.0 * r[0] / self.width - 1.0, 2.0 * r[2] / self.width - 1.0);
        let (b_top, b_bottom) = (
            1.0 - 2.0 * r[1] / self.height,
            1.0 - 2.0 * r[3] / self.height,
        );
        let mut inside = [false; 5];
        for &p in points {
            let d = p - self.lens.apex;
            let (x, y, z) = (d.dot(self.right), d.dot(self.up), d.dot(self.forward));
            let tol = 1e-9 * (x.abs() + y.abs() + z.abs());
            let (zx, zy) = (z * self.tan_x, z * self.tan_y);
            let sides = [
                z,
                x - a0 * zx,
                a1 * zx - x,
                b_top * zy - y,
                y - b_bottom * zy,
            ];
            for (k, v) in sides.into_iter().enumerate() {
                inside[k] |= v >= -tol;
            }
            if inside.iter().all(|&i| i) {
                return false;
            }
        }
        inside.iter().any(|&i| !i)
    }

    /// Whether no point of box `b` can be seen through film rectangle `r` ([`Frame::outside`]).
    fn box_outside(&self, b: &Aabb, r: &[f64; 4]) -> bool {
        let corners: [DVec3; 8] = std::array::from_fn(|k| {
            DVec3::new(
                if k & 1 == 0 { b.lo.x } else { b.hi.x },
                if k & 2 == 0 { b.lo.y } else { b.hi.y },
                if k & 4 == 0 { b.lo.z } else { b.hi.z },
            )
        });
        self.outside(&corners, r)
    }

    /// A film rectangle holding every point of `b` that can be seen, or `None` when `b`
    /// reaches the eye's plane (then anything may be seen).
    fn film_bounds(&self, b: &Aabb) -> Option<[f64; 4]> {
        let mut r = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { b.lo.x } else { b.hi.x },
                if k & 2 == 0 { b.lo.y } else { b.hi.y },
                if k & 4 == 0 { b.lo.z } else { b.hi.z },
            );
            let p = self.project(c)?;
            r = [r[0].min(p.x), r[1].min(p.y), r[2].max(p.x), r[3].max(p.y)];
        }
        Some(r)
    }
}

/// What a camera's view of the scene fixes for every tile: the BSP's order from the eye, and
/// the film rectangle of every BSP node and fragment (`None` where it reaches the eye's
/// plane). Computed once per render.
#[derive(Clone, Debug)]
pub struct CameraView {
    /// The per-node order, node rectangles and fragment rectangles, or `None` for a lazy
    /// view, which computes them for the nodes and fragments a traversal reaches.
    precomputed: Option<Precomputed>,
    lights: Vec<Option<LightView>>,
}

#[derive(Clone, Debug)]
struct Precomputed {
    order: crate::bsp::View,
    node_rects: Vec<Option<[f64; 4]>>,
    fragment_rects: Vec<Option<[f64; 4]>>,
}

/// A light's silhouette as the camera sees it: the polygon, its edges, its film rectangle.
#[derive(Clone, Debug)]
struct LightView {
    polygon: Vec<DVec3>,
    edges: Vec<EdgeLine>,
    film_rect: Option<[f64; 4]>,
}

/// The film rectangle of `points`, `None` unless all lie in front of the eye.
fn film_rect(frame: &Frame, points: &[DVec3]) -> Option<[f64; 4]> {
    points.iter().try_fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |r, &p| {
            frame
                .project(p)
                .map(|q| [r[0].min(q.x), r[1].min(q.y), r[2].max(q.x), r[3].max(q.y)])
        },
    )
}

/// The camera's silhouette polygon of sphere light `(c, r)`: enough vertices that the
/// polygon strays from the circle by at most [`LIGHT_RIM_PIXELS`] on the film (a regular
/// `N`-gon of circumradius `R` pixels strays by about `R π² / 2N²`), at least
/// [`LIGHT_SIDES`], at most 8192.
fn light_view(frame: &Frame, c: DVec3, r: f64) -> Option<LightView> {
    let coarse = light_silhouette(frame.lens.apex, c, r, LIGHT_SIDES)?;
    let sides = match (frame.project(c), film_rect(frame, &coarse)) {
        (Some(_), Some(rect)) => {
            let radius_px = 0.5 * (rect[2] - rect[0]).max(rect[3] - rect[1]);
            let n = std::f64::consts::PI * (radius_px / (2.0 * LIGHT_RIM_PIXELS)).sqrt();
            (n.ceil() as usize).clamp(LIGHT_SIDES, 8192)
        }
        _ => LIGHT_SIDES,
    };
    let polygon = light_silhouette(frame.lens.apex, c, r, sides)?;
    let edges = (0..polygon.len())
        .map(|i| EdgeLine::new(polygon[i], polygon[(i + 1) % polygon.len()]))
        .collect();
    Some(LightView {
        film_rect: film_rect(frame, &polygon),
        polygon,
        edges,
    })
}

impl CameraView {
    /// The view of `scene` through `frame`.
    #[must_use]
    pub fn new(scene: &PreparedScene, frame: &Frame) -> Self {
        let bsp = &scene.bsp;
        Self {
            precomputed: Some(Precomputed {
                order: bsp.view(frame.lens.apex),
                node_rects: bsp
                    .nodes
                    .iter()
                    .map(|n| frame.film_bounds(n.bounds()))
                    .collect(),
                fragment_rects: bsp
                    .fragments
                    .iter()
                    .map(|f| film_rect(frame, &f.polygon))
                    .collect(),
            }),
            ..Self::lazy(scene, frame)
        }
    }

    /// A view that computes what a traversal needs as it goes: for a bundle through a small
    /// window that sees part of the scene once (a gather bundle's face), where computing it
    /// for every node first would cost more than the traversal. The result is the same.
    #[must_use]
    pub fn lazy(scene: &PreparedScene, frame: &Frame) -> Self {
        Self {
            precomputed: None,
            lights: scene
                .lights
                .iter()
                .map(|l| match l.shape {
                    // Polygon lights are scene triangles: the camera sees them as such; lights
                    // without extent it does not see.
                    crate::light::Shape::Sphere { center, radius } => {
                        light_view(frame, center, radius)
                    }
                    _ => None,
                })
                .collect(),
        }
    }
}

/// A confined camera bundle: the window of rays from the eye whose first hit is `target`.
#[derive(Clone, Debug, PartialEq)]
pub struct Confined {
    /// The window, in film coordinates, with the cut of each edge.
    pub window: Window,
    /// What the rays hit first: an original triangle, or a light.
    pub target: Target,
}

/// A cutting edge used in a tile: its line and its film line (positive where rays pass the
/// line's positive side, `(Λ ∨ eye) ∨ p > 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    /// The edge's line, by two points in canonical order.
    pub edge: EdgeLine,
    /// Its film line, unflipped.
    pub film: Line2,
}

/// What subdividing one tile found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TileResult {
    /// Confined bundles, in the order they were made.
    pub confined: Vec<Confined>,
    /// The cutting edges the windows' edge ids refer to.
    pub cuts: Vec<Cut>,
    /// Candidate pieces found empty and dropped.
    pub empty_dropped: u64,
    /// Fragments visited in BSP order.
    pub fragments_visited: u64,
    /// Area (pixels²) of the tile left unconfined: rays that leave the scene.
    pub escaped_area: f64,
}

impl TileResult {
    /// Confined bundle `k` as the thesis's generic bundle: source the eye, target its
    /// triangle, and the cutting edges that bound its window.
    #[must_use]
    pub fn bundle(&self, k: usize, eye: DVec3) -> GenericBundle {
        let c = &self.confined[k];
        let mut ids: Vec<u32> = c
            .window
            .edges
            .iter()
            .copied()
            .filter(|&e| e != BORDER)
            .collect();
        ids.sort_unstable();
        ids.dedup();
        GenericBundle {
            source: Source::Point(eye),
            cutting_edges: ids
                .into_iter()
                .map(|i| {
                    let cut = &self.cuts[i as usize];
                    let centre = crate::window::centroid(&c.window.verts);
                    CuttingEdge {
                        line: cut.edge.line(),
                        positive: cut.film.eval(centre) > 0.0,
                    }
                })
                .collect(),
            target: Some(c.target),
            window: c.window.verts.clone(),
            parent: None,
        }
    }
}

fn window_bounds(pieces: &[Window]) -> [f64; 4] {
    let mut r = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for w in pieces {
        for p in &w.verts {
            r = [r[0].min(p.x), r[1].min(p.y), r[2].max(p.x), r[3].max(p.y)];
        }
    }
    r
}

/// Pieces smaller than this (in pixels²) are slivers left by rounding, for example along an
/// edge two triangles share: dropped, so that no ray leaks through a closed mesh. A real
/// piece this small would change a pixel by less than single-precision output can show.
pub const SLIVER_PIXELS: f64 = 1e-12;

fn is_sliver(w: &Window) -> bool {
    crate::window::signed_area(&w.verts).abs() < SLIVER_PIXELS
}

/// The state of one tile's subdivision: the unconfined pieces left, and what was found.
struct Tile {
    out: TileResult,
    pieces: Vec<(Window, [f64; 4])>,
    lines: Vec<(Line2, u32)>,
    changed: u32,
}

fn overlaps(r: &[f64; 4], w: &[f64; 4]) -> bool {
    r[0] <= w[2] && r[2] >= w[0] && r[1] <= w[3] && r[3] >= w[1]
}

impl Tile {
    /// Splits every unconfined piece that the convex polygon `polygon` (with edge lines
    /// `edges`, film rectangle `film_rect`) covers into the confined bundle on `target` and
    /// the pieces around it (thesis Figure 5). Refreshes `bounds`, the union of the pieces'
    /// rectangles, now and then.
    fn cut(
        &mut self,
        frame: &Frame,
        polygon: &[DVec3],
        edges: &[EdgeLine],
        film_rect: Option<[f64; 4]>,
        target: Target,
        bounds: &Cell<[f64; 4]>,
    ) {
        let eye = frame.lens.apex;
        self.lines.clear();
        for e in edges {
            let Some((_, positive)) = inward(e, polygon, eye) else {
                return;
            };
            let l = frame.edge_line(e);
            self.lines
                .push((if positive { l } else { l.flipped() }, u32::MAX));
        }
        let mut added = Vec::new();
        // Downwards, so that `swap_remove` only moves pieces already looked at.
        for k in (0..self.pieces.len()).rev() {
            let (piece, rect) = &self.pieces[k];
            // Quick rejects: apart on the film, or wholly outside one edge.
            if film_rect.is_some_and(|r| !overlaps(&r, rect))
                || self
                    .lines
                    .iter()
                    .any(|(l, _)| piece.verts.iter().all(|&p| l.side(p) != Sign::Positive))
            {
                continue;
            }
            let (mut inside, _) = self.pieces.swap_remove(k);
            for ((l, id), edge) in self.lines.iter_mut().zip(edges) {
                if *id == u32::MAX {
                    *id = self.out.cuts.len() as u32;
                    self.out.cuts.push(Cut {
                        edge: *edge,
                        film: frame.edge_line(edge),
                    });
                }
                let (pos, neg) = split(&inside, l, *id);
                if neg.is_empty() || is_sliver(&neg) {
                    self.out.empty_dropped += 1;
                } else {
                    let r = window_bounds(std::slice::from_ref(&neg));
                    added.push((neg, r));
                }
                inside = pos;
                if inside.is_empty() {
                    break;
                }
            }
            if inside.is_empty() || is_sliver(&inside) {
                self.out.empty_dropped += 1;
            } else {
                self.out.confined.push(Confined {
                    window: inside,
                    target,
                });
            }
            self.changed += 1;
        }
        self.pieces.append(&mut added);
        // The union of the pieces' rectangles only culls, so a stale (larger) one is safe:
        // refresh it now and then rather than after every polygon.
        if self.changed >= 32 || self.pieces.len() <= 1 {
            self.changed = 0;
            let mut u = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            for (_, r) in &self.pieces {
                u = [
                    u[0].min(r[0]),
                    u[1].min(r[1]),
                    u[2].max(r[2]),
                    u[3].max(r[3]),
                ];
            }
            bounds.set(u);
        }
    }
}

/// What of a fragment lies on a mirror's reflecting side ([`clip_to_mirror`]).
enum Clipped {
    /// All of it.
    Whole,
    /// Nothing (or it is the mirror, or lies in its plane).
    Nothing,
    /// This part.
    Part(crate::polygon::Polygon),
}

/// The plane through `eye` and edge `e` of convex `polygon` (its normal
/// `e.plane_normal_through(eye)`), and whether the polygon lies on its positive side: the side
/// of its vertex farthest from that plane, measured as the sine of the angle seen from the eye
/// (not the direction of the edge, which is noise for an edge that splitting made tiny).
/// `None` for a sliver whose every vertex lies within rounding of the plane: it subtends no
/// measurable angle (below 1e-10 rad, a billionth of a pixel at any sane field of view), covers
/// nothing, and its side is noise.
fn inward(e: &EdgeLine, polygon: &[DVec3], eye: DVec3) -> Option<(DVec3, bool)> {
    let n = e.plane_normal_through(eye);
    let nl = n.length();
    let far = polygon
        .iter()
        .map(|&v| {
            let d = v - eye;
            n.dot(d) / (nl * d.length())
        })
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(0.0);
    (!far.is_nan() && far.abs() > SLIVER_SINE).then_some((n, far > 0.0))
}

/// The part of fragment `frag` (of the triangle with corners `tri`) on the reflecting side of
/// `mirror`.
fn clip_to_mirror(frag: &crate::bsp::Fragment, tri: &[DVec3; 3], mirror: &MirrorClip) -> Clipped {
    use crate::polygon::{split, Polygon};
    let [a, b, c] = mirror.verts;
    if frag.triangle == mirror.triangle {
        return Clipped::Nothing;
    }
    let signs: Vec<Sign> = frag
        .polygon
        .iter()
        .map(|&p| {
            let s = orient3d(a, b, c, p);
            if mirror.side == Sign::Positive {
                s
            } else {
                s.flip()
            }
        })
        .collect();
    if !signs.contains(&Sign::Positive) {
        return Clipped::Nothing;
    }
    if !signs.contains(&Sign::Negative) {
        return Clipped::Whole;
    }
    let poly = Polygon {
        verts: frag.polygon.clone(),
        edges: frag.edges.clone(),
    };
    let plane = pga::Plane::from_points(a, b, c);
    let plane = if mirror.side == Sign::Positive {
        plane
    } else {
        -plane
    };
    let values: Vec<f64> = frag.polygon.iter().map(|&p| plane.eval_vec(p)).collect();
    let on_plane = Some(EdgeLine::Meet {
        triangle: pga::Plane::from_points(tri[0], tri[1], tri[2]),
        split: plane,
    });
    let part = split(&poly, &signs, &values, on_plane).front;
    if part.is_empty() {
        Clipped::Nothing
    } else {
        Clipped::Part(part)
    }
}

/// The silhouette of sphere light `(c, r)` seen from `eye`, as an area-preserving polygon of
/// `sides` vertices (docs/design.md): the tangent-cone circle, centred at `eye + (c − eye)(1 − r²/d²)`
/// with radius `r √(1 − r²/d²)` in the plane perpendicular to `c − eye`, replaced by the
/// regular polygon of the same area (circumradius `ρ √(2π / (N sin(2π/N)))`). `None` when the
/// eye is inside the sphere (a light emits outward only).
#[must_use]
pub fn light_silhouette(eye: DVec3, c: DVec3, r: f64, sides: usize) -> Option<Vec<DVec3>> {
    let axis = c - eye;
    let d2 = axis.length_squared();
    if d2 <= r * r {
        return None;
    }
    let k = 1.0 - r * r / d2;
    let centre = eye + axis * k;
    let rho = r * k.sqrt();
    let n = sides as f64;
    let big = rho * (std::f64::consts::TAU / (n * (std::f64::consts::TAU / n).sin())).sqrt();
    let w = axis.normalize();
    let u = w.any_orthonormal_vector();
    let v = w.cross(u);
    Some(
        (0..sides)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n;
                centre + (u * t.cos() + v * t.sin()) * big
            })
            .collect(),
    )
}

/// The fewest vertices of the polygon that stands for a light's silhouette in the camera's
/// view.
pub const LIGHT_SIDES: usize = 64;

/// The most (in pixels) by which the camera's silhouette polygon of a light may stray from
/// the light's circle.
pub const LIGHT_RIM_PIXELS: f64 = 1e-3;

/// Subdivides the camera bundle through the film rectangle `[u0, u1] × [v0, v1]`. Lights are
/// not obstacles to light, but the camera sees them: a light met in the BSP order confines
/// the rays that reach its silhouette (a polygon within [`LIGHT_RIM_PIXELS`] of its circle)
/// like a triangle does.
#[must_use]
pub fn subdivide_tile(
    scene: &PreparedScene,
    frame: &Frame,
    view: &CameraView,
    u0: f64,
    v0: f64,
    u1: f64,
    v1: f64,
) -> TileResult {
    subdivide_window(scene, frame, view, Window::rect(u0, v0, u1, v1), None)
}

/// The mirror a reflected bundle leaves from: its triangle, by index and corners, and the
/// side of its plane the reflected rays travel on (the side of the eye that sees it).
#[derive(Clone, Copy, Debug)]
pub struct MirrorClip {
    /// The mirror triangle's index.
    pub triangle: u32,
    /// Its corners.
    pub verts: [DVec3; 3],
    /// The exact side (`orient3d(a, b, c, ·)`) on which the reflected rays travel.
    pub side: Sign,
}

/// [`subdivide_tile`] for the bundle through any convex `window`. With `mirror`, the bundle
/// is a reflected one (its frame [`Frame::mirrored`]): its rays start on the mirror, so only
/// what lies on the mirror's reflecting side is seen — fragments wholly behind it are skipped,
/// fragments across it are cut by its plane (exactly, along the meet of the two planes), and
/// the mirror itself and what lies in its plane are never hit.
#[must_use]
pub fn subdivide_window(
    scene: &PreparedScene,
    frame: &Frame,
    view: &CameraView,
    window: Window,
    mirror: Option<MirrorClip>,
) -> TileResult {
    let mut visited = 0;
    subdivide_window_within(scene, frame, view, window, mirror, &mut visited, u64::MAX)
        .unwrap_or_default()
}

/// [`subdivide_window`], unless the walk meets more than `budget` fragments in all
/// (`visited` counts them, over several calls): then `None`, as soon as it does.
#[must_use]
pub fn subdivide_window_within(
    scene: &PreparedScene,
    frame: &Frame,
    view: &CameraView,
    window: Window,
    mirror: Option<MirrorClip>,
    visited: &mut u64,
    budget: u64,
) -> Option<TileResult> {
    let r = window_bounds(std::slice::from_ref(&window));
    let first = (window, r);
    let mut tile = Tile {
        out: TileResult::default(),
        pieces: vec![first],
        lines: Vec::new(),
        changed: 0,
    };
    let bounds = Cell::new(r);
    let before = *visited;
    let within = walk(
        scene,
        frame,
        view,
        mirror,
        &bounds,
        (visited, budget),
        |_, _| false,
        |polygon, edges, film_rect, target| {
            tile.cut(frame, polygon, edges, film_rect, target, &bounds);
            !tile.pieces.is_empty()
        },
    );
    if !within {
        return None;
    }
    let (mut out, pieces) = (tile.out, tile.pieces);
    out.fragments_visited = *visited - before;
    out.escaped_area = pieces
        .iter()
        .map(|(w, _)| crate::window::signed_area(&w.verts).abs())
        .sum();
    Some(out)
}

/// The front-to-back walk of a bundle from `frame`'s eye through the film rectangle `bounds`
/// (which `meet` may shrink as the bundle fills): every convex polygon it may see — a
/// fragment, its part on a mirror's reflecting side, a light's silhouette — goes to
/// `meet(polygon, edge lines, film rectangle, target)` in BSP order, until `meet` returns
/// `false`. BSP boxes and fragments outside `bounds` are skipped, as are fragments seen
/// edge-on, and BSP boxes that `hidden(box, film rectangle)` says no ray left free can reach
/// (what came before them covers the rest, and lies in front). `visited` counts the fragments visited; past `budget` the
/// walk stops and returns `false`.
#[allow(clippy::too_many_arguments)]
fn walk(
    scene: &PreparedScene,
    frame: &Frame,
    view: &CameraView,
    mirror: Option<MirrorClip>,
    bounds: &Cell<[f64; 4]>,
    (visited, budget): (&mut u64, u64),
    hidden: impl Fn(&Aabb, Option<&[f64; 4]>) -> bool,
    mut meet: impl FnMut(&[DVec3], &[EdgeLine], Option<[f64; 4]>, Target) -> bool,
) -> bool {
    let mut within = true;
    let keep_rect = |r: &Option<[f64; 4]>| match r {
        None => true,
        Some(r) => overlaps(r, &bounds.get()),
    };
    let eye = frame.lens.apex;
    let visit = |item| match item {
        Item::Fragment(fi) => {
            *visited += 1;
            if *visited > budget {
                within = false;
                return false;
            }
            let frag = &scene.bsp.fragments[fi as usize];
            // The fragment's film rectangle, when it lies wholly in front of the eye.
            let film_rect = match &view.precomputed {
                Some(p) => p.fragment_rects[fi as usize],
                None => film_rect(frame, &frag.polygon),
            };
            if film_rect.is_some_and(|r| !overlaps(&r, &bounds.get())) {
                return true;
            }
            // Reaching the eye's plane (a gather's apex among the triangles): seen only
            // if part of it lies inside the pieces' pyramid.
            if film_rect.is_none() && frame.outside(&frag.polygon, &bounds.get()) {
                return true;
            }
            let [a, b, c] = scene.triangles[frag.triangle as usize].v;
            // Seen edge-on, a triangle covers nothing.
            if orient3d(eye, a, b, c) == Sign::Zero {
                return true;
            }
            let target = Target::Triangle(frag.triangle);
            match mirror
                .map(|m| clip_to_mirror(frag, &scene.triangles[frag.triangle as usize].v, &m))
            {
                None => meet(&frag.polygon, &frag.edges, film_rect, target),
                Some(Clipped::Whole) => meet(&frag.polygon, &frag.edges, None, target),
                Some(Clipped::Nothing) => true,
                Some(Clipped::Part(part)) => meet(&part.verts, &part.edges, None, target),
            }
        }
        Item::Light(li) => {
            let behind = mirror.is_some_and(|m| {
                let [a, b, c] = m.verts;
                orient3d(a, b, c, scene.lights[li as usize].centre()) != m.side
            });
            match view.lights[li as usize].as_ref().filter(|_| !behind) {
                Some(lv) => meet(&lv.polygon, &lv.edges, lv.film_rect, Target::Light(li)),
                None => true,
            }
        }
    };
    match &view.precomputed {
        Some(p) => {
            scene
                .bsp
                .front_to_back_in(&p.order, |n, _| keep_rect(&p.node_rects[n as usize]), visit)
        }
        None => scene.bsp.front_to_back(
            eye,
            |b| match frame.film_bounds(b) {
                Some(r) => overlaps(&r, &bounds.get()) && !hidden(b, Some(&r)),
                None => !frame.box_outside(b, &bounds.get()) && !hidden(b, None),
            },
            visit,
        ),
    }
    within
}

/// A bundle's view sampled instead of subdivided ([`sample_window`]).
#[derive(Clone, Debug, Default)]
pub struct Sampled {
    /// One confined bundle per sub-cell whose centre ray hits something: the sub-cell (cut
    /// by the window), with what that ray hits first.
    pub confined: Vec<Confined>,
    /// The distinct triangles hit.
    pub triangles: usize,
    /// The fragments the walk visited.
    pub visited: u64,
}

/// The bundle through convex `window` (with `mirror` as for [`subdivide_window`]), seen
/// through `per_cell × per_cell` sub-cells of each film cell instead of subdivided exactly: each
/// sub-cell (its part inside the window) goes whole to what the ray through its centroid
/// hits first, found by the same front-to-back walk and the same planes through the eye and
/// each polygon's edges as the subdivision's (a ray on a shared edge goes to the first of
/// the two). A light takes its own area of each sub-cell instead (cut by its silhouette's
/// lines; the sub-cell shrinks about its centre by that fraction and stays free for what lies
/// behind), since the surfaces around a small light are the brightest it lights. The walk skips
/// BSP boxes that no free sub-cell's ray meets. A coarser view for bundles whose result is a
/// sum over cells (a gather bundle's face, [`crate::gather`]): its cost is about the sub-cells
/// plus the fragments walked, not the pieces of every triangle seen, and its error is the
/// sub-cells' along the silhouettes.
#[must_use]
pub fn sample_window(
    scene: &PreparedScene,
    frame: &Frame,
    view: &CameraView,
    window: &Window,
    mirror: Option<MirrorClip>,
    per_cell: u32,
) -> Sampled {
    /// A sub-cell's part of the window: its polygon, the direction through its centroid, and
    /// what that ray hits first.
    struct Part {
        poly: Vec<DVec2>,
        dir: DVec3,
        owner: Option<Target>,
    }
    let r = window_bounds(std::slice::from_ref(window));
    let s = f64::from(per_cell.max(1));
    let (i0, j0) = ((r[0] * s).floor(), (r[1] * s).floor());
    let nx = ((r[2] * s).ceil() - i0).max(0.0) as usize;
    let ny = ((r[3] * s).ceil() - j0).max(0.0) as usize;
    let part = |poly: Vec<DVec2>| {
        let dir = frame.direction(crate::window::centroid(&poly));
        Part {
            poly,
            dir,
            owner: None,
        }
    };
    // Each sub-cell's part of the window, row by row.
    let mut parts: Vec<Option<Part>> = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (u0, v0) = ((i0 + i as f64) / s, (j0 + j as f64) / s);
            let (u1, v1) = ((i0 + i as f64 + 1.0) / s, (j0 + j as f64 + 1.0) / s);
            let poly =
                crate::texturing::intersect(&crate::window::rect(u0, v0, u1, v1), &window.verts);
            parts.push(
                (poly.len() >= 3 && crate::window::signed_area(&poly).abs() >= SLIVER_PIXELS)
                    .then(|| part(poly)),
            );
        }
    }
    let parts = std::cell::RefCell::new(parts);
    // The sub-cells a film rectangle may reach, as index ranges.
    let range = |fr: &[f64; 4]| {
        let clamp = |x: f64, n: usize| (x.max(0.0) as usize).min(n);
        (
            clamp((fr[0] * s).floor() - i0, nx),
            clamp((fr[2] * s).ceil() - i0 + 1.0, nx),
            clamp((fr[1] * s).floor() - j0, ny),
            clamp((fr[3] * s).ceil() - j0 + 1.0, ny),
        )
    };
    // Whether no ray left free (of the sub-cells film rectangle `fr` reaches, all if `None`)
    // meets box `b`: the walk is front to back, so what the box holds lies behind what took
    // the others. (A ray-box slab test on the box grown by rounding's worth.)
    let origin = frame.lens.apex;
    let hidden = |b: &Aabb, fr: Option<&[f64; 4]>| {
        let parts = parts.borrow();
        let (ia, ib, ja, jb) = fr.map_or((0, nx, 0, ny), &range);
        let grow = (b.hi - b.lo).max_element() * 1e-9 + 1e-12;
        let (lo, hi) = (b.lo - origin - grow, b.hi - origin + grow);
        (ja..jb).all(|j| {
            (ia..ib).all(|i| {
                parts[j * nx + i].as_ref().is_none_or(|p| {
                    if p.owner.is_some() {
                        return true;
                    }
                    let inv = p.dir.recip();
                    let (t0, t1) = (lo * inv, hi * inv);
                    let (near, far) = (t0.min(t1), t0.max(t1));
                    // NaN (a zero direction component on a slab's plane) counts as a hit.
                    let (enter, exit) = (near.max_element().max(0.0), far.min_element());
                    !(exit >= enter || exit.is_nan() || enter.is_nan())
                })
            })
        })
    };
    let mut left = parts.borrow().iter().flatten().count();
    let bounds = Cell::new(r);
    let (mut refresh, eye) = (left - left / 8, frame.lens.apex);
    let (mut planes, mut lines): (Vec<DVec3>, Vec<Line2>) = (Vec::new(), Vec::new());
    let mut visited = 0;
    walk(
        scene,
        frame,
        view,
        mirror,
        &bounds,
        (&mut visited, u64::MAX),
        hidden,
        |polygon, edges, film_rect, target| {
            if left == 0 {
                return false;
            }
            let light = matches!(target, Target::Light(_));
            // The planes through the eye and the polygon's edges, inwards ([`inward`]); for a
            // light also their film lines, inwards.
            planes.clear();
            lines.clear();
            for e in edges {
                let Some((n, positive)) = inward(e, polygon, eye) else {
                    return true;
                };
                planes.push(if positive { n } else { -n });
                if light {
                    let l = frame.edge_line(e);
                    lines.push(if positive { l } else { l.flipped() });
                }
            }
            // (A fragment's part on a mirror's side comes without its rectangle.)
            let (ia, ib, ja, jb) = match film_rect.or_else(|| self::film_rect(frame, polygon)) {
                Some(fr) => range(&fr),
                None => (0, nx, 0, ny),
            };
            let mut parts = parts.borrow_mut();
            for j in ja..jb {
                for i in ia..ib {
                    let Some(p) = parts[j * nx + i].as_mut() else {
                        continue;
                    };
                    if p.owner.is_some() {
                        continue;
                    }
                    if !light {
                        // A triangle takes the parts whose centre ray it holds.
                        if planes.iter().all(|n| n.dot(p.dir) >= 0.0) {
                            p.owner = Some(target);
                            left -= 1;
                        }
                        continue;
                    }
                    // A light takes its own area of the part, not the part: the surfaces
                    // close around a small light are the brightest it lights (a ceiling
                    // lamp's halo), and a part whose centre ray met the light would lose
                    // them whole (the smooth room was 3% dark at low quality). The part
                    // shrinks about its centre by what the light covers of it and stays
                    // free for what lies behind.
                    let mut inside = Window {
                        verts: p.poly.clone(),
                        edges: vec![BORDER; p.poly.len()],
                    };
                    for l in &lines {
                        inside = split(&inside, l, BORDER).0;
                        if inside.is_empty() {
                            break;
                        }
                    }
                    let area = crate::window::signed_area(&p.poly).abs();
                    let lit = crate::window::signed_area(&inside.verts).abs() / area;
                    if lit >= 1.0 - 1e-9 {
                        p.owner = Some(target);
                        left -= 1;
                    } else if lit > 0.0 {
                        let c = crate::window::centroid(&p.poly);
                        let f = (1.0 - lit).sqrt();
                        for q in &mut p.poly {
                            *q = c + (*q - c) * f;
                        }
                    }
                }
            }
            // The rectangle of the sub-cells left only culls: refresh it now and then.
            if left > 0 && left <= refresh {
                refresh = left - left / 8;
                let mut u = [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ];
                for p in parts.iter().flatten().filter(|p| p.owner.is_none()) {
                    for q in &p.poly {
                        u = [u[0].min(q.x), u[1].min(q.y), u[2].max(q.x), u[3].max(q.y)];
                    }
                }
                bounds.set(u);
            }
            left > 0
        },
    );
    let parts: Vec<Part> = parts.into_inner().into_iter().flatten().collect();
    let mut triangles: Vec<u32> = parts
        .iter()
        .filter_map(|p| match p.owner {
            Some(Target::Triangle(t)) => Some(t),
            _ => None,
        })
        .collect();
    triangles.sort_unstable();
    triangles.dedup();
    let confined = parts
        .into_iter()
        .filter_map(|p| {
            let target = p.owner?;
            let edges = vec![BORDER; p.poly.len()];
            Some(Confined {
                window: Window {
                    verts: p.poly,
                    edges,
                },
                target,
            })
        })
        .collect();
    Sampled {
        confined,
        triangles: triangles.len(),
        visited,
    }
}

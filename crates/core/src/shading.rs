//! Direct light at a shading point (thesis §3, reflection; §4.2, Algorithm 2's finite sums;
//! docs/design.md, "Shading").
//!
//! For each light whose area bundle is not empty, the light bundle ([`crate::light_bundle`])
//! leaves the exactly visible part of the light's silhouette polygon, and the reflected
//! radiance is `L_light · ∫_visible f(ωi, ωo) cos θi dωi`:
//!
//! * `diffuse`: `f = ρ/π` is constant, so the integral is `ρ/π` times Lambert's closed form
//!   over the visible polygons — exact for the polygon;
//! * `beckmann`, `facet`: the thesis's finite sum (§3.2). The silhouette's bounding square is
//!   divided into `g × g` cells ([`Quality::glossy_grid`]); each visible polygon is cut along
//!   the cells, and each part contributes `f(ω_c) · ∫_part cos θ dω`, with `ω_c` through the
//!   part's centroid and the cosine integral exact. The error is of second order in the cell
//!   size, and the sum is exact where `f` is constant over a cell;
//! * `roughplastic`, `plastic`: the same finite sums over their evaluable part (a smooth
//!   plastic's base seen through its coat);
//! * `mirror`, and a `plastic`'s coat: a Dirac delta: nothing here; what a mirror shows comes
//!   through its reflected bundle (`integrator`, thesis §2.6), a coat's weighted by its
//!   Fresnel term per piece.
//!
//! Normals: the horizon is the geometric tangent plane (light from below it is blocked by the
//! surface itself) and, with smooth shading, the shading normal's tangent plane too (the
//! cosine is clamped at zero there), as a path tracer evaluates them.

use glam::{DVec2, DVec3};
use scene::{Bsdf, Rgb};

use crate::area_bundle::{AreaBundle, AreaClass};
use crate::coverage::for_each_cell;
use crate::light::Shape;
use crate::light_bundle::{cosine_integral, trace_shared_view, trace_view, Piece, SharedEdges};
use crate::prepared::PreparedScene;
use crate::window::centroid;

/// The accuracy settings of the bundle integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quality {
    /// Each pixel piece of a confined bundle is shaded at the centroids of its parts in an
    /// `n × n` grid over the pixel (1: one shading point per pixel piece).
    pub shading_grid: u32,
    /// Vertices of the polygon that stands for a light's silhouette seen from a shading point.
    pub light_sides: usize,
    /// Cells per side of the finite-sum grid over a light for glossy materials.
    pub glossy_grid: u32,
    /// How many times a pixel piece may be quartered where the light it receives varies
    /// (adaptive refinement, see [`crate::integrator`]).
    pub max_refine: u32,
    /// Cells per side of a gather bundle's window (a hemicube face, or a glossy lobe) for
    /// light reflected more than once ([`crate::gather`]); halved at each further bounce.
    pub gather_grid: u32,
    /// Gather points per scene diagonal: the spacing of the grid over each triangle whose
    /// gathers pixels interpolate; halved at each further bounce. 0: no grid, a gather at
    /// every shading point (slow; a reference for the grid's error).
    pub gather_nodes: u32,
    /// Where linear interpolation over a gather lattice errs by more than this percentage of
    /// the light it interpolates (estimated from the nodes' second differences), a point reads
    /// the lattice four times finer ([`crate::gather`]). 0: never.
    pub gather_curvature: u32,
}

impl Quality {
    /// `low` = `1,16,2,0,4,8,0`: one shading point per pixel piece, not refined; 16-gon lights;
    /// 2 × 2 glossy cells; gathers of 4 × 4 cells per face, 8 per scene diagonal, lattices not
    /// refined for curvature.
    pub const LOW: Quality = Quality {
        shading_grid: 1,
        light_sides: 16,
        glossy_grid: 2,
        max_refine: 0,
        gather_grid: 4,
        gather_nodes: 8,
        gather_curvature: 0,
    };
    /// `default` = `1,32,4,2,8,16,7`: one shading point per pixel piece, refined up to twice;
    /// 32-gon lights; 4 × 4 glossy cells; gathers of 8 × 8 cells per face, 16 per diagonal,
    /// lattices refined where interpolation errs by more than 7%.
    pub const DEFAULT: Quality = Quality {
        shading_grid: 1,
        light_sides: 32,
        glossy_grid: 4,
        max_refine: 2,
        gather_grid: 8,
        gather_nodes: 16,
        gather_curvature: 7,
    };
    /// `high` = `2,96,8,4,16,32,5`: 2 × 2 shading points per pixel, refined up to 4 times;
    /// 96-gon lights; 8 × 8 glossy cells; gathers of 16 × 16 cells per face, 32 per diagonal,
    /// lattices refined where interpolation errs by more than 5%.
    pub const HIGH: Quality = Quality {
        shading_grid: 2,
        light_sides: 96,
        glossy_grid: 8,
        max_refine: 4,
        gather_grid: 16,
        gather_nodes: 32,
        gather_curvature: 5,
    };

    /// Parses `low`, `default`, `high`, or four, six or seven numbers
    /// `GRID,SIDES,GLOSSY,REFINE[,GATHER,NODES[,CURVE]]` (for example `2,64,6,3` or
    /// `1,32,4,2,12,24`): shading grid 1–16, light sides 3–4096, glossy grid 1–64, refinement
    /// 0–8, gather grid 2–64 (even), gather nodes 0–256 (0: a gather at every shading point),
    /// curvature tolerance 0–100 percent (0: lattices not refined for curvature). What is left
    /// out is the default's.
    ///
    /// # Errors
    /// A message saying what was expected.
    pub fn parse(s: &str) -> Result<Quality, String> {
        match s {
            "low" => return Ok(Self::LOW),
            "default" => return Ok(Self::DEFAULT),
            "high" => return Ok(Self::HIGH),
            _ => {}
        }
        let bad = || {
            format!("--quality {s}: expected low, default, high, or GRID,SIDES,GLOSSY,REFINE[,GATHER,NODES[,CURVE]] (for example 2,64,6,3) with GRID 1–16, SIDES 3–4096, GLOSSY 1–64, REFINE 0–8, GATHER 2–64 and even, NODES 0–256, CURVE 0–100")
        };
        let parts: Vec<u64> = s
            .split(',')
            .map(|p| p.trim().parse::<u64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        let d = Self::DEFAULT;
        let (gather, nodes, curve) = match parts[..] {
            [_, _, _, _] => (
                u64::from(d.gather_grid),
                u64::from(d.gather_nodes),
                u64::from(d.gather_curvature),
            ),
            [_, _, _, _, a, b] => (a, b, u64::from(d.gather_curvature)),
            [_, _, _, _, a, b, c] => (a, b, c),
            _ => return Err(bad()),
        };
        match parts[..4] {
            [g, n, k, r]
                if (1..=16).contains(&g)
                    && (3..=4096).contains(&n)
                    && (1..=64).contains(&k)
                    && r <= 8
                    && (2..=64).contains(&gather)
                    && gather % 2 == 0
                    && nodes <= 256
                    && curve <= 100 =>
            {
                Ok(Quality {
                    shading_grid: g as u32,
                    light_sides: n as usize,
                    glossy_grid: k as u32,
                    max_refine: r as u32,
                    gather_grid: gather as u32,
                    gather_nodes: nodes as u32,
                    gather_curvature: curve as u32,
                })
            }
            _ => Err(bad()),
        }
    }
}

impl Default for Quality {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// How much of the light a shading point sees, for the `lit` AOV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LitClass {
    /// Every light above the horizon is wholly visible.
    Lit,
    /// Some light is partly hidden.
    Penumbra,
    /// No light is visible at all.
    Umbra,
}

/// Visible fractions within this of 0 or 1 count as umbra or fully lit in [`LitClass`].
pub const CLASS_TOLERANCE: f64 = 1e-9;

/// What a shading point receives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointShade {
    /// Reflected radiance towards the viewer.
    pub radiance: Rgb,
    /// Per light (the first three): the visible fraction of the light's unoccluded
    /// cosine-weighted solid angle (0 where none of it is above the horizon).
    pub fractions: [f64; 3],
    /// The classification of the point.
    pub class: LitClass,
    /// Cutting-edge lines tested by the light bundles.
    pub edges_tested: u64,
    /// How far the point may move, conservatively, before an occluder starts or stops hiding
    /// part of a light ([`crate::light_bundle::VisibleLight::stable`], the least over lights).
    pub stable: f64,
    /// A lower bound on the width of the penumbra around the point
    /// ([`crate::light_bundle::VisibleLight::penumbra`], the least over lights).
    pub penumbra: f64,
    /// Whether a horizon (the surface's plane, or the shading normal's) cuts some light's
    /// silhouette: the light then varies across a surface faster than its distance says.
    pub horizon: bool,
}

/// What shading needs for a render: the scene, the quality, and the light polygon.
#[derive(Clone, Debug)]
pub struct Shading<'a> {
    /// The scene.
    pub scene: &'a PreparedScene,
    /// The accuracy settings.
    pub quality: Quality,
    /// The area-preserving polygon of the unit circle with the quality's vertex count.
    unit: Vec<DVec2>,
}

impl<'a> Shading<'a> {
    /// Shading of `scene` at `quality`.
    #[must_use]
    pub fn new(scene: &'a PreparedScene, quality: Quality) -> Self {
        Self {
            scene,
            quality,
            unit: crate::light_bundle::area_preserving_polygon(1.0, quality.light_sides),
        }
    }

    /// The direct light reflected at `x` towards `wo` (unit), for a surface with geometric
    /// normal `ng` and shading normal `ns` (unit, both on the viewer's side) and reflectance
    /// `bsdf`, from the lights of `bundles` (the area bundles of the point's region).
    #[must_use]
    pub fn shade_point(
        &self,
        x: DVec3,
        ng: DVec3,
        ns: DVec3,
        wo: DVec3,
        bsdf: &Bsdf,
        bundles: &[AreaBundle],
    ) -> PointShade {
        self.shade_point_shared(x, None, ng, ns, wo, bsdf, bundles, None, None, None)
    }

    /// [`Shading::shade_point`] at a point `x` of scene triangle `own` (if given), which is
    /// not an occluder of its own points (it may be a candidate of bundles shared by several
    /// triangles of one surface), with the occluders of a region prepared once
    /// ([`SharedEdges`], one per light, for a region holding `x`, prepared from the same
    /// candidates): a penumbra bundle with more than [`crate::area_bundle::RESTRICT_MAX`]
    /// candidates (one not restricted to a part) takes its occluders from there. `piece`: what
    /// the point stands for, where its stable margin is used ([`trace_shared_view`]).
    /// `known`: lights without extent whose visibility is known at the point (a mask), and
    /// those it is hidden from ([`crate::hard_shadow`]): they are not tested again.
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn shade_point_shared(
        &self,
        x: DVec3,
        own: Option<u32>,
        ng: DVec3,
        ns: DVec3,
        wo: DVec3,
        bsdf: &Bsdf,
        bundles: &[AreaBundle],
        shared: Option<&[SharedEdges]>,
        piece: Option<Piece>,
        known: Option<(u64, u64)>,
    ) -> PointShade {
        let (shading, scene, quality) = (self, self.scene, &self.quality);
        let mut out = PointShade {
            radiance: Rgb::ZERO,
            fractions: [0.0; 3],
            class: LitClass::Umbra,
            edges_tested: 0,
            stable: f64::INFINITY,
            penumbra: f64::INFINITY,
            horizon: false,
        };
        let horizons_both = [ng, ns];
        let horizons: &[DVec3] = if ns == ng {
            &horizons_both[..1]
        } else {
            &horizons_both
        };
        let (mut any_visible, mut all_whole) = (false, true);
        for b in bundles {
            if b.class == AreaClass::Empty {
                continue;
            }
            let light = &scene.lights[b.light as usize];
            let Some(view) = light.view(x, &shading.unit) else {
                continue;
            };
            let frame = view.frame;
            let bit = 1u64.checked_shl(b.light).unwrap_or(0);
            let known_here = known.filter(|&(k, _)| k & bit != 0 && view.is_point());
            let vis = match shared {
                // Known: only the horizon is tested.
                _ if known_here.is_some() => {
                    let mut v = trace_view(&view, horizons, std::iter::empty());
                    if known_here.is_some_and(|(_, hidden)| hidden & bit != 0) {
                        v.visible.clear();
                    }
                    v
                }
                // A bundle with few candidates was restricted to the point's part: its own
                // list is shorter than the region's prepared one.
                Some(sh) if b.uses_shared() => {
                    trace_shared_view(&view, horizons, &sh[b.light as usize], own, piece)
                }
                _ => trace_view(
                    &view,
                    horizons,
                    b.candidates.iter().filter(|c| Some(c.id) != own),
                ),
            };
            out.edges_tested += vis.edges_tested;
            out.stable = out.stable.min(vis.stable);
            out.penumbra = out.penumbra.min(vis.penumbra);
            let Some(window) = vis.unoccluded.first() else {
                continue;
            };
            if !view.is_point() {
                let whole = crate::window::signed_area(&view.window).abs();
                out.horizon |=
                    crate::window::signed_area(&window.verts).abs() < whole * (1.0 - 1e-9);
            }
            if view.is_point() {
                // A light without extent: `I cos θ / d²` (or `E cos θ`) where it is seen.
                let lit = !vis.visible.is_empty();
                if lit {
                    let wi = frame.w;
                    out.radiance += light.radiance
                        * bsdf.eval_local(ns, wi, wo)
                        * (ns.dot(wi).max(0.0) * view.point_weight);
                }
                if let Some(f) = out.fractions.get_mut(b.light as usize) {
                    *f = if lit { 1.0 } else { 0.0 };
                }
                any_visible |= lit;
                all_whole &= lit;
                continue;
            }
            let unoccluded = cosine_integral(&frame, &window.verts, ns);
            if unoccluded <= 0.0 {
                continue;
            }
            let mut visible = 0.0;
            let mut reflected = Rgb::ZERO;
            let grid = match bsdf {
                Bsdf::Diffuse { .. } => 1,
                Bsdf::Mirror { .. } | Bsdf::Conductor { .. } => 0,
                Bsdf::Beckmann { .. }
                | Bsdf::RoughConductor { .. }
                | Bsdf::Facet { .. }
                | Bsdf::RoughPlastic { .. }
                | Bsdf::Plastic { .. } => quality.glossy_grid,
            };
            // The finite-sum grid over the silhouette's bounding square (about the gnomonic
            // origin for a sphere, whose window is centred there).
            let (lo, side) = if matches!(light.shape, Shape::Sphere { .. }) {
                let radius = window
                    .verts
                    .iter()
                    .map(|p| p.abs().max_element())
                    .fold(0.0, f64::max);
                (DVec2::splat(-radius), 2.0 * radius)
            } else {
                let (lo, hi) = window.verts.iter().fold(
                    (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                    |(lo, hi), &p| (lo.min(p), hi.max(p)),
                );
                (lo, (hi - lo).max_element())
            };
            for w in &vis.visible {
                let e = if vis.cut {
                    cosine_integral(&frame, &w.verts, ns)
                } else {
                    unoccluded
                };
                visible += e;
                if grid == 1 {
                    let wi = frame.direction(centroid(&w.verts)).normalize();
                    reflected += bsdf.eval_local(ns, wi, wo) * e;
                } else if grid > 1 {
                    let h = side / f64::from(grid);
                    let local: Vec<DVec2> = w.verts.iter().map(|&p| (p - lo) / h).collect();
                    for_each_cell(&local, grid, grid, |_, _, part| {
                        let part: Vec<DVec2> = part.iter().map(|&q| q * h + lo).collect();
                        let e = cosine_integral(&frame, &part, ns);
                        if e > 0.0 {
                            let wi = frame.direction(centroid(&part)).normalize();
                            reflected += bsdf.eval_local(ns, wi, wo) * e;
                        }
                    });
                }
            }
            out.radiance += light.radiance * reflected;
            let fraction = (visible / unoccluded).min(1.0);
            if let Some(f) = out.fractions.get_mut(b.light as usize) {
                *f = fraction;
            }
            // Occluders may cut the window into pieces without hiding any of it, so the class
            // follows the fraction, up to rounding.
            any_visible |= fraction > CLASS_TOLERANCE;
            all_whole &= fraction >= 1.0 - CLASS_TOLERANCE;
        }
        out.class = if !any_visible {
            LitClass::Umbra
        } else if all_whole {
            LitClass::Lit
        } else {
            LitClass::Penumbra
        };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Quality;

    #[test]
    fn quality_strings_parse_with_or_without_the_gather_settings() {
        assert_eq!(Quality::parse("default"), Ok(Quality::DEFAULT));
        assert_eq!(Quality::parse("1,32,4,2"), Ok(Quality::DEFAULT));
        assert_eq!(Quality::parse("1,32,4,2,8,16"), Ok(Quality::DEFAULT));
        assert_eq!(Quality::parse("1,32,4,2,8,16,7"), Ok(Quality::DEFAULT));
        assert_eq!(Quality::parse("1,16,2,0,4,8,0"), Ok(Quality::LOW));
        assert_eq!(Quality::parse("2,96,8,4,16,32,5"), Ok(Quality::HIGH));
        let q = Quality::parse("1,32,4,2,8,16,0").unwrap();
        assert_eq!(q.gather_curvature, 0);
        for bad in ["1,32,4,2,8,16,101", "1,32,4,2,8", "1,32,4,2,8,16,10,1"] {
            let e = Quality::parse(bad).unwrap_err();
            assert!(e.contains("CURVE 0–100"), "{bad}: {e}");
        }
    }
}

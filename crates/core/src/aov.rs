//! Unlit images from the camera bundles (AOVs), and the driver that renders them tile by
//! tile in parallel.
//!
//! | AOV | per confined bundle, at the centroid of each pixel piece |
//! |---|---|
//! | `albedo` | the material's reflectance colour; black for the back of a one-sided surface and for lights |
//! | `normal` | the shading normal (front side), raw components in `[-1, 1]` |
//! | `depth` | the distance from the eye to the surface |
//! | `coverage` | 1: the pixel value is the covered area (1 in a closed scene) |
//! | `bundles` | a colour per confined bundle (the thesis's Figure 12) |
//!
//! A pixel's value is `Σ area · value` over the pieces of bundles inside it (box filter).
//! Tiles cover whole pixels, so each pixel is summed by one tile in a fixed order: the image
//! is the same on any number of threads.

use std::time::Instant;

use film::Film;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use scene::Camera;

use crate::bundle::Target;
use crate::camera_bundles::{subdivide_tile, CameraView, Frame, TileResult};
use crate::coverage::for_each_pixel;
use crate::prepared::PreparedScene;

/// The unlit outputs of the bundle integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// Reflectance colour of the first surface seen.
    Albedo,
    /// Shading normal of the first surface seen.
    Normal,
    /// Distance from the eye to the first surface seen.
    Depth,
    /// Covered fraction of the pixel.
    Coverage,
    /// A colour per confined bundle.
    Bundles,
}

impl Aov {
    /// Every AOV, by name.
    pub const ALL: [(&'static str, Aov); 5] = [
        ("albedo", Aov::Albedo),
        ("normal", Aov::Normal),
        ("depth", Aov::Depth),
        ("coverage", Aov::Coverage),
        ("bundles", Aov::Bundles),
    ];

    /// The AOV called `name`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Aov> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
    }
}

/// The tile side in pixels for an image of `pixels` pixels showing `triangles` triangles:
/// about 96 triangles per tile, between 4 and 32 pixels a side. A tile's cost grows with the
/// square of the triangles it sees (every fragment meets every unconfined piece left), so
/// dense scenes get small tiles. It depends on the scene only, never on the threads.
#[must_use]
pub fn tile_size(pixels: u64, triangles: usize) -> u32 {
    let side = (pixels as f64 * 96.0 / triangles.max(1) as f64).sqrt();
    (side.round() as u32).clamp(4, 32)
}

/// Figures from one render of the camera bundles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraStats {
    /// Tiles rendered.
    pub tiles: u64,
    /// Confined bundles made.
    pub confined: u64,
    /// Candidate pieces found empty and dropped.
    pub empty_dropped: u64,
    /// Fragments visited in BSP order, over all tiles.
    pub fragments_visited: u64,
    /// Mean number of cutting edges bounding a confined bundle's window.
    pub cutting_edges_mean: f64,
    /// The most cutting edges bounding one confined bundle.
    pub cutting_edges_max: u64,
    /// Sum of the confined bundles' window areas (pixels²).
    pub confined_area: f64,
    /// Area of the image whose rays leave the scene (pixels²).
    pub escaped_area: f64,
    /// Seconds spent subdividing bundles.
    pub bundle_seconds: f64,
    /// Seconds spent on coverage and shading.
    pub shading_seconds: f64,
}

/// A deterministic, well-spread colour for bundle number `k` of tile `t`.
fn bundle_colour(t: u64, k: u64) -> DVec3 {
    let mut h = (t << 32 | k).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    let c = |s: u32| 0.15 + 0.85 * f64::from(((h >> s) & 0xff) as u8) / 255.0;
    DVec3::new(c(0), c(8), c(16))
}

/// The value of `aov` for a confined bundle on `triangle` seen at film point `p`.
fn shade(
    scene: &PreparedScene,
    frame: &Frame,
    target: Target,
    p: DVec2,
    aov: Aov,
    colour: DVec3,
) -> DVec3 {
    let eye = frame.lens.apex;
    let d = frame.direction(p);
    match (aov, target) {
        (Aov::Coverage, _) => DVec3::ONE,
        (Aov::Bundles, _) => colour,
        // A light reflects nothing: its albedo is black, as for the reference tracer.
        (Aov::Albedo, Target::Light(_)) => DVec3::ZERO,
        (Aov::Depth | Aov::Normal, Target::Light(l)) => {
            // The point where the ray enters the sphere (or, at the polygon's rim just
            // outside the circle, the point of the sphere nearest the ray).
            let light = &scene.lights[l as usize];
            let u = d.normalize();
            let oc = eye - light.center;
            let b = oc.dot(u);
            let disc = (b * b - oc.length_squared() + light.radius * light.radius).max(0.0);
            let x = eye + u * (-b - disc.sqrt());
            if aov == Aov::Depth {
                DVec3::splat((x - eye).length())
            } else {
                (x - light.center).normalize_or_zero()
            }
        }
        (_, Target::Triangle(t)) => {
            let tri = &scene.triangles[t as usize];
            // The point where the ray meets the triangle's plane.
            let x = eye + d * (tri.ng.dot(tri.v[0] - eye) / tri.ng.dot(d));
            match aov {
                Aov::Depth => DVec3::splat((x - eye).length()),
                Aov::Normal => tri.shading_normal(tri.barycentric(x)),
                _ => {
                    let m = &scene.materials[tri.material];
                    match m.oriented_normals(tri.ng, tri.ng, -d) {
                        Some(_) => m.bsdf.albedo(),
                        None => DVec3::ZERO,
                    }
                }
            }
        }
    }
}

/// Renders `aovs` of `scene` seen by `camera`, one film each. `progress` is called with the
/// number of pixels finished after each tile.
pub fn render_aovs(
    scene: &PreparedScene,
    camera: &Camera,
    aovs: &[Aov],
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Film>, CameraStats) {
    let frame = Frame::new(camera);
    let view = CameraView::new(scene, &frame);
    let (w, h) = (frame.sensor.width, frame.sensor.height);
    let tile = tile_size(u64::from(w) * u64::from(h), scene.triangles.len());
    let tiles_x = w.div_ceil(tile);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(tile))
        .flat_map(|ty| (0..tiles_x).map(move |tx| (tx, ty)))
        .collect();
    struct TileOut {
        x0: u32,
        y0: u32,
        tw: u32,
        values: Vec<Vec<DVec3>>,
        result: TileResult,
        bundle_s: f64,
        shade_s: f64,
    }
    let outs: Vec<TileOut> = tiles
        .par_iter()
        .enumerate()
        .map(|(ti, &(tx, ty))| {
            let (x0, y0) = (tx * tile, ty * tile);
            let (x1, y1) = ((x0 + tile).min(w), (y0 + tile).min(h));
            let t0 = Instant::now();
            let result = subdivide_tile(
                scene,
                &frame,
                &view,
                f64::from(x0),
                f64::from(y0),
                f64::from(x1),
                f64::from(y1),
            );
            let bundle_s = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let tw = x1 - x0;
            let mut values = vec![vec![DVec3::ZERO; (tw * (y1 - y0)) as usize]; aovs.len()];
            for (k, c) in result.confined.iter().enumerate() {
                let colour = bundle_colour(ti as u64, k as u64);
                for_each_pixel(&c.window.verts, w, h, |x, y, area, centroid| {
                    // A window lies inside its tile; a pixel outside it would be a bug, and
                    // must not land in another pixel's slot.
                    debug_assert!((x0..x1).contains(&x) && (y0..y1).contains(&y));
                    if !(x0..x1).contains(&x) || !(y0..y1).contains(&y) {
                        return;
                    }
                    let i = ((y - y0) * tw + (x - x0)) as usize;
                    for (a, aov) in aovs.iter().enumerate() {
                        values[a][i] +=
                            shade(scene, &frame, c.target, centroid, *aov, colour) * area;
                    }
                });
            }
            let shade_s = t1.elapsed().as_secs_f64();
            progress(u64::from(tw * (y1 - y0)));
            TileOut {
                x0,
                y0,
                tw,
                values,
                result,
                bundle_s,
                shade_s,
            }
        })
        .collect();
    let mut films: Vec<Film> = aovs.iter().map(|_| Film::new(w, h)).collect();
    let mut stats = CameraStats {
        tiles: outs.len() as u64,
        ..CameraStats::default()
    };
    let mut edges_total = 0u64;
    for o in &outs {
        for (a, vals) in o.values.iter().enumerate() {
            for (i, v) in vals.iter().enumerate() {
                let (x, y) = (o.x0 + i as u32 % o.tw, o.y0 + i as u32 / o.tw);
                films[a].set(x, y, [v.x as f32, v.y as f32, v.z as f32]);
            }
        }
        let r = &o.result;
        stats.confined += r.confined.len() as u64;
        stats.empty_dropped += r.empty_dropped;
        stats.fragments_visited += r.fragments_visited;
        stats.escaped_area += r.escaped_area;
        for c in &r.confined {
            let mut ids: Vec<u32> = c
                .window
                .edges
                .iter()
                .copied()
                .filter(|&e| e != crate::window::BORDER)
                .collect();
            ids.sort_unstable();
            ids.dedup();
            edges_total += ids.len() as u64;
            stats.cutting_edges_max = stats.cutting_edges_max.max(ids.len() as u64);
            stats.confined_area += crate::window::signed_area(&c.window.verts).abs();
        }
        stats.bundle_seconds += o.bundle_s;
        stats.shading_seconds += o.shade_s;
    }
    stats.cutting_edges_mean = if stats.confined > 0 {
        edges_total as f64 / stats.confined as f64
    } else {
        0.0
    };
    (films, stats)
}

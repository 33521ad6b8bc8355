//! # bundletrace-reference: the oracle
//!
//! An ordinary Monte Carlo path tracer (`docs/design.md`, "The oracle"): SAH BVH ([`bvh`]),
//! watertight ray–triangle intersection ([`triangle`]), next-event estimation of sphere
//! lights by uniform cone sampling, BSDF sampling for all four materials, multiple importance
//! sampling ([`integrator`]). It exists to check the bundle tracer and to measure it against;
//! the bundle integrator never calls it.
//!
//! ## Brief overview
//!
//! [`render`] builds a [`TracerScene`] from a validated `SceneDesc`, then renders tiles of
//! 16×16 pixels in parallel (rayon). Each pixel has its own random stream, seeded from the
//! render seed and the pixel's index, and every 2D decision of its `spp` paths (the pixel
//! position, light samples, BSDF samples) is stratified over a `√spp × √spp` jittered grid,
//! each with its own permutation ([`sampler`], as Mitsuba's `stratified` sampler), so the
//! image depends on the seed only, never on the number of threads, and two seeds give
//! independent estimates. A box filter: every sample
//! weighs the same, and samples never leave their pixel.

#![warn(missing_docs)]

pub mod bvh;
pub mod integrator;
pub mod rng;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod triangle;

use film::Film;
use glam::DVec3;
use rayon::prelude::*;
use sampler::Sampler;

pub use integrator::Quantity;
pub use scene::TracerScene;

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Samples per pixel (at least 1).
    pub spp: u32,
    /// Reflections a path may make: 1 = direct light only.
    pub max_bounces: u32,
    /// Seed of every random stream.
    pub seed: u64,
    /// What to estimate.
    pub quantity: Quantity,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            spp: 64,
            max_bounces: 1,
            seed: 0,
            quantity: Quantity::Radiance,
        }
    }
}

/// Tile side in pixels.
pub const TILE: u32 = 16;

/// Renders `desc` (validated) with the path tracer. `progress` is called with the number of
/// pixels finished after each tile, from whichever thread finished it.
pub fn render(
    desc: &::scene::SceneDesc,
    settings: &Settings,
    progress: &(dyn Fn(u64) + Sync),
) -> Film {
    let s = TracerScene::new(desc);
    render_prepared(&s, &desc.camera, settings, progress)
}

/// Renders an already prepared scene through `camera`.
pub fn render_prepared(
    s: &TracerScene,
    camera: &::scene::Camera,
    settings: &Settings,
    progress: &(dyn Fn(u64) + Sync),
) -> Film {
    render_controlled(s, camera, settings, progress, &|| false).0
}

/// [`render_prepared`] that stops once `stop` returns `true` (a time limit; polled before
/// every pixel, and it must stay `true` once it is): tiles not finished are discarded and
/// stay black; also returns how many tiles it skipped.
pub fn render_controlled(
    s: &TracerScene,
    camera: &::scene::Camera,
    settings: &Settings,
    progress: &(dyn Fn(u64) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> (Film, u64) {
    let full = film::Crop::full(camera.width, camera.height);
    render_region(s, camera, settings, full, progress, stop)
}

/// [`render_controlled`] of the window `crop` of the image only (it must lie in the image,
/// [`film::Crop::check`]): the film is its size, and its pixels are the whole render's, bit
/// for bit (each pixel's samples depend on the seed and the pixel alone).
pub fn render_region(
    s: &TracerScene,
    camera: &::scene::Camera,
    settings: &Settings,
    crop: film::Crop,
    progress: &(dyn Fn(u64) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> (Film, u64) {
    let (w, h) = (crop.x + crop.width, crop.y + crop.height);
    let (cx, cy) = (crop.x / TILE, crop.y / TILE);
    let tiles: Vec<(u32, u32)> = (cy..h.div_ceil(TILE))
        .flat_map(|ty| (cx..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .collect();
    let spp = settings.spp.max(1);
    /// A rendered tile's pixels, `None` for a tile not started.
    type Tile = Option<Vec<(u32, u32, [f32; 3])>>;
    // One tile per job, so that threads share the costly tiles to the end.
    let rendered: Vec<Tile> = tiles
        .par_iter()
        .with_max_len(1)
        .map(|&(tx, ty)| {
            if stop() {
                return None;
            }
            let mut out = Vec::with_capacity((TILE * TILE) as usize);
            for y in (ty * TILE).max(crop.y)..((ty + 1) * TILE).min(h) {
                for x in (tx * TILE).max(crop.x)..((tx + 1) * TILE).min(w) {
                    // Heard inside the tile too: a tile still running is discarded.
                    if stop() {
                        return None;
                    }
                    out.push((x, y, pixel(s, camera, settings, spp, x, y)));
                }
            }
            progress(out.len() as u64);
            Some(out)
        })
        .collect();
    let skipped = rendered.iter().filter(|t| t.is_none()).count() as u64;
    let mut film = Film::new(crop.width, crop.height);
    for tile in rendered.into_iter().flatten() {
        for (x, y, v) in tile {
            film.set(x - crop.x, y - crop.y, v);
        }
    }
    (film, skipped)
}

fn pixel(
    s: &TracerScene,
    camera: &::scene::Camera,
    settings: &Settings,
    spp: u32,
    x: u32,
    y: u32,
) -> [f32; 3] {
    let index = u64::from(y) * u64::from(camera.width) + u64::from(x);
    let mut rng = rng::Pcg32::new(settings.seed, index);
    let strata = sampler::PixelStrata::new(spp, &mut rng);
    let mut sum = DVec3::ZERO;
    for k in 0..spp {
        let mut sample = strata.sample(k, &mut rng);
        let (du, dv) = sample.next_2d();
        let (u, v) = (f64::from(x) + du, f64::from(y) + dv);
        let dir = camera.ray_direction(u, v).normalize();
        sum += integrator::trace(
            s,
            camera.position,
            dir,
            settings.max_bounces,
            settings.quantity,
            &mut sample,
        );
    }
    let m = sum / f64::from(spp);
    [m.x as f32, m.y as f32, m.z as f32]
}

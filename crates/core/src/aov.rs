//! Arbitrary output variables: what the camera bundles see, beside the shaded image.
//!
//! | AOV | per confined bundle, at the centroid of each pixel piece |
//! |---|---|
//! | `albedo` | the material's reflectance colour; black for the back of a one-sided surface and for lights |
//! | `normal` | the shading normal (front side), raw components in `[-1, 1]` |
//! | `depth` | the distance from the eye to the surface |
//! | `coverage` | 1: the pixel value is the covered area (1 in a closed scene) |
//! | `bundles` | a colour per confined bundle (the thesis's Figure 12) |
//! | `shadow` | the visible fraction of each light's unoccluded (cosine-weighted) solid angle: grey for one light, red and green for two, red, green and blue for the first three |
//! | `lit` | the light bundles' classification: fully lit (gold), penumbra (red), umbra (dark blue) |
//!
//! A pixel's value is `Σ area · value` over the pieces of bundles inside it (box filter);
//! lights and the background are black in `shadow` and `lit`.

use glam::{DVec2, DVec3};

use crate::bundle::Target;
use crate::camera_bundles::Frame;
use crate::prepared::PreparedScene;
use crate::shading::LitClass;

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
    /// The unoccluded fraction of each light.
    Shadow,
    /// Fully lit / penumbra / umbra.
    Lit,
}

impl Aov {
    /// Every AOV, by name.
    pub const ALL: [(&'static str, Aov); 7] = [
        ("albedo", Aov::Albedo),
        ("normal", Aov::Normal),
        ("depth", Aov::Depth),
        ("coverage", Aov::Coverage),
        ("bundles", Aov::Bundles),
        ("shadow", Aov::Shadow),
        ("lit", Aov::Lit),
    ];

    /// Its name (as `--aov` and Python's `aovs` take it).
    #[must_use]
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, a)| *a == self)
            .map_or("?", |(n, _)| *n)
    }

    /// Every AOV's name, comma-separated (for messages).
    #[must_use]
    pub fn names() -> String {
        Self::ALL.map(|(n, _)| n).join(", ")
    }

    /// Whether the AOV needs the light bundles.
    #[must_use]
    pub fn needs_light(self) -> bool {
        matches!(self, Aov::Shadow | Aov::Lit)
    }

    /// The AOV called `name`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Aov> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
    }
}

/// The tile side in pixels for an image of `pixels` pixels showing `triangles` triangles:
/// about 384 triangles per tile, between 4 and 32 pixels a side. A tile's camera bundles
/// cost more than linearly in the triangles it sees (every fragment meets every unconfined
/// piece left), so dense scenes get smaller tiles; but each tile finds its own area bundles
/// (a BSP query per surface and light, [`crate::integrator`]), so tiles too small pay for
/// those instead. On nefertiti (99,938 triangles, 256²) 8-pixel tiles (96 triangles a tile)
/// spent 7.2 CPU-s on area bundles and 0.9 on camera bundles; 16-pixel tiles spend 1.9 and
/// 0.9, and 32-pixel ones 1.8 and 1.1. It depends on the scene only, never on the threads.
#[must_use]
pub fn tile_size(pixels: u64, triangles: usize) -> u32 {
    let side = (pixels as f64 * 384.0 / triangles.max(1) as f64).sqrt();
    (side.round() as u32).clamp(4, 32)
}

/// The `lit` AOV's colour for a class.
#[must_use]
pub fn lit_colour(c: LitClass) -> DVec3 {
    match c {
        LitClass::Lit => DVec3::new(1.0, 0.8, 0.25),
        LitClass::Penumbra => DVec3::new(0.85, 0.15, 0.15),
        LitClass::Umbra => DVec3::new(0.05, 0.05, 0.3),
    }
}

/// The `shadow` AOV's colour for the fractions of the first three lights of `lights`.
#[must_use]
pub fn shadow_colour(f: [f64; 3], lights: usize) -> DVec3 {
    match lights {
        0 => DVec3::ZERO,
        1 => DVec3::splat(f[0]),
        2 => DVec3::new(f[0], f[1], 0.0),
        _ => DVec3::from_array(f),
    }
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
pub(crate) fn bundle_colour(t: u64, k: u64) -> DVec3 {
    let mut h = (t << 32 | k).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    let c = |s: u32| 0.15 + 0.85 * f64::from(((h >> s) & 0xff) as u8) / 255.0;
    DVec3::new(c(0), c(8), c(16))
}

/// The value of an unlit `aov` for a confined bundle on `target` seen at film point `p`
/// (`colour`: the bundle's colour for [`Aov::Bundles`]). The lit AOVs are black here.
pub(crate) fn unlit(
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
        (Aov::Shadow | Aov::Lit, _) => DVec3::ZERO,
        (Aov::Bundles, _) => colour,
        // A light reflects nothing: its albedo is black, as for the reference tracer.
        (Aov::Albedo, Target::Light(_)) => DVec3::ZERO,
        (Aov::Depth | Aov::Normal, Target::Light(l)) => {
            // The point where the ray enters the sphere (or, at the polygon's rim just
            // outside the circle, the point of the sphere nearest the ray).
            // Only spheres are seen as lights (polygon lights are scene triangles).
            let (center, radius) = match scene.lights[l as usize].shape {
                crate::light::Shape::Sphere { center, radius } => (center, radius),
                _ => return DVec3::ZERO,
            };
            let u = d.normalize();
            let oc = eye - center;
            let b = oc.dot(u);
            let disc = (b * b - oc.length_squared() + radius * radius).max(0.0);
            let x = eye + u * (-b - disc.sqrt());
            if aov == Aov::Depth {
                DVec3::splat((x - eye).length())
            } else {
                (x - center).normalize_or_zero()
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

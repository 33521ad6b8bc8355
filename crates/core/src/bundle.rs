//! The bundles of the thesis as types (§2.2 Definition 2.1, §2.3 Definitions 2.2 and 2.3,
//! §2.6 child bundles).
//!
//! * A [`GenericBundle`] starts at a source — a point (the pinhole's lens bundle, a shading
//!   point) or a triangle — and contains the rays that pass every cutting edge on its
//!   positive side; it is *confined* when it has a target triangle, *unconfined* otherwise,
//!   and *empty* when no ray is left.
//! * The camera is a [`LensBundle`] with a single source point (the thesis's camera obscura)
//!   and a [`SensorBundle`] from the sensor quad, whose cells are the pixels.
//! * Bundles form a tree (thesis Figure 3): each keeps its parent.
//!
//! For a point source the rays through an image-plane window are the window itself, so the
//! subdivision ([`crate::camera_bundles`]) works on windows in film coordinates; the bundle
//! keeps the cutting edges (as PGA lines) that bound it.

use glam::{DVec2, DVec3};
use pga::Line;

/// Where a bundle's rays start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// A single point: the pinhole's lens bundle (§2.3), or a shading point.
    Point(DVec3),
    /// A scene triangle, by index (§2.2).
    Triangle(u32),
}

/// What a confined bundle leads to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// A scene triangle, by index.
    Triangle(u32),
    /// A sphere light, by index (thesis §2.3: a bundle "leading to a light source").
    Light(u32),
}

/// A cutting edge (§2.5): a line, and the side of it the bundle's rays pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CuttingEdge {
    /// The edge's line, built from two points in canonical order.
    pub line: Line,
    /// `true` when rays pass on the line's positive side, `(Λ ∨ p1) ∨ p2 > 0`.
    pub positive: bool,
}

/// Index of a bundle in a render's bundle list.
pub type BundleId = u32;

/// The thesis's generic bundle (Definition 2.1).
#[derive(Clone, Debug, PartialEq)]
pub struct GenericBundle {
    /// Where the rays start.
    pub source: Source,
    /// The cutting edges every ray passes on the given side.
    pub cutting_edges: Vec<CuttingEdge>,
    /// The target of a confined bundle; `None` while unconfined.
    pub target: Option<Target>,
    /// For a point source: the window (convex polygon, film coordinates) its rays cross.
    pub window: Vec<DVec2>,
    /// The bundle this one is a child of (§2.6), `None` at the camera.
    pub parent: Option<BundleId>,
}

impl GenericBundle {
    /// Whether the bundle has a target triangle.
    #[must_use]
    pub fn is_confined(&self) -> bool {
        self.target.is_some()
    }

    /// Whether no ray is left (its window has no area).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.window.len() < 3
    }
}

/// The lens bundle of a pinhole camera (Definition 2.2 with one source point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LensBundle {
    /// The pinhole.
    pub apex: DVec3,
}

/// The sensor bundle (Definition 2.3): from the sensor quad to the lens; its cells are the
/// pixels of a `width × height` image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorBundle {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl SensorBundle {
    /// The cell (pixel) `(x, y)` as a window in film coordinates.
    #[must_use]
    pub fn cell(&self, x: u32, y: u32) -> Vec<DVec2> {
        let (u, v) = (f64::from(x), f64::from(y));
        crate::window::rect(u, v, u + 1.0, v + 1.0)
    }
}

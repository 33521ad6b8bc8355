//! # bundletrace-core: the bundle tracer
//!
//! The pipeline of the thesis (§4): the scene's triangles are ordered by a BSP tree
//! ([`bsp`]), camera bundles are subdivided front to back along cutting edges, light is
//! computed over the bundles, and the film receives exact pixel coverage.
//!
//! | stage | module |
//! |---|---|
//! | BSP tree over the triangles, lights at its leaves | [`bsp`] |
//! | welded mesh connectivity: shared edges, smooth and flat surfaces | [`connectivity`] |
//! | flat regions merged into polygons, triangulated minimally | [`remesh`] |
//! | camera bundles, subdivided front to back | [`camera_bundles`], [`window`], [`polygon`] |
//! | lights: spheres and emitting polygons, what every stage asks of them | [`light`] |
//! | area bundles to the lights: candidate occluders | [`area_bundle`] |
//! | light bundles per shading point: the visible part of a light | [`light_bundle`], [`silhouette`] |
//! | direct light from the visible parts | [`shading`] |
//! | hard shadows of point and directional lights, cut exactly on the film | [`hard_shadow`] |
//! | light reflected more than once: gather bundles (finite sums) | [`gather`] |
//! | the tree of bundles | [`bundle_graph`] |
//! | exact pixel coverage, the film, the AOVs | [`coverage`], [`aov`], [`integrator`] |
//!
//! Mirrors are followed by reflected bundles (`Frame::reflected_in`, `subdivide_window`);
//! glossy and diffuse surfaces by gather bundles ([`gather`]).

#![warn(missing_docs)]

pub mod aov;
pub mod area_bundle;
pub mod bsp;
pub mod bundle;
pub mod bundle_graph;
pub mod camera_bundles;
pub mod connectivity;
pub mod coverage;
pub mod direct_cache;
pub mod gather;
pub mod hard_shadow;
pub mod integrator;
pub mod light;
pub mod light_bundle;
pub mod polygon;
pub mod prepared;
pub mod records;
pub mod remesh;
pub mod shading;
pub mod silhouette;
pub mod texturing;
pub mod window;

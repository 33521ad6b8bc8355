//! # bundletrace-core: the bundle tracer
//!
//! The pipeline of the thesis (§4): the scene's triangles are ordered by a BSP tree
//! ([`bsp`]), camera bundles are subdivided front to back along cutting edges, light is
//! computed over the bundles, and the film receives exact pixel coverage. This crate grows
//! one stage at a time: so far the BSP tree, the camera bundles and exact coverage, shaded
//! with unlit AOVs ([`aov`]).

#![warn(missing_docs)]

pub mod aov;
pub mod bsp;
pub mod bundle;
pub mod camera_bundles;
pub mod coverage;
pub mod polygon;
pub mod prepared;
pub mod window;

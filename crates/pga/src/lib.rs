//! # bundletrace-pga: plane-based geometric algebra for bundle tracing
//!
//! The thesis (Zaaijer 2010, §2.2 and §2.5) builds its bundles in the conformal model of
//! geometric algebra. bundletrace uses 3D *projective* geometric algebra, R(3,0,1), which has
//! the same constructions for flat objects in far fewer components (see `docs/design.md`).
//!
//! ## Brief overview
//!
//! * [`Plane`] — a grade-1 element `a e1 + b e2 + c e3 + d e0`: the plane `ax + by + cz + d = 0`.
//! * [`Line`] — a grade-2 element (Plücker coordinates): a direction in `e23, e31, e12` and a
//!   moment in `e01, e02, e03`.
//! * [`Point`] — a grade-3 element `x e032 + y e013 + z e021 + w e123`; `w = 0` is an ideal
//!   point, a direction.
//!
//! Operations, one file each:
//!
//! * [`join`] (`∨`, the regressive product): point ∨ point = line, line ∨ point = plane,
//!   plane ∨ point = the signed value of the plane at the point (a pseudoscalar).
//! * [`meet`] (`∧`, the outer product): plane ∧ plane = line, line ∧ plane = point.
//! * [`reflect`]: the sandwich `X' = n X n⁻¹` in a plane `n` (thesis §3: `r = n l n⁻¹`).
//! * [`project`]: orthogonal projection of a point on a plane.
//! * [`predicates`]: exact signs of orientation tests (Shewchuk's adaptive `orient3d`, through
//!   the `robust` crate) and of plane evaluations (exact expansion arithmetic). Every
//!   decision of topology in bundletrace — which side, which order — goes through these.
//!
//! The operators mirror the algebra as `klein` does: `a | b` is the join (`∨`), `a ^ b` the meet
//! (`∧`). Arithmetic is plain `f64`; only signs are made exact.

#![warn(missing_docs)]

pub mod join;
pub mod line;
pub mod meet;
pub mod plane;
pub mod point;
pub mod predicates;
pub mod project;
pub mod reflect;

pub use line::Line;
pub use plane::Plane;
pub use point::Point;
pub use predicates::Sign;

/// The vector type used at the boundary with ordinary linear algebra.
pub use glam::DVec3;

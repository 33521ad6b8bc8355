//! Watertight ray–triangle intersection (Woop, Benthin & Wald, JCGT 2013).
//!
//! The ray is sheared so that it runs along +z through the origin; each edge function is
//! then a 2D cross product of the sheared vertices, computed identically for two triangles
//! that share an edge, so a ray can never slip through the seam between them.

use glam::DVec3;

/// A ray prepared for the watertight test: the dominant axis and the shear.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    /// Origin.
    pub origin: DVec3,
    /// Direction (need not be unit).
    pub dir: DVec3,
    /// Component-wise reciprocal of the direction (for box tests).
    pub inv_dir: DVec3,
    k: [usize; 3],
    shear: DVec3,
}

impl ShearedRay {
    /// Prepares a ray from `origin` along `dir` (non-zero).
    #[must_use]
    pub fn new(origin: DVec3, dir: DVec3) -> Self {
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = DVec3::new(dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]);
        Self {
            origin,
            dir,
            inv_dir: dir.recip(),
            k: [kx, ky, kz],
            shear,
        }
    }
}

/// A hit: distance along the ray (in units of `dir`) and barycentric weights of the three
/// vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    /// Ray parameter of the hit.
    pub t: f64,
    /// Weights of vertices 0, 1, 2 (summing to one).
    pub bary: [f64; 3],
}

/// Intersects the ray with triangle `(v0, v1, v2)` in `(t_min, t_max)`, from either side.
#[must_use]
pub fn intersect(
    r: &ShearedRay,
    v0: DVec3,
    v1: DVec3,
    v2: DVec3,
    t_min: f64,
    t_max: f64,
) -> Option<TriHit> {
    let [kx, ky, kz] = r.k;
    let s = r.shear;
    let a = v0 - r.origin;
    let b = v1 - r.origin;
    let c = v2 - r.origin;
    let ax = a[kx] - s.x * a[kz];
    let ay = a[ky] - s.y * a[kz];
    let bx = b[kx] - s.x * b[kz];
    let by = b[ky] - s.y * b[kz];
    let cx = c[kx] - s.x * c[kz];
    let cy = c[ky] - s.y * c[kz];
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t_scaled = s.z * (u * a[kz] + v * b[kz] + w * c[kz]);
    let t = t_scaled / det;
    if !(t > t_min && t < t_max) {
        return None;
    }
    let inv = 1.0 / det;
    Some(TriHit {
        t,
        bary: [u * inv, v * inv, w * inv],
    })
}

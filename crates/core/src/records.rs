//! Where gather bundles are made: sites placed in world space by need (thesis §4.2's "grid on
//! the source region", issue 15), so that their number follows the scene's surfaces and how
//! fast light varies over them, not how finely the surfaces are tessellated.
//!
//! A [`Sites`] set is made for one spacing `s`: every surface point is a candidate (each
//! triangle contributes the centroids of its own lattice of `⌈longest edge / s⌉` steps, on each
//! side it is seen from), and in every cube of side `s` (a *voxel*) and every bin of shading
//! normals (the 24 quadrants of the cube map) the candidate nearest the voxel's centre becomes
//! a site. A site is a function of the scene alone (ties break on the triangle and candidate
//! indices), so sites do not depend on threads or on the order of lookups. A flat floor of two
//! triangles and the same floor cut into 10⁵ get about the same sites.
//!
//! Each site's record (the gather made there, [`crate::gather`]) is computed on first use and
//! kept ([`OnceLock`]): every thread asking for it gets the same value. Lookups go through
//! cells of [`LOOKUP`] voxels per side, so the records within `LOOKUP · s` of a point are in the
//! 27 cells around it.

use std::collections::HashMap;
use std::sync::OnceLock;

use glam::DVec3;

use crate::prepared::PreparedScene;

/// Lookup cells are this many voxels per side: a record's radius is at most this many
/// spacings, so a point's records lie in the 3 × 3 × 3 cells around it.
pub const LOOKUP: f64 = 1.5;

/// The most lattice steps per triangle edge when making candidates.
const MAX_STEPS: u32 = 256;

/// A place where a gather bundle may be made: a point on one side of a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    /// The triangle.
    pub triangle: u32,
    /// The point, inside the triangle.
    pub x: DVec3,
    /// The geometric normal on the site's side.
    pub ng: DVec3,
    /// The shading normal on the site's side.
    pub ns: DVec3,
}

/// The gathers of one spacing: its sites, their records (made on first use) and the lookup
/// cells.
pub struct Sites<V> {
    /// The voxels' side.
    pub spacing: f64,
    origin: DVec3,
    sites: Vec<Site>,
    records: Vec<OnceLock<V>>,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

/// The cube-map quadrant of a unit vector: 6 faces × 4 quadrants.
fn bin(n: DVec3) -> u8 {
    let a = n.abs();
    let (axis, u, v) = if a.x >= a.y && a.x >= a.z {
        (0, n.y, n.z)
    } else if a.y >= a.z {
        (1, n.z, n.x)
    } else {
        (2, n.x, n.y)
    };
    let sign = [n.x, n.y, n.z][axis] < 0.0;
    (axis as u8) * 8 + u8::from(sign) * 4 + u8::from(u < 0.0) * 2 + u8::from(v < 0.0)
}

fn cell_of(x: DVec3, origin: DVec3, size: f64) -> [i64; 3] {
    let c = ((x - origin) / size).floor();
    [c.x as i64, c.y as i64, c.z as i64]
}

/// One candidate: its voxel and normal bin, the squared distance to the voxel's centre, and
/// the indices that break ties.
struct Candidate {
    key: ([i64; 3], u8),
    rank: (f64, u32, u32),
    site: Site,
}

impl<V> Sites<V> {
    /// The sites of spacing `spacing` on the triangles `accept` takes, on each side they are
    /// seen from (the front, and the back of two-sided materials). `origin`: the corner of
    /// the voxel grid (the scene's bounding box), so that sites do not move with the scene's
    /// placement relative to zero.
    pub fn new(
        scene: &PreparedScene,
        spacing: f64,
        origin: DVec3,
        accept: impl Fn(u32) -> bool,
    ) -> Self {
        // Sequential: sites are made inside a lock that other tiles may wait on, and a
        // parallel loop there could run one of those tiles on this thread.
        let mut best: HashMap<([i64; 3], u8), Candidate> = HashMap::new();
        let all = (0..scene.triangles.len() as u32).filter(|&t| accept(t));
        for c in all.flat_map(|t| candidates(scene, t, spacing, origin)) {
            match best.get(&c.key) {
                Some(b) if b.rank <= c.rank => {}
                _ => {
                    best.insert(c.key, c);
                }
            }
        }
        // Sites in the order of their keys: the same on every run.
        let mut chosen: Vec<Candidate> = best.into_values().collect();
        chosen.sort_by_key(|c| c.key);
        let sites: Vec<Site> = chosen.into_iter().map(|c| c.site).collect();
        let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (i, s) in sites.iter().enumerate() {
            cells
                .entry(cell_of(s.x, origin, spacing * LOOKUP))
                .or_default()
                .push(i as u32);
        }
        let records = (0..sites.len()).map(|_| OnceLock::new()).collect();
        Self {
            spacing,
            origin,
            sites,
            records,
            cells,
        }
    }

    /// The number of sites.
    #[must_use]
    pub fn len(&self) -> usize {
        self.sites.len()
    }

    /// The sites, in their fixed order.
    #[must_use]
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Whether there are no sites.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.sites.is_empty()
    }

    /// The sites within `LOOKUP · spacing` of `x` (and some farther), in a fixed order.
    pub fn near(&self, x: DVec3) -> impl Iterator<Item = (u32, &Site)> + '_ {
        let [i, j, k] = cell_of(x, self.origin, self.spacing * LOOKUP);
        (-1..=1)
            .flat_map(move |di| (-1..=1).flat_map(move |dj| (-1..=1).map(move |dk| (di, dj, dk))))
            .filter_map(move |(di, dj, dk)| self.cells.get(&[i + di, j + dj, k + dk]))
            .flatten()
            .map(move |&s| (s, &self.sites[s as usize]))
    }

    /// Site `i`'s record, made by `make` on first use.
    pub fn record(&self, i: u32, make: impl FnOnce(&Site) -> V) -> &V {
        self.records[i as usize].get_or_init(|| make(&self.sites[i as usize]))
    }
}

/// Triangle `t`'s candidates at `spacing`: the centroids of the `n²` cells of its lattice of
/// `n = ⌈longest edge / spacing⌉` steps, on each side it is seen from.
fn candidates(scene: &PreparedScene, t: u32, spacing: f64, origin: DVec3) -> Vec<Candidate> {
    let tri = &scene.triangles[t as usize];
    let two_sided = scene.materials[tri.material].two_sided;
    let longest = (0..3)
        .map(|k| (tri.v[(k + 1) % 3] - tri.v[k]).length())
        .fold(0.0, f64::max);
    let n = ((longest / spacing).ceil() as u32).clamp(1, MAX_STEPS);
    let nf = f64::from(n);
    let mut out = Vec::new();
    let mut k = 0u32;
    let mut push = |u: f64, v: f64, out: &mut Vec<Candidate>| {
        let b = [1.0 - u - v, u, v];
        let x = tri.v[0] * b[0] + tri.v[1] * b[1] + tri.v[2] * b[2];
        let ns = tri.shading_normal(b);
        let voxel = cell_of(x, origin, spacing);
        let centre = origin
            + (DVec3::new(voxel[0] as f64, voxel[1] as f64, voxel[2] as f64) + 0.5) * spacing;
        let d2 = (x - centre).length_squared();
        for side in 0..1 + u32::from(two_sided) {
            let (ng, ns) = if side == 0 {
                (tri.ng, ns)
            } else {
                (-tri.ng, -ns)
            };
            out.push(Candidate {
                key: (voxel, bin(ns)),
                rank: (d2, t, 2 * k + side),
                site: Site {
                    triangle: t,
                    x,
                    ng,
                    ns,
                },
            });
        }
        k += 1;
    };
    for i in 0..n {
        for j in 0..n - i {
            let (fi, fj) = (f64::from(i), f64::from(j));
            push((fi + 1.0 / 3.0) / nf, (fj + 1.0 / 3.0) / nf, &mut out);
            if i + j + 1 < n {
                push((fi + 2.0 / 3.0) / nf, (fj + 2.0 / 3.0) / nf, &mut out);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_are_24_and_opposite_normals_differ() {
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..2000 {
            let a = f64::from(i) * 0.618_034 * std::f64::consts::TAU;
            let z = 1.0 - 2.0 * (f64::from(i) + 0.5) / 2000.0;
            let r = (1.0 - z * z).sqrt();
            let n = DVec3::new(r * a.cos(), r * a.sin(), z);
            seen.insert(bin(n));
            assert_ne!(bin(n), bin(-n));
        }
        assert_eq!(seen.len(), 24);
    }
}

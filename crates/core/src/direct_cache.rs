//! The direct light that gathers see, cached on lattices (thesis §4.2: a gather bundle's
//! result is a finite sum, and "the accuracy should decrease as the bundle is the result of
//! multiple bounces").
//!
//! A gather shades a point per cell (or sub-cell) and surface of each face; each would need its
//! own light bundles (tens of microseconds on a 5,000-triangle model), though the gathers of
//! one surface see the same surfaces again and again. So what a diffuse surface seen by a
//! gather reflects of the lights is read from here instead: the irradiance on every triangle
//! is computed exactly (the light bundles of
//! [`crate::shading::Shading::shade_point_shared`], exact soft shadows) at the nodes of a
//! lattice on the triangle, once per render, and interpolated linearly between them. The
//! lattice has `n` steps per edge for a spacing of the scene's diagonal over
//! [`DIRECT_NODES_PER_GATHER_NODE`] × the gather nodes (`n = 1` for the triangles of a dense
//! mesh: their corners). A large triangle's lattice is computed whole, with one area bundle per
//! light for the triangle, and keeps them: where its lattice triangle's nodes differ by more
//! than [`SMOOTH_SPREAD`] (a shadow's edge or a contact crosses it), the point reads a
//! sub-lattice of [`SUB_STEPS`] steps on that lattice triangle, computed exactly with them
//! once, and is computed exactly itself only where its sub-lattice triangle is not smooth
//! either. A dense mesh's triangles are computed by blocks (those whose
//! centroids share a voxel of [`BLOCK_SPACINGS`] node spacings), with one area bundle per light
//! for the block, its occluders prepared once for all its nodes, as the camera shares them over
//! a block of pixels (on nefertiti's 100k triangles: 49.7 s → 35.1 s for a two-bounce render at
//! 128², per triangle against per block, the same image); they are always interpolated, so
//! shadow edges on them are blurred over a node spacing in what gathers see (the sum over a
//! gather's cells blurs them more than that anyway). On the Cornell box at two bounces (16 ×
//! 16 gather cells) the cache made the render 2× faster at the same error against Mitsuba.
//!
//! Nodes depend on the scene alone, so the image is the same on any number of threads.

use std::sync::{Arc, OnceLock, RwLock};

use glam::DVec3;
use scene::{Bsdf, Rgb};

use crate::area_bundle::{area_bundle, area_bundle_of_surface};
use crate::light_bundle::SharedEdges;
use crate::prepared::PreparedScene;
use crate::shading::Shading;

/// Direct-light nodes per gather node along the scene's diagonal.
pub const DIRECT_NODES_PER_GATHER_NODE: u32 = 4;

/// The most steps along a triangle's edge.
const MAX_STEPS: u32 = 256;

/// Triangles of one step (a dense mesh's) are cached together in blocks: those whose
/// centroids share a voxel of this many node spacings, with one area bundle per light for
/// the block (as the camera shares one over a block of pixels).
pub const BLOCK_SPACINGS: f64 = 4.0;

/// A large triangle's lattice triangle is interpolated where its three nodes' values (their
/// largest channel) spread by at most this fraction of the largest; elsewhere — a shadow's
/// edge, a contact with another object, the steep light beside a lamp — the point is computed
/// exactly, with the light bundles the nodes were computed with. (Interpolating everywhere
/// blurred the floor's contact shadow at a box's foot into the box's gathers: Cornell at two
/// bounces, 16 × 16 gather cells, 5.5e-3 RMSE against 4.2e-3, at 0.87× the time.)
pub const SMOOTH_SPREAD: f64 = 0.3;

/// Steps per edge of the sub-lattice on a lattice triangle that is not smooth: its nodes are
/// computed exactly once, and a point is computed exactly only where its sub-lattice
/// triangle is not smooth either. (Computing every such point exactly made the direct light
/// that nefertiti's two-bounce gathers see of the wall and floor, in the bust's shadow, three
/// fifths of the render.)
pub const SUB_STEPS: u32 = 4;

/// The lattices of one render's direct light, per triangle and side.
pub struct DirectCache<'a> {
    scene: &'a PreparedScene,
    shading: Shading<'a>,
    spacing: f64,
    /// The lattices, made when first read (a render whose gathers never see a dense mesh
    /// allocates nothing).
    store: OnceLock<Store>,
    /// Nodes computed (each once).
    pub nodes: std::sync::atomic::AtomicU64,
}

/// The lattices of a [`DirectCache`].
struct Store {
    /// Per triangle and side (0: the side its normal points to): the radiance a white
    /// diffuse surface reflects at each node (the irradiance over π). For a triangle of one
    /// step, its block's lattices hold it.
    lattices: Vec<[OnceLock<Lattice>; 2]>,
    /// Per triangle: its block (of one-step triangles) and its place there, if it has one.
    block_of: Vec<Option<(u32, u32)>>,
    /// Per block: its triangles, and per side their lattices.
    blocks: Vec<Block>,
}

/// A block's triangles, and per side their lattices.
type Block = (Vec<u32>, [OnceLock<Vec<Lattice>>; 2]);

struct Lattice {
    n: u32,
    values: Vec<Rgb>,
    /// A large triangle's light bundles and prepared occluders (those its nodes were computed
    /// with), kept to compute sub-lattices and points exactly where its lattice triangle is
    /// not smooth; `None`
    /// for a block's triangles (a dense mesh's corners), always interpolated.
    exact: Option<Exact>,
}

/// What computes a point of one triangle's lattice exactly.
struct Exact {
    bundles: Vec<crate::area_bundle::AreaBundle>,
    shared: Vec<SharedEdges>,
    /// Per lattice triangle that is not smooth (keyed by its first corner, and whether it
    /// points up), its sub-lattice of [`SUB_STEPS`] steps, computed exactly on first use.
    finer: SubLattices,
}

/// The sub-lattices of one triangle's lattice triangles.
type SubLattices = RwLock<crate::gather::KeyMap<((u32, u32), bool), Arc<OnceLock<Vec<Rgb>>>>>;

impl Lattice {
    fn at(&self, i: u32, j: u32) -> Rgb {
        self.values[index(self.n, i, j)]
    }
}

/// Whether three nodes' values (their largest channel) spread by at most [`SMOOTH_SPREAD`]
/// of the largest: then the lattice triangle between them is interpolated.
fn smooth(values: [Rgb; 3]) -> bool {
    let v = values.map(|c| c.max_element());
    let lo = v.into_iter().fold(f64::INFINITY, f64::min);
    let hi = v.into_iter().fold(0.0, f64::max);
    hi - lo <= SMOOTH_SPREAD * hi
}

/// The index of node `(i, j)` (`i + j ≤ n`) of a lattice of `n` steps, row by row in `i`.
fn index(n: u32, i: u32, j: u32) -> usize {
    let (n, i, j) = (n as usize, i as usize, j as usize);
    i * (n + 1) - i * i.saturating_sub(1) / 2 + j
}

impl<'a> DirectCache<'a> {
    /// The cache of `scene`'s direct light with `shading`'s accuracy, nodes spaced by
    /// `spacing` (world units).
    #[must_use]
    pub fn new(scene: &'a PreparedScene, shading: Shading<'a>, spacing: f64) -> Self {
        Self {
            scene,
            shading,
            spacing,
            store: OnceLock::new(),
            nodes: Default::default(),
        }
    }

    /// The empty lattices, and the blocks of the one-step triangles.
    fn store(&self) -> &Store {
        self.store.get_or_init(|| {
            let (scene, spacing) = (self.scene, self.spacing);
            let side = spacing * BLOCK_SPACINGS;
            let mut index: std::collections::BTreeMap<[i64; 3], u32> = Default::default();
            let mut blocks: Vec<Block> = Vec::new();
            let block_of = scene
                .triangles
                .iter()
                .enumerate()
                .map(|(t, tri)| {
                    if crate::gather::edge_steps(tri, spacing, MAX_STEPS) > 1 {
                        return None;
                    }
                    let c = (tri.v[0] + tri.v[1] + tri.v[2]) / 3.0 / side;
                    let key = [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64];
                    let b = *index.entry(key).or_insert_with(|| {
                        blocks.push(Default::default());
                        blocks.len() as u32 - 1
                    });
                    let members = &mut blocks[b as usize].0;
                    members.push(t as u32);
                    Some((b, members.len() as u32 - 1))
                })
                .collect();
            Store {
                lattices: (0..scene.triangles.len())
                    .map(|_| Default::default())
                    .collect(),
                block_of,
                blocks,
            }
        })
    }

    /// The radiance a white diffuse surface at `x` on `triangle` reflects, on the side of
    /// geometric normal `ng` (times the albedo, a diffuse surface's direct light): linear
    /// interpolation of the lattice's nodes.
    #[must_use]
    pub fn white_radiance(&self, triangle: u32, ng: DVec3, x: DVec3) -> Rgb {
        let tri = &self.scene.triangles[triangle as usize];
        let side = usize::from(ng.dot(tri.ng) < 0.0);
        let store = self.store();
        let lattice = match store.block_of[triangle as usize] {
            Some((b, k)) => {
                let (members, sides) = &store.blocks[b as usize];
                &sides[side].get_or_init(|| self.build(members, side))[k as usize]
            }
            None => store.lattices[triangle as usize][side]
                .get_or_init(|| self.build(&[triangle], side).remove(0)),
        };
        let b = tri.barycentric(x);
        let corners = crate::gather::lattice_triangle(lattice.n, b);
        if let Some(exact) = &lattice.exact {
            if !smooth(corners.map(|((i, j), _)| lattice.at(i, j))) {
                // The lattice triangle's sub-lattice, then exactly where that is not smooth.
                let up = corners[1].0 .0 == corners[0].0 .0 + 1;
                let cell = crate::gather::shared_cell(&exact.finer, (corners[0].0, up));
                let sub = cell
                    .get_or_init(|| self.sub_lattice((triangle, side), lattice.n, &corners, exact));
                let local = corners.map(|(_, w)| w);
                let inner = crate::gather::lattice_triangle(SUB_STEPS, local);
                let at = |i: u32, j: u32| sub[index(SUB_STEPS, i, j)];
                if !smooth(inner.map(|((i, j), _)| at(i, j))) {
                    return self.white_at((triangle, side), x, b, &exact.bundles, &exact.shared);
                }
                return crate::gather::interpolate(&inner, |i, j| (at(i, j), true)).2;
            }
        }
        crate::gather::interpolate(&corners, |i, j| (lattice.at(i, j), true)).2
    }

    /// The exact values at the nodes of a sub-lattice of [`SUB_STEPS`] steps on the lattice
    /// triangle `corners` of a lattice of `n` steps on `triangle`'s `side`.
    fn sub_lattice(
        &self,
        (triangle, side): (u32, usize),
        n: u32,
        corners: &[((u32, u32), f64); 3],
        exact: &Exact,
    ) -> Vec<Rgb> {
        let tri = &self.scene.triangles[triangle as usize];
        let [a, b, c] = tri.v;
        // The corners' (u, v) on the triangle, moved inside as the nodes are.
        let uv = corners.map(|((i, j), _)| crate::gather::inset_node(n, i, j));
        let m = SUB_STEPS;
        let mut values = Vec::with_capacity(index(m, m, 0) + 1);
        for i in 0..=m {
            for j in 0..=(m - i) {
                let (l1, l2) = (f64::from(i) / f64::from(m), f64::from(j) / f64::from(m));
                let l0 = 1.0 - l1 - l2;
                let u = uv[0].0 * l0 + uv[1].0 * l1 + uv[2].0 * l2;
                let v = uv[0].1 * l0 + uv[1].1 * l1 + uv[2].1 * l2;
                let x = a + (b - a) * u + (c - a) * v;
                let at = [1.0 - u - v, u, v];
                values.push(self.white_at((triangle, side), x, at, &exact.bundles, &exact.shared));
            }
        }
        self.nodes
            .fetch_add(values.len() as u64, std::sync::atomic::Ordering::Relaxed);
        values
    }

    /// The radiance a white diffuse surface reflects at `x` (barycentric `b`) on
    /// `triangle`'s `side` (0: the side its normal points to), computed exactly with the
    /// light bundles `bundles` (one per light) and their prepared occluders `shared`.
    fn white_at(
        &self,
        (triangle, side): (u32, usize),
        x: DVec3,
        b: [f64; 3],
        bundles: &[crate::area_bundle::AreaBundle],
        shared: &[SharedEdges],
    ) -> Rgb {
        let tri = &self.scene.triangles[triangle as usize];
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let ns = tri.shading_normal(b) * sign;
        let white = Bsdf::Diffuse {
            reflectance: Rgb::ONE,
        };
        self.shading
            .shade_point_shared(
                x,
                Some(triangle),
                tri.ng * sign,
                ns,
                ns,
                &white,
                bundles,
                Some(shared),
                None,
                None,
            )
            .radiance
    }

    /// Every node of the lattices on `triangles`' `side` (0: the side each one's normal
    /// points to), with one area bundle per light for all of them.
    fn build(&self, triangles: &[u32], side: usize) -> Vec<Lattice> {
        let scene = self.scene;
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let region: Vec<DVec3> = triangles
            .iter()
            .flat_map(|&t| scene.triangles[t as usize].v)
            .collect();
        let bundles: Vec<_> = (0..scene.lights.len() as u32)
            .map(|l| {
                if let [t] = triangles {
                    let tri = &scene.triangles[*t as usize];
                    let viewer = region.iter().sum::<DVec3>() / 3.0 + tri.ng * sign;
                    area_bundle(scene, *t, &region, viewer, l)
                } else {
                    let sources: Vec<(u32, DVec3)> = triangles
                        .iter()
                        .map(|&t| (t, scene.triangles[t as usize].ng * sign))
                        .collect();
                    area_bundle_of_surface(scene, &sources, &region, l)
                }
            })
            .collect();
        // Their occluders prepared for every point of the region.
        let shared = SharedEdges::for_region(scene, &bundles, &region);
        let lattices: Vec<Lattice> = triangles
            .iter()
            .map(|&t| {
                let tri = &scene.triangles[t as usize];
                let [a, b, c] = tri.v;
                let n = crate::gather::edge_steps(tri, self.spacing, MAX_STEPS);
                let mut values = Vec::with_capacity(index(n, n, 0) + 1);
                for i in 0..=n {
                    for j in 0..=(n - i) {
                        // Moved inside as the gathers' nodes are: a point on the line where a
                        // wall meets the floor is half in the floor's shadow of every light on
                        // the wall's side.
                        let (u, v) = crate::gather::inset_node(n, i, j);
                        let x = a + (b - a) * u + (c - a) * v;
                        let at = [1.0 - u - v, u, v];
                        values.push(self.white_at((t, side), x, at, &bundles, &shared));
                    }
                }
                Lattice {
                    n,
                    values,
                    exact: None,
                }
            })
            .collect();
        let mut lattices = lattices;
        if let ([_], [lattice]) = (triangles, &mut lattices[..]) {
            lattice.exact = Some(Exact {
                bundles,
                shared,
                finer: Default::default(),
            });
        }
        let count: usize = lattices.iter().map(|l| l.values.len()).sum();
        self.nodes
            .fetch_add(count as u64, std::sync::atomic::Ordering::Relaxed);
        lattices
    }
}

#[cfg(test)]
mod tests {
    use super::index;

    #[test]
    fn node_indices_are_dense_and_distinct() {
        for n in 1..6 {
            let mut k = 0;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    assert_eq!(index(n, i, j), k);
                    k += 1;
                }
            }
        }
    }
}

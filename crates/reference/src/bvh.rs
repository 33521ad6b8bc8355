//! A bounding volume hierarchy built with the surface area heuristic (binned, 16 bins), and
//! the two paired queries: `intersect` (nearest hit) and `occluded` (any hit before a distance).

use glam::DVec3;

use crate::triangle::{intersect, ShearedRay, TriHit};

#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: DVec3::splat(f64::INFINITY),
        hi: DVec3::splat(f64::NEG_INFINITY),
    };
    fn grow(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    fn merge(&mut self, o: &Aabb) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }
    fn area(&self) -> f64 {
        let d = (self.hi - self.lo).max(DVec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
    /// Slab test; returns the entry distance.
    fn hit(&self, r: &ShearedRay, t_max: f64) -> Option<f64> {
        let t0 = (self.lo - r.origin) * r.inv_dir;
        let t1 = (self.hi - r.origin) * r.inv_dir;
        let tmin = t0.min(t1);
        let tmax = t0.max(t1);
        // NaN (0 · ∞) compares false and is skipped by max/min, which is what we want.
        let enter = tmin.x.max(tmin.y).max(tmin.z).max(0.0);
        // Widen by a few ulps so rounding never culls a triangle on the box boundary.
        let exit = tmax.x.min(tmax.y).min(tmax.z).min(t_max) * (1.0 + 4.0 * f64::EPSILON);
        (enter <= exit).then_some(enter)
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: first triangle; inner: index of the second child (the first follows the node).
    offset: u32,
    /// Leaf: triangle count; inner: 0.
    count: u32,
}

/// The hierarchy over a fixed set of triangles.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle vertices, reordered for the leaves.
    verts: Vec<[DVec3; 3]>,
    /// Original index of each reordered triangle.
    ids: Vec<u32>,
}

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The triangle's index in the input order.
    pub tri: u32,
    /// Distance and barycentrics.
    pub hit: TriHit,
}

const BINS: usize = 16;
const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds the hierarchy over `tris`.
    #[must_use]
    pub fn build(tris: &[[DVec3; 3]]) -> Self {
        let mut items: Vec<(u32, Aabb, DVec3)> = tris
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut b = Aabb::EMPTY;
                for &p in t {
                    b.grow(p);
                }
                (i as u32, b, (b.lo + b.hi) * 0.5)
            })
            .collect();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * tris.len().max(1)),
            verts: Vec::new(),
            ids: Vec::new(),
        };
        if !items.is_empty() {
            let n = items.len();
            bvh.split(&mut items, 0, n);
        }
        bvh.verts = bvh.ids.iter().map(|&i| tris[i as usize]).collect();
        bvh
    }

    fn split(&mut self, items: &mut [(u32, Aabb, DVec3)], start: usize, end: usize) -> usize {
        let slice = &mut items[start..end];
        let mut bounds = Aabb::EMPTY;
        let mut cb = Aabb::EMPTY;
        for it in slice.iter() {
            bounds.merge(&it.1);
            cb.grow(it.2);
        }
        let index = self.nodes.len();
        self.nodes.push(Node {
            bounds,
            offset: 0,
            count: 0,
        });
        let n = slice.len();
        let make_leaf = |this: &mut Self, slice: &[(u32, Aabb, DVec3)]| {
            this.nodes[index].offset = this.ids.len() as u32;
            this.nodes[index].count = slice.len() as u32;
            this.ids.extend(slice.iter().map(|it| it.0));
        };
        if n <= LEAF_SIZE {
            make_leaf(self, slice);
            return index;
        }
        // Best binned SAH split over the three axes.
        let mut best = (f64::INFINITY, 0usize, 0usize);
        let extent = cb.hi - cb.lo;
        for axis in 0..3 {
            if extent[axis] <= 0.0 {
                continue;
            }
            let mut bins = [(Aabb::EMPTY, 0usize); BINS];
            let scale = BINS as f64 / extent[axis];
            let bin_of = |c: DVec3| (((c[axis] - cb.lo[axis]) * scale) as usize).min(BINS - 1);
            for it in slice.iter() {
                let b = &mut bins[bin_of(it.2)];
                b.0.merge(&it.1);
                b.1 += 1;
            }
            let mut right = [(0.0, 0usize); BINS];
            let mut acc = (Aabb::EMPTY, 0usize);
            for k in (1..BINS).rev() {
                acc.0.merge(&bins[k].0);
                acc.1 += bins[k].1;
                right[k] = (acc.0.area(), acc.1);
            }
            let mut left = (Aabb::EMPTY, 0usize);
            for k in 0..BINS - 1 {
                left.0.merge(&bins[k].0);
                left.1 += bins[k].1;
                let (ra, rc) = right[k + 1];
                if left.1 == 0 || rc == 0 {
                    continue;
                }
                let cost = left.0.area() * left.1 as f64 + ra * rc as f64;
                if cost < best.0 {
                    best = (cost, axis, k);
                }
            }
        }
        let leaf_cost = bounds.area() * n as f64;
        let no_split = !best.0.is_finite();
        if (no_split && n <= 64) || (best.0 >= leaf_cost && n <= 16) {
            make_leaf(self, slice);
            return index;
        }
        let mid = if best.0.is_finite() {
            let (axis, k) = (best.1, best.2);
            let scale = BINS as f64 / extent[axis];
            let mut i = 0;
            for j in 0..n {
                let b = (((slice[j].2[axis] - cb.lo[axis]) * scale) as usize).min(BINS - 1);
                if b <= k {
                    slice.swap(i, j);
                    i += 1;
                }
            }
            i
        } else {
            // All centroids coincide: split in the middle.
            n / 2
        };
        let mid = mid.clamp(1, n - 1);
        self.split(items, start, start + mid);
        let second = self.split(items, start + mid, end);
        self.nodes[index].offset = second as u32;
        index
    }

    /// The nearest triangle hit by the ray in `(t_min, t_max)`, skipping triangle `skip`.
    #[must_use]
    pub fn intersect(
        &self,
        r: &ShearedRay,
        t_min: f64,
        t_max: f64,
        skip: Option<u32>,
    ) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        self.traverse(r, &mut t_far, |i, t_far| {
            if Some(self.ids[i]) == skip {
                return false;
            }
            let [a, b, c] = self.verts[i];
            if let Some(h) = intersect(r, a, b, c, t_min, *t_far) {
                *t_far = h.t;
                best = Some(Hit {
                    tri: self.ids[i],
                    hit: h,
                });
            }
            false
        });
        best
    }

    /// Whether any triangle other than `skip` lies on the ray in `(t_min, t_max)`.
    #[must_use]
    pub fn occluded(&self, r: &ShearedRay, t_min: f64, t_max: f64, skip: Option<u32>) -> bool {
        let mut t_far = t_max;
        let mut found = false;
        self.traverse(r, &mut t_far, |i, t_far| {
            if Some(self.ids[i]) == skip {
                return false;
            }
            let [a, b, c] = self.verts[i];
            found = intersect(r, a, b, c, t_min, *t_far).is_some();
            found
        });
        found
    }

    /// Visits leaves front to back; `visit(triangle slot, t_far)` returns `true` to stop.
    fn traverse(
        &self,
        r: &ShearedRay,
        t_far: &mut f64,
        mut visit: impl FnMut(usize, &mut f64) -> bool,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(top) = stack.pop() {
            let node = &self.nodes[top as usize];
            if node.bounds.hit(r, *t_far).is_none() {
                continue;
            }
            if node.count > 0 {
                for i in node.offset..node.offset + node.count {
                    if visit(i as usize, t_far) {
                        return;
                    }
                }
                continue;
            }
            let first = top + 1;
            let second = node.offset;
            let d1 = self.nodes[first as usize].bounds.hit(r, *t_far);
            let d2 = self.nodes[second as usize].bounds.hit(r, *t_far);
            let (near, far) = match (d1, d2) {
                (Some(a), Some(b)) if b < a => (Some(second), Some(first)),
                (Some(_), Some(_)) => (Some(first), Some(second)),
                (Some(_), None) => (Some(first), None),
                (None, Some(_)) => (Some(second), None),
                (None, None) => (None, None),
            };
            stack.extend([far, near].into_iter().flatten());
        }
    }
}

//! Mesh connectivity, built once at load (docs/design.md, "Cost follows silhouettes, not
//! triangles"; thesis §1.2, the scene as triangles that share corners).
//!
//! Corners are **welded exactly**: two corners are one vertex when their coordinates are the
//! same numbers (`-0.0` and `0.0` alike), whichever mesh or file they came from, so a
//! triangle soup (an OBJ file without shared vertices) has the same connectivity as the
//! indexed mesh it was written from. Nothing is welded by tolerance: a vertex that differs in
//! the last bit is another vertex, and the edges it bounds are open edges (what they hide is
//! still hidden; only the sharing is lost).
//!
//! From the welded corners:
//!
//! * **edges**: each triangle's three edges as pairs of vertex ids, so that two triangles are
//!   neighbours exactly when they share an edge (T-junctions and cracks are not shared);
//! * **surfaces**: the connected components of triangles of one material joined across shared
//!   edges where the surface is smooth (both triangles have vertex normals) or flat (the two
//!   are exactly coplanar, by `orient3d`). A pixel's pieces on one surface may share one
//!   shading computation ([`crate::integrator`]): the light over a smooth or flat surface is
//!   continuous across its triangles' edges, as over one triangle;
//! * **closed**: per triangle, whether its mesh is closed and consistently oriented (every
//!   welded edge run exactly once in each direction by the mesh's triangles).

use rustc_hash::FxHashMap as HashMap;

use glam::DVec3;
use pga::predicates::orient3d;
use pga::Sign;

use crate::prepared::Triangle;

/// The welded connectivity of a scene's triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Connectivity {
    /// Per triangle, its corners' vertex ids (equal ids: equal coordinates).
    pub corners: Vec<[u32; 3]>,
    /// Per triangle, the id of its smooth-or-flat surface (see the module doc).
    pub surface: Vec<u32>,
    /// Per triangle, whether its mesh is closed and consistently oriented.
    pub closed: Vec<bool>,
    /// Distinct vertices after welding.
    pub vertices: usize,
    /// Undirected edges after welding.
    pub edges: usize,
    /// Edges with one triangle (open boundary, or a crack or T-junction).
    pub open_edges: usize,
    /// Edges with three or more triangles.
    pub non_manifold_edges: usize,
}

/// The exact key of a coordinate triple: its bits, with `-0.0` read as `0.0`.
pub(crate) fn key(p: DVec3) -> [u64; 3] {
    [p.x, p.y, p.z].map(|c| if c == 0.0 { 0 } else { c.to_bits() })
}

impl Connectivity {
    /// Welds `triangles` (of meshes of `mesh_sizes` triangles each, in order) and builds
    /// their edges, surfaces and closed flags.
    #[must_use]
    pub fn new(triangles: &[Triangle], mesh_sizes: &[usize]) -> Self {
        let mut ids: HashMap<[u64; 3], u32> =
            HashMap::with_capacity_and_hasher(triangles.len(), Default::default());
        let corners: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| {
                t.v.map(|p| {
                    let n = ids.len() as u32;
                    *ids.entry(key(p)).or_insert(n)
                })
            })
            .collect();
        // Each undirected edge with the triangles that run it (forward = from the smaller id).
        let mut runs: HashMap<(u32, u32), Vec<(u32, bool)>> =
            HashMap::with_capacity_and_hasher(triangles.len() * 3 / 2, Default::default());
        for (t, c) in corners.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                if a == b {
                    continue;
                }
                runs.entry((a.min(b), a.max(b)))
                    .or_default()
                    .push((t as u32, a < b));
            }
        }
        // Surfaces: union–find over shared edges that join a smooth or flat surface.
        let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
        fn find(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                parent[i as usize] = parent[parent[i as usize] as usize];
                i = parent[i as usize];
            }
            i
        }
        let joins = |s: &Triangle, t: &Triangle| {
            s.material == t.material
                && ((s.n.is_some() && t.n.is_some())
                    || t.v
                        .iter()
                        .all(|&p| orient3d(s.v[0], s.v[1], s.v[2], p) == Sign::Zero))
        };
        let (mut open_edges, mut non_manifold_edges) = (0, 0);
        // Sorted, so that the union–find (and the surface ids) do not depend on hashing.
        let mut edges: Vec<&(u32, u32)> = runs.keys().collect();
        edges.sort_unstable();
        for e in edges {
            let faces = &runs[e];
            match faces.len() {
                1 => open_edges += 1,
                2 => {}
                _ => non_manifold_edges += 1,
            }
            for i in 1..faces.len() {
                let (s, t) = (faces[0].0, faces[i].0);
                if joins(&triangles[s as usize], &triangles[t as usize]) {
                    let (a, b) = (find(&mut parent, s), find(&mut parent, t));
                    if a != b {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
        }
        let surface: Vec<u32> = (0..triangles.len() as u32)
            .map(|t| find(&mut parent, t))
            .collect();
        // Closed meshes: every edge of the mesh run once each way by the mesh's own triangles.
        let mut mesh_of = Vec::with_capacity(triangles.len());
        for (m, &n) in mesh_sizes.iter().enumerate() {
            mesh_of.extend(std::iter::repeat_n(m as u32, n));
        }
        let mut mesh_closed = vec![true; mesh_sizes.len()];
        for (t, c) in corners.iter().enumerate() {
            if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
                mesh_closed[mesh_of[t] as usize] = false;
            }
        }
        for faces in runs.values() {
            let m = mesh_of[faces[0].0 as usize];
            let own: Vec<&(u32, bool)> = faces
                .iter()
                .filter(|(t, _)| mesh_of[*t as usize] == m)
                .collect();
            let fwd = own.iter().filter(|(_, f)| *f).count();
            if own.len() != 2 || fwd != 1 {
                mesh_closed[m as usize] = false;
            }
            // Another mesh's triangle on this edge: the edge is this mesh's too.
            for (t, _) in faces {
                let other = mesh_of[*t as usize];
                if other != m {
                    let own: Vec<&(u32, bool)> = faces
                        .iter()
                        .filter(|(s, _)| mesh_of[*s as usize] == other)
                        .collect();
                    if own.len() != 2 || own.iter().filter(|(_, f)| *f).count() != 1 {
                        mesh_closed[other as usize] = false;
                    }
                }
            }
        }
        for (m, &n) in mesh_sizes.iter().enumerate() {
            if n == 0 {
                mesh_closed[m] = false;
            }
        }
        let closed = mesh_of.iter().map(|&m| mesh_closed[m as usize]).collect();
        Self {
            corners,
            surface,
            closed,
            vertices: ids.len(),
            edges: runs.len(),
            open_edges,
            non_manifold_edges,
        }
    }

    /// Whether triangles `s` and `t` share an edge (two welded vertices).
    #[must_use]
    pub fn adjacent(&self, s: u32, t: u32) -> bool {
        let (a, b) = (&self.corners[s as usize], &self.corners[t as usize]);
        a.iter().filter(|v| b.contains(v)).count() >= 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(v: [DVec3; 3], material: usize, smooth: bool) -> Triangle {
        let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        Triangle {
            v,
            n: smooth.then_some([ng; 3]),
            ng,
            material,
            uv: None,
        }
    }

    /// A soup of the unit tetrahedron's four faces (no shared indices) welds into one closed
    /// mesh of 4 vertices and 6 edges; its faces are not coplanar and not smooth, so each is
    /// its own surface.
    #[test]
    fn soup_welds_into_a_closed_tetrahedron() {
        let (o, x, y, z) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        let faces = [[o, y, x], [o, x, z], [o, z, y], [x, y, z]];
        let tris: Vec<Triangle> = faces.iter().map(|&f| tri(f, 0, false)).collect();
        let c = Connectivity::new(&tris, &[4]);
        assert_eq!((c.vertices, c.edges, c.open_edges), (4, 6, 0));
        assert!(c.closed.iter().all(|&b| b));
        let mut s = c.surface.clone();
        s.dedup();
        assert_eq!(s.len(), 4);
        assert!(c.adjacent(0, 3));
        // Smooth, they are one surface; flipping one face breaks the orientation.
        let smooth: Vec<Triangle> = faces.iter().map(|&f| tri(f, 0, true)).collect();
        assert!(Connectivity::new(&smooth, &[4])
            .surface
            .iter()
            .all(|&s| s == 0));
        let mut flipped = tris.clone();
        flipped[3] = tri([x, z, y], 0, false);
        assert!(!Connectivity::new(&flipped, &[4]).closed[0]);
    }

    /// Coplanar triangles of one material are one surface; another material, a crease, or a
    /// corner off by one bit (no shared edge) separates them. `-0.0` welds with `0.0`.
    #[test]
    fn flat_faces_join_exactly() {
        let (o, x, y, xy) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0));
        let negz = DVec3::new(-0.0, 0.0, -0.0);
        let quad = vec![tri([negz, x, xy], 0, false), tri([o, xy, y], 0, false)];
        let c = Connectivity::new(&quad, &[2]);
        assert_eq!(c.surface, vec![0, 0]);
        assert_eq!(c.open_edges, 4);
        let mut other = quad.clone();
        other[1].material = 1;
        assert_eq!(Connectivity::new(&other, &[2]).surface, vec![0, 1]);
        let bent = vec![
            tri([o, x, xy], 0, false),
            tri([o, xy, DVec3::new(0.0, 1.0, 1e-3)], 0, false),
        ];
        assert_eq!(Connectivity::new(&bent, &[2]).surface, vec![0, 1]);
        let nudged = DVec3::new(f64::from_bits(1.0f64.to_bits() + 1), 1.0, 0.0);
        let cracked = vec![tri([o, x, xy], 0, false), tri([o, nudged, y], 0, false)];
        let c = Connectivity::new(&cracked, &[2]);
        assert_eq!(c.surface, vec![0, 1]);
        assert!(!c.adjacent(0, 1));
    }
}

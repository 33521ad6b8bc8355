//! Indexed triangle meshes (thesis §1.2: "only the three points at the corners ... need to be
//! stored"; per-vertex normals optional, for smooth shading).

use glam::DVec3;

/// An indexed triangle mesh with one material.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Mesh {
    /// A name for messages (the file or element it came from).
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Optional per-vertex shading normals, one per position.
    pub normals: Option<Vec<DVec3>>,
    /// Optional per-vertex texture coordinates, one per position, in Mitsuba's convention
    /// ([`crate::texture`]: `v = 0` at the top row of an image).
    #[serde(default)]
    pub uvs: Option<Vec<glam::DVec2>>,
    /// Triangles as indices into `positions`; counter-clockwise is the front.
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`crate::SceneDesc::materials`].
    pub material: usize,
    /// Radiance emitted from the front of every triangle (an area light made of this mesh,
    /// one-sided as Mitsuba's `area` emitter), or `None`.
    #[serde(default)]
    pub emission: Option<crate::Rgb>,
}

impl Mesh {
    /// The three corners of triangle `t`.
    #[must_use]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Applies an affine transform to positions (and its inverse transpose to normals).
    pub fn transform(&mut self, m: &glam::DMat4) {
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        if let Some(normals) = &mut self.normals {
            let nm = glam::DMat3::from_mat4(*m).inverse().transpose();
            for n in normals {
                *n = (nm * *n).normalize_or_zero();
            }
        }
    }

    /// Reverses the winding of every triangle (and the normals), turning front into back.
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
        if let Some(normals) = &mut self.normals {
            for n in normals {
                *n = -*n;
            }
        }
    }

    /// Sets smooth vertex normals computed from the faces, as Mitsuba 3 does for a mesh
    /// loaded without normals unless `face_normals` is set (`Mesh::recompute_vertex_normals`):
    /// each face's unit normal weighted by its angle at the vertex (Thürmer and Wüthrich,
    /// *Computing Vertex Normals from Polygonal Facets*, JGT 1998). Vertices are the mesh's
    /// own (shared by index); a vertex whose weights cancel gets the normal of its first face.
    pub fn compute_vertex_normals(&mut self) {
        let mut sums = vec![DVec3::ZERO; self.positions.len()];
        let mut first = vec![DVec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let p = t.map(|i| self.positions[i as usize]);
            let Some(n) = (p[1] - p[0]).cross(p[2] - p[0]).try_normalize() else {
                continue;
            };
            for k in 0..3 {
                let (a, b) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                let (Some(a), Some(b)) = (a.try_normalize(), b.try_normalize()) else {
                    continue;
                };
                let angle = a.cross(b).length().atan2(a.dot(b));
                let i = t[k] as usize;
                sums[i] += n * angle;
                if first[i] == DVec3::ZERO {
                    first[i] = n;
                }
            }
        }
        self.normals = Some(
            sums.iter()
                .zip(&first)
                .map(|(s, f)| s.try_normalize().unwrap_or(*f))
                .collect(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two faces meet at vertex 0 at right angles, one ten times the other's area: angle
    /// weights give the bisector (area weights would not). A flat square's vertex normals
    /// are its face normal.
    #[test]
    fn vertex_normals_are_angle_weighted() {
        let mut m = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z * 10.0],
            triangles: vec![[0, 1, 2], [0, 3, 1]],
            ..Mesh::default()
        };
        m.compute_vertex_normals();
        let n0 = m.normals.unwrap()[0];
        assert!(
            (n0 - DVec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-15,
            "{n0}"
        );
        let mut sq = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            ..Mesh::default()
        };
        sq.compute_vertex_normals();
        for n in sq.normals.unwrap() {
            assert!((n - DVec3::Z).length() < 1e-15);
        }
    }
}

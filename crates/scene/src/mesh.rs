//! Indexed triangle meshes (thesis §1.2: "only the three points at the corners ... need to be
//! stored"; per-vertex normals optional, for smooth shading).

use glam::DVec3;

/// An indexed triangle mesh with one material.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Mesh {
    /// A name for messages (the file or element it came from).
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Optional per-vertex shading normals, one per position.
    pub normals: Option<Vec<DVec3>>,
    /// Triangles as indices into `positions`; counter-clockwise is the front.
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`crate::SceneDesc::materials`].
    pub material: usize,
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
}

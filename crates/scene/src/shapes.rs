//! Mitsuba's built-in shapes as triangle meshes: `rectangle` (the square `[-1,1]²` at `z = 0`,
//! facing `+z`), `cube` (`[-1,1]³`, facing outward; Mitsuba's own vertex table) and, for a
//! `sphere` that is not a light, an icosphere (facing outward). The rectangle and the cube
//! carry Mitsuba's texture coordinates.

use glam::DVec3;

use crate::Mesh;

/// The square `[-1, 1]²` in the plane `z = 0`, front face towards `+z`.
#[must_use]
pub fn rectangle(name: &str) -> Mesh {
    Mesh {
        name: name.into(),
        positions: vec![
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
        ],
        normals: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material: 0,
        emission: None,
        // Mitsuba's parameterisation: (x, y) = (2u − 1, 2v − 1).
        uvs: Some(vec![
            glam::DVec2::new(0.0, 0.0),
            glam::DVec2::new(1.0, 0.0),
            glam::DVec2::new(1.0, 1.0),
            glam::DVec2::new(0.0, 1.0),
        ]),
    }
}

/// The cube `[-1, 1]³` as Mitsuba 3 builds it: 24 vertices (four per face), twelve triangles
/// with outward front faces, and its texture coordinates (each face maps the whole image).
#[must_use]
pub fn cube(name: &str) -> Mesh {
    // Mitsuba 3's own table (read from its `cube` shape): position, then UV.
    #[rustfmt::skip]
    const VERTICES: [([f64; 3], [f64; 2]); 24] = [
        ([1.0, -1.0, -1.0], [0.0, 1.0]), ([1.0, -1.0, 1.0], [1.0, 1.0]), ([-1.0, -1.0, 1.0], [1.0, 0.0]), ([-1.0, -1.0, -1.0], [0.0, 0.0]),
        ([1.0, 1.0, -1.0], [0.0, 1.0]), ([-1.0, 1.0, -1.0], [1.0, 1.0]), ([-1.0, 1.0, 1.0], [1.0, 0.0]), ([1.0, 1.0, 1.0], [0.0, 0.0]),
        ([1.0, -1.0, -1.0], [0.0, 1.0]), ([1.0, 1.0, -1.0], [1.0, 1.0]), ([1.0, 1.0, 1.0], [1.0, 0.0]), ([1.0, -1.0, 1.0], [0.0, 0.0]),
        ([1.0, -1.0, 1.0], [0.0, 1.0]), ([1.0, 1.0, 1.0], [1.0, 1.0]), ([-1.0, 1.0, 1.0], [1.0, 0.0]), ([-1.0, -1.0, 1.0], [0.0, 0.0]),
        ([-1.0, -1.0, 1.0], [0.0, 1.0]), ([-1.0, 1.0, 1.0], [1.0, 1.0]), ([-1.0, 1.0, -1.0], [1.0, 0.0]), ([-1.0, -1.0, -1.0], [0.0, 0.0]),
        ([1.0, 1.0, -1.0], [0.0, 1.0]), ([1.0, -1.0, -1.0], [1.0, 1.0]), ([-1.0, -1.0, -1.0], [1.0, 0.0]), ([-1.0, 1.0, -1.0], [0.0, 0.0]),
    ];
    let mut mesh = Mesh {
        name: name.into(),
        ..Mesh::default()
    };
    mesh.positions = VERTICES
        .iter()
        .map(|(p, _)| DVec3::from_array(*p))
        .collect();
    mesh.uvs = Some(
        VERTICES
            .iter()
            .map(|(_, t)| glam::DVec2::from_array(*t))
            .collect(),
    );
    for f in 0..6u32 {
        let b = 4 * f;
        mesh.triangles.push([b, b + 1, b + 2]);
        mesh.triangles.push([b + 3, b, b + 2]);
    }
    mesh
}

/// A unit icosphere centred at the origin, subdivided `levels` times (20·4^levels
/// triangles), outward front faces and per-vertex normals.
#[must_use]
pub fn icosphere(name: &str, levels: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<DVec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        for [a, b, c] in tris {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    Mesh {
        name: name.into(),
        normals: Some(positions.clone()),
        positions,
        triangles: tris,
        material: 0,
        emission: None,
        uvs: None,
    }
}

/// Segments of a tessellated `disk`: the 256-gon loses 0.01% of the disk's area.
pub const DISK_SEGMENTS: u32 = 256;

/// Mitsuba's `disk`, the unit disk in the plane `z = 0` with its front towards `+z`, as a
/// fan of `segments` triangles (the inscribed regular polygon).
#[must_use]
pub fn disk(name: &str, segments: u32) -> Mesh {
    let mut positions = vec![DVec3::ZERO];
    positions.extend((0..segments).map(|i| {
        let t = std::f64::consts::TAU * f64::from(i) / f64::from(segments);
        DVec3::new(t.cos(), t.sin(), 0.0)
    }));
    let triangles = (0..segments)
        .map(|i| [0, 1 + i, 1 + (i + 1) % segments])
        .collect();
    Mesh {
        name: name.into(),
        positions,
        normals: None,
        triangles,
        material: 0,
        emission: None,
        uvs: None,
    }
}

/// Segments around a tessellated `cylinder`.
pub const CYLINDER_SEGMENTS: u32 = 128;

/// Mitsuba's `cylinder` before its own placement: the open tube of radius 1 around the z axis
/// from `z = 0` to `z = 1`, front faces outward, as `segments` quads with radial vertex
/// normals (smooth shading, as Mitsuba's analytic cylinder).
#[must_use]
pub fn cylinder(name: &str, segments: u32) -> Mesh {
    let mut positions = Vec::with_capacity(2 * segments as usize);
    let mut normals = Vec::with_capacity(2 * segments as usize);
    for i in 0..segments {
        let t = std::f64::consts::TAU * f64::from(i) / f64::from(segments);
        let n = DVec3::new(t.cos(), t.sin(), 0.0);
        positions.extend([n, n + DVec3::Z]);
        normals.extend([n, n]);
    }
    let triangles = (0..segments)
        .flat_map(|i| {
            let j = (i + 1) % segments;
            let (a, b, c, d) = (2 * i, 2 * j, 2 * j + 1, 2 * i + 1);
            [[a, b, c], [a, c, d]]
        })
        .collect();
    Mesh {
        name: name.into(),
        positions,
        normals: Some(normals),
        triangles,
        material: 0,
        emission: None,
        uvs: None,
    }
}

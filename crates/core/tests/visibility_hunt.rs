//! Hunting the class of the `sliver_pyramid` defect (issue 13): camera bundles that lose or
//! misplace rays on sliver geometry. Random closed rooms are built from the shapes that found
//! it — walls tessellated as needle fans, T-junction strips and quadtrees, and pyramids of
//! thin triangles sharing their apex — and every tile's subdivision is checked against two
//! facts that do not depend on it:
//!
//! - the room is closed, so no ray leaves it: a tile's unconfined area is zero (up to the
//!   slivers rounding leaves along T-junctions, far below 1e-6 pixel²);
//! - the ray through the centroid of every confined piece meets, first, its target's plane:
//!   the nearest hit found by the reference tracer's watertight ray test (a BVH, not the BSP)
//!   lies at the same distance as the target's plane along that ray.
//!
//! The defect broke the first (a wedge of 2.6 pixel² left unconfined in one tile) and the
//! albedo with it. `cargo test` runs [`SCENES`] rooms; `BT_HUNT_SCENES=N` runs `N` (the runs
//! recorded in docs/reliability.md).

use bt_core::bundle::Target;
use bt_core::camera_bundles::{subdivide_tile, CameraView, Frame};
use bt_core::prepared::PreparedScene;
use bt_core::window::{centroid, signed_area};
use glam::DVec3;
use reference::bvh::Bvh;
use reference::rng::Pcg32;
use reference::triangle::ShearedRay;
use scene::{Mesh, SceneDesc};

/// Rooms checked by `cargo test`.
const SCENES: u64 = 120;

struct Rng(Pcg32);

impl Rng {
    fn f(&mut self) -> f64 {
        self.0.next_f64()
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f()
    }
    fn int(&mut self, a: u32, b: u32) -> u32 {
        a + self.0.below(b - a + 1)
    }
}

/// A rectangle `o + s u + t v`, `(s, t) ∈ [0, 1]²`, cut into triangles by a random scheme.
fn wall(rng: &mut Rng, o: DVec3, u: DVec3, v: DVec3, material: usize) -> Mesh {
    let at = |s: f64, t: f64| o + u * s + v * t;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut quad = |positions: &mut Vec<DVec3>, s0: f64, t0: f64, s1: f64, t1: f64| {
        let k = positions.len() as u32;
        positions.extend([at(s0, t0), at(s1, t0), at(s1, t1), at(s0, t1)]);
        triangles.push([k, k + 1, k + 2]);
        triangles.push([k, k + 2, k + 3]);
    };
    match rng.int(0, 3) {
        // Two triangles.
        0 => quad(&mut positions, 0.0, 0.0, 1.0, 1.0),
        // A fan of needles from a corner over the two far sides.
        1 => {
            let n = rng.int(20, 240);
            let (cs, ct) = (f64::from(rng.int(0, 1)), f64::from(rng.int(0, 1)));
            let lerp = |a: f64, b: f64, k: u32| a + (b - a) * f64::from(k) / f64::from(n);
            // Along the side s = 1 − cs, then along t = 1 − ct (their corner once).
            let rim: Vec<DVec3> = (0..=n)
                .map(|k| at(1.0 - cs, lerp(ct, 1.0 - ct, k)))
                .chain((1..=n).map(|k| at(lerp(1.0 - cs, cs, k), 1.0 - ct)))
                .collect();
            positions.push(at(cs, ct));
            positions.extend(&rim);
            for k in 0..rim.len() as u32 - 1 {
                triangles.push([0, k + 1, k + 2]);
            }
        }
        // Rows of strips, each row cut into its own number of cells: T-junctions.
        2 => {
            let rows = rng.int(2, 12);
            for r in 0..rows {
                let cells = rng.int(1, 40);
                let (t0, t1) = (
                    f64::from(r) / f64::from(rows),
                    f64::from(r + 1) / f64::from(rows),
                );
                for c in 0..cells {
                    let (s0, s1) = (
                        f64::from(c) / f64::from(cells),
                        f64::from(c + 1) / f64::from(cells),
                    );
                    quad(&mut positions, s0, t0, s1, t1);
                }
            }
        }
        // A quadtree, cells split at random down to six levels.
        _ => {
            let mut stack = vec![(0.0, 0.0, 1.0, 0u32)];
            while let Some((s, t, size, depth)) = stack.pop() {
                if depth < 6 && rng.f() < 0.6 - 0.05 * f64::from(depth) {
                    let h = size * 0.5;
                    stack.extend([
                        (s, t, h, depth + 1),
                        (s + h, t, h, depth + 1),
                        (s, t + h, h, depth + 1),
                        (s + h, t + h, h, depth + 1),
                    ]);
                } else {
                    quad(&mut positions, s, t, s + size, t + size);
                }
            }
        }
    }
    Mesh {
        name: "wall".into(),
        positions,
        normals: None,
        triangles,
        material,
        emission: None,
        uvs: None,
    }
}

/// A pyramid standing on the floor: its sides are fans of `k` thin triangles each, all
/// sharing the apex (a triangle soup).
fn pyramid(rng: &mut Rng, material: usize) -> Mesh {
    let c = DVec3::new(rng.range(-1.4, 1.4), 0.0, rng.range(-1.4, 1.4));
    let apex = c + DVec3::new(
        rng.range(-0.3, 0.3),
        rng.range(0.3, 2.0),
        rng.range(-0.3, 0.3),
    );
    let sides = rng.int(3, 7);
    let r = rng.range(0.1, 0.6);
    let phase = rng.range(0.0, 1.0);
    let base: Vec<DVec3> = (0..sides)
        .map(|i| {
            let a = std::f64::consts::TAU * (f64::from(i) + phase) / f64::from(sides);
            c + DVec3::new(r * a.cos(), 0.0, r * a.sin())
        })
        .collect();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..base.len() {
        let (p, q) = (base[i], base[(i + 1) % base.len()]);
        let k = rng.int(1, 40);
        for j in 0..k {
            let a = p.lerp(q, f64::from(j) / f64::from(k));
            let b = if j + 1 == k {
                q
            } else {
                p.lerp(q, f64::from(j + 1) / f64::from(k))
            };
            let n = positions.len() as u32;
            positions.extend([apex, b, a]);
            triangles.push([n, n + 1, n + 2]);
        }
    }
    Mesh {
        name: "pyramid".into(),
        positions,
        normals: None,
        triangles,
        material,
        emission: None,
        uvs: None,
    }
}

/// A closed room `[-2, 2] × [0, 2.5] × [-2, 2]` of randomly tessellated walls with pyramids,
/// seen from a random point inside it.
fn room(seed: u64) -> SceneDesc {
    let mut rng = Rng(Pcg32::new(seed, 13));
    let mut d = scene::default_scene::load().unwrap();
    d.lights.clear();
    let m = d.materials.len();
    let (x0, x1, y0, y1, z0, z1) = (-2.0, 2.0, 0.0, 2.5, -2.0, 2.0);
    let p = DVec3::new;
    let walls = [
        (p(x0, y0, z0), p(x1 - x0, 0.0, 0.0), p(0.0, 0.0, z1 - z0)),
        (p(x0, y1, z0), p(0.0, 0.0, z1 - z0), p(x1 - x0, 0.0, 0.0)),
        (p(x0, y0, z0), p(0.0, y1 - y0, 0.0), p(x1 - x0, 0.0, 0.0)),
        (p(x0, y0, z1), p(x1 - x0, 0.0, 0.0), p(0.0, y1 - y0, 0.0)),
        (p(x0, y0, z0), p(0.0, 0.0, z1 - z0), p(0.0, y1 - y0, 0.0)),
        (p(x1, y0, z0), p(0.0, y1 - y0, 0.0), p(0.0, 0.0, z1 - z0)),
    ];
    d.meshes = walls
        .iter()
        .enumerate()
        .map(|(i, &(o, u, v))| wall(&mut rng, o, u, v, i % m))
        .collect();
    for i in 0..rng.int(1, 3) {
        let mesh = pyramid(&mut rng, i as usize % m);
        d.meshes.push(mesh);
    }
    let eye = p(
        rng.range(-1.8, 1.8),
        rng.range(0.2, 2.3),
        rng.range(-1.8, 1.8),
    );
    let target = p(
        rng.range(-2.0, 2.0),
        rng.range(0.0, 2.5),
        rng.range(-2.0, 2.0),
    );
    let fov = rng.range(30.0, 100.0);
    d.camera = scene::Camera::look_at(eye, target, DVec3::Y, fov, 40, 32).unwrap_or_else(|| {
        scene::Camera::look_at(eye, p(0.0, 1.0, 0.0), DVec3::Y, fov, 40, 32).unwrap()
    });
    d.validate().unwrap();
    d
}

/// What went wrong in one scene, if anything: with its triangles as given (the fans and
/// strips of slivers the camera bundles must confine) and with its flat regions merged
/// ([`bt_core::remesh`]: the merged room must stay closed, and its pieces on the surfaces the
/// rays hit).
fn check(d: &SceneDesc, tile: u32) -> Result<(), String> {
    check_prepared(d, &PreparedScene::with_merging(d, false), tile)?;
    check_prepared(d, &PreparedScene::new(d), tile).map_err(|e| format!("merged: {e}"))
}

fn check_prepared(d: &SceneDesc, ps: &PreparedScene, tile: u32) -> Result<(), String> {
    let frame = Frame::new(&d.camera);
    let view = CameraView::new(ps, &frame);
    let verts: Vec<[DVec3; 3]> = ps.triangles.iter().map(|t| t.v).collect();
    let bvh = Bvh::build(&verts);
    let (w, h) = (d.camera.width, d.camera.height);
    let eye = frame.lens.apex;
    for y0 in (0..h).step_by(tile as usize) {
        for x0 in (0..w).step_by(tile as usize) {
            let (x1, y1) = ((x0 + tile).min(w), (y0 + tile).min(h));
            let r = subdivide_tile(
                ps,
                &frame,
                &view,
                f64::from(x0),
                f64::from(y0),
                f64::from(x1),
                f64::from(y1),
            );
            if r.escaped_area > 1e-6 {
                return Err(format!(
                    "tile ({x0},{y0})–({x1},{y1}): {} pixel² unconfined in a closed room",
                    r.escaped_area
                ));
            }
            for c in &r.confined {
                let Target::Triangle(t) = c.target else {
                    continue;
                };
                if signed_area(&c.window.verts).abs() < 1e-4 {
                    continue;
                }
                let q = centroid(&c.window.verts);
                let dir = frame.direction(q);
                let tri = &ps.triangles[t as usize];
                let t_plane = tri.ng.dot(tri.v[0] - eye) / tri.ng.dot(dir);
                let hit = bvh.intersect(&ShearedRay::new(eye, dir), 0.0, f64::INFINITY, None);
                let ok = hit.is_some_and(|hit| {
                    hit.tri == t || (hit.hit.t - t_plane).abs() <= 1e-6 * t_plane.abs()
                });
                if !ok {
                    return Err(format!(
                        "tile ({x0},{y0}): the piece at film ({:.4}, {:.4}) is given to triangle \
                         {t} at distance {t_plane}, but the first hit is {:?}",
                        q.x,
                        q.y,
                        hit.map(|h| (h.tri, h.hit.t))
                    ));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn random_sliver_rooms_lose_no_ray() {
    let n = std::env::var("BT_HUNT_SCENES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SCENES);
    let failures: Vec<String> = (0..n)
        .filter_map(|seed| {
            let d = room(seed);
            let tile = [4, 7, 16, 32][(seed % 4) as usize];
            check(&d, tile).err().map(|e| {
                format!(
                    "seed {seed} ({} triangles, tile {tile}): {e}",
                    d.triangle_count()
                )
            })
        })
        .collect();
    if std::env::var("BT_HUNT_SCENES").is_ok() {
        eprintln!("{n} rooms, {} failed", failures.len());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn sliver_pyramid_loses_no_ray() {
    // The reproducer (scenes/sliver_pyramid): before the fix, tile (32,32)–(64,64) of the
    // integrator's 32-pixel tiling left a 2.6 pixel² wedge unconfined.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/sliver_pyramid/scene.xml");
    let d = scene::load_scene(&path).unwrap();
    for tile in [32, 16, 5] {
        check(&d, tile).unwrap();
    }
}

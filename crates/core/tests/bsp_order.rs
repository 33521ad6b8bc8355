//! The BSP tree's promise (thesis §4): seen from any point, no item later in the
//! front-to-back order occludes an earlier one — checked by brute-force ray casts — and
//! splitting loses no area.

use bt_core::bsp::{Bsp, Item};
use bt_core::polygon::{area, EdgeLine};
use glam::DVec3;
use proptest::prelude::*;

/// Where the segment from `o` to `q` crosses convex polygon `poly` (strictly between),
/// as the parameter in (0, 1).
fn crossing(o: DVec3, q: DVec3, poly: &[DVec3]) -> Option<f64> {
    let d = q - o;
    for k in 1..poly.len() - 1 {
        let (a, b, c) = (poly[0], poly[k], poly[k + 1]);
        let n = (b - a).cross(c - a);
        let den = n.dot(d);
        if den.abs() < 1e-14 * n.length() * d.length() {
            continue;
        }
        let t = n.dot(a - o) / den;
        if !(1e-9..1.0 - 1e-7).contains(&t) {
            continue;
        }
        let x = o + d * t;
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(u, v)| (v - u).cross(x - u).dot(n) >= 0.0);
        if inside {
            return Some(t);
        }
    }
    None
}

/// Points well inside a convex polygon.
fn interior_points(poly: &[DVec3]) -> Vec<DVec3> {
    let c = poly.iter().copied().sum::<DVec3>() / poly.len() as f64;
    let mut pts = vec![c];
    for &v in poly {
        pts.push(c + (v - c) * 0.8);
    }
    pts
}

fn order(bsp: &Bsp, eye: DVec3) -> Vec<Item> {
    let mut out = Vec::new();
    bsp.front_to_back(
        eye,
        |_| true,
        |it| {
            out.push(it);
            true
        },
    );
    out
}

fn check_order(bsp: &Bsp, lights: &[DVec3], eye: DVec3) -> Result<(), String> {
    let items = order(bsp, eye);
    let frag_count = items
        .iter()
        .filter(|i| matches!(i, Item::Fragment(_)))
        .count();
    if frag_count != bsp.fragments.len() {
        return Err(format!(
            "visited {frag_count} of {} fragments",
            bsp.fragments.len()
        ));
    }
    for (i, earlier) in items.iter().enumerate() {
        let targets: Vec<DVec3> = match *earlier {
            Item::Fragment(f) => interior_points(&bsp.fragments[f as usize].polygon),
            Item::Light(l) => vec![lights[l as usize]],
        };
        for later in &items[i + 1..] {
            let Item::Fragment(g) = *later else { continue };
            let poly = &bsp.fragments[g as usize].polygon;
            if area(poly) < 1e-9 {
                continue;
            }
            for &q in &targets {
                if let Some(t) = crossing(eye, q, poly) {
                    return Err(format!(
                        "{later:?} (later) occludes {earlier:?} at t = {t} from {eye:?}"
                    ));
                }
            }
        }
    }
    Ok(())
}

fn v3() -> impl Strategy<Value = DVec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn triangle() -> impl Strategy<Value = [DVec3; 3]> {
    (v3(), v3(), v3()).prop_map(|(c, a, b)| [c, c + a * 0.4, c + b * 0.4])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn no_later_item_occludes_an_earlier_one(
        tris in prop::collection::vec(triangle(), 1..40),
        lights in prop::collection::vec(v3(), 0..3),
        eyes in prop::collection::vec(v3().prop_map(|e| e * 1.6), 1..4),
    ) {
        let tris: Vec<[DVec3; 3]> = tris.into_iter().filter(|t| (t[1] - t[0]).cross(t[2] - t[0]).length() > 1e-4).collect();
        let spheres: Vec<(DVec3, f64)> = lights.iter().map(|&c| (c, 0.0)).collect();
        let bsp = Bsp::build(&tris, &spheres);
        for eye in eyes {
            prop_assert_eq!(check_order(&bsp, &lights, eye), Ok(()));
        }
        // Every fragment edge lies on the line it carries; edges on the original triangle's
        // boundary carry the original vertices (so neighbours build identical cutting edges).
        for f in &bsp.fragments {
            let n = f.polygon.len();
            prop_assert_eq!(f.edges.len(), n);
            let t = tris[f.triangle as usize];
            for (i, e) in f.edges.iter().enumerate() {
                let line = e.line();
                for p in [f.polygon[i], f.polygon[(i + 1) % n]] {
                    prop_assert!(line.distance_to(p) < 1e-9, "edge {} of a fragment is off its line by {}", i, line.distance_to(p));
                }
                let on_original = (0..3).any(|k| {
                    let l = pga::Line::through(t[k], t[(k + 1) % 3]);
                    l.distance_to(f.polygon[i]) < 1e-12 && l.distance_to(f.polygon[(i + 1) % n]) < 1e-12
                });
                if on_original {
                    let keeps = matches!(e, EdgeLine::Segment([a, b]) if t.contains(a) && t.contains(b));
                    prop_assert!(keeps, "an edge on the triangle's boundary lost its original vertices");
                }
            }
        }
        // Splitting conserves each triangle's area.
        let mut areas = vec![0.0; tris.len()];
        for f in &bsp.fragments {
            areas[f.triangle as usize] += area(&f.polygon);
        }
        for (t, a) in tris.iter().zip(&areas) {
            let full = area(t);
            prop_assert!((a - full).abs() <= 1e-9 * (1.0 + full), "area {} of {}", a, full);
        }
    }
}

#[test]
fn a_tessellated_sphere_builds_a_shallow_tree() {
    let s = scene::shapes::icosphere("s", 3);
    let tris: Vec<[DVec3; 3]> = (0..s.triangles.len()).map(|t| s.corners(t)).collect();
    let bsp = Bsp::build(&tris, &[(DVec3::ZERO, 0.0)]);
    assert_eq!(bsp.stats.triangles, 1280);
    assert!(bsp.stats.depth < 80, "depth {}", bsp.stats.depth);
    assert!(bsp.stats.axis_splits > 0);
    for eye in [
        DVec3::ZERO,
        DVec3::new(0.3, -0.2, 0.1),
        DVec3::new(3.0, 1.0, 0.5),
    ] {
        let items = order(&bsp, eye);
        assert_eq!(
            items
                .iter()
                .filter(|i| matches!(i, Item::Fragment(_)))
                .count(),
            bsp.fragments.len()
        );
    }
    assert_eq!(
        check_order(&bsp, &[DVec3::ZERO], DVec3::new(0.2, 0.1, -0.3)),
        Ok(())
    );
}

#[test]
fn public_scenes_order_correctly_from_their_cameras() {
    for file in ["cornell/scene.xml", "box_in_box/scene.xml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(file);
        let d = scene::load_scene(&path).unwrap();
        let tris: Vec<[DVec3; 3]> = d
            .meshes
            .iter()
            .flat_map(|m| (0..m.triangles.len()).map(|t| m.corners(t)))
            .collect();
        let lights: Vec<DVec3> = d.lights.iter().map(|l| l.center).collect();
        let spheres: Vec<(DVec3, f64)> = lights.iter().map(|&c| (c, 0.0)).collect();
        let bsp = Bsp::build(&tris, &spheres);
        assert_eq!(
            check_order(&bsp, &lights, d.camera.position),
            Ok(()),
            "{file}"
        );
        // Culling everything visits nothing.
        let mut n = 0;
        bsp.front_to_back(
            d.camera.position,
            |_| false,
            |_| {
                n += 1;
                true
            },
        );
        assert_eq!(n, 0);
    }
}

//! Light bundles subtracted by silhouettes (shared edges cancelled, the rest swept) against
//! the same occluders subtracted triangle by triangle: the same visible light, to rounding,
//! for closed and open meshes, welded or as soups, at points in penumbra; and the edges left
//! follow the outline, not the triangle count.

use bt_core::area_bundle::Candidate;
use bt_core::light_bundle::{
    area_preserving_polygon, solid_angle, trace_with, LightFrame, Subtraction, VisibleLight,
};
use glam::{DMat4, DVec3};

/// A small deterministic generator (no dependency needed for a test's jitter).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The candidates of a mesh, with its indices as welded vertex ids (`weld`) or none (a soup).
fn candidates(mesh: &scene::Mesh, weld: bool, closed: bool) -> Vec<Candidate> {
    mesh.triangles
        .iter()
        .enumerate()
        .map(|(t, idx)| {
            let mut c = Candidate::new(mesh.corners(t));
            c.cull_back = closed;
            c.id = t as u32;
            if weld {
                c.corners = *idx;
            }
            c
        })
        .collect()
}

/// A height field over `[-1, 1]²` at height `y`, `n × n` quads, bumpy: an open mesh whose
/// faces turn both ways seen from below and above.
fn height_field(n: u32, y: f64) -> scene::Mesh {
    let mut m = scene::Mesh {
        name: "terrain".into(),
        ..scene::Mesh::default()
    };
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (
                -1.0 + 2.0 * f64::from(i) / f64::from(n),
                -1.0 + 2.0 * f64::from(j) / f64::from(n),
            );
            let h = 0.15 * (5.0 * u).sin() * (4.0 * v).cos();
            m.positions.push(DVec3::new(u, y + h, v));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let k = j * (n + 1) + i;
            m.triangles.push([k, k + n + 1, k + 1]);
            m.triangles.push([k + 1, k + n + 1, k + n + 2]);
        }
    }
    m
}

fn visible(v: &VisibleLight, frame: &LightFrame) -> f64 {
    v.visible.iter().map(|w| solid_angle(frame, &w.verts)).sum()
}

/// Asserts that `a` and `b` leave the same solid angle of the light (to 1e-9 of what the
/// horizon leaves, `a`'s unoccluded window); returns whether the point is in penumbra.
fn same_light(a: &VisibleLight, b: &VisibleLight, frame: &LightFrame, what: &str) -> bool {
    let whole: f64 = a
        .unoccluded
        .iter()
        .map(|w| solid_angle(frame, &w.verts))
        .sum();
    let (va, vb) = (visible(a, frame), visible(b, frame));
    assert!(
        (va - vb).abs() <= 1e-9 * whole,
        "{what}: {va} against {vb} of {whole}"
    );
    va > 1e-3 * whole && va < 0.999 * whole
}

/// Points under an occluder, looking at a sphere light above it, chosen so that some see the
/// light partly: both subtractions leave the same solid angle.
fn agree(occluder: &[Candidate], light: DVec3, radius: f64, label: &str) -> (u64, u64) {
    let unit = area_preserving_polygon(1.0, 64);
    let mut rng = Lcg(11);
    let (mut penumbra, mut edges) = (0, 0);
    let mut faces = 0;
    for _ in 0..300 {
        let x = DVec3::new(rng.next() * 6.0 - 3.0, -1.5, rng.next() * 6.0 - 3.0);
        let to = light - x;
        let dist = to.length();
        let frame = LightFrame::new(x, to / dist);
        let horizon = [DVec3::Y];
        let a = trace_with(
            &frame,
            dist,
            radius,
            &unit,
            &horizon,
            occluder,
            Subtraction::Pyramids,
        )
        .unwrap();
        let b = trace_with(
            &frame,
            dist,
            radius,
            &unit,
            &horizon,
            occluder,
            Subtraction::Silhouettes,
        )
        .unwrap();
        let what = format!("{label} at {x}: pyramids, silhouettes");
        if same_light(&a, &b, &frame, &what) {
            penumbra += 1;
            edges += b.silhouette_edges;
            faces += a.edges_tested / 3;
        }
    }
    assert!(
        penumbra >= 30,
        "{label}: only {penumbra} points in penumbra"
    );
    (edges / penumbra, faces / penumbra)
}

#[test]
fn silhouettes_hide_what_the_triangles_hide() {
    let light = DVec3::new(0.3, 3.0, -0.2);
    let mut ball = scene::shapes::icosphere("ball", 4);
    ball.transform(&DMat4::from_scale(DVec3::splat(0.8)));
    // A closed ball (faces turned away skipped), the same ball without skipping, and as a
    // soup: the same light everywhere.
    let (edges, faces) = agree(&candidates(&ball, true, true), light, 0.9, "closed ball");
    agree(
        &candidates(&ball, true, false),
        light,
        0.9,
        "ball, both sides",
    );
    agree(
        &candidates(&ball, false, true),
        light,
        0.9,
        "ball as a soup",
    );
    // Welded, a light bundle keeps the outline: far fewer edges than the faces it projects.
    assert!(
        edges * 4 < faces * 3,
        "closed ball: {edges} edges left of {faces} faces projected"
    );
}

/// An open, bumpy height field seen from below (its faces turned both ways, overlapping in
/// projection): the silhouettes leave what a brute-force sampling of the projected triangles
/// leaves, welded or as a soup; and so does the triangle-by-triangle subtraction. (On such
/// overlaps that one was once seen to leave 0.7% too much light at one point, a cut lost in
/// a piece with nearly coincident vertices: the class of the `window::split` fallback that
/// issue 13 removed.)
#[test]
fn silhouettes_of_an_open_height_field_leave_what_sampling_leaves() {
    use bt_core::window::signed_area;
    use glam::DVec2;
    let light = DVec3::new(0.3, 3.0, -0.2);
    let radius = 1.2;
    let terrain = height_field(12, 0.0);
    let unit = area_preserving_polygon(1.0, 64);
    let mut tested = 0;
    for (weld, sub) in [
        (true, Subtraction::Silhouettes),
        (false, Subtraction::Silhouettes),
        (false, Subtraction::Pyramids),
    ] {
        let mut rng = Lcg(5);
        let cands = candidates(&terrain, weld, false);
        for _ in 0..12 {
            let x = DVec3::new(rng.next() * 3.0 - 1.5, -1.5, rng.next() * 3.0 - 1.5);
            let to = light - x;
            let dist = to.length();
            let frame = LightFrame::new(x, to / dist);
            let v = trace_with(&frame, dist, radius, &unit, &[DVec3::Y], &cands, sub).unwrap();
            let window = &v.unoccluded[0].verts;
            let whole = signed_area(window).abs();
            let left: f64 = v.visible.iter().map(|w| signed_area(&w.verts).abs()).sum();
            // The projected triangles, and a 300 × 300 sampling of the window.
            let tris: Vec<[DVec2; 3]> = cands
                .iter()
                .map(|c| {
                    c.v.map(|p| {
                        let r = p - x;
                        let z = r.dot(frame.w);
                        DVec2::new(r.dot(frame.u) / z, r.dot(frame.v) / z)
                    })
                })
                .collect();
            let inside = |t: &[DVec2], p: DVec2| {
                let s: Vec<f64> = (0..t.len())
                    .map(|k| (t[(k + 1) % t.len()] - t[k]).perp_dot(p - t[k]))
                    .collect();
                s.iter().all(|&d| d > 0.0) || s.iter().all(|&d| d < 0.0)
            };
            let r = window.iter().map(|p| p.length()).fold(0.0, f64::max);
            let n = 300;
            let (mut open, mut all) = (0, 0);
            for i in 0..n {
                for j in 0..n {
                    let p = DVec2::new(
                        r * (2.0 * (f64::from(i) + 0.5) / f64::from(n) - 1.0),
                        r * (2.0 * (f64::from(j) + 0.5) / f64::from(n) - 1.0),
                    );
                    if !inside(window, p) {
                        continue;
                    }
                    all += 1;
                    if !tris.iter().any(|t| inside(t, p)) {
                        open += 1;
                    }
                }
            }
            let sampled = f64::from(open) / f64::from(all);
            if sampled > 0.01 && sampled < 0.99 {
                tested += 1;
            }
            assert!(
                (left / whole - sampled).abs() < 4e-3,
                "weld {weld}, {sub:?}, {x}: the subtraction leaves {}, sampling {sampled}",
                left / whole
            );
        }
    }
    assert!(tested >= 6, "only {tested} points in penumbra");
}

/// Occluders prepared once for a region ([`SharedEdges`]: the stable ones summed into their
/// uncancelled edges) leave, at every point of the region, what the per-point subtraction
/// leaves; and most of a mesh's faces are stable for a small region.
#[test]
fn edges_prepared_for_a_region_hide_what_each_point_finds() {
    use bt_core::light_bundle::{trace_shared, SharedEdges};
    let light = DVec3::new(0.3, 3.0, -0.2);
    let mut ball = scene::shapes::icosphere("ball", 4);
    ball.transform(
        &(DMat4::from_translation(DVec3::new(0.0, 0.5, 0.0))
            * DMat4::from_scale(DVec3::splat(0.8))),
    );
    let terrain = height_field(16, -0.6);
    let unit = area_preserving_polygon(1.0, 48);
    let mut rng = Lcg(3);
    for (label, cands, radius) in [
        ("closed ball", candidates(&ball, true, true), 0.9),
        ("ball as a soup", candidates(&ball, false, false), 0.9),
        ("height field", candidates(&terrain, true, false), 1.2),
    ] {
        let (mut penumbra, mut fewer) = (0, 0);
        for _ in 0..8 {
            let centre = DVec3::new(rng.next() * 2.0 - 1.0, -1.5, rng.next() * 2.0 - 1.0);
            let reach = 0.05;
            let shared = SharedEdges::new(&cands, centre, reach, light, radius);
            assert!(
                shared.stable * 2 > cands.len(),
                "{label}: only {} of {} stable",
                shared.stable,
                cands.len()
            );
            for _ in 0..6 {
                let off = DVec3::new(rng.next() - 0.5, 0.0, rng.next() - 0.5) * (reach * 1.2);
                let x = centre + off;
                let to = light - x;
                let dist = to.length();
                let frame = LightFrame::new(x, to / dist);
                let h = [DVec3::Y];
                let a = trace_with(
                    &frame,
                    dist,
                    radius,
                    &unit,
                    &h,
                    &cands,
                    Subtraction::Silhouettes,
                )
                .unwrap();
                // Clusters skipped whole (no piece) or each tested against a piece's hull
                // (a piece of unbounded size): the same light.
                let region = [x, x + DVec3::X * 0.01, x + DVec3::Z * 0.01];
                let big = bt_core::light_bundle::Piece {
                    size: f64::INFINITY,
                    region: &region,
                };
                for piece in [None, Some(big)] {
                    let b = trace_shared(&frame, dist, radius, &unit, &h, &shared, None, piece)
                        .unwrap();
                    let what = format!("{label} at {x}: per point, prepared ({piece:?})");
                    if same_light(&a, &b, &frame, &what) && piece.is_none() {
                        penumbra += 1;
                    }
                }
                // Narrowed to a square holding the point: the same light there, from fewer
                // occluders.
                let square =
                    [-1.0, 1.0].map(|u| [-1.0, 1.0].map(|v| x + DVec3::new(u, 0.0, v) * 0.03));
                let square = square.as_flattened();
                let narrowed = shared.narrowed(square, (&[light], radius), DVec3::Y);
                assert!(narrowed.varying.len() <= shared.varying.len());
                fewer += shared.varying.len() - narrowed.varying.len();
                let c =
                    trace_shared(&frame, dist, radius, &unit, &h, &narrowed, None, None).unwrap();
                same_light(&a, &c, &frame, &format!("{label} at {x}: narrowed"));
            }
        }
        assert!(penumbra >= 4, "{label}: only {penumbra} points in penumbra");
        assert!(fewer > 0, "{label}: narrowing left out no occluder");
    }
}

/// The stable margin a light bundle reports holds: moving the apex by less than it never makes
/// an occluder start hiding the light — with the region's occluders prepared and their
/// clusters skipped whole. And with a piece given (a square around the apex), a margin of
/// at least the piece's size means the light is whole from every point of the piece.
#[test]
fn the_stable_margin_holds_with_clusters_skipped() {
    let mut ball = scene::shapes::icosphere("ball", 3);
    ball.transform(
        &(DMat4::from_translation(DVec3::new(0.1, 0.9, -0.2))
            * DMat4::from_scale(DVec3::splat(0.6))),
    );
    let light = DVec3::new(0.3, 3.0, 0.1);
    let terrain = height_field(24, -0.9);
    let unit = area_preserving_polygon(1.0, 32);
    let mut rng = Lcg(11);
    let (mut checked, mut lit, mut pieces) = (0, 0, 0);
    for (label, cands, radius) in [
        (
            "ball over terrain",
            [
                candidates(&ball, true, true),
                candidates(&terrain, true, false),
            ]
            .concat(),
            0.4,
        ),
        ("terrain", candidates(&terrain, true, false), 0.8),
    ] {
        for _ in 0..300 {
            let centre = DVec3::new(rng.next() * 1.6 - 0.8, -0.9, rng.next() * 1.6 - 0.8);
            let centre = centre + DVec3::Y * (0.15 + 0.3 * rng.next());
            let reach = 0.3;
            let shared =
                bt_core::light_bundle::SharedEdges::new(&cands, centre, reach, light, radius);
            let half = 0.02 + 0.08 * rng.next();
            let square = [
                centre + DVec3::new(-half, 0.0, -half),
                centre + DVec3::new(half, 0.0, -half),
                centre + DVec3::new(half, 0.0, half),
                centre + DVec3::new(-half, 0.0, half),
            ];
            let piece = bt_core::light_bundle::Piece {
                size: 2.0 * half * 2f64.sqrt(),
                region: &square,
            };
            let trace_at = |x: DVec3, piece| {
                let to = light - x;
                let dist = to.length();
                let frame = LightFrame::new(x, to / dist);
                let h = [DVec3::Y];
                let v = bt_core::light_bundle::trace_shared(
                    &frame, dist, radius, &unit, &h, &shared, None, piece,
                )
                .unwrap();
                (v.cut, v.stable)
            };
            let at = |x: DVec3| trace_at(x, None);
            let x = centre;
            // Narrowed to the piece, its occluders give a margin that holds over it too.
            let narrowed = shared.narrowed(&square, (&[light], radius), DVec3::Y);
            let to = light - x;
            let frame = LightFrame::new(x, to / to.length());
            let v = bt_core::light_bundle::trace_shared(
                &frame,
                to.length(),
                radius,
                &unit,
                &[DVec3::Y],
                &narrowed,
                None,
                Some(piece),
            )
            .unwrap();
            for (cut, margin) in [trace_at(x, Some(piece)), (v.cut, v.stable)] {
                if cut || margin < piece.size {
                    continue;
                }
                pieces += 1;
                for _ in 0..10 {
                    let (u, v) = (rng.next() * 2.0 - 1.0, rng.next() * 2.0 - 1.0);
                    let y = centre + DVec3::new(u * half, 0.0, v * half);
                    assert!(
                        !at(y).0,
                        "{label}: lit over the piece of {half} around {x} by its margin \
                         {margin}, cut at {y}"
                    );
                }
            }
            let (cut, stable) = at(x);
            if cut || !stable.is_finite() || stable <= 0.0 {
                continue;
            }
            lit += 1;
            for _ in 0..10 {
                let d =
                    DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize();
                let y = x + d * (stable * 0.999 * rng.next().sqrt()).min(reach);
                checked += 1;
                assert!(
                    !at(y).0,
                    "{label}: lit at {x} with margin {stable}, cut at {y}"
                );
            }
        }
    }
    eprintln!(
        "{lit} wholly lit points, {checked} moves within their margins; {pieces} pieces lit whole"
    );
    assert!(lit >= 10, "only {lit} wholly lit points");
    assert!(
        pieces >= 10,
        "only {pieces} pieces lit whole by their margins"
    );
}

//! Property tests of the PGA kernel against plain linear algebra (glam f64), and a few
//! hand-computed values per operator.

use glam::DVec3;
use pga::join::{cutting_edge_side, join_line_point};
use pga::meet::{meet_planes, meet_three_planes};
use pga::predicates::{self, orient3d, plane_side, Sign};
use pga::project::{project_from_apex, project_point};
use pga::reflect::{reflect_vector, Reflect};
use pga::{Line, Plane, Point};
use proptest::prelude::*;

fn vec3() -> impl Strategy<Value = DVec3> {
    (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn plane() -> impl Strategy<Value = Plane> {
    (vec3(), vec3()).prop_filter_map("degenerate normal", |(p, n)| {
        (n.length() > 0.1).then(|| Plane::from_point_normal(p, n))
    })
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).length() <= tol * (1.0 + a.length().max(b.length()))
}

#[test]
fn join_of_two_points_has_known_plucker_coordinates() {
    // Line through (0,1,0) and (1,1,0): direction +x, moment p × d = (0,1,0)×(1,0,0) = (0,0,-1).
    let l = Point::new(0.0, 1.0, 0.0) | Point::new(1.0, 1.0, 0.0);
    assert_eq!(l.direction(), DVec3::new(1.0, 0.0, 0.0));
    assert_eq!(l.moment(), DVec3::new(0.0, 0.0, -1.0));
}

#[test]
fn meet_of_coordinate_planes_is_the_axis() {
    // y + 1 = 0 meets z = 0 in the line y = -1 along +x: e23 = 1, e03 = 1 as in (e0+e2)∧e3.
    let l = Plane::new(0.0, 1.0, 0.0, 1.0) ^ Plane::new(0.0, 0.0, 1.0, 0.0);
    assert_eq!(l.direction(), DVec3::X);
    assert_eq!(l.e03, 1.0);
    assert_eq!((l.e01, l.e02), (0.0, 0.0));
}

#[test]
fn three_planes_meet_in_their_common_point() {
    let p = meet_three_planes(
        Plane::new(1.0, 0.0, 0.0, -1.0),
        Plane::new(0.0, 1.0, 0.0, -2.0),
        Plane::new(0.0, 0.0, 1.0, -3.0),
    );
    assert!(close(p.to_vec(), DVec3::new(1.0, 2.0, 3.0), 1e-12));
}

#[test]
fn line_parallel_to_plane_meets_it_at_infinity() {
    let l = Line::through(DVec3::ZERO, DVec3::X);
    let p = l ^ Plane::new(0.0, 1.0, 0.0, -1.0);
    assert!(p.is_ideal());
    assert!(p.weighted().cross(DVec3::X).length() < 1e-12);
}

#[test]
fn orient3d_sign_convention_matches_plane_from_points() {
    let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
    // The plane through a, b, c has normal +z: above is positive.
    assert_eq!(orient3d(a, b, c, DVec3::Z), Sign::Positive);
    assert_eq!(orient3d(a, b, c, -DVec3::Z), Sign::Negative);
    assert_eq!(orient3d(a, b, c, DVec3::new(0.3, 0.3, 0.0)), Sign::Zero);
}

#[test]
fn plane_side_is_exact_where_floating_point_rounds() {
    // The plane x + y - 0.3 = 0 at (0.1, 0.2, 0): its sign is that of the exact sum of the
    // three doubles, not of any rounded evaluation order.
    let p = Plane::new(1.0, 1.0, 0.0, -0.3);
    let x = DVec3::new(0.1, 0.2, 0.0);
    // The exact sum of the binary64 values 0.1 + 0.2 - 0.3 is 2^-54 > 0 (0.1 and 0.2 round up,
    // 0.3 rounds down).
    assert_eq!(plane_side(p, x), Sign::Positive);
    // A point exactly on a plane through the origin: 3*(1/3 rounded) vs 1 gives the exact sign.
    let q = Plane::new(3.0, 0.0, 0.0, -1.0);
    let t = 1.0 / 3.0; // slightly below 1/3
    assert_eq!(plane_side(q, DVec3::new(t, 0.0, 0.0)), Sign::Negative);
    assert_eq!(
        plane_side(Plane::new(2.0, 0.0, 0.0, -1.0), DVec3::new(0.5, 7.0, 9.0)),
        Sign::Zero
    );
    // The 2D form gives the same exact signs.
    assert_eq!(
        predicates::line_side(1.0, 1.0, -0.3, 0.1, 0.2),
        Sign::Positive
    );
    assert_eq!(
        predicates::line_side(3.0, 0.0, -1.0, t, 0.0),
        Sign::Negative
    );
    assert_eq!(predicates::line_side(2.0, 0.0, -1.0, 0.5, 7.0), Sign::Zero);
}

proptest! {
    #[test]
    fn line_side_agrees_with_plane_side(a in -10.0..10.0f64, b in -10.0..10.0f64, x in -10.0..10.0f64, k in -1.0..1.0f64) {
        // Lines through or near the point, where the fast path cannot decide.
        let y = 0.37;
        let c = -(a * x + b * y) + k * 1e-15;
        prop_assert_eq!(
            predicates::line_side(a, b, c, x, y),
            plane_side(Plane::new(a, b, 0.0, c), DVec3::new(x, y, 0.0))
        );
    }

    #[test]
    fn join_then_meet_recovers_the_points(a in vec3(), b in vec3(), p in plane()) {
        prop_assume!((a - b).length() > 1e-3);
        let l = Point::from_vec(a) | Point::from_vec(b);
        // Both points lie on their join.
        prop_assert!(l.contains(Point::from_vec(a), 1e-12));
        prop_assert!(l.contains(Point::from_vec(b), 1e-12));
        // The Plücker condition.
        prop_assert!(l.direction().dot(l.moment()).abs() <= 1e-9 * (1.0 + l.moment().length() * l.direction().length()));
        // Its meet with a plane lies on both the plane and the line (duality of join and meet).
        let x = l ^ p;
        if x.e123.abs() > 1e-6 * l.direction().length() * p.normal().length() {
            let xv = x.to_vec();
            prop_assert!(p.signed_distance(xv).abs() < 1e-7 * (1.0 + xv.length()));
            prop_assert!(l.distance_to(xv) < 1e-7 * (1.0 + xv.length()));
            // The same point by plain linear algebra: a + t (b - a), n·(a + t(b-a)) + d = 0.
            let n = p.normal();
            let t = -(n.dot(a) + p.offset()) / n.dot(b - a);
            prop_assert!(close(xv, a + (b - a) * t, 1e-7));
        }
    }

    #[test]
    fn meet_of_planes_lies_in_both(p in plane(), q in plane()) {
        let l = meet_planes(p, q);
        prop_assume!(l.direction().length() > 1e-3);
        let o = l.closest_to_origin().unwrap();
        prop_assert!(p.signed_distance(o).abs() < 1e-8 * (1.0 + o.length()));
        prop_assert!(q.signed_distance(o).abs() < 1e-8 * (1.0 + o.length()));
        prop_assert!(close(l.direction().normalize(), p.normal().cross(q.normal()).normalize(), 1e-9));
    }

    #[test]
    fn line_join_point_contains_both(a in vec3(), b in vec3(), c in vec3()) {
        let l = Line::through(a, b);
        let pl = join_line_point(l, Point::from_vec(c));
        prop_assume!(pl.normal().length() > 1e-3);
        for v in [a, b, c] {
            prop_assert!(pl.signed_distance(v).abs() < 1e-8 * (1.0 + v.length()));
        }
        // Same orientation as the plane through a, b, c.
        let n = (b - a).cross(c - a);
        prop_assert!(pl.normal().normalize().dot(n.normalize()) > 0.999_999);
    }

    #[test]
    fn reflection_is_an_involution(x in vec3(), p in plane(), a in vec3(), b in vec3(), q in plane()) {
        let pt = Point::from_vec(x);
        let back = pt.reflected_in(p).reflected_in(p);
        prop_assert!(close(back.to_vec(), x, 1e-12));
        let l = Line::through(a, b);
        let lb = l.reflected_in(p).reflected_in(p);
        prop_assert!(close(lb.direction(), l.direction(), 1e-10));
        prop_assert!(close(lb.moment(), l.moment(), 1e-9));
        let qb = q.reflected_in(p).reflected_in(p);
        prop_assert!((qb.offset() - q.offset()).abs() < 1e-9 * (1.0 + q.offset().abs()));
        prop_assert!(close(qb.normal(), q.normal(), 1e-10));
    }

    #[test]
    fn reflection_preserves_distances_and_fixes_the_mirror(x in vec3(), y in vec3(), p in plane()) {
        let (rx, ry) = (Point::from_vec(x).reflected_in(p).to_vec(), Point::from_vec(y).reflected_in(p).to_vec());
        prop_assert!(((rx - ry).length() - (x - y).length()).abs() < 1e-9 * (1.0 + (x - y).length()));
        // Opposite signed distance to the mirror.
        prop_assert!((p.signed_distance(rx) + p.signed_distance(x)).abs() < 1e-9 * (1.0 + x.length()));
        // Points of the mirror stay put.
        let foot = project_point(x, p);
        prop_assert!(close(Point::from_vec(foot).reflected_in(p).to_vec(), foot, 1e-12));
        // Directions reflect as plain vectors.
        let d = Point::direction(y).reflected_in(p);
        prop_assert!(d.is_ideal());
        prop_assert!(close(d.weighted(), reflect_vector(y, p.normal()), 1e-12));
    }

    #[test]
    fn reflected_line_passes_through_reflected_points(a in vec3(), b in vec3(), p in plane()) {
        prop_assume!((a - b).length() > 1e-3);
        let l = Line::through(a, b).reflected_in(p);
        for v in [a, b] {
            let r = Point::from_vec(v).reflected_in(p).to_vec();
            prop_assert!(l.distance_to(r) < 1e-8 * (1.0 + r.length()));
        }
        // The reflected plane contains the reflected points.
        let c = a + b * 0.5 + DVec3::Z;
        let pl = Plane::from_points(a, b, c);
        prop_assume!(pl.normal().length() > 1e-3);
        let rp = pl.reflected_in(p);
        for v in [a, b, c] {
            let r = Point::from_vec(v).reflected_in(p).to_vec();
            prop_assert!(rp.signed_distance(r).abs() < 1e-8 * (1.0 + r.length()));
        }
    }

    #[test]
    fn cutting_edge_test_agrees_with_triple_product(a in vec3(), b in vec3(), p1 in vec3(), p2 in vec3()) {
        let l = Line::through(a, b);
        let f = cutting_edge_side(l, Point::from_vec(p1), Point::from_vec(p2));
        let det = (b - a).cross(p1 - a).dot(p2 - a);
        let scale = (b - a).length() * (p1 - a).length() * (p2 - a).length();
        prop_assert!((f - det).abs() <= 1e-9 * (1.0 + scale));
        if det.abs() > 1e-9 * (1.0 + scale) {
            prop_assert_eq!(predicates::cutting_edge_side(a, b, p1, p2), Sign::of(det));
        }
    }

    #[test]
    fn plane_side_agrees_with_floating_point_away_from_the_plane(p in plane(), x in vec3()) {
        let v = p.eval_vec(x);
        if v.abs() > 1e-9 {
            prop_assert_eq!(plane_side(p, x), Sign::of(v));
        }
        // A point projected exactly onto an axis-aligned plane is exactly on it.
        let ax = Plane::new(0.0, 0.0, 1.0, -x.z);
        prop_assert_eq!(plane_side(ax, DVec3::new(x.x + 1.0, x.y, x.z)), Sign::Zero);
    }

    #[test]
    fn central_projection_lands_on_the_plane(a in vec3(), x in vec3(), p in plane()) {
        if let Some(q) = project_from_apex(a, x, p) {
            if q.length() < 1e6 {
                prop_assert!(p.signed_distance(q).abs() < 1e-6 * (1.0 + q.length()));
                // a, x and q are collinear.
                let c = (x - a).cross(q - a).length();
                prop_assert!(c <= 1e-6 * (1.0 + (x - a).length() * (q - a).length()));
            }
        }
    }
}

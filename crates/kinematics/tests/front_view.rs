//! Front-view instant centres, geometric and kinematic roll centres, turning
//! radii and sweep subdivision (issue 17), each against an answer built
//! independently of the code under test: the planes' common line, the
//! Kennedy construction by hand, a finite roll solved by Newton with the
//! contacts checked for sideways slip.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use nalgebra::{Point3, Unit, Vector2, Vector3};
use proptest::prelude::*;
use trike_kinematics::linkage::*;
use trike_kinematics::metrics::*;
use trike_kinematics::solve::*;

/// Geometry of one (left) corner of a symmetric double wishbone; the right
/// corner is its mirror image in y.
#[derive(Debug, Clone, Copy)]
struct Corner {
    /// Lower pivot axis point and direction.
    lp: Point3<f64>,
    lu: Vector3<f64>,
    /// Upper pivot axis point and direction.
    up: Point3<f64>,
    uu: Vector3<f64>,
    /// Lower and upper ball joints.
    lb: Point3<f64>,
    ub: Point3<f64>,
    /// Tie rod inner (on the body) and outer (on the knuckle) points.
    ti: Point3<f64>,
    to: Point3<f64>,
    /// Wheel centre and radius.
    wc: Point3<f64>,
    radius: f64,
}

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

/// Arms inclined in plan view (anti-dive/anti-squat sweep of the axes) and
/// side view, the upper one more than the lower.
fn inclined() -> Corner {
    Corner {
        lp: p(0.05, 0.30, 0.15),
        lu: Vector3::new(1.0, 0.08, 0.06).normalize(),
        up: p(-0.02, 0.40, 0.45),
        uu: Vector3::new(1.0, -0.12, 0.15).normalize(),
        lb: p(0.01, 0.70, 0.13),
        ub: p(-0.015, 0.64, 0.47),
        ti: p(-0.15, 0.36, 0.25),
        to: p(-0.15, 0.68, 0.25),
        wc: p(0.0, 0.75, 0.32),
        radius: 0.32,
    }
}

/// Pivot axes parallel to x, ball joints at x = 0: a planar mechanism.
fn planar() -> Corner {
    Corner {
        lp: p(0.0, 0.35, 0.15),
        lu: Vector3::x(),
        up: p(0.0, 0.42, 0.45),
        uu: Vector3::x(),
        lb: p(0.0, 0.70, 0.13),
        ub: p(0.0, 0.65, 0.48),
        ti: p(-0.15, 0.38, 0.25),
        to: p(-0.15, 0.69, 0.25),
        wc: p(0.0, 0.75, 0.32),
        radius: 0.32,
    }
}

/// Parallel equal arms, horizontal: a parallelogram.
fn parallel() -> Corner {
    Corner {
        lp: p(0.0, 0.30, 0.15),
        lu: Vector3::x(),
        up: p(0.0, 0.30, 0.45),
        uu: Vector3::x(),
        lb: p(0.0, 0.70, 0.15),
        ub: p(0.0, 0.70, 0.45),
        ti: p(-0.15, 0.30, 0.30),
        to: p(-0.15, 0.70, 0.30),
        wc: p(0.0, 0.75, 0.30),
        radius: 0.30,
    }
}

fn mirror(v: Point3<f64>) -> Point3<f64> {
    p(v.x, -v.y, v.z)
}

fn mirror_v(v: Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, v.z)
}

/// Both corners; `slide[k]` moves pivot k's `at` point along its axis
/// (lower left, upper left, lower right, upper right).
fn vehicle(c: &Corner, slide: [f64; 4]) -> LinkageSpec {
    let mut bodies = Vec::new();
    let mut joints = Vec::new();
    let mut wheels = Vec::new();
    for (k, side) in ["l", "r"].iter().enumerate() {
        let m = |v: Point3<f64>| if k == 0 { v } else { mirror(v) };
        let mv = |v: Vector3<f64>| if k == 0 { v } else { mirror_v(v) };
        let n = |s: &str| format!("{s}_{side}");
        for b in ["lca", "uca", "knuckle", "tierod"] {
            bodies.push(n(b));
        }
        let j = |name: &str, kind, a: &str, b: &str, at, axis: Option<Vector3<f64>>| JointSpec {
            name: n(name),
            kind,
            bodies: [a.to_string(), b.to_string()],
            at,
            axis: axis.map(Unit::new_normalize),
            axis2: None,
        };
        let (lu, uu) = (mv(c.lu), mv(c.uu));
        joints.push(j(
            "lca_pivot",
            JointKind::Revolute,
            "body",
            &n("lca"),
            m(c.lp) + lu * slide[2 * k],
            Some(lu),
        ));
        joints.push(j(
            "uca_pivot",
            JointKind::Revolute,
            "body",
            &n("uca"),
            m(c.up) + uu * slide[2 * k + 1],
            Some(uu),
        ));
        joints.push(j(
            "lower_ball",
            JointKind::Spherical,
            &n("lca"),
            &n("knuckle"),
            m(c.lb),
            None,
        ));
        joints.push(j(
            "upper_ball",
            JointKind::Spherical,
            &n("uca"),
            &n("knuckle"),
            m(c.ub),
            None,
        ));
        joints.push(j(
            "tie_in",
            JointKind::Spherical,
            "body",
            &n("tierod"),
            m(c.ti),
            None,
        ));
        joints.push(j(
            "tie_out",
            JointKind::Spherical,
            &n("tierod"),
            &n("knuckle"),
            m(c.to),
            None,
        ));
        wheels.push(WheelSpec {
            name: n("wheel"),
            body: n("knuckle"),
            center: m(c.wc),
            spin_axis: Unit::new_normalize(Vector3::new(0.0, if k == 0 { 1.0 } else { -1.0 }, 0.0)),
            radius_m: c.radius,
            crown_radius_m: 0.0,
        });
    }
    LinkageSpec {
        ground: "body".into(),
        bodies,
        joints,
        wheels,
        markers: Vec::new(),
    }
}

fn travel_input(l: &Linkage, t: [f64; 2]) -> PoseInput {
    PoseInput {
        drivers: l
            .wheels
            .iter()
            .zip(t)
            .map(|(w, t)| Driver::PointHeight {
                body: w.body,
                point: w.center,
                z_m: w.center.z + t,
            })
            .collect(),
    }
}

fn solved(l: &Linkage, t: [f64; 2]) -> (PoseInput, Pose) {
    let inp = travel_input(l, t);
    let s = solve_pose(
        l,
        &inp,
        &Pose::design(l),
        &SolverParams {
            tolerance: 1e-13,
            ..Default::default()
        },
        "test",
    )
    .unwrap();
    (inp, s.pose)
}

/// The left corner's front-view instant centre by hand: the common line of
/// the two arm planes (direction n₁ × n₂, a point from three plane
/// equations), pierced by the plane x = x_wheel.
fn ic_by_planes(c: &Corner) -> Vector2<f64> {
    let n1 = c.lu.cross(&(c.lb - c.lp));
    let n2 = c.uu.cross(&(c.ub - c.up));
    let d = n1.cross(&n2);
    let a = nalgebra::Matrix3::from_rows(&[n1.transpose(), n2.transpose(), d.transpose()]);
    let b = Vector3::new(
        n1.dot(&c.lp.coords),
        n2.dot(&c.up.coords),
        d.dot(&c.lp.coords),
    );
    let x0 = a.lu().solve(&b).unwrap();
    let t = (c.wc.x - x0.x) / d.x;
    let q = x0 + d * t;
    Vector2::new(q.y, q.z)
}

fn left_ic(l: &Linkage, pose: &Pose) -> FrontViewPoint {
    carrier_instant_centre(l, pose, l.wheels[0].body).unwrap().0
}

fn finite(f: FrontViewPoint) -> Vector2<f64> {
    match f {
        FrontViewPoint::Finite(p) => p,
        FrontViewPoint::AtInfinity(d) => panic!("at infinity, direction {d:?}"),
    }
}

#[test]
fn instant_centre_of_inclined_arms_is_where_the_arm_planes_meet() {
    let c = inclined();
    let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
    let (_, pose) = solved(&l, [0.0, 0.0]);
    let ic = finite(left_ic(&l, &pose));
    let hand = ic_by_planes(&c);
    assert!((ic - hand).norm() < 1e-9, "{ic:?} vs {hand:?}");
    // The former construction (pivot `at` point to ball, projected) is off
    // by far more than any tolerance on this set.
    let old = intersect(
        Vector2::new(c.lp.y, c.lp.z),
        Vector2::new(c.lb.y, c.lb.z),
        Vector2::new(c.up.y, c.up.z),
        Vector2::new(c.ub.y, c.ub.z),
    );
    assert!((finite(old) - hand).norm() > 0.05, "{old:?} vs {hand:?}");
}

#[test]
fn geometric_roll_centre_by_hand_from_the_planes() {
    let c = inclined();
    let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
    let (inp, pose) = solved(&l, [0.0, 0.0]);
    let rc = roll_centres(&l, &inp, &pose, [WheelId(0), WheelId(1)], [0, 1]);
    // Left contact under the wheel centre (no camber, thin disc); the right
    // corner mirrors the left, so the roll centre is on the centreline where
    // the left contact's line through its instant centre crosses y = 0.
    let g = wheel_geometry(&l, &pose, WheelId(0));
    let (yc, zc) = (g.contact_m.y, g.contact_m.z);
    assert!((yc - c.wc.y).abs() < 1e-12 && zc.abs() < 1e-12);
    let ic = ic_by_planes(&c);
    let z_hand = zc + (0.0 - yc) * (ic.y - zc) / (ic.x - yc);
    let geo = finite(rc.geometric.unwrap());
    assert!(
        geo.x.abs() < 1e-9 && (geo.y - z_hand).abs() < 1e-9,
        "{geo:?} vs z {z_hand}"
    );
}

/// Solves the vehicle with the road rolled by φ about the x-parallel axis
/// through `r` (as seen from the body) and both wheels on it; returns the
/// sideways slip of each contact along that road: the carrier's material
/// point at the design contact against the road's material point there.
fn slip(l: &Linkage, r: Vector2<f64>, phi: f64) -> [f64; 2] {
    let rot = |v: Vector2<f64>| {
        let (s, co) = phi.sin_cos();
        Vector2::new(co * v.x - s * v.y, s * v.x + co * v.y)
    };
    // The road z = 0 turned by φ about R: normal (−sin φ, cos φ) in (y, z),
    // through the image of R's foot (R_y, 0), so n · X = n · R − R_z.
    let normal = Vector2::new(-phi.sin(), phi.cos());
    let offset = normal.dot(&r) - r.y;
    let n3 = Unit::new_normalize(Vector3::new(0.0, normal.x, normal.y));
    let design = Pose::design(l);
    let contacts: Vec<Point3<f64>> = (0..2)
        .map(|i| wheel_geometry(l, &design, WheelId(i)).contact_m)
        .collect();
    let inp = PoseInput {
        drivers: (0..2)
            .map(|i| Driver::WheelOnPlane {
                wheel: WheelId(i),
                normal: n3,
                offset_m: offset,
            })
            .collect(),
    };
    let s = solve_pose(
        l,
        &inp,
        &design,
        &SolverParams {
            tolerance: 1e-14,
            ..Default::default()
        },
        "rolled",
    )
    .unwrap();
    let lateral = Vector2::new(phi.cos(), phi.sin());
    let mut out = [0.0; 2];
    for i in 0..2 {
        let c = contacts[i];
        let moved = s.pose.body(l.wheels[i].body).point(&c);
        let road = rot(Vector2::new(c.y, c.z) - r) + r;
        out[i] = (Vector2::new(moved.y, moved.z) - road).dot(&lateral);
    }
    out
}

#[test]
fn kinematic_roll_centre_is_where_a_finite_roll_does_not_slide_the_contacts() {
    for c in [inclined(), planar()] {
        let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
        let (inp, pose) = solved(&l, [0.0, 0.0]);
        let rc = roll_centres(&l, &inp, &pose, [WheelId(0), WheelId(1)], [0, 1]);
        let k = rc.kinematic.unwrap();
        assert!(k.x.abs() < 1e-9, "{k:?}");
        // Central differences of the slip over ± φ: its rate, zero about the
        // kinematic roll centre; about a point 1 mm higher it is ~1 mm/rad.
        let h = 1e-4;
        let rate = |r: Vector2<f64>| {
            let (a, b) = (slip(&l, r, h), slip(&l, r, -h));
            [(a[0] - b[0]) / (2.0 * h), (a[1] - b[1]) / (2.0 * h)]
        };
        let at = rate(k);
        assert!(
            at[0].abs() < 1e-7 && at[1].abs() < 1e-7,
            "{at:?} about {k:?}"
        );
        let off = rate(k + Vector2::new(0.0, 1e-3));
        assert!(off[0].abs() > 5e-4, "{off:?}");
    }
}

#[test]
fn planar_mechanism_kinematic_and_geometric_roll_centres_agree() {
    let c = planar();
    let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
    // At the design position the knuckle's motion is planar: Kennedy's
    // construction is exact. Off it the tie rod (behind the kingpin) steers
    // the wheel a little (bump steer), the contact then moves out of the
    // front-view plane and the two centres part by microns.
    for (t, tol) in [
        ([0.0, 0.0], 1e-9),
        ([0.02, 0.02], 1e-5),
        ([-0.03, -0.03], 1e-5),
    ] {
        let (inp, pose) = solved(&l, t);
        let rc = roll_centres(&l, &inp, &pose, [WheelId(0), WheelId(1)], [0, 1]);
        let (g, k) = (finite(rc.geometric.unwrap()), rc.kinematic.unwrap());
        assert!(
            (g - k).norm() < tol,
            "travel {t:?}: geometric {g:?}, kinematic {k:?}"
        );
    }
}

#[test]
fn parallel_equal_arms_roll_about_the_ground_with_the_centre_at_infinity() {
    let c = parallel();
    let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
    let (inp, pose) = solved(&l, [0.0, 0.0]);
    let ic = left_ic(&l, &pose);
    assert!(
        matches!(ic, FrontViewPoint::AtInfinity(d) if d.y.abs() < 1e-12),
        "{ic:?}"
    );
    let rc = roll_centres(&l, &inp, &pose, [WheelId(0), WheelId(1)], [0, 1]);
    let g = finite(rc.geometric.unwrap());
    let k = rc.kinematic.unwrap();
    assert!(g.norm() < 1e-12, "{g:?}");
    assert!(k.norm() < 1e-12, "{k:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// The same mechanism written with other `at` points along the same
    /// pivot axes: same instant centres, same roll centres.
    #[test]
    fn sliding_pivot_points_along_their_axes_changes_nothing(
        s in prop::array::uniform4(-0.4f64..0.4),
        t in -0.03f64..0.03,
    ) {
        let c = inclined();
        let l0 = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
        let l1 = Linkage::new(&vehicle(&c, s)).unwrap();
        let (i0, p0) = solved(&l0, [t, -0.5 * t]);
        let (i1, p1) = solved(&l1, [t, -0.5 * t]);
        for w in 0..2 {
            let a = finite(carrier_instant_centre(&l0, &p0, l0.wheels[w].body).unwrap().0);
            let b = finite(carrier_instant_centre(&l1, &p1, l1.wheels[w].body).unwrap().0);
            prop_assert!((a - b).norm() < 1e-8 * a.norm().max(1.0), "{a:?} {b:?}");
        }
        let r0 = roll_centres(&l0, &i0, &p0, [WheelId(0), WheelId(1)], [0, 1]);
        let r1 = roll_centres(&l1, &i1, &p1, [WheelId(0), WheelId(1)], [0, 1]);
        let (g0, g1) = (finite(r0.geometric.unwrap()), finite(r1.geometric.unwrap()));
        prop_assert!((g0 - g1).norm() < 1e-8 * g0.norm().max(1.0), "{g0:?} {g1:?}");
        let (k0, k1) = (r0.kinematic.unwrap(), r1.kinematic.unwrap());
        prop_assert!((k0 - k1).norm() < 1e-8 * k0.norm().max(1.0), "{k0:?} {k1:?}");
    }
}

fn wheel_at(contact: (f64, f64), steer_deg: f64) -> WheelGeometry {
    let c = p(contact.0, contact.1, 0.0);
    WheelGeometry {
        center_m: c + Vector3::z() * 0.3,
        contact_m: c,
        steer_rad: steer_deg.to_radians(),
        toe_rad: 0.0,
        camber_rad: 0.0,
        axis: None,
        caster_rad: 0.0,
        kpi_rad: 0.0,
        ground_trail_m: 0.0,
        mechanical_trail_m: 0.0,
        scrub_radius_m: 0.0,
        kingpin_offset_m: 0.0,
        hub_trail_m: 0.0,
    }
}

#[test]
fn turning_radii_about_the_rear_axle_line() {
    // Wheelbase 2 m, track 1.2 m, rear contact on the centreline; the outer
    // (right) wheel steered 30° left: its lateral line meets the rear-axle
    // line 2 / tan 30° − 0.6 m left of the centreline.
    let (wb, half) = (2.0, 0.6);
    let left = wheel_at((wb, half), 40.0);
    let right = wheel_at((wb, -half), 30.0);
    let a = ackermann(&left, &right, Vector2::new(0.0, 0.0)).unwrap();
    let t = 30f64.to_radians().tan();
    let yc = wb / t - half;
    assert!(
        (a.centre_m - Vector2::new(0.0, yc)).norm() < 1e-12,
        "{:?}",
        a.centre_m
    );
    assert!((a.rear_centre_radius_m - yc).abs() < 1e-12);
    assert!((a.outer_radius_m - wb / 30f64.to_radians().sin()).abs() < 1e-12);
    // The outer front contact is the farthest of the three.
    assert!((a.kerb_to_kerb_diameter_m - 2.0 * a.outer_radius_m).abs() < 1e-12);
    assert!(a.rear_centre_radius_m < a.outer_radius_m);
}

#[test]
fn a_step_too_long_for_newton_is_subdivided() {
    let c = planar();
    let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
    // A branch guard of 0.05 rad refuses the 60 mm step in one solve (the
    // arms turn ~0.17 rad) but not in short steps.
    let params = SolverParams {
        max_branch_jump_rad: 0.05,
        ..Default::default()
    };
    let far = travel_input(&l, [0.06, 0.06]);
    let direct = solve_pose(&l, &far, &Pose::design(&l), &params, "direct");
    assert!(
        matches!(direct, Err(SolveError::WrongBranch { .. })),
        "{direct:?}"
    );
    let inputs = [travel_input(&l, [0.0, 0.0]), far.clone()];
    let r = sweep(&l, &inputs, &params, &|i| format!("pose {i}"));
    let s = r[1].as_ref().expect("subdivided");
    let fine: Vec<PoseInput> = (0..=60)
        .map(|i| travel_input(&l, [0.001 * i as f64; 2]))
        .collect();
    let reference = sweep(&l, &fine, &SolverParams::default(), &|i| {
        format!("fine {i}")
    });
    let want = &reference[60].as_ref().unwrap().pose;
    for (a, b) in s.pose.bodies.iter().zip(&want.bodies) {
        assert!((a.translation - b.translation).norm() < 1e-9);
        assert!((a.rotation - b.rotation).norm() < 1e-9);
    }
    // Interpolated inputs are straight lines of driver values.
    let half = interpolate_input(&inputs[0], &far, 0.5).unwrap();
    assert_eq!(half, travel_input(&l, [0.03, 0.03]));
}

/// The left corner's side-view instant centre by hand: the arm planes'
/// common line pierced by the plane y = y_wheel.
fn side_ic_by_planes(c: &Corner) -> Vector2<f64> {
    let n1 = c.lu.cross(&(c.lb - c.lp));
    let n2 = c.uu.cross(&(c.ub - c.up));
    let d = n1.cross(&n2);
    let a = nalgebra::Matrix3::from_rows(&[n1.transpose(), n2.transpose(), d.transpose()]);
    let b = Vector3::new(
        n1.dot(&c.lp.coords),
        n2.dot(&c.up.coords),
        d.dot(&c.lp.coords),
    );
    let x0 = a.lu().solve(&b).unwrap();
    let t = (c.wc.y - x0.y) / d.y;
    let q = x0 + d * t;
    Vector2::new(q.x, q.z)
}

#[test]
fn side_view_instant_centre_of_inclined_arms_and_of_a_swing_arm() {
    let c = inclined();
    let l = Linkage::new(&vehicle(&c, [0.0; 4])).unwrap();
    let (_, pose) = solved(&l, [0.0, 0.0]);
    let sv = finite(side_view_instant_centre(&l, &pose, l.wheels[0].body).unwrap());
    let hand = side_ic_by_planes(&c);
    assert!(
        (sv - hand).norm() < 1e-9 * hand.norm().max(1.0),
        "{sv:?} vs {hand:?}"
    );
    // Arms with x-parallel axes: parallel in side view, centre at infinity.
    let lp = Linkage::new(&vehicle(&planar(), [0.0; 4])).unwrap();
    let (_, pp) = solved(&lp, [0.0, 0.0]);
    assert!(matches!(
        side_view_instant_centre(&lp, &pp, lp.wheels[0].body),
        Some(FrontViewPoint::AtInfinity(_))
    ));
    // A trailing swing arm pivoted about y at (−0.5, 0.35): that point.
    let spec = LinkageSpec {
        ground: "body".into(),
        bodies: vec!["arm".into()],
        joints: vec![JointSpec {
            name: "pivot".into(),
            kind: JointKind::Revolute,
            bodies: ["body".into(), "arm".into()],
            at: p(-0.5, 0.1, 0.35),
            axis: Some(Unit::new_normalize(Vector3::y())),
            axis2: None,
        }],
        wheels: vec![WheelSpec {
            name: "rear".into(),
            body: "arm".into(),
            center: p(0.0, 0.0, 0.3),
            spin_axis: Unit::new_normalize(Vector3::y()),
            radius_m: 0.3,
            crown_radius_m: 0.0,
        }],
        ..Default::default()
    };
    let l = Linkage::new(&spec).unwrap();
    let sv = finite(side_view_instant_centre(&l, &Pose::design(&l), l.wheels[0].body).unwrap());
    assert!((sv - Vector2::new(-0.5, 0.35)).norm() < 1e-15, "{sv:?}");
}

#[test]
fn a_parallelogram_rolls_its_wheels_with_the_body() {
    // Parallel equal arms: the knuckles translate relative to the body, so
    // each wheel's inclination to the road changes by ∓ the body roll.
    let l = Linkage::new(&vehicle(&parallel(), [0.0; 4])).unwrap();
    let (inp, pose) = solved(&l, [0.0, 0.0]);
    let r = roll_rates(
        &l,
        &inp,
        &pose,
        [WheelId(0), WheelId(1)],
        [0, 1],
        1e-3,
        &SolverParams {
            tolerance: 1e-13,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        (r[0].1 + 1.0).abs() < 1e-6 && (r[1].1 - 1.0).abs() < 1e-6,
        "{r:?}"
    );
    assert!(r[0].0.abs() < 1e-6 && r[1].0.abs() < 1e-6, "{r:?}");
}

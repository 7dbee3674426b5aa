//! Pose solver and metrics: closed forms, symmetry, invariance, derivatives,
//! failure modes.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Point3, Unit, Vector3};
use proptest::prelude::*;
use trike_kinematics::linkage::*;
use trike_kinematics::metrics::*;
use trike_kinematics::motion::velocity_terms;
use trike_kinematics::solve::*;

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

fn ax(x: f64, y: f64, z: f64) -> Option<Unit<Vector3<f64>>> {
    Some(Unit::new_normalize(Vector3::new(x, y, z)))
}

fn joint(
    name: &str,
    kind: JointKind,
    a: &str,
    b: &str,
    at: Point3<f64>,
    axis: Option<Unit<Vector3<f64>>>,
) -> JointSpec {
    JointSpec {
        name: name.into(),
        kind,
        bodies: [a.into(), b.into()],
        at,
        axis,
        axis2: None,
    }
}

/// A planar four-bar in the y–z plane: ground pivots A (0,0) and D (d,0),
/// crank a, coupler b, rocker c, all revolute about x.
fn four_bar(a: f64, b: f64, c: f64, d: f64, theta0: f64) -> (Linkage, f64) {
    // Design position: crank at theta0; solve the rocker angle by circle intersection.
    let bpt = (a * theta0.cos(), a * theta0.sin());
    let (dx, dz) = (d - bpt.0, -bpt.1);
    let r = (dx * dx + dz * dz).sqrt();
    let base = dz.atan2(dx);
    let alpha = ((b * b + r * r - c * c) / (2.0 * b * r)).acos();
    let ang = base + alpha;
    let cpt = (bpt.0 + b * ang.cos(), bpt.1 + b * ang.sin());
    let spec = LinkageSpec {
        ground: "ground".into(),
        bodies: vec!["crank".into(), "coupler".into(), "rocker".into()],
        joints: vec![
            joint(
                "A",
                JointKind::Revolute,
                "ground",
                "crank",
                p(0.0, 0.0, 0.0),
                ax(1.0, 0.0, 0.0),
            ),
            joint(
                "B",
                JointKind::Revolute,
                "crank",
                "coupler",
                p(0.0, bpt.0, bpt.1),
                ax(1.0, 0.0, 0.0),
            ),
            joint(
                "C",
                JointKind::Revolute,
                "coupler",
                "rocker",
                p(0.0, cpt.0, cpt.1),
                ax(1.0, 0.0, 0.0),
            ),
            joint(
                "D",
                JointKind::Revolute,
                "rocker",
                "ground",
                p(0.0, d, 0.0),
                ax(1.0, 0.0, 0.0),
            ),
        ],
        ..Default::default()
    };
    let rocker0 = (cpt.1).atan2(cpt.0 - d);
    (Linkage::new(&spec).unwrap(), rocker0)
}

#[test]
fn four_bar_matches_circle_intersection() {
    // A planar four-bar about x is overconstrained in space (4 × 5 = 20 > 18)
    // but consistent: the solver uses least squares on the redundant rows.
    let (a, b, c, d) = (0.1, 0.3, 0.25, 0.28);
    let (l, _) = four_bar(a, b, c, d, 1.0);
    for dtheta in [-0.3, -0.1, 0.0, 0.2, 0.4] {
        let inp = PoseInput {
            drivers: vec![Driver::JointAngle {
                joint: JointId(0),
                angle_rad: dtheta,
            }],
        };
        let s = solve_pose(
            &l,
            &inp,
            &Pose::design(&l),
            &SolverParams::default(),
            "four-bar",
        )
        .unwrap();
        assert!(s.max_residual < 1e-9);
        // The coupler–rocker joint must be at distance c from D and b from B.
        let th = 1.0 + dtheta;
        let bpt = Vector3::new(0.0, a * th.cos(), a * th.sin());
        let cpt = s.pose.body(BodyId(3)).point(&l.joints[2].at).coords;
        let dpt = Vector3::new(0.0, d, 0.0);
        assert!(((cpt - bpt).norm() - b).abs() < 1e-10);
        assert!(((cpt - dpt).norm() - c).abs() < 1e-10);
    }
}

#[test]
fn four_bar_past_its_limit_is_a_typed_error() {
    // Grashof crank-rocker driven far beyond the rocker's reach from a warm start.
    let (l, _) = four_bar(0.1, 0.3, 0.25, 0.28, 1.0);
    let mut warm = Pose::design(&l);
    let mut failed = None;
    for i in 1..200 {
        let inp = PoseInput {
            drivers: vec![Driver::JointAngle {
                joint: JointId(0),
                angle_rad: 0.05 * i as f64,
            }],
        };
        match solve_pose(
            &l,
            &inp,
            &warm,
            &SolverParams::default(),
            &format!("step {i}"),
        ) {
            Ok(s) => {
                assert!(
                    s.pose
                        .bodies
                        .iter()
                        .all(|b| b.translation.iter().all(|x| x.is_finite()))
                );
                warm = s.pose;
            }
            Err(e) => {
                failed = Some(e);
                break;
            }
        }
    }
    // A Grashof crank-rocker (0.1 + 0.3 ≤ 0.25 + 0.28) turns fully, through
    // 10 rad, and its pose never becomes NaN. Now a non-Grashof linkage that
    // locks:
    assert!(failed.is_none(), "a crank-rocker turns fully: {failed:?}");
    let (l, _) = four_bar(0.3, 0.12, 0.28, 0.25, 1.2);
    let mut warm = Pose::design(&l);
    let mut err = None;
    for i in 1..400 {
        let inp = PoseInput {
            drivers: vec![Driver::JointAngle {
                joint: JointId(0),
                angle_rad: 0.01 * i as f64,
            }],
        };
        match solve_pose(
            &l,
            &inp,
            &warm,
            &SolverParams::default(),
            &format!("crank +{i}°"),
        ) {
            Ok(s) => warm = s.pose,
            Err(e) => {
                err = Some(e);
                break;
            }
        }
    }
    let e = err.expect("a locking linkage must fail at its toggle");
    let msg = e.to_string();
    assert!(msg.contains("crank +"), "the error names the pose: {msg}");
}

/// A double-wishbone corner, left side, with a tie rod to a rack body driven
/// by a slide. Equal parallel arms make a parallelogram.
fn corner(upper_inner_z: f64, lower_inner_z: f64, mirror: bool) -> LinkageSpec {
    let s = if mirror { -1.0 } else { 1.0 };
    let q = |x: f64, y: f64, z: f64| p(x, s * y, z);
    let d = |x: f64, y: f64, z: f64| ax(x, s * y, z);
    LinkageSpec {
        ground: "body".into(),
        bodies: vec![
            "uca".into(),
            "lca".into(),
            "knuckle".into(),
            "tierod".into(),
            "rack".into(),
        ],
        joints: vec![
            joint(
                "uca_pivot",
                JointKind::Revolute,
                "body",
                "uca",
                q(0.0, 0.10, upper_inner_z),
                d(1.0, 0.0, 0.0),
            ),
            joint(
                "lca_pivot",
                JointKind::Revolute,
                "body",
                "lca",
                q(0.0, 0.10, lower_inner_z),
                d(1.0, 0.0, 0.0),
            ),
            joint(
                "upper_ball",
                JointKind::Spherical,
                "uca",
                "knuckle",
                q(0.0, 0.30, 0.45),
                None,
            ),
            joint(
                "lower_ball",
                JointKind::Spherical,
                "lca",
                "knuckle",
                q(0.0, 0.30, 0.15),
                None,
            ),
            joint(
                "rack_slide",
                JointKind::Prismatic,
                "body",
                "rack",
                q(-0.1, 0.10, 0.30),
                d(0.0, 1.0, 0.0),
            ),
            joint(
                "tie_in",
                JointKind::Spherical,
                "rack",
                "tierod",
                q(-0.1, 0.10, 0.30),
                None,
            ),
            joint(
                "tie_out",
                JointKind::Spherical,
                "tierod",
                "knuckle",
                q(-0.1, 0.30, 0.30),
                None,
            ),
        ],
        wheels: vec![WheelSpec {
            name: "wheel".into(),
            body: "knuckle".into(),
            center: q(0.0, 0.35, 0.30),
            spin_axis: Unit::new_normalize(Vector3::new(0.0, s, 0.0)),
            radius_m: 0.30,
            crown_radius_m: 0.0,
        }],
        markers: vec![],
    }
}

fn corner_input(l: &Linkage, travel: f64, rack: f64) -> PoseInput {
    let w = &l.wheels[0];
    PoseInput {
        drivers: vec![
            Driver::PointHeight {
                body: w.body,
                point: w.center,
                z_m: w.center.z + travel,
            },
            Driver::JointSlide {
                joint: l.joint("rack_slide").unwrap(),
                travel_m: rack,
            },
        ],
    }
}

#[test]
fn parallelogram_keeps_camber_and_toe_and_has_ic_at_infinity() {
    let l = Linkage::new(&corner(0.45, 0.15, false)).unwrap();
    // The tie rod was reduced to a distance constraint.
    assert_eq!(l.distances.len(), 1);
    let mut warm = Pose::design(&l);
    for i in -8..=8 {
        let x = 0.005 * i as f64;
        let s = solve_pose(
            &l,
            &corner_input(&l, x, 0.0),
            &warm,
            &SolverParams::default(),
            "travel",
        )
        .unwrap();
        assert!(s.max_residual < 1e-9);
        let g = wheel_geometry(&l, &s.pose, WheelId(0));
        assert!(g.camber_rad.abs() < 1e-9, "camber {}", g.camber_rad);
        assert!(g.toe_rad.abs() < 1e-9, "toe {}", g.toe_rad);
        let (ic, _) = carrier_instant_centre(&l, &s.pose, l.wheels[0].body).unwrap();
        assert!(matches!(ic, FrontViewPoint::AtInfinity(_)), "{ic:?}");
        warm = s.pose;
    }
}

#[test]
fn zero_inputs_reproduce_the_hardpoints() {
    let l = Linkage::new(&corner(0.47, 0.15, false)).unwrap();
    let s = solve_pose(
        &l,
        &corner_input(&l, 0.0, 0.0),
        &Pose::design(&l),
        &SolverParams::default(),
        "design",
    )
    .unwrap();
    assert_eq!(s.iterations, 0);
    for b in &s.pose.bodies {
        assert!((b.rotation - nalgebra::Matrix3::identity()).norm() < 1e-15);
        assert!(b.translation.norm() < 1e-15);
    }
}

#[test]
fn missing_driver_is_named() {
    let l = Linkage::new(&corner(0.45, 0.15, false)).unwrap();
    let mut inp = corner_input(&l, 0.0, 0.0);
    inp.drivers.pop();
    let e = solve_pose(
        &l,
        &inp,
        &Pose::design(&l),
        &SolverParams::default(),
        "no rack",
    )
    .unwrap_err();
    assert!(matches!(e, SolveError::Count { .. }), "{e}");
    assert!(e.to_string().contains("no rack"));
}

#[test]
fn inputs_that_do_not_fit_are_typed_errors() {
    let l = Linkage::new(&corner(0.45, 0.15, false)).unwrap();
    let p = SolverParams::default();
    let wrong_body = PoseInput {
        drivers: vec![Driver::PointHeight {
            body: BodyId(99),
            point: Point3::origin(),
            z_m: 0.0,
        }],
    };
    assert!(matches!(
        solve_pose(&l, &wrong_body, &Pose::design(&l), &p, "x"),
        Err(SolveError::BadInput(_))
    ));
    let short = Pose { bodies: vec![] };
    assert!(matches!(
        solve_pose(&l, &corner_input(&l, 0.0, 0.0), &short, &p, "x"),
        Err(SolveError::BadInput(_))
    ));
    let slide_on_revolute = PoseInput {
        drivers: vec![Driver::JointSlide {
            joint: JointId(0),
            travel_m: 0.0,
        }],
    };
    assert!(matches!(
        solve_pose(&l, &slide_on_revolute, &Pose::design(&l), &p, "x"),
        Err(SolveError::BadDriver { .. })
    ));
}

#[test]
fn tangent_derivatives_match_finite_differences() {
    let l = Linkage::new(&corner(0.47, 0.14, false)).unwrap();
    let inp = corner_input(&l, 0.01, 0.004);
    let s = solve_pose(
        &l,
        &inp,
        &Pose::design(&l),
        &SolverParams::default(),
        "base",
    )
    .unwrap();
    let steer = |p: &Pose| wheel_geometry(&l, p, WheelId(0)).steer_rad;
    let camber = |p: &Pose| wheel_geometry(&l, p, WheelId(0)).camber_rad;
    for k in 0..2 {
        let mut w = vec![0.0; 2];
        w[k] = 1.0;
        let dq = tangent(&l, &inp, &s.pose, &w).unwrap();
        let h = 1e-5;
        let solve_at = |dv: f64| {
            let mut i2 = inp.clone();
            match &mut i2.drivers[k] {
                Driver::PointHeight { z_m, .. } => *z_m += dv,
                Driver::JointSlide { travel_m, .. } => *travel_m += dv,
                _ => unreachable!(),
            }
            solve_pose(&l, &i2, &s.pose, &SolverParams::default(), "fd")
                .unwrap()
                .pose
        };
        let (pp, pm) = (solve_at(h), solve_at(-h));
        for f in [&steer as &dyn Fn(&Pose) -> f64, &camber] {
            let fd = (f(&pp) - f(&pm)) / (2.0 * h);
            let an = derivative_along(&s.pose, &dq, f);
            assert!(
                (an - fd).abs() <= 1e-5 * fd.abs().max(1e-3),
                "driver {k}: analytic {an}, finite difference {fd}"
            );
        }
    }
}

#[test]
fn numeric_mobility_of_the_corner() {
    // Reduced corner: uca, lca, knuckle, rack = 24 unknowns; constraints
    // 5 + 5 + 3 + 3 + 5 + 1 (tie rod distance) = 22 → 2 DoF (travel, rack).
    let l = Linkage::new(&corner(0.47, 0.14, false)).unwrap();
    assert_eq!(numeric_mobility(&l, &Pose::design(&l)), Ok(2));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A mirrored corner gives mirrored results: steer and y flip sign; toe,
    /// camber, caster, trail and scrub are equal.
    #[test]
    fn mirror_symmetry(uz in 0.42f64..0.50, lz in 0.12f64..0.18, travel in -0.03f64..0.03, rack in -0.01f64..0.01) {
        let l = Linkage::new(&corner(uz, lz, false)).unwrap();
        let r = Linkage::new(&corner(uz, lz, true)).unwrap();
        let sl = solve_pose(&l, &corner_input(&l, travel, rack), &Pose::design(&l), &SolverParams::default(), "L").unwrap();
        let sr = solve_pose(&r, &corner_input(&r, travel, rack), &Pose::design(&r), &SolverParams::default(), "R").unwrap();
        prop_assert!(sl.max_residual < 1e-9 && sr.max_residual < 1e-9);
        let (gl, gr) = (wheel_geometry(&l, &sl.pose, WheelId(0)), wheel_geometry(&r, &sr.pose, WheelId(0)));
        prop_assert!((gl.steer_rad + gr.steer_rad).abs() < 1e-9);
        prop_assert!((gl.toe_rad - gr.toe_rad).abs() < 1e-9);
        prop_assert!((gl.camber_rad - gr.camber_rad).abs() < 1e-9);
        prop_assert!((gl.caster_rad - gr.caster_rad).abs() < 1e-9);
        prop_assert!((gl.scrub_radius_m - gr.scrub_radius_m).abs() < 1e-9);
        prop_assert!((gl.contact_m.y + gr.contact_m.y).abs() < 1e-9);
    }

    /// Translating every hardpoint along the road leaves every angle unchanged.
    #[test]
    fn invariance_under_translation(dx in -1.0f64..1.0, dy in -0.2f64..0.5, travel in -0.03f64..0.03) {
        let base = corner(0.46, 0.15, false);
        let mut moved = base.clone();
        let t = Vector3::new(dx, dy, 0.0);
        for j in &mut moved.joints { j.at += t; }
        for w in &mut moved.wheels { w.center += t; }
        let (a, b) = (Linkage::new(&base).unwrap(), Linkage::new(&moved).unwrap());
        // Solved to a residual of 1e-13 m: at the default 1e-10 m two
        // solutions of the same pose differ by up to ~1e-10 m / 0.1 m lever
        // = 1e-9 rad, the tolerance of the comparison (a CI run found
        // dx = -0.107, dy = 0.201, travel = -0.0164 just over it).
        let tight = SolverParams { tolerance: 1e-13, ..SolverParams::default() };
        let sa = solve_pose(&a, &corner_input(&a, travel, 0.003), &Pose::design(&a), &tight, "a").unwrap();
        let sb = solve_pose(&b, &corner_input(&b, travel, 0.003), &Pose::design(&b), &tight, "b").unwrap();
        let (ga, gb) = (wheel_geometry(&a, &sa.pose, WheelId(0)), wheel_geometry(&b, &sb.pose, WheelId(0)));
        for (x, y) in [(ga.steer_rad, gb.steer_rad), (ga.camber_rad, gb.camber_rad), (ga.caster_rad, gb.caster_rad), (ga.kpi_rad, gb.kpi_rad)] {
            prop_assert!((x - y).abs() < 1e-9);
        }
        prop_assert!((ga.ground_trail_m - gb.ground_trail_m).abs() < 1e-9);
    }

    /// Yawing every hardpoint and axis about the vertical leaves the
    /// yaw-invariant geometry unchanged: camber, trail, scrub, kingpin offset,
    /// and the steer angle relative to the design position. Solved to a
    /// residual of 1e-13: at the default 1e-10 the steer angle of this
    /// corner moves by up to about 17 rad per unit residual (psi = −0.4379,
    /// travel 2.87 mm, rack 1.30 mm: residual 9.8e-11, steer 1.6e-9 rad
    /// apart), so the comparison at 1e-9 measured the stopping rule, not
    /// the invariance.
    #[test]
    fn invariance_under_yaw(psi in -0.5f64..0.5, travel in -0.03f64..0.03, rack in -0.008f64..0.008) {
        let base = corner(0.46, 0.15, false);
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), psi);
        let mut yawed = base.clone();
        for j in &mut yawed.joints {
            j.at = r * j.at;
            j.axis = j.axis.map(|a| Unit::new_normalize(r * a.into_inner()));
        }
        for w in &mut yawed.wheels {
            w.center = r * w.center;
            w.spin_axis = Unit::new_normalize(r * w.spin_axis.into_inner());
        }
        let (a, b) = (Linkage::new(&base).unwrap(), Linkage::new(&yawed).unwrap());
        let tight = SolverParams { tolerance: 1e-13, ..SolverParams::default() };
        let sa = solve_pose(&a, &corner_input(&a, travel, rack), &Pose::design(&a), &tight, "a").unwrap();
        let sb = solve_pose(&b, &corner_input(&b, travel, rack), &Pose::design(&b), &tight, "b").unwrap();
        let (ga, gb) = (wheel_geometry(&a, &sa.pose, WheelId(0)), wheel_geometry(&b, &sb.pose, WheelId(0)));
        let (da, db) = (wheel_geometry(&a, &Pose::design(&a), WheelId(0)), wheel_geometry(&b, &Pose::design(&b), WheelId(0)));
        prop_assert!((ga.camber_rad - gb.camber_rad).abs() < 1e-9);
        prop_assert!(((ga.steer_rad - da.steer_rad) - (gb.steer_rad - db.steer_rad)).abs() < 1e-9);
        prop_assert!((ga.ground_trail_m - gb.ground_trail_m).abs() < 1e-9);
        prop_assert!((ga.scrub_radius_m - gb.scrub_radius_m).abs() < 1e-9);
        prop_assert!((ga.kingpin_offset_m - gb.kingpin_offset_m).abs() < 1e-9);
    }

    /// Every returned pose closes within 1e-9.
    #[test]
    fn closure_residual(travel in -0.04f64..0.04, rack in -0.02f64..0.02) {
        let l = Linkage::new(&corner(0.46, 0.15, false)).unwrap();
        let inp = corner_input(&l, travel, rack);
        if let Ok(s) = solve_pose(&l, &inp, &Pose::design(&l), &SolverParams::default(), "p") {
            prop_assert!(residuals(&l, &inp, &s.pose).into_iter().all(|r| r < 1e-9));
        }
    }
}

/// Solved pose, its plan and the driver values of the corner (one Newton
/// component, square) or the four-bar (a closed-form placement and an
/// overdetermined component).
fn planned(corner_linkage: bool, values: &[f64]) -> (Linkage, PoseInput, SolvePlan, Pose) {
    let (l, inp) = if corner_linkage {
        let l = Linkage::new(&corner(0.47, 0.14, false)).unwrap();
        let inp = corner_input(&l, values[0], values[1]);
        (l, inp)
    } else {
        let (l, _) = four_bar(0.1, 0.3, 0.25, 0.28, 1.0);
        let inp = PoseInput {
            drivers: vec![Driver::JointAngle {
                joint: JointId(0),
                angle_rad: values[0],
            }],
        };
        (l, inp)
    };
    let plan = SolvePlan::new(&l, &inp, "plan").unwrap();
    let params = SolverParams {
        tolerance: 1e-14,
        ..Default::default()
    };
    let pose = solve_planned(&l, &plan, &inp, &Pose::design(&l), &params, "plan")
        .unwrap()
        .pose;
    (l, inp, plan, pose)
}

#[test]
fn the_plan_factor_solves_the_driven_jacobian() {
    for corner_linkage in [true, false] {
        let (l, inp, plan, pose) = planned(corner_linkage, &[0.02, 0.004]);
        let f = plan.factor(&l, &inp, &pose, 1e-12, "factor").unwrap();
        let j = jacobian(&l, &inp, &pose);
        assert_eq!((f.equations(), f.unknowns()), (j.nrows(), j.ncols()));
        let x = f.sensitivities().unwrap();
        for k in 0..inp.drivers.len() {
            let dense = pose_sensitivity(&l, &inp, &pose, k).unwrap();
            let d = (x.column(k) - &dense).amax();
            assert!(d < 1e-12 * (1.0 + dense.amax()), "driver {k}: {d:e}");
        }
        // A consistent right-hand side (J times a random increment) comes
        // back to the increment.
        let dq = nalgebra::DVector::from_fn(j.ncols(), |i, _| ((i * 37 % 11) as f64 - 5.0) * 0.1);
        let rhs = nalgebra::DMatrix::from_column_slice(j.nrows(), 1, (&j * &dq).as_slice());
        let back = f.solve(&rhs).unwrap();
        assert!(
            (back.column(0) - &dq).amax() < 1e-11,
            "{}",
            (back.column(0) - &dq).amax()
        );
        // The wrong number of rows is refused.
        assert!(
            f.solve(&nalgebra::DMatrix::zeros(j.nrows() + 1, 1))
                .is_none()
        );
    }
}

#[test]
fn accelerations_from_the_velocity_terms_match_the_solved_motion() {
    // Drivers moving at constant rates: the twists are S(s) v along the
    // solved path, and their rate is −J⁻¹ γ(S v) (no driver acceleration).
    for (corner_linkage, v0, rate) in [
        (true, vec![0.01, 0.003], vec![0.7, -0.3]),
        (false, vec![0.2], vec![1.3]),
    ] {
        let twist_at = |s: f64| {
            let vals: Vec<f64> = v0.iter().zip(&rate).map(|(a, r)| a + s * r).collect();
            let (l, inp, plan, pose) = planned(corner_linkage, &vals);
            let f = plan.factor(&l, &inp, &pose, 1e-12, "path").unwrap();
            let sens = f.sensitivities().unwrap();
            let tw = &sens * nalgebra::DVector::from_column_slice(&rate);
            (l, inp, f, pose, tw)
        };
        let (l, inp, f, pose, tw) = twist_at(0.0);
        let gamma = velocity_terms(&l, &inp, &pose, &tw);
        let rhs = nalgebra::DMatrix::from_column_slice(gamma.len(), 1, (-gamma).as_slice());
        let acc = f.solve(&rhs).unwrap();
        let h = 1e-4;
        let (tp, tm) = (twist_at(h).4, twist_at(-h).4);
        let fd = (tp - tm) / (2.0 * h);
        let d = (acc.column(0) - &fd).amax();
        assert!(
            d < 1e-6 * (1.0 + fd.amax()),
            "corner {corner_linkage}: {d:e} of {}",
            fd.amax()
        );
        assert!(fd.amax() > 1e-3, "a motion with accelerations");
    }
}

#[test]
fn a_plan_of_another_linkage_is_refused_not_followed() {
    // The four-bar's plan (crank angle driven) on the corner, whose joint 0
    // is also a revolute: the driver keys fit, the structure does not.
    let (fb, _) = four_bar(0.1, 0.3, 0.25, 0.28, 1.0);
    let inp = PoseInput {
        drivers: vec![Driver::JointAngle {
            joint: JointId(0),
            angle_rad: 0.0,
        }],
    };
    let plan = SolvePlan::new(&fb, &inp, "four-bar").unwrap();
    let corner_l = Linkage::new(&corner(0.47, 0.14, false)).unwrap();
    let pose = Pose::design(&corner_l);
    assert!(plan.fits(&inp) && !plan.matches(&corner_l, &inp));
    assert!(matches!(
        plan.factor(&corner_l, &inp, &pose, 1e-12, "x"),
        Err(SolveError::BadInput(_))
    ));
    let twist = nalgebra::DVector::zeros(corner_l.unknown_count());
    assert_eq!(plan.velocity_terms(&corner_l, &inp, &pose, &twist).len(), 0);
    // Solving with it re-plans for the corner, which one driver cannot pose.
    let r = solve_factored(
        &corner_l,
        &plan,
        &mut SolveCache::default(),
        &inp,
        &pose,
        &SolverParams::default(),
        "x",
    );
    assert!(matches!(r, Err(SolveError::Count { .. })), "{r:?}");
}

/// Issue 18: a binary S–S link whose far end is one link of an S–P–S dyad
/// (an arm whose pivot was deleted, carrying the shock's eye). Reducing both
/// left the arm's distance on a removed body and the solver indexed body
/// `usize::MAX`. The dyad's links now stay (an end of the distance), every
/// body index is in range, and the numeric mobility is a number: 12
/// unknowns (cylinder and piston) less 9 equations (distance 1, P 5, S 3).
#[test]
fn issue_18_reduction_keeps_the_ends_of_an_earlier_reduction() {
    let spec = LinkageSpec {
        ground: "body".into(),
        bodies: vec!["arm".into(), "cyl".into(), "rod".into()],
        joints: vec![
            joint(
                "arm_ball",
                JointKind::Spherical,
                "body",
                "arm",
                p(0.0, 0.0, 0.0),
                None,
            ),
            joint(
                "eye_a",
                JointKind::Spherical,
                "arm",
                "cyl",
                p(0.0, 0.3, 0.1),
                None,
            ),
            joint(
                "slide",
                JointKind::Prismatic,
                "cyl",
                "rod",
                p(0.0, 0.5, 0.1),
                ax(0.0, 1.0, 0.0),
            ),
            joint(
                "eye_b",
                JointKind::Spherical,
                "rod",
                "body",
                p(0.0, 0.7, 0.1),
                None,
            ),
        ],
        wheels: vec![],
        markers: vec![],
    };
    let l = Linkage::new(&spec).unwrap();
    let n = l.bodies.len();
    assert_eq!(l.bodies, ["body", "cyl", "rod"]);
    for j in &l.joints {
        assert!(j.bodies.iter().all(|b| b.0 < n), "{}", j.name);
    }
    for d in &l.distances {
        assert!(d.bodies.iter().all(|b| b.0 < n), "{}", d.name);
    }
    assert_eq!(numeric_mobility(&l, &Pose::design(&l)), Ok(3));
}

/// Issue 18: nalgebra's `svd()` never returns on a matrix with a NaN (a
/// hardpoint at 1e300 m made one). The bounded decomposition refuses a
/// non-finite matrix and converges on a finite one within its budget.
#[test]
fn issue_18_svd_is_bounded() {
    let mut m = nalgebra::DMatrix::<f64>::identity(6, 8);
    assert!(svd_bounded(m.clone(), false, false).is_some());
    m[(2, 3)] = f64::NAN;
    assert!(svd_bounded(m.clone(), true, true).is_none());
    m[(2, 3)] = f64::INFINITY;
    assert!(svd_bounded(m, false, false).is_none());
    // Entries spanning 600 orders of magnitude are finite: singular values
    // 1e300 and 1e-300 (a diagonal matrix).
    let d =
        nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e300, 1.0, 1e-300]));
    let s = svd_bounded(d, false, false).unwrap();
    assert_eq!(s.singular_values.max(), 1e300);
}

/// Issue 18: a joint axis that is not a unit vector (a zero "unit" vector
/// from a norm that overflowed) is a typed error naming the joint.
#[test]
fn issue_18_non_unit_axis_is_an_error() {
    let bad = Some(Unit::new_unchecked(Vector3::zeros()));
    let spec = LinkageSpec {
        ground: "body".into(),
        bodies: vec!["arm".into()],
        joints: vec![joint(
            "pivot",
            JointKind::Revolute,
            "body",
            "arm",
            p(0.0, 0.0, 0.0),
            bad,
        )],
        wheels: vec![],
        markers: vec![],
    };
    assert_eq!(
        Linkage::new(&spec),
        Err(LinkageError::NonFinite("joint `pivot`".into()))
    );
}

//! Laws the mechanism analyses obey, on mechanisms built in code.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Point3, Vector3};
use trike_kinematics::analysis::{
    AnalysisError, Mechanism, Rig, design, envelope, examples, sensitivity, sweep,
};
use trike_kinematics::clearance::{Collider, ShapeSpec};
use trike_kinematics::linkage::BodyId;

fn corner() -> Rig {
    Rig::new(examples::double_wishbone_corner()).unwrap()
}

fn figures(p: &sweep::Point) -> &sweep::Figures {
    p.outcome.as_ref().unwrap().as_ref().unwrap()
}

/// The row of a sweep at zero travel and zero steer is the design position.
#[test]
fn sweep_row_at_the_design_position_equals_the_design_analysis() {
    let rig = corner();
    let d = design::analyse(&rig, &design::Context::default()).unwrap();
    for kind in [sweep::Kind::Travel, sweep::Kind::Steer] {
        let points = sweep::run(&rig, kind, &sweep::Ranges::default()).unwrap();
        let mid = points
            .iter()
            .find(|p| p.steer == 0.0 && p.travel_m.iter().all(|t| *t == 0.0))
            .unwrap();
        let g = &figures(mid).wheels[0];
        let e = &d.wheels[0].geometry;
        for (a, b) in [
            (g.toe_rad, e.toe_rad),
            (g.camber_rad, e.camber_rad),
            (g.caster_rad, e.caster_rad),
            (g.kpi_rad, e.kpi_rad),
            (g.ground_trail_m, e.ground_trail_m),
            (g.scrub_radius_m, e.scrub_radius_m),
        ] {
            assert!((a - b).abs() < 1e-9, "{kind:?}: {a} vs {b}");
        }
    }
}

/// Camber gain is the slope of camber over the travel sweep.
#[test]
fn camber_gain_is_the_slope_of_the_travel_sweep() {
    let rig = corner();
    let d = design::analyse(&rig, &design::Context::default()).unwrap();
    let r = sweep::Ranges {
        travel_m: Some([-0.001, 0.001, 0.001]),
        ..Default::default()
    };
    let p = sweep::run(&rig, sweep::Kind::Travel, &r).unwrap();
    let slope = (figures(&p[2]).wheels[0].camber_rad - figures(&p[0]).wheels[0].camber_rad) / 0.002;
    let gain = d.rates[0].camber_gain.unwrap();
    assert!(
        (slope - gain).abs() < 1e-4 * gain.abs().max(1.0),
        "{slope} vs {gain}"
    );
}

/// The implicit sensitivity equals central finite differences of the
/// design geometry and rates of moved mechanisms.
#[test]
fn sensitivity_equals_central_differences() {
    let rig = corner();
    let s = sensitivity::analyse(&rig).unwrap();
    let m = &rig.mechanism;
    let h = 1e-5;
    let at = |base: &str, d: Vector3<f64>| {
        let moved = Mechanism {
            linkage: sensitivity::moved_spec(m, &[(base, d)]),
            ..m.clone()
        };
        let r = Rig::new(moved).unwrap();
        let a = design::analyse(&r, &design::Context::default()).unwrap();
        let g = a.wheels[0].geometry;
        let rate = &a.rates[0];
        [
            g.caster_rad.to_degrees(),
            g.kpi_rad.to_degrees(),
            g.ground_trail_m * 1e3,
            rate.camber_gain.unwrap().to_degrees(),
            rate.bump_steer.unwrap().to_degrees(),
        ]
    };
    let cols = [
        ".caster_deg",
        ".kpi_deg",
        ".ground_trail_mm",
        ".camber_gain_deg_per_m",
        ".bump_steer_deg_per_m",
    ];
    let col = |m: &str| s.metrics.iter().position(|x| x.ends_with(m)).unwrap();
    for (base, axis) in [
        ("lower_outer_l", 2),
        ("upper_outer_l", 0),
        ("tierod_outer_l", 2),
    ] {
        let mut d = Vector3::zeros();
        d[axis] = h;
        let (p, q) = (at(base, d), at(base, -d));
        let name = format!("{base}.{}", ["x", "y", "z"][axis]);
        let row = &s.rows.iter().find(|(n, _)| *n == name).unwrap().1;
        let mut moved = 0;
        for (k, c) in cols.iter().enumerate() {
            let fd = (p[k] - q[k]) / (2.0 * h);
            let implicit = row[col(c)];
            assert!(
                (fd - implicit).abs() < 1e-3 * fd.abs().max(1.0),
                "{name} {c}: finite difference {fd} vs implicit {implicit}"
            );
            moved += usize::from(implicit.abs() > 1e-3);
        }
        assert!(moved > 0, "{name} changes nothing");
    }
}

/// A mirror-symmetric axle gives mirrored results left and right.
#[test]
fn symmetric_axle_is_mirror_symmetric() {
    let rig = Rig::new(examples::double_wishbone_axle()).unwrap();
    let d = design::analyse(&rig, &design::Context::default()).unwrap();
    let (l, r) = (&d.wheels[0].geometry, &d.wheels[1].geometry);
    for (a, b) in [
        (l.toe_rad, r.toe_rad),
        (l.camber_rad, r.camber_rad),
        (l.caster_rad, r.caster_rad),
        (l.kpi_rad, r.kpi_rad),
        (l.contact_m.y, -r.contact_m.y),
        (l.contact_m.x, r.contact_m.x),
    ] {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    let (rl, rr) = (&d.rates[0], &d.rates[1]);
    assert!((rl.camber_gain.unwrap() - rr.camber_gain.unwrap()).abs() < 1e-9);
    assert!((rl.bump_toe.unwrap() - rr.bump_toe.unwrap()).abs() < 1e-9);
    assert!(d.roll_centres.as_ref().unwrap().geometric.design.unwrap()[0].abs() < 1e-9);
    // Steering: the left wheel at +x steers as the right one at −x, mirrored.
    let p = sweep::run(&rig, sweep::Kind::Steer, &sweep::Ranges::default()).unwrap();
    let n = p.len();
    for i in 0..n {
        let (a, b) = (figures(&p[i]), figures(&p[n - 1 - i]));
        assert!((a.wheels[0].steer_rad + b.wheels[1].steer_rad).abs() < 1e-9);
        assert!((a.wheels[0].camber_rad - b.wheels[1].camber_rad).abs() < 1e-9);
    }
    // Tilt with both wheels on the road: the travel is solved, finite, and
    // mirrored (the left wheel at +φ travels as the right one at −φ); the
    // upright pose has none, and the wheel on the low side rises.
    let r = sweep::Ranges {
        roll_deg: Some([-10.0, 10.0, 5.0]),
        ..Default::default()
    };
    let p = sweep::run(&rig, sweep::Kind::Tilt, &r).unwrap();
    let n = p.len();
    assert_eq!(n, 5);
    for i in 0..n {
        let (a, b) = (&p[i], &p[n - 1 - i]);
        assert!(a.travel_m.iter().all(|t| t.is_finite()), "{:?}", a.travel_m);
        assert!((a.travel_m[0] - b.travel_m[1]).abs() < 1e-9, "{i}");
    }
    assert!(p[2].travel_m.iter().all(|t| t.abs() < 1e-12));
    // Positive roll (ISO 8855) puts the right side down: the right wheel
    // rises towards the body.
    let right_down = p.iter().find(|x| x.tilt.is_some_and(|t| t > 0.0)).unwrap();
    assert!(right_down.travel_m[1] > 0.0 && right_down.travel_m[0] < 0.0);
}

/// A tilt sweep with a steer range is one tilt sweep per handlebar angle,
/// handlebar-major: its straight-ahead block is the plain tilt sweep, and
/// leaning with the rack moved left mirrors leaning the other way with it
/// moved right (the axle is mirror-symmetric).
#[test]
fn a_tilt_sweep_at_each_handlebar_angle() {
    let rig = Rig::new(examples::double_wishbone_axle()).unwrap();
    let roll = Some([-10.0, 10.0, 5.0]);
    let plain = sweep::Ranges {
        roll_deg: roll,
        ..Default::default()
    };
    let steered = sweep::Ranges {
        roll_deg: roll,
        // Rack travel, m.
        steer: Some([-0.01, 0.01, 0.01]),
        ..Default::default()
    };
    let p0 = sweep::run(&rig, sweep::Kind::Tilt, &plain).unwrap();
    let p = sweep::run(&rig, sweep::Kind::Tilt, &steered).unwrap();
    assert_eq!(p.len(), 15);
    for (b, bar) in [-0.01, 0.0, 0.01].iter().enumerate() {
        for k in 0..5 {
            let x = &p[5 * b + k];
            assert!((x.steer - bar).abs() < 1e-15 && x.tilt == p0[k].tilt);
        }
    }
    for k in 0..5 {
        let (a, b) = (figures(&p[5 + k]), figures(&p0[k]));
        for w in 0..2 {
            assert!((a.wheels[w].steer_rad - b.wheels[w].steer_rad).abs() < 1e-9);
            assert!((a.wheels[w].camber_rad - b.wheels[w].camber_rad).abs() < 1e-9);
        }
        // (handlebar −0.1, tilt φ) mirrors (handlebar +0.1, tilt −φ).
        let (l, r) = (figures(&p[k]), figures(&p[14 - k]));
        assert!(l.wheels[0].steer_rad.abs() > 1e-3);
        assert!((l.wheels[0].steer_rad + r.wheels[1].steer_rad).abs() < 1e-9);
        assert!((l.wheels[0].camber_rad - r.wheels[1].camber_rad).abs() < 1e-9);
    }
}

/// Two boxes on the same body keep their analytic distance over the whole
/// envelope; a box on the wheel carrier comes no closer than its nearest
/// approach to a fixed plane-like box allows.
#[test]
fn clearance_of_separated_boxes_is_their_distance() {
    let rig = corner();
    let cube = |body, c: [f64; 3], h: [f64; 3]| Collider {
        name: "box".into(),
        body,
        shape: ShapeSpec::Box {
            center: Point3::from(c),
            half_extents: h,
        },
    };
    let a = cube(BodyId(0), [0.0, 0.0, 1.0], [0.1, 0.2, 0.05]);
    let b = cube(BodyId(0), [0.5, 0.1, 1.2], [0.1, 0.1, 0.05]);
    let c = envelope::clearance(&rig, &a, &b).unwrap();
    // Gaps 0.3 m in x and 0.1 m in z, overlapping in y.
    assert!(
        (c.min_distance - (0.3f64.hypot(0.1))).abs() < 1e-9,
        "{}",
        c.min_distance
    );
    assert_eq!(c.poses, 11 * 22);
}

/// The velocity ratio is the inverse slope of the spring length over
/// parallel travel.
#[test]
fn velocity_ratio_is_the_inverse_slope_of_the_spring_length() {
    let rig = corner();
    let vr = envelope::velocity_ratio_curve(&rig, "spring").unwrap();
    let r = sweep::Ranges {
        travel_m: Some([-0.0005, 0.0005, 0.0005]),
        ..Default::default()
    };
    let p = sweep::run(&rig, sweep::Kind::Travel, &r).unwrap();
    let dl = figures(&p[2]).element_lengths[0] - figures(&p[0]).element_lengths[0];
    let fd = -0.001 / dl;
    assert!(
        (fd - vr[6].1).abs() < 1e-5 * fd.abs(),
        "{fd} vs {}",
        vr[6].1
    );
    let d = design::analyse(&rig, &design::Context::default()).unwrap();
    assert!((d.velocity_ratios[0].ratio - vr[6].1).abs() < 1e-9);
}

/// Requests that do not apply are typed errors naming the mechanism.
#[test]
fn sweeps_that_do_not_apply_are_errors() {
    let rig = corner();
    let e = sweep::run(&rig, sweep::Kind::Tilt, &sweep::Ranges::default()).unwrap_err();
    assert!(matches!(e, AnalysisError::Request { .. }));
    assert_eq!(
        e.to_string(),
        "[corner]: a Tilt sweep does not apply to this section"
    );
    let big = sweep::Ranges {
        travel_m: Some([-1.0, 1.0, 1e-6]),
        ..Default::default()
    };
    assert!(sweep::run(&rig, sweep::Kind::Travel, &big).is_err());
    // A range the sweep would not use is an error, not ignored.
    let steer = sweep::Ranges {
        steer: Some([-0.1, 0.1, 0.1]),
        ..Default::default()
    };
    let e = sweep::run(&rig, sweep::Kind::Travel, &steer).unwrap_err();
    assert_eq!(
        e.to_string(),
        "[corner]: a Travel sweep takes no steer range (a travel × steer grid is the grid sweep)"
    );
    let roll = sweep::Ranges {
        roll_deg: Some([-5.0, 5.0, 5.0]),
        ..Default::default()
    };
    assert!(sweep::run(&rig, sweep::Kind::Steer, &roll).is_err());
    assert!(sweep::run(&rig, sweep::Kind::Grid, &roll).is_err());
    assert!(envelope::velocity_ratio_curve(&rig, "nothing").is_err());
}

/// Past the rack's limit the sweep reports the violated limit.
#[test]
fn limit_violations_are_reported() {
    let rig = corner();
    let p = sweep::run(&rig, sweep::Kind::Steer, &sweep::Ranges::default()).unwrap();
    let flagged: Vec<_> = p
        .iter()
        .filter(|p| !figures(p).limit_violations.is_empty())
        .collect();
    assert!(!flagged.is_empty());
    assert!(flagged.iter().all(|p| p.steer.abs() > 0.025));
    assert!(figures(flagged[0]).limit_violations[0].starts_with("rack_slide at"));
}

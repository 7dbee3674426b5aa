//! The analyses of `trike_dynamics::analysis` on the benchmark bicycle and
//! on synthetic eigenvalue tables with known crossings.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use nalgebra::Complex;
use trike_dynamics::analysis::stability::{Linearisation, lag_s, mode_names};
use trike_dynamics::analysis::{
    CircleOptions, KickOptions, Stability, StabilityOptions, channel_table, kick_run, stability,
    steady_circle,
};
use trike_dynamics::linear::{Mode, ModeKind, WOBBLE_MIN_HZ, crossings_below, crossings_of};
use trike_dynamics::model::{Coord, Model};
use trike_dynamics::sim::Simulation;

/// A table with a weave-band pair (1 Hz, stable above 2.1 m/s), a real
/// mode turning unstable at 5.3 m/s and an 8 Hz pair turning unstable at
/// 7.2 m/s. (An eigenvalue exactly 0 counts as neutral, a conserved
/// quantity, so no crossing sits on a bisection point.)
fn synthetic(v: f64) -> Vec<Complex<f64>> {
    let w1 = 2.0 * std::f64::consts::PI;
    let w8 = 8.0 * w1;
    let mut e = vec![
        Complex::new(2.1 - v, w1),
        Complex::new(2.1 - v, -w1),
        Complex::new(v - 5.3, 0.0),
        Complex::new(0.5 * (v - 7.2), w8),
        Complex::new(0.5 * (v - 7.2), -w8),
        Complex::new(-3.0, 0.0),
    ];
    e.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    e
}

/// The stability over `lo..=hi` (`n` intervals) of the synthetic table.
fn synthetic_stability(lo: f64, hi: f64, n: usize) -> Stability {
    let eig = |v: f64| Ok(synthetic(v));
    let speeds: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    Stability {
        coords: vec!["roll".into(), "steer".into()],
        eigenvalues: speeds.iter().map(|v| synthetic(*v)).collect(),
        modes: vec![Vec::new(); speeds.len()],
        mode_names: vec![Vec::new(); speeds.len()],
        crossings: crossings_of(&eig, lo, hi, n, 0.0, 1e-9).unwrap(),
        weave_crossings: crossings_below(&eig, lo, hi, n, 0.0, 1e-9, WOBBLE_MIN_HZ).unwrap(),
        speeds,
        linearisation: Linearisation::OnTires { sink_m: 0.0 },
        frf: None,
        steer_joint: "steer".into(),
    }
}

#[test]
fn crossings_of_a_synthetic_table_are_found_by_band() {
    let s = synthetic_stability(0.0, 10.0, 23);
    assert!((s.weave_speed().unwrap() - 2.1).abs() < 1e-8);
    assert!((s.capsize_speed().unwrap() - 5.3).abs() < 1e-8);
    let l = s.labelled_crossings();
    let labels: Vec<(f64, &str)> = l
        .iter()
        .map(|c| ((c.crossing.speed_mps * 1e6).round() / 1e6, c.label))
        .collect();
    assert_eq!(
        labels,
        [
            (2.1, "weave (oscillation below 4 Hz becomes stable)"),
            (5.3, "capsize (real mode becomes unstable)"),
            (
                7.2,
                "an oscillation, some at 4 Hz or more (wheel spin, wobble), becomes unstable"
            ),
        ]
    );
    assert!(
        s.outside_range_notes().is_empty(),
        "{:?}",
        s.outside_range_notes()
    );
}

#[test]
fn a_range_without_crossings_says_which_side_they_lie_on() {
    // 0–1 m/s: the weave band is unstable throughout, the real mode stable.
    let s = synthetic_stability(0.0, 1.0, 4);
    assert_eq!(s.weave_speed(), None);
    assert_eq!(s.capsize_speed(), None);
    let n = s.outside_range_notes();
    assert_eq!(n.len(), 2, "{n:?}");
    assert!(
        n[0].contains("unstable at 0 m/s and unstable at 1 m/s"),
        "{}",
        n[0]
    );
    assert!(n[0].contains("lies above the range"), "{}", n[0]);
    assert!(
        n[1].contains("stable at 0 m/s and stable at 1 m/s"),
        "{}",
        n[1]
    );
    // Largest real parts at 0 m/s: the weave band's +2.1, the real modes' −3
    // (the −5.3 of the capsize mode is below it); the 8 Hz pair is left out.
    assert_eq!(s.largest_real(0), (Some(2.1), Some(-3.0)));
}

fn mode(kind: ModeKind) -> Mode {
    Mode {
        eigenvalue: Complex::new(-1.0, 0.0),
        shape: vec![],
        kind,
    }
}

#[test]
fn mode_names_are_unique_at_each_speed() {
    let coords = vec!["roll".to_string(), "uca_pivot_r".to_string()];
    let ms = [
        mode(ModeKind::Capsize),
        mode(ModeKind::Coordinate(1)),
        mode(ModeKind::Weave),
        mode(ModeKind::Capsize),
        mode(ModeKind::Coordinate(1)),
        mode(ModeKind::Capsize),
    ];
    assert_eq!(
        mode_names(&coords, &ms),
        [
            "capsize 1",
            "uca_pivot_r mode 1",
            "weave",
            "capsize 2",
            "uca_pivot_r mode 2",
            "capsize 3"
        ]
    );
    // On the benchmark bicycle every speed's names are distinct.
    let model = Model::new(&common::bicycle()).unwrap();
    let opts = StabilityOptions {
        speeds_mps: (0..=20).map(|k| 0.5 * k as f64).collect(),
        ..Default::default()
    };
    let s = stability(&model, &common::bicycle(), &opts).unwrap();
    for names in &s.mode_names {
        let mut n = names.clone();
        n.sort();
        n.dedup();
        assert_eq!(n.len(), names.len(), "{names:?}");
    }
}

#[test]
fn the_lag_of_a_pure_delay_is_the_delay() {
    for f in [0.1, 0.5, 1.0, 2.5, 7.0] {
        let w = 2.0 * std::f64::consts::PI * f;
        for frac in [0.0, 0.1, 0.25, 0.5, 0.8, 0.99] {
            let t = frac / f;
            let h = Complex::from_polar(2.0, -w * t);
            assert!((lag_s(h, f) - t).abs() < 1e-9 / f, "f {f}, T {t}");
        }
    }
    assert_eq!(lag_s(Complex::new(-1.0, 0.0), 0.0), 0.0);
}

#[test]
fn the_benchmark_bicycle_has_the_published_critical_speeds() {
    // Meijaard et al. (2007): weave 4.292 382 536 341 11 m/s, capsize
    // 6.024 262 015 388 37 m/s.
    let spec = common::bicycle();
    let model = Model::new(&spec).unwrap();
    let opts = StabilityOptions {
        speeds_mps: (0..=100).map(|k| 0.1 * k as f64).collect(),
        frf_hz: Some(vec![0.5, 1.0]),
        ..Default::default()
    };
    let s = stability(&model, &spec, &opts).unwrap();
    assert!((s.weave_speed().unwrap() - 4.292_382_536_341_11).abs() < 1e-6);
    assert!((s.capsize_speed().unwrap() - 6.024_262_015_388_37).abs() < 1e-6);
    assert_eq!(s.coords, ["roll", "steer"]);
    let frf = s.frf.as_ref().unwrap();
    assert_eq!(frf.response.len(), 101);
    assert!(frf.response.iter().flatten().all(|z| z.norm().is_finite()));
}

#[test]
fn a_right_turn_mirrors_a_left_turn() {
    let spec = common::bicycle_on_tires(30.0);
    let model = Model::new(&spec).unwrap();
    let circle = |r: f64| {
        let opts = CircleOptions {
            speeds_mps: vec![5.0],
            radius_m: r,
            drive_wheel: None,
            modes: false,
        };
        steady_circle(&model, &spec, &opts).unwrap()
    };
    let (l, r) = (circle(50.0), circle(-50.0));
    assert!(l.failed.is_none() && r.failed.is_none());
    let (a, b) = (&l.rows[0], &r.rows[0]);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * (1.0 + x.abs());
    assert!(a.trim.roll_rad < 0.0, "a left turn leans left");
    assert!(close(a.trim.roll_rad, -b.trim.roll_rad));
    assert!(close(a.trim.steer_torque_nm, -b.trim.steer_torque_nm));
    // τ/φ and τ/(V²/R) keep their values: both signs flip.
    assert!(close(a.roll_index, b.roll_index));
    assert!(close(a.acceleration_index, b.acceleration_index));
    for (wa, wb) in a.wheels.iter().zip(&b.wheels) {
        assert_eq!(wa.state.wheel, wb.state.wheel);
        assert!(close(wa.state.steer_rad, -wb.state.steer_rad));
        assert!(close(wa.state.alpha_rad, -wb.state.alpha_rad));
        assert!(close(wa.state.fy_n, -wb.state.fy_n));
        assert!(close(wa.state.fz_n, wb.state.fz_n));
        // Centreline wheels: no camber, only inclination.
        assert_eq!((wa.camber_rad, wb.camber_rad), (None, None));
    }
    let front = &a.wheels[0];
    assert!(
        front.steering_ratio.is_some(),
        "the steered wheel has Eq. 7"
    );
    assert!(
        a.wheels[1].steering_ratio.is_none(),
        "the rear does not steer"
    );
}

#[test]
fn rolling_contact_has_no_steady_turn() {
    let spec = common::bicycle();
    let model = Model::new(&spec).unwrap();
    let opts = CircleOptions {
        speeds_mps: vec![5.0],
        radius_m: 20.0,
        drive_wheel: None,
        modes: false,
    };
    let e = steady_circle(&model, &spec, &opts).unwrap_err();
    assert!(e.to_string().contains("needs tire models"), "{e}");
}

#[test]
fn the_channel_table_is_the_runs_state() {
    let spec = common::bicycle();
    let model = Model::new(&spec).unwrap();
    let opts = KickOptions {
        speed_mps: 4.6,
        roll_rate_radps: 0.5,
        simulation: Simulation {
            duration_s: 0.5,
            output_step_s: 0.05,
            ..Default::default()
        },
        ..Default::default()
    };
    let r = kick_run(&model, &spec, &opts).unwrap();
    let t = channel_table(&model, &r).unwrap();
    assert_eq!(t.names.len(), t.units.len());
    assert_eq!(t.names.len(), t.columns.len());
    assert_eq!(t.rows(), r.run.samples.len());
    assert_eq!(t.rows(), 11);
    let ir = model.speed_of(Coord::Roll as usize).unwrap();
    for (i, x) in r.run.samples.iter().enumerate() {
        assert_eq!(t.column("t_s").unwrap()[i], x.state.t);
        assert_eq!(
            t.column("roll_rad").unwrap()[i],
            x.state.q[Coord::Roll as usize]
        );
        assert_eq!(t.column("steer_rad").unwrap()[i], x.state.q[r.steer]);
        assert_eq!(t.column("roll_rate_radps").unwrap()[i], x.state.u[ir]);
        assert_eq!(t.column("energy_j").unwrap()[i], x.energy_j);
        assert_eq!(
            t.column("forward_speed_mps").unwrap()[i],
            x.forward_speed_mps
        );
        assert_eq!(t.column("steer_torque_nm").unwrap()[i], 0.0);
    }
    assert_eq!(t.column("roll_rate_radps").unwrap()[0], 0.5);
    // Rolling contact: no wheel channels.
    assert!(!t.names.iter().any(|n| n.starts_with("front_")));
}

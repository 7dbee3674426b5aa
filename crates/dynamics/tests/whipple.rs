//! The Whipple bicycle benchmark (Meijaard et al. 2007) built by hand in ISO
//! axes (the same numbers as `configs/vehicles/benchmark_bicycle.toml`) and
//! checked against `/work/shared/reference/whipple_benchmark_2007.json`
//! (the path may be overridden with `WHIPPLE_JSON`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::bicycle;

use nalgebra::{DMatrix, DVector, Point3, Unit, Vector3};
use trike_dynamics::linear::{BenchmarkForm, benchmark_form};
use trike_dynamics::model::{Coord, InternalCoordinate, Model, ModelSpec, WheelMass};
use trike_kinematics::linkage::{JointKind, JointSpec, WheelSpec};

fn reference() -> serde_json::Value {
    let path = std::env::var("WHIPPLE_JSON")
        .unwrap_or_else(|_| "/work/shared/reference/whipple_benchmark_2007.json".into());
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn mat(v: &serde_json::Value) -> DMatrix<f64> {
    DMatrix::from_fn(2, 2, |i, j| v[i][j].as_f64().unwrap())
}

fn form_at(q: &DVector<f64>) -> BenchmarkForm {
    let model = Model::new(&bicycle()).unwrap();
    benchmark_form(&model, q).unwrap()
}

/// Largest entry error relative to the largest entry of the paper's matrix,
/// after the change of sign convention: ISO roll (about x forward, lean right
/// positive) is the paper's roll, ISO steer (about the upward steer axis, left
/// positive) is minus the paper's, so `T = diag(1, −1)` and `M_iso = T M T`.
fn rel_err(ours: &DMatrix<f64>, paper: &DMatrix<f64>) -> f64 {
    let t = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, -1.0]));
    (&t * ours * &t - paper).amax() / paper.amax()
}

#[test]
fn coordinates_are_roll_and_steer() {
    let model = Model::new(&bicycle()).unwrap();
    assert_eq!(
        model.dependent_coords(),
        &[Coord::Z as usize, Coord::Pitch as usize]
    );
    assert_eq!(model.independent_coords(), &[Coord::Roll as usize, 6]);
    assert_eq!(model.n_speeds(), 3);
}

#[test]
fn benchmark_matrices_match_the_paper() {
    let r = reference();
    let f = form_at(&DVector::zeros(9));
    let errs = [
        rel_err(&f.m, &mat(&r["matrices"]["M"])),
        rel_err(&f.c1, &mat(&r["matrices"]["C1"])),
        rel_err(&f.k0, &mat(&r["matrices"]["K0"])),
        rel_err(&f.k2, &mat(&r["matrices"]["K2"])),
    ];
    eprintln!(
        "M {:.3e} C1 {:.3e} K0 {:.3e} K2 {:.3e}; coupling {:.1e} residual {:.1e}",
        errs[0], errs[1], errs[2], errs[3], f.coupling, f.reference_residual
    );
    eprintln!("M {}C1 {}K0 {}K2 {}", f.m, f.c1, f.k0, f.k2);
    for e in errs {
        assert!(e < 1e-9, "{errs:?}");
    }
}

/// Largest distance between our eigenvalues and Table 2's at every speed.
fn worst_eigenvalue_error(f: &BenchmarkForm, r: &serde_json::Value) -> f64 {
    let mut worst = 0.0_f64;
    for row in r["eigenvalues_table2"].as_array().unwrap() {
        let v = row["v"].as_f64().unwrap();
        let ours = f.eigenvalues(v).unwrap();
        for e in row["eig"].as_array().unwrap() {
            let (re, im) = (e[0].as_f64().unwrap(), e[1].as_f64().unwrap());
            let d = ours
                .iter()
                .map(|z| ((z.re - re).powi(2) + (z.im - im).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn eigenvalues_match_table_2() {
    let r = reference();
    let f = form_at(&DVector::zeros(9));
    let worst = worst_eigenvalue_error(&f, &r);
    eprintln!("worst eigenvalue error {worst:.3e}");
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn weave_and_capsize_speeds() {
    let r = reference();
    let f = form_at(&DVector::zeros(9));
    let c = f.stability_crossings(0.1, 10.0, 99).unwrap();
    let weave = c
        .iter()
        .find(|c| c.oscillatory && c.stabilising)
        .unwrap()
        .speed_mps;
    let capsize = c
        .iter()
        .find(|c| !c.oscillatory && !c.stabilising)
        .unwrap()
        .speed_mps;
    let (w_ref, c_ref) = (
        r["speeds"]["weave_speed"].as_f64().unwrap(),
        r["speeds"]["capsize_speed"].as_f64().unwrap(),
    );
    assert_eq!(c.len(), 2, "{c:?}");
    eprintln!(
        "crossings {c:?}; weave {:.3e} capsize {:.3e}",
        weave - w_ref,
        capsize - c_ref
    );
    assert!((weave - w_ref).abs() < 1e-5);
    assert!((capsize - c_ref).abs() < 1e-5);
}

#[test]
fn translated_and_yawed_vehicle_has_the_same_eigenvalues() {
    let r = reference();
    let base = form_at(&DVector::zeros(9));
    let mut q = DVector::zeros(9);
    q[Coord::X as usize] = 12.5;
    q[Coord::Y as usize] = -3.25;
    q[Coord::Yaw as usize] = 2.2;
    q[7] = 0.4; // wheel spin angles are ignorable too
    q[8] = -1.1;
    let moved = form_at(&q);
    for v in [0.0, 2.5, 4.6, 8.0] {
        let (a, b) = (base.eigenvalues(v).unwrap(), moved.eigenvalues(v).unwrap());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).norm() < 1e-9, "v = {v}: {x} vs {y}");
        }
    }
    assert!(worst_eigenvalue_error(&moved, &r) < 1e-6);
}

#[test]
fn step_study() {
    // The agreement with the paper is flat over two decades of both steps.
    let r = reference();
    let paper = mat(&r["matrices"]["K2"]);
    for (hp, hl) in [(1e-2, 1e-3), (1e-3, 1e-2), (1e-4, 1e-3), (1e-3, 1e-4)] {
        let mut model = Model::new(&bicycle()).unwrap();
        model.steps.partials = hp;
        model.steps.linearisation = hl;
        let f = benchmark_form(&model, &DVector::zeros(9)).unwrap();
        let e = rel_err(&f.k2, &paper).max(rel_err(&f.k0, &mat(&r["matrices"]["K0"])));
        let c = rel_err(&f.c1, &mat(&r["matrices"]["C1"]));
        eprintln!("partials {hp:.0e} linearisation {hl:.0e}: K {e:.2e} C1 {c:.2e}");
        assert!(e < 1e-7 && c < 1e-7, "{hp} {hl}: {e} {c}");
    }
}

#[test]
fn energy_is_conserved_at_4_6_mps() {
    use trike_dynamics::sim::{State, simulate};
    let model = Model::new(&bicycle()).unwrap();
    let q0 = model.assemble(&DVector::zeros(9)).unwrap();
    let mut u = model.forward_speeds(&q0, 4.6).unwrap();
    u[model.speed_of(Coord::Roll as usize).unwrap()] = 0.5; // roll-rate kick
    let start = State::new(0.0, q0, u);
    let t0 = std::time::Instant::now();
    let path = simulate(&model, &start, 0.02, 100).unwrap();
    let energy = |s: &State| {
        let (t, v) = model.energy(&s.q, &s.u).unwrap();
        t + v
    };
    let e0 = energy(&path[0]);
    let drift = path
        .iter()
        .map(|s| (energy(s) - e0).abs() / e0.abs())
        .fold(0.0, f64::max);
    let roll: Vec<f64> = path.iter().map(|s| s.q[Coord::Roll as usize]).collect();
    eprintln!(
        "energy drift {drift:.3e} over 2 s ({:?}); roll max {:.4} final {:.2e}",
        t0.elapsed(),
        roll.iter().fold(0.0_f64, |a, r| a.max(r.abs())),
        roll[roll.len() - 1]
    );
    assert!(drift < 1e-7, "{drift}");
}

#[test]
fn small_motions_follow_the_linear_equations() {
    // A roll-rate kick of 1e-3 rad/s at 4.6 m/s: the nonlinear solution
    // agrees with exp(A t) x0 of the benchmark-form state matrix.
    use trike_dynamics::sim::{State, simulate};
    let model = Model::new(&bicycle()).unwrap();
    let f = benchmark_form(&model, &DVector::zeros(9)).unwrap();
    let q0 = model.assemble(&DVector::zeros(9)).unwrap();
    let mut u = model.forward_speeds(&q0, 4.6).unwrap();
    let (ir, is) = (
        model.speed_of(Coord::Roll as usize).unwrap(),
        model.speed_of(6).unwrap(),
    );
    u[ir] = 1e-3;
    let path = simulate(&model, &State::new(0.0, q0, u), 0.02, 50).unwrap();
    let a = f.state_matrix(4.6).unwrap();
    let x0 = DVector::from_vec(vec![0.0, 0.0, 1e-3, 0.0]);
    let mut worst = 0.0_f64;
    let mut amp = 0.0_f64;
    for s in path.iter().step_by(10) {
        let x = (&a * s.t).exp() * &x0;
        let ours = [s.q[Coord::Roll as usize], s.q[6], s.u[ir], s.u[is]];
        for k in 0..4 {
            worst = worst.max((ours[k] - x[k]).abs());
            amp = amp.max(x[k].abs());
        }
    }
    eprintln!("nonlinear vs linear: {:.3e} of {amp:.3e}", worst);
    assert!(worst < 1e-3 * amp, "{worst} vs {amp}");
}

#[test]
fn a_steer_torque_is_the_steer_generalised_force() {
    use trike_dynamics::model::Load;
    let model = Model::new(&bicycle()).unwrap();
    let q = model.assemble(&DVector::zeros(9)).unwrap();
    let t = [Load::JointTorque {
        joint: "steer".into(),
        torque_nm: 2.5,
    }];
    let f = model.generalised_loads(&q, &t).unwrap();
    let (ir, is) = (
        model.speed_of(Coord::Roll as usize).unwrap(),
        model.speed_of(6).unwrap(),
    );
    assert!((f[is] - 2.5).abs() < 1e-12, "{f}");
    assert!(f[ir].abs() < 1e-12, "{f}");
    assert!(f.amax() - 2.5 < 1e-12, "{f}");
}

/// The bicycle upright at 4.6 m/s with a roll-rate kick.
fn kicked(model: &Model, v: f64, roll_rate: f64) -> trike_dynamics::sim::State {
    let q0 = model.assemble(&DVector::zeros(9)).unwrap();
    let mut u = model.forward_speeds(&q0, v).unwrap();
    u[model.speed_of(Coord::Roll as usize).unwrap()] = roll_rate;
    trike_dynamics::sim::State::new(0.0, q0, u)
}

#[test]
#[ignore = "1000 RK4 steps: about 30 s in a debug build; run in release"]
fn energy_is_conserved_over_10_s_at_4_6_mps() {
    use trike_dynamics::sim::{FreeMotion, Outcome, free_motion};
    let model = Model::new(&bicycle()).unwrap();
    let opts = FreeMotion {
        dt_s: 0.01,
        duration_s: 10.0,
        ..Default::default()
    };
    let run = free_motion(&model, &kicked(&model, 4.6, 0.5), &opts).unwrap();
    assert_eq!(run.outcome, Outcome::Completed);
    assert_eq!(run.samples.len(), 1001);
    assert!((run.samples[1000].state.t - 10.0).abs() < 1e-12);
    let e0 = run.samples[0].energy_j;
    let drift = run
        .samples
        .iter()
        .map(|s| (s.energy_j - e0).abs() / e0.abs())
        .fold(0.0, f64::max);
    let v_drift = run
        .samples
        .iter()
        .map(|s| (s.forward_speed_mps - 4.6).abs())
        .fold(0.0, f64::max);
    eprintln!("energy drift over 10 s: {drift:.3e}; forward speed within {v_drift:.3e} m/s");
    assert!(drift < 1e-8, "{drift}");
}

/// Modes `exp(λ t)` of uniformly sampled data, by Prony's method of order
/// `p`: least-squares linear prediction, then the roots of its polynomial.
fn prony(x: &[f64], dt: f64, p: usize) -> Vec<nalgebra::Complex<f64>> {
    let rows = x.len() - p;
    let a = DMatrix::from_fn(rows, p, |i, j| x[i + p - 1 - j]);
    let b = DVector::from_fn(rows, |i, _| x[i + p]);
    let c = a.svd(true, true).solve(&b, 1e-14).unwrap();
    // Companion matrix of z^p − c₁ z^(p−1) − … − c_p.
    let comp = DMatrix::from_fn(p, p, |i, j| {
        if i == 0 {
            c[j]
        } else if j + 1 == i {
            1.0
        } else {
            0.0
        }
    });
    trike_dynamics::linear::eigenvalues(&comp)
        .unwrap()
        .iter()
        .map(|z| nalgebra::Complex::new(z.norm().ln(), z.im.atan2(z.re)) / dt)
        .collect()
}

#[test]
fn a_small_roll_kick_decays_as_the_weave_mode() {
    // 1e-3 rad/s of roll rate at 4.6 m/s (inside the self-stable range): the
    // simulated roll is a sum of the four linear modes; Prony's method on it
    // recovers the weave pair to within 1 % in decay rate and frequency.
    use trike_dynamics::sim::{FreeMotion, Outcome, free_motion};
    let model = Model::new(&bicycle()).unwrap();
    let f = benchmark_form(&model, &DVector::zeros(9)).unwrap();
    let weave = *f
        .eigenvalues(4.6)
        .unwrap()
        .iter()
        .find(|z| z.im > 1e-6)
        .unwrap();
    let dt = 0.02;
    let opts = FreeMotion {
        dt_s: dt,
        duration_s: 3.0,
        ..Default::default()
    };
    let run = free_motion(&model, &kicked(&model, 4.6, 1e-3), &opts).unwrap();
    assert_eq!(run.outcome, Outcome::Completed);
    let roll: Vec<f64> = run
        .samples
        .iter()
        .map(|s| s.state.q[Coord::Roll as usize])
        .collect();
    let modes = prony(&roll, dt, 4);
    let fit = *modes.iter().find(|z| z.im > 1e-6).unwrap();
    let (e_re, e_im) = (
        (fit.re - weave.re).abs() / weave.re.abs(),
        (fit.im - weave.im).abs() / weave.im.abs(),
    );
    eprintln!("weave {weave}, fitted {fit}; errors {e_re:.2e} {e_im:.2e}; all {modes:?}");
    assert!(weave.re < 0.0);
    assert!(e_re < 0.01 && e_im < 0.01, "{e_re} {e_im}");
    // And it decays: the last second's peak is below the first second's.
    let peak = |r: &[f64]| r.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    assert!(peak(&roll[100..]) < peak(&roll[..50]));
}

#[test]
fn a_mirrored_kick_gives_the_mirrored_response() {
    // Mirroring in the x–z plane: roll, steer, y and yaw change sign; x, z,
    // pitch and the wheel spins do not.
    use trike_dynamics::sim::{FreeMotion, free_motion};
    let model = Model::new(&bicycle()).unwrap();
    let opts = FreeMotion {
        dt_s: 0.02,
        duration_s: 1.0,
        ..Default::default()
    };
    let a = free_motion(&model, &kicked(&model, 4.6, 0.3), &opts).unwrap();
    let b = free_motion(&model, &kicked(&model, 4.6, -0.3), &opts).unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    let sign = [1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 1.0, 1.0];
    let (ir, is) = (
        model.speed_of(Coord::Roll as usize).unwrap(),
        model.speed_of(6).unwrap(),
    );
    let mut worst = 0.0_f64;
    let mut amp = 0.0_f64;
    for (x, y) in a.samples.iter().zip(&b.samples) {
        for (k, sg) in sign.iter().enumerate() {
            worst = worst.max((x.state.q[k] - sg * y.state.q[k]).abs());
        }
        for k in [ir, is] {
            worst = worst.max((x.state.u[k] + y.state.u[k]).abs());
        }
        worst = worst.max((x.energy_j - y.energy_j).abs() / x.energy_j.abs());
        worst = worst.max((x.forward_speed_mps - y.forward_speed_mps).abs());
        amp = amp.max(x.state.q[Coord::Roll as usize].abs());
    }
    eprintln!("mirror asymmetry {worst:.3e} (roll amplitude {amp:.3e})");
    assert!(amp > 0.01);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn a_slow_bicycle_capsizes_and_bad_options_are_errors() {
    use trike_dynamics::DynamicsError;
    use trike_dynamics::sim::{FreeMotion, Outcome, free_motion};
    let model = Model::new(&bicycle()).unwrap();
    let start = kicked(&model, 1.0, 0.5);
    let opts = FreeMotion {
        dt_s: 0.01,
        duration_s: 5.0,
        capsize_roll_rad: 45f64.to_radians(),
        ..Default::default()
    };
    let run = free_motion(&model, &start, &opts).unwrap();
    let Outcome::Capsized { t_s, roll_rad } = run.outcome else {
        panic!("{:?}", run.outcome)
    };
    eprintln!("capsized at {t_s} s, roll {roll_rad}");
    assert!(t_s < 5.0 && roll_rad > 45f64.to_radians());
    assert_eq!(run.samples.last().unwrap().state.t, t_s);
    assert!(
        run.samples
            .iter()
            .all(|s| s.energy_j.is_finite() && s.state.q.iter().all(|x| x.is_finite()))
    );
    for bad in [
        FreeMotion { dt_s: 0.0, ..opts },
        FreeMotion {
            duration_s: f64::NAN,
            ..opts
        },
        FreeMotion {
            capsize_roll_rad: -1.0,
            ..opts
        },
        FreeMotion {
            max_steps: 10,
            ..opts
        },
    ] {
        assert!(matches!(
            free_motion(&model, &start, &bad),
            Err(DynamicsError::InvalidOption(_))
        ));
    }
}

#[test]
fn forward_speed_is_the_rear_wheel_speed_in_straight_running() {
    let model = Model::new(&bicycle()).unwrap();
    let mut q = model.assemble(&DVector::zeros(9)).unwrap();
    q[Coord::Yaw as usize] = 0.7;
    let u = model.forward_speeds(&q, 4.6).unwrap();
    assert!((model.forward_speed(&q, &u).unwrap() - 4.6).abs() < 1e-12);
}

/// The benchmark bicycle with its front wheel split in two halves side by
/// side, `track` apart, on massless carriers that slide along the fork's
/// design z axis and are tied by S–S links to a massless rocker pivoted on
/// the fork about x: a 2F1R vehicle with free tilt and parallel front wheels
/// (no Ackermann). Internal coordinates: steer, rocker angle.
fn split_front(track: f64) -> ModelSpec {
    let mut s = bicycle();
    let y = Unit::new_normalize(Vector3::y());
    let z = Unit::new_normalize(Vector3::z());
    let x = Unit::new_normalize(Vector3::x());
    let front = s.linkage.wheels.remove(0);
    let half = s.wheels.remove(0);
    let c = front.center;
    let (a, h) = (0.05, 0.1); // rocker half-length, link length
    s.linkage.bodies.extend(
        ["rocker", "carrier_l", "carrier_r", "link_l", "link_r"]
            .iter()
            .map(|b| b.to_string()),
    );
    let joint = |name: &str, kind, b: [&str; 2], at: Point3<f64>, axis| JointSpec {
        name: name.into(),
        kind,
        bodies: [b[0].into(), b[1].into()],
        at,
        axis,
        axis2: None,
    };
    s.linkage.joints.push(joint(
        "tilt",
        JointKind::Revolute,
        ["fork", "rocker"],
        c,
        Some(x),
    ));
    let mut wheels = Vec::new();
    let mut masses = Vec::new();
    for (side, sy) in [("l", 1.0), ("r", -1.0)] {
        let carrier = format!("carrier_{side}");
        let link = format!("link_{side}");
        let centre = c + Vector3::new(0.0, sy * 0.5 * track, 0.0);
        s.linkage.joints.extend([
            joint(
                &format!("slide_{side}"),
                JointKind::Prismatic,
                ["fork", &carrier],
                centre,
                Some(z),
            ),
            joint(
                &format!("rocker_end_{side}"),
                JointKind::Spherical,
                ["rocker", &link],
                c + Vector3::new(0.0, sy * a, 0.0),
                None,
            ),
            joint(
                &format!("carrier_eye_{side}"),
                JointKind::Spherical,
                [&link, &carrier],
                c + Vector3::new(0.0, sy * a, h),
                None,
            ),
        ]);
        wheels.push(WheelSpec {
            name: format!("front_{side}"),
            body: carrier,
            center: centre,
            spin_axis: y,
            ..front.clone()
        });
        masses.push(WheelMass {
            wheel: format!("front_{side}"),
            mass_kg: 0.5 * half.mass_kg,
            axial_inertia_kgm2: 0.5 * half.axial_inertia_kgm2,
            diametral_inertia_kgm2: 0.5 * half.diametral_inertia_kgm2,
        });
    }
    // Front wheels first, the rear wheel last (its spin is the forward speed).
    wheels.append(&mut s.linkage.wheels);
    s.linkage.wheels = wheels;
    masses.append(&mut s.wheels);
    s.wheels = masses;
    s.coordinates.push(InternalCoordinate::JointAngle {
        joint: "tilt".into(),
    });
    s
}

/// Largest eigenvalue distance (0…10 m/s, 101 speeds) and the steer–steer
/// mass difference between the split-front 2F1R and the bicycle.
fn split_front_differences(track: f64) -> (f64, f64, [f64; 4]) {
    let bike = form_at(&DVector::zeros(9));
    let model = Model::new(&split_front(track)).unwrap();
    // z, pitch and the tilt are fixed by the three contacts; roll and steer
    // stay free, and the rear wheel's spin gives the forward speed.
    assert_eq!(model.dependent_coords(), &[2, 5, 7]);
    assert_eq!(model.independent_coords(), &[4, 6]);
    assert_eq!(model.n_speeds(), 3);
    let trike = benchmark_form(&model, &DVector::zeros(model.n_coords())).unwrap();
    assert!(trike.coupling < 1e-12 && trike.reference_residual < 1e-9);
    let mut worst = 0.0_f64;
    for k in 0..=100 {
        let v = 0.1 * k as f64;
        let (a, b) = (bike.eigenvalues(v).unwrap(), trike.eigenvalues(v).unwrap());
        for (x, y) in a.iter().zip(&b) {
            worst = worst.max((x - y).norm());
        }
    }
    let mut dm = &trike.m - &bike.m;
    let dmss = dm[(1, 1)];
    dm[(1, 1)] = 0.0;
    let others = [
        dm.amax(),
        (&trike.c1 - &bike.c1).amax(),
        (&trike.k0 - &bike.k0).amax(),
        (&trike.k2 - &bike.k2).amax(),
    ];
    (worst, dmss, others)
}

#[test]
fn a_2f1r_with_a_vanishing_track_has_the_benchmark_eigenvalues() {
    // Two half front wheels side by side on massless carriers with free tilt
    // give the bicycle's linear equations up to terms of order track²: the
    // half wheels, ±track/2 from the mid-plane, move fore and aft in
    // opposite directions when the fork turns (steer rate cos λ plus the
    // frame's yaw rate c cos λ / w, trail c, wheelbase w, head angle λ), so
    // their translation and their differential spin add
    // `(m_F + I_Fyy / r_F²) (track/2)² cos²λ (1 + c/w)²` to the steer mass —
    // 1.39e-6 kg m² at 1 mm, which moves the castering eigenvalue by ~1e-4
    // 1/s at 10 m/s. Everything else agrees to round-off; the eigenvalues
    // agree within 1e-6 for tracks below 0.1 mm (2.5e-7 at 0.05 mm).
    let (lambda, c, w) = (std::f64::consts::PI / 10.0, 0.08, 1.02);
    let k = (3.0 + 0.28 / 0.35_f64.powi(2)) * (lambda.cos() * (1.0 + c / w)).powi(2);
    let mut eig = Vec::new();
    for track in [1e-3, 5e-5] {
        let (worst, dmss, others) = split_front_differences(track);
        let predicted = k * (0.5 * track).powi(2);
        eprintln!(
            "track {track:.0e} m: eigenvalues within {worst:.3e}; steer mass +{dmss:.4e} (predicted {predicted:.4e}); other entries {:?}",
            others.map(|x| format!("{x:.1e}"))
        );
        assert!(
            (dmss - predicted).abs() < 1e-3 * predicted,
            "{dmss} {predicted}"
        );
        // C1 carries the same track² term (the steer mass times the spin
        // ratio); K0 and K2 agree to the finite-difference round-off.
        assert!(
            others[0] < 1e-12 && others[2] < 1e-9 && others[3] < 1e-9,
            "{others:?}"
        );
        assert!(others[1] < 2.0 * predicted, "{others:?}");
        eig.push(worst);
    }
    assert!(eig[0] < 2e-4, "{eig:?}");
    assert!(eig[1] < 1e-6, "{eig:?}");
    // Quadratic convergence in the track.
    let ratio = eig[0] / eig[1];
    assert!((380.0..420.0).contains(&ratio), "{eig:?}");
}

#[test]
fn the_directional_kane_force_agrees_with_the_per_coordinate_one() {
    // Off the design position, with every independent speed non-zero, on the
    // bicycle and on the split-front 2F1R (a multi-body linkage).
    for spec in [bicycle(), split_front(0.02)] {
        let model = Model::new(&spec).unwrap();
        let mut q = DVector::zeros(model.n_coords());
        q[Coord::Yaw as usize] = 0.4;
        q[Coord::Roll as usize] = 0.15;
        q[6] = -0.2;
        let q = model.assemble(&q).unwrap();
        let u = DVector::from_fn(model.n_speeds(), |i, _| [0.7, -1.3, 14.0][i]);
        let (m1, f1) = model.kane(&q, &u, 1.0).unwrap();
        let (m2, f2) = model.kane_directional(&q, &u, 1.0).unwrap();
        let e = (&f1 - &f2).amax() / f1.amax();
        eprintln!(
            "directional vs per-coordinate F: {e:.2e} of {:.3e}",
            f1.amax()
        );
        assert_eq!(m1, m2);
        assert!(e < 1e-8, "{e}");
    }
}

// ------------------------------------------------------------------
// Error-controlled integration, inputs, force elements, modes and
// frequency responses.

fn dopri(rtol: f64, duration_s: f64, output_step_s: f64) -> trike_dynamics::sim::Simulation {
    trike_dynamics::sim::Simulation {
        integrator: trike_dynamics::sim::Integrator::Dopri5 {
            rtol,
            atol: rtol * 1e-2,
            max_step_s: 0.1,
        },
        duration_s,
        output_step_s,
        ..Default::default()
    }
}

fn energy_drift(run: &trike_dynamics::sim::Run) -> f64 {
    let e0 = run.samples[0].energy_j;
    run.samples
        .iter()
        .map(|s| (s.energy_j - e0).abs() / e0.abs())
        .fold(0.0, f64::max)
}

#[test]
fn dopri5_conserves_energy_over_one_second() {
    use trike_dynamics::sim::{Outcome, run};
    let model = Model::new(&bicycle()).unwrap();
    let r = run(
        &model,
        &kicked(&model, 4.6, 0.5),
        &[],
        &dopri(1e-8, 1.0, 0.05),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    assert_eq!(r.samples.len(), 21);
    assert!((r.samples[20].state.t - 1.0).abs() < 1e-12);
    let d = energy_drift(&r);
    eprintln!("DOPRI5 1 s: drift {d:.3e}, {:?}", r.stats);
    assert!(d < 1e-8, "{d}");
    assert!(r.stats.accepted_steps > 5 && r.stats.evaluations >= 6 * r.stats.accepted_steps);
}

#[test]
#[ignore = "10 s of simulation: run in release"]
fn dopri5_conserves_energy_over_10_s_at_4_6_mps() {
    // The issue's criterion (1e-8 relative over 10 s), with error control:
    // the drift falls with the tolerance.
    use trike_dynamics::sim::{Outcome, run};
    let model = Model::new(&bicycle()).unwrap();
    let mut drifts = Vec::new();
    for rtol in [1e-6, 1e-8] {
        let r = run(
            &model,
            &kicked(&model, 4.6, 0.5),
            &[],
            &dopri(rtol, 10.0, 0.01),
        )
        .unwrap();
        assert_eq!(r.outcome, Outcome::Completed);
        assert_eq!(r.samples.len(), 1001);
        let d = energy_drift(&r);
        eprintln!("rtol {rtol:e}: drift {d:.3e} {:?}", r.stats);
        drifts.push(d);
    }
    assert!(drifts[1] < 1e-8, "{drifts:?}");
    assert!(drifts[1] < drifts[0], "{drifts:?}");
}

#[test]
#[ignore = "a tight reference run: run in release"]
fn dense_output_is_as_accurate_as_the_steps() {
    // A loose run (big steps) sampled every 10 ms by dense output against a
    // tight run: the samples between the steps are as good as the steps.
    use trike_dynamics::sim::run;
    let model = Model::new(&bicycle()).unwrap();
    let start = kicked(&model, 4.6, 0.5);
    let loose = run(&model, &start, &[], &dopri(1e-7, 2.0, 0.01)).unwrap();
    let tight = run(&model, &start, &[], &dopri(1e-12, 2.0, 0.01)).unwrap();
    let mut worst = 0.0_f64;
    for (a, b) in loose.samples.iter().zip(&tight.samples) {
        assert_eq!(a.state.t, b.state.t);
        worst =
            worst.max((a.state.q[Coord::Roll as usize] - b.state.q[Coord::Roll as usize]).abs());
        worst = worst.max((a.state.q[6] - b.state.q[6]).abs());
    }
    let h_mean = 2.0 / loose.stats.accepted_steps as f64;
    eprintln!(
        "loose: {:?} (mean step {h_mean:.3} s); worst roll/steer difference {worst:.3e} rad",
        loose.stats
    );
    assert!(
        h_mean > 0.02,
        "the loose run must take steps longer than the output step"
    );
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn profiles_evaluate_and_validate() {
    use trike_dynamics::sim::Profile;
    let step = Profile::Step {
        t_s: 1.0,
        value: 2.0,
    };
    assert_eq!((step.at(0.999), step.at(1.0)), (0.0, 2.0));
    let ramp = Profile::Ramp {
        t0_s: 1.0,
        t1_s: 3.0,
        value: 4.0,
    };
    assert_eq!([ramp.at(0.0), ramp.at(2.0), ramp.at(9.0)], [0.0, 2.0, 4.0]);
    let pulse = Profile::Pulse {
        t0_s: 1.0,
        t1_s: 2.0,
        value: -1.0,
    };
    assert_eq!(
        [pulse.at(0.5), pulse.at(1.5), pulse.at(2.0)],
        [0.0, -1.0, 0.0]
    );
    let sine = Profile::Sine {
        amplitude: 3.0,
        frequency_hz: 0.5,
        t0_s: 1.0,
        cycles: 1.0,
    };
    assert!((sine.at(1.5) - 3.0).abs() < 1e-12 && sine.at(3.5) == 0.0 && sine.at(0.5) == 0.0);
    let table = Profile::Table {
        t_s: vec![0.0, 1.0, 3.0],
        value: vec![0.0, 2.0, -2.0],
    };
    assert_eq!(
        [table.at(-1.0), table.at(0.5), table.at(2.0), table.at(7.0)],
        [0.0, 1.0, 0.0, -2.0]
    );
    let sum = Profile::Sum(vec![step.clone(), Profile::Constant { value: 1.0 }]);
    assert_eq!(sum.at(2.0), 3.0);
    for p in [&step, &ramp, &pulse, &sine, &table, &sum] {
        p.validate().unwrap();
    }
    for bad in [
        Profile::Ramp {
            t0_s: 1.0,
            t1_s: 1.0,
            value: 1.0,
        },
        Profile::Sine {
            amplitude: 1.0,
            frequency_hz: 0.0,
            t0_s: 0.0,
            cycles: 0.0,
        },
        Profile::Table {
            t_s: vec![0.0, 0.0],
            value: vec![1.0, 2.0],
        },
        Profile::Table {
            t_s: vec![0.0],
            value: vec![],
        },
        Profile::Constant { value: f64::NAN },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
}

#[test]
fn a_steer_torque_step_turns_the_bicycle_and_is_recorded() {
    // Counter-steering: a positive (left) steer torque on a self-stable
    // bicycle first steers left, which leans it right (positive ISO roll:
    // about x forward, right side down), and it ends up turning right.
    use trike_dynamics::sim::{Input, Outcome, Profile, run};
    let model = Model::new(&bicycle()).unwrap();
    let inputs = [Input {
        joint: "steer".into(),
        torque_nm: Profile::Step {
            t_s: 0.1,
            value: 0.5,
        },
    }];
    let r = run(
        &model,
        &kicked(&model, 5.0, 0.0),
        &inputs,
        &dopri(1e-8, 1.5, 0.05),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    assert_eq!(r.samples[0].inputs, vec![0.0]);
    assert_eq!(r.samples.last().unwrap().inputs, vec![0.5]);
    let early = r.samples.iter().find(|s| s.state.t >= 0.3).unwrap();
    assert!(
        early.state.q[6] > 0.0,
        "steers left first: {}",
        early.state.q[6]
    );
    let last = r.samples.last().unwrap();
    assert!(
        last.state.q[Coord::Roll as usize] > 0.01,
        "leans right: {}",
        last.state.q[4]
    );
    assert!(
        last.state.q[Coord::Yaw as usize] < 0.0,
        "turns right: {}",
        last.state.q[3]
    );
    // Bad inputs are errors before anything runs.
    let bad = [Input {
        joint: "nope".into(),
        torque_nm: Profile::Constant { value: 1.0 },
    }];
    assert!(
        run(
            &model,
            &kicked(&model, 5.0, 0.0),
            &bad,
            &dopri(1e-8, 0.1, 0.05)
        )
        .map(|r| r.outcome)
        .map_or(true, |o| o != Outcome::Completed)
    );
}

/// The bicycle with a torsional-like spring between a point of the fork and
/// a point of the frame (a steering damper/spring), with rate `k` and
/// damping `c`, free length at the design position.
fn bicycle_with_steer_spring(k: f64, c: f64) -> ModelSpec {
    use trike_dynamics::model::LineElement;
    let mut s = bicycle();
    let a = Point3::new(0.2, 0.15, 0.8);
    let b = Point3::new(0.9, 0.1, 0.7);
    s.forces.push(LineElement {
        name: "steering_spring".into(),
        bodies: ["body".into(), "fork".into()],
        points_m: [a, b],
        stiffness_n_per_m: k,
        free_length_m: (b - a).norm(),
        damping_n_s_per_m: c,
        stops: None,
    });
    s
}

#[test]
fn springs_store_energy_and_dampers_dissipate_it() {
    use trike_dynamics::sim::{Outcome, run};
    // Undamped: total energy (with the spring's) is conserved.
    let model = Model::new(&bicycle_with_steer_spring(2000.0, 0.0)).unwrap();
    let r = run(
        &model,
        &kicked(&model, 4.6, 0.5),
        &[],
        &dopri(1e-9, 1.0, 0.05),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    let st = model
        .element_states(&r.samples[10].state.q, &r.samples[10].state.u)
        .unwrap();
    assert!(st[0][2].abs() > 1e-3, "the spring works: {st:?}");
    let d = energy_drift(&r);
    eprintln!("with a spring: drift {d:.3e}");
    assert!(d < 1e-8, "{d}");
    // Damped: the energy falls by the work of the damper, ∫ c L̇² dt.
    let c = 50.0;
    let model = Model::new(&bicycle_with_steer_spring(2000.0, c)).unwrap();
    let r = run(
        &model,
        &kicked(&model, 4.6, 0.5),
        &[],
        &dopri(1e-10, 1.0, 0.005),
    )
    .unwrap();
    let mut work = 0.0;
    let rate = |k: usize| {
        model
            .element_states(&r.samples[k].state.q, &r.samples[k].state.u)
            .unwrap()[0][1]
    };
    for k in 1..r.samples.len() {
        let dt = r.samples[k].state.t - r.samples[k - 1].state.t;
        work += 0.5 * c * (rate(k).powi(2) + rate(k - 1).powi(2)) * dt;
    }
    let lost = r.samples[0].energy_j - r.samples.last().unwrap().energy_j;
    eprintln!("damper: energy lost {lost:.6e} J, damper work {work:.6e} J");
    assert!(
        lost > 0.0 && (lost - work).abs() < 2e-3 * work,
        "{lost} {work}"
    );
}

#[test]
fn a_spring_enters_the_linear_equations() {
    // K_e of a line spring is k g gᵀ (g: its length rate per coordinate)
    // at zero preload; C_e of a damper is c g gᵀ.
    let (k, c) = (2000.0, 30.0);
    let model = Model::new(&bicycle_with_steer_spring(k, c)).unwrap();
    let q = DVector::zeros(9);
    let f = benchmark_form(&model, &q).unwrap();
    let g = model.element_rates(&model.assemble(&q).unwrap()).unwrap();
    let rows: Vec<usize> = f
        .coords
        .iter()
        .map(|&c| model.speed_of(c).unwrap())
        .collect();
    for (i, &ri) in rows.iter().enumerate() {
        for (j, &rj) in rows.iter().enumerate() {
            let (ke, ce) = (k * g[(0, ri)] * g[(0, rj)], c * g[(0, ri)] * g[(0, rj)]);
            assert!(
                (f.ke[(i, j)] - ke).abs() < 1e-6 * k,
                "{} {ke}",
                f.ke[(i, j)]
            );
            assert!(
                (f.ce[(i, j)] - ce).abs() < 1e-9 * c,
                "{} {ce}",
                f.ce[(i, j)]
            );
        }
    }
    // The plain bicycle has none.
    let plain = form_at(&q);
    assert_eq!(plain.ke.amax(), 0.0);
    assert_eq!(plain.ce.amax(), 0.0);
}

#[test]
fn the_bicycle_modes_are_named() {
    use trike_dynamics::linear::ModeKind;
    let f = form_at(&DVector::zeros(9));
    let kinds = |v: f64| -> Vec<ModeKind> { f.modes(v).unwrap().iter().map(|m| m.kind).collect() };
    // 5 m/s: castering (real, fast), weave (pair), capsize (real, slow).
    let at5 = f.modes(5.0).unwrap();
    assert_eq!(at5.len(), 3, "{at5:?}");
    let find = |k: ModeKind| at5.iter().find(|m| m.kind == k).unwrap();
    assert!(find(ModeKind::Castering).eigenvalue.re < -5.0);
    let weave = find(ModeKind::Weave);
    assert!(weave.eigenvalue.im > 0.0 && weave.eigenvalue.re < 0.0);
    assert!(find(ModeKind::Capsize).eigenvalue.re.abs() < 1.0);
    // The weave mode is unstable below the weave speed and its frequency
    // is of the order of 1 Hz (Meijaard et al. 2007, Fig. 3).
    for v in [3.0, 8.0] {
        let k = kinds(v);
        assert!(
            k.contains(&ModeKind::Weave)
                && k.contains(&ModeKind::Capsize)
                && k.contains(&ModeKind::Castering),
            "{v}: {k:?}"
        );
    }
    let w3 = f
        .modes(3.0)
        .unwrap()
        .into_iter()
        .find(|m| m.kind == ModeKind::Weave)
        .unwrap();
    assert!(w3.eigenvalue.re > 0.0 && (0.2..2.0).contains(&w3.frequency_hz()));
    // Shapes: the largest component is 1; the eigenvector satisfies the
    // linear equations: (λ² M + λ C + K) x = 0.
    for m in &at5 {
        let big = m.shape.iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!((big - 1.0).abs() < 1e-12);
        let l = m.eigenvalue;
        let (k, c) = (f.stiffness(5.0), f.damping(5.0));
        for i in 0..2 {
            let r: nalgebra::Complex<f64> = (0..2)
                .map(|j| m.shape[j] * (f.m[(i, j)] * l * l + c[(i, j)] * l + k[(i, j)]))
                .sum();
            assert!(r.norm() < 1e-9 * (1.0 + l.norm_sqr()), "{r}");
        }
    }
}

#[test]
#[ignore = "10 s of simulation: run in release"]
fn the_roll_transfer_function_matches_a_simulated_slalom() {
    // Eq. 8 of the paper: roll per steering torque at a frequency. A sine
    // steering torque of 0.05 N·m at 0.8 Hz on the self-stable bicycle at
    // 5 m/s; after the transient the simulated roll is a sine whose
    // amplitude and phase match the frequency response within 1 %.
    use trike_dynamics::linear::load_vector;
    use trike_dynamics::model::Load;
    use trike_dynamics::sim::{Input, Outcome, Profile, run};
    let model = Model::new(&bicycle()).unwrap();
    let q = DVector::zeros(9);
    let f = benchmark_form(&model, &q).unwrap();
    let b = load_vector(
        &model,
        &q,
        &[Load::JointTorque {
            joint: "steer".into(),
            torque_nm: 1.0,
        }],
    )
    .unwrap();
    let (v, fhz, amp) = (5.0, 0.8, 0.05);
    let h = f.frequency_response(v, &b, 0, fhz).unwrap();
    let inputs = [Input {
        joint: "steer".into(),
        torque_nm: Profile::Sine {
            amplitude: amp,
            frequency_hz: fhz,
            t0_s: 0.0,
            cycles: 0.0,
        },
    }];
    let r = run(
        &model,
        &kicked(&model, v, 0.0),
        &inputs,
        &dopri(1e-9, 12.0, 0.01),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    // Least-squares fit of roll = a sin ωt + b cos ωt + c over the last 5 s.
    let w = 2.0 * std::f64::consts::PI * fhz;
    let tail: Vec<&trike_dynamics::sim::Sample> =
        r.samples.iter().filter(|s| s.state.t >= 7.0).collect();
    let a = DMatrix::from_fn(tail.len(), 3, |i, j| {
        let t = tail[i].state.t;
        [(w * t).sin(), (w * t).cos(), 1.0][j]
    });
    let y = DVector::from_fn(tail.len(), |i, _| tail[i].state.q[Coord::Roll as usize]);
    let coef = a.svd(true, true).solve(&y, 1e-14).unwrap();
    // sin response: x(t) = |H| amp sin(ωt + arg H) = amp (Re H sin + Im H cos).
    let sim = nalgebra::Complex::new(coef[0], coef[1]) / amp;
    let err = (sim - h).norm() / h.norm();
    eprintln!(
        "roll/torque at {fhz} Hz, {v} m/s: linear {h:.6e} (|H| {:.5} rad/(N m), lag {:.4} s), simulated {sim:.6e}; error {err:.2e}",
        h.norm(),
        -h.arg() / w
    );
    assert!(err < 0.01, "{err}");
}

#[test]
#[ignore = "prints the realistic-track table of docs/validation.md: run in release"]
fn a_realistic_track_changes_the_bicycle_term_by_term() {
    // The split-front 2F1R at tracks up to 0.5 m against the bicycle: each
    // matrix entry's difference, the closed-form steer-mass term, and the
    // weave and capsize speeds.
    let bike = form_at(&DVector::zeros(9));
    let (lambda, c, w) = (std::f64::consts::PI / 10.0, 0.08, 1.02);
    let k = (3.0 + 0.28 / 0.35_f64.powi(2)) * (lambda.cos() * (1.0 + c / w)).powi(2);
    let speeds = |f: &BenchmarkForm| {
        let cr = f.stability_crossings(0.1, 10.0, 99).unwrap();
        let find = |osc: bool, stab: bool| {
            cr.iter()
                .find(|x| x.oscillatory == osc && x.stabilising == stab)
                .map_or(f64::NAN, |x| x.speed_mps)
        };
        (find(true, true), find(false, false))
    };
    let (wb, cb) = speeds(&bike);
    eprintln!(
        "| track m | ΔM φφ | ΔM φδ | ΔM δδ | closed form ΔM δδ | ΔC₁ φφ | ΔC₁ φδ | ΔC₁ δφ | ΔC₁ δδ | ΔK₀ φφ | ΔK₀ φδ | ΔK₀ δδ | ΔK₂ φδ | ΔK₂ δδ | weave m/s | capsize m/s |"
    );
    eprintln!(
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    eprintln!("| bicycle | | | | | | | | | | | | | | {wb:.4} | {cb:.4} |");
    for track in [0.001, 0.1, 0.2, 0.3, 0.4, 0.5] {
        let model = Model::new(&split_front(track)).unwrap();
        let f = benchmark_form(&model, &DVector::zeros(model.n_coords())).unwrap();
        let (dm, dc, dk0, dk2) = (
            &f.m - &bike.m,
            &f.c1 - &bike.c1,
            &f.k0 - &bike.k0,
            &f.k2 - &bike.k2,
        );
        let (wt, ct) = speeds(&f);
        let closed = k * (0.5 * track).powi(2);
        eprintln!(
            "| {track} | {:.2e} | {:.2e} | {:.4e} | {:.4e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {wt:.4} | {ct:.4} |",
            dm[(0, 0)],
            dm[(0, 1)],
            dm[(1, 1)],
            closed,
            dc[(0, 0)],
            dc[(0, 1)],
            dc[(1, 0)],
            dc[(1, 1)],
            dk0[(0, 0)],
            dk0[(0, 1)],
            dk0[(1, 1)],
            dk2[(0, 1)],
            dk2[(1, 1)]
        );
        assert!(
            (dm[(1, 1)] - closed).abs() < 1e-3 * closed,
            "{track}: {} {closed}",
            dm[(1, 1)]
        );
        // C₁: the same term times (v/w)/(1 + c/w) in the steer row; all
        // other entries unchanged to the differences' round-off.
        let closed_c = closed / ((1.0 + c / w) * w);
        assert!(
            (dc[(1, 1)] - closed_c).abs() < 1e-3 * closed_c,
            "{track}: {} {closed_c}",
            dc[(1, 1)]
        );
        let mut rest = [dm.clone(), dc.clone()];
        rest[0][(1, 1)] = 0.0;
        rest[1][(1, 1)] = 0.0;
        let others = rest
            .iter()
            .map(|m| m.amax())
            .fold(dk0.amax().max(dk2.amax()), f64::max);
        assert!(others < 1e-7, "{track}: {others}");
    }
}

/// The benchmark bicycle as a 2F1R with kingpins: the front wheel split in
/// two halves `track` apart, each on a massless knuckle steering about its
/// own kingpin — the benchmark's steer axis moved sideways by ±track/2 —
/// carried by a massless carrier sliding along the frame's z axis; the
/// knuckles are tied to the fork (now the handlebar: it keeps the front
/// frame's mass) by lateral S–S tie rods forming parallelograms (no
/// Ackermann, no bump steer at the design position); the carriers are tied
/// by S–S links to a massless rocker pivoted on the frame about x (free
/// tilt). Internal coordinates: steer, rocker angle.
fn kingpin_front(track: f64) -> ModelSpec {
    let mut s = bicycle();
    let z = Unit::new_normalize(Vector3::z());
    let x = Unit::new_normalize(Vector3::x());
    let steer = s.linkage.joints[0].clone();
    let axis = steer.axis.unwrap();
    let lower = steer.at;
    let front = s.linkage.wheels.remove(0);
    let half = s.wheels.remove(0);
    let c = front.center;
    let arm = Vector3::new(-0.1, 0.0, 0.0); // steering arms, fork and knuckles
    let (a, h) = (0.05, 0.1); // rocker half-length, link length
    let joint = |name: &str, kind, b: [&str; 2], at: Point3<f64>, axis| JointSpec {
        name: name.into(),
        kind,
        bodies: [b[0].into(), b[1].into()],
        at,
        axis,
        axis2: None,
    };
    s.linkage.bodies.push("rocker".into());
    s.linkage.joints.push(joint(
        "tilt",
        JointKind::Revolute,
        ["body", "rocker"],
        c,
        Some(x),
    ));
    let mut wheels = Vec::new();
    let mut masses = Vec::new();
    for (side, sy) in [("l", 1.0), ("r", -1.0)] {
        let off = Vector3::new(0.0, sy * 0.5 * track, 0.0);
        let (carrier, knuckle, rod, link) = (
            format!("carrier_{side}"),
            format!("knuckle_{side}"),
            format!("tierod_{side}"),
            format!("link_{side}"),
        );
        s.linkage
            .bodies
            .extend([carrier.clone(), knuckle.clone(), rod.clone(), link.clone()]);
        s.linkage.joints.extend([
            joint(
                &format!("slide_{side}"),
                JointKind::Prismatic,
                ["body", &carrier],
                lower + off,
                Some(z),
            ),
            joint(
                &format!("kingpin_{side}"),
                JointKind::Revolute,
                [&carrier, &knuckle],
                lower + off,
                Some(axis),
            ),
            joint(
                &format!("rod_inner_{side}"),
                JointKind::Spherical,
                ["fork", &rod],
                lower + arm,
                None,
            ),
            joint(
                &format!("rod_outer_{side}"),
                JointKind::Spherical,
                [&rod, &knuckle],
                lower + arm + off,
                None,
            ),
            joint(
                &format!("rocker_end_{side}"),
                JointKind::Spherical,
                ["rocker", &link],
                c + Vector3::new(0.0, sy * a, 0.0),
                None,
            ),
            joint(
                &format!("carrier_eye_{side}"),
                JointKind::Spherical,
                [&link, &carrier],
                c + Vector3::new(0.0, sy * a, h),
                None,
            ),
        ]);
        wheels.push(WheelSpec {
            name: format!("front_{side}"),
            body: knuckle,
            center: c + off,
            ..front.clone()
        });
        masses.push(WheelMass {
            wheel: format!("front_{side}"),
            mass_kg: 0.5 * half.mass_kg,
            axial_inertia_kgm2: 0.5 * half.axial_inertia_kgm2,
            diametral_inertia_kgm2: 0.5 * half.diametral_inertia_kgm2,
        });
    }
    wheels.append(&mut s.linkage.wheels);
    s.linkage.wheels = wheels;
    masses.append(&mut s.wheels);
    s.wheels = masses;
    s.coordinates.push(InternalCoordinate::JointAngle {
        joint: "tilt".into(),
    });
    s
}

/// Largest eigenvalue distance over 0…10 m/s (101 speeds) between two
/// benchmark forms.
fn eigen_distance(a: &BenchmarkForm, b: &BenchmarkForm) -> f64 {
    let mut worst = 0.0_f64;
    for k in 0..=100 {
        let v = 0.1 * k as f64;
        let (x, y) = (a.eigenvalues(v).unwrap(), b.eigenvalues(v).unwrap());
        assert_eq!(x.len(), y.len());
        for (p, q) in x.iter().zip(&y) {
            worst = worst.max((p - q).norm());
        }
    }
    worst
}

#[test]
fn a_2f1r_with_kingpins_and_a_1_mm_track_has_the_benchmark_eigenvalues() {
    // The issue's case: massless arms, free tilt, no Ackermann, a 1 mm
    // track, each front wheel half of the benchmark's. With kingpins each
    // half wheel moves exactly as the bicycle's front wheel shifted
    // sideways by ±t/2; what is left is physical and of order t²: the two
    // half wheels ±t/2 apart move fore and aft with the frame's yaw rate
    // ψ̇ = (v δ + c δ̇) cos λ / w, adding J (t/2)² cos²λ (c/w)² to the
    // steer mass and J (t/2)² cos²λ (c/w) / w to C₁ δδ (J = m_F +
    // I_Fyy/r_F²: translation and differential spin). Every other entry
    // agrees to the round-off of the differences.
    let bike = form_at(&DVector::zeros(9));
    let (lambda, c, w) = (std::f64::consts::PI / 10.0, 0.08, 1.02);
    let j = 3.0 + 0.28 / 0.35_f64.powi(2);
    let mut rows = Vec::new();
    for track in [1e-3, 5e-4] {
        let model = Model::new(&kingpin_front(track)).unwrap();
        assert_eq!(model.independent_coords(), &[4, 6]);
        let trike = benchmark_form(&model, &DVector::zeros(model.n_coords())).unwrap();
        assert!(trike.coupling < 1e-9 && trike.reference_residual < 1e-9);
        let dm = j * (0.5 * track).powi(2) * (lambda.cos() * c / w).powi(2);
        let dc = dm / c;
        let (mm, cc) = (&trike.m - &bike.m, &trike.c1 - &bike.c1);
        assert!((mm[(1, 1)] - dm).abs() < 1e-3 * dm, "{} {dm}", mm[(1, 1)]);
        assert!((cc[(1, 1)] - dc).abs() < 1e-3 * dc, "{} {dc}", cc[(1, 1)]);
        let mut rest = [mm, cc, &trike.k0 - &bike.k0, &trike.k2 - &bike.k2];
        rest[0][(1, 1)] = 0.0;
        rest[1][(1, 1)] = 0.0;
        // Round-off of the differences grows as the tie rods (t/2 long)
        // shrink.
        let others = rest.iter().map(|m| m.amax()).fold(0.0, f64::max);
        assert!(others < 1e-7, "{others}");
        // The benchmark with the two closed-form terms added.
        let mut corrected = bike.clone();
        corrected.m[(1, 1)] += dm;
        corrected.c1[(1, 1)] += dc;
        let (raw, fixed) = (
            eigen_distance(&bike, &trike),
            eigen_distance(&corrected, &trike),
        );
        eprintln!(
            "kingpin 2F1R, track {track:.0e} m: eigenvalues within {raw:.3e} 1/s of the benchmark; {fixed:.3e} with the closed-form t² terms; other entries {others:.1e}"
        );
        rows.push((raw, fixed));
    }
    // 1 mm: within 1e-5 (the t² terms give 3.4e-6, castering at 10 m/s)
    // and within 1e-6 once they are added; 0.5 mm: within 1e-6 as is.
    assert!(rows[0].0 < 1e-5 && rows[0].1 < 1e-6, "{rows:?}");
    assert!(rows[1].0 < 1e-6, "{rows:?}");
    let ratio = rows[0].0 / rows[1].0;
    assert!((3.6..4.4).contains(&ratio), "t² convergence: {rows:?}");
}

#[test]
fn rk43_conserves_energy_and_converges_with_its_tolerance() {
    // The routes' integrator on the conservative Whipple bicycle over 1 s:
    // the energy drift and the distance to a DOPRI5 run at 1e-10 fall with
    // the tolerance, four evaluations a step.
    use trike_dynamics::sim::{Integrator, Outcome, run};
    let model = Model::new(&bicycle()).unwrap();
    let start = kicked(&model, 4.6, 0.5);
    let reference = run(&model, &start, &[], &dopri(1e-10, 1.0, 0.05)).unwrap();
    let mut last = (f64::INFINITY, f64::INFINITY);
    for rtol in [1e-5, 1e-7, 1e-9] {
        let mut opts = dopri(rtol, 1.0, 0.05);
        opts.integrator = Integrator::Rk43 {
            rtol,
            atol: rtol * 1e-2,
            max_step_s: 0.1,
        };
        let r = run(&model, &start, &[], &opts).unwrap();
        assert_eq!(r.outcome, Outcome::Completed);
        assert_eq!(r.samples.len(), reference.samples.len());
        let d = energy_drift(&r);
        let dist = r
            .samples
            .iter()
            .zip(&reference.samples)
            .map(|(a, b)| (&a.state.u - &b.state.u).amax())
            .fold(0.0, f64::max);
        eprintln!(
            "RK43 rtol {rtol:e}: drift {d:.3e}, distance {dist:.3e}, {:?}",
            r.stats
        );
        assert!(d < 100.0 * rtol && dist < 100.0 * rtol, "{d} {dist}");
        assert!(d < last.0 && dist < last.1, "falls with the tolerance");
        // Four evaluations an attempt after the first, and one more after
        // a step whose projection moved the state.
        let attempts = r.stats.accepted_steps + r.stats.rejected_steps;
        assert!(
            r.stats.evaluations > 4 * attempts
                && r.stats.evaluations <= 1 + 4 * attempts + r.stats.accepted_steps,
            "{:?}",
            r.stats
        );
        last = (d, dist);
    }
}

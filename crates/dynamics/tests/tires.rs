//! The benchmark bicycle on tires: with a linear tire made very stiff the
//! weave and capsize speeds approach the rolling-contact benchmark's, and a
//! simulated run on tires stays finite and conserves what it should.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use nalgebra::DVector;
use trike_dynamics::linear::{crossings_of, state_space};
use trike_dynamics::model::{Coord, Model};

const WEAVE: f64 = 4.292_382_536_341_11;
const CAPSIZE: f64 = 6.024_262_015_388_37;

/// Weave and capsize speeds of the bicycle on tires of stiffness `s`.
fn critical_speeds(s: f64) -> (f64, f64) {
    let model = Model::new(&common::bicycle_on_tires(s)).unwrap();
    let q = model
        .static_equilibrium(&DVector::zeros(model.n_coords()))
        .unwrap();
    let eig = |v: f64| state_space(&model, &q, v, None)?.eigenvalues();
    let c = crossings_of(&eig, 3.0, 7.0, 8, 0.0, 1e-7).unwrap();
    let weave = c
        .iter()
        .find(|x| x.oscillatory && x.stabilising)
        .map(|x| x.speed_mps)
        .unwrap();
    let capsize = c
        .iter()
        .find(|x| !x.oscillatory && !x.stabilising)
        .map(|x| x.speed_mps)
        .unwrap();
    (weave, capsize)
}

#[test]
fn on_tires_the_model_has_every_rate_as_a_speed_and_a_static_equilibrium() {
    let model = Model::new(&common::bicycle_on_tires(100.0)).unwrap();
    assert!(model.has_tires());
    assert_eq!(model.n_speeds(), model.n_coords());
    assert_eq!(model.n_aux(), 4);
    assert_eq!(model.independent_coords(), &[2, 4, 5, 6]);
    let q = model
        .static_equilibrium(&DVector::zeros(model.n_coords()))
        .unwrap();
    // The static deflections carry the weight: 94 kg × g over two radial
    // springs of 1e6 N/m.
    let sink = -q[Coord::Z as usize];
    assert!(
        sink > 0.0 && (sink - 94.0 * 9.81 / 2e6).abs() < 3e-4,
        "{sink}"
    );
    assert!(q[Coord::Roll as usize].abs() < 1e-12 && q[6].abs() < 1e-12);
    // Straight running at that pose is a steady motion with zero slips.
    let ss = state_space(&model, &q, 5.0, Some("steer")).unwrap();
    assert!(ss.reference_residual < 1e-6, "{}", ss.reference_residual);
    let u = model.forward_speeds(&q, 5.0).unwrap();
    assert!(model.steady_slips(&q, &u).unwrap().amax() < 1e-12);
}

#[test]
#[ignore = "linearisations at many speeds: run in release"]
fn stiff_tires_give_the_benchmark_weave_and_capsize_speeds() {
    // The check: within 0.1 % with a very stiff tire, the error
    // shrinking as the stiffness grows.
    let mut errors = Vec::new();
    for s in [30.0, 300.0, 3000.0] {
        let (w, c) = critical_speeds(s);
        let (ew, ec) = ((w - WEAVE).abs() / WEAVE, (c - CAPSIZE).abs() / CAPSIZE);
        eprintln!("stiffness {s}/rad: weave {w:.6} m/s ({ew:.2e}), capsize {c:.6} m/s ({ec:.2e})");
        errors.push(ew.max(ec));
    }
    assert!(errors[2] < 1e-3, "{errors:?}");
    assert!(errors[2] < errors[1] && errors[1] < errors[0], "{errors:?}");
}

#[test]
fn steady_circle_indexes_on_analytic_values() {
    use trike_dynamics::trim::{acceleration_index, roll_index, steering_ratio};
    assert_eq!(roll_index(2.5, 0.5), 5.0);
    assert_eq!(acceleration_index(3.0, 10.0, 50.0), 1.5);
    assert_eq!(steering_ratio(0.02, 0.01, 0.1), 1.1);
    assert_eq!(steering_ratio(0.01, 0.01, 0.1), 1.0);
}

#[test]
#[ignore = "Newton on the full model: run in release"]
fn a_gentle_steady_turn_matches_the_linear_steady_turn_relation() {
    // Trim of the benchmark on stiff tires at 5 m/s on a 200 m circle
    // (roll ≈ 0.7°): the steering torque per roll angle equals the linear
    // benchmark's steady-turn relation from K = g K₀ + v² K₂ (the roll row
    // gives δ/φ = −K_φφ/K_φδ, the steer row τ/φ = K_δφ + K_δδ δ/φ) within
    // 1 %.
    use trike_dynamics::trim::{TurnSpec, steady_turn};
    let v = 5.0;
    let rolling = {
        let mut s = common::bicycle_on_tires(1.0);
        s.tires.clear();
        Model::new(&s).unwrap()
    };
    let form = trike_dynamics::linear::benchmark_form(&rolling, &DVector::zeros(9)).unwrap();
    let k = form.stiffness(v);
    let delta_per_phi = -k[(0, 0)] / k[(0, 1)];
    let tau_per_phi = k[(1, 0)] + k[(1, 1)] * delta_per_phi;
    let model = Model::new(&common::bicycle_on_tires(3000.0)).unwrap();
    let spec = TurnSpec {
        speed_mps: v,
        radius_m: 200.0,
        steer_joint: "steer".into(),
        drive_wheel: "rear".into(),
    };
    let t = steady_turn(&model, &spec, None).unwrap();
    let phi = t.roll_rad;
    let ours = t.steer_torque_nm / phi;
    let kinematic = -(v * v / (9.81 * 200.0)).atan();
    eprintln!(
        "trim: roll {:.5}° (kinematic {:.5}°), steer {:.5}°, τ {:.5} N·m, τ/φ {ours:.4} vs linear {tau_per_phi:.4} N·m/rad; δ/φ {:.5} vs {delta_per_phi:.5}; {} iterations, residual {:.1e}",
        phi.to_degrees(),
        kinematic.to_degrees(),
        t.q[6].to_degrees(),
        t.steer_torque_nm,
        t.q[6] / phi,
        t.iterations,
        t.residual
    );
    assert!(phi < 0.0, "turning left leans left");
    assert!(
        (ours - tau_per_phi).abs() < 0.01 * tau_per_phi.abs(),
        "{ours} {tau_per_phi}"
    );
    assert!((t.q[6] / phi - delta_per_phi).abs() < 0.01 * delta_per_phi.abs());
}

#[test]
#[ignore = "Newton on the full model: run in release"]
fn toroidal_tires_lean_further_by_h_over_h_minus_rho() {
    // Tire-width correction of the steady-turn roll: with a crown radius ρ
    // the contact sits under the crown's centre, so the centre of mass
    // (height h) balances over a point that moves sideways by ρ sin φ and
    // the vehicle must lean by φ with (h − ρ) sin φ / ((h − ρ) cos φ + ρ)
    // = tan θ, θ the knife-edge balance angle: at small angles
    // φ ≈ θ h/(h − ρ). The benchmark on stiff tires at 4 m/s on a 100 m
    // circle, knife edges against ρ = 0.05 m on both wheels.
    use trike_dynamics::trim::{TurnSpec, steady_turn};
    let spec = TurnSpec {
        speed_mps: 4.0,
        radius_m: 100.0,
        steer_joint: "steer".into(),
        drive_wheel: "rear".into(),
    };
    let roll = |rho: f64| {
        let mut s = common::bicycle_on_tires(3000.0);
        for w in &mut s.linkage.wheels {
            w.crown_radius_m = rho;
        }
        let m = Model::new(&s).unwrap();
        steady_turn(&m, &spec, None).unwrap().roll_rad
    };
    let (phi0, phi1) = (roll(0.0), roll(0.05));
    // Height of the total centre of mass (Meijaard et al. 2007, Table 1).
    let h = (85.0 * 0.9 + 4.0 * 0.7 + 3.0 * 0.35 + 2.0 * 0.3) / 94.0;
    let predicted = h / (h - 0.05);
    let ratio = phi1 / phi0;
    eprintln!(
        "roll {:.5}° knife edge, {:.5}° with ρ = 0.05 m: ratio {ratio:.5}, h/(h − ρ) = {predicted:.5}",
        phi0.to_degrees(),
        phi1.to_degrees()
    );
    // The correction (ratio − 1) within 10 % of h/(h − ρ) − 1 (6.6 % against
    // 6.2 %): the rest is what the rigid-body estimate leaves out — the
    // crown moving the front contact (trail) and the wheels' gyroscopic
    // moments.
    assert!(
        ((ratio - 1.0) - (predicted - 1.0)).abs() < 0.1 * (predicted - 1.0),
        "{ratio} {predicted}"
    );
}

#[test]
#[ignore = "Newton on the full model: run in release"]
fn the_linearisation_about_a_trim_continues_the_straight_running_one() {
    // About a straight-running trim the linear equations are those of
    // `state_space`; about ever gentler turns the eigenvalues approach
    // them; about a real turn the trim is an equilibrium of the full
    // equations (no state rate left).
    use trike_dynamics::linear::{state_space, state_space_about_trim};
    use trike_dynamics::trim::{TurnSpec, steady_turn};
    let model = Model::new(&common::bicycle_on_tires(20.0)).unwrap();
    let q = model
        .static_equilibrium(&DVector::zeros(model.n_coords()))
        .unwrap();
    let v = 5.0;
    let straight = state_space(&model, &q, v, Some("steer")).unwrap();
    let spec = |r: f64| TurnSpec {
        speed_mps: v,
        radius_m: r,
        steer_joint: "steer".into(),
        drive_wheel: "rear".into(),
    };
    let eig = |r: f64| {
        let t = steady_turn(&model, &spec(r), None).unwrap();
        let ss = state_space_about_trim(&model, &t, &spec(r)).unwrap();
        assert!(
            ss.reference_residual < 1e-6,
            "R {r}: {}",
            ss.reference_residual
        );
        assert_eq!(ss.a.shape(), straight.a.shape());
        ss.eigenvalues().unwrap()
    };
    let e0 = straight.eigenvalues().unwrap();
    let dist = |e: &[nalgebra::Complex<f64>]| {
        e.iter()
            .zip(&e0)
            .map(|(a, b)| (a - b).norm() / (1.0 + b.norm()))
            .fold(0.0, f64::max)
    };
    let d_inf = dist(&eig(f64::INFINITY));
    let d_far = dist(&eig(5000.0));
    let d_near = dist(&eig(100.0));
    eprintln!(
        "eigenvalue distance from straight running: R ∞ {d_inf:.2e}, 5000 m {d_far:.2e}, 100 m {d_near:.2e}"
    );
    assert!(d_inf < 1e-6, "{d_inf}");
    assert!(d_far < d_near && d_far < 1e-2, "{d_far} {d_near}");
}

#[test]
fn each_sample_carries_the_steer_angles_of_its_channels() {
    // A run's samples record each tire's steer angle from the pose solve of
    // their energy; it equals the channels' steer angle at the sample's
    // state (their poses solved from other starts, so to round-off), and
    // the front wheel's follows the steer coordinate's sign.
    use trike_dynamics::sim::{Input, Integrator, Profile, Simulation, State, run};
    let model = Model::new(&common::bicycle_on_tires(1.0)).unwrap();
    let q0 = model
        .static_equilibrium(&DVector::zeros(model.n_coords()))
        .unwrap();
    let u0 = model.forward_speeds(&q0, 5.0).unwrap();
    let steer = Input {
        joint: "steer".into(),
        torque_nm: Profile::Pulse {
            t0_s: 0.05,
            t1_s: 0.15,
            value: 2.0,
        },
    };
    let opts = Simulation {
        integrator: Integrator::Dopri5 {
            rtol: 1e-6,
            atol: 1e-6,
            max_step_s: 0.01,
        },
        duration_s: 0.4,
        output_step_s: 0.02,
        ..Simulation::default()
    };
    let r = run(&model, &State::new(0.0, q0, u0), &[steer], &opts).unwrap();
    assert_eq!(r.samples.len(), 21);
    let mut turned = 0;
    for s in &r.samples {
        let st = &s.state;
        let ch = model.channels(&st.q, &st.u, &st.aux).unwrap();
        assert_eq!(s.wheel_steer_rad.len(), ch.wheels.len());
        assert_eq!(ch.wheels.len(), 2);
        for (a, w) in s.wheel_steer_rad.iter().zip(&ch.wheels) {
            assert!((a - w.steer_rad).abs() < 1e-12, "{a} {}", w.steer_rad);
        }
        let delta = st.q[6];
        if delta.abs() > 1e-4 {
            turned += 1;
            assert_eq!(
                s.wheel_steer_rad[0].signum(),
                delta.signum(),
                "t = {}",
                st.t
            );
        }
    }
    assert!(turned > 5, "the pulse turns the handlebar");
}

//! Drive, brake and speed hold: a wheel torque accelerates the upright
//! benchmark bicycle exactly as `T / (r m_e)`, and the PI speed hold gives
//! its closed-form critically damped response.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use nalgebra::DVector;
use trike_dynamics::control::{Controller, SpeedHold, WheelDrive};
use trike_dynamics::model::{Coord, Model};
use trike_dynamics::sim::{Integrator, Outcome, Profile, Simulation, State, run_controlled};

fn opts(duration_s: f64, output_step_s: f64) -> Simulation {
    Simulation {
        integrator: Integrator::Dopri5 {
            rtol: 1e-10,
            atol: 1e-10,
            max_step_s: 0.05,
        },
        duration_s,
        output_step_s,
        ..Default::default()
    }
}

/// `m + I_R/r_R² + I_F/r_F²` of the benchmark (Meijaard et al. 2007,
/// Table 1): 94 kg + 0.12/0.3² + 0.28/0.35².
const M_E: f64 = 94.0 + 0.12 / 0.09 + 0.28 / 0.1225;

fn upright(model: &Model, v: f64) -> State {
    let q = model.assemble(&DVector::zeros(model.n_coords())).unwrap();
    let u = model.forward_speeds(&q, v).unwrap();
    State::new(0.0, q, u)
}

#[test]
fn the_longitudinal_inertia_is_the_mass_plus_the_wheels_spin() {
    let model = Model::new(&common::bicycle()).unwrap();
    assert!((model.longitudinal_inertia_kg() - M_E).abs() < 1e-12);
    assert!((model.total_mass() - 94.0).abs() < 1e-12);
}

#[test]
fn a_rear_drive_torque_accelerates_the_upright_bicycle_at_t_over_r_me() {
    let model = Model::new(&common::bicycle()).unwrap();
    let drive = WheelDrive::new(&model, "rear", Profile::Constant { value: 12.0 }).unwrap();
    let c: [&dyn Controller; 1] = [&drive];
    let r = run_controlled(&model, &upright(&model, 3.0), &[], &c, &opts(1.0, 0.25)).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    let a = 12.0 / (0.3 * M_E);
    for s in &r.samples {
        let v = 3.0 + a * s.state.t;
        assert!(
            (s.forward_speed_mps - v).abs() < 1e-8,
            "t {} s: {} vs {v}",
            s.state.t,
            s.forward_speed_mps
        );
        assert!(s.state.q[Coord::Roll as usize].abs() < 1e-12);
        assert_eq!(s.controls, vec![12.0]);
    }
    // A brake torque decelerates by the same law.
    let brake = WheelDrive::new(&model, "rear", Profile::Constant { value: -6.0 }).unwrap();
    let c: [&dyn Controller; 1] = [&brake];
    let r = run_controlled(&model, &upright(&model, 3.0), &[], &c, &opts(1.0, 1.0)).unwrap();
    let last = r.samples.last().unwrap();
    assert!((last.forward_speed_mps - (3.0 - 6.0 / (0.3 * M_E))).abs() < 1e-8);
}

#[test]
fn the_speed_hold_follows_its_critically_damped_closed_form() {
    let model = Model::new(&common::bicycle()).unwrap();
    let tau = 0.4;
    let hold = SpeedHold::new(
        &model,
        "rear",
        Profile::Constant { value: 4.0 },
        tau,
        1e3,
        1e3,
    )
    .unwrap();
    assert!((hold.kp() - 2.0 * M_E * 0.3 / tau).abs() < 1e-9);
    let c: [&dyn Controller; 1] = [&hold];
    let r = run_controlled(&model, &upright(&model, 3.0), &[], &c, &opts(3.0, 0.1)).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    for s in &r.samples {
        let t = s.state.t;
        let v = 4.0 - (1.0 + t / tau) * (-t / tau).exp();
        assert!(
            (s.forward_speed_mps - v).abs() < 1e-7,
            "t {t} s: {} vs {v}",
            s.forward_speed_mps
        );
        assert!(s.forward_speed_mps <= 4.0 + 1e-9, "no overshoot");
    }
    // The torque starts at zero (bumpless start) and decays to zero: no
    // drag on rolling wheels.
    assert!(r.samples[0].controls[0].abs() < 1e-9);
    assert!(r.samples.last().unwrap().controls[0].abs() < 0.05 * hold.kp());
}

#[test]
fn a_saturated_speed_hold_accelerates_at_its_torque_limit_without_windup() {
    let model = Model::new(&common::bicycle()).unwrap();
    let limit = 5.0;
    let hold = SpeedHold::new(
        &model,
        "rear",
        Profile::Constant { value: 4.0 },
        0.2,
        limit,
        limit,
    )
    .unwrap();
    let c: [&dyn Controller; 1] = [&hold];
    let r = run_controlled(&model, &upright(&model, 3.0), &[], &c, &opts(8.0, 0.05)).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    let a = limit / (0.3 * M_E);
    // Saturated after a few milliseconds of integral action: the speed
    // rises at the limit's acceleration.
    let at = |t: f64| r.samples.iter().find(|s| s.state.t >= t).unwrap();
    let (s1, s2) = (at(0.5), at(2.5));
    assert!((s1.controls[0] - limit).abs() < 1e-12);
    assert!((s2.controls[0] - limit).abs() < 1e-12);
    let rate = (s2.forward_speed_mps - s1.forward_speed_mps) / (s2.state.t - s1.state.t);
    assert!((rate - a).abs() < 1e-8 * a.max(1.0), "{rate} vs {a}");
    // The anti-windup keeps the overshoot small and the speed settles.
    let peak = r
        .samples
        .iter()
        .map(|s| s.forward_speed_mps)
        .fold(f64::MIN, f64::max);
    assert!(peak < 4.0 + 0.02, "overshoot {}", peak - 4.0);
    assert!((r.samples.last().unwrap().forward_speed_mps - 4.0).abs() < 1e-3);
    assert!(
        r.samples
            .iter()
            .all(|s| s.controls[0].abs() <= limit + 1e-12)
    );
}

#[test]
fn bad_controllers_are_refused_with_the_reason() {
    let model = Model::new(&common::bicycle()).unwrap();
    let c = Profile::Constant { value: 1.0 };
    assert!(WheelDrive::new(&model, "middle", c.clone()).is_err());
    assert!(SpeedHold::new(&model, "rear", c.clone(), 0.0, 1.0, 1.0).is_err());
    assert!(SpeedHold::new(&model, "rear", c.clone(), 1.0, -1.0, 1.0).is_err());
    assert!(
        SpeedHold::new(
            &model,
            "rear",
            Profile::Constant { value: f64::NAN },
            1.0,
            1.0,
            1.0
        )
        .is_err()
    );
}

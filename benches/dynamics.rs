//! Dynamics benches (issue 7): the linearisation about upright straight
//! running with eigenvalues at 101 speeds (0…10 m/s) for the benchmark
//! bicycle and the research trike (springs preloaded for equilibrium), and
//! 10 s free-motion simulations with the default error-controlled
//! integrator (Dormand–Prince 5(4), rtol 1e-8, atol 1e-8, 10 ms output).
//! In-process baseline: one evaluation of Kane's `M(q)` and `F(q, u)` at
//! the reference state of the same vehicle. Each vehicle is loaded and
//! lowered once through the library API (`trikelab::Vehicle`); the `api_`
//! benches time the API's own analyses on it: `Vehicle::stability` at the
//! same 101 speeds (benchmark form, eigenvalues, named modes, both crossing
//! scans refined by bisection) and `Vehicle::simulate` over the same 10 s
//! (the run from the static equilibrium and its channel table).

#![allow(clippy::unwrap_used, clippy::expect_used)]

/// The `trike` binary's allocator, so that the figures are the command's
/// (docs/decisions/0004-allocator.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use trike_dynamics::linear::benchmark_form;
use trike_dynamics::model::{Coord, Model};
use trike_dynamics::sim::{Simulation, State, run};
use trikelab::Vehicle;
use trikelab::vehicle::Contact;
use trikelab::vehicle::dynamics::{SimulateOptions, StabilityOptions};

/// Simulated time of the simulation benches: 10 s under `cargo bench`;
/// under `cargo test --benches` (criterion's test mode, debug build, one
/// iteration each) a 0.5 s smoke run keeps CI fast.
fn sim_seconds() -> f64 {
    if std::env::args().any(|a| a == "--bench") {
        10.0
    } else {
        0.5
    }
}

fn vehicle(file: &str) -> Vehicle {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/vehicles")
        .join(file);
    Vehicle::load(&path).expect("vehicle file")
}

fn load(v: &Vehicle, contact: Contact) -> Model {
    v.dynamics(contact).expect("dynamics model").model.clone()
}

/// Upright straight running at `v` m/s with a roll-rate kick (rad/s).
fn start(model: &Model, v: f64, kick: f64) -> State {
    let q = model.assemble(&DVector::zeros(model.n_coords())).unwrap();
    let mut u = model.forward_speeds(&q, v).unwrap();
    u[model.speed_of(Coord::Roll as usize).unwrap()] = kick;
    State::new(0.0, q, u)
}

fn bench_vehicle(c: &mut Criterion, name: &str, file: &str, v: f64, kick: f64) {
    let vehicle = vehicle(file);
    let model = load(&vehicle, Contact::Rolling);
    let s0 = start(&model, v, kick);
    let speeds: Vec<f64> = (0..=100).map(|k| 0.1 * k as f64).collect();
    let mut g = c.benchmark_group(format!("dynamics_{name}"));
    g.sample_size(10);
    g.bench_function("baseline_kane_once", |b| {
        b.iter(|| black_box(model.kane(&s0.q, &s0.u, 1.0).unwrap().0[(0, 0)]))
    });
    g.bench_function("linearise_and_eigen_101_speeds", |b| {
        b.iter(|| {
            let f = benchmark_form(&model, &DVector::zeros(model.n_coords())).unwrap();
            let mut s = 0.0;
            for v in &speeds {
                s += f.eigenvalues(*v).unwrap()[0].re;
            }
            black_box(s)
        })
    });
    let opts = Simulation {
        duration_s: sim_seconds(),
        ..Default::default()
    };
    g.bench_function("free_motion_10_s_dopri5", |b| {
        b.iter(|| black_box(run(&model, &s0, &[], &opts).unwrap().stats.evaluations))
    });
    let stability = StabilityOptions {
        speeds_mps: speeds.clone(),
        rolling: true,
        ..Default::default()
    };
    g.bench_function("api_stability_101_speeds", |b| {
        b.iter(|| black_box(vehicle.stability(&stability).unwrap().capsize_speed_mps))
    });
    let simulate = SimulateOptions {
        kick: trike_dynamics::analysis::KickOptions {
            speed_mps: v,
            roll_rate_radps: kick,
            simulation: opts,
            ..Default::default()
        },
        rolling: true,
    };
    g.bench_function("api_simulate_10_s_dopri5", |b| {
        b.iter(|| black_box(vehicle.simulate(&simulate).unwrap().stats.evaluations))
    });
    g.finish();
}

/// Issue 8: the research trike on its Magic Formula tires, 10 s at
/// 30 km/h from the static equilibrium after a small roll kick, samples
/// every 1 ms; and the linearisation on tires at one speed.
fn bench_on_tires(c: &mut Criterion) {
    let model = load(&vehicle("research_2f1r.toml"), Contact::AsFile);
    let q = model
        .static_equilibrium(&DVector::zeros(model.n_coords()))
        .unwrap();
    let mut u = model.forward_speeds(&q, 30.0 / 3.6).unwrap();
    u[Coord::Roll as usize] = 0.01;
    let s0 = State::new(0.0, q.clone(), u);
    let opts = Simulation {
        output_step_s: 1e-3,
        duration_s: sim_seconds(),
        ..Default::default()
    };
    let mut g = c.benchmark_group("dynamics_research_2f1r_tires");
    g.sample_size(10);
    let aux = model.steady_slips(&s0.q, &s0.u).unwrap();
    g.bench_function("baseline_full_kane_once", |b| {
        b.iter(|| black_box(model.full_kane(&s0.q, &s0.u, &aux, &[]).unwrap().0.0[(0, 0)]))
    });
    g.bench_function("state_space_at_one_speed", |b| {
        b.iter(|| {
            black_box(
                trike_dynamics::linear::state_space(&model, &q, 30.0 / 3.6, Some("steer_pivot"))
                    .unwrap()
                    .eigenvalues()
                    .unwrap()[0]
                    .re,
            )
        })
    });
    g.bench_function("simulation_10_s_1_ms_output", |b| {
        b.iter(|| black_box(run(&model, &s0, &[], &opts).unwrap().stats.evaluations))
    });
    // The tolerance of the validation runs (docs/validation.md): the steps
    // are then limited by the tires' spin and radial modes, not accuracy.
    let loose = Simulation {
        integrator: trike_dynamics::sim::Integrator::Dopri5 {
            rtol: 1e-6,
            atol: 1e-6,
            max_step_s: 0.05,
        },
        ..opts
    };
    g.bench_function("simulation_10_s_1_ms_output_rtol_1e-6", |b| {
        b.iter(|| black_box(run(&model, &s0, &[], &loose).unwrap().stats.evaluations))
    });
    let spec = trike_dynamics::trim::TurnSpec {
        speed_mps: 15.0 / 3.6,
        radius_m: 20.0,
        steer_joint: "steer_pivot".into(),
        drive_wheel: "rear".into(),
    };
    let warm = trike_dynamics::trim::steady_turn(&model, &spec, None).unwrap();
    g.bench_function("trim_15_kmh_20_m_from_straight_running", |b| {
        b.iter(|| {
            black_box(
                trike_dynamics::trim::steady_turn(&model, &spec, None)
                    .unwrap()
                    .steer_torque_nm,
            )
        })
    });
    let next = trike_dynamics::trim::TurnSpec {
        speed_mps: 16.0 / 3.6,
        ..spec.clone()
    };
    g.bench_function("trim_16_kmh_from_the_15_kmh_trim", |b| {
        b.iter(|| {
            black_box(
                trike_dynamics::trim::steady_turn(&model, &next, Some(&warm))
                    .unwrap()
                    .steer_torque_nm,
            )
        })
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    bench_on_tires(c);
    bench_vehicle(c, "benchmark_bicycle", "benchmark_bicycle.toml", 4.6, 0.5);
    // The research trike capsizes slowly at every speed (a real mode at
    // +1.2 1/s at 8.3 m/s; no rider yet): a 1e-6 rad/s kick keeps it within
    // the linkage's assembly range for the whole 10 s.
    bench_vehicle(c, "research_2f1r", "research_2f1r.toml", 8.3, 1e-6);
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);

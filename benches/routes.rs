//! Route benches (issue 15): the rider's gain schedule of the research
//! trike at five speeds (10–50 km/h), upright and with the turn levels of
//! a 20 m circle, and one ISO 3888-1 lane change at
//! 30 km/h on tires with the rider and the speed hold (18 s simulated),
//! by the routes' integrator (RK4 with its FSAL third-order estimate) and
//! by DOPRI5, both at the routes' default tolerance 1e-5. In-process
//! baseline: the linearisation on tires at one speed that each grid point
//! of the schedule needs.
//!
//! Under `cargo test --benches` (debug, one iteration) the run is a 10 m
//! straight, a smoke test that keeps CI fast.

#![allow(clippy::unwrap_used, clippy::expect_used)]

/// The `trike` binary's allocator, so that the figures are the command's
/// (docs/decisions/0004-allocator.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use trike_dynamics::linear::state_space;
use trike_dynamics::path::{Path as RoadPath, Segment};
use trike_dynamics::rider::RiderWeights;
use trike_dynamics::route::{Route, RouteKind, RouteOptions, run_route};
use trike_dynamics::sim::Simulation;
use trikelab::routes::{DEFAULT_RTOL, RouteIntegrator};

fn bench(c: &mut Criterion) {
    let full = std::env::args().any(|a| a == "--bench");
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/vehicles/research_2f1r.toml");
    // Lowered once through the library API, as `trike route` does.
    let vehicle = trikelab::Vehicle::load(&f).unwrap();
    let v = vehicle.route_vehicle().unwrap();
    let speeds: Vec<f64> = [10.0, 20.0, 30.0, 40.0, 50.0]
        .iter()
        .map(|k| k / 3.6)
        .collect();
    let mut g = c.benchmark_group("routes_research_2f1r");
    g.sample_size(10);
    g.bench_function("baseline_state_space_one_speed", |b| {
        b.iter(|| {
            black_box(
                state_space(&v.model, &v.q_ref, 30.0 / 3.6, Some(&v.steer_joint))
                    .unwrap()
                    .a[(0, 0)],
            )
        })
    });
    g.bench_function("rider_schedule_5_speeds", |b| {
        b.iter(|| {
            black_box(
                v.schedule(&speeds, &RiderWeights::default())
                    .unwrap()
                    .points
                    .len(),
            )
        })
    });
    if full {
        // With turn levels for a 20 m circle (docs/routes.md): at each
        // speed the trims every 2.5 m/s² up to V²/R and a design about
        // each (20 in all at 10–50 km/h). Full runs only: the trims are
        // slow in a debug build.
        g.bench_function("rider_schedule_5_speeds_with_turns_r20", |b| {
            b.iter(|| {
                black_box(
                    trike_dynamics::rider::Schedule::with_turns(
                        &v.model,
                        &v.q_ref,
                        &v.steer_joint,
                        &v.drive_wheel,
                        &speeds,
                        1.0 / 20.0,
                        &RiderWeights::default(),
                    )
                    .unwrap()
                    .turns
                    .len(),
                )
            })
        });
    }
    let schedule = v.schedule(&[30.0 / 3.6], &RiderWeights::default()).unwrap();
    let route = if full {
        Route::lane_change(0.6, 3.5).unwrap()
    } else {
        let path = RoadPath::new(&[Segment::Line { length_m: 10.0 }]).unwrap();
        Route {
            name: "smoke".into(),
            kind: RouteKind::Custom,
            end_m: path.length_m(),
            path,
            lanes: vec![],
            half_width_m: 0.3,
            max_lateral_error_m: 1.0,
        }
    };
    let opts = |method: RouteIntegrator| RouteOptions {
        simulation: Simulation {
            integrator: method.with_tolerance(DEFAULT_RTOL),
            output_step_s: 0.01,
            ..Simulation::default()
        },
        drive_wheel: v.drive_wheel.clone(),
        hold_time_constant_s: 1.0,
        max_drive_torque_nm: 500.0,
    };
    for (name, method) in [
        ("lane_change_30kmh", RouteIntegrator::Rk43),
        ("lane_change_30kmh_dopri5", RouteIntegrator::Dopri5),
    ] {
        let o = opts(method);
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    run_route(&v.model, &route, &schedule, 30.0 / 3.6, &o)
                        .unwrap()
                        .samples
                        .len(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

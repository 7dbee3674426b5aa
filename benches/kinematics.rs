//! Kinematics benches on the research front end: one pose solve from a warm
//! start, and a 61 × 41 travel-by-steer grid (2,501 poses) with warm starts
//! along each row. Baseline in the same process: evaluating the closure
//! residuals once per grid pose (the cheapest thing a solver must do).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use trike_kinematics::solve::{Pose, SolverParams, residuals, solve_pose, sweep_from};

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/vehicles/research_2f1r.toml");
    // Lowered once through the library API, as every command does.
    let vehicle = trikelab::Vehicle::load(&path).expect("research config");
    let st = vehicle
        .kinematic_rig(trikelab::spec::SectionId::Front)
        .expect("front rig");
    let v = vehicle.spec();
    let l = &st.linkage;
    let params = SolverParams::default();
    let lock = v.front.steering.as_ref().map_or(0.4, |s| s.lock_rad);
    let warm_in = st.input(0.1, &|_| 0.01);
    let warm = solve_pose(l, &warm_in, &Pose::design(l), &params, "warm")
        .unwrap()
        .pose;
    let target = st.input(0.11, &|_| 0.011);
    let mut g = c.benchmark_group("kinematics_research_front");
    g.bench_function("pose_solve_warm", |b| {
        b.iter(|| {
            black_box(
                solve_pose(l, &target, &warm, &params, "bench")
                    .map(|s| s.iterations)
                    .ok(),
            )
        })
    });
    let travels: Vec<f64> = (0..61).map(|i| -0.03 + 0.001 * i as f64).collect();
    let steers: Vec<f64> = (0..41)
        .map(|j| -lock + 2.0 * lock * j as f64 / 40.0)
        .collect();
    g.bench_function("baseline_residuals_2501", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for t in &travels {
                for d in &steers {
                    let inp = st.input(*d, &|_| *t);
                    s += residuals(l, &inp, &warm).iter().sum::<f64>();
                }
            }
            black_box(s)
        })
    });
    // The grid's first corner (−30 mm, −lock), reached by a ramp from the
    // design position outside the timed loop.
    let ramp: Vec<_> = (1..=20)
        .map(|k| st.input(-lock * k as f64 / 20.0, &|_| -0.03 * k as f64 / 20.0))
        .collect();
    let corner = sweep_from(l, &ramp, &Pose::design(l), &params, &|_| {
        String::from("ramp")
    })
    .pop()
    .unwrap()
    .unwrap()
    .pose;
    g.bench_function("grid_61x41_travel_by_steer", |b| {
        b.iter(|| {
            // Each row is a steer sweep at one travel, warm-started from the
            // previous row's first pose, secant-predicted along the row.
            let mut ok = 0usize;
            let mut row_start = corner.clone();
            for t in &travels {
                let inputs: Vec<_> = steers.iter().map(|d| st.input(*d, &|_| *t)).collect();
                let row = sweep_from(l, &inputs, &row_start, &params, &|_| String::from("grid"));
                if let Some(Ok(first)) = row.first() {
                    row_start = first.pose.clone();
                }
                ok += row.iter().filter(|r| r.is_ok()).count();
            }
            assert_eq!(ok, 2501);
            black_box(ok)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

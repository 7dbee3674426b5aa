//! The Whipple benchmark bicycle (Meijaard, Papadopoulos, Ruina and
//! Schwab 2007, Table 1) built in code, without any vehicle file: its
//! eigenvalues against speed, named modes, and its weave and capsize
//! speeds (published: 4.292 382 536 341 11 and 6.024 262 015 388 37 m/s).
//!
//! `cargo run -p trike-dynamics --example whipple_stability`

// An example prints its results.
#![allow(clippy::print_stdout)]

// The benchmark built in code: rear frame with rider, front fork and
// handlebar, two knife-edge wheels rolling without slip (ISO axes, front
// contact at the origin, wheelbase 1.02 m, trail 0.08 m, steer axis tilt
// 18°) — the same builder the crate's integration tests use.
#[path = "../tests/common/mod.rs"]
mod common;

use trike_dynamics::analysis::{AnalysisError, StabilityOptions, stability};
use trike_dynamics::model::Model;

fn main() -> Result<(), AnalysisError> {
    let spec = common::bicycle();
    let model = Model::new(&spec)?;
    let opts = StabilityOptions {
        speeds_mps: (0..=100).map(|k| 0.1 * k as f64).collect(),
        ..Default::default()
    };
    let s = stability(&model, &spec, &opts)?;
    println!("Whipple benchmark bicycle, q = [{}]", s.coords.join(", "));
    println!("  speed m/s  modes (name: eigenvalue 1/s)");
    for (k, v) in s.speeds.iter().enumerate().step_by(10) {
        let cells: Vec<String> = s.modes[k]
            .iter()
            .zip(&s.mode_names[k])
            .map(|(m, n)| format!("{n}: {:.4} {:+.4}i", m.eigenvalue.re, m.eigenvalue.im))
            .collect();
        println!("  {v:9.1}  {}", cells.join(", "));
    }
    for c in s.labelled_crossings() {
        println!("  {:.9} m/s  {}", c.crossing.speed_mps, c.label);
    }
    let (weave, capsize) = (s.weave_speed(), s.capsize_speed());
    println!("weave speed   {weave:.6?} m/s (Meijaard et al. 2007: 4.292383)");
    println!("capsize speed {capsize:.6?} m/s (Meijaard et al. 2007: 6.024262)");
    Ok(())
}

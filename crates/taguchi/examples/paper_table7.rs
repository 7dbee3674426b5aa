//! Analyses the paper's stage-1 experiment with `trike-taguchi` alone: the
//! steering torques of its Table 7 (N·m, one per run of L16(4^5), factors
//! A–E of Table 6) as a smaller-the-better response — SN response table,
//! ranks, ANOVA with the two weakest factors pooled, and the prediction at
//! the optimum with its confidence interval.
//!
//! `cargo run -p trike-taguchi --example paper_table7`

#![allow(clippy::print_stdout)] // an example prints its results

use trike_taguchi::TaguchiError;
use trike_taguchi::analysis::Design;
use trike_taguchi::anova::Pooling;
use trike_taguchi::array::OrthogonalArray;
use trike_taguchi::experiment::ResponseAnalysis;
use trike_taguchi::sn::SnKind;

/// Table 7 of the paper: steering torque of each run, N·m.
const TORQUE: [f64; 16] = [
    158.29, 126.33, 106.65, 77.49, 121.98, 108.56, 85.24, 77.04, 102.38, 86.15, 94.06, 83.99,
    94.92, 87.98, 81.09, 79.8,
];

fn main() -> Result<(), TaguchiError> {
    let design = Design::new(
        OrthogonalArray::by_name("L16(4^5)")?,
        &["A", "B", "C", "D", "E"],
    )?;
    let data: Vec<Vec<f64>> = TORQUE.iter().map(|&t| vec![t]).collect();
    let full = ResponseAnalysis::compute(&design, &data, SnKind::SmallerTheBetter, &Pooling::None)?;
    println!("SN response table (dB):");
    for f in &full.sn_table.factors {
        let levels: Vec<String> = f.level_means.iter().map(|m| format!("{m:8.3}")).collect();
        println!(
            "  {}  {}  delta {:.3}  rank {}",
            f.name,
            levels.join(""),
            f.delta,
            f.rank
        );
    }
    // Pool the two factors of least effect into the error.
    let mut by_rank: Vec<_> = full.sn_table.factors.iter().collect();
    by_rank.sort_by_key(|f| std::cmp::Reverse(f.rank));
    let pool: Vec<String> = by_rank.iter().take(2).map(|f| f.name.clone()).collect();
    let a = ResponseAnalysis::compute(
        &design,
        &data,
        SnKind::SmallerTheBetter,
        &Pooling::Factors(pool.clone()),
    )?;
    println!("ANOVA of SN, {} pooled:", pool.join(", "));
    for row in &a.anova.rows {
        println!(
            "  {:<2} dof {}  SS {:9.4}  {:6.2} %{}",
            row.name,
            row.dof,
            row.ss,
            row.percent,
            if row.pooled { "  (pooled)" } else { "" }
        );
    }
    let best = a.optimum_levels();
    let p = a.predict(&design, &best, 0.05, 1)?;
    print!(
        "optimum {}: SN {:.2} dB, torque {:.1} N·m",
        p.label, p.sn, p.mean
    );
    if let Some(ci) = p.ci_sn {
        print!(" (SN 95 % CI ± {:.2} dB)", ci.half_width);
    }
    println!();
    Ok(())
}

//! A double-wishbone corner built in code (no file): solved at the design
//! position, swept over wheel travel, and differentiated with respect to its
//! hardpoints.
//!
//! `cargo run -p trike-kinematics --example double_wishbone`

#![allow(clippy::print_stdout)]

use trike_kinematics::analysis::{AnalysisError, Rig, design, examples, sensitivity, sweep};

fn main() -> Result<(), AnalysisError> {
    let rig = Rig::new(examples::double_wishbone_corner())?;
    let d = design::analyse(&rig, &design::Context::default())?;
    let g = &d.wheels[0].geometry;
    println!(
        "design: caster {:.2}°, KPI {:.2}°, trail {:.1} mm, scrub {:.1} mm, camber gain {:.3} °/mm",
        g.caster_rad.to_degrees(),
        g.kpi_rad.to_degrees(),
        g.ground_trail_m * 1e3,
        g.scrub_radius_m * 1e3,
        d.rates[0].camber_gain.unwrap_or(f64::NAN).to_degrees() * 1e-3
    );
    let points = sweep::run(&rig, sweep::Kind::Travel, &sweep::Ranges::default())?;
    for p in points.iter().step_by(5) {
        if let Some(Ok(f)) = &p.outcome {
            println!(
                "travel {:+5.1} mm: camber {:+.3}°, toe {:+.3}°",
                p.travel_m[0] * 1e3,
                f.wheels[0].camber_rad.to_degrees(),
                f.wheels[0].toe_rad.to_degrees()
            );
        }
    }
    let s = sensitivity::analyse(&rig)?;
    // Bump steer (deg per m of travel) and the hardpoint it depends on most.
    let toe = s
        .metrics
        .iter()
        .position(|m| m.ends_with(".bump_steer_deg_per_m"))
        .ok_or_else(|| AnalysisError::Other("no bump steer".into()))?;
    let (name, row) = s
        .rows
        .iter()
        .max_by(|a, b| a.1[toe].abs().total_cmp(&b.1[toe].abs()))
        .ok_or_else(|| AnalysisError::Other("no hardpoints".into()))?;
    println!(
        "bump steer {:+.4} °/mm, most sensitive to {name}: {:+.5} °/mm per mm",
        s.values[toe] * 1e-3,
        row[toe] * 1e-6
    );
    Ok(())
}

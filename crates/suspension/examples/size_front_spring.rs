//! Sizes one spring with `trike-suspension` alone (no vehicle file): a
//! front wheel pair carrying 1053 N at full load over a single spring with
//! a velocity ratio of 0.5 and a 30 mm bump stroke, in the 1–2 Hz ride band
//! of the paper's §2.5, with a damper for ζ = 0.3.
//!
//! `cargo run -p trike-suspension --example size_front_spring`

#![allow(clippy::print_stdout)] // an example prints its results

use trike_suspension::SuspensionError;
use trike_suspension::sizing::{MotionRatio, SizingOptions, SpringCase, size_spring};

fn main() -> Result<(), SuspensionError> {
    let case = SpringCase {
        name: "front shock".into(),
        wheel_force_n: 2.0 * 526.57,
        sprung_mass_kg: 88.18,
        stroke_m: 0.030,
        motion_ratio: MotionRatio::constant(0.5)?,
        preload_n: 0.0,
    };
    let s = size_spring(&case, (1.0, 2.0), Some(0.3), &SizingOptions::exact())?;
    println!(
        "spring from the stroke: {:.1} N/mm",
        s.stroke.spring_rate_n_per_m / 1e3
    );
    println!(
        "spring for 1 Hz / 2 Hz:  {:.1} / {:.1} N/mm",
        s.band[0].spring_rate_n_per_m / 1e3,
        s.band[1].spring_rate_n_per_m / 1e3
    );
    println!(
        "chosen:                 {:.1} N/mm ({})",
        s.chosen_rate_n_per_m / 1e3,
        s.reason.explain()
    );
    println!("ride frequency:         {:.2} Hz", s.ride_frequency_hz);
    println!("static sag:             {:.1} mm", s.static_sag_m * 1e3);
    if let Some(d) = s.damper {
        println!(
            "damper for ζ {}:       {:.0} N·s/m",
            d.damping_ratio, d.damper_n_s_per_m
        );
    }
    Ok(())
}

//! `trike trim`: steady turns on tires at a speed or over a list of speeds
//! on one circle (roll, steer angle of every wheel, slip angles, tire
//! forces, steering and drive torque, the steady-circle indexes of
//! Eqs. 5–7, optionally the modes in the turn): arguments →
//! [`Vehicle::trim`] → [`crate::render::dynamics`].
//!
//! Exit codes: 0 success, 1 invalid input (no tires, no steady turn at a
//! speed, an unwritable output), 2 usage error.

use crate::dyn_args::{
    EXIT_INVALID, EigenFormat, SpeedRange, parse_positive_speed_kmh, parse_speeds_kmh,
    report_api_error, write_file,
};
use crate::render::dynamics as render;
use crate::vehicle::Vehicle;
use crate::vehicle::dynamics::TrimOptions;
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// `trike trim`.
#[derive(Debug, Args)]
pub struct TrimArgs {
    /// Vehicle file (TOML) with tire models.
    pub file: PathBuf,
    /// Speed: m/s, or with a unit (`30km/h`, `8.3m/s`); held in km/h, the
    /// unit of the trim's rows.
    #[arg(long, value_parser = parse_positive_speed_kmh, allow_hyphen_values = true)]
    pub speed: Option<f64>,
    /// Speeds as START:STOP:STEP, m/s or with a unit (`10:40:5km/h`): the
    /// steady-circle curve, solved in order, each from the previous trim.
    /// Held in km/h, the unit of the trim's rows.
    #[arg(long, value_parser = parse_speeds_kmh, conflicts_with = "speed")]
    pub speeds: Option<SpeedRange>,
    /// Turn radius: m, or with a unit (`20m`, `20000mm`); positive turning
    /// left, negative turning right (`--radius -20`).
    #[arg(long, value_parser = crate::units::parse_length, allow_hyphen_values = true)]
    pub radius: f64,
    /// Wheel whose drive torque holds the speed (default: the last wheel,
    /// the rear).
    #[arg(long)]
    pub drive_wheel: Option<String>,
    /// Also linearise about each trim and list its modes (name, eigenvalue,
    /// frequency, damping ratio): modes in the turn, the forward speed and
    /// the trim's torques held.
    #[arg(long)]
    pub modes: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = EigenFormat::Text)]
    pub format: EigenFormat,
    /// Directory for `<vehicle>_trim.csv` and `<vehicle>_trim.svg`
    /// (steering torque and roll against speed).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The library options, or the usage error.
fn options(a: &TrimArgs) -> Result<TrimOptions, &'static str> {
    let speeds_kmh = match (&a.speed, &a.speeds) {
        (Some(v), None) => vec![*v],
        (None, Some(r)) => r.speeds(),
        _ => {
            return Err(
                "error: give --speed V or --speeds START:STOP:STEP (m/s, or with a unit: 30km/h, 10:40:5km/h)",
            );
        }
    };
    if a.radius == 0.0 || !a.radius.is_finite() {
        return Err("error: --radius must be a non-zero number of metres");
    }
    Ok(TrimOptions {
        speeds_kmh,
        radius_m: a.radius,
        drive_wheel: a.drive_wheel.clone(),
        modes: a.modes,
    })
}

/// Runs `trike trim`; returns the exit code.
pub fn run_trim(a: &TrimArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let opts = match options(a) {
        Ok(o) => o,
        Err(usage) => {
            let _ = writeln!(err, "{usage}");
            return crate::cli::EXIT_USAGE;
        }
    };
    let r = match Vehicle::load(&a.file).and_then(|v| v.trim(&opts)) {
        Ok(r) => r,
        Err(e) => {
            report_api_error(&e, err);
            return EXIT_INVALID;
        }
    };
    let csv = render::trim_csv(&r);
    let mut ok = true;
    if let Some(dir) = &a.out {
        ok &= write_file(&dir.join(format!("{}_trim.csv", r.vehicle)), &csv, out, err);
        let svg = render::trim_plot(&r);
        ok &= write_file(&dir.join(format!("{}_trim.svg", r.vehicle)), &svg, out, err);
    }
    let text = match a.format {
        EigenFormat::Text => render::trim_text(&r),
        EigenFormat::Csv => csv,
        EigenFormat::Json => render::trim_json(&r).unwrap_or_default(),
    };
    ok &= out.write_all(text.as_bytes()).is_ok();
    if let Some(f) = &r.failed {
        let _ = writeln!(err, "{}: error: {f}", a.file.display());
        return EXIT_INVALID;
    }
    if ok { 0 } else { EXIT_INVALID }
}

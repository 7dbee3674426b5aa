//! `trike eigen`: the linear stability of upright straight running against
//! speed (eigenvalues, named modes, weave and capsize speeds, root-locus
//! plots, the roll-per-steering-torque frequency response of the paper's
//! Eq. 8): arguments → [`Vehicle::stability`] → [`crate::render::dynamics`].
//!
//! Exit codes as for every command: 0 success, 1 invalid input (a vehicle
//! file with problems, a model that cannot be built, an unwritable output),
//! 2 usage error.

use crate::dyn_args::{
    EXIT_INVALID, EigenFormat, SpeedRange, parse_freqs, parse_speeds, report_api_error, write_file,
};
use crate::render::dynamics as render;
use crate::vehicle::Vehicle;
use crate::vehicle::dynamics::StabilityOptions;
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// `trike eigen`.
#[derive(Debug, Args)]
pub struct EigenArgs {
    /// Vehicle file (TOML).
    pub file: PathBuf,
    /// Speeds as START:STOP:STEP (or one speed): m/s, or with a unit
    /// (`0:36:1km/h`).
    #[arg(long, default_value = "0:10:0.1", value_parser = parse_speeds)]
    pub speeds: SpeedRange,
    /// Output format.
    #[arg(long, value_enum, default_value_t = EigenFormat::Text)]
    pub format: EigenFormat,
    /// Rolling without slip instead of the file's tire models.
    #[arg(long)]
    pub rolling: bool,
    /// Frequencies of the roll-per-steering-torque frequency response (the
    /// slalom's roll transfer function, Eq. 8), Hz, as START:STOP:STEP;
    /// computed at every speed of `--speeds`.
    #[arg(long, value_parser = parse_freqs)]
    pub frf: Option<SpeedRange>,
    /// Directory for `<vehicle>_eigen.csv`, `<vehicle>_modes.csv`, the
    /// root-locus plots `<vehicle>_eigen_real.svg`, `<vehicle>_eigen_imag.svg`
    /// and, with `--frf`, `<vehicle>_frf.csv` and `<vehicle>_frf.svg`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl EigenArgs {
    /// The library options: the range's speeds, its start as the start of
    /// the crossing scan.
    pub fn options(&self) -> StabilityOptions {
        StabilityOptions {
            speeds_mps: self.speeds.speeds(),
            scan_start_mps: Some(self.speeds.start),
            rolling: self.rolling,
            frf_hz: self.frf.as_ref().map(SpeedRange::speeds),
        }
    }
}

/// Runs `trike eigen`; returns the exit code.
pub fn run_eigen(a: &EigenArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let report = Vehicle::load(&a.file).and_then(|v| v.stability(&a.options()));
    let r = match report {
        Ok(r) => r,
        Err(e) => {
            report_api_error(&e, err);
            return EXIT_INVALID;
        }
    };
    // With JSON the written files are listed in the document (standard
    // output stays one JSON value); otherwise as `wrote …` lines.
    let mut log = Vec::new();
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        for (suffix, text) in render::eigen_files(&r) {
            let p = dir.join(format!("{}_{suffix}", r.vehicle));
            if !write_file(&p, &text, &mut log, err) {
                return EXIT_INVALID;
            }
            files.push(p.display().to_string());
        }
    }
    let log = String::from_utf8_lossy(&log).into_owned();
    let text = match a.format {
        EigenFormat::Text => log + &render::eigen_text(&r),
        EigenFormat::Csv if a.out.is_some() => log,
        EigenFormat::Csv => render::eigen_csv(&r),
        EigenFormat::Json => match render::eigen_json(&r, &files) {
            Ok(j) => j,
            Err(x) => {
                let _ = writeln!(err, "error: cannot encode JSON: {x}");
                return EXIT_INVALID;
            }
        },
    };
    if out.write_all(text.as_bytes()).is_err() {
        return EXIT_INVALID;
    }
    0
}

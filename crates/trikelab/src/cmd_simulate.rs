//! `trike simulate`: the nonlinear motion after a roll-rate kick under
//! steering- and drive-torque profiles and an optional speed hold:
//! arguments → [`Vehicle::simulate`] → [`crate::render::dynamics`] (CSV of
//! every channel, SVG of roll and steer, a summary).
//!
//! Exit codes: 0 success, 1 invalid input (a vehicle file with problems, a
//! model that cannot be built, an unreadable profile, a failed simulation
//! step, an unwritable output), 2 usage error.

use crate::dyn_args::{
    EXIT_INVALID, IntegratorKind, ProfileArg, parse_finite, parse_positive, parse_profile,
    parse_speed, report_api_error, summed, write_file,
};
use crate::render::dynamics::{self as render, RunHeading};
use crate::vehicle::Vehicle;
use crate::vehicle::dynamics::{RunEnd, SimulateOptions, SpeedHoldOptions, simulation};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use trike_dynamics::analysis::KickOptions;

/// `trike simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Vehicle file (TOML).
    pub file: PathBuf,
    /// Initial forward speed (upright straight running): m/s, or with a
    /// unit, `30km/h` or `8.3m/s`.
    #[arg(long, value_parser = parse_speed, allow_hyphen_values = true)]
    pub speed: f64,
    /// Initial roll-rate disturbance, rad/s.
    #[arg(long, default_value = "0.5", value_parser = parse_finite, allow_hyphen_values = true)]
    pub roll_rate: f64,
    /// Initial roll angle, deg (ISO: positive leaning right), added to the
    /// static equilibrium's; on tires the other coordinates keep their
    /// equilibrium values, with rolling contact the contacts are re-solved.
    #[arg(long, default_value = "0", value_parser = crate::units::parse_angle_deg, allow_hyphen_values = true)]
    pub roll: f64,
    /// Initial steering angle, deg (positive left), added to the static
    /// equilibrium's.
    #[arg(long, default_value = "0", value_parser = crate::units::parse_angle_deg, allow_hyphen_values = true)]
    pub steer: f64,
    /// Initial steering rate, rad/s.
    #[arg(long, default_value = "0", value_parser = parse_finite, allow_hyphen_values = true)]
    pub steer_rate: f64,
    /// Length of the run, s.
    #[arg(long, default_value = "10", value_parser = parse_positive)]
    pub duration: f64,
    /// Output step, s (and the step of `--integrator rk4`).
    #[arg(long, default_value = "0.01", value_parser = parse_positive)]
    pub dt: f64,
    /// Steering torque, N·m (positive turning left), repeatable (summed):
    /// `const:V`, `step:T:V`, `ramp:T0:T1:V`, `pulse:T0:T1:V`,
    /// `sine:AMP:FREQ_HZ[:T0[:CYCLES]]`, or `csv:PATH` (columns
    /// `t_s,torque_nm` after a header line; quoted fields, a byte-order
    /// mark, CRLF and `#` comment lines accepted).
    #[arg(long = "torque", value_parser = parse_profile)]
    pub torque: Vec<ProfileArg>,
    /// Drive (positive) or brake (negative) torque on the drive wheel,
    /// N·m, repeatable (summed), in the forms of `--torque`.
    #[arg(long = "drive", value_parser = parse_profile)]
    pub drive: Vec<ProfileArg>,
    /// Hold the start speed with a PI controller on the drive wheel's
    /// torque (critically damped with `--hold-time-constant`, limited by
    /// `--max-drive-torque` and `--max-brake-torque`); adds to `--drive`.
    #[arg(long)]
    pub hold_speed: bool,
    /// Time constant of the speed hold, s.
    #[arg(long, default_value = "0.5", value_parser = parse_positive)]
    pub hold_time_constant: f64,
    /// Largest drive torque of the speed hold, N·m.
    #[arg(long, default_value = "300", value_parser = parse_positive)]
    pub max_drive_torque: f64,
    /// Largest brake torque of the speed hold, N·m.
    #[arg(long, default_value = "600", value_parser = parse_positive)]
    pub max_brake_torque: f64,
    /// Drive wheel (default: the last wheel, the rear one).
    #[arg(long)]
    pub drive_wheel: Option<String>,
    /// Rolling without slip instead of the file's tire models.
    #[arg(long)]
    pub rolling: bool,
    /// Time integrator.
    #[arg(long, value_enum, default_value_t = IntegratorKind::Dopri5)]
    pub integrator: IntegratorKind,
    /// Relative tolerance of `dopri5` and `rk43`.
    #[arg(long, default_value = "1e-8", value_parser = parse_positive)]
    pub rtol: f64,
    /// Absolute tolerance of `dopri5` and `rk43` (rad, m, rad/s, m/s).
    #[arg(long, default_value = "1e-8", value_parser = parse_positive)]
    pub atol: f64,
    /// Roll angle beyond which the vehicle counts as capsized, deg.
    #[arg(long, default_value = "80", value_parser = parse_positive)]
    pub capsize_deg: f64,
    /// Format of the time history: `csv` (one row per sample) or `json`
    /// (the whole report for programs: how the run ended, the work done,
    /// every channel by name).
    #[arg(long, value_enum, default_value_t = SimulateFormat::Csv)]
    pub format: SimulateFormat,
    /// Directory for `<vehicle>_simulate.csv` (or `.json`) and
    /// `<vehicle>_simulate.svg` (roll and steer against time); without it
    /// the history goes to standard output and the summary to standard
    /// error.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Output format of `trike simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SimulateFormat {
    /// The time history, one row per sample.
    Csv,
    /// The report as JSON.
    Json,
}

/// The library options (the torque profiles' CSV tables read), or the
/// message naming the profile that could not be read.
fn options(a: &SimulateArgs) -> Result<SimulateOptions, String> {
    let steer_torque = summed(&a.torque).map_err(|e| format!("error: steering torque: {e}"))?;
    let drive_torque = summed(&a.drive).map_err(|e| format!("error: drive torque: {e}"))?;
    use trike_dynamics::sim::Integrator;
    let (rtol, atol, max_step_s) = (a.rtol, a.atol, 0.05);
    let integrator = match a.integrator {
        IntegratorKind::Dopri5 => Integrator::Dopri5 {
            rtol,
            atol,
            max_step_s,
        },
        IntegratorKind::Rk43 => Integrator::Rk43 {
            rtol,
            atol,
            max_step_s,
        },
        IntegratorKind::Rk4 => Integrator::Rk4 { dt_s: a.dt },
    };
    let mut sim = simulation(integrator, a.dt, a.duration);
    sim.capsize_roll_rad = a.capsize_deg.to_radians();
    let kick = KickOptions {
        speed_mps: a.speed,
        roll_rad: a.roll.to_radians(),
        steer_rad: a.steer.to_radians(),
        roll_rate_radps: a.roll_rate,
        steer_rate_radps: a.steer_rate,
        steer_torque,
        drive_torque,
        hold: a.hold_speed.then_some(SpeedHoldOptions {
            time_constant_s: a.hold_time_constant,
            max_drive_torque_nm: a.max_drive_torque,
            max_brake_torque_nm: a.max_brake_torque,
        }),
        drive_wheel: a.drive_wheel.clone(),
        simulation: sim,
    };
    Ok(SimulateOptions {
        kick,
        rolling: a.rolling,
    })
}

/// The start of the run as the user gave it.
fn heading(a: &SimulateArgs) -> RunHeading {
    RunHeading {
        speed_mps: a.speed,
        roll_deg: a.roll,
        roll_rate_radps: a.roll_rate,
        steer_deg: a.steer,
        steer_rate_radps: a.steer_rate,
        torques: a.torque.len(),
        drives: a.drive.len(),
        hold_time_constant_s: a.hold_speed.then_some(a.hold_time_constant),
        integrator: match a.integrator {
            IntegratorKind::Dopri5 => {
                format!("Dormand–Prince 5(4), rtol {:e}, atol {:e}", a.rtol, a.atol)
            }
            IntegratorKind::Rk43 => {
                format!(
                    "RK4 with a 3rd-order FSAL estimate, rtol {:e}, atol {:e}",
                    a.rtol, a.atol
                )
            }
            IntegratorKind::Rk4 => format!("RK4, step {} s", a.dt),
        },
        output_step_s: a.dt,
    }
}

/// Runs `trike simulate`; returns the exit code.
pub fn run_simulate(a: &SimulateArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let v = match Vehicle::load(&a.file) {
        Ok(v) => v,
        Err(e) => {
            report_api_error(&e, err);
            return EXIT_INVALID;
        }
    };
    let opts = match options(a) {
        Ok(o) => o,
        Err(msg) => {
            let _ = writeln!(err, "{msg}");
            return EXIT_INVALID;
        }
    };
    let r = match v.simulate(&opts) {
        Ok(r) => r,
        Err(e) => {
            report_api_error(&e, err);
            return EXIT_INVALID;
        }
    };
    let (data, ext) = match a.format {
        SimulateFormat::Csv => (render::simulate_csv(&r), "csv"),
        SimulateFormat::Json => match serde_json::to_string_pretty(&r) {
            Ok(j) => (j + "\n", "json"),
            Err(e) => {
                let _ = writeln!(err, "error: the report as JSON: {e}");
                return EXIT_INVALID;
            }
        },
    };
    let summary = render::simulate_summary(&r, &heading(a));
    let mut ok = true;
    match &a.out {
        Some(dir) => {
            let path = |ext: &str| dir.join(format!("{}_simulate.{ext}", r.vehicle));
            ok &= write_file(&path(ext), &data, out, err);
            ok &= write_file(&path("svg"), &render::simulate_plot(&r), out, err);
            ok &= out.write_all(summary.as_bytes()).is_ok();
        }
        None => {
            ok &= out.write_all(data.as_bytes()).is_ok();
            let _ = err.write_all(summary.as_bytes());
        }
    }
    if let RunEnd::Failed { t_s, error } = &r.end {
        let _ = writeln!(
            err,
            "{}: error: the simulation failed after {t_s} s: {error}",
            a.file.display()
        );
        return EXIT_INVALID;
    }
    if ok { 0 } else { EXIT_INVALID }
}

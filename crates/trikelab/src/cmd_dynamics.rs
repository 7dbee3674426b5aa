//! `trike eigen` and `trike simulate`: the linear stability of upright
//! straight running against speed (eigenvalues, named modes, weave and
//! capsize speeds, root-locus plots, the roll-per-steering-torque frequency
//! response of the paper's Eq. 8) and the nonlinear motion after a
//! roll-rate kick under steering-torque profiles (glue around
//! `trike-dynamics`: argument types, CSV, JSON, text and SVG).
//!
//! Exit codes as for every command: 0 success, 1 invalid input (a vehicle
//! file with problems, a model that cannot be built, a failed simulation
//! step, an unwritable output), 2 usage error.

use crate::cli::report_spec_error;
use crate::plot::{Series, line_plot};
use clap::{Args, ValueEnum};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use trike_dynamics::control::{Controller, SpeedHold, WheelDrive};
use trike_dynamics::linear::{
    BenchmarkForm, Crossing, Mode, ModeKind, benchmark_form, load_vector,
};
use trike_dynamics::model::{Coord, Load, Model, ModelSpec};
use trike_dynamics::sim::{
    Input, Integrator, Outcome, Profile, Run, Simulation, State, run_controlled,
};

/// Exit code: invalid input.
const EXIT_INVALID: i32 = 1;

/// Most speeds `--speeds` may list.
const MAX_SPEEDS: usize = 100_001;

/// A range of speeds `START:STOP:STEP`, m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedRange {
    /// First speed, m/s.
    pub start: f64,
    /// Last speed (included when the steps reach it), m/s.
    pub stop: f64,
    /// Step, m/s (> 0).
    pub step: f64,
}

impl SpeedRange {
    /// The speeds `start + k·step ≤ stop` (to 1e-9 of a step), rounded to
    /// 1e-12 m/s so that `0:10:0.1` gives 0.3, not 0.30000000000000004.
    pub fn speeds(&self) -> Vec<f64> {
        let n = ((self.stop - self.start) / self.step + 1e-9).floor() as usize;
        (0..=n)
            .map(|k| ((self.start + k as f64 * self.step) * 1e12).round() / 1e12)
            .collect()
    }
}

/// Parses `START:STOP:STEP` (m/s) or a single speed.
pub fn parse_speeds(s: &str) -> Result<SpeedRange, String> {
    speed_range_in(s, crate::units::SpeedUnit::MetresPerSecond)
}

/// A speed range in km/h (`trike trim`, whose rows are in km/h): the
/// option itself follows [`crate::units`] (bare numbers in m/s).
pub fn parse_speeds_kmh(s: &str) -> Result<SpeedRange, String> {
    speed_range_in(s, crate::units::SpeedUnit::KilometresPerHour)
}

fn speed_range_in(s: &str, unit: crate::units::SpeedUnit) -> Result<SpeedRange, String> {
    let [start, stop, step] = crate::units::parse_speed_range(s, unit)?;
    let r = SpeedRange { start, stop, step };
    if (r.stop - r.start) / r.step >= MAX_SPEEDS as f64 {
        return Err(format!("`{s}`: more than {MAX_SPEEDS} speeds"));
    }
    Ok(r)
}

/// `START:STOP:STEP` or a single value, plain numbers (frequencies).
fn parse_range_numbers(s: &str) -> Result<SpeedRange, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let num = |x: &str| -> Result<f64, String> {
        let v: f64 = x
            .trim()
            .parse()
            .map_err(|_| format!("`{x}` is not a number"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{x}` is not a finite number"))
        }
    };
    let r = match parts.as_slice() {
        [v] => {
            let v = num(v)?;
            SpeedRange {
                start: v,
                stop: v,
                step: 1.0,
            }
        }
        [a, b, c] => SpeedRange {
            start: num(a)?,
            stop: num(b)?,
            step: num(c)?,
        },
        _ => {
            return Err(format!(
                "`{s}`: expected START:STOP:STEP in m/s, e.g. 0:10:0.1"
            ));
        }
    };
    if r.step <= 0.0 || r.stop < r.start {
        return Err(format!(
            "`{s}`: need STOP ≥ START and STEP > 0 (m/s), e.g. 0:10:0.1"
        ));
    }
    if (r.stop - r.start) / r.step >= MAX_SPEEDS as f64 {
        return Err(format!("`{s}`: more than {MAX_SPEEDS} speeds"));
    }
    Ok(r)
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

/// A speed in m/s, or with a unit: `30km/h` (also `30kmh`) or `8.3m/s`
/// ([`crate::units`]).
fn parse_speed(s: &str) -> Result<f64, String> {
    crate::units::parse_speed(s)
}

/// A positive speed in km/h (the unit of `trike trim`'s rows), written as
/// [`crate::units`] reads it (a bare number in m/s); a speed written in km/h
/// is kept exactly.
fn parse_positive_speed_kmh(s: &str) -> Result<f64, String> {
    let (v, unit) = crate::units::parse_speed_with_unit(s)?;
    if v <= 0.0 {
        return Err(format!("`{s}`: the speed must be positive"));
    }
    Ok(match unit {
        crate::units::SpeedUnit::KilometresPerHour => v,
        crate::units::SpeedUnit::MetresPerSecond => v * 3.6,
    })
}

fn parse_finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

/// Parses `START:STOP:STEP` (Hz) or a single frequency.
pub fn parse_freqs(s: &str) -> Result<SpeedRange, String> {
    parse_range_numbers(s).map_err(|e| e.replace("m/s", "Hz"))
}

/// A steering-torque profile as given on the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileArg {
    /// A profile given by its parameters.
    Given(Profile),
    /// A two-column CSV file `t_s,torque_nm` (header line, increasing
    /// times), read when the command runs.
    Csv(PathBuf),
}

/// Parses `const:V`, `step:T:V`, `ramp:T0:T1:V`, `pulse:T0:T1:V`,
/// `sine:AMP:FREQ_HZ[:T0[:CYCLES]]` or `csv:PATH` (N·m, s, Hz).
pub fn parse_profile(s: &str) -> Result<ProfileArg, String> {
    let (kind, rest) = s.split_once(':').unwrap_or((s, ""));
    if kind == "csv" {
        if rest.is_empty() {
            return Err("`csv:PATH` needs a path".into());
        }
        return Ok(ProfileArg::Csv(PathBuf::from(rest)));
    }
    let nums: Vec<f64> = rest
        .split(':')
        .filter(|x| !x.is_empty())
        .map(parse_finite)
        .collect::<Result<_, _>>()?;
    let p = match (kind, nums.as_slice()) {
        ("const", [v]) => Profile::Constant { value: *v },
        ("step", [t, v]) => Profile::Step { t_s: *t, value: *v },
        ("ramp", [a, b, v]) => Profile::Ramp {
            t0_s: *a,
            t1_s: *b,
            value: *v,
        },
        ("pulse", [a, b, v]) => Profile::Pulse {
            t0_s: *a,
            t1_s: *b,
            value: *v,
        },
        ("sine", [amp, f]) => Profile::Sine {
            amplitude: *amp,
            frequency_hz: *f,
            t0_s: 0.0,
            cycles: 0.0,
        },
        ("sine", [amp, f, t0]) => Profile::Sine {
            amplitude: *amp,
            frequency_hz: *f,
            t0_s: *t0,
            cycles: 0.0,
        },
        ("sine", [amp, f, t0, n]) => Profile::Sine {
            amplitude: *amp,
            frequency_hz: *f,
            t0_s: *t0,
            cycles: *n,
        },
        _ => {
            return Err(format!(
                "`{s}`: expected const:V, step:T:V, ramp:T0:T1:V, pulse:T0:T1:V, sine:AMP:FREQ_HZ[:T0[:CYCLES]] or csv:PATH (N·m, s, Hz)"
            ));
        }
    };
    p.validate().map_err(|e| format!("`{s}`: {e}"))?;
    Ok(ProfileArg::Given(p))
}

/// Reads a `t_s,torque_nm` CSV (one header line); errors name the file and
/// line.
fn read_profile_csv(path: &Path) -> Result<Profile, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for (k, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let num = |c: &str| c.trim().parse::<f64>().ok().filter(|x| x.is_finite());
        match cells.as_slice() {
            [a, b] => match (num(a), num(b)) {
                (Some(a), Some(b)) => {
                    t.push(a);
                    v.push(b);
                }
                _ => {
                    return Err(format!(
                        "{}:{}: expected two finite numbers `t_s,torque_nm`, found `{line}`",
                        path.display(),
                        k + 1
                    ));
                }
            },
            _ => {
                return Err(format!(
                    "{}:{}: expected two columns `t_s,torque_nm`, found `{line}`",
                    path.display(),
                    k + 1
                ));
            }
        }
    }
    let p = Profile::Table { t_s: t, value: v };
    p.validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(p)
}

/// The time integrator of `trike simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorKind {
    /// Dormand–Prince 5(4) with error control (`--rtol`, `--atol`).
    Dopri5,
    /// Classical RK4 with the fixed step `--dt`.
    Rk4,
}

/// Output format of `trike eigen`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EigenFormat {
    /// Summary and a table of eigenvalues.
    Text,
    /// Eigenvalues per speed: `speed_mps,re_1,im_1,re_2,im_2,…`.
    Csv,
    /// Summary and eigenvalues for programs.
    Json,
}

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
    /// `t_s,torque_nm` after a header line).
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
    /// Relative tolerance of `dopri5`.
    #[arg(long, default_value = "1e-8", value_parser = parse_positive)]
    pub rtol: f64,
    /// Absolute tolerance of `dopri5` (rad, m, rad/s, m/s).
    #[arg(long, default_value = "1e-8", value_parser = parse_positive)]
    pub atol: f64,
    /// Roll angle beyond which the vehicle counts as capsized, deg.
    #[arg(long, default_value = "80", value_parser = parse_positive)]
    pub capsize_deg: f64,
    /// Directory for `<vehicle>_simulate.csv` and `<vehicle>_simulate.svg`
    /// (roll and steer against time); without it the CSV goes to standard
    /// output and the summary to standard error.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Name of the coordinate of a rate in a state space on tires (the
/// body-frame lateral and vertical velocities by what they are).
fn rate_name(spec: &ModelSpec, c: usize) -> String {
    match c {
        1 => "lateral velocity".to_string(),
        2 => "bounce (z)".to_string(),
        c => crate::dynamics::coordinate_name(spec, c),
    }
}

/// The wheel given, or the last wheel (the rear one).
fn drive_wheel_of(spec: &ModelSpec, given: Option<&String>) -> String {
    given.cloned().unwrap_or_else(|| {
        spec.linkage
            .wheels
            .last()
            .map_or_else(String::new, |w| w.name.clone())
    })
}

/// A loaded vehicle with its dynamics model.
struct Loaded {
    name: String,
    spec: ModelSpec,
    model: Model,
    /// Force elements and where their numbers came from.
    elements: Vec<crate::dynamics::ElementInfo>,
    /// Largest generalised force left at the design position at rest.
    residual: f64,
}

fn load(file: &Path, rolling: bool, err: &mut dyn Write) -> Option<Loaded> {
    let v = match crate::spec::load(file) {
        Ok(v) => v,
        Err(e) => {
            report_spec_error(&e, err);
            return None;
        }
    };
    let built = crate::dynamics::model_spec(&v).and_then(|spec| {
        let contact = if rolling {
            crate::dynamics::Contact::Rolling
        } else {
            crate::dynamics::Contact::AsFile
        };
        crate::dynamics::model_with_elements_contact(&v, contact)
            .map(|(m, info, left)| (spec, m, info, left))
    });
    match built {
        Ok((spec, model, elements, residual)) => Some(Loaded {
            name: v.name.clone(),
            spec,
            model,
            elements,
            residual,
        }),
        Err(e) => {
            let _ = writeln!(
                err,
                "{}: error: cannot build the dynamics model: {e}",
                file.display()
            );
            None
        }
    }
}

fn write_file(path: &Path, text: &str, out: &mut dyn Write, err: &mut dyn Write) -> bool {
    let r = path
        .parent()
        .map_or(Ok(()), std::fs::create_dir_all)
        .and_then(|_| std::fs::write(path, text));
    match r {
        Ok(()) => {
            let _ = writeln!(out, "wrote {}", path.display());
            true
        }
        Err(e) => {
            let _ = writeln!(err, "{}: cannot write: {e}", path.display());
            false
        }
    }
}

/// Frequencies (Hz) and, per speed, the roll/steer-torque response at each.
type Frf = (Vec<f64>, Vec<Vec<nalgebra::Complex<f64>>>);

/// Eigenvalues against speed and the stability crossings.
struct Eigen {
    coords: Vec<String>,
    speeds: Vec<f64>,
    eig: Vec<Vec<nalgebra::Complex<f64>>>,
    modes: Vec<Vec<Mode>>,
    crossings: Vec<Crossing>,
    /// Crossings of the weave band (oscillations below
    /// `WOBBLE_MIN_HZ`): the weave speed comes from these, never from a
    /// wheel-spin or co-link mode.
    weave_crossings: Vec<Crossing>,
    /// The benchmark form (rolling contact) or, on tires, a description of
    /// the state space.
    form: Result<BenchmarkForm, String>,
    /// Frequencies and, per speed, the roll/steer-torque response.
    frf: Option<Frf>,
    /// Steering joint (the input of the response).
    steer_joint: String,
    elements: Vec<crate::dynamics::ElementInfo>,
    residual: f64,
}

fn mode_name(e: &Eigen, m: &Mode) -> String {
    match m.kind {
        ModeKind::Coordinate(k) => format!("{} mode", e.coords.get(k).map_or("?", String::as_str)),
        k => k.name(),
    }
}

/// The names of the modes at one speed, made unique: a name that several
/// modes share gets ` 1`, ` 2`, … in the listed order (issue 18: "capsize"
/// three times, "uca_pivot_r mode" twice).
fn mode_names(e: &Eigen, ms: &[Mode]) -> Vec<String> {
    let base: Vec<String> = ms.iter().map(|m| mode_name(e, m)).collect();
    let mut seen: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    base.iter()
        .map(|n| {
            if base.iter().filter(|b| *b == n).count() == 1 {
                return n.clone();
            }
            let k = seen.entry(n.as_str()).or_insert(0);
            *k += 1;
            format!("{n} {k}")
        })
        .collect()
}

/// Time lag of the roll behind the steering torque, s: `−arg(φ/τ) / ω`
/// with the phase taken in (−360°, 0], i.e. the delay from a torque peak
/// to the next positive roll peak, in [0, 1/f). The phase itself is
/// reported beside it (counter-steering puts it near ±180° at low
/// frequency).
fn lag_s(h: nalgebra::Complex<f64>, f_hz: f64) -> f64 {
    if f_hz <= 0.0 {
        return 0.0;
    }
    let w = 2.0 * std::f64::consts::PI * f_hz;
    (-h.arg()).rem_euclid(2.0 * std::f64::consts::PI) / w
}

impl Eigen {
    /// `(speed, frequency Hz, damping ratio)` of the wobble at every speed
    /// where one is named.
    fn wobble(&self) -> Vec<(f64, f64, f64)> {
        self.speeds
            .iter()
            .zip(&self.modes)
            .filter_map(|(v, ms)| {
                ms.iter()
                    .find(|m| m.kind == ModeKind::Wobble)
                    .map(|m| (*v, m.frequency_hz(), m.damping_ratio()))
            })
            .collect()
    }
    fn weave(&self) -> Option<f64> {
        self.weave_crossings
            .iter()
            .find(|c| c.oscillatory && c.stabilising)
            .map(|c| c.speed_mps)
    }
    /// Largest real part, 1/s, of the weave-band oscillations (below
    /// `WOBBLE_MIN_HZ`) and of the real modes at speed index `k`, modes of
    /// magnitude below 1e-6 left out (conserved quantities).
    fn largest_real(&self, k: usize) -> (Option<f64>, Option<f64>) {
        let w_max = 2.0 * std::f64::consts::PI * trike_dynamics::linear::WOBBLE_MIN_HZ;
        let mut out = (None::<f64>, None::<f64>);
        for z in self.eig.get(k).into_iter().flatten() {
            if z.norm() <= 1e-6 {
                continue;
            }
            let slot = if z.im.abs() > 1e-6 {
                if z.im.abs() >= w_max {
                    continue;
                }
                &mut out.0
            } else {
                &mut out.1
            };
            *slot = Some(slot.map_or(z.re, |x| x.max(z.re)));
        }
        out
    }
    /// What the range says when it holds no weave or no capsize crossing:
    /// whether the mode class is stable or unstable all through it, so a
    /// crossing outside the range is never silently hidden.
    fn outside_range_notes(&self) -> Vec<String> {
        let (Some(v0), Some(v1)) = (self.speeds.first(), self.speeds.last()) else {
            return Vec::new();
        };
        let last = self.speeds.len() - 1;
        let ((w0, r0), (w1, r1)) = (self.largest_real(0), self.largest_real(last));
        let mut notes = Vec::new();
        let state = |x: Option<f64>| match x {
            Some(x) if x > 0.0 => "unstable",
            Some(_) => "stable",
            None => "absent",
        };
        if self.weave().is_none() {
            notes.push(format!(
                "no weave crossing in {v0}–{v1} m/s: the weave band (oscillations below {} Hz) is {} at {v0} m/s and {} at {v1} m/s{}",
                trike_dynamics::linear::WOBBLE_MIN_HZ,
                state(w0),
                state(w1),
                if w1.is_some_and(|x| x > 0.0) {
                    "; a crossing, if any, lies above the range (widen --speeds)"
                } else {
                    ""
                }
            ));
        }
        if self.capsize().is_none() && self.speeds.len() > 1 {
            let real_crossings = self.crossings.iter().filter(|c| !c.oscillatory).count();
            notes.push(format!(
                "no capsize crossing (a real mode turning unstable) in {v0}–{v1} m/s: the largest real mode is {} at {v0} m/s and {} at {v1} m/s ({real_crossings} real-mode crossing(s) in the range); a capsize speed, if any, lies outside it (widen --speeds)",
                state(r0),
                state(r1),
            ));
        }
        notes
    }
    fn capsize(&self) -> Option<f64> {
        self.crossings
            .iter()
            .find(|c| !c.oscillatory && !c.stabilising)
            .map(|c| c.speed_mps)
    }
}

/// `trike eigen` on tires: the first-order state space about straight
/// running from the static equilibrium at every speed.
fn eigen_on_tires(l: &Loaded, r: &SpeedRange, frf: Option<&SpeedRange>) -> Result<Eigen, String> {
    let m = &l.model;
    let steer = m.internal(0);
    let steer_joint = crate::dynamics::coordinate_name(&l.spec, steer);
    let q_eq = m
        .static_equilibrium(&nalgebra::DVector::zeros(m.n_coords()))
        .map_err(|e| format!("static equilibrium on tires: {e}"))?;
    let speeds = r.speeds();
    let ss_at = |v: f64| {
        trike_dynamics::linear::state_space(m, &q_eq, v, Some(&steer_joint))
            .map_err(|e| e.to_string())
    };
    let mut eig = Vec::new();
    let mut modes = Vec::new();
    let mut frf_rows = Vec::new();
    let mut rate_coords = Vec::new();
    let fs = frf.map(SpeedRange::speeds);
    for v in &speeds {
        let ss = ss_at(*v)?;
        eig.push(ss.eigenvalues().map_err(|e| e.to_string())?);
        modes.push(ss.modes(steer).map_err(|e| e.to_string())?);
        if let Some(fs) = &fs {
            let roll = ss
                .position_of(Coord::Roll as usize)
                .ok_or("roll is not in the state")?;
            frf_rows.push(
                fs.iter()
                    .map(|f| ss.frequency_response(roll, *f).map_err(|e| e.to_string()))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        rate_coords = ss.rate_coords.clone();
    }
    let (crossings, weave_crossings) = if speeds.len() > 1 {
        // Both scans ask for the eigenvalues at the same speeds (and some
        // of the same bisection points): each speed is linearised once.
        let seen = std::cell::RefCell::new(std::collections::HashMap::new());
        let probe = |v: f64| {
            if let Some(e) = seen.borrow().get(&v.to_bits()) {
                return Ok(Vec::clone(e));
            }
            let e = trike_dynamics::linear::state_space(m, &q_eq, v, None)?.eigenvalues()?;
            seen.borrow_mut().insert(v.to_bits(), e.clone());
            Ok(e)
        };
        let (lo, hi, n) = (r.start, speeds[speeds.len() - 1], speeds.len() - 1);
        let all = trike_dynamics::linear::crossings_of(&probe, lo, hi, n, 0.0, 1e-6);
        let weave = trike_dynamics::linear::crossings_below(
            &probe,
            lo,
            hi,
            n,
            0.0,
            1e-6,
            trike_dynamics::linear::WOBBLE_MIN_HZ,
        );
        (
            all.map_err(|e| e.to_string())?,
            weave.map_err(|e| e.to_string())?,
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let coords = rate_coords.iter().map(|&c| rate_name(&l.spec, c)).collect();
    let sink_mm = -q_eq[Coord::Z as usize] * 1e3;
    let about = format!(
        "linear equations on tires about straight running (static equilibrium: body {sink_mm:.2} mm down on the tires), state = positions [z, roll, pitch, internal], every rate but the forward speed (held), 2 lagged slips per tire"
    );
    Ok(Eigen {
        coords,
        speeds,
        eig,
        modes,
        crossings,
        weave_crossings,
        form: Err(about),
        frf: fs.map(|fs| (fs, frf_rows)),
        steer_joint,
        elements: l.elements.clone(),
        residual: l.residual,
    })
}

fn eigen_analysis(l: &Loaded, r: &SpeedRange, frf: Option<&SpeedRange>) -> Result<Eigen, String> {
    if l.model.has_tires() {
        return eigen_on_tires(l, r, frf);
    }
    let q = nalgebra::DVector::zeros(l.model.n_coords());
    let form = benchmark_form(&l.model, &q).map_err(|e| e.to_string())?;
    let speeds = r.speeds();
    let eig = speeds
        .iter()
        .map(|v| form.eigenvalues(*v).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let modes = speeds
        .iter()
        .map(|v| form.modes(*v).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let steer_joint = crate::dynamics::coordinate_name(&l.spec, l.model.internal(0));
    let frf = match frf {
        None => None,
        Some(fr) => {
            let b = load_vector(
                &l.model,
                &q,
                &[Load::JointTorque {
                    joint: steer_joint.clone(),
                    torque_nm: 1.0,
                }],
            )
            .map_err(|e| e.to_string())?;
            let roll = form
                .coords
                .iter()
                .position(|&c| c == Coord::Roll as usize)
                .ok_or("roll is not a free coordinate of the model")?;
            let fs = fr.speeds();
            let h = speeds
                .iter()
                .map(|v| {
                    fs.iter()
                        .map(|f| {
                            form.frequency_response(*v, &b, roll, *f)
                                .map_err(|e| e.to_string())
                        })
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<Vec<_>, _>>()?;
            Some((fs, h))
        }
    };
    let crossings = if speeds.len() > 1 {
        form.stability_crossings(r.start, speeds[speeds.len() - 1], speeds.len() - 1)
            .map_err(|e| e.to_string())?
    } else {
        Vec::new()
    };
    let weave_crossings = if speeds.len() > 1 {
        form.stability_crossings_below(
            r.start,
            speeds[speeds.len() - 1],
            speeds.len() - 1,
            trike_dynamics::linear::WOBBLE_MIN_HZ,
        )
        .map_err(|e| e.to_string())?
    } else {
        Vec::new()
    };
    let coords = form
        .coords
        .iter()
        .map(|&c| crate::dynamics::coordinate_name(&l.spec, c))
        .collect();
    Ok(Eigen {
        coords,
        speeds,
        eig,
        modes,
        crossings,
        weave_crossings,
        form: Ok(form),
        frf,
        steer_joint,
        elements: l.elements.clone(),
        residual: l.residual,
    })
}

fn eigen_csv(e: &Eigen) -> String {
    let n = e.eig.first().map_or(0, Vec::len);
    let mut s = String::from("speed_mps");
    for k in 1..=n {
        let _ = write!(s, ",re_{k},im_{k}");
    }
    s.push('\n');
    for (v, ev) in e.speeds.iter().zip(&e.eig) {
        let _ = write!(s, "{v}");
        for z in ev {
            let _ = write!(s, ",{:e},{:e}", z.re, z.im);
        }
        s.push('\n');
    }
    s
}

fn modes_csv(e: &Eigen) -> String {
    let mut s = String::from("speed_mps,mode,re,im,frequency_hz,damping_ratio\n");
    for (v, ms) in e.speeds.iter().zip(&e.modes) {
        for (m, name) in ms.iter().zip(mode_names(e, ms)) {
            let _ = writeln!(
                s,
                "{v},{name},{:e},{:e},{:e},{:e}",
                m.eigenvalue.re,
                m.eigenvalue.im,
                m.frequency_hz(),
                m.damping_ratio()
            );
        }
    }
    s
}

fn frf_csv(e: &Eigen) -> Option<String> {
    let (fs, h) = e.frf.as_ref()?;
    let mut s = String::from(
        "speed_mps,frequency_hz,re_rad_per_nm,im_rad_per_nm,magnitude_rad_per_nm,phase_deg,lag_s\n",
    );
    for (v, hv) in e.speeds.iter().zip(h) {
        for (f, z) in fs.iter().zip(hv) {
            let _ = writeln!(
                s,
                "{v},{f},{:e},{:e},{:e},{:.6},{:.6}",
                z.re,
                z.im,
                z.norm(),
                z.arg().to_degrees(),
                lag_s(*z, *f)
            );
        }
    }
    Some(s)
}

/// Up to `n` indices spread evenly over `0..len` (first and last kept).
fn spread(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..n).map(|k| k * (len - 1) / (n - 1).max(1)).collect();
    v.dedup();
    v
}

fn frf_plot(name: &str, e: &Eigen) -> Option<String> {
    let (fs, h) = e.frf.as_ref()?;
    let series: Vec<Series> = spread(e.speeds.len(), 6)
        .into_iter()
        .map(|i| Series {
            name: format!("{} m/s", e.speeds[i]),
            points: fs
                .iter()
                .zip(&h[i])
                .map(|(f, z)| (*f, z.norm().to_degrees()))
                .collect(),
            dashed: false,
        })
        .collect();
    Some(line_plot(
        &format!("{name}: roll per steering torque (Eq. 8)"),
        "frequency, Hz",
        "|φ/τ|, deg/(N·m)",
        &series,
    ))
}

fn crossing_label(c: &Crossing, weave_band: bool) -> &'static str {
    match (c.oscillatory, weave_band, c.stabilising) {
        (true, true, true) => "weave (oscillation below 4 Hz becomes stable)",
        (true, true, false) => "an oscillation below 4 Hz becomes unstable",
        (true, false, true) => {
            "an oscillation, some at 4 Hz or more (wheel spin, wobble), becomes stable"
        }
        (true, false, false) => {
            "an oscillation, some at 4 Hz or more (wheel spin, wobble), becomes unstable"
        }
        (false, _, true) => "real mode becomes stable",
        (false, _, false) => "capsize (real mode becomes unstable)",
    }
}

impl Eigen {
    /// Every crossing with its label, by speed: the weave band's own, the
    /// real modes', and the crossings of all oscillations that the weave
    /// band does not share (a wheel-spin mode settling at walking pace).
    fn labelled_crossings(&self) -> Vec<(Crossing, &'static str)> {
        let mut out: Vec<(Crossing, &'static str)> = self
            .weave_crossings
            .iter()
            .filter(|c| c.oscillatory)
            .map(|c| (*c, crossing_label(c, true)))
            .collect();
        for c in &self.crossings {
            let shared = c.oscillatory
                && self
                    .weave_crossings
                    .iter()
                    .any(|w| w.oscillatory && (w.speed_mps - c.speed_mps).abs() < 1e-4);
            if !shared {
                out.push((*c, crossing_label(c, false)));
            }
        }
        out.sort_by(|a, b| a.0.speed_mps.total_cmp(&b.0.speed_mps));
        out
    }
}

fn eigen_text(name: &str, e: &Eigen) -> String {
    let mut s = String::new();
    match &e.form {
        Ok(form) => {
            let _ = writeln!(
                s,
                "{name}: linear equations about upright straight running, q = [{}]",
                e.coords.join(", ")
            );
            let _ = writeln!(
                s,
                "  forward-speed coupling {:.1e} (relative), residual at the reference {:.1e}",
                form.coupling, form.reference_residual
            );
        }
        Err(about) => {
            let _ = writeln!(s, "{name}: {about}");
        }
    }
    match e.weave() {
        Some(v) => {
            let _ = writeln!(s, "  weave speed   {v:.4} m/s  ({v:.12})");
        }
        None => {
            let _ = writeln!(s, "  weave speed   none in the range");
        }
    }
    match e.capsize() {
        Some(v) => {
            let _ = writeln!(s, "  capsize speed {v:.4} m/s  ({v:.12})");
        }
        None => {
            let _ = writeln!(s, "  capsize speed none in the range");
        }
    }
    if let (Some(w), Some(c)) = (e.weave(), e.capsize())
        && w < c
    {
        let _ = writeln!(s, "  self-stable for {w:.4} < v < {c:.4} m/s");
    }
    for n in e.outside_range_notes() {
        let _ = writeln!(s, "  note: {n}");
    }
    let wob = e.wobble();
    if !wob.is_empty() {
        let _ = writeln!(
            s,
            "  wobble (the lowest steer-led oscillation at 4 Hz or more) against speed:"
        );
        let step = wob.len().div_ceil(12);
        for (k, (v, f, z)) in wob.iter().enumerate() {
            if k % step == 0 || k + 1 == wob.len() {
                let _ = writeln!(s, "    {v:8.3} m/s  {f:7.3} Hz  ζ {z:7.4}");
            }
        }
    }
    let labelled = e.labelled_crossings();
    if !labelled.is_empty() {
        let _ = writeln!(s, "  crossings of the imaginary axis:");
        for (c, label) in &labelled {
            let _ = writeln!(s, "    {:.6} m/s  {label}", c.speed_mps);
        }
    }
    if !e.elements.is_empty() {
        let _ = writeln!(
            s,
            "  force elements (largest generalised force left at the design position {:.1e}):",
            e.residual
        );
        for x in &e.elements {
            if x.kind == "spring" {
                let _ = writeln!(
                    s,
                    "    spring {:<14} {:>8.3} N/mm ({}), force at design {:>8.1} N{}",
                    x.name,
                    x.rate_n_per_m * 1e-3,
                    x.rate_source,
                    x.design_force_n,
                    if x.equilibrium_preload {
                        " (preload for equilibrium)"
                    } else {
                        ""
                    }
                );
            } else {
                let _ = writeln!(
                    s,
                    "    damper {:<14} {:>8.3} N·s/mm ({})",
                    x.name,
                    x.damping_n_s_per_m * 1e-3,
                    x.damping_source
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "modes (name, eigenvalue 1/s, frequency Hz, damping ratio):"
    );
    for i in spread(e.speeds.len(), 5) {
        let _ = writeln!(s, "  at {} m/s:", e.speeds[i]);
        for (m, name) in e.modes[i].iter().zip(mode_names(e, &e.modes[i])) {
            let _ = writeln!(
                s,
                "    {name:<22} {:>10.4} {:+10.4}i  {:>7.3} Hz  ζ {:>7.3}",
                m.eigenvalue.re,
                m.eigenvalue.im,
                m.frequency_hz(),
                m.damping_ratio()
            );
        }
    }
    if let Some((fs, h)) = &e.frf {
        let _ = writeln!(
            s,
            "roll per steering torque at `{}` (Eq. 8): |φ/τ| deg/(N·m), phase deg, lag s",
            e.steer_joint
        );
        for i in spread(e.speeds.len(), 4) {
            let _ = writeln!(s, "  at {} m/s:", e.speeds[i]);
            for k in spread(fs.len(), 8) {
                let z = h[i][k];
                let _ = writeln!(
                    s,
                    "    {:>7.3} Hz  {:>10.4}  {:>8.2}  {:>7.4}",
                    fs[k],
                    z.norm().to_degrees(),
                    z.arg().to_degrees(),
                    lag_s(z, fs[k])
                );
            }
        }
    }
    let _ = writeln!(s, "eigenvalues, 1/s (sorted by real part, then imaginary):");
    for (v, ev) in e.speeds.iter().zip(&e.eig) {
        let cells: Vec<String> = ev
            .iter()
            .map(|z| format!("{:>9.4} {:+9.4}i", z.re, z.im))
            .collect();
        let _ = writeln!(s, "  {v:>7.3}  {}", cells.join("   "));
    }
    s
}

fn eigen_json(name: &str, e: &Eigen) -> Value {
    let crossings: Vec<Value> = e
        .labelled_crossings()
        .iter()
        .map(|(c, label)| {
            json!({
                "speed_mps": c.speed_mps,
                "oscillatory": c.oscillatory,
                "stabilising": c.stabilising,
                "label": label,
            })
        })
        .collect();
    let eig: Vec<Value> = e
        .speeds
        .iter()
        .zip(&e.eig)
        .zip(&e.modes)
        .map(|((v, ev), ms)| {
            json!({
                "speed_mps": v,
                "eigenvalues": ev.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
                "modes": ms.iter().zip(mode_names(e, ms)).map(|(m, name)| json!({
                    "name": name,
                    "eigenvalue": [m.eigenvalue.re, m.eigenvalue.im],
                    "frequency_hz": m.frequency_hz(),
                    "damping_ratio": m.damping_ratio(),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let frf = e.frf.as_ref().map(|(fs, h)| {
        e.speeds
            .iter()
            .zip(h)
            .map(|(v, hv)| {
                json!({
                    "speed_mps": v,
                    "points": fs.iter().zip(hv).map(|(f, z)| json!({
                        "frequency_hz": f,
                        "re": z.re,
                        "im": z.im,
                        "magnitude_rad_per_nm": z.norm(),
                        "phase_deg": z.arg().to_degrees(),
                        "lag_s": lag_s(*z, *f),
                    })).collect::<Vec<_>>(),
                })
            })
            .collect::<Vec<_>>()
    });
    let elements: Vec<Value> = e
        .elements
        .iter()
        .map(|x| {
            json!({
                "name": x.name,
                "kind": x.kind,
                "rate_n_per_m": x.rate_n_per_m,
                "rate_source": x.rate_source,
                "damping_n_s_per_m": x.damping_n_s_per_m,
                "damping_source": x.damping_source,
                "design_length_m": x.design_length_m,
                "free_length_m": x.free_length_m,
                "design_force_n": x.design_force_n,
                "equilibrium_preload": x.equilibrium_preload,
            })
        })
        .collect();
    json!({
        "vehicle": name,
        "coordinates": e.coords,
        "weave_speed_mps": e.weave(),
        "wobble": e.wobble().iter().map(|(v, f, z)| json!({"speed_mps": v, "frequency_hz": f, "damping_ratio": z})).collect::<Vec<_>>(),
        "capsize_speed_mps": e.capsize(),
        "range_notes": e.outside_range_notes(),
        "crossings": crossings,
        "coupling": e.form.as_ref().ok().map(|f| f.coupling),
        "reference_residual": e.form.as_ref().ok().map(|f| f.reference_residual),
        "matrices": e.form.as_ref().ok().map(|f| json!({
            "M": rows(&f.m),
            "C1": rows(&f.c1),
            "K0": rows(&f.k0),
            "K2": rows(&f.k2),
            "Ke": rows(&f.ke),
            "Ce": rows(&f.ce),
        })),
        "state_space": e.form.as_ref().err(),
        "force_elements": elements,
        "equilibrium_residual": e.residual,
        "steer_joint": e.steer_joint,
        "speeds": eig,
        "frequency_response": frf,
    })
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// Root-locus plots: real parts and imaginary parts against speed.
fn eigen_plots(name: &str, e: &Eigen) -> [(String, String); 2] {
    let n = e.eig.first().map_or(0, Vec::len);
    // Each series (eigenvalue k in real-part order) is named by the mode it
    // is at the top speed; the conjugate of a pair carries the same name.
    let top = e.eig.len().saturating_sub(1);
    let names_top = e
        .modes
        .get(top)
        .map(|ms| mode_names(e, ms))
        .unwrap_or_default();
    let label = |k: usize| -> String {
        let (Some(ev), Some(ms)) = (e.eig.get(top), e.modes.get(top)) else {
            return format!("λ{}", k + 1);
        };
        let z = ev[k];
        let tol = 1e-9 * (1.0 + z.norm());
        ms.iter()
            .position(|m| (m.eigenvalue - z).norm() < tol || (m.eigenvalue.conj() - z).norm() < tol)
            .and_then(|i| names_top.get(i))
            .map_or_else(|| format!("λ{}", k + 1), |nm| format!("λ{} {nm}", k + 1))
    };
    let series = |part: fn(&nalgebra::Complex<f64>) -> f64| -> Vec<Series> {
        (0..n)
            .map(|k| Series {
                name: label(k),
                points: e
                    .speeds
                    .iter()
                    .zip(&e.eig)
                    .map(|(v, ev)| (*v, part(&ev[k])))
                    .collect(),
                dashed: k % 2 == 1,
            })
            .collect()
    };
    [
        (
            "real".to_string(),
            line_plot(
                &format!("{name}: eigenvalues, real parts"),
                "speed, m/s",
                "Re λ, 1/s",
                &series(|z| z.re),
            ),
        ),
        (
            "imag".to_string(),
            line_plot(
                &format!("{name}: eigenvalues, imaginary parts"),
                "speed, m/s",
                "Im λ, rad/s",
                &series(|z| z.im),
            ),
        ),
    ]
}

/// Runs `trike eigen`; returns the exit code.
pub fn run_eigen(a: &EigenArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let Some(l) = load(&a.file, a.rolling, err) else {
        return EXIT_INVALID;
    };
    let e = match eigen_analysis(&l, &a.speeds, a.frf.as_ref()) {
        Ok(e) => e,
        Err(msg) => {
            let _ = writeln!(err, "{}: error: {msg}", a.file.display());
            return EXIT_INVALID;
        }
    };
    let csv = eigen_csv(&e);
    // With JSON the written files are listed in the document (standard
    // output stays one JSON value); otherwise as `wrote …` lines.
    let mut log = Vec::new();
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        let mut docs = vec![
            (dir.join(format!("{}_eigen.csv", l.name)), csv.clone()),
            (dir.join(format!("{}_modes.csv", l.name)), modes_csv(&e)),
        ];
        let wob = e.wobble();
        if !wob.is_empty() {
            let mut c = String::from("speed_mps,frequency_hz,damping_ratio\n");
            for (v, f, z) in &wob {
                let _ = writeln!(c, "{v},{f:e},{z:e}");
            }
            docs.push((dir.join(format!("{}_wobble.csv", l.name)), c));
            docs.push((
                dir.join(format!("{}_wobble.svg", l.name)),
                line_plot(
                    &format!("{}: wobble damping", l.name),
                    "speed, m/s",
                    "damping ratio",
                    &[Series {
                        name: "wobble ζ".into(),
                        points: wob.iter().map(|(v, _, z)| (*v, *z)).collect(),
                        dashed: false,
                    }],
                ),
            ));
        }
        for (suffix, svg) in eigen_plots(&l.name, &e) {
            docs.push((dir.join(format!("{}_eigen_{suffix}.svg", l.name)), svg));
        }
        if let (Some(c), Some(p)) = (frf_csv(&e), frf_plot(&l.name, &e)) {
            docs.push((dir.join(format!("{}_frf.csv", l.name)), c));
            docs.push((dir.join(format!("{}_frf.svg", l.name)), p));
        }
        for (p, text) in docs {
            if !write_file(&p, &text, &mut log, err) {
                return EXIT_INVALID;
            }
            files.push(p.display().to_string());
        }
    }
    let text = match a.format {
        EigenFormat::Text => String::from_utf8_lossy(&log).into_owned() + &eigen_text(&l.name, &e),
        EigenFormat::Csv if a.out.is_some() => String::from_utf8_lossy(&log).into_owned(),
        EigenFormat::Csv => csv,
        EigenFormat::Json => {
            let mut j = eigen_json(&l.name, &e);
            j["files"] = json!(files);
            match serde_json::to_string_pretty(&j) {
                Ok(j) => j + "\n",
                Err(x) => {
                    let _ = writeln!(err, "error: cannot encode JSON: {x}");
                    return EXIT_INVALID;
                }
            }
        }
    };
    if out.write_all(text.as_bytes()).is_err() {
        return EXIT_INVALID;
    }
    0
}

/// Columns of the simulation CSV before the force-element columns
/// (`<element>_length_m,<element>_force_n` each).
const SIM_HEADER: &str = "t_s,x_m,y_m,yaw_rad,yaw_rate_radps,roll_rad,steer_rad,roll_rate_radps,steer_rate_radps,forward_speed_mps,steer_torque_nm,drive_torque_nm,energy_j";

/// Columns per wheel of the simulation CSV on tires (`<wheel>_…`).
const WHEEL_COLUMNS: [&str; 9] = [
    "steer_rad",
    "camber_rad",
    "slip_rad",
    "kappa",
    "fz_n",
    "fx_n",
    "fy_n",
    "mz_nm",
    "speed_mps",
];

fn sim_csv(model: &Model, run: &Run, steer: usize) -> Result<String, String> {
    let (ir, is) = (model.speed_of(Coord::Roll as usize), model.speed_of(steer));
    let mut s = String::from(SIM_HEADER);
    for e in model.elements() {
        let _ = write!(s, ",{0}_length_m,{0}_force_n", e.name);
    }
    let wheel_names: Vec<String> = match run.samples.first() {
        Some(x) if model.has_tires() => model
            .wheel_states(&x.state.q, &x.state.u, &x.state.aux)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|w| w.wheel)
            .collect(),
        _ => Vec::new(),
    };
    for w in &wheel_names {
        for c in WHEEL_COLUMNS {
            let _ = write!(s, ",{w}_{c}");
        }
    }
    s.push('\n');
    // Each row's pose is solved from the previous row's.
    let mut warm = None;
    for x in &run.samples {
        let st = &x.state;
        let rate = |k: Option<usize>| k.map_or(0.0, |k| st.u[k]);
        let (ch, next) = model
            .channels_from(&st.q, &st.u, &st.aux, warm.as_ref())
            .map_err(|e| format!("at t = {} s: {e}", st.t))?;
        warm = Some(next);
        let qd = &ch.coordinate_rates;
        let _ = write!(
            s,
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            (st.t * 1e12).round() / 1e12,
            st.q[Coord::X as usize],
            st.q[Coord::Y as usize],
            st.q[Coord::Yaw as usize],
            qd[Coord::Yaw as usize],
            st.q[Coord::Roll as usize],
            st.q[steer],
            rate(ir),
            rate(is),
            x.forward_speed_mps,
            x.inputs.iter().sum::<f64>(),
            x.controls.iter().sum::<f64>(),
            x.energy_j
        );
        for [l, _, f] in &ch.elements {
            let _ = write!(s, ",{l:e},{f:e}");
        }
        if !wheel_names.is_empty() {
            for w in &ch.wheels {
                for v in [
                    w.steer_rad,
                    w.camber_rad,
                    w.alpha_rad,
                    w.kappa,
                    w.fz_n,
                    w.fx_n,
                    w.fy_n,
                    w.mz_nm,
                    w.speed_mps,
                ] {
                    let _ = write!(s, ",{v:e}");
                }
            }
        }
        s.push('\n');
    }
    Ok(s)
}

fn sim_plot(name: &str, run: &Run, steer: usize, steer_name: &str) -> String {
    let pts = |k: usize| -> Vec<(f64, f64)> {
        run.samples
            .iter()
            .map(|x| (x.state.t, x.state.q[k].to_degrees()))
            .collect()
    };
    line_plot(
        &format!("{name}: roll and steer"),
        "time, s",
        "angle, deg",
        &[
            Series {
                name: "roll".into(),
                points: pts(Coord::Roll as usize),
                dashed: false,
            },
            Series {
                name: format!("steer ({steer_name})"),
                points: pts(steer),
                dashed: true,
            },
        ],
    )
}

fn sim_summary(name: &str, a: &SimulateArgs, run: &Run, steer: usize) -> String {
    let mut s = String::new();
    let integ = match a.integrator {
        IntegratorKind::Dopri5 => {
            format!("Dormand–Prince 5(4), rtol {:e}, atol {:e}", a.rtol, a.atol)
        }
        IntegratorKind::Rk4 => format!("RK4, step {} s", a.dt),
    };
    let _ = writeln!(
        s,
        "{name}: from {} m/s, roll {}° + {} rad/s, steer {}° + {} rad/s about the static equilibrium, {} steering-torque profile(s){}{}; {integ}; output every {} s",
        a.speed,
        a.roll,
        a.roll_rate,
        a.steer,
        a.steer_rate,
        a.torque.len(),
        if a.drive.is_empty() {
            String::new()
        } else {
            format!(", {} drive-torque profile(s)", a.drive.len())
        },
        if a.hold_speed {
            format!(", speed held (τ {} s)", a.hold_time_constant)
        } else {
            String::new()
        },
        a.dt
    );
    let _ = writeln!(
        s,
        "  {} steps accepted, {} rejected, {} evaluations",
        run.stats.accepted_steps, run.stats.rejected_steps, run.stats.evaluations
    );
    let last = run.samples.last();
    let t_end = last.map_or(0.0, |x| x.state.t);
    match &run.outcome {
        Outcome::Completed => {
            let _ = writeln!(s, "  completed {t_end} s");
        }
        Outcome::Capsized { t_s, roll_rad } => {
            let _ = writeln!(
                s,
                "  capsized at t = {t_s:.3} s (roll {:.1}°)",
                roll_rad.to_degrees()
            );
        }
        Outcome::ConstraintFailure { t_s, error } => {
            let _ = writeln!(s, "  stopped at t = {t_s:.3} s: {error}");
        }
    }
    let peak = run
        .samples
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.state.q[Coord::Roll as usize].abs()));
    let _ = writeln!(s, "  largest |roll| {:.4}°", peak.to_degrees());
    if let (Some(first), Some(last)) = (run.samples.first(), last) {
        let drift = run
            .samples
            .iter()
            .map(|x| (x.energy_j - first.energy_j).abs())
            .fold(0.0, f64::max)
            / first.energy_j.abs().max(f64::MIN_POSITIVE);
        let _ = writeln!(
            s,
            "  final roll {:.6}°, steer {:.6}°, forward speed {:.6} m/s",
            last.state.q[Coord::Roll as usize].to_degrees(),
            last.state.q[steer].to_degrees(),
            last.forward_speed_mps
        );
        let _ = writeln!(s, "  energy drift {drift:.2e} (relative, largest)");
    }
    s
}

/// The sum of the profiles given (CSV tables read), `None` if none.
fn summed(args: &[ProfileArg]) -> Result<Option<Profile>, String> {
    let mut profiles = Vec::new();
    for p in args {
        match p {
            ProfileArg::Given(p) => profiles.push(p.clone()),
            ProfileArg::Csv(path) => profiles.push(read_profile_csv(path)?),
        }
    }
    Ok(match profiles.len() {
        0 => None,
        1 => profiles.pop(),
        _ => Some(Profile::Sum(profiles)),
    })
}

/// Runs `trike simulate`; returns the exit code.
pub fn run_simulate(a: &SimulateArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let Some(l) = load(&a.file, a.rolling, err) else {
        return EXIT_INVALID;
    };
    let model = &l.model;
    // The steering angle is the first internal coordinate when it is free.
    let steer = model.internal(0);
    if !model.independent_coords().contains(&steer) {
        let _ = writeln!(
            err,
            "{}: error: the model has no free steering coordinate",
            a.file.display()
        );
        return EXIT_INVALID;
    }
    let steer_name = crate::dynamics::coordinate_name(&l.spec, steer);
    let (steer_torque, drive_torque) = match (summed(&a.torque), summed(&a.drive)) {
        (Ok(s), Ok(d)) => (s, d),
        (Err(e), _) => {
            let _ = writeln!(err, "error: steering torque: {e}");
            return EXIT_INVALID;
        }
        (_, Err(e)) => {
            let _ = writeln!(err, "error: drive torque: {e}");
            return EXIT_INVALID;
        }
    };
    let inputs: Vec<Input> = steer_torque
        .into_iter()
        .map(|torque_nm| Input {
            joint: steer_name.clone(),
            torque_nm,
        })
        .collect();
    let drive_wheel = drive_wheel_of(&l.spec, a.drive_wheel.as_ref());
    let start = (|| {
        let mut q0 = model.static_equilibrium(&nalgebra::DVector::zeros(model.n_coords()))?;
        q0[Coord::Roll as usize] += a.roll.to_radians();
        q0[steer] += a.steer.to_radians();
        let q0 = model.assemble(&q0)?;
        let mut u = model.forward_speeds(&q0, a.speed)?;
        let ir = model
            .speed_of(Coord::Roll as usize)
            .ok_or(trike_dynamics::DynamicsError::NoForwardSpeed)?;
        u[ir] = a.roll_rate;
        if a.steer_rate != 0.0 {
            let is = model.speed_of(steer).ok_or_else(|| {
                trike_dynamics::DynamicsError::InvalidOption(
                    "the steering angle has no independent speed (rolling contact makes it dependent?)".into(),
                )
            })?;
            u[is] = a.steer_rate;
        }
        let mut controllers: Vec<Box<dyn Controller>> = Vec::new();
        if let Some(p) = &drive_torque {
            controllers.push(Box::new(WheelDrive::new(model, &drive_wheel, p.clone())?));
        }
        if a.hold_speed {
            controllers.push(Box::new(SpeedHold::new(
                model,
                &drive_wheel,
                Profile::Constant { value: a.speed },
                a.hold_time_constant,
                a.max_drive_torque,
                a.max_brake_torque,
            )?));
        }
        let controllers: Vec<&dyn Controller> = controllers.iter().map(|c| c.as_ref()).collect();
        let opts = Simulation {
            integrator: match a.integrator {
                IntegratorKind::Dopri5 => Integrator::Dopri5 {
                    rtol: a.rtol,
                    atol: a.atol,
                    max_step_s: 0.05,
                },
                IntegratorKind::Rk4 => Integrator::Rk4 { dt_s: a.dt },
            },
            duration_s: a.duration,
            output_step_s: a.dt,
            capsize_roll_rad: a.capsize_deg.to_radians(),
            max_steps: 10_000_000,
        };
        run_controlled(model, &State::new(0.0, q0, u), &inputs, &controllers, &opts)
    })();
    let result = match start {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(err, "{}: error: {e}", a.file.display());
            return EXIT_INVALID;
        }
    };
    let run = result;
    let csv = match sim_csv(model, &run, steer) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(err, "{}: error: {e}", a.file.display());
            return EXIT_INVALID;
        }
    };
    let summary = sim_summary(&l.name, a, &run, steer);
    let mut ok = true;
    match &a.out {
        Some(dir) => {
            ok &= write_file(
                &dir.join(format!("{}_simulate.csv", l.name)),
                &csv,
                out,
                err,
            );
            ok &= write_file(
                &dir.join(format!("{}_simulate.svg", l.name)),
                &sim_plot(&l.name, &run, steer, &steer_name),
                out,
                err,
            );
            ok &= out.write_all(summary.as_bytes()).is_ok();
        }
        None => {
            ok &= out.write_all(csv.as_bytes()).is_ok();
            let _ = err.write_all(summary.as_bytes());
        }
    }
    if let Outcome::ConstraintFailure { t_s, error } = &run.outcome {
        let _ = writeln!(
            err,
            "{}: error: the simulation failed after {t_s} s: {error}",
            a.file.display()
        );
        return EXIT_INVALID;
    }
    if ok { 0 } else { EXIT_INVALID }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::cli::EXIT_USAGE;

    fn bicycle() -> String {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles/benchmark_bicycle.toml")
            .to_str()
            .unwrap()
            .to_string()
    }

    fn trike(args: &[&str]) -> (i32, String, String) {
        crate::cli::run_args(args)
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("trike-dyn-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn eigen_text_reports_weave_and_capsize_speeds() {
        let f = bicycle();
        let (code, out, err) = trike(&["eigen", &f, "--speeds", "0:10:0.1"]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("weave speed   4.2924 m/s"), "{out}");
        assert!(out.contains("capsize speed 6.0243 m/s"), "{out}");
        assert!(
            out.contains("self-stable for 4.2924 < v < 6.0243 m/s"),
            "{out}"
        );
        assert!(out.contains("q = [roll, steer]"), "{out}");
        // One table row per speed.
        let rows = out
            .lines()
            .filter(|l| {
                l.trim_start().starts_with(|c: char| c.is_ascii_digit()) && !l.contains("m/s")
            })
            .count();
        assert_eq!(rows, 101, "{out}");
    }

    #[test]
    fn eigen_csv_and_json_and_plots() {
        let f = bicycle();
        let (code, out, err) = trike(&["eigen", &f, "--speeds", "0:10:0.1", "--format", "csv"]);
        assert_eq!(code, 0, "{err}");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(
            lines[0],
            "speed_mps,re_1,im_1,re_2,im_2,re_3,im_3,re_4,im_4"
        );
        assert_eq!(lines.len(), 102);
        assert!(lines[4].starts_with("0.3,"), "{}", lines[4]);
        // Table 2 of the paper at 5 m/s, sorted by real part: castering,
        // the weave pair (−, +), capsize.
        let row: Vec<f64> = lines[51].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(row[0], 5.0);
        let (re_w, im_w) = (row[5], row[6].abs());
        assert!((re_w + 0.775_341_882_195_85).abs() < 1e-6, "{row:?}");
        assert!((im_w - 4.464_867_713_788_23).abs() < 1e-6, "{row:?}");

        let dir = temp_dir("eigen");
        let d = dir.to_str().unwrap();
        let (code, out, err) = trike(&[
            "eigen", &f, "--speeds", "0:10:0.5", "--format", "json", "--out", d,
        ]);
        assert_eq!(code, 0, "{err}");
        let j: Value = serde_json::from_str(&out).unwrap();
        let w = j["weave_speed_mps"].as_f64().unwrap();
        let c = j["capsize_speed_mps"].as_f64().unwrap();
        assert_eq!(format!("{w:.4} {c:.4}"), "4.2924 6.0243");
        assert_eq!(j["speeds"].as_array().unwrap().len(), 21);
        for f in ["eigen.csv", "eigen_real.svg", "eigen_imag.svg"] {
            let p = dir.join(format!("benchmark_bicycle_{f}"));
            let s = std::fs::read_to_string(&p).unwrap();
            let listed = j["files"].as_array().unwrap();
            assert!(
                listed.iter().any(|x| x == &p.display().to_string()),
                "{out}"
            );
            if f.ends_with("svg") {
                assert!(s.starts_with("<svg") && s.matches("<polyline").count() >= 4);
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn eigen_usage_and_invalid_input() {
        let f = bicycle();
        for bad in ["10:0:1", "0:10:0", "0:10", "a:b:c", "0:1e9:1e-6"] {
            let (code, _, err) = trike(&["eigen", &f, "--speeds", bad]);
            assert_eq!(code, EXIT_USAGE, "{bad}: {err}");
        }
        let (code, _, _) = trike(&["eigen", &f, "--format", "xml"]);
        assert_eq!(code, EXIT_USAGE);
        let (code, _, err) = trike(&["eigen", "/nonexistent/bike.toml"]);
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("/nonexistent/bike.toml"), "{err}");
        // A file that loads but whose model has no wheel on the ground
        // would be caught by the vehicle validation; a broken TOML file:
        let dir = temp_dir("bad");
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("broken.toml");
        std::fs::write(&p, "schema = 1\n[vehicle\n").unwrap();
        let (code, _, err) = trike(&["eigen", p.to_str().unwrap()]);
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("broken.toml"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn speed_ranges() {
        let r = parse_speeds("0:10:0.1").unwrap();
        let v = r.speeds();
        assert_eq!(v.len(), 101);
        assert_eq!(v[3], 0.3);
        assert_eq!(v[100], 10.0);
        assert_eq!(parse_speeds("4.6").unwrap().speeds(), vec![4.6]);
        assert_eq!(
            parse_speeds("1:2:0.3").unwrap().speeds(),
            vec![1.0, 1.3, 1.6, 1.9]
        );
    }

    #[test]
    fn simulate_writes_csv_and_plot() {
        let f = bicycle();
        let dir = temp_dir("sim");
        let d = dir.to_str().unwrap();
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "4.6",
            "--roll-rate",
            "0.5",
            "--duration",
            "0.4",
            "--dt",
            "0.02",
            "--out",
            d,
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("completed 0.4 s"), "{out}");
        let csv = std::fs::read_to_string(dir.join("benchmark_bicycle_simulate.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], SIM_HEADER);
        assert_eq!(lines.len(), 22);
        let first: Vec<f64> = lines[1].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(first[0], 0.0);
        assert_eq!(first[7], 0.5);
        assert!((first[9] - 4.6).abs() < 1e-12);
        let last: Vec<f64> = lines[21].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(last[0], 0.4);
        assert!(last.iter().all(|x| x.is_finite()));
        assert!(last[5] > 0.01, "rolled right: {last:?}");
        // Ran 0.4 s forward along x.
        assert!((last[1] - 4.6 * 0.4).abs() < 0.05, "{last:?}");
        let svg = std::fs::read_to_string(dir.join("benchmark_bicycle_simulate.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("steer (steer)"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn simulate_with_drive_torque_and_speed_hold() {
        // 12 N·m on the rear wheel of the upright benchmark bicycle:
        // v̇ = T / (r_R (m + I_R/r_R² + I_F/r_F²)).
        let f = bicycle();
        let col = |csv: &str, row: usize, k: usize| -> f64 {
            csv.lines()
                .nth(row)
                .unwrap()
                .split(',')
                .nth(k)
                .unwrap()
                .parse()
                .unwrap()
        };
        let args = ["simulate", &f, "--speed", "3", "--roll-rate", "0"];
        let (code, out, err) = trike(
            &[
                &args[..],
                &["--duration", "1", "--dt", "0.5", "--drive", "const:12"],
            ]
            .concat(),
        );
        assert_eq!(code, 0, "{err}");
        let me = 94.0 + 0.12 / 0.09 + 0.28 / 0.1225;
        assert!(
            (col(&out, 3, 9) - (3.0 + 12.0 / (0.3 * me))).abs() < 1e-6,
            "{out}"
        );
        assert_eq!(col(&out, 3, 11), 12.0);
        // The speed hold brings a braked bicycle back to its start speed.
        let (code, out, err) = trike(
            &[
                &args[..],
                &[
                    "--duration",
                    "6",
                    "--dt",
                    "1",
                    "--hold-speed",
                    "--hold-time-constant",
                    "0.3",
                ],
                &["--drive", "pulse:0:1:-10"],
            ]
            .concat(),
        );
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("speed held (τ 0.3 s)"), "{err}");
        assert!(col(&out, 2, 9) < 3.0 - 1e-3, "{out}");
        assert!((col(&out, 7, 9) - 3.0).abs() < 1e-3, "{out}");
        // A speed with a unit: 10.8 km/h is 3 m/s.
        let (code, out_kmh, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "10.8km/h",
            "--roll-rate",
            "0",
            "--duration",
            "0.5",
            "--dt",
            "0.5",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!((col(&out_kmh, 1, 9) - 3.0).abs() < 1e-12, "{out_kmh}");
        let (code, _, err) = trike(&["simulate", &f, "--speed", "3 mph"]);
        assert_ne!(code, 0);
        assert!(err.contains("is not a speed"), "{err}");
        // Unknown drive wheel: a clear error.
        let (code, _, err) = trike(
            &[
                &args[..],
                &["--drive", "const:1", "--drive-wheel", "middle"],
            ]
            .concat(),
        );
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("middle"), "{err}");
    }

    #[test]
    fn simulate_reports_a_capsize_and_prints_csv_without_out() {
        let f = bicycle();
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "1",
            "--duration",
            "3",
            "--dt",
            "0.02",
            "--capsize-deg",
            "30",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.starts_with(SIM_HEADER));
        assert!(err.contains("capsized at t = "), "{err}");
    }

    #[test]
    fn simulate_with_steering_torque_profiles() {
        // A step of 0.5 N·m left plus a table from a CSV file: the torque
        // column is their sum; counter-steering leans the bicycle right.
        let f = bicycle();
        let dir = temp_dir("torque");
        std::fs::create_dir_all(&dir).unwrap();
        let table = dir.join("torque.csv");
        std::fs::write(&table, "t_s,torque_nm\n0,0\n0.5,0.1\n1,0.1\n").unwrap();
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "5",
            "--roll-rate",
            "0",
            "--duration",
            "1",
            "--dt",
            "0.05",
            "--torque",
            "step:0.2:0.5",
            "--torque",
            &format!("csv:{}", table.display()),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains("2 steering-torque profile(s); Dormand–Prince"),
            "{err}"
        );
        let rows: Vec<Vec<f64>> = out
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 21);
        let at = |t: f64| rows.iter().find(|r| (r[0] - t).abs() < 1e-9).unwrap();
        assert_eq!(at(0.1)[10], 0.1 * 0.2);
        assert!((at(0.75)[10] - 0.6).abs() < 1e-12);
        assert!(at(1.0)[5] > 0.0, "leans right: {:?}", at(1.0));
        // A broken table names the file and line; a bad profile is a usage
        // error.
        std::fs::write(&table, "t_s,torque_nm\n0,0\n0.5,x\n").unwrap();
        let (code, _, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "5",
            "--torque",
            &format!("csv:{}", table.display()),
        ]);
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("torque.csv:3:"), "{err}");
        for bad in ["step:1", "sine:1:0", "ramp:2:1:3", "wobble:1", "csv:"] {
            let (code, _, err) = trike(&["simulate", &f, "--speed", "5", "--torque", bad]);
            assert_eq!(code, EXIT_USAGE, "{bad}: {err}");
        }
        // RK4 as well.
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "5",
            "--duration",
            "0.2",
            "--dt",
            "0.05",
            "--integrator",
            "rk4",
        ]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(out.lines().count(), 6);
        assert!(err.contains("RK4, step 0.05 s"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn eigen_names_modes_and_gives_the_roll_transfer_function() {
        let f = bicycle();
        let dir = temp_dir("frf");
        let d = dir.to_str().unwrap();
        let (code, out, err) = trike(&[
            "eigen",
            &f,
            "--speeds",
            "3:6:1",
            "--frf",
            "0.2:2:0.2",
            "--out",
            d,
        ]);
        assert_eq!(code, 0, "{err}");
        for name in ["weave", "capsize", "castering"] {
            assert!(out.contains(name), "{name}: {out}");
        }
        assert!(out.contains("roll per steering torque at `steer`"), "{out}");
        let frf = std::fs::read_to_string(dir.join("benchmark_bicycle_frf.csv")).unwrap();
        let lines: Vec<&str> = frf.lines().collect();
        assert_eq!(lines.len(), 1 + 4 * 10, "{frf}");
        // The response at 0.2 Hz, 5 m/s: finite, the lag within one
        // period, magnitude, phase and lag consistent with the components.
        let row: Vec<f64> = lines
            .iter()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse().unwrap())
                    .collect::<Vec<f64>>()
            })
            .find(|r| r[0] == 5.0 && (r[1] - 0.2).abs() < 1e-12)
            .unwrap();
        assert!(row[4] > 0.0 && (0.0..5.0).contains(&row[6]), "{row:?}");
        let lag = (-row[3].atan2(row[2])).rem_euclid(2.0 * std::f64::consts::PI)
            / (2.0 * std::f64::consts::PI * 0.2);
        assert!((lag - row[6]).abs() < 1e-5, "{row:?}");
        assert!((row[2].hypot(row[3]) - row[4]).abs() < 1e-12, "{row:?}");
        assert!(
            (row[3].atan2(row[2]).to_degrees() - row[5]).abs() < 1e-5,
            "{row:?}"
        );
        let modes = std::fs::read_to_string(dir.join("benchmark_bicycle_modes.csv")).unwrap();
        assert!(modes.starts_with("speed_mps,mode,re,im,frequency_hz,damping_ratio"));
        assert_eq!(modes.lines().count(), 1 + 4 * 3, "{modes}");
        assert!(
            std::fs::read_to_string(dir.join("benchmark_bicycle_frf.svg"))
                .unwrap()
                .starts_with("<svg")
        );
        let (code, _, _) = trike(&["eigen", &f, "--frf", "2:1:0.1"]);
        assert_eq!(code, EXIT_USAGE);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn simulate_usage_errors() {
        let f = bicycle();
        for args in [
            vec!["simulate", &f],
            vec!["simulate", &f, "--speed", "x"],
            vec!["simulate", &f, "--speed", "4", "--dt", "0"],
            vec!["simulate", &f, "--speed", "4", "--duration", "-1"],
            vec!["simulate", &f, "--speed", "inf"],
        ] {
            let (code, _, _) = trike(&args);
            assert_eq!(code, EXIT_USAGE, "{args:?}");
        }
    }
}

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

/// One row of `trike trim`.
struct TrimRow {
    speed_kmh: f64,
    trim: trike_dynamics::trim::Trim,
    /// Modes about the trim (`--modes`).
    modes: Vec<NamedMode>,
}

/// A mode's name, eigenvalue (1/s), frequency (Hz) and damping ratio.
type NamedMode = (String, nalgebra::Complex<f64>, f64, f64);

/// The named modes about a trim.
fn trim_modes(
    l: &Loaded,
    trim: &trike_dynamics::trim::Trim,
    spec: &trike_dynamics::trim::TurnSpec,
) -> Result<Vec<NamedMode>, String> {
    let ss = trike_dynamics::linear::state_space_about_trim(&l.model, trim, spec)
        .map_err(|e| e.to_string())?;
    let modes = ss.modes(l.model.internal(0)).map_err(|e| e.to_string())?;
    Ok(modes
        .iter()
        .map(|m| {
            let name = match m.kind {
                ModeKind::Coordinate(k) => {
                    format!("{} mode", rate_name(&l.spec, ss.rate_coords[k]))
                }
                k => k.name(),
            };
            (name, m.eigenvalue, m.frequency_hz(), m.damping_ratio())
        })
        .collect())
}

/// Which side of the centreline a wheel is on: +1 left, −1 right, 0 on it
/// (within 1 mm), from its design centre.
fn wheel_side(l: &Loaded, wheel: &str) -> f64 {
    l.spec
        .linkage
        .wheels
        .iter()
        .find(|w| w.name == wheel)
        .map_or(0.0, |w| {
            if w.center.y > 1e-3 {
                1.0
            } else if w.center.y < -1e-3 {
                -1.0
            } else {
                0.0
            }
        })
}

/// Camber per docs/conventions.md (positive: the top leans away from the
/// centreline) from the inclination (positive: the top leans left): the
/// inclination on a left wheel, its negative on a right one, none on the
/// centreline (issue 18: a left turn printed +11.8° for every wheel).
fn camber_of(side: f64, inclination_rad: f64) -> Option<f64> {
    (side != 0.0).then_some(side * inclination_rad)
}

fn trim_csv(rows: &[TrimRow], radius: f64, side: &dyn Fn(&str) -> f64) -> String {
    let mut s = String::from(
        "speed_kmh,radius_m,lateral_accel_mps2,roll_deg,steer_torque_nm,drive_torque_nm,roll_index_nm_per_rad,acceleration_index_nm_s2_per_m",
    );
    if let Some(r) = rows.first() {
        for w in &r.trim.wheels {
            let _ = write!(
                s,
                ",{0}_steer_deg,{0}_camber_deg,{0}_inclination_deg,{0}_slip_deg,{0}_fz_n,{0}_fy_n,{0}_fx_n,{0}_mz_nm,{0}_steering_ratio",
                w.wheel
            );
        }
    }
    s.push('\n');
    for r in rows {
        let t = &r.trim;
        let v = r.speed_kmh / 3.6;
        let _ = write!(
            s,
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
            r.speed_kmh,
            radius,
            t.lateral_accel_mps2,
            t.roll_rad.to_degrees(),
            t.steer_torque_nm,
            t.drive_torque_nm,
            trike_dynamics::trim::roll_index(t.steer_torque_nm, t.roll_rad),
            trike_dynamics::trim::acceleration_index(t.steer_torque_nm, v, radius)
        );
        let rear_slip = t.wheels.last().map_or(0.0, |w| w.alpha_rad);
        for w in &t.wheels {
            // Eq. 7 is defined for steered wheels only (empty cell).
            let xi = steering_ratio_of(rear_slip, w).map_or_else(String::new, |x| format!("{x:e}"));
            // A centreline wheel has no camber (empty cell), only inclination.
            let camber = camber_of(side(&w.wheel), w.camber_rad)
                .map_or_else(String::new, |c| format!("{:e}", c.to_degrees()));
            let _ = write!(
                s,
                ",{:e},{camber},{:e},{:e},{:e},{:e},{:e},{:e},{xi}",
                w.steer_rad.to_degrees(),
                w.camber_rad.to_degrees(),
                w.alpha_rad.to_degrees(),
                w.fz_n,
                w.fy_n,
                w.fx_n,
                w.mz_nm,
            );
        }
        s.push('\n');
    }
    s
}

fn trim_text(
    name: &str,
    rows: &[TrimRow],
    radius: f64,
    gravity: f64,
    side: &dyn Fn(&str) -> f64,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name}: steady turn on a {radius} m circle (positive: left); camber positive with the top away from the centreline, inclination positive with the top leaning left (docs/conventions.md)"
    );
    let _ = writeln!(
        s,
        "  (the roll exceeds the point-contact atan(v²/gR): toroidal tires' contacts move inward as the wheels lean, the spinning wheels' gyroscopic moment in the turn asks for more lean, and the tire forces add their own moments — docs/tires.md)"
    );
    for r in rows {
        let t = &r.trim;
        let v = r.speed_kmh / 3.6;
        let _ = writeln!(
            s,
            "  {} km/h: lateral acceleration {:.3} m/s², roll {:.3}° (kinematic atan(v²/gR) {:.3}°), steering torque {:.4} N·m, drive torque {:.3} N·m ({} iterations, residual {:.1e})",
            r.speed_kmh,
            t.lateral_accel_mps2,
            t.roll_rad.to_degrees(),
            -(t.lateral_accel_mps2 / gravity).atan().to_degrees(),
            t.steer_torque_nm,
            t.drive_torque_nm,
            t.iterations,
            t.residual
        );
        let _ = writeln!(
            s,
            "    roll index τ/φ {:.4} N·m/rad (Eq. 5), acceleration index τ/(V²/R) {:.4} N·m·s²/m (Eq. 6)",
            trike_dynamics::trim::roll_index(t.steer_torque_nm, t.roll_rad),
            trike_dynamics::trim::acceleration_index(t.steer_torque_nm, v, radius)
        );
        let rear_slip = t.wheels.last().map_or(0.0, |w| w.alpha_rad);
        for w in &t.wheels {
            let xi = steering_ratio_of(rear_slip, w)
                .map_or_else(String::new, |x| format!("  steering ratio (Eq. 7) {x:.4}"));
            let camber = camber_of(side(&w.wheel), w.camber_rad).map_or_else(
                || "       —".to_string(),
                |c| format!("{:>8.3}°", c.to_degrees()),
            );
            let _ = writeln!(
                s,
                "    {:<9} steer {:>8.4}°  camber {camber}  (inclination {:>8.3}°)  slip {:>8.4}°  Fz {:>8.1} N  Fy {:>8.1} N  Fx {:>7.1} N  Mz {:>7.3} N·m{xi}",
                w.wheel,
                w.steer_rad.to_degrees(),
                w.camber_rad.to_degrees(),
                w.alpha_rad.to_degrees(),
                w.fz_n,
                w.fy_n,
                w.fx_n,
                w.mz_nm,
            );
        }
        if !r.modes.is_empty() {
            let _ = writeln!(
                s,
                "    modes in the turn (eigenvalue 1/s, Hz, damping ratio):"
            );
            for (name, z, f, zeta) in &r.modes {
                let _ = writeln!(
                    s,
                    "      {name:<22} {:>10.4} {:+10.4}i  {f:7.3} Hz  ζ {zeta:7.3}",
                    z.re, z.im
                );
            }
        }
    }
    s
}

/// Eq. 7 for a steered wheel (`None` for a wheel that does not steer):
/// rear slip `λ_R` is the last wheel's.
fn steering_ratio_of(rear_slip: f64, w: &trike_dynamics::model::WheelState) -> Option<f64> {
    (w.steer_rad.abs() > 1e-9)
        .then(|| trike_dynamics::trim::steering_ratio(rear_slip, w.alpha_rad, w.steer_rad))
}

/// Runs `trike trim`; returns the exit code.
pub fn run_trim(a: &TrimArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let speeds = match (&a.speed, &a.speeds) {
        (Some(v), None) => vec![*v],
        (None, Some(r)) => r.speeds(),
        _ => {
            let _ = writeln!(
                err,
                "error: give --speed V or --speeds START:STOP:STEP (m/s, or with a unit: 30km/h, 10:40:5km/h)"
            );
            return crate::cli::EXIT_USAGE;
        }
    };
    if a.radius == 0.0 || !a.radius.is_finite() {
        let _ = writeln!(err, "error: --radius must be a non-zero number of metres");
        return crate::cli::EXIT_USAGE;
    }
    let Some(l) = load(&a.file, false, err) else {
        return EXIT_INVALID;
    };
    if !l.model.has_tires() {
        let _ = writeln!(
            err,
            "{}: error: a steady turn needs tire models ([tires.NAME] with model = \"linear\" or \"magic_formula\"); rolling without slip has no slip to balance",
            a.file.display()
        );
        return EXIT_INVALID;
    }
    let steer_joint = crate::dynamics::coordinate_name(&l.spec, l.model.internal(0));
    let drive_wheel = drive_wheel_of(&l.spec, a.drive_wheel.as_ref());
    let mut rows: Vec<TrimRow> = Vec::new();
    let mut failed = None;
    for v in speeds {
        let spec = trike_dynamics::trim::TurnSpec {
            speed_mps: v / 3.6,
            radius_m: a.radius,
            steer_joint: steer_joint.clone(),
            drive_wheel: drive_wheel.clone(),
        };
        match trike_dynamics::trim::steady_turn(&l.model, &spec, rows.last().map(|r| &r.trim)) {
            Ok(trim) => {
                let modes = if a.modes {
                    match trim_modes(&l, &trim, &spec) {
                        Ok(m) => m,
                        Err(e) => {
                            failed =
                                Some(format!("no steady turn at {v} km/h: linearisation: {e}"));
                            break;
                        }
                    }
                } else {
                    Vec::new()
                };
                rows.push(TrimRow {
                    speed_kmh: v,
                    trim,
                    modes,
                });
            }
            Err(e @ trike_dynamics::DynamicsError::NoSteadyTurn { .. }) => {
                failed = Some(e.to_string());
                break;
            }
            Err(e) => {
                failed = Some(format!("no steady turn at {v} km/h: {e}"));
                break;
            }
        }
    }
    let side = |w: &str| wheel_side(&l, w);
    let csv = trim_csv(&rows, a.radius, &side);
    let mut ok = true;
    if let Some(dir) = &a.out {
        ok &= write_file(&dir.join(format!("{}_trim.csv", l.name)), &csv, out, err);
        let series = |f: &dyn Fn(&TrimRow) -> f64, name: &str, dashed: bool| Series {
            name: name.into(),
            points: rows.iter().map(|r| (r.speed_kmh, f(r))).collect(),
            dashed,
        };
        let svg = line_plot(
            &format!("{}: steady circle, R = {} m", l.name, a.radius),
            "speed, km/h",
            "steering torque N·m; roll deg/10",
            &[
                series(&|r| r.trim.steer_torque_nm, "steering torque", false),
                series(&|r| r.trim.roll_rad.to_degrees() / 10.0, "roll / 10", true),
            ],
        );
        ok &= write_file(&dir.join(format!("{}_trim.svg", l.name)), &svg, out, err);
    }
    let text = match a.format {
        EigenFormat::Text => trim_text(&l.name, &rows, a.radius, l.model.gravity(), &side),
        EigenFormat::Csv => csv,
        EigenFormat::Json => {
            let j: Vec<Value> = rows
                .iter()
                .map(|r| {
                    json!({
                        "speed_kmh": r.speed_kmh,
                        "roll_deg": r.trim.roll_rad.to_degrees(),
                        "steer_torque_nm": r.trim.steer_torque_nm,
                        "drive_torque_nm": r.trim.drive_torque_nm,
                        "lateral_accel_mps2": r.trim.lateral_accel_mps2,
                        "coordinates": l.model.independent_coords().iter().map(|&c| {
                            (crate::dynamics::coordinate_name(&l.spec, c), r.trim.q[c])
                        }).collect::<std::collections::BTreeMap<String, f64>>(),
                        "roll_index": trike_dynamics::trim::roll_index(r.trim.steer_torque_nm, r.trim.roll_rad),
                        "acceleration_index": trike_dynamics::trim::acceleration_index(r.trim.steer_torque_nm, r.speed_kmh / 3.6, a.radius),
                        "modes": r.modes.iter().map(|(name, z, f, zeta)| json!({
                            "name": name, "eigenvalue": [z.re, z.im], "frequency_hz": f, "damping_ratio": zeta,
                        })).collect::<Vec<_>>(),
                        "wheels": r.trim.wheels.iter().map(|w| json!({
                            "wheel": w.wheel, "steer_deg": w.steer_rad.to_degrees(),
                            "camber_deg": camber_of(side(&w.wheel), w.camber_rad).map(f64::to_degrees),
                            "inclination_deg": w.camber_rad.to_degrees(),
                            "slip_deg": w.alpha_rad.to_degrees(), "fz_n": w.fz_n, "fy_n": w.fy_n, "fx_n": w.fx_n, "mz_nm": w.mz_nm,
                        })).collect::<Vec<_>>(),
                    })
                })
                .collect();
            serde_json::to_string_pretty(
                &json!({"vehicle": l.name, "radius_m": a.radius, "trims": j, "failed": failed}),
            )
            .map(|x| x + "\n")
            .unwrap_or_default()
        }
    };
    ok &= out.write_all(text.as_bytes()).is_ok();
    if let Some(f) = failed {
        let _ = writeln!(err, "{}: error: {f}", a.file.display());
        return EXIT_INVALID;
    }
    if ok { 0 } else { EXIT_INVALID }
}

#[cfg(test)]
mod trim_tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    #[test]
    fn trim_needs_tires_and_a_valid_radius() {
        let bike = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles/benchmark_bicycle.toml");
        let f = bike.to_str().unwrap();
        let (code, _, err) = crate::cli::run_args(&["trim", f, "--speed", "20", "--radius", "30"]);
        assert_eq!(code, 1);
        assert!(err.contains("needs tire models"), "{err}");
        let (code, _, _) = crate::cli::run_args(&["trim", f, "--speed", "20", "--radius", "0"]);
        assert_eq!(code, crate::cli::EXIT_USAGE);
        let (code, _, _) = crate::cli::run_args(&["trim", f, "--radius", "20"]);
        assert_eq!(code, crate::cli::EXIT_USAGE);
    }
}

#[cfg(test)]
mod trim_research_tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    /// A turn beyond the vehicle's limit is a typed error that says where
    /// the steady turns end and why (the research co-link on its stop),
    /// the same for a left and a right turn. The continuation subdivides
    /// its steps, so it gets to the limit.
    #[test]
    #[ignore = "Newton on both trikes: run in release"]
    fn a_turn_beyond_the_limit_says_where_and_why() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/vehicles");
        let model = |f: &str| {
            let v = crate::spec::load(&dir.join(f)).unwrap();
            crate::dynamics::model_with_elements(&v).unwrap().0
        };
        let spec = |kmh: f64, r: f64, steer: &str| trike_dynamics::trim::TurnSpec {
            speed_mps: kmh / 3.6,
            radius_m: r,
            steer_joint: steer.into(),
            drive_wheel: "rear".into(),
        };
        let m = model("research_2f1r.toml");
        let e = trike_dynamics::trim::steady_turn(&m, &spec(30.0, 20.0, "steer_pivot"), None)
            .unwrap_err();
        let trike_dynamics::DynamicsError::NoSteadyTurn {
            reached_lateral_accel_mps2: a,
            ref why,
            ..
        } = e
        else {
            panic!("{e}")
        };
        assert!((1.4..2.0).contains(&a), "{e}");
        assert!(why.contains("`colink_pivot` is on its motion limit"), "{e}");
        // The same turn to the right: the same limit, mirrored.
        let e2 = trike_dynamics::trim::steady_turn(&m, &spec(30.0, -20.0, "steer_pivot"), None)
            .unwrap_err();
        let trike_dynamics::DynamicsError::NoSteadyTurn {
            reached_lateral_accel_mps2: a2,
            ..
        } = e2
        else {
            panic!("{e2}")
        };
        assert!((a - a2).abs() < 1e-6 * a, "{a} vs {a2}");
    }

    /// The co-link finding of issue 15: without centring the research
    /// co-link runs onto its ±5° stop in a turn and the trims give up near
    /// 12° of lean; a centring bushing (5 N·m/deg, 0.0035 N·m·s/deg) holds
    /// it and the trims reach about 20° (where the front linkage, as
    /// reconstructed, stops assembling: docs/vehicles.md).
    #[test]
    #[ignore = "Newton on the research trike: run in release"]
    fn a_colink_bushing_lets_the_research_trike_trim_to_20_degrees() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
        let text = std::fs::read_to_string(dir.join("vehicles/research_2f1r.toml")).unwrap();
        let tires = format!("\"{}/", dir.display());
        let with = text.replace("\"../", &tires).replacen(
            "\n[rear]\n",
            "\n[[front.bushings]]\njoint = \"colink_pivot\"\nrate_nm_per_deg = 5\ndamping_nms_per_deg = 0.0035\n\n[rear]\n",
            1,
        );
        let f = std::env::temp_dir().join(format!("trikelab_bushing_{}.toml", std::process::id()));
        std::fs::write(&f, with).unwrap();
        let plain = dir.join("vehicles/research_2f1r.toml");
        let trim = |file: &std::path::Path| {
            crate::cli::run_args(&[
                "trim",
                file.to_str().unwrap(),
                "--speed",
                "30km/h",
                "--radius",
                "20",
                "--format",
                "json",
            ])
        };
        let (code, _, err) = trim(&plain);
        assert_ne!(
            code, 0,
            "the plain research trike now trims at 30 km/h on 20 m: {err}"
        );
        let (code, out, err) = trim(&f);
        let _ = std::fs::remove_file(&f);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let roll = j["trims"][0]["roll_deg"].as_f64().unwrap();
        let v: f64 = 30.0 / 3.6;
        let kinematic = (v * v / (9.81 * 20.0)).atan().to_degrees();
        assert!(roll < -kinematic && roll > -30.0, "{roll} vs {kinematic}");
    }

    #[test]
    #[ignore = "Newton on the research trike: run in release"]
    fn the_research_trike_trims_on_a_20_m_circle() {
        // Counter-steering torque (opposite to the turn) and more lean than
        // atan(v²/(gR)) on its wide tires; both front wheels loaded; the
        // steady-circle curve up to 20 km/h solves speed by speed.
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles/research_2f1r.toml");
        let (code, out, err) = crate::cli::run_args(&[
            "trim",
            f.to_str().unwrap(),
            "--speeds",
            "5:20:5km/h",
            "--radius",
            "20",
            "--format",
            "csv",
        ]);
        assert_eq!(code, 0, "{err}");
        let rows: Vec<Vec<String>> = out
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        assert_eq!(rows.len(), 4, "{out}");
        for r in &rows {
            let num = |k: usize| r[k].parse::<f64>().unwrap();
            let (v, roll, tau) = (num(0) / 3.6, num(3), num(4));
            let kinematic = (v * v / (9.81 * 20.0)).atan().to_degrees();
            assert!(roll < 0.0 && -roll > 0.9 * kinematic, "{r:?}");
            assert!(tau < 0.0, "counter-steering torque: {r:?}");
            // front_l and front_r loads (columns 8 + 4 and 17 + 4: nine
            // columns per wheel, camber and inclination among them).
            assert!(num(12) > 100.0 && num(21) > 100.0, "{r:?}");
        }
        // Modes in the turn at 15 km/h: one wobble, the weave and the
        // capsize named, every eigenvalue finite.
        let (code, out, err) = crate::cli::run_args(&[
            "trim",
            f.to_str().unwrap(),
            "--speed",
            "15km/h",
            "--radius",
            "20",
            "--modes",
            "--format",
            "json",
        ]);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let modes = j["trims"][0]["modes"].as_array().unwrap();
        let named = |n: &str| modes.iter().filter(|m| m["name"] == n).count();
        assert_eq!(named("wobble"), 1, "{out}");
        assert!(named("weave") >= 1 && named("capsize") >= 1, "{out}");
        let wobble = modes.iter().find(|m| m["name"] == "wobble").unwrap();
        let hz = wobble["frequency_hz"].as_f64().unwrap();
        assert!((6.0..12.0).contains(&hz), "{hz}");
    }
}

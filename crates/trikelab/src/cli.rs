//! The `trike` command line: argument parsing, dispatch, output formats and
//! exit codes (0 success, 1 invalid input, 2 usage error).

use crate::check;
use crate::spec::SpecError;
use clap::{Args, Parser, Subcommand, ValueEnum};
use miette::{
    Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceSpan,
};
use std::io::Write;
use std::path::PathBuf;

/// Exit code: invalid input (a vehicle file with problems, unreadable file).
pub const EXIT_INVALID: i32 = 1;
/// Exit code: usage error (bad arguments).
pub const EXIT_USAGE: i32 = 2;

/// trike — design tools for 2F1R tilting three-wheelers.
#[derive(Debug, Parser)]
#[command(name = "trike", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Load and validate a vehicle file; print parts, mass, static wheel
    /// loads and the mobility of each mechanism.
    Check(CheckArgs),
    /// Size the springs and dampers (paper §2.5): rates from the wheel stroke
    /// and from the ride frequency, the choice between them, ride frequency,
    /// sag and damper rates.
    Springs(SpringsArgs),
    /// Solve the mechanisms from their hardpoints: steering geometry, toe,
    /// camber, caster, trail, instant centres, velocity ratios, full lock.
    Kinematics(KinematicsArgs),
    /// Derivatives of the design-position geometry (toe, camber, caster,
    /// KPI, trail, scrub, steer ratio, velocity ratios) with respect to every
    /// hardpoint coordinate, by implicit differentiation of the closure.
    Sensitivity(KinematicsArgs),
    /// Taguchi design of experiments: arrays and analysis.
    Taguchi(crate::cmd_taguchi::TaguchiArgs),
    /// Enumerate the atlas of (N, J) chains (number synthesis).
    Atlas(crate::cmd_topology::AtlasArgs),
    /// Specialize an atlas under requirements and constraints (TOML file).
    Synthesize(crate::cmd_topology::SynthesizeArgs),
    /// Linear stability of upright straight running against speed:
    /// eigenvalues, weave and capsize speeds, root-locus plots.
    Eigen(crate::cmd_eigen::EigenArgs),
    /// Nonlinear free motion after a roll-rate kick: roll, steer, their
    /// rates, forward speed and energy against time (CSV and SVG).
    Simulate(crate::cmd_simulate::SimulateArgs),
    /// Steady turn on tires at a speed (km/h) and radius (m): roll, steer
    /// angle of every wheel, slip angles, tire forces, steering and drive
    /// torque, and the steady-circle indexes (Eqs. 5–7); `--speeds` for
    /// the steady-circle curves.
    Trim(crate::cmd_trim::TrimArgs),
    /// Drive vehicles along route files with the preview rider (steering
    /// torque only, speed held): time histories, lanes passed, lateral
    /// error and the route indexes (Eqs. 5–9, delays).
    Route(crate::cmd_route::RouteArgs),
    /// `trike route` on every route file of `--routes-dir` (the paper's
    /// four handling tests).
    Routes(crate::cmd_route::RouteArgs),
    /// The design loop: a Taguchi experiment over hardpoint moves with
    /// kinematics and route simulations as responses (resumable,
    /// parallel, sharded: `plan`, `run`, `merge`).
    Study(crate::cmd_study::StudyArgs),
    /// The whole pipeline on a vehicle: check, kinematics, springs,
    /// stability and the four routes, into one HTML report.
    Run(crate::cmd_run::RunArgs),
    /// `trike run` on several vehicles side by side (the paper's §4:
    /// reference, research, optimised).
    Compare(crate::cmd_run::RunArgs),
}

/// `trike kinematics`.
#[derive(Debug, Args)]
pub struct KinematicsArgs {
    /// Vehicle file (TOML).
    pub file: PathBuf,
    /// Output format of the design-position report.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Also run a sweep and write it as CSV (one file per section into
    /// `--out`, or to standard output).
    #[arg(long, value_enum)]
    pub sweep: Option<crate::vehicle::kinematics::SweepKind>,
    /// Directory for the sweep CSV files (`<vehicle>_<section>_<sweep>.csv`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Check every `[[clearances]]` pair over the travel × handlebar envelope.
    #[arg(long)]
    pub clearance: bool,
    /// Sweep wheel travel START:STOP:STEP (bare numbers m; a unit after the
    /// last part applies to all: `-40:40:1mm`). Default ± stroke.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::units::parse_length_range)]
    pub travel: Option<[f64; 3]>,
    /// Sweep steering input START:STOP:STEP: handlebar angle (bare deg,
    /// `-30:30:0.5`) or rack travel (bare m, `-30:30:0.5mm`). Default ± lock.
    /// Steer and grid sweeps; a tilt sweep runs once per handlebar angle of
    /// it (default straight ahead).
    #[arg(long, allow_hyphen_values = true)]
    pub steer: Option<String>,
    /// Tilt sweep body roll START:STOP:STEP (bare deg, `-30:30:1`). Default ± 40°.
    /// A range a sweep does not use (e.g. `--steer` with `--sweep travel`)
    /// is an error.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::units::parse_angle_range)]
    pub roll: Option<[f64; 3]>,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable text.
    Text,
    /// JSON for programs.
    Json,
}

/// `trike check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Vehicle file (TOML).
    pub file: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// `trike springs`.
#[derive(Debug, Args)]
pub struct SpringsArgs {
    /// Vehicle file (TOML).
    pub file: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Ride-frequency band, Hz, as LOW:HIGH.
    #[arg(long, default_value = "1:2", value_parser = parse_band)]
    pub band: (f64, f64),
    /// Reproduce the paper's arithmetic (π = 3.14, ride frequency without the
    /// velocity ratio) instead of the exact one.
    #[arg(long)]
    pub paper: bool,
}

fn parse_band(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}`: expected LOW:HIGH in Hz, e.g. 1:2"))?;
    let lo: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("`{a}` is not a number"))?;
    let hi: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("`{b}` is not a number"))?;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(format!("band {lo}:{hi} Hz must satisfy 0 < LOW < HIGH"));
    }
    Ok((lo, hi))
}

/// Runs a parsed command line, writing results to `out` and diagnostics to
/// `err`; returns the process exit code.
pub fn run(cli: Cli, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    if wants_json(&cli.command) {
        // Errors in the format asked for: everything the command writes to
        // standard error becomes one JSON document there.
        let mut buf = Vec::new();
        let code = dispatch(cli, out, &mut buf);
        if !buf.is_empty() {
            let text = String::from_utf8_lossy(&buf);
            let _ = writeln!(err, "{}", errors_as_json(&text, code));
        }
        return code;
    }
    dispatch(cli, out, err)
}

/// Whether a command was asked for JSON output.
fn wants_json(c: &Command) -> bool {
    use crate::dyn_args::EigenFormat;
    match c {
        Command::Check(a) => a.format == Format::Json,
        Command::Springs(a) => a.format == Format::Json,
        Command::Kinematics(a) | Command::Sensitivity(a) => a.format == Format::Json,
        Command::Eigen(a) => a.format == EigenFormat::Json,
        Command::Trim(a) => a.format == EigenFormat::Json,
        _ => false,
    }
}

/// The diagnostics a command wrote (text) as one JSON object: each
/// `file:line:col: error at `key`: message` line (the stable head line of
/// every problem) as a structured error with the `help:` of its excerpt,
/// every other line that is not part of an excerpt as a message.
pub fn errors_as_json(text: &str, code: i32) -> String {
    let mut errors: Vec<serde_json::Value> = Vec::new();
    let mut messages: Vec<String> = Vec::new();
    for line in text.lines() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("help: ") {
            if let Some(serde_json::Value::Object(last)) = errors.last_mut() {
                last.insert("hint".into(), serde_json::Value::String(h.to_string()));
            }
            continue;
        }
        // Excerpt lines start indented or with box-drawing characters.
        if t.is_empty() || line.starts_with(' ') || !t.starts_with(|c: char| c.is_ascii_graphic()) {
            continue;
        }
        match parse_head(t) {
            Some(e) => errors.push(e),
            None => messages.push(t.to_string()),
        }
    }
    serde_json::json!({ "exit_code": code, "errors": errors, "messages": messages }).to_string()
}

/// `file[:line:col]: error[ at `key`]: message`, or `None`.
fn parse_head(t: &str) -> Option<serde_json::Value> {
    let (head, message) = t.split_once(": error")?;
    let rest = message
        .strip_prefix(" at `")
        .map_or(Some(("", message)), |r| r.split_once('`'))?;
    let (key, message) = (rest.0, rest.1.trim_start_matches(':').trim());
    let mut parts = head.rsplitn(3, ':');
    let (col, line, file) = (parts.next(), parts.next(), parts.next());
    let (file, line, col) = match (
        file,
        line.and_then(|l| l.parse::<usize>().ok()),
        col.and_then(|c| c.parse::<usize>().ok()),
    ) {
        (Some(f), Some(l), Some(c)) => (f.to_string(), Some(l), Some(c)),
        _ => (head.to_string(), None, None),
    };
    Some(serde_json::json!({
        "file": file,
        "line": line,
        "col": col,
        "key": if key.is_empty() { None } else { Some(key) },
        "message": message,
    }))
}

fn dispatch(cli: Cli, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    match cli.command {
        Command::Check(a) => check_cmd(&a, out, err),
        Command::Springs(a) => springs_cmd(&a, out, err),
        Command::Kinematics(a) => crate::cmd_kinematics::kinematics(&a, out, err),
        Command::Sensitivity(a) => crate::cmd_kinematics::sensitivity(&a, out, err),
        Command::Taguchi(a) => crate::cmd_taguchi::run(&a, out, err),
        Command::Atlas(a) => crate::cmd_topology::run_atlas(&a, out, err),
        Command::Synthesize(a) => crate::cmd_topology::run_synthesize(&a, out, err),
        Command::Eigen(a) => crate::cmd_eigen::run_eigen(&a, out, err),
        Command::Simulate(a) => crate::cmd_simulate::run_simulate(&a, out, err),
        Command::Trim(a) => crate::cmd_trim::run_trim(&a, out, err),
        Command::Route(a) => crate::cmd_route::run(&a, false, out, err),
        Command::Routes(a) => crate::cmd_route::run(&a, true, out, err),
        Command::Study(a) => crate::cmd_study::run(&a, out, err),
        Command::Run(a) | Command::Compare(a) => crate::cmd_run::run(&a, out, err),
    }
}

fn check_cmd(a: &CheckArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let Some(v) = load_vehicle(&a.file, err) else {
        return EXIT_INVALID;
    };
    let s = v.check();
    let written = emit(a.format, out, err, || check::render_text(&s), &s);
    if written.is_err() {
        return EXIT_INVALID;
    }
    0
}

fn springs_cmd(a: &SpringsArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let Some(v) = load_vehicle(&a.file, err) else {
        return EXIT_INVALID;
    };
    let opt = if a.paper {
        trike_suspension::sizing::SizingOptions::paper()
    } else {
        trike_suspension::sizing::SizingOptions::exact()
    };
    let r = match v.springs(a.band, &opt) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(
                err,
                "{}: error: {}",
                a.file.display(),
                crate::vehicle::kinematics::message(&e)
            );
            return EXIT_INVALID;
        }
    };
    let sized_all = r.problems.is_empty();
    for p in &r.problems {
        let _ = writeln!(
            err,
            "{}: error: spring `{}` not sized: {}",
            a.file.display(),
            p.spring,
            p.problem
        );
    }
    let written = emit(a.format, out, err, || crate::springs::render_text(&r), &r);
    if written.is_err() || !sized_all {
        return EXIT_INVALID;
    }
    0
}

/// Runs `trike ARGS…` in-process and returns (exit code, stdout, stderr);
/// for tests and for programs that embed the CLI.
pub fn run_args(args: &[&str]) -> (i32, String, String) {
    let mut argv = vec!["trike"];
    argv.extend_from_slice(args);
    let cli = match Cli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => return (EXIT_USAGE, String::new(), e.to_string()),
    };
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(cli, &mut out, &mut err);
    (
        code,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

/// Loads a vehicle file, reporting every problem to `err`.
/// Loads a vehicle through the library API, reporting every problem of the
/// file to `err` (located, with hints; JSON when asked for by the caller).
pub(crate) fn load_vehicle(file: &std::path::Path, err: &mut dyn Write) -> Option<crate::Vehicle> {
    match crate::Vehicle::load(file) {
        Ok(v) => Some(v),
        Err(crate::ApiError::Spec(e)) => {
            report_spec_error(&e, err);
            None
        }
        Err(e) => {
            let _ = writeln!(err, "{e}");
            None
        }
    }
}

/// Writes a report as text (rendered on demand) or JSON.
pub(crate) fn emit<T: serde::Serialize>(
    format: Format,
    out: &mut dyn Write,
    err: &mut dyn Write,
    text: impl FnOnce() -> String,
    value: &T,
) -> std::io::Result<()> {
    match format {
        Format::Text => out.write_all(text().as_bytes()),
        Format::Json => match serde_json::to_string_pretty(value) {
            Ok(j) => writeln!(out, "{j}"),
            Err(e) => writeln!(err, "error: cannot encode JSON: {e}"),
        },
    }
}

/// One problem as a miette diagnostic with a labelled excerpt.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
struct ProblemDiagnostic {
    message: String,
    help: Option<String>,
    src: NamedSource<String>,
    span: Option<SourceSpan>,
}

impl Diagnostic for ProblemDiagnostic {
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.span.map(|_| &self.src as &dyn miette::SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        self.span.map(|s| {
            Box::new(std::iter::once(LabeledSpan::new_with_span(
                Some("here".into()),
                s,
            ))) as Box<dyn Iterator<Item = LabeledSpan>>
        })
    }
}

/// Writes every problem of a [`SpecError`]: a `file:line:col: error at
/// `key`: message` line (stable, greppable) followed by an excerpt.
pub fn report_spec_error(e: &SpecError, err: &mut dyn Write) {
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor());
    let name = e.file.display().to_string();
    let n = e.problems.len();
    for p in &e.problems {
        let mut head = name.clone();
        if p.line > 0 {
            head.push_str(&format!(":{}:{}", p.line, p.col));
        }
        let at = if p.path.0.is_empty() {
            String::new()
        } else {
            format!(" at `{}`", p.path)
        };
        let _ = writeln!(err, "{head}: error{at}: {}", p.message);
        let d = ProblemDiagnostic {
            message: if p.path.0.is_empty() {
                "here".to_string()
            } else {
                p.path.to_string()
            },
            help: p.hint.clone(),
            src: NamedSource::new(name.clone(), e.source_text.as_ref().clone()),
            span: p.span.clone().map(|s| {
                SourceSpan::from(
                    s.start..s.end.max(s.start + 1).min(e.source_text.len().max(s.start)),
                )
            }),
        };
        let mut buf = String::new();
        if d.span.is_some() && handler.render_report(&mut buf, &d).is_ok() {
            let _ = writeln!(err, "{buf}");
        }
    }
    let _ = writeln!(err, "{name}: {n} problem(s); nothing was computed");
}

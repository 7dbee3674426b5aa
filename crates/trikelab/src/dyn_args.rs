//! The arguments the dynamics commands share (`trike eigen`, `trike
//! simulate`, `trike trim`): speed and frequency ranges, steering- and
//! drive-torque profiles (CSV tables read with the `csv` crate), output
//! formats, and the writing of files and errors.

use crate::cli::report_spec_error;
use crate::vehicle::ApiError;
use clap::ValueEnum;
use std::io::Write;
use std::path::{Path, PathBuf};
use trike_dynamics::sim::Profile;

/// Exit code: invalid input.
pub const EXIT_INVALID: i32 = 1;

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

/// A positive finite number.
pub fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

/// A speed in m/s, or with a unit: `30km/h` (also `30kmh`) or `8.3m/s`
/// ([`crate::units`]).
pub fn parse_speed(s: &str) -> Result<f64, String> {
    crate::units::parse_speed(s)
}

/// A positive speed in km/h (the unit of `trike trim`'s rows), written as
/// [`crate::units`] reads it (a bare number in m/s); a speed written in km/h
/// is kept exactly.
pub fn parse_positive_speed_kmh(s: &str) -> Result<f64, String> {
    let (v, unit) = crate::units::parse_speed_with_unit(s)?;
    if v <= 0.0 {
        return Err(format!("`{s}`: the speed must be positive"));
    }
    Ok(match unit {
        crate::units::SpeedUnit::KilometresPerHour => v,
        crate::units::SpeedUnit::MetresPerSecond => v * 3.6,
    })
}

/// A finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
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

/// Reads a `t_s,torque_nm` CSV table: one header line, then two finite
/// numbers per line; fields may be quoted, a UTF-8 byte-order mark and
/// CRLF line ends are accepted, `#` starts a comment line and blank lines
/// are skipped. Errors name the file and line.
pub fn read_profile_csv(path: &Path) -> Result<Profile, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    profile_from_csv(&bytes).map_err(|e| format!("{}{e}", path.display()))
}

/// [`read_profile_csv`] on the file's bytes; errors start with `:LINE: `
/// or `: ` (the file name goes before them).
fn profile_from_csv(bytes: &[u8]) -> Result<Profile, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for rec in rdr.records() {
        let rec = rec.map_err(|e| format!(": {e}"))?;
        if rec.iter().all(str::is_empty) {
            continue;
        }
        let line = rec.position().map_or(0, csv::Position::line);
        let found = rec.iter().collect::<Vec<_>>().join(",");
        let num = |c: &str| c.parse::<f64>().ok().filter(|x| x.is_finite());
        if rec.len() != 2 {
            return Err(format!(
                ":{line}: expected two columns `t_s,torque_nm`, found `{found}`"
            ));
        }
        match (num(&rec[0]), num(&rec[1])) {
            (Some(a), Some(b)) => {
                t.push(a);
                v.push(b);
            }
            _ => {
                return Err(format!(
                    ":{line}: expected two finite numbers `t_s,torque_nm`, found `{found}`"
                ));
            }
        }
    }
    let p = Profile::Table { t_s: t, value: v };
    p.validate().map_err(|e| format!(": {e}"))?;
    Ok(p)
}

/// The profiles given, CSV tables read, summed (`None` if none).
pub fn summed(args: &[ProfileArg]) -> Result<Option<Profile>, String> {
    let mut profiles = Vec::new();
    for p in args {
        match p {
            ProfileArg::Given(p) => profiles.push(p.clone()),
            ProfileArg::Csv(path) => profiles.push(read_profile_csv(path)?),
        }
    }
    Ok(crate::vehicle::dynamics::summed(profiles))
}

/// Output format of `trike eigen` and `trike trim`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EigenFormat {
    /// Summary and a table of eigenvalues.
    Text,
    /// Eigenvalues per speed: `speed_mps,re_1,im_1,re_2,im_2,…`.
    Csv,
    /// Summary and eigenvalues for programs.
    Json,
}

/// The time integrator of `trike simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorKind {
    /// Dormand–Prince 5(4) with error control (`--rtol`, `--atol`).
    Dopri5,
    /// Classical RK4 with its FSAL third-order error estimate and error
    /// control (`--rtol`, `--atol`; the route runs' integrator).
    Rk43,
    /// Classical RK4 with the fixed step `--dt`.
    Rk4,
}

/// Writes `text` to `path` (making its directory), saying `wrote PATH` on
/// `out` or why not on `err`.
pub fn write_file(path: &Path, text: &str, out: &mut dyn Write, err: &mut dyn Write) -> bool {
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

/// Reports an error of the library API as the dynamics commands always
/// have: the file's problems with their excerpts, or `FILE: error: …`.
pub fn report_api_error(e: &ApiError, err: &mut dyn Write) {
    match e {
        ApiError::Spec(e) => report_spec_error(e, err),
        ApiError::Lowering {
            file,
            what,
            message,
        } => {
            let _ = writeln!(
                err,
                "{}: error: cannot build the {what}: {message}",
                file.display()
            );
        }
        ApiError::Move { file, message } | ApiError::Analysis { file, message } => {
            let _ = writeln!(err, "{}: error: {message}", file.display());
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn table(text: &[u8]) -> (Vec<f64>, Vec<f64>) {
        match profile_from_csv(text).unwrap() {
            Profile::Table { t_s, value } => (t_s, value),
            p => panic!("{p:?}"),
        }
    }

    #[test]
    fn a_plain_table_reads() {
        assert_eq!(
            table(b"t_s,torque_nm\n0,0\n1,0.5\n2,0\n"),
            (vec![0.0, 1.0, 2.0], vec![0.0, 0.5, 0.0])
        );
    }

    #[test]
    fn quoted_fields_read() {
        assert_eq!(
            table(b"\"t_s\",\"torque_nm\"\n\"0\",\"1.5\"\n\" 1 \",2\n"),
            (vec![0.0, 1.0], vec![1.5, 2.0])
        );
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        assert_eq!(
            table(b"\xEF\xBB\xBFt_s,torque_nm\n0,1\n1,2\n"),
            (vec![0.0, 1.0], vec![1.0, 2.0])
        );
    }

    #[test]
    fn crlf_line_ends_read() {
        assert_eq!(
            table(b"t_s,torque_nm\r\n0,1\r\n1,2\r\n"),
            (vec![0.0, 1.0], vec![1.0, 2.0])
        );
    }

    #[test]
    fn comments_and_blank_lines_are_skipped() {
        assert_eq!(
            table(b"# a step\nt_s,torque_nm\n# rise\n0,1\n\n   \n1,2\n"),
            (vec![0.0, 1.0], vec![1.0, 2.0])
        );
    }

    #[test]
    fn bad_rows_name_their_line() {
        let e = profile_from_csv(b"t_s,torque_nm\n0,1\n1,x\n").unwrap_err();
        assert_eq!(
            e,
            ":3: expected two finite numbers `t_s,torque_nm`, found `1,x`"
        );
        let e = profile_from_csv(b"t_s,torque_nm\n0,1,2\n").unwrap_err();
        assert_eq!(e, ":2: expected two columns `t_s,torque_nm`, found `0,1,2`");
        // Times must increase (the profile's own check).
        assert!(profile_from_csv(b"t_s,torque_nm\n1,0\n0,1\n").is_err());
    }
}

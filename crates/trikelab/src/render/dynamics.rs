//! Text, JSON, CSV and SVG of the dynamics reports
//! ([`StabilityReport`], [`TrimReport`], [`SimulateReport`]); every CSV
//! through the `csv` crate ([`super::csv::document`]).

use crate::plot::{Series, line_plot};
use crate::vehicle::dynamics::{
    ModeRow, SimulateReport, StabilityReport, TrimReport, TrimRowReport,
};
use nalgebra::Complex;
use std::fmt::Write as _;

/// Up to `n` indices spread evenly over `0..len` (first and last kept).
fn spread(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..n).map(|k| k * (len - 1) / (n - 1).max(1)).collect();
    v.dedup();
    v
}

/// A report as pretty JSON with a `files` list (the files written).
fn json_with_files<T: serde::Serialize>(
    r: &T,
    files: Option<&[String]>,
) -> Result<String, serde_json::Error> {
    let mut j = serde_json::to_value(r)?;
    if let Some(files) = files {
        j["files"] = serde_json::json!(files);
    }
    Ok(serde_json::to_string_pretty(&j)? + "\n")
}

/// `trike eigen --format json`: the report and the files written.
pub fn eigen_json(r: &StabilityReport, files: &[String]) -> Result<String, serde_json::Error> {
    json_with_files(r, Some(files))
}

/// A CSV document from a header and formatted rows ([`super::csv`]).
fn document(header: &[String], rows: Vec<Vec<String>>) -> String {
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    super::csv::document(&header, rows)
}

/// Eigenvalues per speed: `speed_mps,re_1,im_1,…`.
pub fn eigen_csv(r: &StabilityReport) -> String {
    let n = r.speeds.first().map_or(0, |s| s.eigenvalues.len());
    let mut header = vec!["speed_mps".to_string()];
    for k in 1..=n {
        header.extend([format!("re_{k}"), format!("im_{k}")]);
    }
    let rows = r
        .speeds
        .iter()
        .map(|row| {
            let mut cells = vec![row.speed_mps.to_string()];
            for [re, im] in &row.eigenvalues {
                cells.extend([format!("{re:e}"), format!("{im:e}")]);
            }
            cells
        })
        .collect();
    document(&header, rows)
}

/// Named modes per speed.
pub fn modes_csv(r: &StabilityReport) -> String {
    let header = [
        "speed_mps",
        "mode",
        "re",
        "im",
        "frequency_hz",
        "damping_ratio",
    ];
    let rows: Vec<Vec<String>> = r
        .speeds
        .iter()
        .flat_map(|row| {
            row.modes.iter().map(move |m| {
                vec![
                    row.speed_mps.to_string(),
                    m.name.clone(),
                    format!("{:e}", m.eigenvalue[0]),
                    format!("{:e}", m.eigenvalue[1]),
                    format!("{:e}", m.frequency_hz),
                    format!("{:e}", m.damping_ratio),
                ]
            })
        })
        .collect();
    super::csv::document(&header, rows)
}

/// The roll-per-steering-torque response, if computed.
pub fn frf_csv(r: &StabilityReport) -> Option<String> {
    let frf = r.frequency_response.as_ref()?;
    let header = [
        "speed_mps",
        "frequency_hz",
        "re_rad_per_nm",
        "im_rad_per_nm",
        "magnitude_rad_per_nm",
        "phase_deg",
        "lag_s",
    ];
    let rows: Vec<Vec<String>> = frf
        .iter()
        .flat_map(|row| {
            row.points.iter().map(move |p| {
                vec![
                    row.speed_mps.to_string(),
                    p.frequency_hz.to_string(),
                    format!("{:e}", p.re),
                    format!("{:e}", p.im),
                    format!("{:e}", p.magnitude_rad_per_nm),
                    format!("{:.6}", p.phase_deg),
                    format!("{:.6}", p.lag_s),
                ]
            })
        })
        .collect();
    Some(super::csv::document(&header, rows))
}

/// |φ/τ| against frequency at up to six speeds.
pub fn frf_plot(r: &StabilityReport) -> Option<String> {
    let rows = r.frequency_response.as_ref()?;
    let series: Vec<Series> = spread(r.speeds.len(), 6)
        .into_iter()
        .map(|i| Series {
            name: format!("{} m/s", r.speeds[i].speed_mps),
            points: rows[i]
                .points
                .iter()
                .map(|p| (p.frequency_hz, p.magnitude_rad_per_nm.to_degrees()))
                .collect(),
            dashed: false,
        })
        .collect();
    Some(line_plot(
        &format!("{}: roll per steering torque (Eq. 8)", r.vehicle),
        "frequency, Hz",
        "|φ/τ|, deg/(N·m)",
        &series,
    ))
}

/// Root-locus plots: real parts and imaginary parts against speed, as
/// `("real", svg)` and `("imag", svg)`.
pub fn eigen_plots(r: &StabilityReport) -> [(String, String); 2] {
    let n = r.speeds.first().map_or(0, |s| s.eigenvalues.len());
    // Each series (eigenvalue k in real-part order) is named by the mode it
    // is at the top speed; the conjugate of a pair carries the same name.
    let top = r.speeds.last();
    let label = |k: usize| -> String {
        let Some(top) = top else {
            return format!("λ{}", k + 1);
        };
        let z = Complex::new(top.eigenvalues[k][0], top.eigenvalues[k][1]);
        let tol = 1e-9 * (1.0 + z.norm());
        top.modes
            .iter()
            .find(|m| {
                let e = Complex::new(m.eigenvalue[0], m.eigenvalue[1]);
                (e - z).norm() < tol || (e.conj() - z).norm() < tol
            })
            .map_or_else(
                || format!("λ{}", k + 1),
                |m| format!("λ{} {}", k + 1, m.name),
            )
    };
    let series = |part: usize| -> Vec<Series> {
        (0..n)
            .map(|k| Series {
                name: label(k),
                points: r
                    .speeds
                    .iter()
                    .map(|s| (s.speed_mps, s.eigenvalues[k][part]))
                    .collect(),
                dashed: k % 2 == 1,
            })
            .collect()
    };
    let plot = |what: &str, y: &str, part: usize| {
        line_plot(
            &format!("{}: eigenvalues, {what}", r.vehicle),
            "speed, m/s",
            y,
            &series(part),
        )
    };
    [
        ("real".to_string(), plot("real parts", "Re λ, 1/s", 0)),
        (
            "imag".to_string(),
            plot("imaginary parts", "Im λ, rad/s", 1),
        ),
    ]
}

/// The wobble's frequency and damping against speed (CSV) and its
/// damping plot, if a wobble is named.
pub fn wobble_files(r: &StabilityReport) -> Option<(String, String)> {
    if r.wobble.is_empty() {
        return None;
    }
    let rows: Vec<Vec<String>> = r
        .wobble
        .iter()
        .map(|w| {
            vec![
                w.speed_mps.to_string(),
                format!("{:e}", w.frequency_hz),
                format!("{:e}", w.damping_ratio),
            ]
        })
        .collect();
    let c = super::csv::document(&["speed_mps", "frequency_hz", "damping_ratio"], rows);
    let svg = line_plot(
        &format!("{}: wobble damping", r.vehicle),
        "speed, m/s",
        "damping ratio",
        &[Series {
            name: "wobble ζ".into(),
            points: r
                .wobble
                .iter()
                .map(|w| (w.speed_mps, w.damping_ratio))
                .collect(),
            dashed: false,
        }],
    );
    Some((c, svg))
}

/// Every file of `trike eigen --out`, as (file-name suffix after
/// `<vehicle>_`, contents), in the order they are written.
pub fn eigen_files(r: &StabilityReport) -> Vec<(String, String)> {
    let mut docs = vec![
        ("eigen.csv".to_string(), eigen_csv(r)),
        ("modes.csv".to_string(), modes_csv(r)),
    ];
    if let Some((c, svg)) = wobble_files(r) {
        docs.push(("wobble.csv".into(), c));
        docs.push(("wobble.svg".into(), svg));
    }
    for (suffix, svg) in eigen_plots(r) {
        docs.push((format!("eigen_{suffix}.svg"), svg));
    }
    if let (Some(c), Some(p)) = (frf_csv(r), frf_plot(r)) {
        docs.push(("frf.csv".into(), c));
        docs.push(("frf.svg".into(), p));
    }
    docs
}

/// The heading of the eigen text: what was linearised, the weave and
/// capsize speeds, the range notes, the wobble and the crossings.
fn eigen_heading(s: &mut String, r: &StabilityReport) {
    let name = &r.vehicle;
    match (&r.state_space, r.coupling, r.reference_residual) {
        (Some(about), _, _) => {
            let _ = writeln!(s, "{name}: {about}");
        }
        (None, coupling, residual) => {
            let _ = writeln!(
                s,
                "{name}: linear equations about upright straight running, q = [{}]",
                r.coordinates.join(", ")
            );
            let _ = writeln!(
                s,
                "  forward-speed coupling {:.1e} (relative), residual at the reference {:.1e}",
                coupling.unwrap_or(0.0),
                residual.unwrap_or(0.0)
            );
        }
    }
    let speed = |s: &mut String, what: &str, v: Option<f64>| match v {
        Some(v) => {
            let _ = writeln!(s, "  {what} {v:.4} m/s  ({v:.12})");
        }
        None => {
            let _ = writeln!(s, "  {what} none in the range");
        }
    };
    speed(s, "weave speed  ", r.weave_speed_mps);
    speed(s, "capsize speed", r.capsize_speed_mps);
    if let (Some(w), Some(c)) = (r.weave_speed_mps, r.capsize_speed_mps)
        && w < c
    {
        let _ = writeln!(s, "  self-stable for {w:.4} < v < {c:.4} m/s");
    }
    for n in &r.range_notes {
        let _ = writeln!(s, "  note: {n}");
    }
    if !r.wobble.is_empty() {
        let _ = writeln!(
            s,
            "  wobble (the lowest steer-led oscillation at 4 Hz or more) against speed:"
        );
        let step = r.wobble.len().div_ceil(12);
        for (k, w) in r.wobble.iter().enumerate() {
            if k % step == 0 || k + 1 == r.wobble.len() {
                let (v, f, z) = (w.speed_mps, w.frequency_hz, w.damping_ratio);
                let _ = writeln!(s, "    {v:8.3} m/s  {f:7.3} Hz  ζ {z:7.4}");
            }
        }
    }
    if !r.crossings.is_empty() {
        let _ = writeln!(s, "  crossings of the imaginary axis:");
        for c in &r.crossings {
            let _ = writeln!(s, "    {:.6} m/s  {}", c.speed_mps, c.label);
        }
    }
}

/// The force elements of the eigen text.
fn eigen_elements(s: &mut String, r: &StabilityReport) {
    if r.force_elements.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "  force elements (largest generalised force left at the design position {:.1e}):",
        r.equilibrium_residual
    );
    for x in &r.force_elements {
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

fn mode_line(s: &mut String, indent: &str, m: &ModeRow) {
    let _ = writeln!(
        s,
        "{indent}{:<22} {:>10.4} {:+10.4}i  {:>7.3} Hz  ζ {:>7.3}",
        m.name, m.eigenvalue[0], m.eigenvalue[1], m.frequency_hz, m.damping_ratio
    );
}

/// The modes, the response and the eigenvalue table of the eigen text.
fn eigen_tables(s: &mut String, r: &StabilityReport) {
    let _ = writeln!(
        s,
        "modes (name, eigenvalue 1/s, frequency Hz, damping ratio):"
    );
    for i in spread(r.speeds.len(), 5) {
        let _ = writeln!(s, "  at {} m/s:", r.speeds[i].speed_mps);
        for m in &r.speeds[i].modes {
            mode_line(s, "    ", m);
        }
    }
    if let Some(rows) = &r.frequency_response {
        let _ = writeln!(
            s,
            "roll per steering torque at `{}` (Eq. 8): |φ/τ| deg/(N·m), phase deg, lag s",
            r.steer_joint
        );
        for i in spread(r.speeds.len(), 4) {
            let _ = writeln!(s, "  at {} m/s:", r.speeds[i].speed_mps);
            let pts = &rows[i].points;
            for k in spread(pts.len(), 8) {
                let p = &pts[k];
                let _ = writeln!(
                    s,
                    "    {:>7.3} Hz  {:>10.4}  {:>8.2}  {:>7.4}",
                    p.frequency_hz,
                    p.magnitude_rad_per_nm.to_degrees(),
                    p.phase_deg,
                    p.lag_s
                );
            }
        }
    }
    let _ = writeln!(s, "eigenvalues, 1/s (sorted by real part, then imaginary):");
    for row in &r.speeds {
        let cells: Vec<String> = row
            .eigenvalues
            .iter()
            .map(|[re, im]| format!("{re:>9.4} {im:+9.4}i"))
            .collect();
        let _ = writeln!(s, "  {:>7.3}  {}", row.speed_mps, cells.join("   "));
    }
}

/// `trike eigen` as text.
pub fn eigen_text(r: &StabilityReport) -> String {
    let mut s = String::new();
    eigen_heading(&mut s, r);
    eigen_elements(&mut s, r);
    eigen_tables(&mut s, r);
    s
}

/// `trike trim --format json`.
pub fn trim_json(r: &TrimReport) -> Result<String, serde_json::Error> {
    json_with_files(r, None)
}

/// An optional number as a CSV cell (`{:e}`, empty when absent).
fn cell(x: Option<f64>) -> String {
    x.map_or_else(String::new, |x| format!("{x:e}"))
}

/// Columns per wheel of the trim CSV (`<wheel>_…`).
const TRIM_WHEEL_COLUMNS: [&str; 9] = [
    "steer_deg",
    "camber_deg",
    "inclination_deg",
    "slip_deg",
    "fz_n",
    "fy_n",
    "fx_n",
    "mz_nm",
    "steering_ratio",
];

/// One row of the trim CSV.
fn trim_csv_row(r: &TrimReport, t: &TrimRowReport) -> Vec<String> {
    let e = |x: f64| format!("{x:e}");
    let mut cells = vec![
        t.speed_kmh.to_string(),
        r.radius_m.to_string(),
        e(t.lateral_accel_mps2),
        e(t.roll_deg),
        e(t.steer_torque_nm),
        e(t.drive_torque_nm),
        e(t.roll_index),
        e(t.acceleration_index),
    ];
    for w in &t.wheels {
        // Eq. 7 is defined for steered wheels only, camber for wheels off
        // the centreline (empty cells).
        cells.extend([
            e(w.steer_deg),
            cell(w.camber_deg),
            e(w.inclination_deg),
            e(w.slip_deg),
            e(w.fz_n),
            e(w.fy_n),
            e(w.fx_n),
            e(w.mz_nm),
            cell(w.steering_ratio),
        ]);
    }
    cells
}

/// The steady-circle curve as CSV, one row per trim.
pub fn trim_csv(r: &TrimReport) -> String {
    let mut header: Vec<String> = [
        "speed_kmh",
        "radius_m",
        "lateral_accel_mps2",
        "roll_deg",
        "steer_torque_nm",
        "drive_torque_nm",
        "roll_index_nm_per_rad",
        "acceleration_index_nm_s2_per_m",
    ]
    .map(String::from)
    .to_vec();
    if let Some(t) = r.trims.first() {
        for w in &t.wheels {
            header.extend(TRIM_WHEEL_COLUMNS.map(|c| format!("{}_{c}", w.wheel)));
        }
    }
    let rows = r.trims.iter().map(|t| trim_csv_row(r, t)).collect();
    document(&header, rows)
}

/// Steering torque and roll against speed.
pub fn trim_plot(r: &TrimReport) -> String {
    let series = |f: &dyn Fn(&TrimRowReport) -> f64, name: &str, dashed: bool| Series {
        name: name.into(),
        points: r.trims.iter().map(|t| (t.speed_kmh, f(t))).collect(),
        dashed,
    };
    line_plot(
        &format!("{}: steady circle, R = {} m", r.vehicle, r.radius_m),
        "speed, km/h",
        "steering torque N·m; roll deg/10",
        &[
            series(&|t| t.steer_torque_nm, "steering torque", false),
            series(&|t| t.roll_deg / 10.0, "roll / 10", true),
        ],
    )
}

fn trim_row_text(s: &mut String, r: &TrimReport, t: &TrimRowReport) {
    let _ = writeln!(
        s,
        "  {} km/h: lateral acceleration {:.3} m/s², roll {:.3}° (kinematic atan(v²/gR) {:.3}°), steering torque {:.4} N·m, drive torque {:.3} N·m ({} iterations, residual {:.1e})",
        t.speed_kmh,
        t.lateral_accel_mps2,
        t.roll_deg,
        -(t.lateral_accel_mps2 / r.gravity_mps2).atan().to_degrees(),
        t.steer_torque_nm,
        t.drive_torque_nm,
        t.iterations,
        t.residual
    );
    let _ = writeln!(
        s,
        "    roll index τ/φ {:.4} N·m/rad (Eq. 5), acceleration index τ/(V²/R) {:.4} N·m·s²/m (Eq. 6)",
        t.roll_index, t.acceleration_index
    );
    for w in &t.wheels {
        let xi = w
            .steering_ratio
            .map_or_else(String::new, |x| format!("  steering ratio (Eq. 7) {x:.4}"));
        let camber = w
            .camber_deg
            .map_or_else(|| "       —".to_string(), |c| format!("{c:>8.3}°"));
        let _ = writeln!(
            s,
            "    {:<9} steer {:>8.4}°  camber {camber}  (inclination {:>8.3}°)  slip {:>8.4}°  Fz {:>8.1} N  Fy {:>8.1} N  Fx {:>7.1} N  Mz {:>7.3} N·m{xi}",
            w.wheel, w.steer_deg, w.inclination_deg, w.slip_deg, w.fz_n, w.fy_n, w.fx_n, w.mz_nm,
        );
    }
    if !t.modes.is_empty() {
        let _ = writeln!(
            s,
            "    modes in the turn (eigenvalue 1/s, Hz, damping ratio):"
        );
        for m in &t.modes {
            let _ = writeln!(
                s,
                "      {:<22} {:>10.4} {:+10.4}i  {:7.3} Hz  ζ {:7.3}",
                m.name, m.eigenvalue[0], m.eigenvalue[1], m.frequency_hz, m.damping_ratio
            );
        }
    }
}

/// `trike trim` as text.
pub fn trim_text(r: &TrimReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: steady turn on a {} m circle (positive: left); camber positive with the top away from the centreline, inclination positive with the top leaning left (docs/conventions.md)",
        r.vehicle, r.radius_m
    );
    let _ = writeln!(
        s,
        "  (the roll exceeds the point-contact atan(v²/gR): toroidal tires' contacts move inward as the wheels lean, the spinning wheels' gyroscopic moment in the turn asks for more lean, and the tire forces add their own moments — docs/tires.md)"
    );
    for t in &r.trims {
        trim_row_text(&mut s, r, t);
    }
    s
}

/// The channels of a run as CSV (time rounded to 1e-12 s, `{:e}` else).
pub fn simulate_csv(r: &SimulateReport) -> String {
    let ch = &r.channels;
    let n = ch.columns.first().map_or(0, Vec::len);
    let rows = (0..n)
        .map(|i| {
            ch.columns
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    if k == 0 {
                        ((c[i] * 1e12).round() / 1e12).to_string()
                    } else {
                        format!("{:e}", c[i])
                    }
                })
                .collect()
        })
        .collect();
    document(&ch.names, rows)
}

/// Roll and steer against time.
pub fn simulate_plot(r: &SimulateReport) -> String {
    let t = r.column("t_s");
    let pts = |name: &str| -> Vec<(f64, f64)> {
        t.iter()
            .zip(r.column(name))
            .map(|(t, x)| (*t, x.to_degrees()))
            .collect()
    };
    line_plot(
        &format!("{}: roll and steer", r.vehicle),
        "time, s",
        "angle, deg",
        &[
            Series {
                name: "roll".into(),
                points: pts("roll_rad"),
                dashed: false,
            },
            Series {
                name: format!("steer ({})", r.steer_joint),
                points: pts("steer_rad"),
                dashed: true,
            },
        ],
    )
}

/// What a run started from, as the user gave it (for the summary).
#[derive(Debug, Clone, PartialEq)]
pub struct RunHeading {
    /// Start speed, m/s.
    pub speed_mps: f64,
    /// Roll kick, deg; roll rate, rad/s.
    pub roll_deg: f64,
    /// Roll rate, rad/s.
    pub roll_rate_radps: f64,
    /// Steer kick, deg.
    pub steer_deg: f64,
    /// Steer rate, rad/s.
    pub steer_rate_radps: f64,
    /// Steering-torque profiles given.
    pub torques: usize,
    /// Drive-torque profiles given.
    pub drives: usize,
    /// Time constant of the speed hold, s.
    pub hold_time_constant_s: Option<f64>,
    /// The integrator, in words.
    pub integrator: String,
    /// Output step, s.
    pub output_step_s: f64,
}

/// The summary of a run: start, work done, how it ended, peaks, drift.
pub fn simulate_summary(r: &SimulateReport, h: &RunHeading) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: from {} m/s, roll {}° + {} rad/s, steer {}° + {} rad/s about the static equilibrium, {} steering-torque profile(s){}{}; {}; output every {} s",
        r.vehicle,
        h.speed_mps,
        h.roll_deg,
        h.roll_rate_radps,
        h.steer_deg,
        h.steer_rate_radps,
        h.torques,
        if h.drives == 0 {
            String::new()
        } else {
            format!(", {} drive-torque profile(s)", h.drives)
        },
        h.hold_time_constant_s
            .map_or_else(String::new, |tau| format!(", speed held (τ {tau} s)")),
        h.integrator,
        h.output_step_s
    );
    let _ = writeln!(
        s,
        "  {} steps accepted, {} rejected, {} evaluations",
        r.stats.accepted_steps, r.stats.rejected_steps, r.stats.evaluations
    );
    simulate_end(&mut s, r);
    s
}

fn simulate_end(s: &mut String, r: &SimulateReport) {
    use crate::vehicle::dynamics::RunEnd;
    let (t, roll, steer) = (r.column("t_s"), r.column("roll_rad"), r.column("steer_rad"));
    let (speed, energy) = (r.column("forward_speed_mps"), r.column("energy_j"));
    match &r.end {
        RunEnd::Completed => {
            let _ = writeln!(s, "  completed {} s", t.last().copied().unwrap_or(0.0));
        }
        RunEnd::Capsized { t_s, roll_rad } => {
            let _ = writeln!(
                s,
                "  capsized at t = {t_s:.3} s (roll {:.1}°)",
                roll_rad.to_degrees()
            );
        }
        RunEnd::Failed { t_s, error } => {
            let _ = writeln!(s, "  stopped at t = {t_s:.3} s: {error}");
        }
    }
    let peak = roll.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let _ = writeln!(s, "  largest |roll| {:.4}°", peak.to_degrees());
    if let (Some(e0), Some(last)) = (energy.first(), roll.len().checked_sub(1)) {
        let drift = energy.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max)
            / e0.abs().max(f64::MIN_POSITIVE);
        let _ = writeln!(
            s,
            "  final roll {:.6}°, steer {:.6}°, forward speed {:.6} m/s",
            roll[last].to_degrees(),
            steer[last].to_degrees(),
            speed[last]
        );
        let _ = writeln!(s, "  energy drift {drift:.2e} (relative, largest)");
    }
}

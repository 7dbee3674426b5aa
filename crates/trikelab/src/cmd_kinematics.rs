//! `trike kinematics` (design report, `--sweep`, `--clearance`) and `trike
//! sensitivity`: argument checks → one call of the library API
//! ([`Vehicle::kinematics`], [`Vehicle::sweep`], [`Vehicle::clearances`],
//! [`Vehicle::sensitivity`]) → rendering ([`crate::render::kinematics`]).

use crate::cli::{EXIT_INVALID, EXIT_USAGE, KinematicsArgs, emit};
use crate::render::kinematics as render;
use crate::spec::{Section, SectionId};
use crate::vehicle::kinematics::{SweepKind, SweepRanges, SweepRow, message};
use crate::{ApiError, Vehicle};
use std::io::Write;

/// `--travel`, `--steer` and `--roll` set the ranges of a sweep: given
/// without `--sweep` (or to `trike sensitivity`) they would be ignored.
fn ranges_without_sweep(a: &KinematicsArgs, cmd: &str, err: &mut dyn Write) -> bool {
    let given = a.travel.is_some() || a.steer.is_some() || a.roll.is_some();
    if given && (a.sweep.is_none() || cmd == "sensitivity") {
        let _ = writeln!(
            err,
            "error: --travel, --steer and --roll set the ranges of `trike kinematics --sweep KIND`; {cmd} without a sweep does not use them"
        );
        return true;
    }
    false
}

use crate::cli::load_vehicle as load;

fn failed(a: &KinematicsArgs, e: &ApiError, err: &mut dyn Write) -> i32 {
    let _ = writeln!(err, "{}: error: {}", a.file.display(), message(e));
    EXIT_INVALID
}

/// `trike kinematics FILE [--sweep KIND | --clearance]`.
pub fn kinematics(a: &KinematicsArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    if ranges_without_sweep(a, "kinematics", err) {
        return EXIT_USAGE;
    }
    let Some(v) = load(&a.file, err) else {
        return EXIT_INVALID;
    };
    if let Some(kind) = a.sweep {
        return sweep(&v, kind, a, out, err);
    }
    if a.clearance {
        let rows = v.clearances();
        if emit(
            a.format,
            out,
            err,
            || render::render_clearances(&rows),
            &rows,
        )
        .is_err()
        {
            return EXIT_INVALID;
        }
        let bad = rows.iter().any(|r| r.verdict != "ok");
        return if bad { EXIT_INVALID } else { 0 };
    }
    let r = match v.kinematics() {
        Ok(r) => r,
        Err(e) => return failed(a, &e, err),
    };
    if emit(a.format, out, err, || render::render_text(&r), &r).is_err() {
        return EXIT_INVALID;
    }
    0
}

/// `trike sensitivity FILE`.
pub fn sensitivity(a: &KinematicsArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    if ranges_without_sweep(a, "sensitivity", err) {
        return EXIT_USAGE;
    }
    let Some(v) = load(&a.file, err) else {
        return EXIT_INVALID;
    };
    let reports = match v.sensitivity() {
        Ok(r) => r,
        Err(e) => return failed(a, &e, err),
    };
    let text = || reports.iter().map(render::render_sensitivity).collect();
    if emit(a.format, out, err, text, &reports).is_err() {
        return EXIT_INVALID;
    }
    0
}

fn section(v: &Vehicle, id: SectionId) -> &Section {
    match id {
        SectionId::Front => &v.spec().front,
        SectionId::Rear => &v.spec().rear,
    }
}

/// `trike kinematics FILE --sweep KIND`: one CSV (and plots) per section
/// into `--out`, or the CSV to standard output. Sections a sweep does not
/// apply to are skipped (reported when none ran).
fn sweep(
    v: &Vehicle,
    kind: SweepKind,
    a: &KinematicsArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    let ranges = SweepRanges {
        travel_m: a.travel,
        steer: a.steer.clone(),
        roll_deg: a.roll,
        rear_contact_m: v.spec().rear.wheels.first().map(|w| {
            let c = w.design_contact_m();
            [c.x, c.y]
        }),
    };
    let (mut code, mut ran, mut skipped) = (0, 0, Vec::new());
    for sw in v.sweep(kind, &ranges) {
        let rows = match sw.rows {
            Ok(r) => r,
            Err(e) => {
                skipped.push(message(&e));
                continue;
            }
        };
        ran += 1;
        let s = section(v, sw.section);
        if warn(a, s, &rows, err) {
            code = EXIT_INVALID;
        }
        if let Err(c) = write_sweep(v, s, kind, &rows, a, out, err) {
            return c;
        }
    }
    if ran == 0 {
        for e in skipped {
            let _ = writeln!(err, "{}: {e}", a.file.display());
        }
        return EXIT_INVALID;
    }
    code
}

/// Warnings of a sweep: poses past a joint limit or beyond the stroke;
/// true when a pose within the stroke failed (an error).
fn warn(a: &KinematicsArgs, s: &Section, rows: &[SweepRow], err: &mut dyn Write) -> bool {
    let (file, key, n) = (a.file.display(), s.id.key(), rows.len());
    let limited = rows
        .iter()
        .filter(|r| !r.limit_violations.is_empty())
        .count();
    if limited > 0 {
        let _ = writeln!(
            err,
            "{file}: [{key}] {limited} of {n} poses exceed a joint motion limit (see the `limits` column)"
        );
    }
    let beyond = rows.iter().filter(|r| !r.beyond_stroke.is_empty()).count();
    if beyond > 0 {
        let _ = writeln!(
            err,
            "{file}: [{key}] warning: {beyond} of {n} poses lie beyond the stroke (see the `beyond_stroke` column)"
        );
    }
    // A pose beyond the stroke that does not assemble is a warning; a
    // pose within it that fails (after the step was subdivided) is an error.
    let failed = rows
        .iter()
        .filter(|r| r.error.is_some() && r.beyond_stroke.is_empty())
        .count();
    if failed > 0 {
        let _ = writeln!(
            err,
            "{file}: [{key}] {failed} of {n} poses failed (recorded in the CSV)"
        );
    }
    failed > 0
}

/// Writes a section's sweep: CSV and plots into `--out`, or the CSV to
/// standard output.
fn write_sweep(
    v: &Vehicle,
    s: &Section,
    kind: SweepKind,
    rows: &[SweepRow],
    a: &KinematicsArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), i32> {
    let csv = render::sweep_csv(s, rows);
    let Some(dir) = &a.out else {
        let _ = writeln!(out, "# section {}", s.id.key());
        let _ = out.write_all(csv.as_bytes());
        return Ok(());
    };
    let kind_name = format!("{kind:?}").to_lowercase();
    let stem = format!("{}_{}_{kind_name}", v.name(), s.id.key());
    let path = dir.join(format!("{stem}.csv"));
    if let Err(e) = std::fs::create_dir_all(dir).and_then(|_| std::fs::write(&path, csv)) {
        let _ = writeln!(err, "{}: cannot write: {e}", path.display());
        return Err(EXIT_INVALID);
    }
    let _ = writeln!(out, "wrote {} ({} poses)", path.display(), rows.len());
    let rear_x = v
        .spec()
        .rear
        .wheels
        .first()
        .map_or(0.0, |w| w.design_contact_m().x);
    for (suffix, svg) in render::sweep_plots(s, kind, rows, rear_x) {
        let p = dir.join(format!("{stem}_{suffix}.svg"));
        if let Err(e) = std::fs::write(&p, svg) {
            let _ = writeln!(err, "{}: cannot write: {e}", p.display());
            return Err(EXIT_INVALID);
        }
        let _ = writeln!(out, "wrote {}", p.display());
    }
    Ok(())
}

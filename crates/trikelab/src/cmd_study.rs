//! `trike study`: the design loop on one machine (`trike study FILE`), or
//! planned, sharded and merged (`trike study plan FILE --out DIR`,
//! `trike study run DIR --shard i/n`, `trike study merge DIR`).

use crate::study::{Plan, Study, analyse, confirm, plan, read_journals, render_text, run_shard};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `trike study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// `FILE` (run the whole study), or `plan FILE`, `run DIR`, `merge DIR`.
    #[arg(required = true, num_args = 1..=2)]
    pub target: Vec<String>,
    /// Output directory (default: `study_<name>` beside the current
    /// directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue a study from its journals (finished trials are kept, never
    /// rerun). Without it, a directory that already holds trials of this
    /// study is refused.
    #[arg(long)]
    pub resume: bool,
    /// Shard `i/n` of a planned study (default from
    /// `SLURM_ARRAY_TASK_ID`/`SLURM_ARRAY_TASK_COUNT`, else 0/1).
    #[arg(long)]
    pub shard: Option<String>,
    /// Threads (default: `TRIKE_THREADS` or the machine's parallelism).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Skip the confirmation trial.
    #[arg(long)]
    pub no_confirm: bool,
}

fn pending_trials(study: &Study, dir: &Path, shard: usize, shards: usize) -> usize {
    let done = read_journals(dir).unwrap_or_default();
    (0..study.runs())
        .filter(|k| k % shards == shard && !done.contains_key(&(k + 1)))
        .count()
}

/// Parses `i/n`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard `{s}`: expected i/n, e.g. 0/4"))?;
    let (i, n) = (
        a.trim()
            .parse::<usize>()
            .map_err(|_| format!("--shard `{s}`: `{a}` is not a shard index"))?,
        b.trim()
            .parse::<usize>()
            .map_err(|_| format!("--shard `{s}`: `{b}` is not a shard count"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("--shard `{s}`: need 0 ≤ i < n"));
    }
    Ok((i, n))
}

fn shard_from_env() -> Result<(usize, usize), String> {
    match (
        std::env::var("SLURM_ARRAY_TASK_ID"),
        std::env::var("SLURM_ARRAY_TASK_COUNT"),
    ) {
        (Ok(i), Ok(n)) => parse_shard(&format!("{i}/{n}")),
        _ => Ok((0, 1)),
    }
}

fn load_plan(dir: &Path) -> Result<(Plan, Study), String> {
    let p = dir.join("plan.json");
    let text = std::fs::read_to_string(&p).map_err(|e| {
        format!(
            "{}: cannot read: {e} (run `trike study plan FILE --out DIR` first)",
            p.display()
        )
    })?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
    let study = Study::load(&plan.study)?;
    if study.hash != plan.hash {
        return Err(format!(
            "{}: the study, vehicle or route files changed since the plan (hash {} against {})",
            p.display(),
            study.hash,
            plan.hash
        ));
    }
    Ok((plan, study))
}

/// Runs the command; exit 0 on a completed analysis, 1 on failure, 2 on
/// bad arguments.
pub fn run(a: &StudyArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let threads = a.threads.unwrap_or_else(crate::routes::threads).max(1);
    let r = match (a.target[0].as_str(), a.target.get(1)) {
        ("plan", Some(file)) => plan_cmd(a, Path::new(file), out),
        ("run", Some(dir)) => shard_cmd(a, Path::new(dir), threads, out, err),
        ("merge", Some(dir)) => load_plan(Path::new(dir))
            .map_err(invalid)
            .map(|(_, study)| finish(&study, Path::new(dir), a, out, err)),
        (file, None) => whole_cmd(a, Path::new(file), threads, out, err),
        (m, Some(_)) => Err((
            crate::cli::EXIT_USAGE,
            format!("error: `trike study {m} …`: expected FILE, plan FILE, run DIR or merge DIR"),
        )),
    };
    match r {
        Ok(code) => code,
        Err((code, e)) => {
            let _ = writeln!(err, "{e}");
            code
        }
    }
}

/// An error of a subcommand: exit code and message.
type Failure = (i32, String);

fn invalid(e: String) -> Failure {
    (crate::cli::EXIT_INVALID, e)
}

/// `trike study plan FILE --out DIR`.
fn plan_cmd(a: &StudyArgs, file: &Path, out: &mut dyn Write) -> Result<i32, Failure> {
    let study = Study::load(file).map_err(invalid)?;
    let Some(dir) = &a.out else {
        return Err((
            crate::cli::EXIT_USAGE,
            "error: `trike study plan FILE` needs --out DIR".into(),
        ));
    };
    let p = plan(&study, dir).map_err(invalid)?;
    let _ = writeln!(
        out,
        "planned {} trials of {} in {} (hash {})",
        p.trials.len(),
        study.spec.name,
        dir.display(),
        p.hash
    );
    Ok(0)
}

/// `trike study run DIR [--shard i/n]`.
fn shard_cmd(
    a: &StudyArgs,
    dir: &Path,
    threads: usize,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<i32, Failure> {
    let (_, study) = load_plan(dir).map_err(invalid)?;
    let (i, n) = a
        .shard
        .as_deref()
        .map(parse_shard)
        .unwrap_or_else(shard_from_env)
        .map_err(|e| (crate::cli::EXIT_USAGE, format!("error: {e}")))?;
    let k = {
        let mut p = crate::progress::LineProgress::new(pending_trials(&study, dir, i, n), err);
        run_shard(&study, dir, i, n, threads, &mut p)
    }
    .map_err(invalid)?;
    let _ = writeln!(out, "shard {i}/{n}: {k} trials run");
    Ok(0)
}

/// `trike study FILE [--out DIR] [--resume]`: every trial here, then the
/// analysis.
fn whole_cmd(
    a: &StudyArgs,
    file: &Path,
    threads: usize,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<i32, Failure> {
    let study = Study::load(file).map_err(invalid)?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("study_{}", study.spec.name)));
    if !a.resume {
        let j = read_journals(&dir).map_err(invalid)?;
        if !j.is_empty() {
            return Err((
                crate::cli::EXIT_USAGE,
                format!(
                    "{}: already holds {} trials; pass --resume to continue it, or choose another --out",
                    dir.display(),
                    j.len()
                ),
            ));
        }
    }
    {
        let mut p = crate::progress::LineProgress::new(pending_trials(&study, &dir, 0, 1), err);
        run_shard(&study, &dir, 0, 1, threads, &mut p)
    }
    .map_err(invalid)?;
    Ok(finish(&study, &dir, a, out, err))
}

fn finish(
    study: &Study,
    dir: &Path,
    a: &StudyArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    let trials = match read_journals(dir) {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(err, "{e}");
            return crate::cli::EXIT_INVALID;
        }
    };
    // Every trial of the array, in order, whatever the shards and threads.
    let runs: std::collections::BTreeMap<usize, crate::study::Trial> = trials
        .iter()
        .filter(|(k, _)| **k <= study.runs())
        .map(|(k, t)| (*k, t.clone()))
        .collect();
    let results = match serde_json::to_string_pretty(&runs.values().collect::<Vec<_>>()) {
        Ok(j) => j + "\n",
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return crate::cli::EXIT_INVALID;
        }
    };
    if let Err(e) = crate::study::write_atomic(&dir.join("results.json"), results.as_bytes()) {
        let _ = writeln!(err, "{e}");
        return crate::cli::EXIT_INVALID;
    }
    let mut report = match analyse(study, &runs) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(err, "{e}");
            let _ = writeln!(
                out,
                "wrote {} ({} trials)",
                dir.join("results.json").display(),
                runs.len()
            );
            return crate::cli::EXIT_INVALID;
        }
    };
    if !a.no_confirm
        && study.spec.confirm.unwrap_or(true)
        && let Err(e) = confirm(study, dir, &mut report)
    {
        let _ = writeln!(err, "{e}");
    }
    let text = render_text(&report);
    let json = match serde_json::to_string_pretty(&report) {
        Ok(j) => j + "\n",
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return crate::cli::EXIT_INVALID;
        }
    };
    let changes = study
        .effective_toml(&report.optimum_levels)
        .map(|t| crate::study_html::hardpoint_changes(&study.vehicle_text, &t))
        .unwrap_or_default();
    let histories = crate::study_html::histories(study, &report, dir);
    let html = crate::study_html::render(study, &report, &changes, &histories);
    for (name, body) in [
        ("report.txt", text.as_bytes()),
        ("report.json", json.as_bytes()),
        ("report.html", html.as_bytes()),
    ] {
        if let Err(e) = crate::study::write_atomic(&dir.join(name), body) {
            let _ = writeln!(err, "{e}");
            return crate::cli::EXIT_INVALID;
        }
    }
    let _ = out.write_all(text.as_bytes());
    let _ = writeln!(
        out,
        "wrote {}/{{results.json, report.txt, report.json, report.html}}",
        dir.display()
    );
    0
}

//! The design loop (paper §3): a Taguchi experiment over edits of a
//! vehicle file — moves of named hardpoints, rotations of sets of
//! hardpoints about an axis, values of any scalar key — whose responses are
//! kinematics figures and route results, each trial a full kinematics and
//! route simulation of the edited vehicle.
//!
//! * A study file (docs/study.md) names the base vehicle, the array, the
//!   factors and their levels, edits fixed for every trial, the responses
//!   with their SN type, the objective and the constraints.
//! * Each trial is a pure function of the study and its row: the edited
//!   TOML is written out (`trials/NN.toml`) and loaded like any vehicle
//!   file, so any trial can be rerun by hand.
//! * Finished trials are appended to a journal (`journal_<i>of<n>.jsonl`,
//!   one JSON line per trial, flushed and synced) as they finish; a study
//!   resumes from its journals and never reruns a finished trial. Failed
//!   trials are recorded with their error and the study goes on.
//! * Results are collected in trial order, so `results.json` is
//!   byte-identical whatever the thread count or sharding.
//! * The analysis (`trike-taguchi`: SN ratios, response tables, ANOVA with
//!   pooling, optimum, prediction intervals) refuses a study with missing
//!   trials, naming them; the optimum is then confirmed by a trial of its
//!   own and compared with the prediction.

use crate::routes::report;
use crate::vehicle::Move;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use trike_taguchi::analysis::{Design, ResponseTable};
use trike_taguchi::anova::{Anova, Pooling};
use trike_taguchi::array::OrthogonalArray;
use trike_taguchi::sn::{SnKind, sn_per_run};

/// A study file as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Name.
    pub name: String,
    /// What the study is.
    #[serde(default)]
    pub description: String,
    /// Base vehicle file, relative to the study file.
    pub vehicle: PathBuf,
    /// Orthogonal array, e.g. `L16(4^5)`, or `auto`: the smallest array of
    /// the catalogue that holds the factors (`trike-taguchi`'s assignment).
    pub array: String,
    /// A run of another study whose edits every trial starts from (a
    /// second stage around a first stage's chosen run); this study's
    /// levels are then changes from it.
    pub centre: Option<CentreFile>,
    /// Control factors, in the array's column order.
    pub factors: Vec<FactorFile>,
    /// Edits applied to every trial before the factors (e.g. a first
    /// stage's chosen levels).
    #[serde(default)]
    pub fixed: Vec<EditFile>,
    /// Noise factors: every trial is evaluated at every row of the outer
    /// array of these (their edits applied after the control factors), and
    /// the observations of all rows form the trial's data for its SN ratio.
    #[serde(default)]
    pub noise: Vec<FactorFile>,
    /// The outer array of the noise factors: an array name, or `full` (the
    /// full factorial; the default).
    pub noise_array: Option<String>,
    /// Responses.
    pub responses: Vec<ResponseFile>,
    /// The response whose SN ratio picks the optimum (default: the first).
    pub objective: Option<String>,
    /// Constraints on responses.
    #[serde(default)]
    pub constraints: Vec<ConstraintFile>,
    /// Factors pooled into the error term of every ANOVA.
    #[serde(default)]
    pub pool: Vec<String>,
    /// Run a confirmation trial at the predicted optimum (default true).
    pub confirm: Option<bool>,
}

/// `centre = { study = "…", run = "A1B4C4D4E4" }`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CentreFile {
    /// The other study file, relative to this one.
    pub study: PathBuf,
    /// Its run, as a label of its factors' levels.
    pub run: String,
}

/// An edit of the vehicle file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EditFile {
    /// `move`, `rotate` or `value`.
    pub kind: String,
    /// Hardpoints moved or rotated, as `section.name` (the left-side
    /// definition of a mirrored hardpoint: the right side follows).
    #[serde(default)]
    pub hardpoints: Vec<String>,
    /// Move direction (normalised), for `move`.
    pub direction: Option<[f64; 3]>,
    /// Rotation axis direction (right-hand rule), for `rotate`.
    pub axis: Option<[f64; 3]>,
    /// A point of the rotation axis: a hardpoint `section.name`.
    pub about: Option<String>,
    /// Key path of a scalar, for `value` (e.g. `front.stroke_mm`,
    /// `front.springs[0].rate_n_per_mm`).
    pub key: Option<String>,
    /// The value: mm for `move`, deg for `rotate`, the key's own unit for
    /// `value`.
    pub value: Option<f64>,
}

/// A control factor: an edit and its levels.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FactorFile {
    /// Name (A, B, …).
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub label: String,
    /// The edit (its `value` unset).
    #[serde(flatten)]
    pub edit: EditFile,
    /// Level values (mm, deg or the key's unit), level 1 first.
    pub levels: Vec<f64>,
}

/// A response.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseFile {
    /// Name.
    pub name: String,
    /// `route` or `kinematics`.
    pub kind: String,
    /// Route file, relative to the study file (`route`).
    pub route: Option<PathBuf>,
    /// Speeds, km/h (`route`; default: the route file's).
    pub speeds_kmh: Option<Vec<f64>>,
    /// The quantity: for routes `route_torque_nm`, `peak_torque_nm`,
    /// `rms_lateral_error_m`, `max_lateral_error_m`, `peak_roll_deg` or an
    /// index name; for kinematics a path into the kinematics report, e.g.
    /// `front.lock.turning_radius_mm`.
    pub quantity: String,
    /// Over the speeds: `mean`, `max`, `min`, `sum` or `replicates` (each
    /// speed one observation of the run).
    pub aggregate: Option<String>,
    /// `smaller`, `larger`, `nominal` or `nominal_variance`.
    pub sn: String,
}

/// A constraint on a response (its mean over replicates).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintFile {
    /// Response name.
    pub response: String,
    /// Upper bound.
    pub max: Option<f64>,
    /// Lower bound.
    pub min: Option<f64>,
}

/// A loaded study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The study file.
    pub file: PathBuf,
    /// Its contents.
    pub spec: StudyFile,
    /// The base vehicle file.
    pub vehicle_file: PathBuf,
    /// Its text.
    pub vehicle_text: String,
    /// The design.
    pub design: Design,
    /// Edits of the centre run (with their values), applied first.
    pub centre: Vec<(EditFile, f64)>,
    /// Rows of the outer (noise) array, levels 1-based; one empty row
    /// without noise factors.
    pub noise_rows: Vec<Vec<u8>>,
    /// Hash of the study, vehicle and route files (FNV-1a, 64 bits).
    pub hash: String,
}

fn err(file: &Path, m: impl std::fmt::Display) -> String {
    format!("{}: error: {m}", file.display())
}

fn fnv(h: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *h ^= u64::from(*b);
        *h = h.wrapping_mul(0x100_0000_01b3);
    }
}

/// Largest number of trials a study may have.
pub const MAX_TRIALS: usize = 1024;

impl Study {
    /// Reads and checks a study file.
    pub fn load(file: &Path) -> Result<Study, String> {
        let (spec, text): (StudyFile, String) = crate::routes::parse_toml_file(file)?;
        let dir = file.parent().unwrap_or(Path::new("."));
        let vehicle_file = dir.join(&spec.vehicle);
        let vehicle_text = std::fs::read_to_string(&vehicle_file)
            .map_err(|e| err(&vehicle_file, format!("cannot read: {e}")))?;
        let names: Vec<&str> = spec.factors.iter().map(|f| f.name.as_str()).collect();
        let design = if spec.array == "auto" {
            let want: Vec<(&str, u8)> = spec
                .factors
                .iter()
                .map(|f| {
                    (
                        f.name.as_str(),
                        u8::try_from(f.levels.len()).unwrap_or(u8::MAX),
                    )
                })
                .collect();
            trike_taguchi::assign::choose_array(&want, &[])
                .and_then(|a| a.design())
                .map_err(|e| err(file, format!("`array = \"auto\"`: {e}")))?
        } else {
            let array = OrthogonalArray::by_name(&spec.array)
                .map_err(|e| err(file, format!("`array`: {e}")))?;
            Design::new(array, &names).map_err(|e| err(file, format!("`factors`: {e}")))?
        };
        if design.array().runs() > MAX_TRIALS {
            return Err(err(file, format!("`array`: more than {MAX_TRIALS} runs")));
        }
        for (f, d) in spec.factors.iter().zip(design.factors()) {
            if f.levels.len() != usize::from(d.levels) {
                return Err(err(
                    file,
                    format!(
                        "factor `{}` has {} levels, column {} of {} has {}",
                        f.name,
                        f.levels.len(),
                        d.column + 1,
                        spec.array,
                        d.levels
                    ),
                ));
            }
            if let Some(x) = f.levels.iter().find(|x| !x.is_finite()) {
                return Err(err(
                    file,
                    format!("factor `{}`: level {x} is not finite", f.name),
                ));
            }
            check_edit(file, &format!("factor `{}`", f.name), &f.edit, false)?;
        }
        for f in &spec.noise {
            if spec.factors.iter().any(|g| g.name == f.name) {
                return Err(err(
                    file,
                    format!("noise factor `{}` has a control factor's name", f.name),
                ));
            }
            if f.levels.len() < 2 || f.levels.iter().any(|x| !x.is_finite()) {
                return Err(err(
                    file,
                    format!("noise factor `{}`: at least two finite levels", f.name),
                ));
            }
            check_edit(file, &format!("noise factor `{}`", f.name), &f.edit, false)?;
        }
        let noise_rows = noise_rows(file, &spec)?;
        for (i, e) in spec.fixed.iter().enumerate() {
            check_edit(file, &format!("fixed[{i}]"), e, true)?;
        }
        if spec.responses.is_empty() {
            return Err(err(file, "a study needs at least one response"));
        }
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        fnv(&mut h, text.as_bytes());
        fnv(&mut h, vehicle_text.as_bytes());
        let mut centre = Vec::new();
        if let Some(c) = &spec.centre {
            let cf = dir.join(&c.study);
            let other = Study::load(&cf).map_err(|e| err(file, format!("`centre`: {e}")))?;
            let levels =
                parse_label(&other, &c.run).map_err(|e| err(file, format!("`centre.run`: {e}")))?;
            fnv(&mut h, other.hash.as_bytes());
            centre.extend(other.centre.iter().cloned());
            for e in &other.spec.fixed {
                centre.push((e.clone(), e.value.unwrap_or(0.0)));
            }
            for (f, l) in other.spec.factors.iter().zip(&levels) {
                centre.push((f.edit.clone(), f.levels[usize::from(*l) - 1]));
            }
        }
        for r in &spec.responses {
            sn_kind(&r.sn).map_err(|m| err(file, format!("response `{}`: {m}", r.name)))?;
            match r.kind.as_str() {
                "route" => {
                    let rf = r.route.as_ref().ok_or_else(|| {
                        err(
                            file,
                            format!("response `{}`: a route response needs `route`", r.name),
                        )
                    })?;
                    let p = dir.join(rf);
                    let t = std::fs::read_to_string(&p)
                        .map_err(|e| err(&p, format!("cannot read: {e}")))?;
                    fnv(&mut h, t.as_bytes());
                }
                "kinematics" => {}
                k => {
                    return Err(err(
                        file,
                        format!("response `{}`: kind `{k}` (route or kinematics)", r.name),
                    ));
                }
            }
            aggregate_kind(r.aggregate.as_deref())
                .map_err(|m| err(file, format!("response `{}`: {m}", r.name)))?;
        }
        let names: Vec<&str> = spec.responses.iter().map(|r| r.name.as_str()).collect();
        if let Some(o) = &spec.objective
            && !names.contains(&o.as_str())
        {
            return Err(err(file, format!("`objective`: no response `{o}`")));
        }
        for c in &spec.constraints {
            if !names.contains(&c.response.as_str()) {
                return Err(err(
                    file,
                    format!("constraint on unknown response `{}`", c.response),
                ));
            }
        }
        for p in &spec.pool {
            if !spec.factors.iter().any(|f| &f.name == p) {
                return Err(err(file, format!("`pool`: no factor `{p}`")));
            }
        }
        Ok(Study {
            file: file.to_path_buf(),
            spec,
            vehicle_file,
            vehicle_text,
            design,
            centre,
            noise_rows,
            hash: format!("{h:016x}"),
        })
    }

    /// Number of trials of the array.
    pub fn runs(&self) -> usize {
        self.design.array().runs()
    }

    /// Levels (1-based) of trial `k`.
    pub fn levels(&self, k: usize) -> Result<Vec<u8>, String> {
        self.design
            .run_levels(k)
            .ok_or_else(|| format!("trial {} is not a run of {}", k + 1, self.spec.array))
    }

    /// The vehicle file of a combination of levels, as TOML text.
    pub fn effective_toml(&self, levels: &[u8]) -> Result<String, String> {
        self.effective_toml_with(levels, &[])
    }

    /// [`Study::effective_toml`] at a row of the noise array (levels of the
    /// noise factors, 1-based; empty: none).
    pub fn effective_toml_with(&self, levels: &[u8], noise: &[u8]) -> Result<String, String> {
        let mut t: toml::Table =
            toml::from_str(&self.vehicle_text).map_err(|e| err(&self.vehicle_file, e))?;
        for (e, v) in &self.centre {
            apply(&mut t, e, *v).map_err(|m| format!("centre: {m}"))?;
        }
        for e in &self.spec.fixed {
            apply(&mut t, e, e.value.unwrap_or(0.0))?;
        }
        for (f, &l) in self.spec.factors.iter().zip(levels) {
            let v = *f
                .levels
                .get(usize::from(l).wrapping_sub(1))
                .ok_or_else(|| format!("factor `{}`: level {l} out of range", f.name))?;
            apply(&mut t, &f.edit, v).map_err(|m| format!("factor `{}`: {m}", f.name))?;
        }
        for (f, &l) in self.spec.noise.iter().zip(noise) {
            let v = *f
                .levels
                .get(usize::from(l).wrapping_sub(1))
                .ok_or_else(|| format!("noise factor `{}`: level {l} out of range", f.name))?;
            apply(&mut t, &f.edit, v).map_err(|m| format!("noise factor `{}`: {m}", f.name))?;
        }
        // Files the vehicle names (tire coefficient sets) stay those of the
        // base vehicle wherever the trial's file is written.
        let base = self.vehicle_file.parent().unwrap_or(Path::new("."));
        let base = std::fs::canonicalize(base).unwrap_or_else(|_| base.to_path_buf());
        if let Some(toml::Value::Table(tires)) = t.get_mut("tires") {
            for (_, tire) in tires.iter_mut() {
                if let Some(toml::Value::String(p)) = tire.get_mut("parameters")
                    && Path::new(p.as_str()).is_relative()
                {
                    *p = base.join(p.as_str()).to_string_lossy().into_owned();
                }
            }
        }
        toml::to_string(&t).map_err(|e| format!("cannot write the edited vehicle file: {e}"))
    }
}

/// The levels of a run label such as `A1B4C4D4E4` of `study`'s factors.
pub fn parse_label(study: &Study, label: &str) -> Result<Vec<u8>, String> {
    study.design.parse_combination(label).map_err(|e| match e {
        trike_taguchi::TaguchiError::InvalidArgument(m) => m,
        e => e.to_string(),
    })
}

fn sn_kind(s: &str) -> Result<SnKind, String> {
    match s {
        "smaller" => Ok(SnKind::SmallerTheBetter),
        "larger" => Ok(SnKind::LargerTheBetter),
        "nominal" => Ok(SnKind::NominalTheBest),
        "nominal_variance" => Ok(SnKind::NominalTheBestVariance),
        _ => Err(format!(
            "sn `{s}` (smaller, larger, nominal, nominal_variance)"
        )),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Aggregate {
    Mean,
    Max,
    Min,
    Sum,
    Replicates,
}

fn aggregate_kind(s: Option<&str>) -> Result<Aggregate, String> {
    match s.unwrap_or("mean") {
        "mean" => Ok(Aggregate::Mean),
        "max" => Ok(Aggregate::Max),
        "min" => Ok(Aggregate::Min),
        "sum" => Ok(Aggregate::Sum),
        "replicates" => Ok(Aggregate::Replicates),
        a => Err(format!("aggregate `{a}` (mean, max, min, sum, replicates)")),
    }
}

fn check_edit(file: &Path, what: &str, e: &EditFile, fixed: bool) -> Result<(), String> {
    let need = |m: &str| Err(err(file, format!("{what}: {m}")));
    match e.kind.as_str() {
        "move" => {
            if e.hardpoints.is_empty() {
                return need("a move needs `hardpoints`");
            }
            match e.direction {
                Some(d)
                    if d.iter().all(|x| x.is_finite())
                        && d.iter().map(|x| x * x).sum::<f64>() > 1e-24 => {}
                _ => return need("a move needs a non-zero finite `direction`"),
            }
        }
        "rotate" => {
            if e.hardpoints.is_empty() {
                return need("a rotation needs `hardpoints`");
            }
            match e.axis {
                Some(d)
                    if d.iter().all(|x| x.is_finite())
                        && d.iter().map(|x| x * x).sum::<f64>() > 1e-24 => {}
                _ => return need("a rotation needs a non-zero finite `axis`"),
            }
            if e.about.is_none() {
                return need("a rotation needs `about` (a hardpoint on its axis)");
            }
        }
        "value" => {
            if e.key.is_none() {
                return need("a value edit needs `key`");
            }
        }
        k => return need(&format!("kind `{k}` (move, rotate or value)")),
    }
    match (fixed, e.value) {
        (true, None) => need("a fixed edit needs `value`"),
        (true, Some(v)) if !v.is_finite() => need("`value` must be finite"),
        (false, Some(_)) => need("a factor takes `levels`, not `value`"),
        _ => Ok(()),
    }
}

impl EditFile {
    /// The move this edit makes with value `v` (mm, deg or the key's unit);
    /// `check_edit` has made sure the fields its kind needs are set.
    pub fn to_move(&self, v: f64) -> Result<Move, String> {
        match self.kind.as_str() {
            "move" => Ok(Move::Translate {
                hardpoints: self.hardpoints.clone(),
                direction: self.direction.unwrap_or([1.0, 0.0, 0.0]),
                mm: v,
            }),
            "rotate" => Ok(Move::Rotate {
                hardpoints: self.hardpoints.clone(),
                axis: self.axis.unwrap_or([0.0, 1.0, 0.0]),
                about: self.about.clone().unwrap_or_default(),
                deg: v,
            }),
            "value" => Ok(Move::Value {
                key: self.key.clone().unwrap_or_default(),
                value: v,
            }),
            k => Err(format!("edit kind `{k}`")),
        }
    }
}

/// Applies edit `e` with value `v` to the vehicle table.
fn apply(t: &mut toml::Table, e: &EditFile, v: f64) -> Result<(), String> {
    crate::vehicle::moves::apply(t, &e.to_move(v)?)
}

/// One finished trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Trial number, 1-based (the array's run); the confirmation trial is
    /// `runs + 1`.
    pub trial: usize,
    /// Levels (1-based).
    pub levels: Vec<u8>,
    /// Label such as `A1B2C3D4E1`.
    pub label: String,
    /// Observations of each response (one, or one per speed for
    /// `replicates`).
    pub responses: BTreeMap<String, Vec<f64>>,
    /// Why the trial failed (then `responses` holds what was computed).
    pub error: Option<String>,
}

/// Evaluates the combination `levels` as trial `number`, writing its
/// vehicle file into `dir/trials`. Never fails: an error is recorded in
/// the trial. The route runs of one trial take one thread.
pub fn run_trial(study: &Study, dir: &Path, number: usize, levels: &[u8]) -> Trial {
    run_trial_with(study, dir, number, levels, 1)
}

/// [`run_trial`] with a trial's route speeds run on `threads` threads (the
/// results do not depend on it).
pub fn run_trial_with(
    study: &Study,
    dir: &Path,
    number: usize,
    levels: &[u8],
    threads: usize,
) -> Trial {
    let label = study.design.label(levels);
    let mut t = Trial {
        trial: number,
        levels: levels.to_vec(),
        label,
        responses: BTreeMap::new(),
        error: None,
    };
    if let Err(e) = evaluate(study, dir, &mut t, threads) {
        t.error = Some(e);
    }
    t
}

fn evaluate(study: &Study, dir: &Path, t: &mut Trial, threads: usize) -> Result<(), String> {
    for (k, row) in study.noise_rows.iter().enumerate() {
        let tag = if row.is_empty() {
            String::new()
        } else {
            format!("_noise{}", k + 1)
        };
        evaluate_row(study, dir, t, row, &tag, threads).map_err(|e| {
            if row.is_empty() {
                e
            } else {
                format!("noise row {}: {e}", k + 1)
            }
        })?;
    }
    Ok(())
}

/// The rows of the outer array of `spec`'s noise factors.
fn noise_rows(file: &Path, spec: &StudyFile) -> Result<Vec<Vec<u8>>, String> {
    if spec.noise.is_empty() {
        return Ok(vec![Vec::new()]);
    }
    match spec.noise_array.as_deref().unwrap_or("full") {
        "full" => {
            let mut rows: Vec<Vec<u8>> = vec![Vec::new()];
            for f in &spec.noise {
                let n =
                    u8::try_from(f.levels.len()).map_err(|_| err(file, "too many noise levels"))?;
                rows = rows
                    .into_iter()
                    .flat_map(|r| {
                        (1..=n).map(move |l| {
                            let mut r = r.clone();
                            r.push(l);
                            r
                        })
                    })
                    .collect();
                if rows.len() > 256 {
                    return Err(err(
                        file,
                        "the full factorial of the noise factors has more than 256 rows; name an outer array",
                    ));
                }
            }
            Ok(rows)
        }
        name => {
            let names: Vec<&str> = spec.noise.iter().map(|f| f.name.as_str()).collect();
            let a = OrthogonalArray::by_name(name)
                .map_err(|e| err(file, format!("`noise_array`: {e}")))?;
            let d = Design::new(a, &names).map_err(|e| err(file, format!("`noise_array`: {e}")))?;
            for (f, df) in spec.noise.iter().zip(d.factors()) {
                if f.levels.len() != usize::from(df.levels) {
                    return Err(err(
                        file,
                        format!(
                            "noise factor `{}` has {} levels, its column {}",
                            f.name,
                            f.levels.len(),
                            df.levels
                        ),
                    ));
                }
            }
            (0..d.array().runs())
                .map(|k| d.run_levels(k).ok_or_else(|| err(file, "noise array row")))
                .collect()
        }
    }
}

fn evaluate_row(
    study: &Study,
    dir: &Path,
    t: &mut Trial,
    noise: &[u8],
    tag: &str,
    threads: usize,
) -> Result<(), String> {
    let text = study.effective_toml_with(&t.levels, noise)?;
    let tdir = dir.join("trials");
    std::fs::create_dir_all(&tdir).map_err(|e| err(&tdir, format!("cannot create: {e}")))?;
    let path = tdir.join(format!("{:03}_{}{tag}.toml", t.trial, t.label));
    write_atomic(&path, text.as_bytes())?;
    let v = crate::Vehicle::parse_str(&text, &path).map_err(|e| e.to_string())?;
    let sdir = study.file.parent().unwrap_or(Path::new("."));
    let mut kin: Option<serde_json::Value> = None;
    for r in &study.spec.responses {
        let obs = match r.kind.as_str() {
            "kinematics" => {
                if kin.is_none() {
                    let rep = v.kinematics().map_err(|e| {
                        format!("kinematics: {}", crate::vehicle::kinematics::message(&e))
                    })?;
                    kin = Some(serde_json::to_value(&rep).map_err(|e| e.to_string())?);
                }
                let k = kin.as_ref().ok_or("kinematics missing")?;
                vec![kinematics_figure(k, &r.quantity)?]
            }
            _ => {
                let rf_path = sdir.join(r.route.as_deref().unwrap_or(Path::new("")));
                let st = v.route(&rf_path).map_err(|e| route_error(&e))?;
                let speeds: Vec<f64> = match &r.speeds_kmh {
                    Some(s) => s.iter().map(|k| k / 3.6).collect(),
                    None => st.speeds_mps.clone(),
                };
                let runs = v
                    .drive(&st, &speeds, threads)
                    .map_err(|e| route_error(&e))?;
                let mut vals = Vec::new();
                for run in runs {
                    let run = run?;
                    let rep = report(v.name(), &run);
                    if !rep.passed {
                        return Err(format!(
                            "{} at {:.0} km/h did not pass: {}",
                            rep.route, rep.speed_kmh, rep.outcome
                        ));
                    }
                    vals.push(route_quantity(&rep, &r.quantity)?);
                }
                aggregate(&vals, aggregate_kind(r.aggregate.as_deref())?)
            }
        };
        if let Some(x) = obs.iter().find(|x| !x.is_finite()) {
            return Err(format!("response `{}` is not finite ({x})", r.name));
        }
        t.responses.entry(r.name.clone()).or_default().extend(obs);
    }
    Ok(())
}

/// A route error as the journal records it: the lowering's own message
/// (`dynamics: …`) or the run's, without the file prefix of the API.
fn route_error(e: &crate::ApiError) -> String {
    match e {
        crate::ApiError::Lowering { message, .. } => format!("dynamics: {message}"),
        crate::ApiError::Analysis { message, .. } => message.clone(),
        e => e.to_string(),
    }
}

fn aggregate(v: &[f64], a: Aggregate) -> Vec<f64> {
    match a {
        Aggregate::Replicates => v.to_vec(),
        Aggregate::Mean => vec![v.iter().sum::<f64>() / v.len().max(1) as f64],
        Aggregate::Sum => vec![v.iter().sum()],
        Aggregate::Max => vec![v.iter().copied().fold(f64::NEG_INFINITY, f64::max)],
        Aggregate::Min => vec![v.iter().copied().fold(f64::INFINITY, f64::min)],
    }
}

fn route_quantity(r: &crate::routes::RunReport, q: &str) -> Result<f64, String> {
    Ok(match q {
        "route_torque_nm" => r.route_torque_nm,
        "peak_torque_nm" => r.peak_torque_nm,
        "rms_lateral_error_m" => r.rms_lateral_error_m,
        "max_lateral_error_m" => r.max_lateral_error_m,
        "peak_roll_deg" => r.peak_roll_deg,
        _ => r
            .indexes
            .iter()
            .find(|(n, _)| n == q)
            .map(|(_, v)| *v)
            .ok_or_else(|| format!("route `{}` has no quantity `{q}`", r.route))?,
    })
}

/// A figure of the kinematics report: `section.key.key…` (e.g.
/// `front.lock.turning_radius_mm`; array elements by index or by their
/// `wheel`/`name` field).
pub fn kinematics_figure(report: &serde_json::Value, path: &str) -> Result<f64, String> {
    let mut parts = path.split('.');
    let sec = parts.next().unwrap_or_default();
    let mut cur = report
        .get("sections")
        .and_then(|s| s.as_array())
        .and_then(|a| {
            a.iter()
                .find(|s| s.get("section").and_then(|x| x.as_str()) == Some(sec))
        })
        .ok_or_else(|| format!("kinematics: no section `{sec}`"))?;
    for p in parts {
        cur = match cur {
            serde_json::Value::Array(a) => match p.parse::<usize>() {
                Ok(i) => a.get(i),
                Err(_) => a.iter().find(|e| {
                    e.get("wheel").and_then(|x| x.as_str()) == Some(p)
                        || e.get("name").and_then(|x| x.as_str()) == Some(p)
                }),
            },
            v => v.get(p),
        }
        .ok_or_else(|| format!("kinematics: no `{p}` in `{path}`"))?;
    }
    cur.as_f64()
        .ok_or_else(|| format!("kinematics: `{path}` is not a number"))
}

/// Writes a file atomically (temporary file, sync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    let w = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    w().map_err(|e| err(path, format!("cannot write: {e}")))
}

/// Name of a shard's journal.
pub fn journal_name(shard: usize, shards: usize) -> String {
    format!("journal_{shard}of{shards}.jsonl")
}

/// Every trial recorded in the journals of `dir` (first record of each
/// trial wins; a torn last line from a killed run is skipped).
pub fn read_journals(dir: &Path) -> Result<BTreeMap<usize, Trial>, String> {
    let mut out = BTreeMap::new();
    let rd = match std::fs::read_dir(dir) {
        Ok(r) => r,
        Err(_) => return Ok(out),
    };
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("journal_") && n.ends_with(".jsonl"))
        })
        .collect();
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(&f).map_err(|e| err(&f, format!("cannot read: {e}")))?;
        for line in text.lines() {
            if let Ok(t) = serde_json::from_str::<Trial>(line) {
                out.entry(t.trial).or_insert(t);
            }
        }
    }
    Ok(out)
}

/// The plan of a study directory (`plan.json`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Plan {
    /// The study file.
    pub study: PathBuf,
    /// Hash of the study, vehicle and route files.
    pub hash: String,
    /// Trials: number, label.
    pub trials: Vec<(usize, String)>,
}

/// Writes `dir/plan.json` for `study`, or checks that the one there is
/// the same study (same files, same contents).
pub fn plan(study: &Study, dir: &Path) -> Result<Plan, String> {
    std::fs::create_dir_all(dir).map_err(|e| err(dir, format!("cannot create: {e}")))?;
    let mut trials = Vec::new();
    for k in 0..study.runs() {
        trials.push((k + 1, study.design.label(&study.levels(k)?)));
    }
    let p = Plan {
        study: std::fs::canonicalize(&study.file).unwrap_or_else(|_| study.file.clone()),
        hash: study.hash.clone(),
        trials,
    };
    let path = dir.join("plan.json");
    if let Ok(text) = std::fs::read_to_string(&path) {
        let old: Plan = serde_json::from_str(&text).map_err(|e| err(&path, e))?;
        if old.hash != p.hash {
            return Err(err(
                &path,
                format!(
                    "this directory holds another study (hash {} against {}): the study, vehicle or route files changed; use a new --out",
                    old.hash, p.hash
                ),
            ));
        }
        return Ok(old);
    }
    let j = serde_json::to_string_pretty(&p).map_err(|e| e.to_string())?;
    write_atomic(&path, j.as_bytes())?;
    Ok(p)
}

/// Runs the trials of shard `shard` of `shards` (trial k when
/// `(k − 1) mod shards = shard`) that no journal of `dir` holds yet, on
/// `threads` threads, appending each to this shard's journal as it
/// finishes (the last trials, once fewer are left than threads, run
/// their route speeds in parallel too). `progress` gets one line per finished trial, written from
/// the calling thread as the workers report.
pub fn run_shard(
    study: &Study,
    dir: &Path,
    shard: usize,
    shards: usize,
    threads: usize,
    progress: &mut dyn std::io::Write,
) -> Result<usize, String> {
    if shards == 0 || shard >= shards {
        return Err(format!("shard {shard} of {shards}: need 0 ≤ i < n"));
    }
    plan(study, dir)?;
    let done = read_journals(dir)?;
    let todo: Vec<usize> = (0..study.runs())
        .filter(|k| k % shards == shard && !done.contains_key(&(k + 1)))
        .collect();
    let jpath = dir.join(journal_name(shard, shards));
    let journal = Mutex::new(
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&jpath)
            .map_err(|e| err(&jpath, format!("cannot open: {e}")))?,
    );
    // A torn last line (a kill mid-write) must not glue onto the next.
    if let Ok(text) = std::fs::read_to_string(&jpath)
        && !text.is_empty()
        && !text.ends_with('\n')
        && let Ok(mut f) = journal.lock()
    {
        let _ = f.write_all(b"\n");
    }
    let next = AtomicUsize::new(0);
    let failed: Mutex<Option<String>> = Mutex::new(None);
    let total = todo.len();
    let finished = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let workers = threads.clamp(1, total.max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .build()
        .map_err(|e| format!("cannot start {workers} threads: {e}"))?;
    // Workers take trials from a shared counter and journal each as it
    // finishes; this thread writes their progress lines meanwhile.
    pool.in_place_scope(|sc| {
        for _ in 0..workers {
            let tx = tx.clone();
            let (next, failed, finished, journal, jpath, todo) =
                (&next, &failed, &finished, &journal, &jpath, &todo);
            sc.spawn(move |_| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&k) = todo.get(i) else { break };
                    let levels = match study.levels(k) {
                        Ok(l) => l,
                        Err(e) => {
                            if let Ok(mut f) = failed.lock() {
                                *f = Some(e);
                            }
                            break;
                        }
                    };
                    let t0 = std::time::Instant::now();
                    // The last trials, when fewer are left than workers,
                    // run their route speeds on every thread: the others
                    // would idle (results do not depend on it).
                    let inner = if total - i < threads.max(1) {
                        threads.max(1)
                    } else {
                        1
                    };
                    let trial = run_trial_with(study, dir, k + 1, &levels, inner);
                    let line = match serde_json::to_string(&trial) {
                        Ok(l) => l,
                        Err(e) => {
                            if let Ok(mut f) = failed.lock() {
                                *f = Some(e.to_string());
                            }
                            break;
                        }
                    };
                    let wrote = journal
                        .lock()
                        .map_err(|_| "journal lock".to_string())
                        .and_then(|mut f| {
                            f.write_all(line.as_bytes())
                                .and_then(|_| f.write_all(b"\n"))
                                .and_then(|_| f.sync_data())
                                .map_err(|e| err(jpath, format!("cannot append: {e}")))
                        });
                    if let Err(e) = wrote {
                        if let Ok(mut f) = failed.lock() {
                            *f = Some(e);
                        }
                        break;
                    }
                    let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
                    let _ = tx.send(format!(
                        "trial {:>3} {} {} ({n}/{total} of this shard, {:.1} s){}",
                        trial.trial,
                        trial.label,
                        if trial.error.is_some() {
                            "FAILED"
                        } else {
                            "done"
                        },
                        t0.elapsed().as_secs_f64(),
                        trial
                            .error
                            .as_ref()
                            .map_or(String::new(), |e| format!(": {e}"))
                    ));
                }
            });
        }
        drop(tx);
        for line in rx {
            let _ = writeln!(progress, "{line}");
        }
    });
    match failed.into_inner().ok().flatten() {
        Some(e) => Err(e),
        None => Ok(total),
    }
}

/// The analysis of one response.
#[derive(Debug, Clone, Serialize)]
pub struct ResponseAnalysis {
    /// Response name.
    pub name: String,
    /// SN type.
    pub sn: String,
    /// SN ratio of each trial, dB.
    pub sn_db: Vec<f64>,
    /// Mean of each trial.
    pub means: Vec<f64>,
    /// Response table of the SN ratios: per factor, the level means.
    pub sn_table: Vec<(String, Vec<f64>, f64, usize)>,
    /// Response table of the means.
    pub mean_table: Vec<(String, Vec<f64>, f64, usize)>,
    /// ANOVA of the SN ratios: factor, dof, SS, %, pooled.
    pub anova: Vec<(String, usize, f64, f64, bool)>,
    /// Error dof and variance, if any.
    pub error: Option<(usize, f64)>,
    /// The levels that maximise the SN ratio.
    pub best: String,
}

/// What the study concluded.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    /// Study name.
    pub study: String,
    /// Array.
    pub array: String,
    /// Hash of its files.
    pub hash: String,
    /// Every trial, in order.
    pub trials: Vec<Trial>,
    /// Per response.
    pub responses: Vec<ResponseAnalysis>,
    /// The objective response.
    pub objective: String,
    /// The optimum of the objective's SN ratio.
    pub optimum: String,
    /// Its levels.
    pub optimum_levels: Vec<u8>,
    /// Predicted SN (dB) and mean of each response at the optimum, with the
    /// 95 % half-width of the SN prediction when there is an error term.
    pub predicted: Vec<(String, f64, f64, Option<f64>)>,
    /// The confirmation trial, when run.
    pub confirmation: Option<Trial>,
    /// Constraint verdicts at the optimum (predicted, and confirmed).
    pub constraints: Vec<String>,
    /// Trials meeting every constraint, best objective SN first.
    pub feasible: Vec<(usize, String, f64)>,
}

fn table_rows(t: &ResponseTable) -> Vec<(String, Vec<f64>, f64, usize)> {
    t.factors
        .iter()
        .map(|f| (f.name.clone(), f.level_means.clone(), f.delta, f.rank))
        .collect()
}

/// Mean of the observations (0 for none).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Analyses a complete set of trials (every run of the array present and
/// without error; otherwise an error naming the missing ones).
pub fn analyse(study: &Study, trials: &BTreeMap<usize, Trial>) -> Result<StudyReport, String> {
    let n = study.runs();
    let mut missing = Vec::new();
    for k in 1..=n {
        match trials.get(&k) {
            None => missing.push(format!("{k} (not run)")),
            Some(t) => {
                if let Some(e) = &t.error {
                    missing.push(format!("{k} {} ({e})", t.label));
                }
            }
        }
    }
    if !missing.is_empty() {
        return Err(format!(
            "{}: the analysis needs every trial of {}; missing or failed: {}",
            study.spec.name,
            study.spec.array,
            missing.join("; ")
        ));
    }
    let ordered: Vec<Trial> = (1..=n).filter_map(|k| trials.get(&k).cloned()).collect();
    let pooling = if study.spec.pool.is_empty() {
        Pooling::None
    } else {
        Pooling::Factors(study.spec.pool.clone())
    };
    let d = &study.design;
    let mut responses = Vec::new();
    let mut fitted = Vec::new();
    for r in &study.spec.responses {
        let data: Vec<Vec<f64>> = ordered
            .iter()
            .map(|t| t.responses.get(&r.name).cloned().unwrap_or_default())
            .collect();
        let kind = sn_kind(&r.sn)?;
        let sn = sn_per_run(kind, &data).map_err(|e| format!("response `{}`: {e}", r.name))?;
        let means: Vec<f64> = data.iter().map(|v| mean(v)).collect();
        let st = ResponseTable::compute(d, &sn).map_err(|e| e.to_string())?;
        let mt = ResponseTable::compute(d, &means).map_err(|e| e.to_string())?;
        let an = Anova::from_values(d, &sn, &pooling).map_err(|e| e.to_string())?;
        let analysis = ResponseAnalysis {
            name: r.name.clone(),
            sn: r.sn.clone(),
            best: d.label(&st.best_levels_max()),
            sn_table: table_rows(&st),
            mean_table: table_rows(&mt),
            anova: an
                .rows
                .iter()
                .map(|row| (row.name.clone(), row.dof, row.ss, row.percent, row.pooled))
                .collect(),
            error: an.error.dof_variance(),
            sn_db: sn,
            means,
        };
        responses.push(analysis);
        fitted.push((st, mt, an));
    }
    let objective = study
        .spec
        .objective
        .clone()
        .unwrap_or_else(|| study.spec.responses[0].name.clone());
    let oi = responses
        .iter()
        .position(|r| r.name == objective)
        .unwrap_or(0);
    let optimum_levels = fitted[oi].0.best_levels_max();
    let mut predicted = Vec::new();
    for (r, (st, mt, an)) in responses.iter().zip(&fitted) {
        let keep = an.unpooled();
        let p_sn = st
            .predict_with(&optimum_levels, &keep)
            .map_err(|e| e.to_string())?;
        let p_m = mt
            .predict_with(&optimum_levels, &keep)
            .map_err(|e| e.to_string())?;
        let hw = an
            .prediction_ci(p_sn, &keep, 0.05)
            .ok()
            .map(|c| c.half_width);
        predicted.push((r.name.clone(), p_sn, p_m, hw));
    }
    let mut constraints = Vec::new();
    for c in &study.spec.constraints {
        let p = predicted
            .iter()
            .find(|p| p.0 == c.response)
            .map_or(f64::NAN, |p| p.2);
        constraints.push(verdict(c, p, "predicted at the optimum"));
    }
    let mut feasible: Vec<(usize, String, f64)> = ordered
        .iter()
        .filter(|t| {
            study.spec.constraints.iter().all(|c| {
                let m = mean(
                    t.responses
                        .get(&c.response)
                        .map_or(&[][..], |v| v.as_slice()),
                );
                meets(c, m)
            })
        })
        .map(|t| (t.trial, t.label.clone(), responses[oi].sn_db[t.trial - 1]))
        .collect();
    feasible.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)));
    Ok(StudyReport {
        study: study.spec.name.clone(),
        array: study.spec.array.clone(),
        hash: study.hash.clone(),
        trials: ordered,
        responses,
        objective,
        optimum: d.label(&optimum_levels),
        optimum_levels,
        predicted,
        confirmation: None,
        constraints,
        feasible,
    })
}

/// Whether `v` meets constraint `c`.
fn meets(c: &ConstraintFile, v: f64) -> bool {
    c.max.is_none_or(|x| v <= x) && c.min.is_none_or(|x| v >= x)
}

fn verdict(c: &ConstraintFile, v: f64, what: &str) -> String {
    let ok = meets(c, v);
    let bound = match (c.min, c.max) {
        (Some(a), Some(b)) => format!("in [{a}, {b}]"),
        (None, Some(b)) => format!("≤ {b}"),
        (Some(a), None) => format!("≥ {a}"),
        (None, None) => "unbounded".into(),
    };
    format!(
        "{} {bound}: {v:.4} {what} — {}",
        c.response,
        if ok { "met" } else { "NOT met" }
    )
}

/// Runs the confirmation trial of `report`'s optimum (trial `runs + 1`,
/// journaled like the others) and adds its verdicts.
pub fn confirm(study: &Study, dir: &Path, report: &mut StudyReport) -> Result<(), String> {
    let number = study.runs() + 1;
    let done = read_journals(dir)?;
    let t = match done.get(&number) {
        Some(t) if t.levels == report.optimum_levels => t.clone(),
        _ => {
            let t = run_trial_with(
                study,
                dir,
                number,
                &report.optimum_levels,
                crate::routes::threads(),
            );
            let line = serde_json::to_string(&t).map_err(|e| e.to_string())?;
            let jpath = dir.join("journal_confirmation.jsonl");
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&jpath)
                .map_err(|e| err(&jpath, format!("cannot open: {e}")))?;
            f.write_all(format!("{line}\n").as_bytes())
                .and_then(|_| f.sync_data())
                .map_err(|e| err(&jpath, format!("cannot append: {e}")))?;
            t
        }
    };
    if t.error.is_none() {
        for c in &study.spec.constraints {
            let m = mean(
                t.responses
                    .get(&c.response)
                    .map_or(&[][..], |v| v.as_slice()),
            );
            report.constraints.push(verdict(c, m, "confirmed"));
        }
    }
    report.confirmation = Some(t);
    Ok(())
}

impl StudyReport {
    /// The first `n` trials meeting every requirement, as `k LABEL (SN dB)`.
    pub fn feasible_summary(&self, n: usize) -> String {
        self.feasible
            .iter()
            .take(n)
            .map(|(k, l, sn)| format!("{k} {l} ({sn:.3} dB)"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The report as text.
pub fn render_text(r: &StudyReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "study {} on {} (hash {})", r.study, r.array, r.hash);
    let names: Vec<&str> = r.responses.iter().map(|x| x.name.as_str()).collect();
    let _ = write!(s, "  {:>5}  {:<14}", "trial", "levels");
    for n in &names {
        let _ = write!(s, "  {:>12}  {:>9}", n, "SN dB");
    }
    s.push('\n');
    for (i, t) in r.trials.iter().enumerate() {
        let _ = write!(s, "  {:>5}  {:<14}", t.trial, t.label);
        for a in &r.responses {
            let _ = write!(s, "  {:>12.4}  {:>9.4}", a.means[i], a.sn_db[i]);
        }
        s.push('\n');
    }
    for a in &r.responses {
        let _ = writeln!(
            s,
            "\nresponse {} ({}-the-better SN): response table of SN, dB",
            a.name, a.sn
        );
        for (f, lv, delta, rank) in &a.sn_table {
            let l: Vec<String> = lv.iter().map(|x| format!("{x:>10.4}")).collect();
            let _ = writeln!(s, "  {f:<4} {}  Δ {delta:.4}  rank {rank}", l.join(""));
        }
        let _ = writeln!(s, "  ANOVA of SN (factor, dof, SS, %):");
        for (f, dof, ss, pct, pooled) in &a.anova {
            let _ = writeln!(
                s,
                "    {f:<4} {dof:>3} {ss:>12.5} {pct:>7.2} %{}",
                if *pooled { " (pooled)" } else { "" }
            );
        }
        match a.error {
            Some((dof, var)) => {
                let _ = writeln!(s, "    error {dof} dof, variance {var:.5}");
            }
            None => {
                let _ = writeln!(
                    s,
                    "    no error term (saturated design, nothing pooled): no F tests, no intervals"
                );
            }
        }
        let _ = writeln!(s, "  best levels for {}: {}", a.name, a.best);
    }
    let _ = writeln!(
        s,
        "\noptimum of {} (largest SN): {}",
        r.objective, r.optimum
    );
    for (n, sn, m, hw) in &r.predicted {
        let _ = writeln!(
            s,
            "  predicted {n}: SN {sn:.4} dB{}, mean {m:.4}",
            hw.map_or(String::new(), |h| format!(" ± {h:.4}"))
        );
    }
    if let Some(c) = &r.confirmation {
        match &c.error {
            None => {
                let v: Vec<String> = c
                    .responses
                    .iter()
                    .map(|(k, v)| format!("{k} {:.4}", mean(v)))
                    .collect();
                let _ = writeln!(
                    s,
                    "  confirmation trial {} {}: {}",
                    c.trial,
                    c.label,
                    v.join(", ")
                );
            }
            Some(e) => {
                let _ = writeln!(
                    s,
                    "  confirmation trial {} {} FAILED: {e}",
                    c.trial, c.label
                );
            }
        }
    }
    for c in &r.constraints {
        let _ = writeln!(s, "  constraint {c}");
    }
    if !r.feasible.is_empty() {
        let _ = writeln!(
            s,
            "  trials meeting every constraint, best {} SN first: {}",
            r.objective,
            r.feasible_summary(5)
        );
    } else if !r.constraints.is_empty() {
        let _ = writeln!(s, "  no trial meets every constraint");
    }
    s
}

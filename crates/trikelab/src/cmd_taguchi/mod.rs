//! `trike taguchi`: print catalogue arrays and analyse Taguchi experiments
//! — argument parsing, one call per response to
//! [`trike_taguchi::experiment::ResponseAnalysis`], and rendering by
//! [`crate::render::taguchi`].
//!
//! A data file is a worksheet kept as CSV ([`crate::sheet`] splits it into
//! cells) and [`trike_taguchi::worksheet::read`] decides what the cells
//! mean: factor columns by name define or check the run of each row,
//! `--response` picks responses (default: every numeric column that is not
//! a factor or `run`), replicates as repeated names, `NAME_1, NAME_2, …` or
//! one row per observation.

use crate::render::taguchi::{render_json, render_svg, render_text};
use crate::sheet::{parse_sheet, sheet_message};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write;
use trike_taguchi::TaguchiError;
use trike_taguchi::analysis::{Design, ResponseTable};
use trike_taguchi::anova::{Anova, Pooling};
use trike_taguchi::array::{CATALOGUE, OrthogonalArray};
use trike_taguchi::experiment::{Prediction, ResponseAnalysis};
use trike_taguchi::worksheet::{self, Worksheet};

/// Exit code: invalid input.
const EXIT_INVALID: i32 = 1;
/// Exit code: usage error.
const EXIT_USAGE: i32 = 2;

mod args;

pub use args::{
    AnalyzeArgs, AnalyzeFormat, ArrayArgs, ArrayFormat, SnArg, TaguchiArgs, TaguchiCommand,
};

/// Runs `trike taguchi`; returns the exit code.
pub fn run(args: &TaguchiArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let r = match &args.command {
        TaguchiCommand::Array(a) => array_cmd(a),
        TaguchiCommand::Analyze(a) => analyze_cmd(a),
    };
    match r {
        Ok(text) => {
            if out.write_all(text.as_bytes()).is_err() {
                return EXIT_INVALID;
            }
            0
        }
        Err((code, msg)) => {
            let _ = writeln!(err, "error: {msg}");
            code
        }
    }
}

type CmdResult = Result<String, (i32, String)>;

fn usage(msg: String) -> (i32, String) {
    (EXIT_USAGE, msg)
}

fn invalid(msg: String) -> (i32, String) {
    (EXIT_INVALID, msg)
}

fn load_array(name: &str) -> Result<OrthogonalArray, (i32, String)> {
    OrthogonalArray::by_name(name).map_err(|e| match e {
        TaguchiError::AmbiguousArray { .. } => usage(e.to_string()),
        e => usage(format!("{e}; known arrays: {}", CATALOGUE.join(", "))),
    })
}

fn array_cmd(a: &ArrayArgs) -> CmdResult {
    let arr = load_array(&a.name)?;
    let mut s = String::new();
    match a.format {
        ArrayFormat::Csv => {
            let head: Vec<String> = std::iter::once("run".to_string())
                .chain((1..=arr.columns()).map(|c| c.to_string()))
                .collect();
            let head: Vec<&str> = head.iter().map(String::as_str).collect();
            let rows = arr.rows().iter().enumerate().map(|(i, r)| {
                std::iter::once((i + 1).to_string())
                    .chain(r.iter().map(u8::to_string))
                    .collect::<Vec<_>>()
            });
            s = crate::render::csv::document(&head, rows);
        }
        ArrayFormat::Json => {
            let v = json!({
                "name": arr.name(),
                "runs": arr.runs(),
                "levels": arr.levels(),
                "rows": arr.rows(),
            });
            let _ = writeln!(s, "{}", pretty(&v)?);
        }
    }
    Ok(s)
}

fn pretty(v: &Value) -> Result<String, (i32, String)> {
    serde_json::to_string_pretty(v).map_err(|e| invalid(format!("cannot encode JSON: {e}")))
}

fn parse_delimiter(s: &str) -> Result<u8, (i32, String)> {
    match s {
        "," | "comma" => Ok(b','),
        ";" | "semicolon" => Ok(b';'),
        "tab" | "\\t" | "\t" => Ok(b'\t'),
        "|" | "pipe" => Ok(b'|'),
        _ => Err(usage(format!(
            "--delimiter: `{s}` is not one of `,`, `;`, `tab`, `|`"
        ))),
    }
}

fn default_names(n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            if i < 26 {
                char::from(b'A' + i as u8).to_string()
            } else {
                format!("F{}", i + 1)
            }
        })
        .collect()
}

/// Everything computed for one response.
pub struct ResponseReport {
    /// Response name.
    pub name: String,
    /// SN per run, dB.
    pub sn: Vec<f64>,
    /// Mean per run.
    pub means: Vec<f64>,
    /// Response table of the SN.
    pub sn_table: ResponseTable,
    /// Response table of the means.
    pub mean_table: ResponseTable,
    /// ANOVA of the SN.
    pub anova: Anova,
    /// SN constant over the runs: no effects, no optimum.
    pub no_variation: bool,
    /// Factor names the prediction uses (the unpooled ones).
    pub used: Vec<String>,
    /// At the optimum (max SN) combination.
    pub optimum: Prediction,
    /// At `--predict`.
    pub requested: Option<Prediction>,
}

/// The options checked and turned into the library's terms.
struct Plan {
    arr: OrthogonalArray,
    names: Vec<String>,
    design: Design,
    pooling: Pooling,
    requested: Option<Vec<u8>>,
}

fn plan(a: &AnalyzeArgs) -> Result<Plan, (i32, String)> {
    let arr = load_array(&a.array)?;
    if !(a.alpha > 0.0 && a.alpha < 1.0) {
        return Err(usage(format!(
            "--alpha must lie in (0, 1), got {}",
            a.alpha
        )));
    }
    if a.confirm_runs == 0 {
        return Err(usage("--confirm-runs must be at least 1".into()));
    }
    let names = if a.factors.is_empty() {
        default_names(arr.columns())
    } else {
        a.factors.clone()
    };
    if names.len() > arr.columns() {
        return Err(usage(format!(
            "{} factors given but {} has {} columns",
            names.len(),
            arr.name(),
            arr.columns()
        )));
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let design = Design::new(arr.clone(), &refs).map_err(|e| usage(e.to_string()))?;
    if let Some(p) = a.pool.iter().find(|p| !names.contains(p)) {
        return Err(usage(format!(
            "--pool: unknown factor `{p}` (factors: {})",
            names.join(", ")
        )));
    }
    let pooling = match a.pool_below {
        Some(x) if !(x.is_finite() && (0.0..=100.0).contains(&x)) => {
            return Err(usage(format!(
                "--pool-below must be a percentage of the total SS in [0, 100], got {x}"
            )));
        }
        Some(x) => Pooling::BelowPercent(x),
        None if a.pool.is_empty() => Pooling::None,
        None => Pooling::Factors(a.pool.clone()),
    };
    let requested = a
        .predict
        .as_deref()
        .map(|t| design.parse_combination(t))
        .transpose()
        .map_err(|e| match e {
            TaguchiError::InvalidArgument(m) => usage(format!("--predict {m}")),
            e => usage(format!("--predict: {e}")),
        })?;
    Ok(Plan {
        arr,
        names,
        design,
        pooling,
        requested,
    })
}

/// Reads the worksheet; returns it and the separator used.
fn read_worksheet(a: &AnalyzeArgs, design: &Design) -> Result<(Worksheet, u8), (i32, String)> {
    let delimiter = a.delimiter.as_deref().map(parse_delimiter).transpose()?;
    let text = std::fs::read_to_string(&a.data)
        .map_err(|e| invalid(format!("{}: cannot read: {e}", a.data.display())))?;
    let (sheet, delim) = parse_sheet(&text, &a.data, delimiter).map_err(invalid)?;
    let ws = worksheet::read(design, &sheet, &a.responses).map_err(|e| {
        let code = if matches!(&e, TaguchiError::Worksheet { message, .. } if message.starts_with("no response column") || message.ends_with("is a factor, not a response"))
        {
            EXIT_USAGE
        } else {
            EXIT_INVALID
        };
        let mut msg = sheet_message(&a.data, &e);
        if delim == b',' && msg.contains("expected") && msg.contains("fields") {
            msg.push_str(" (a decimal comma splits a number in two: with decimal commas use `;` between fields and `.` in numbers)");
        }
        (code, msg)
    })?;
    Ok((ws, delim))
}

/// One response analysed by the library, with the predictions asked for.
fn response_report(
    a: &AnalyzeArgs,
    p: &Plan,
    name: &str,
    values: &[Vec<f64>],
) -> Result<ResponseReport, (i32, String)> {
    let file = a.data.display();
    let ctx = |e: TaguchiError| invalid(format!("{file}: response `{name}`: {e}"));
    let r =
        ResponseAnalysis::compute(&p.design, values, a.sn.kind(), &p.pooling).map_err(
            |e| match e {
                // What the ANOVA rejects of the options (pooling, a design
                // with more degrees of freedom than runs) is a usage error; the
                // rest are the data's.
                TaguchiError::UnknownFactor(_) | TaguchiError::InvalidArgument(_) => {
                    usage(e.to_string())
                }
                TaguchiError::Shape(ref m) if m.starts_with("factors use") => usage(e.to_string()),
                e => ctx(e),
            },
        )?;
    let optimum = r
        .predict(&p.design, &r.optimum_levels(), a.alpha, a.confirm_runs)
        .map_err(ctx)?;
    let requested = p
        .requested
        .as_deref()
        .map(|c| r.predict(&p.design, c, a.alpha, a.confirm_runs))
        .transpose()
        .map_err(ctx)?;
    Ok(ResponseReport {
        name: name.to_string(),
        no_variation: r.no_variation(),
        used: r.used.iter().map(|&i| p.names[i].clone()).collect(),
        sn: r.sn,
        means: r.means,
        sn_table: r.sn_table,
        mean_table: r.mean_table,
        anova: r.anova,
        optimum,
        requested,
    })
}

fn analyze_cmd(a: &AnalyzeArgs) -> CmdResult {
    let p = plan(a)?;
    let (ws, delim) = read_worksheet(a, &p.design)?;
    let reports = ws
        .responses
        .iter()
        .zip(&ws.values)
        .map(|(name, values)| response_report(a, &p, name, values))
        .collect::<Result<Vec<_>, _>>()?;
    match a.format {
        AnalyzeFormat::Text => Ok(render_text(a, &p.arr, &ws, delim, &reports)),
        AnalyzeFormat::Json => pretty(&render_json(a, &p.arr, &ws, &reports)),
        AnalyzeFormat::Svg => Ok(render_svg(a, &p.arr, &reports)),
    }
}

#[cfg(test)]
mod tests;

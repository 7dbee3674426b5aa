//! `trike taguchi analyze` reports as text, JSON and a main-effects SVG.

use crate::cmd_taguchi::{AnalyzeArgs, ResponseReport};
use crate::plot::{EffectsPanel, EffectsRow, effects_plot};
use crate::sheet::delimiter_name;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use trike_taguchi::analysis::ResponseTable;
use trike_taguchi::anova::{ConfidenceInterval, ErrorEstimate};
use trike_taguchi::array::OrthogonalArray;
use trike_taguchi::experiment::Prediction;
use trike_taguchi::worksheet::{RunMapping, Worksheet};

fn table_text(s: &mut String, title: &str, t: &ResponseTable) {
    let _ = writeln!(s, "{title}");
    let width = 12;
    let _ = write!(s, "{:<8}", "Level");
    for f in &t.factors {
        let _ = write!(s, "{:>width$}", f.name);
    }
    let _ = writeln!(s);
    let maxl = t
        .factors
        .iter()
        .map(|f| f.level_means.len())
        .max()
        .unwrap_or(0);
    for l in 0..maxl {
        let _ = write!(s, "{:<8}", l + 1);
        for f in &t.factors {
            match f.level_means.get(l) {
                Some(m) => {
                    let _ = write!(s, "{m:>width$.5}");
                }
                None => {
                    let _ = write!(s, "{:>width$}", "");
                }
            }
        }
        let _ = writeln!(s);
    }
    let _ = write!(s, "{:<8}", "Delta");
    for f in &t.factors {
        let _ = write!(s, "{:>width$.5}", f.delta);
    }
    let _ = writeln!(s);
    let _ = write!(s, "{:<8}", "Rank");
    for f in &t.factors {
        let _ = write!(s, "{:>width$}", f.rank);
    }
    let _ = writeln!(s);
}

fn opt_num(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.prec$}"))
}

fn ci_text(c: Option<&ConfidenceInterval>, alpha: f64) -> String {
    c.map_or_else(
        || "no error estimate".to_string(),
        |c| {
            format!(
                "{:.0} % CI [{:.5}, {:.5}] (± {:.5}, n_eff = {:.4})",
                100.0 * (1.0 - alpha),
                c.lower(),
                c.upper(),
                c.half_width,
                c.n_eff
            )
        },
    )
}

fn mapping_text(ws: &Worksheet) -> String {
    match ws.mapping {
        RunMapping::StandardOrder => "rows are the runs in standard order".to_string(),
        RunMapping::RunColumn if ws.factor_columns.is_empty() => {
            "rows matched to runs by the `run` column".to_string()
        }
        RunMapping::RunColumn => format!(
            "rows matched to runs by the `run` column, factor columns {} checked against the array",
            ws.factor_columns.join(", ")
        ),
        RunMapping::FactorLevels => format!(
            "rows matched to runs by the factor columns {}",
            ws.factor_columns.join(", ")
        ),
    }
}

fn prediction_text(s: &mut String, p: &Prediction, a: &AnalyzeArgs) {
    let r = a.confirm_runs;
    let _ = writeln!(
        s,
        "Predicted SN:   {:.5} dB, {}",
        p.sn,
        ci_text(p.ci_sn.as_ref(), a.alpha)
    );
    let _ = writeln!(
        s,
        "Predicted mean: {:.5}, {}",
        p.mean,
        ci_text(p.ci_mean.as_ref(), a.alpha)
    );
    let _ = writeln!(
        s,
        "Confirmation ({r} run{}): SN {}; mean {}",
        if r == 1 { "" } else { "s" },
        ci_text(p.confirm_sn.as_ref(), a.alpha),
        ci_text(p.confirm_mean.as_ref(), a.alpha)
    );
}

/// The analysis as text: the worksheet mapping, per response the SN and
/// mean response tables, the ANOVA, the optimum and the predictions.
pub fn render_text(
    a: &AnalyzeArgs,
    arr: &OrthogonalArray,
    ws: &Worksheet,
    delim: u8,
    reports: &[ResponseReport],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Worksheet {}: separator {}, {}; {} row(s) per run; responses: {}{}",
        a.data.display(),
        delimiter_name(delim),
        mapping_text(ws),
        ws.rows_per_run,
        ws.responses.join(", "),
        if ws.ignored.is_empty() {
            String::new()
        } else {
            format!("; not analysed: {}", ws.ignored.join(", "))
        }
    );
    let _ = writeln!(s);
    for r in reports {
        let _ = writeln!(
            s,
            "== {} on {} — SN {} (dB) ==",
            r.name,
            arr.name(),
            a.sn.label()
        );
        let _ = writeln!(s, "{:<6}{:>14}{:>14}", "Run", "mean", "SN");
        for (i, (m, v)) in r.means.iter().zip(&r.sn).enumerate() {
            let _ = writeln!(s, "{:<6}{m:>14.5}{v:>14.5}", i + 1);
        }
        let _ = writeln!(s);
        if r.no_variation {
            let _ = writeln!(
                s,
                "No variation: every run has the same SN ratio ({:.5} dB). There are no effects to rank, no ANOVA and no optimum; every combination is predicted at that value.",
                r.anova.grand_mean
            );
            let _ = writeln!(s);
            continue;
        }
        table_text(&mut s, "Response table: mean SN ratio (dB)", &r.sn_table);
        let _ = writeln!(s);
        table_text(&mut s, "Response table: means", &r.mean_table);
        let _ = writeln!(s);
        anova_text(&mut s, r);
        predictions_text(&mut s, r, a);
        let _ = writeln!(s);
    }
    s
}

/// The ANOVA table of the SN ratio.
fn anova_text(s: &mut String, r: &ResponseReport) {
    let _ = writeln!(s, "ANOVA of the SN ratio");
    let _ = writeln!(
        s,
        "{:<10}{:>5}{:>14}{:>14}{:>10}{:>10}{:>14}{:>9}",
        "Source", "DoF", "SS", "Variance", "F", "p", "Pure SS", "rho %"
    );
    for row in &r.anova.rows {
        let name = if row.pooled {
            format!("({})", row.name)
        } else {
            row.name.clone()
        };
        let _ = writeln!(
            s,
            "{:<10}{:>5}{:>14.5}{:>14.5}{:>10}{:>10}{:>14}{:>9.2}",
            name,
            row.dof,
            row.ss,
            row.variance,
            opt_num(row.f, 3),
            opt_num(row.p, 4),
            opt_num(row.pure_ss, 5),
            row.percent
        );
    }
    match r.anova.error {
        ErrorEstimate::None => {
            let _ = writeln!(
                s,
                "{:<10}{:>5}  no error estimate (saturated design; use --pool)",
                "Error", 0
            );
        }
        ErrorEstimate::Estimate { ss, dof, variance } => {
            let _ = writeln!(
                s,
                "{:<10}{:>5}{:>14.5}{:>14.5}{:>10}{:>10}{:>14}{:>9.2}",
                "Error",
                dof,
                ss,
                variance,
                "",
                "",
                opt_num(r.anova.error_pure_ss, 5),
                r.anova.error_percent
            );
        }
    }
    let _ = writeln!(
        s,
        "{:<10}{:>5}{:>14.5}",
        "Total", r.anova.total_dof, r.anova.total_ss
    );
    let _ = writeln!(s);
}

/// The optimum and the predictions asked for, with their intervals.
fn predictions_text(s: &mut String, r: &ResponseReport, a: &AnalyzeArgs) {
    let run_text = |run: Option<usize>| {
        run.map_or_else(
            || "not a run of the array".to_string(),
            |i| format!("run {} of the array", i + 1),
        )
    };
    if r.used.is_empty() {
        let _ = writeln!(
            s,
            "No optimum: every factor is pooled into the error, so the model predicts the grand mean at any combination (no setting is shown to be better than another)."
        );
    } else {
        let _ = writeln!(
            s,
            "Optimum (max SN): {} ({})",
            r.optimum.label,
            run_text(r.optimum.run)
        );
    }
    let _ = writeln!(
        s,
        "Prediction uses: {} (pooled factors stay at the grand mean)",
        if r.used.is_empty() {
            "- (the grand mean)".to_string()
        } else {
            r.used.join(", ")
        }
    );
    prediction_text(s, &r.optimum, a);
    if let Some(p) = &r.requested {
        let _ = writeln!(s);
        let _ = writeln!(s, "Prediction at {} ({})", p.label, run_text(p.run));
        if let Some(run) = p.run {
            let _ = writeln!(
                s,
                "Observed at run {}: SN {:.5} dB, mean {:.5}",
                run + 1,
                r.sn[run],
                r.means[run]
            );
        }
        prediction_text(s, p, a);
    }
}

fn table_json(t: &ResponseTable) -> Value {
    let factors: Vec<Value> = t
        .factors
        .iter()
        .map(|f| {
            json!({
                "name": f.name,
                "column": f.column,
                "level_means": f.level_means,
                "delta": f.delta,
                "rank": f.rank,
            })
        })
        .collect();
    json!({ "grand_mean": t.grand_mean, "factors": factors })
}

fn ci_json(c: Option<&ConfidenceInterval>) -> Value {
    c.map_or(Value::Null, |c| {
        json!({
            "lower": c.lower(),
            "upper": c.upper(),
            "half_width": c.half_width,
            "n_eff": c.n_eff,
            "confirmation_runs": c.confirmation_runs,
        })
    })
}

fn prediction_json(p: &Prediction) -> Value {
    let pair = |c: Option<&ConfidenceInterval>| c.map(|c| json!([c.lower(), c.upper()]));
    json!({
        "levels": p.combination,
        "label": p.label,
        "run": p.run.map(|i| i + 1),
        "predicted_sn": p.sn,
        "predicted_mean": p.mean,
        "ci_sn": pair(p.ci_sn.as_ref()),
        "ci_mean": pair(p.ci_mean.as_ref()),
        "interval_sn": ci_json(p.ci_sn.as_ref()),
        "interval_mean": ci_json(p.ci_mean.as_ref()),
        "confirmation_sn": ci_json(p.confirm_sn.as_ref()),
        "confirmation_mean": ci_json(p.confirm_mean.as_ref()),
    })
}

/// The analysis as one JSON document.
pub fn render_json(
    a: &AnalyzeArgs,
    arr: &OrthogonalArray,
    ws: &Worksheet,
    reports: &[ResponseReport],
) -> Value {
    let mut responses = BTreeMap::new();
    for r in reports {
        let rows: Vec<Value> = r
            .anova
            .rows
            .iter()
            .map(|row| {
                json!({
                    "source": row.name,
                    "dof": row.dof,
                    "ss": row.ss,
                    "variance": row.variance,
                    "f": row.f,
                    "p": row.p,
                    "pure_ss": row.pure_ss,
                    "percent": row.percent,
                    "pooled": row.pooled,
                })
            })
            .collect();
        let error = match r.anova.error {
            ErrorEstimate::None => Value::Null,
            ErrorEstimate::Estimate { ss, dof, variance } => json!({
                "ss": ss, "dof": dof, "variance": variance,
                "pure_ss": r.anova.error_pure_ss, "percent": r.anova.error_percent,
            }),
        };
        let mut optimum = prediction_json(&r.optimum);
        optimum["prediction_factors"] = json!(r.used);
        if r.used.is_empty() || r.no_variation {
            // No factor is in the model: the "optimum" is the grand mean.
            optimum["label"] = Value::Null;
            optimum["levels"] = Value::Null;
            optimum["run"] = Value::Null;
        }
        responses.insert(
            r.name.clone(),
            json!({
                "sn": r.sn,
                "means": r.means,
                "no_variation": r.no_variation,
                "all_pooled": r.used.is_empty(),
                "sn_table": table_json(&r.sn_table),
                "mean_table": table_json(&r.mean_table),
                "anova": {
                    "rows": rows,
                    "error": error,
                    "total_ss": r.anova.total_ss,
                    "total_dof": r.anova.total_dof,
                },
                "optimum": optimum,
                "prediction": r.requested.as_ref().map(prediction_json),
            }),
        );
    }
    let order: Vec<&str> = reports.iter().map(|r| r.name.as_str()).collect();
    let mapping = match ws.mapping {
        RunMapping::StandardOrder => "standard_order",
        RunMapping::RunColumn => "run_column",
        RunMapping::FactorLevels => "factor_levels",
    };
    json!({
        "array": arr.name(),
        "sn": a.sn.label(),
        "alpha": a.alpha,
        "confirmation_runs": a.confirm_runs,
        "worksheet": {
            "mapping": mapping,
            "factor_columns": ws.factor_columns,
            "rows_per_run": ws.rows_per_run,
            "ignored": ws.ignored,
        },
        "response_order": order,
        "responses": responses,
    })
}

/// Main-effects plot: for each response a row of panels, one per factor,
/// mean SN against level on a y scale shared by the row.
pub fn render_svg(a: &AnalyzeArgs, arr: &OrthogonalArray, reports: &[ResponseReport]) -> String {
    let rows: Vec<EffectsRow> = reports
        .iter()
        .map(|r| EffectsRow {
            name: r.name.clone(),
            panels: r
                .sn_table
                .factors
                .iter()
                .map(|f| EffectsPanel {
                    label: format!("{} (rank {})", f.name, f.rank),
                    level_means: f.level_means.clone(),
                })
                .collect(),
            reference: r.sn_table.grand_mean,
        })
        .collect();
    effects_plot(
        &format!("Main effects: mean SN ({}) on {}", a.sn.label(), arr.name()),
        &rows,
    )
}

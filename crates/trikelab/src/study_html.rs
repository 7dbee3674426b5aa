//! The study report as one self-contained HTML file (inline SVG, no
//! scripts, no external assets): the study's definition, the trial table
//! (the paper's Table 7), response tables with main-effects plots
//! (Table 8), ANOVA, the optimum and its confirmation, the chosen design's
//! hardpoint changes against the base, and each route response's steering
//! torque and roll of the base against the optimum.

use crate::plot::{Series, line_plot};
use crate::study::{Study, StudyReport, Trial, mean};
use std::fmt::Write as _;
use std::path::Path;

/// A route response's base and optimum time histories at one speed:
/// name, km/h, and (time s, torque N·m, roll deg) of each.
pub type History = (String, f64, Vec<(f64, f64, f64)>, Vec<(f64, f64, f64)>);

use crate::render::xml_escape as esc;

/// Hardpoints (`section.name`, left-side definitions) whose position
/// differs between two vehicle files: base and new, mm.
pub fn hardpoint_changes(base: &str, new: &str) -> Vec<(String, [f64; 3], [f64; 3])> {
    let parse = |t: &str| t.parse::<toml::Table>().ok();
    let (Some(a), Some(b)) = (parse(base), parse(new)) else {
        return Vec::new();
    };
    let point = |v: &toml::Value| -> Option<[f64; 3]> {
        let arr = match v {
            toml::Value::Array(a) => a,
            toml::Value::Table(t) => t.get("xyz")?.as_array()?,
            _ => return None,
        };
        let n = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        Some([n(arr.first()?)?, n(arr.get(1)?)?, n(arr.get(2)?)?])
    };
    let mut out = Vec::new();
    for sec in ["front", "rear"] {
        let (Some(ha), Some(hb)) = (
            a.get(sec)
                .and_then(|s| s.get("hardpoints"))
                .and_then(|h| h.as_table()),
            b.get(sec)
                .and_then(|s| s.get("hardpoints"))
                .and_then(|h| h.as_table()),
        ) else {
            continue;
        };
        for (name, va) in ha {
            if let (Some(pa), Some(pb)) = (point(va), hb.get(name).and_then(point))
                && pa.iter().zip(&pb).any(|(x, y)| (x - y).abs() > 1e-9)
            {
                out.push((format!("{sec}.{name}"), pa, pb));
            }
        }
    }
    out
}

/// Renders the report. `histories`: per route response, the base's and
/// the optimum's (time, torque, roll) at one speed, with that speed.
pub fn render(
    study: &Study,
    r: &StudyReport,
    changes: &[(String, [f64; 3], [f64; 3])],
    histories: &[History],
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>\
body{{font-family:sans-serif;margin:2em;max-width:1100px}}table{{border-collapse:collapse;margin:0.5em 0 1.5em}}\
td,th{{border:1px solid #bbb;padding:2px 8px;text-align:right}}th{{background:#eee}}td.l,th.l{{text-align:left}}\
tr.ok td{{font-weight:bold}}.bad{{color:#b00}}.good{{color:#070}}</style></head><body>\n",
        esc(&r.study)
    );
    let _ = writeln!(h, "<h1>Study {}</h1>", esc(&r.study));
    let _ = writeln!(
        h,
        "<p>{}</p><p>Base vehicle <code>{}</code>, array {}, {} trials, files hash <code>{}</code>.</p>",
        esc(&study.spec.description),
        esc(&study.vehicle_file.display().to_string()),
        esc(&r.array),
        r.trials.len(),
        esc(&r.hash)
    );
    // Definition.
    h.push_str("<h2>Control factors</h2><table><tr><th class=\"l\">factor</th><th class=\"l\">what</th><th class=\"l\">edit</th>");
    let nl = study
        .spec
        .factors
        .iter()
        .map(|f| f.levels.len())
        .max()
        .unwrap_or(0);
    for k in 1..=nl {
        let _ = write!(h, "<th>level {k}</th>");
    }
    h.push_str("</tr>\n");
    for f in &study.spec.factors {
        let e = &f.edit;
        let what = match e.kind.as_str() {
            "move" => format!(
                "move {} along {:?}, mm",
                e.hardpoints.join(", "),
                e.direction.unwrap_or_default()
            ),
            "rotate" => format!(
                "rotate {} about {:?} through {}, deg",
                e.hardpoints.join(", "),
                e.axis.unwrap_or_default(),
                e.about.clone().unwrap_or_default()
            ),
            _ => format!("set {}", e.key.clone().unwrap_or_default()),
        };
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td>",
            esc(&f.name),
            esc(&f.label),
            esc(&what)
        );
        for l in &f.levels {
            let _ = write!(h, "<td>{l}</td>");
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table><h2>Responses and requirements</h2><table><tr><th class=\"l\">response</th><th class=\"l\">kind</th><th class=\"l\">quantity</th><th class=\"l\">over speeds</th><th class=\"l\">SN</th></tr>\n");
    for x in &study.spec.responses {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}-the-better</td></tr>",
            esc(&x.name),
            esc(&x.kind),
            x.route.as_ref().map_or(String::new(), |p| format!(
                " ({})",
                esc(&p.display().to_string())
            )),
            esc(&x.quantity),
            esc(x.aggregate.as_deref().unwrap_or("mean")),
            esc(&x.sn)
        );
    }
    h.push_str("</table>\n<ul>");
    for c in &study.spec.constraints {
        let _ = write!(
            h,
            "<li>{}{}{}</li>",
            esc(&c.response),
            c.min.map_or(String::new(), |m| format!(" ≥ {m}")),
            c.max.map_or(String::new(), |m| format!(" ≤ {m}"))
        );
    }
    h.push_str("</ul>\n");
    // Trials.
    h.push_str("<h2>Trials</h2><p>Rows in bold meet every requirement.</p><table><tr><th>trial</th><th class=\"l\">levels</th>");
    for a in &r.responses {
        let _ = write!(h, "<th>{}</th><th>SN, dB</th>", esc(&a.name));
    }
    h.push_str("</tr>\n");
    for (i, t) in r.trials.iter().enumerate() {
        let ok = r.feasible.iter().any(|f| f.0 == t.trial);
        let _ = write!(
            h,
            "<tr{}><td>{}</td><td class=\"l\">{}</td>",
            if ok { " class=\"ok\"" } else { "" },
            t.trial,
            esc(&t.label)
        );
        for a in &r.responses {
            let _ = write!(h, "<td>{:.4}</td><td>{:.4}</td>", a.means[i], a.sn_db[i]);
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    // Per response.
    for a in &r.responses {
        let _ = writeln!(
            h,
            "<h2>Response {}: SN ratio per factor level</h2>",
            esc(&a.name)
        );
        h.push_str("<table><tr><th class=\"l\">factor</th>");
        let nl = a.sn_table.first().map_or(0, |x| x.1.len());
        for k in 1..=nl {
            let _ = write!(h, "<th>level {k}</th>");
        }
        h.push_str("<th>Δ</th><th>rank</th><th>SS</th><th>%</th></tr>\n");
        for (k, (f, lv, d, rank)) in a.sn_table.iter().enumerate() {
            let _ = write!(h, "<tr><td class=\"l\">{}</td>", esc(f));
            for x in lv {
                let _ = write!(h, "<td>{x:.4}</td>");
            }
            let (ss, pct, pooled) = a
                .anova
                .get(k)
                .map_or((f64::NAN, f64::NAN, false), |x| (x.2, x.3, x.4));
            let _ = writeln!(
                h,
                "<td>{d:.4}</td><td>{rank}</td><td>{ss:.5}</td><td>{pct:.2}{}</td></tr>",
                if pooled { " (pooled)" } else { "" }
            );
        }
        h.push_str("</table>");
        let _ = writeln!(
            h,
            "<p>{}. Best levels for {}: <b>{}</b>.</p>",
            match a.error {
                Some((dof, var)) => format!("Error term: {dof} dof, variance {var:.5}"),
                None => "Saturated design with nothing pooled: no error term, no F tests".into(),
            },
            esc(&a.name),
            esc(&a.best)
        );
        let series: Vec<Series> = a
            .sn_table
            .iter()
            .map(|(f, lv, _, _)| Series {
                name: f.clone(),
                points: lv
                    .iter()
                    .enumerate()
                    .map(|(k, y)| ((k + 1) as f64, *y))
                    .collect(),
                dashed: false,
            })
            .collect();
        h.push_str(&line_plot(
            &format!("main effects on the SN ratio of {}", a.name),
            "level",
            "SN ratio, dB",
            &series,
        ));
        h.push('\n');
    }
    // Optimum.
    let _ = writeln!(
        h,
        "<h2>Optimum and confirmation</h2><p>Optimum of {} (largest SN): <b>{}</b>.</p><table><tr><th class=\"l\">response</th><th>predicted SN, dB</th><th>± 95 %</th><th>predicted mean</th><th>confirmed mean</th></tr>",
        esc(&r.objective),
        esc(&r.optimum)
    );
    for (n, sn, m, hw) in &r.predicted {
        let conf = r
            .confirmation
            .as_ref()
            .and_then(|c: &Trial| c.responses.get(n))
            .map_or("—".to_string(), |v| format!("{:.4}", mean(v)));
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{sn:.4}</td><td>{}</td><td>{m:.4}</td><td>{conf}</td></tr>",
            esc(n),
            hw.map_or("—".into(), |x| format!("{x:.4}"))
        );
    }
    h.push_str("</table><ul>");
    for c in &r.constraints {
        let cls = if c.contains("NOT met") { "bad" } else { "good" };
        let _ = write!(h, "<li class=\"{cls}\">{}</li>", esc(c));
    }
    h.push_str("</ul>");
    if let Some(c) = &r.confirmation
        && let Some(e) = &c.error
    {
        let _ = write!(
            h,
            "<p class=\"bad\">The confirmation trial failed: {}</p>",
            esc(e)
        );
    }
    if r.feasible.is_empty() {
        h.push_str("<p>No trial meets every requirement.</p>");
    } else {
        let _ = write!(
            h,
            "<p>Trials meeting every requirement, best {} SN first: {}.</p>",
            esc(&r.objective),
            esc(&r.feasible_summary(5))
        );
    }
    // Hardpoint changes.
    let _ = writeln!(
        h,
        "<h2>Hardpoints of the optimum {} against the base</h2>",
        esc(&r.optimum)
    );
    if changes.is_empty() {
        h.push_str("<p>None changed.</p>");
    } else {
        h.push_str("<table><tr><th class=\"l\">hardpoint</th><th>base x, y, z (mm)</th><th>optimum x, y, z (mm)</th><th>change (mm)</th></tr>\n");
        for (n, a, b) in changes {
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{}</td><td>{:.3}, {:.3}, {:.3}</td><td>{:.3}, {:.3}, {:.3}</td><td>{:+.3}, {:+.3}, {:+.3}</td></tr>",
                esc(n),
                a[0],
                a[1],
                a[2],
                b[0],
                b[1],
                b[2],
                b[0] - a[0],
                b[1] - a[1],
                b[2] - a[2]
            );
        }
        h.push_str("</table>\n");
    }
    for (name, kmh, base, opt) in histories {
        let _ = writeln!(
            h,
            "<h2>Response {}: base against optimum at {kmh:.0} km/h</h2>",
            esc(name)
        );
        let s = vec![
            Series {
                name: "base: steering torque, N·m".into(),
                points: base.iter().map(|x| (x.0, x.1)).collect(),
                dashed: false,
            },
            Series {
                name: "optimum: steering torque, N·m".into(),
                points: opt.iter().map(|x| (x.0, x.1)).collect(),
                dashed: false,
            },
            Series {
                name: "base: roll, deg".into(),
                points: base.iter().map(|x| (x.0, x.2)).collect(),
                dashed: true,
            },
            Series {
                name: "optimum: roll, deg".into(),
                points: opt.iter().map(|x| (x.0, x.2)).collect(),
                dashed: true,
            },
        ];
        h.push_str(&line_plot(
            &format!("{name} at {kmh:.0} km/h"),
            "time, s",
            "torque (N·m), roll (deg)",
            &s,
        ));
        h.push('\n');
    }
    h.push_str("</body></html>\n");
    h
}

/// Each route response's base and optimum time histories at the middle of
/// its speeds (`(time, torque, roll°)`), from the trial files of `dir`.
pub fn histories(study: &Study, r: &StudyReport, dir: &Path) -> Vec<History> {
    let mut out = Vec::new();
    let sdir = study.file.parent().unwrap_or(Path::new("."));
    let opt_text = study.effective_toml(&r.optimum_levels);
    for resp in study.spec.responses.iter().filter(|x| x.kind == "route") {
        let Some(route) = &resp.route else { continue };
        let rf_path = sdir.join(route);
        let Ok(rf) = crate::routes::read_route(&rf_path) else {
            continue;
        };
        let speeds: Vec<f64> = resp
            .speeds_kmh
            .clone()
            .unwrap_or_else(|| rf.speeds_kmh.clone());
        let Some(&kmh) = speeds.get(speeds.len() / 2) else {
            continue;
        };
        let run = |text: &str, path: &Path| -> Option<Vec<(f64, f64, f64)>> {
            let v = crate::Vehicle::parse_str(text, path).ok()?;
            let veh = v.route_vehicle().ok()?;
            let st = crate::routes::setup(&rf_path, &rf, crate::routes::vehicle_width_m(&veh.spec))
                .ok()?;
            let mut runs = v.drive(&st, &[kmh / 3.6], 1).ok()?;
            let run = runs.pop()?.ok()?;
            Some(
                run.samples
                    .iter()
                    .map(|s| (s.t_s, s.steer_torque_nm, s.roll_rad.to_degrees()))
                    .collect(),
            )
        };
        let opt_path = dir
            .join("trials")
            .join(format!("optimum_{}.toml", r.optimum));
        // The base and the optimum side by side, one thread each.
        let (base, opt) = rayon::join(
            || run(&study.vehicle_text, &study.vehicle_file),
            || opt_text.as_ref().ok().and_then(|t| run(t, &opt_path)),
        );
        if let (Some(b), Some(o)) = (base, opt) {
            out.push((resp.name.clone(), kmh, b, o));
        }
    }
    out
}

//! Tests of `trike taguchi` (end to end through the CLI) and of the worksheet layer.

#![allow(clippy::unwrap_used, clippy::expect_used)]
use super::*;
use crate::sheet::detect_delimiter;
use std::path::{Path, PathBuf};

const TABLE7: &str = "\
# Table 7 of the paper: steering torque (N·m) and turning radius (cm)
run,torque,radius
1,158.29,195
2,126.33,252
3,106.65,294.8
4,77.49,343
5,121.98,249
6,108.56,275.6
7,85.24,358.7
8,77.04,375
9,102.38,305.4
10,86.15,377
11,94.06,344
12,83.99,400
13,94.92,339
14,87.98,375
15,81.09,398.7
16,79.8,410.9
";

fn trike(args: &[&str]) -> (i32, String, String) {
    crate::cli::run_args(args)
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trike-taguchi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Table 7 kept as a Minitab-style worksheet,
/// `run,A,B,C,D,E,torque,radius`, rows in `order` (0-based runs).
fn table7_worksheet(order: &[usize], sep: &str, with_run: bool) -> String {
    let arr = OrthogonalArray::by_name("L16(4^5)").unwrap();
    let data: Vec<Vec<&str>> = TABLE7
        .lines()
        .skip(2)
        .map(|l| l.split(',').skip(1).collect())
        .collect();
    let mut s = String::new();
    let head = ["A", "B", "C", "D", "E", "torque", "radius"].join(sep);
    if with_run {
        let _ = writeln!(s, "run{sep}{head}");
    } else {
        let _ = writeln!(s, "{head}");
    }
    for &r in order {
        let lv: Vec<String> = arr.rows()[r].iter().map(u8::to_string).collect();
        if with_run {
            let _ = write!(s, "{}{sep}", r + 1);
        }
        let _ = writeln!(s, "{}{sep}{}", lv.join(sep), data[r].join(sep));
    }
    s
}

const SHUFFLE: [usize; 16] = [11, 3, 14, 0, 7, 9, 2, 15, 5, 12, 1, 8, 13, 4, 10, 6];

fn analyze(path: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "taguchi",
        "analyze",
        "--array",
        "L16(4^5)",
        "--data",
        path.to_str().unwrap(),
        "--sn",
        "smaller",
    ];
    args.extend_from_slice(extra);
    trike(&args)
}

#[test]
fn array_csv_and_json() {
    let (code, out, _) = trike(&["taguchi", "array", "L16(4^5)"]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "run,1,2,3,4,5");
    assert_eq!(lines[6], "6,2,2,1,4,3"); // A2B2C1D4E3
    assert_eq!(lines.len(), 17);
    let (code, out, _) = trike(&["taguchi", "array", "L18(2^1 3^7)", "--format", "json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["name"], "L18(2^1 3^7)");
    assert_eq!(v["rows"].as_array().unwrap().len(), 18);
    let (code, _, err) = trike(&["taguchi", "array", "L7"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("unknown orthogonal array"), "{err}");
}

#[test]
fn issue_19_new_arrays_and_strict_names_on_the_command_line() {
    for (name, runs, cols) in [
        ("L18(6^1 3^6)", 18, 7),
        ("L8(4^1 2^4)", 8, 5),
        ("L32(2^1 4^9)", 32, 10),
        ("L36(2^11 3^12)", 36, 23),
        ("L50(2^1 5^11)", 50, 12),
        ("L54(2^1 3^25)", 54, 26),
    ] {
        let (code, out, err) = trike(&["taguchi", "array", name]);
        assert_eq!(code, 0, "{name}: {err}");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), runs + 1, "{name}");
        assert_eq!(lines[1].split(',').count(), cols + 1, "{name}");
    }
    let (code, _, err) = trike(&["taguchi", "array", "L16(4^5)x"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("cannot read array name"), "{err}");
    let (code, _, err) = trike(&["taguchi", "array", "L16"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(
        err.contains("`L16` is ambiguous") && err.contains("L16(2^15), L16(4^5)"),
        "{err}"
    );
}

#[test]
fn analyze_table7_text_and_json() {
    let p = temp("table7.csv", TABLE7);
    let (code, out, err) = analyze(&p, &["--pool", "D,E"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("Optimum (max SN): A4B4C4D4E4 (not a run of the array)"),
        "{out}"
    );
    assert!(out.contains("-41.09083"), "{out}");
    assert!(out.contains("(D)") && out.contains("(E)"));
    assert!(out.contains("Prediction uses: A, B, C"), "{out}");
    assert!(
        out.contains("Predicted SN:   -36.00378 dB, 95 % CI [-36.98213, -35.02544]"),
        "{out}"
    );
    assert!(out.contains("== radius on L16(4^5)"));
    assert!(
        out.contains("rows matched to runs by the `run` column"),
        "{out}"
    );
    let (code, out, _) = analyze(&p, &["--format", "json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    let t = &v["responses"]["torque"];
    assert_eq!(t["optimum"]["label"], "A4B4C4D4E4");
    assert!(t["anova"]["error"].is_null());
    assert!(t["optimum"]["ci_sn"].is_null());
    let ranks: Vec<u64> = t["sn_table"]["factors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["rank"].as_u64().unwrap())
        .collect();
    assert_eq!(ranks, vec![2, 1, 3, 4, 5]);
    let b1 = t["sn_table"]["factors"][1]["level_means"][0]
        .as_f64()
        .unwrap();
    assert!((b1 + 41.36657).abs() < 2e-5);
}

/// Issue 19: the worksheet `run,A,B,C,D,E,torque,radius` analyses two
/// responses, not seven, and gives the same analysis in any row order.
#[test]
fn issue_19_table7_worksheet_shuffled_gives_the_same_analysis() {
    let ordered: Vec<usize> = (0..16).collect();
    let reference = temp("t7.csv", TABLE7);
    let (_, want, _) = analyze(&reference, &["--format", "json", "--pool", "D,E"]);
    let want: Value = serde_json::from_str(&want).unwrap();
    for (name, order, with_run) in [
        ("ws_ordered.csv", &ordered[..], true),
        ("ws_shuffled.csv", &SHUFFLE[..], true),
        ("ws_shuffled_norun.csv", &SHUFFLE[..], false),
    ] {
        let p = temp(name, &table7_worksheet(order, ",", with_run));
        let (code, out, err) = analyze(&p, &["--format", "json", "--pool", "D,E"]);
        assert_eq!(code, 0, "{name}: {err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["response_order"], json!(["torque", "radius"]), "{name}");
        assert_eq!(v["responses"], want["responses"], "{name}");
        assert_eq!(
            v["worksheet"]["factor_columns"],
            json!(["A", "B", "C", "D", "E"])
        );
        let (_, text, _) = analyze(&p, &["--pool", "D,E"]);
        assert!(
            text.contains("Optimum (max SN): A4B4C4D4E4 (not a run of the array)"),
            "{text}"
        );
    }
    // --response picks one.
    let p = temp("ws_one.csv", &table7_worksheet(&SHUFFLE, ",", true));
    let (code, out, _) = analyze(&p, &["--response", "radius", "--format", "json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["response_order"], json!(["radius"]));
    let (code, _, err) = analyze(&p, &["--response", "Torque"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("no response column `Torque`"), "{err}");
}

#[test]
fn issue_19_contradicting_factor_columns_name_the_row() {
    // Rows shuffled but `run` renumbered 1, 2, …: the factor columns now
    // contradict the array. Before issue 19 this exited 0 with the
    // optimum A1B1C4D2E3.
    let text = table7_worksheet(&SHUFFLE, ",", false);
    let mut renumbered = String::new();
    for (i, l) in text.lines().enumerate() {
        if i == 0 {
            let _ = writeln!(renumbered, "run,{l}");
        } else {
            let _ = writeln!(renumbered, "{i},{l}");
        }
    }
    let p = temp("contradict.csv", &renumbered);
    let (code, out, err) = analyze(&p, &[]);
    assert_eq!(code, EXIT_INVALID, "{out}");
    assert!(
        err.contains("contradict.csv:2: column `A`:") && err.contains("run 1 of L16(4^5)"),
        "{err}"
    );
    // Without `run`: a combination the array does not have.
    let bad = table7_worksheet(&SHUFFLE, ",", false).replacen("\n3,4,2,1,3,", "\n3,4,2,1,4,", 1);
    assert_ne!(bad, table7_worksheet(&SHUFFLE, ",", false));
    let p = temp("notarun.csv", &bad);
    let (code, _, err) = analyze(&p, &[]);
    assert_eq!(code, EXIT_INVALID);
    assert!(
        err.contains("notarun.csv:2:") && err.contains("A3B4C2D1E4 is not a run of L16(4^5)"),
        "{err}"
    );
}

/// Confirmation intervals against a hand computation on Table 7 with D
/// and E pooled: n_eff = N / (1 + dof of A, B, C) = 16 / 10 = 1.6,
/// half width √(F(0.05; 1, 6) · V_e · (1/n_eff + 1/r)), F = 5.987378
/// (= t(0.025; 6)², t = 2.446912).
#[test]
fn issue_19_confirmation_interval_by_hand() {
    let p = temp("conf.csv", &table7_worksheet(&SHUFFLE, ",", true));
    let (code, out, err) = analyze(
        &p,
        &[
            "--pool",
            "D,E",
            "--predict",
            "A4B4C4D4E4",
            "--confirm-runs",
            "3",
            "--format",
            "json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let t = &v["responses"]["torque"];
    let ve = t["anova"]["error"]["variance"].as_f64().unwrap();
    assert_eq!(t["anova"]["error"]["dof"], 6);
    // The paper-level figure: SS_e = 1.5347 on 6 dof.
    assert!((ve * 6.0 - 1.5347).abs() < 1e-4, "{ve}");
    let f = 2.446_912_f64.powi(2);
    let pr = &t["prediction"];
    assert_eq!(pr["label"], "A4B4C4D4E4");
    assert!(pr["run"].is_null());
    let n_eff = pr["interval_sn"]["n_eff"].as_f64().unwrap();
    assert!((n_eff - 1.6).abs() < 1e-12);
    let half = pr["interval_sn"]["half_width"].as_f64().unwrap();
    assert!((half - (f * ve / 1.6).sqrt()).abs() < 1e-5, "{half}");
    assert!((half - 0.97835).abs() < 1e-4, "{half}");
    let conf = pr["confirmation_sn"]["half_width"].as_f64().unwrap();
    let by_hand = (f * ve * (1.0 / 1.6 + 1.0 / 3.0)).sqrt();
    assert!((conf - by_hand).abs() < 1e-5, "{conf} vs {by_hand}");
    assert_eq!(pr["confirmation_sn"]["confirmation_runs"], 3);
    // Prediction = ȳ + Σ (m_A4 − ȳ) over A, B, C, from the response table.
    let tab = &t["sn_table"];
    let g = tab["grand_mean"].as_f64().unwrap();
    let m = |k: usize| tab["factors"][k]["level_means"][3].as_f64().unwrap();
    let want = g + (m(0) - g) + (m(1) - g) + (m(2) - g);
    assert!((pr["predicted_sn"].as_f64().unwrap() - want).abs() < 1e-9);
    assert!((want + 36.00378).abs() < 1e-5);
    // The mean's interval: its own ANOVA (raw torque), same n_eff.
    let cm = &pr["confirmation_mean"];
    assert!((cm["n_eff"].as_f64().unwrap() - 1.6).abs() < 1e-12);
    // A combination that is a run: run 1, and its observation is shown.
    let (code, out, _) = analyze(&p, &["--pool", "D,E", "--predict", "A1B1C1D1E1"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("Prediction at A1B1C1D1E1 (run 1 of the array)"),
        "{out}"
    );
    assert!(out.contains("Observed at run 1: SN -43.98"), "{out}");
    assert!(out.contains("Confirmation (1 run): SN 95 % CI"), "{out}");
    // Bad combinations are usage errors.
    for bad in ["A4B4C4D4", "A5B4C4D4E4", "A4B4C4D4E4A1", "X1"] {
        let (code, _, err) = analyze(&p, &["--predict", bad]);
        assert_eq!(code, EXIT_USAGE, "{bad}");
        assert!(err.contains("--predict"), "{err}");
    }
}

#[test]
fn issue_19_file_dialects() {
    let want = temp("plain.csv", &table7_worksheet(&SHUFFLE, ",", true));
    let (_, want, _) = analyze(&want, &["--format", "json"]);
    let want: Value = serde_json::from_str(&want).unwrap();
    // BOM, CRLF, a comment line, quoted fields, semicolons (detected).
    let semi = table7_worksheet(&SHUFFLE, ";", true)
        .replacen("run;A", "\"run\";\"A\"", 1)
        .replace('\n', "\r\n");
    let text = format!("\u{feff}# kept in Minitab\r\n{semi}");
    let p = temp("dialect.csv", &text);
    let (code, out, err) = analyze(&p, &["--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["responses"], want["responses"]);
    let (_, text_out, _) = analyze(&p, &[]);
    assert!(text_out.contains("separator `;`"), "{text_out}");
    // The same with --delimiter, and a wrong --delimiter.
    let (code, _, _) = analyze(&p, &["--delimiter", ";"]);
    assert_eq!(code, 0);
    let (code, _, err) = analyze(&p, &["--delimiter", "x"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("--delimiter"), "{err}");
    // Decimal commas get a hint.
    let dc = table7_worksheet(&SHUFFLE, ";", true).replace("158.29", "158,29");
    let p = temp("comma.csv", &dc);
    let (code, _, err) = analyze(&p, &[]);
    assert_eq!(code, EXIT_INVALID);
    assert!(
        err.contains("decimal comma") && err.contains("`158.29`"),
        "{err}"
    );
    // Replicates as NAME_1, NAME_2.
    let p = temp("reps.csv", "run,y_1,y_2\n1,1,2\n2,2,3\n3,3,4.5\n4,4,4.2\n");
    let (code, out, err) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L4",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "nominal",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["response_order"], json!(["y"]));
    assert_eq!(v["responses"]["y"]["means"][2], 3.75);
}

#[test]
fn issue_19_pool_below_no_variation_and_all_pooled() {
    let p = temp("pb.csv", TABLE7);
    let (code, _, err) = analyze(&p, &["--pool-below", "-5"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("--pool-below must be a percentage"), "{err}");
    let (code, _, err) = analyze(&p, &["--pool-below", "150"]);
    assert_eq!(code, EXIT_USAGE, "{err}");
    let (code, out, err) = analyze(&p, &["--pool-below", "5", "--response", "torque"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(D)") && out.contains("(E)"), "{out}");
    // Everything pooled: the grand mean, no optimum.
    let (code, out, _) = analyze(&p, &["--pool", "A,B,C,D,E", "--response", "torque"]);
    assert_eq!(code, 0);
    assert!(out.contains("No optimum: every factor is pooled"), "{out}");
    assert!(!out.contains("Optimum (max SN)"), "{out}");
    assert!(out.contains("n_eff = 16"), "{out}");
    // Constant data.
    let flat: String = std::iter::once("y".to_string())
        .chain((0..16).map(|_| "5".to_string()))
        .collect::<Vec<_>>()
        .join("\n");
    let p = temp("flat.csv", &flat);
    let (code, out, err) = analyze(&p, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("No variation: every run has the same SN ratio"),
        "{out}"
    );
    assert!(!out.contains("rho %"), "{out}");
    let (_, out, _) = analyze(&p, &["--format", "json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["responses"]["y"]["no_variation"], true);
}

#[test]
fn svg_main_effects_plot() {
    let p = temp("svg.csv", TABLE7);
    let (code, out, err) = analyze(&p, &["--format", "svg"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("<svg") && out.trim_end().ends_with("</svg>"));
    // Two responses × five factors: one effect line and one grand-mean
    // line per panel.
    assert_eq!(out.matches("<polyline").count(), 20);
    assert_eq!(out.matches("stroke-dasharray=\"4 3\"").count(), 10);
    assert_eq!(out.matches("<circle").count(), 40);
    assert!(out.contains("B (rank 1)"));
}

#[test]
fn replicates_and_saturated_text() {
    let csv = "y,y\n1,2\n2,3\n3,4.5\n4,4.2\n";
    let p = temp("reps2.csv", csv);
    let (code, out, err) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L4",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "nominal",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("no error estimate"), "{out}");
}

#[test]
fn invalid_input_names_file_and_line() {
    let bad = TABLE7.replace("94.06", "abc");
    let p = temp("bad.csv", &bad);
    let (code, _, err) = analyze(&p, &["--response", "torque"]);
    assert_eq!(code, EXIT_INVALID);
    assert!(
        err.contains("bad.csv:13:") && err.contains("`abc`"),
        "{err}"
    );
    // Too few rows: with a `run` column, the first missing run is named.
    let short: String = TABLE7.lines().take(10).collect::<Vec<_>>().join("\n");
    let p = temp("short.csv", &short);
    let (code, _, err) = analyze(&p, &[]);
    assert_eq!(code, EXIT_INVALID);
    assert!(
        err.contains("run 9 (A3B1C3D4E2) of L16(4^5) has no row"),
        "{err}"
    );
    // … without one, the row count.
    let p = temp("short2.csv", "y\n1\n2\n3\n");
    let (code, _, err) = analyze(&p, &[]);
    assert_eq!(code, EXIT_INVALID);
    assert!(err.contains("16 runs"), "{err}");
    // Nominal-the-best with one observation per run is undefined.
    let p = temp("one.csv", "y\n1\n2\n3\n4\n");
    let (code, _, err) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L4",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "nominal",
    ]);
    assert_eq!(code, EXIT_INVALID);
    assert!(err.contains("run 1"), "{err}");
    // Missing file.
    let (code, _, err) = analyze(Path::new("/nonexistent/x.csv"), &[]);
    assert_eq!(code, EXIT_INVALID);
    assert!(err.contains("/nonexistent/x.csv"), "{err}");
    // Wrong field count, with the decimal-comma hint.
    let p = temp("fields.csv", "run,y\n1,1\n2,2,3\n3,1\n4,1\n");
    let (code, _, err) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L4",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "smaller",
    ]);
    assert_eq!(code, EXIT_INVALID);
    assert!(err.contains("fields.csv:3: expected 2 fields"), "{err}");
    assert!(err.contains("decimal comma"), "{err}");
    // A run number outside the array.
    let p = temp("runs.csv", "run,y\n1,1\n2,2\n5,3\n4,1\n");
    let (code, _, err) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L4",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "smaller",
    ]);
    assert_eq!(code, EXIT_INVALID);
    assert!(err.contains("runs.csv:4: column `run`:"), "{err}");
    let e = parse_sheet("", Path::new("h.csv"), None).unwrap_err();
    assert!(e.contains("h.csv: empty file"), "{e}");
}

#[test]
fn usage_errors() {
    let p = temp("u.csv", TABLE7);
    let (code, _, err) = analyze(&p, &["--pool", "Z"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("unknown factor `Z`"), "{err}");
    let (code, _, _) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L16(4^5)",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "best",
    ]);
    assert_eq!(code, EXIT_USAGE);
    let (code, _, _) = trike(&[
        "taguchi",
        "analyze",
        "--array",
        "L4",
        "--data",
        p.to_str().unwrap(),
        "--sn",
        "smaller",
        "--factors",
        "A,B,C,D",
    ]);
    assert_eq!(code, EXIT_USAGE);
    let (code, _, err) = analyze(&p, &["--confirm-runs", "0"]);
    assert_eq!(code, EXIT_USAGE);
    assert!(err.contains("--confirm-runs"), "{err}");
}

#[test]
fn parse_sheet_cells() {
    let (s, d) = parse_sheet(
        "\u{feff}y; y ;\"z;w\"\r\n\r\n# note\r\n1;2;3\r\n4;5;6\r\n",
        Path::new("x.csv"),
        None,
    )
    .unwrap();
    assert_eq!(d, b';');
    assert_eq!(s.header, vec!["y", "y", "z;w"]);
    assert_eq!(s.header_line, 1);
    assert_eq!(s.rows.len(), 2);
    assert_eq!(s.rows[0].line, 4);
    assert_eq!(s.rows[1].cells, vec!["4", "5", "6"]);
    // Line numbers after CRLF, blank and comment lines (the csv
    // reader's own count is off there).
    for (t, lines, head) in [
        ("y;y\r\n\r\n# note\r\n1;2\r\n4;5\r\n", [4, 5], 1),
        ("y;y\n\n# note\n1;2\n4;5\n", [4, 5], 1),
        ("y;y\r\n1;2\r\n4;5\r\n", [2, 3], 1),
        ("# c\ny;y\n# note\n1;2\n4;5", [4, 5], 2),
    ] {
        let (s, _) = parse_sheet(t, Path::new("x"), None).unwrap();
        let got: Vec<usize> = s.rows.iter().map(|r| r.line).collect();
        assert_eq!((got, s.header_line), (lines.to_vec(), head), "{t:?}");
    }
    assert_eq!(detect_delimiter("a\tb\tc\n"), b'\t');
    assert_eq!(detect_delimiter("\"a,b\";c\n"), b';');
    assert_eq!(detect_delimiter("y\n"), b',');
}

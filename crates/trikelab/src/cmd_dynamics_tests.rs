//! Tests of `trike eigen`, `trike simulate` and `trike trim` through the
//! command line.

mod cli_tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use crate::cli::EXIT_USAGE;
    use crate::dyn_args::*;
    use serde_json::Value;
    use std::path::{Path, PathBuf};

    /// Columns of the simulation CSV before the force-element columns.
    const SIM_HEADER: &str = "t_s,x_m,y_m,yaw_rad,yaw_rate_radps,roll_rad,steer_rad,roll_rate_radps,steer_rate_radps,forward_speed_mps,steer_torque_nm,drive_torque_nm,energy_j";

    fn bicycle() -> String {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles/benchmark_bicycle.toml")
            .to_str()
            .unwrap()
            .to_string()
    }

    fn trike(args: &[&str]) -> (i32, String, String) {
        crate::cli::run_args(args)
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("trike-dyn-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn eigen_text_reports_weave_and_capsize_speeds() {
        let f = bicycle();
        let (code, out, err) = trike(&["eigen", &f, "--speeds", "0:10:0.1"]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("weave speed   4.2924 m/s"), "{out}");
        assert!(out.contains("capsize speed 6.0243 m/s"), "{out}");
        assert!(
            out.contains("self-stable for 4.2924 < v < 6.0243 m/s"),
            "{out}"
        );
        assert!(out.contains("q = [roll, steer]"), "{out}");
        // One table row per speed.
        let rows = out
            .lines()
            .filter(|l| {
                l.trim_start().starts_with(|c: char| c.is_ascii_digit()) && !l.contains("m/s")
            })
            .count();
        assert_eq!(rows, 101, "{out}");
    }

    #[test]
    fn eigen_csv_and_json_and_plots() {
        let f = bicycle();
        let (code, out, err) = trike(&["eigen", &f, "--speeds", "0:10:0.1", "--format", "csv"]);
        assert_eq!(code, 0, "{err}");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(
            lines[0],
            "speed_mps,re_1,im_1,re_2,im_2,re_3,im_3,re_4,im_4"
        );
        assert_eq!(lines.len(), 102);
        assert!(lines[4].starts_with("0.3,"), "{}", lines[4]);
        // Table 2 of the paper at 5 m/s, sorted by real part: castering,
        // the weave pair (−, +), capsize.
        let row: Vec<f64> = lines[51].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(row[0], 5.0);
        let (re_w, im_w) = (row[5], row[6].abs());
        assert!((re_w + 0.775_341_882_195_85).abs() < 1e-6, "{row:?}");
        assert!((im_w - 4.464_867_713_788_23).abs() < 1e-6, "{row:?}");

        let dir = temp_dir("eigen");
        let d = dir.to_str().unwrap();
        let (code, out, err) = trike(&[
            "eigen", &f, "--speeds", "0:10:0.5", "--format", "json", "--out", d,
        ]);
        assert_eq!(code, 0, "{err}");
        let j: Value = serde_json::from_str(&out).unwrap();
        let w = j["weave_speed_mps"].as_f64().unwrap();
        let c = j["capsize_speed_mps"].as_f64().unwrap();
        assert_eq!(format!("{w:.4} {c:.4}"), "4.2924 6.0243");
        assert_eq!(j["speeds"].as_array().unwrap().len(), 21);
        for f in ["eigen.csv", "eigen_real.svg", "eigen_imag.svg"] {
            let p = dir.join(format!("benchmark_bicycle_{f}"));
            let s = std::fs::read_to_string(&p).unwrap();
            let listed = j["files"].as_array().unwrap();
            assert!(
                listed.iter().any(|x| x == &p.display().to_string()),
                "{out}"
            );
            if f.ends_with("svg") {
                assert!(s.starts_with("<svg") && s.matches("<polyline").count() >= 4);
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn eigen_usage_and_invalid_input() {
        let f = bicycle();
        for bad in ["10:0:1", "0:10:0", "0:10", "a:b:c", "0:1e9:1e-6"] {
            let (code, _, err) = trike(&["eigen", &f, "--speeds", bad]);
            assert_eq!(code, EXIT_USAGE, "{bad}: {err}");
        }
        let (code, _, _) = trike(&["eigen", &f, "--format", "xml"]);
        assert_eq!(code, EXIT_USAGE);
        let (code, _, err) = trike(&["eigen", "/nonexistent/bike.toml"]);
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("/nonexistent/bike.toml"), "{err}");
        // A file that loads but whose model has no wheel on the ground
        // would be caught by the vehicle validation; a broken TOML file:
        let dir = temp_dir("bad");
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("broken.toml");
        std::fs::write(&p, "schema = 1\n[vehicle\n").unwrap();
        let (code, _, err) = trike(&["eigen", p.to_str().unwrap()]);
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("broken.toml"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn speed_ranges() {
        let r = parse_speeds("0:10:0.1").unwrap();
        let v = r.speeds();
        assert_eq!(v.len(), 101);
        assert_eq!(v[3], 0.3);
        assert_eq!(v[100], 10.0);
        assert_eq!(parse_speeds("4.6").unwrap().speeds(), vec![4.6]);
        assert_eq!(
            parse_speeds("1:2:0.3").unwrap().speeds(),
            vec![1.0, 1.3, 1.6, 1.9]
        );
    }

    #[test]
    fn simulate_writes_csv_and_plot() {
        let f = bicycle();
        let dir = temp_dir("sim");
        let d = dir.to_str().unwrap();
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "4.6",
            "--roll-rate",
            "0.5",
            "--duration",
            "0.4",
            "--dt",
            "0.02",
            "--out",
            d,
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("completed 0.4 s"), "{out}");
        let csv = std::fs::read_to_string(dir.join("benchmark_bicycle_simulate.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], SIM_HEADER);
        assert_eq!(lines.len(), 22);
        let first: Vec<f64> = lines[1].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(first[0], 0.0);
        assert_eq!(first[7], 0.5);
        assert!((first[9] - 4.6).abs() < 1e-12);
        let last: Vec<f64> = lines[21].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(last[0], 0.4);
        assert!(last.iter().all(|x| x.is_finite()));
        assert!(last[5] > 0.01, "rolled right: {last:?}");
        // Ran 0.4 s forward along x.
        assert!((last[1] - 4.6 * 0.4).abs() < 0.05, "{last:?}");
        let svg = std::fs::read_to_string(dir.join("benchmark_bicycle_simulate.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("steer (steer)"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn simulate_with_drive_torque_and_speed_hold() {
        // 12 N·m on the rear wheel of the upright benchmark bicycle:
        // v̇ = T / (r_R (m + I_R/r_R² + I_F/r_F²)).
        let f = bicycle();
        let col = |csv: &str, row: usize, k: usize| -> f64 {
            csv.lines()
                .nth(row)
                .unwrap()
                .split(',')
                .nth(k)
                .unwrap()
                .parse()
                .unwrap()
        };
        let args = ["simulate", &f, "--speed", "3", "--roll-rate", "0"];
        let (code, out, err) = trike(
            &[
                &args[..],
                &["--duration", "1", "--dt", "0.5", "--drive", "const:12"],
            ]
            .concat(),
        );
        assert_eq!(code, 0, "{err}");
        let me = 94.0 + 0.12 / 0.09 + 0.28 / 0.1225;
        assert!(
            (col(&out, 3, 9) - (3.0 + 12.0 / (0.3 * me))).abs() < 1e-6,
            "{out}"
        );
        assert_eq!(col(&out, 3, 11), 12.0);
        // The speed hold brings a braked bicycle back to its start speed.
        let (code, out, err) = trike(
            &[
                &args[..],
                &[
                    "--duration",
                    "6",
                    "--dt",
                    "1",
                    "--hold-speed",
                    "--hold-time-constant",
                    "0.3",
                ],
                &["--drive", "pulse:0:1:-10"],
            ]
            .concat(),
        );
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("speed held (τ 0.3 s)"), "{err}");
        assert!(col(&out, 2, 9) < 3.0 - 1e-3, "{out}");
        assert!((col(&out, 7, 9) - 3.0).abs() < 1e-3, "{out}");
        // A speed with a unit: 10.8 km/h is 3 m/s.
        let (code, out_kmh, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "10.8km/h",
            "--roll-rate",
            "0",
            "--duration",
            "0.5",
            "--dt",
            "0.5",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!((col(&out_kmh, 1, 9) - 3.0).abs() < 1e-12, "{out_kmh}");
        let (code, _, err) = trike(&["simulate", &f, "--speed", "3 mph"]);
        assert_ne!(code, 0);
        assert!(err.contains("is not a speed"), "{err}");
        // Unknown drive wheel: a clear error.
        let (code, _, err) = trike(
            &[
                &args[..],
                &["--drive", "const:1", "--drive-wheel", "middle"],
            ]
            .concat(),
        );
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("middle"), "{err}");
    }

    #[test]
    fn simulate_reports_a_capsize_and_prints_csv_without_out() {
        let f = bicycle();
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "1",
            "--duration",
            "3",
            "--dt",
            "0.02",
            "--capsize-deg",
            "30",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.starts_with(SIM_HEADER));
        assert!(err.contains("capsized at t = "), "{err}");
    }

    #[test]
    fn simulate_with_steering_torque_profiles() {
        // A step of 0.5 N·m left plus a table from a CSV file: the torque
        // column is their sum; counter-steering leans the bicycle right.
        let f = bicycle();
        let dir = temp_dir("torque");
        std::fs::create_dir_all(&dir).unwrap();
        let table = dir.join("torque.csv");
        std::fs::write(&table, "t_s,torque_nm\n0,0\n0.5,0.1\n1,0.1\n").unwrap();
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "5",
            "--roll-rate",
            "0",
            "--duration",
            "1",
            "--dt",
            "0.05",
            "--torque",
            "step:0.2:0.5",
            "--torque",
            &format!("csv:{}", table.display()),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains("2 steering-torque profile(s); Dormand–Prince"),
            "{err}"
        );
        let rows: Vec<Vec<f64>> = out
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 21);
        let at = |t: f64| rows.iter().find(|r| (r[0] - t).abs() < 1e-9).unwrap();
        assert_eq!(at(0.1)[10], 0.1 * 0.2);
        assert!((at(0.75)[10] - 0.6).abs() < 1e-12);
        assert!(at(1.0)[5] > 0.0, "leans right: {:?}", at(1.0));
        // A broken table names the file and line; a bad profile is a usage
        // error.
        std::fs::write(&table, "t_s,torque_nm\n0,0\n0.5,x\n").unwrap();
        let (code, _, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "5",
            "--torque",
            &format!("csv:{}", table.display()),
        ]);
        assert_eq!(code, EXIT_INVALID);
        assert!(err.contains("torque.csv:3:"), "{err}");
        for bad in ["step:1", "sine:1:0", "ramp:2:1:3", "wobble:1", "csv:"] {
            let (code, _, err) = trike(&["simulate", &f, "--speed", "5", "--torque", bad]);
            assert_eq!(code, EXIT_USAGE, "{bad}: {err}");
        }
        // RK4 as well.
        let (code, out, err) = trike(&[
            "simulate",
            &f,
            "--speed",
            "5",
            "--duration",
            "0.2",
            "--dt",
            "0.05",
            "--integrator",
            "rk4",
        ]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(out.lines().count(), 6);
        assert!(err.contains("RK4, step 0.05 s"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn eigen_names_modes_and_gives_the_roll_transfer_function() {
        let f = bicycle();
        let dir = temp_dir("frf");
        let d = dir.to_str().unwrap();
        let (code, out, err) = trike(&[
            "eigen",
            &f,
            "--speeds",
            "3:6:1",
            "--frf",
            "0.2:2:0.2",
            "--out",
            d,
        ]);
        assert_eq!(code, 0, "{err}");
        for name in ["weave", "capsize", "castering"] {
            assert!(out.contains(name), "{name}: {out}");
        }
        assert!(out.contains("roll per steering torque at `steer`"), "{out}");
        let frf = std::fs::read_to_string(dir.join("benchmark_bicycle_frf.csv")).unwrap();
        let lines: Vec<&str> = frf.lines().collect();
        assert_eq!(lines.len(), 1 + 4 * 10, "{frf}");
        // The response at 0.2 Hz, 5 m/s: finite, the lag within one
        // period, magnitude, phase and lag consistent with the components.
        let row: Vec<f64> = lines
            .iter()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse().unwrap())
                    .collect::<Vec<f64>>()
            })
            .find(|r| r[0] == 5.0 && (r[1] - 0.2).abs() < 1e-12)
            .unwrap();
        assert!(row[4] > 0.0 && (0.0..5.0).contains(&row[6]), "{row:?}");
        let lag = (-row[3].atan2(row[2])).rem_euclid(2.0 * std::f64::consts::PI)
            / (2.0 * std::f64::consts::PI * 0.2);
        assert!((lag - row[6]).abs() < 1e-5, "{row:?}");
        assert!((row[2].hypot(row[3]) - row[4]).abs() < 1e-12, "{row:?}");
        assert!(
            (row[3].atan2(row[2]).to_degrees() - row[5]).abs() < 1e-5,
            "{row:?}"
        );
        let modes = std::fs::read_to_string(dir.join("benchmark_bicycle_modes.csv")).unwrap();
        assert!(modes.starts_with("speed_mps,mode,re,im,frequency_hz,damping_ratio"));
        assert_eq!(modes.lines().count(), 1 + 4 * 3, "{modes}");
        assert!(
            std::fs::read_to_string(dir.join("benchmark_bicycle_frf.svg"))
                .unwrap()
                .starts_with("<svg")
        );
        let (code, _, _) = trike(&["eigen", &f, "--frf", "2:1:0.1"]);
        assert_eq!(code, EXIT_USAGE);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn simulate_usage_errors() {
        let f = bicycle();
        for args in [
            vec!["simulate", &f],
            vec!["simulate", &f, "--speed", "x"],
            vec!["simulate", &f, "--speed", "4", "--dt", "0"],
            vec!["simulate", &f, "--speed", "4", "--duration", "-1"],
            vec!["simulate", &f, "--speed", "inf"],
        ] {
            let (code, _, _) = trike(&args);
            assert_eq!(code, EXIT_USAGE, "{args:?}");
        }
    }
}

/// `trike trim`: usage and rolling contact.
mod trim_tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    #[test]
    fn trim_needs_tires_and_a_valid_radius() {
        let bike = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles/benchmark_bicycle.toml");
        let f = bike.to_str().unwrap();
        let (code, _, err) = crate::cli::run_args(&["trim", f, "--speed", "20", "--radius", "30"]);
        assert_eq!(code, 1);
        assert!(err.contains("needs tire models"), "{err}");
        let (code, _, _) = crate::cli::run_args(&["trim", f, "--speed", "20", "--radius", "0"]);
        assert_eq!(code, crate::cli::EXIT_USAGE);
        let (code, _, _) = crate::cli::run_args(&["trim", f, "--radius", "20"]);
        assert_eq!(code, crate::cli::EXIT_USAGE);
    }
}

mod trim_research_tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    /// A steady turn at `kmh` on radius `r` (m), steered at `steer_pivot`,
    /// driven at the rear.
    fn turn(kmh: f64, r: f64) -> trike_dynamics::trim::TurnSpec {
        trike_dynamics::trim::TurnSpec {
            speed_mps: kmh / 3.6,
            radius_m: r,
            steer_joint: "steer_pivot".into(),
            drive_wheel: "rear".into(),
        }
    }

    /// The model of a vehicle file's text `text`, read as if at `f` (its
    /// relative paths resolve from there).
    fn model_of_text(text: &str, f: &std::path::Path) -> trike_dynamics::model::Model {
        let v = crate::spec::parse_str(text, f).unwrap();
        crate::dynamics::model_with_elements(&v).unwrap().0
    }

    /// The text of the reference trike's session-1–12 layout (the fixture
    /// `tests/data/reference_2f1r_session12.toml`: 135 mm arms pivoted
    /// 60 mm off the centreline) and the path its relative paths resolve
    /// from (the shipped file's).
    fn reference_session12() -> (String, std::path::PathBuf) {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let text =
            std::fs::read_to_string(root.join("tests/data/reference_2f1r_session12.toml")).unwrap();
        (text, root.join("configs/vehicles/reference_2f1r.toml"))
    }

    /// The reference trike's session-1–12 layout with its shock's eyes above the arms' pivots and
    /// its drop pin below the tie-rod balls (docs/vehicles.md): a
    /// short-armed front end whose steady turns end near 30° of lean.
    fn reference_with_eyes_over_pivots_and_low_drop_pin() -> trike_dynamics::model::Model {
        let (mut text, f) = reference_session12();
        for (from, to) in [
            (
                "shock_mount  = { xyz = [-15, 85, 246.25]",
                "shock_mount  = { xyz = [-15, 60, 246.25]",
            ),
            (
                "drop_pivot   = [-120, 0, 330]",
                "drop_pivot   = [-62.12, 0, 200]",
            ),
        ] {
            assert!(text.contains(from), "{from}");
            text = text.replace(from, to);
        }
        model_of_text(&text, &f)
    }

    /// The limit of a turn beyond it: lateral acceleration and roll
    /// reached, the reasons, and the error's text.
    fn limit_of(
        m: &trike_dynamics::model::Model,
        spec: &trike_dynamics::trim::TurnSpec,
    ) -> (f64, f64, Vec<trike_dynamics::trim::TurnLimit>, String) {
        let e = trike_dynamics::trim::steady_turn(m, spec, None).unwrap_err();
        let text = e.to_string();
        let trike_dynamics::DynamicsError::NoSteadyTurn {
            reached_lateral_accel_mps2,
            reached_roll_rad,
            why,
            ..
        } = e
        else {
            panic!("{text}")
        };
        (reached_lateral_accel_mps2, reached_roll_rad, why, text)
    }

    /// A turn beyond the vehicle's limit is a typed error that says where
    /// the steady turns end and why, the same for a left and a right turn.
    /// The research trike at 50 km/h on 10 m asks 19.3 m/s²; since session
    /// 13 its turns go on past 1.2 g and end near 12.7 m/s² and 54° of
    /// lean with the co-link on its stop and the outer front tire
    /// saturated (docs/tires.md). Turning right gives the mirror image:
    /// the co-link on its other stop, the other front tire, the same
    /// acceleration and roll to 1 % (measured: 12.733 and 12.748 m/s², each
    /// side's branch walk stalling at its own last point, not at a sharp
    /// feature).
    #[test]
    #[ignore = "Newton on both trikes: run in release"]
    fn a_turn_beyond_the_limit_says_where_and_why() {
        use trike_dynamics::trim::TurnLimit;
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/vehicles");
        let v = crate::spec::load(&dir.join("research_2f1r.toml")).unwrap();
        let m = crate::dynamics::model_with_elements(&v).unwrap().0;
        let g = m.gravity();
        let side = |r: f64, outer: &str| {
            let (a, roll, why, e) = limit_of(&m, &turn(50.0, r));
            assert!(a > 1.2 * g && a < 19.29, "{e}");
            assert!((45.0..65.0).contains(&roll.abs().to_degrees()), "{e}");
            assert!(
                why.iter().any(|l| matches!(l,
                    TurnLimit::JointStop { joint, value, slide: false, .. }
                        if joint == "colink_pivot" && value.signum() == -r.signum())),
                "{e}"
            );
            assert!(
                why.iter().any(|l| matches!(l,
                    TurnLimit::TireSaturated { wheel, .. } if wheel == outer)),
                "{e}"
            );
            assert!(e.contains("`colink_pivot` is on its motion limit"), "{e}");
            (a, roll)
        };
        let (a, roll) = side(10.0, "front_l");
        let (a2, roll2) = side(-10.0, "front_r");
        assert!((a - a2).abs() < 1e-2 * a, "{a} vs {a2}");
        assert!(
            (roll + roll2).abs() < 1e-2 * roll.abs(),
            "{roll} vs {roll2}"
        );
    }

    /// The trim report carries the limit as data (`trike trim --format
    /// json`'s `limit`): the research trike's curve on 10 m keeps the trims
    /// at 10–40 km/h, stops at 50 km/h (19.3 m/s²: its turns end near
    /// 12.7 m/s² and 54° of roll) and names the co-link's stop in degrees,
    /// with the roll signed as the rows' (a left turn leans negative,
    /// docs/conventions.md); the reference trike's curve on 20 m has no
    /// limit (`null`), and on 10 m it ends in a fold.
    #[test]
    #[ignore = "Newton on a trike: run in release"]
    fn the_trim_report_gives_the_limit_as_data() {
        use crate::vehicle::dynamics::{TrimOptions, TurnLimitReason};
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/vehicles");
        // The steady-circle curve of a shipped trike on `radius_m`.
        let curve = |file: &str, radius_m: f64, speeds_kmh: Vec<f64>| {
            crate::Vehicle::load(&dir.join(file))
                .unwrap()
                .trim(&TrimOptions {
                    speeds_kmh,
                    radius_m,
                    drive_wheel: None,
                    modes: false,
                })
                .unwrap()
        };
        let r = curve(
            "research_2f1r.toml",
            10.0,
            vec![10.0, 20.0, 30.0, 40.0, 50.0],
        );
        assert_eq!(r.trims.len(), 4);
        let l = r.limit.as_ref().unwrap();
        assert_eq!(l.speed_kmh, 50.0);
        assert_eq!(l.radius_m, 10.0);
        assert!(
            (12.35..13.5).contains(&l.reached_lateral_accel_mps2),
            "{l:?}"
        );
        assert!(l.reached_roll_deg < -45.0, "{l:?}");
        assert!(
            l.reasons.iter().any(|x| matches!(x,
                TurnLimitReason::JointStop { joint, value, limit, unit: "deg" }
                    if joint == "colink_pivot" && (*limit + 5.0).abs() < 1e-9 && *value < -5.0 && *value > -8.0)),
            "{l:?}"
        );
        assert!(r.failed.as_deref().unwrap().contains("`colink_pivot`"));
        let json = crate::render::dynamics::trim_json(&r).unwrap();
        assert!(json.contains("\"kind\": \"joint_stop\""), "{json}");
        // The reference trike (its front end since session 13 a
        // parallelogram spanning the track, docs/vehicles.md) trims the
        // whole curve on 20 m, to 9.65 m/s² at 50 km/h: no limit.
        let r = curve(
            "reference_2f1r.toml",
            20.0,
            vec![10.0, 20.0, 30.0, 40.0, 50.0],
        );
        assert_eq!(r.trims.len(), 5, "{:?}", r.limit);
        assert!(r.limit.is_none() && r.failed.is_none());
        // On 10 m it trims to 40 km/h (12.35 m/s², past 1.2 g) and ends
        // before 50 km/h where the branch of steady turns folds back, near
        // 12.7 m/s² and 57° of lean (the rear tire at about 5.2° of side
        // slip, at the edge of what counts as saturated: on 15 m the last
        // point found has it below the 5 % slope, on 10 m just above).
        let r = curve(
            "reference_2f1r.toml",
            10.0,
            vec![10.0, 20.0, 30.0, 40.0, 50.0],
        );
        assert_eq!(r.trims.len(), 4, "{:?}", r.limit);
        let l = r.limit.as_ref().unwrap();
        assert_eq!(l.speed_kmh, 50.0, "{l:?}");
        assert!(
            (12.35..13.0).contains(&l.reached_lateral_accel_mps2),
            "{l:?}"
        );
        assert!((50.0..62.0).contains(&-l.reached_roll_deg), "{l:?}");
        assert!(
            matches!(l.reasons.first(), Some(TurnLimitReason::Fold { .. })),
            "{l:?}"
        );
        let json = crate::render::dynamics::trim_json(&r).unwrap();
        assert!(json.contains("\"kind\": \"fold\""), "{json}");
    }

    /// Issue 15: "make trims succeed for both trikes at every speed of
    /// 10–50 km/h and radius of 10–100 m whose lateral acceleration is at
    /// most 0.8 g". Both trikes, their front ends parallelograms spanning
    /// the track (research since session 12, reference since session 13),
    /// trim every such turn of the grid as steady-circle curves (each speed
    /// from the last), turning left and right; the research trike's
    /// co-link rests on its stop in all but the gentlest. Each leans at least as far as a point mass would
    /// (`atan(a/g)`: the wheels' crowns and gyroscopic moments ask for
    /// more, docs/tires.md), the two front wheels share their load to 10 %
    /// (the shock takes no tilt, so no load moves across the track), and a
    /// right turn mirrors the left to 1e-5 of its roll (Newton's tolerance).
    #[test]
    #[ignore = "Newton on both trikes: run in release"]
    fn both_trikes_trim_every_turn_to_0_8_g() {
        for file in ["reference_2f1r.toml", "research_2f1r.toml"] {
            every_turn_to_0_8_g_trims(file);
        }
    }

    /// The grid of [`both_trikes_trim_every_turn_to_0_8_g`] on one shipped
    /// vehicle file.
    fn every_turn_to_0_8_g_trims(file: &str) {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles")
            .join(file);
        let v = crate::spec::load(&f).unwrap();
        let m = crate::dynamics::model_with_elements(&v).unwrap().0;
        let g = m.gravity();
        let mut turns = 0;
        for r in [10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 70.0, 100.0] {
            let mut sides: Vec<Vec<f64>> = Vec::new();
            for sign in [1.0, -1.0] {
                let mut last: Option<trike_dynamics::trim::Trim> = None;
                let mut rolls = Vec::new();
                for kmh in [10.0, 20.0, 30.0, 40.0, 50.0] {
                    let a = (kmh / 3.6_f64).powi(2) / r;
                    if a > 0.8 * g {
                        break;
                    }
                    let t =
                        trike_dynamics::trim::steady_turn(&m, &turn(kmh, sign * r), last.as_ref())
                            .unwrap_or_else(|e| {
                                panic!("{file}: {kmh} km/h on {} m: {e}", sign * r)
                            });
                    let lean = t.roll_rad.abs();
                    assert!(
                        lean >= (a / g).atan(),
                        "{file}: {kmh} km/h on {r} m: {lean}"
                    );
                    let (fl, fr) = (t.wheels[0].fz_n, t.wheels[1].fz_n);
                    assert!(
                        (fl - fr).abs() < 0.1 * fl.max(fr),
                        "{file}: {kmh} km/h on {r} m: {fl} {fr}"
                    );
                    rolls.push(t.roll_rad);
                    last = Some(t);
                    turns += 1;
                }
                sides.push(rolls);
            }
            // A left turn leans negative (docs/conventions.md); the right
            // turn mirrors it.
            for (l, rr) in sides[0].iter().zip(&sides[1]) {
                assert!(
                    *l < 0.0 && (l + rr).abs() < 1e-5 * l.abs() + 1e-7,
                    "{file}: {r} m: {l} {rr}"
                );
            }
        }
        // 40 of the 45 grid turns are within 0.8 g, each side.
        assert_eq!(turns, 2 * 40, "{file}");
    }

    /// A steady turn with a wheel off the ground is no steady turn of a
    /// three-wheeler: the reference trike's session-1–12 layout (short
    /// arms on separate pivots, a shock that takes tilt) leans into 30 km/h
    /// on 10 m until its inner front wheel unloads, and the limit says so
    /// (`WheelLift`, naming `front_r` and a load under a tenth of its
    /// straight-running 606 N) instead of reporting the turn balanced on
    /// the other two wheels that the branch goes on to (session 12).
    #[test]
    #[ignore = "Newton on a trike: run in release"]
    fn a_turn_that_unloads_a_wheel_ends_the_steady_turns() {
        use trike_dynamics::trim::TurnLimit;
        let (text, f) = reference_session12();
        let m = model_of_text(&text, &f);
        let (a, roll, why, e) = limit_of(&m, &turn(30.0, 10.0));
        assert!((5.5..6.94).contains(&a), "{e}");
        assert!(roll.abs().to_degrees() > 40.0, "{e}");
        let Some(TurnLimit::WheelLift {
            wheel,
            load_n,
            straight_load_n,
        }) = why
            .iter()
            .find(|l| matches!(l, TurnLimit::WheelLift { .. }))
        else {
            panic!("no wheel lift: {e}")
        };
        assert_eq!(wheel, "front_r", "{e}");
        assert!(*load_n < 0.1 * straight_load_n, "{e}");
        assert!((595.0..615.0).contains(straight_load_n), "{e}");
        assert!(e.contains("wheel `front_r` is lifting"), "{e}");
    }

    /// The reference trike's session-1–12 layout with its shock's eyes above the arms' pivots and
    /// its drop pin below the tie-rod balls (the copy of
    /// `short_arms_end_the_lean_and_the_error_names_the_linkage`) trims to
    /// about 30° of lean at 40 km/h on 16 m, and there the branch of steady
    /// turns folds back: followed by arclength past the last trim, it
    /// returns to smaller lateral accelerations, so no steady turn lies
    /// beyond. The reason is the fold, naming the upper arms (turned much
    /// further than the body leans); turning right gives the mirror image.
    /// (Until session 11 the research trike on a 20 N·m/deg co-link bushing
    /// was this test's fold, at 4.69 m/s²; its session-12 front end ends
    /// its turns where Newton stalls near 6.3–6.8 m/s², docs/vehicles.md.)
    #[test]
    #[ignore = "Newton on a trike: run in release"]
    fn the_steady_turns_of_a_short_armed_front_end_fold_back() {
        use trike_dynamics::trim::TurnLimit;
        let m = reference_with_eyes_over_pivots_and_low_drop_pin();
        let limit = |r: f64| {
            let (a, roll, why, e) = limit_of(&m, &turn(40.0, r));
            let Some(TurnLimit::Fold { joints }) = why.first() else {
                panic!("no fold: {e}")
            };
            (a, roll, joints.clone(), e)
        };
        let (a, roll, joints, e) = limit(16.0);
        assert!((5.0..6.2).contains(&a), "{e}");
        assert!((27.0..33.0).contains(&roll.abs().to_degrees()), "{e}");
        for arm in ["uarm_pivot_l", "uarm_pivot_r"] {
            let (_, angle) = joints.iter().find(|(j, _)| j == arm).unwrap();
            assert!(angle.abs() > roll.abs(), "{arm}: {e}");
        }
        assert!(e.contains("the steady turns fold back"), "{e}");
        let (a2, roll2, joints2, e2) = limit(-16.0);
        // Mirrored to 1e-5 (the arm's angle to 1e-4 rad: at a fold the
        // unknowns move fastest along the branch), each side's walk
        // converging its own points.
        assert!((a - a2).abs() < 1e-5 * a, "{e} / {e2}");
        assert!((roll + roll2).abs() < 1e-5, "{e} / {e2}");
        let (_, l) = joints.iter().find(|(j, _)| j == "uarm_pivot_l").unwrap();
        let (_, r) = joints2.iter().find(|(j, _)| j == "uarm_pivot_r").unwrap();
        assert!((l + r).abs() < 1e-4, "{l} {r}: {e} / {e2}");
    }

    /// Issue 15's lean limit of a front end whose arms are short for its
    /// track. The reference trike with its shock's eyes above the arms'
    /// pivots (tilting then leaves the shock's length alone) and its drop
    /// pin below the tie-rod balls (docs/vehicles.md) trims to about 30°
    /// of lean, and there the lean stops growing with the lateral
    /// acceleration: its 135 mm arms span less than the 230 mm half-track,
    /// so they turn much further than the body leans (the inner upper arm
    /// about 60°). The reason reported is that lean limit, naming both
    /// upper-arm pivots, with no tire saturated and no stop engaged — not
    /// the tire saturation the limit was first taken for.
    #[test]
    #[ignore = "Newton on a trike: run in release"]
    fn short_arms_end_the_lean_and_the_error_names_the_linkage() {
        use trike_dynamics::trim::TurnLimit;
        let m = reference_with_eyes_over_pivots_and_low_drop_pin();
        let (a, roll, why, e) = limit_of(&m, &turn(40.0, 16.0));
        assert!((5.0..6.2).contains(&a), "{e}");
        assert!((27.0..33.0).contains(&roll.abs().to_degrees()), "{e}");
        let Some(TurnLimit::LeanLimit { joints, .. }) = why
            .iter()
            .find(|l| matches!(l, TurnLimit::LeanLimit { .. }))
        else {
            panic!("no lean limit: {e}")
        };
        for arm in ["uarm_pivot_l", "uarm_pivot_r"] {
            let (_, angle) = joints.iter().find(|(j, _)| j == arm).unwrap();
            assert!(
                angle.abs() > roll.abs(),
                "{arm} {angle} vs roll {roll}: {e}"
            );
        }
        assert!(
            !why.iter().any(|l| matches!(
                l,
                TurnLimit::TireSaturated { .. }
                    | TurnLimit::JointStop { .. }
                    | TurnLimit::SpringStop { .. }
            )),
            "{e}"
        );
    }

    /// The research trike at 30 km/h on 20 m (3.47 m/s², 19.5° for a
    /// point mass): its front end since session 12 (coaxial upper arms,
    /// docs/vehicles.md) trims there with the free co-link resting on its
    /// −5° stop, leaning about 11 % more than atan(v²/(gR)); a centring
    /// bushing (5 N·m/deg, 0.0035 N·m·s/deg) holds the co-link nearer its
    /// design angle and trims too. (Until session 11 this turn failed
    /// without the bushing: the short arms' turns ended at 2.07 m/s².)
    #[test]
    #[ignore = "Newton on the research trike: run in release"]
    fn the_research_trike_trims_to_20_degrees_and_a_bushing_centres_its_colink() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
        let text = std::fs::read_to_string(dir.join("vehicles/research_2f1r.toml")).unwrap();
        let tires = format!("\"{}/", dir.display());
        let with = text.replace("\"../", &tires).replacen(
            "\n[rear]\n",
            "\n[[front.bushings]]\njoint = \"colink_pivot\"\nrate_nm_per_deg = 5\ndamping_nms_per_deg = 0.0035\n\n[rear]\n",
            1,
        );
        let f = std::env::temp_dir().join(format!("trikelab_bushing_{}.toml", std::process::id()));
        std::fs::write(&f, with).unwrap();
        let plain = dir.join("vehicles/research_2f1r.toml");
        let trim = |file: &std::path::Path| {
            let (code, out, err) = crate::cli::run_args(&[
                "trim",
                file.to_str().unwrap(),
                "--speed",
                "30km/h",
                "--radius",
                "20",
                "--format",
                "json",
            ]);
            assert_eq!(code, 0, "{}: {err}", file.display());
            let j: serde_json::Value = serde_json::from_str(&out).unwrap();
            let t = &j["trims"][0];
            (
                t["roll_deg"].as_f64().unwrap(),
                t["coordinates"]["colink_pivot"].as_f64().unwrap(),
            )
        };
        let (roll, colink) = trim(&plain);
        let (roll_b, colink_b) = trim(&f);
        let _ = std::fs::remove_file(&f);
        let v: f64 = 30.0 / 3.6;
        let kinematic = (v * v / (9.81 * 20.0)).atan().to_degrees();
        for r in [roll, roll_b] {
            assert!(
                r < 0.0 && (r + kinematic).abs() < 0.15 * kinematic,
                "{r} vs {kinematic}"
            );
        }
        // The free co-link rests on its stop (within its 1° onset); the
        // bushing holds it nearer the design angle.
        assert!(
            (-6f64.to_radians()..-5f64.to_radians()).contains(&colink),
            "{colink}"
        );
        assert!(colink_b.abs() < colink.abs(), "{colink_b} vs {colink}");
    }

    #[test]
    #[ignore = "Newton on the research trike: run in release"]
    fn the_research_trike_trims_on_a_20_m_circle() {
        // Counter-steering torque (opposite to the turn) and a lean near
        // atan(v²/(gR)) (from 10 km/h on a little more, on its wide tires;
        // at 5 km/h the body leans 0.43° against 0.56° while its wheels
        // lean 2°: the free co-link lets them lean apart); both front
        // wheels loaded; the steady-circle curve up to 20 km/h solves
        // speed by speed.
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/vehicles/research_2f1r.toml");
        let (code, out, err) = crate::cli::run_args(&[
            "trim",
            f.to_str().unwrap(),
            "--speeds",
            "5:20:5km/h",
            "--radius",
            "20",
            "--format",
            "csv",
        ]);
        assert_eq!(code, 0, "{err}");
        let rows: Vec<Vec<String>> = out
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        assert_eq!(rows.len(), 4, "{out}");
        for r in &rows {
            let num = |k: usize| r[k].parse::<f64>().unwrap();
            let (v, roll, tau) = (num(0) / 3.6, num(3), num(4));
            let kinematic = (v * v / (9.81 * 20.0)).atan().to_degrees();
            assert!(roll < 0.0 && -roll > 0.75 * kinematic, "{r:?}");
            if v > 2.0 {
                assert!(-roll > 0.99 * kinematic, "{r:?}");
            }
            assert!(tau < 0.0, "counter-steering torque: {r:?}");
            // front_l and front_r loads (columns 8 + 4 and 17 + 4: nine
            // columns per wheel, camber and inclination among them).
            assert!(num(12) > 100.0 && num(21) > 100.0, "{r:?}");
        }
        // Modes in the turn at 15 km/h: one wobble, the weave and the
        // capsize named, every eigenvalue finite.
        let (code, out, err) = crate::cli::run_args(&[
            "trim",
            f.to_str().unwrap(),
            "--speed",
            "15km/h",
            "--radius",
            "20",
            "--modes",
            "--format",
            "json",
        ]);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let modes = j["trims"][0]["modes"].as_array().unwrap();
        let named = |n: &str| modes.iter().filter(|m| m["name"] == n).count();
        assert_eq!(named("wobble"), 1, "{out}");
        assert!(named("weave") >= 1 && named("capsize") >= 1, "{out}");
        let wobble = modes.iter().find(|m| m["name"] == "wobble").unwrap();
        let hz = wobble["frequency_hz"].as_f64().unwrap();
        assert!((6.0..12.0).contains(&hz), "{hz}");
    }
}

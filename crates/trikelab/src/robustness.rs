//! Issue 18: the mutated vehicle files that found a panic, a hang or a
//! silently absurd number, each as a regression test — a clean, located
//! error or a correct result.

use crate::spec::{self, SpecError, Vehicle};
use std::path::{Path, PathBuf};

/// A shipped vehicle file: its path and text.
pub(crate) fn shipped(name: &str) -> (PathBuf, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/vehicles")
        .join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    (path, text)
}

/// The shipped file `name` with `from` replaced by `to` (once), parsed as if
/// it were the shipped file (tire files resolve beside it).
fn mutated(name: &str, from: &str, to: &str) -> Result<Vehicle, SpecError> {
    let (path, text) = shipped(name);
    assert!(text.contains(from), "`{from}` not in {name}");
    spec::parse_str(&text.replacen(from, to, 1), &path)
}

/// The problems of a file that must fail, as `path: message` lines.
fn problems(r: Result<Vehicle, SpecError>) -> Vec<String> {
    match r {
        Ok(_) => panic!("the mutated file passed validation"),
        Err(e) => e
            .problems
            .iter()
            .map(|p| {
                assert!(p.line > 0, "problem without a position: {}", p.message);
                format!("{}: {}", p.path, p.message)
            })
            .collect(),
    }
}

/// The first `inf` or `NaN` printed in a report (Rust prints a non-finite
/// `f64` as `inf`, `-inf` or `NaN`), with its line.
pub(crate) fn non_finite_token(text: &str) -> Option<String> {
    text.lines()
        .find(|l| {
            l.split(|c: char| !c.is_ascii_alphanumeric())
                .any(|w| w == "inf" || w == "NaN")
        })
        .map(str::to_string)
}

const LARM_PIVOT: &str = r#"[[front.joints]]
name = "larm_pivot"
kind = "revolute"
links = ["body", "larm"]
at = "larm_front"
axis_to = "larm_rear"
mirror = true
"#;

/// Deleting the reference vehicle's lower-arm pivot made the arm a binary
/// S–S link between the knuckle and the shock dyad; the kinematics reduced
/// both (the arm to a distance, then the dyad whose eye it carried), leaving
/// a distance on a removed body: `solve.rs:64` indexed body `usize::MAX`
/// in `eigen`, `simulate` and `trim`. Now the linkage keeps the ends of
/// every reduction, and the file fails `check`: each arm's own motion is a
/// freedom no role implies (13 DoF where steering and two travels make 3).
#[test]
fn issue_18_deleted_pivot_is_an_extra_freedom_not_a_panic() {
    let p = problems(mutated("reference_2f1r", LARM_PIVOT, ""));
    assert!(
        p.iter()
            .any(|m| m.contains("extra freedom") && m.contains("13 DoF")),
        "{p:#?}"
    );
    assert!(
        p.iter().any(|m| m.starts_with("front.links.larm")),
        "{p:#?}"
    );
}

/// The same file through the kinematics directly (as `eigen` lowers it):
/// the linkage builds, every body index is in range and the mobility is a
/// number, not a panic.
#[test]
fn issue_18_deleted_pivot_linkage_reduces_consistently() {
    let (path, text) = shipped("reference_2f1r");
    let text = text.replacen(LARM_PIVOT, "", 1);
    // Validation refuses the file; lower its front section by hand from a
    // copy that keeps the pivot's hardpoints but not the joint.
    let full = spec::parse_str(&shipped("reference_2f1r").1, &path).expect("shipped file loads");
    let mut front = full.front.clone();
    front.joints.retain(|j| !j.name.starts_with("larm_pivot"));
    assert!(!text.contains("name = \"larm_pivot\""));
    let lk = trike_kinematics::linkage::Linkage::new(&crate::kin::linkage_spec(&front))
        .expect("the linkage builds");
    let n = lk.bodies.len();
    for j in &lk.joints {
        assert!(j.bodies.iter().all(|b| b.0 < n), "joint {}", j.name);
    }
    for d in &lk.distances {
        assert!(d.bodies.iter().all(|b| b.0 < n), "distance {}", d.name);
    }
    let m =
        trike_kinematics::solve::numeric_mobility(&lk, &trike_kinematics::solve::Pose::design(&lk))
            .expect("a mobility");
    assert_eq!(m, 13);
    assert!(crate::dynamics::model_spec(&Vehicle { front, ..full }).is_err());
}

/// A hardpoint at x = 1e300 mm passed `check`, and `kinematics`, `springs`
/// and `eigen` never returned (nalgebra's SVD iterates without bound on the
/// overflowing Jacobian). Coordinates are bounded by 100 m now, named with
/// their key path.
#[test]
fn issue_18_coordinate_1e300_is_implausible() {
    let p = problems(mutated(
        "reference_2f1r",
        "axle         = [-1490, 0, 300]",
        "axle         = [1e300, 0, 300]",
    ));
    assert_eq!(p.len(), 1, "{p:#?}");
    assert!(p[0].starts_with("rear.hardpoints.axle[0]"), "{p:#?}");
    assert!(p[0].contains("not a plausible length"), "{p:#?}");
}

/// An axis `[1, 0, 1e300]` is a direction (the z axis, to 1e-300): it was
/// normalised through a norm that overflowed to infinity, giving a zero
/// "unit" vector and a NaN Jacobian that hung the SVD. Normalised after
/// scaling by its largest component it is the z axis, and the kinematics of
/// that (valid, different) mechanism is a finite result.
#[test]
fn issue_18_axis_1e300_is_the_z_axis() {
    let v = mutated("reference_2f1r", "axis = [1, 0, 0]", "axis = [1, 0, 1e300]")
        .expect("a valid file");
    let j = v.front.joint("tierod_inner_l").expect("joint");
    let a = j.axis.expect("axis");
    assert!((a.z - 1.0).abs() < 1e-15 && a.x.abs() < 1e-299, "{a:?}");
    let r = crate::kin::analyse(&v).expect("kinematics");
    let text = crate::kin::render_text(&r);
    assert_eq!(non_finite_token(&text), None, "{text}");
}

/// A 1e300 kg part gave "damper inf (ζ 0.3)" and 300-digit forces; a mass
/// is bounded by 10 t.
#[test]
fn issue_18_part_mass_1e300_is_implausible() {
    let p = problems(mutated(
        "reference_2f1r",
        "mass_kg = 58.0",
        "mass_kg = 1e300",
    ));
    assert_eq!(p.len(), 1, "{p:#?}");
    assert!(p[0].starts_with("parts[1].mass_kg"), "{p:#?}");
}

/// A horizontal steering column gave "turning radius inf mm": the wheels do
/// not steer about the vertical at all. A revolute steering axis may lean at
/// most 60° from vertical.
#[test]
fn issue_18_horizontal_steering_column_is_an_error() {
    let p = problems(mutated(
        "reference_2f1r",
        "steer_upper  = [-243.37, 0, 786.77]",
        "steer_upper  = [-543.37, 0, 330]",
    ));
    assert_eq!(p.len(), 1, "{p:#?}");
    assert!(p[0].starts_with("front.steering.joint"), "{p:#?}");
    assert!(p[0].contains("90.0° from vertical"), "{p:#?}");
}

/// The upper-arm pivot made cylindrical frees a slide along the pivot axis
/// on each side; `kinematics` held an unrelated joint to make up the count
/// and reported bump steer −5709 °/m on one side and 0 on the other. Each
/// slide is now an extra freedom, named by its joint.
#[test]
fn issue_18_cylindrical_pivot_names_the_extra_slides() {
    let p = problems(mutated(
        "reference_2f1r",
        "name = \"uarm_pivot\"\nkind = \"revolute\"",
        "name = \"uarm_pivot\"\nkind = \"cylindrical\"",
    ));
    assert_eq!(p.len(), 2, "{p:#?}");
    for side in ["uarm_pivot_l` slides", "uarm_pivot_r` slides"] {
        assert!(p.iter().any(|m| m.contains(side)), "{p:#?}");
    }
}

/// Tie rods detached from the knuckles passed with "10 effective" DoF where
/// 4 are intended (steering, two travels, the co-link): the knuckles spin
/// about their kingpins and the rods swing on their inner balls.
#[test]
fn issue_18_detached_tie_rods_are_extra_freedoms() {
    let p = problems(mutated(
        "research_2f1r",
        "[[front.joints]]\nname = \"tierod_outer\"\nkind = \"spherical\"\nlinks = [\"tierod\", \"knuckle\"]\nat = \"tierod_outer\"\nmirror = true\n",
        "",
    ));
    assert!(
        p.iter()
            .any(|m| m.contains("extra freedom") && m.contains("where the roles imply 4")),
        "{p:#?}"
    );
}

/// Ball joints made revolute lock the research mechanism (Grübler −4 DoF)
/// and it passed `check` with no warning. Now the steering and each wheel's
/// travel are missing freedoms, each at its key.
#[test]
fn issue_18_locked_mechanism_names_the_missing_freedoms() {
    let (path, text) = shipped("research_2f1r");
    let text = text
        .replacen(
            "name = \"upper_ball\"\nkind = \"spherical\"",
            "name = \"upper_ball\"\nkind = \"revolute\"\naxis = [0, 1, 0]",
            1,
        )
        .replacen(
            "name = \"lower_ball\"\nkind = \"spherical\"",
            "name = \"lower_ball\"\nkind = \"revolute\"\naxis = [0, 0, 1]",
            1,
        );
    let p = problems(spec::parse_str(&text, &path));
    assert!(
        p.iter()
            .any(|m| m.starts_with("front.steering.joint") && m.contains("missing freedom")),
        "{p:#?}"
    );
    assert!(
        p.iter()
            .filter(|m| m.starts_with("front.wheels[0]") && m.contains("no travel"))
            .count()
            == 2,
        "{p:#?}"
    );
}

/// The shipped files pass the mobility rule, the research co-link (declared
/// by its `[[front.limits]]`) included, and so does the corner rig (rack
/// steering and one travel: 2 DoF).
#[test]
fn issue_18_shipped_files_pass_the_mobility_rule() {
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/rigs/double_wishbone_rack.toml");
    let rig = (
        rig.clone(),
        std::fs::read_to_string(&rig).unwrap_or_default(),
    );
    let files = ["research_2f1r", "reference_2f1r", "benchmark_bicycle"]
        .map(|n| (n, shipped(n)))
        .into_iter()
        .chain([("double_wishbone_rack", rig)]);
    for (name, (path, text)) in files {
        let v = spec::parse_str(&text, &path).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        for s in v.sections() {
            assert!(crate::kin::mobility_check(s).is_empty(), "{name}");
        }
    }
}

/// The mutation fuzz test of issue 18: a deterministic mutator over the
/// shipped vehicle files and the pipeline run in-process on each mutant.
mod fuzz {
    use super::{non_finite_token, shipped};
    use std::panic::{AssertUnwindSafe, catch_unwind};
    use std::path::Path;

    /// SplitMix64: a fixed, seedable sequence (a failing case is replayed
    /// from its number).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n.max(1) as u64) as usize
        }
    }

    /// Byte ranges of the numbers after the `=` of a line (outside quotes).
    fn numbers(line: &str) -> Vec<std::ops::Range<usize>> {
        let Some(eq) = line.find('=') else {
            return Vec::new();
        };
        let b = line.as_bytes();
        let mut out = Vec::new();
        let (mut i, mut quoted) = (eq + 1, false);
        while i < b.len() {
            let c = b[i];
            if c == b'"' {
                quoted = !quoted;
            }
            if c == b'#' && !quoted {
                break;
            }
            let starts =
                c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
            let after_word = i > 0 && (b[i - 1].is_ascii_alphabetic() || b[i - 1] == b'_');
            if !quoted && starts && !after_word {
                let s = i;
                i += 1;
                while i < b.len()
                    && (b[i].is_ascii_digit()
                        || b[i] == b'.'
                        || b[i] == b'e'
                        || b[i] == b'E'
                        || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
                {
                    i += 1;
                }
                out.push(s..i);
                continue;
            }
            i += 1;
        }
        out
    }

    /// One mutant of `text`: which mutation, and the text.
    fn mutate(text: &str, rng: &mut Rng) -> (String, String) {
        let lines: Vec<&str> = text.lines().collect();
        let content: Vec<usize> = (0..lines.len())
            .filter(|&i| {
                let t = lines[i].trim();
                !t.is_empty() && !t.starts_with('#')
            })
            .collect();
        let op = rng.below(12);
        let numeric: Vec<usize> = content
            .iter()
            .copied()
            .filter(|&i| !numbers(lines[i]).is_empty())
            .collect();
        let pool = if matches!(op, 1..=5 | 9..=11) && !numeric.is_empty() {
            &numeric
        } else {
            &content
        };
        let li = pool[rng.below(pool.len())];
        let line = lines[li];
        let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let nums = numbers(line);
        let what = match op {
            0 => {
                out.remove(li);
                format!("delete line {}", li + 1)
            }
            1..=5 if !nums.is_empty() => {
                let r = nums[rng.below(nums.len())].clone();
                let v = ["0", "-1", "1e300", "nan", "\"x\""][op - 1];
                out[li] = format!("{}{v}{}", &line[..r.start], &line[r.end..]);
                format!("line {}: {} -> {v}", li + 1, &line[r])
            }
            6 => {
                out.insert(li, line.to_string());
                format!("duplicate line {}", li + 1)
            }
            7 if line.contains('=') => {
                let eq = line.find('=').unwrap_or(0);
                let key = line[..eq].trim_end();
                out[li] = format!("{key}_x {}", &line[eq..]);
                format!("rename the key of line {}", li + 1)
            }
            8 => {
                out.truncate(li);
                format!("truncate before line {}", li + 1)
            }
            10 | 11 if !nums.is_empty() => {
                // A plausible edit: the number scaled, as a design change.
                let r = nums[rng.below(nums.len())].clone();
                let x: f64 = line[r.clone()].parse().unwrap_or(1.0);
                let k = [0.5, 0.9, 1.1, 1.5, -1.0][rng.below(5)];
                let v = format!("{}", x * k);
                out[li] = format!("{}{v}{}", &line[..r.start], &line[r.end..]);
                format!("line {}: {} -> {v}", li + 1, &line[r])
            }
            _ if !nums.is_empty() => {
                let r = nums[rng.below(nums.len())].clone();
                let v = ["1e150", "1e-300", "-1e5", "99999"][rng.below(4)];
                out[li] = format!("{}{v}{}", &line[..r.start], &line[r.end..]);
                format!("line {}: {} -> {v}", li + 1, &line[r])
            }
            _ => {
                out.remove(li);
                format!("delete line {}", li + 1)
            }
        };
        (what, out.join("\n") + "\n")
    }

    /// Runs one mutant through check, kinematics, springs and eigen and
    /// returns what went wrong, if anything.
    fn run_case(case: u64, dir: &Path, eigen: &[&str]) -> Result<usize, String> {
        let names = ["research_2f1r", "reference_2f1r", "benchmark_bicycle"];
        let mut rng = Rng(case.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 18);
        let name = names[rng.below(names.len())];
        let (_, text) = shipped(name);
        let tires = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/tires/");
        let text = text.replace("../tires/", &tires.display().to_string());
        let (what, mutant) = mutate(&text, &mut rng);
        let file = dir.join(format!("case_{case}.toml"));
        std::fs::write(&file, &mutant).map_err(|e| e.to_string())?;
        let f = file.display().to_string();
        let label = format!("case {case} ({name}, {what})");
        let mut commands: Vec<Vec<&str>> = vec![
            vec!["check", &f],
            vec!["kinematics", &f],
            vec!["springs", &f],
        ];
        let mut e = vec!["eigen", f.as_str()];
        e.extend_from_slice(eigen);
        commands.push(e);
        let mut passed = 0;
        for args in &commands {
            let r = catch_unwind(AssertUnwindSafe(|| crate::cli::run_args(args)));
            let (code, out, err) = r.map_err(|_| format!("{label}: `{}` panicked", args[0]))?;
            if code != 0 && code != 1 {
                return Err(format!("{label}: `{}` exit {code}: {err}", args[0]));
            }
            if code == 1 && err.trim().is_empty() && !out.contains("not sized") {
                return Err(format!("{label}: `{}` failed without a message", args[0]));
            }
            if let Some(l) = non_finite_token(&out)
                && !l.contains("warning")
            {
                return Err(format!(
                    "{label}: `{}` printed a non-finite number without a warning: {l}",
                    args[0]
                ));
            }
            if code == 0 {
                passed += 1;
            } else if std::env::var_os("TRIKE_FUZZ_VERBOSE").is_some() {
                eprintln!(
                    "{label}: `{}` exit {code}: {}",
                    args[0],
                    err.lines().next().unwrap_or("")
                );
            }
            if args[0] == "check" && code != 0 {
                break; // nothing is computed on a file that fails `check`
            }
        }
        let _ = std::fs::remove_file(&file);
        Ok(passed)
    }

    fn run(cases: std::ops::Range<u64>, eigen: &[&str]) {
        let dir = std::env::temp_dir().join(format!("trikelab_fuzz_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let mut failures = Vec::new();
        // How many cases passed 0, 1, … 4 of the commands.
        let mut passed = [0usize; 5];
        let workers = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
        let results: Vec<Result<usize, String>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..workers)
                .map(|w| {
                    let (cases, dir) = (cases.clone(), &dir);
                    scope.spawn(move || {
                        cases
                            .filter(|c| c % workers == w)
                            .map(|c| run_case(c, dir, eigen))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| {
                    h.join()
                        .unwrap_or_else(|_| vec![Err("a worker panicked".into())])
                })
                .collect()
        });
        for r in results {
            match r {
                Ok(n) => passed[n.min(4)] += 1,
                Err(e) => failures.push(e),
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
        eprintln!(
            "commands passed per case (0..=4): {passed:?}; failures {}",
            failures.len()
        );
        assert!(
            failures.is_empty(),
            "{} failures:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }

    /// Mutants of the shipped files (a line deleted, duplicated or
    /// truncated, a key renamed, a number set to 0, −1, 1e300, NaN, a
    /// string, 1e150, 1e-300, −1e5 or 99999) through check → kinematics →
    /// springs → eigen (rolling contact, one speed): no panic, every failure
    /// with a message, no `inf` or `NaN` in a report. Every solver is
    /// iteration-bounded, so every case ends.
    #[test]
    fn issue_18_mutated_files_never_panic_or_print_non_finite_numbers() {
        run(0..24, &["--rolling", "--speeds", "4"]);
    }

    /// The same over 10,000 mutants, eigen on the files' tires over three
    /// speeds.
    #[test]
    #[ignore = "release: 10,000 mutated files through the pipeline"]
    fn issue_18_mutation_fuzz_10000_cases() {
        run(0..10_000, &["--speeds", "0:10:5"]);
    }
}

/// `trike eigen` on both trikes, on their tires over the default 0–10 m/s:
/// the weave speed is where the weave (an oscillation below 4 Hz) becomes
/// stable, 4.66 m/s (research) and 4.53 m/s (reference, its front end
/// rebuilt in session 13; 4.23 m/s before) — not the 0.04 m/s
/// where the wheel-spin modes, slightly unstable at standstill, settle.
/// No capsize crossing lies in the range, and the report says so; every
/// mode name at a speed is unique. The research trike's front end since
/// session 12 (coaxial upper arms, docs/vehicles.md) has none up to 20 m/s
/// either (the earlier layout capsized from 13.01 m/s), and the note says
/// where to look.
#[test]
#[ignore = "release: two eigen analyses on tires over 101 speeds"]
fn issue_18_weave_speed_of_both_trikes_and_the_range_note() {
    for (name, weave) in [("research_2f1r", 4.6608), ("reference_2f1r", 4.5270)] {
        let (path, _) = shipped(name);
        let f = path.display().to_string();
        let (code, out, err) = crate::cli::run_args(&["eigen", &f, "--format", "json"]);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).expect("json");
        let w = j["weave_speed_mps"].as_f64().expect("a weave speed");
        assert!((w - weave).abs() < 1e-3, "{name}: weave {w}");
        assert!(j["capsize_speed_mps"].is_null());
        let notes = j["range_notes"].to_string();
        assert!(
            notes.contains("capsize") && notes.contains("outside"),
            "{notes}"
        );
        for s in j["speeds"].as_array().expect("speeds") {
            let names: Vec<&str> = s["modes"]
                .as_array()
                .expect("modes")
                .iter()
                .filter_map(|m| m["name"].as_str())
                .collect();
            let unique: std::collections::BTreeSet<_> = names.iter().collect();
            assert_eq!(unique.len(), names.len(), "{name}: {names:?}");
        }
    }
    let (path, _) = shipped("research_2f1r");
    let f = path.display().to_string();
    let (code, out, _) =
        crate::cli::run_args(&["eigen", &f, "--speeds", "0:20:0.1", "--format", "json"]);
    assert_eq!(code, 0);
    let j: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert!(
        j["capsize_speed_mps"].is_null(),
        "{}",
        j["capsize_speed_mps"]
    );
    let notes = j["range_notes"].to_string();
    assert!(
        notes.contains("no capsize crossing") && notes.contains("0–20 m/s"),
        "{notes}"
    );
}

/// `trike sensitivity` printed caster 90000 °/mm and scrub −3.96e10 mm/mm
/// for the rear wheel: a section without steering has no kingpin, so its
/// caster, KPI, trail and scrub columns are not computed at all.
#[test]
fn issue_18_no_steering_axis_metrics_for_the_rear_wheel() {
    let (path, text) = shipped("research_2f1r");
    let v = spec::parse_str(&text, &path).expect("loads");
    let r = crate::kin::sensitivity(&v.rear).expect("sensitivity");
    let text = crate::kin::render_sensitivity(&r);
    for m in ["caster", "kpi", "trail", "scrub"] {
        assert!(!text.contains(&format!("rear.{m}")), "{text}");
    }
    assert!(text.contains("rear.camber_deg"), "{text}");
    let f = crate::kin::sensitivity(&v.front).expect("front");
    assert!(crate::kin::render_sensitivity(&f).contains("front_l.caster_deg"));
}

/// Issue 18: `trim` took km/h and refused `30km/h`, `simulate` and `eigen`
/// bare m/s, and `--radius -20` (a right turn) was a parse error. Every
/// speed, length and angle option now goes through `crate::units`: a bare
/// number is m/s, m or deg everywhere, a unit may follow, negative values
/// parse. The bicycle has no tire model, so a `trim` that parsed exits 1
/// with that reason (a parse error would be exit 2).
#[test]
fn issue_18_one_unit_convention_for_every_command() {
    let (path, _) = shipped("benchmark_bicycle");
    let f = path.display().to_string();
    for args in [
        vec!["trim", &f, "--speed", "30km/h", "--radius", "-20"],
        vec!["trim", &f, "--speed", "8.3", "--radius", "-20000mm"],
        vec!["trim", &f, "--speeds", "10:40:5km/h", "--radius", "20m"],
    ] {
        let (code, _, err) = crate::cli::run_args(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("needs tire models"), "{err}");
    }
    let (code, _, err) = crate::cli::run_args(&["trim", &f, "--speed", "30", "--radius", "20ft"]);
    assert_eq!(code, crate::cli::EXIT_USAGE);
    assert!(err.contains("`20ft` is not a length"), "{err}");
    // 0, 18 and 36 km/h are 0, 5 and 10 m/s.
    let (code, out, err) =
        crate::cli::run_args(&["eigen", &f, "--speeds", "0:36:18km/h", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).expect("json");
    let v: Vec<f64> = j["speeds"]
        .as_array()
        .expect("speeds")
        .iter()
        .filter_map(|s| s["speed_mps"].as_f64())
        .collect();
    assert_eq!(v, [0.0, 5.0, 10.0]);
}

/// Issue 18: with `--format json` errors were still text, and a file that
/// is not UTF-8 had no position. Errors now come as one JSON object on
/// standard error (file, line, col, key, message, hint per problem), and
/// the first invalid byte is located: `name = "` is 8 characters, so the
/// byte 0xff after it is line 3, column 9.
#[test]
fn issue_18_errors_in_the_format_asked_for() {
    let dir = std::env::temp_dir().join(format!("trikelab_i18_fmt_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let bad = dir.join("bad_utf8.toml");
    std::fs::write(&bad, b"schema = 1\n[vehicle]\nname = \"\xff\xfe\"\n").expect("write");
    let f = bad.display().to_string();
    let (code, _, err) = crate::cli::run_args(&["check", &f]);
    assert_eq!(code, 1);
    assert!(
        err.contains(&format!("{f}:3:9: error: the file is not valid UTF-8")),
        "{err}"
    );
    let (code, out, err) = crate::cli::run_args(&["check", &f, "--format", "json"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 1);
    assert!(out.is_empty(), "{out}");
    let j: serde_json::Value = serde_json::from_str(err.trim()).expect("one JSON document");
    assert_eq!(j["exit_code"], 1);
    let e = &j["errors"][0];
    assert_eq!(
        (e["line"].as_u64(), e["col"].as_u64()),
        (Some(3), Some(9)),
        "{j}"
    );
    assert!(
        e["hint"].as_str().is_some_and(|h| h.contains("UTF-8")),
        "{j}"
    );
    // A validation error of `eigen --format json`.
    let (path, text) = shipped("reference_2f1r");
    let v = text.replacen("mass_kg = 58.0", "mass_kg = 1e300", 1);
    let line = text
        .find("mass_kg = 58.0")
        .map(|i| 1 + text[..i].matches('\n').count());
    let copy = path.with_file_name(format!("i18_fmt_{}.toml", std::process::id()));
    std::fs::write(&copy, v).expect("write");
    let (code, _, err) =
        crate::cli::run_args(&["eigen", &copy.display().to_string(), "--format", "json"]);
    let _ = std::fs::remove_file(&copy);
    assert_eq!(code, 1);
    let j: serde_json::Value = serde_json::from_str(err.trim()).expect("JSON");
    assert_eq!(j["errors"][0]["key"], "parts[1].mass_kg", "{j}");
    assert_eq!(
        j["errors"][0]["line"].as_u64(),
        line.map(|l| l as u64),
        "{j}"
    );
    assert_eq!(j["errors"][0]["col"], 11, "{j}");
}

/// Issue 18: in a left turn the trim printed camber +11.8 / +13.7 / +11.2°
/// for all three wheels — the inclination (top leaning left), not the
/// camber of docs/conventions.md (top away from the centreline). Leaning
/// into a left turn, the left wheel's top moves away from the centreline
/// (positive camber), the right wheel's towards it (negative), and the
/// centreline rear wheel has inclination only.
#[test]
#[ignore = "release: a trim of the research trike on its tires"]
fn issue_18_trim_camber_follows_the_convention() {
    let (path, _) = shipped("research_2f1r");
    let f = path.display().to_string();
    let (code, out, err) = crate::cli::run_args(&[
        "trim", &f, "--speed", "15km/h", "--radius", "20", "--format", "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).expect("json");
    let w = &j["trims"][0]["wheels"];
    let get = |i: usize, k: &str| w[i][k].as_f64();
    assert_eq!(w[0]["wheel"], "front_l");
    let (cl, cr) = (get(0, "camber_deg").unwrap(), get(1, "camber_deg").unwrap());
    assert!(cl > 1.0 && cr < -1.0, "{w}");
    assert!(w[2]["camber_deg"].is_null(), "{w}");
    for i in 0..3 {
        assert!(get(i, "inclination_deg").unwrap() > 1.0, "{w}");
    }
    assert_eq!(cl, get(0, "inclination_deg").unwrap());
    assert_eq!(cr, -get(1, "inclination_deg").unwrap());
}

/// Issue 18: `springs` said the loaded reference front wheel sat at the end
/// of its stroke while printing a 34.7 mm sag of a 30 mm stroke, and its
/// sag used the full wheel load while the dynamics preloads the spring with
/// the sprung load only. The full-load sag now follows the relation the
/// stroke criterion sizes with (30.00 mm, bump travel 0), and the sag under
/// the sprung load `m·g` is reported beside it, smaller by the unsprung
/// weight.
#[test]
fn issue_18_springs_sag_is_consistent_with_the_stroke_and_the_dynamics() {
    let (path, text) = shipped("reference_2f1r");
    let v = spec::parse_str(&text, &path).expect("loads");
    let opt = trike_suspension::sizing::SizingOptions::exact();
    let r = crate::springs::size_springs(&v, (1.0, 2.0), &opt).expect("sized");
    let front = r
        .springs
        .iter()
        .find(|s| s.spring == "front_spring")
        .expect("front");
    assert!(
        (front.static_sag_mm - front.stroke_mm).abs() < 1e-9,
        "{}",
        front.static_sag_mm
    );
    assert_eq!(front.bump_left_mm, 0.0);
    let sprung = front.sprung_sag_mm.expect("sprung sag");
    assert!(sprung > 0.0 && sprung < front.static_sag_mm, "{sprung}");
}

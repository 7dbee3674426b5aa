//! Issue 17: instant centres invariant under the choice of pivot points,
//! rack steering in mm in every command, sweeps that step too far, turning
//! radii.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
// A module of the e2e test binary (tests/e2e.rs): its helpers are shared.

use super::{root, trike};
use std::path::{Path, PathBuf};
use trikelab::spec::{self, Vehicle};

const RIG: &str = "configs/rigs/double_wishbone_rack.toml";

fn shipped_text(rel: &str) -> String {
    let tires = root().join("configs/tires");
    std::fs::read_to_string(root().join(rel))
        .unwrap()
        .replace("\"../tires/", &format!("\"{}/", tires.display()))
}

fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "fixture text `{from}` not found");
    text.replacen(from, to, 1)
}

/// The rig with its pivot axes inclined in plan and side view (the rear
/// pivot points moved), so that the front-view construction matters.
fn inclined_rig() -> String {
    let t = shipped_text(RIG);
    let t = replace(
        &t,
        "lca_rear     = [-150, 350, 150]",
        "lca_rear     = [-150, 320, 175]",
    );
    replace(
        &t,
        "uca_rear     = [-120, 420, 450]",
        "uca_rear     = [-120, 460, 420]",
    )
}

/// The reference vehicle with its handlebar, drop link and steering-bar
/// pivot replaced by a rack: the steering bar slides along y (± 30 mm lock),
/// the tie rods on ball joints at both ends.
fn rack_vehicle() -> String {
    let mut t = shipped_text("configs/vehicles/reference_2f1r.toml");
    t = replace(
        &t,
        "[front.links.handlebar]\nrole = \"steering_handle\"\n\n",
        "",
    );
    let i = t.find("[front.links.drop_link]").unwrap();
    let j = i + t[i..].find("[front.links.steer_bar]").unwrap();
    t = format!("{}{}", &t[..i], &t[j..]);
    for j in ["steer_pivot", "drop_pivot", "bar_pivot"] {
        let head = format!("[[front.joints]]\nname = \"{j}\"");
        let i = t.find(&head).unwrap();
        let k = i + 5 + t[i + 5..].find("[[front.joints]]").unwrap();
        t = format!("{}{}", &t[..i], &t[k..]);
    }
    t = replace(
        &t,
        "name = \"tierod_inner\"\nkind = \"revolute\"\nlinks = [\"steer_bar\", \"tierod\"]\nat = \"tierod_inner\"\naxis = [1, 0, 0]\n",
        "name = \"tierod_inner\"\nkind = \"spherical\"\nlinks = [\"steer_bar\", \"tierod\"]\nat = \"tierod_inner\"\n",
    );
    t = replace(
        &t,
        "[[front.joints]]\nname = \"tierod_inner\"",
        "[[front.joints]]\nname = \"rack_slide\"\nkind = \"prismatic\"\nlinks = [\"body\", \"steer_bar\"]\nat = \"bar_pivot\"\naxis = [0, 1, 0]\n\n[[front.joints]]\nname = \"tierod_inner\"",
    );
    t = replace(&t, "link = \"handlebar\"\n", "link = \"body\"\n");
    t = replace(
        &t,
        "name = \"drop_link\"\nlink = \"drop_link\"",
        "name = \"drop_link\"\nlink = \"body\"",
    );
    replace(
        &t,
        "joint = \"steer_pivot\"\nlock_deg = 35\nhandlebar_half_width_mm = 350",
        "joint = \"rack_slide\"\nlock_mm = 30",
    )
}

fn write_tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trikelab-kin17-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Moves every revolute joint's `at` point by `amount(k)` m along its axis.
fn slide_pivots(v: &mut Vehicle, amount: &dyn Fn(usize) -> f64) -> usize {
    let mut k = 0;
    for s in [&mut v.front, &mut v.rear] {
        for j in &mut s.joints {
            if j.kind == trike_topology::JointKind::Revolute
                && let Some(a) = j.axis
            {
                j.location_m += a.into_inner() * amount(k);
                k += 1;
            }
        }
    }
    k
}

/// Every number of two JSON documents, pairwise (same structure).
fn numbers(
    a: &serde_json::Value,
    b: &serde_json::Value,
    path: &str,
    out: &mut Vec<(String, f64, f64)>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            out.push((path.to_string(), x.as_f64().unwrap(), y.as_f64().unwrap()))
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                numbers(p, q, &format!("{path}.{i}"), out);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{path}"
            );
            for (k, p) in x {
                numbers(p, &y[k], &format!("{path}.{k}"), out);
            }
        }
        (x, y) => assert_eq!(x, y, "{path}"),
    }
}

fn assert_same_report(a: &Vehicle, b: &Vehicle, what: &str) {
    let ra = serde_json::to_value(trikelab::kin::analyse(a).unwrap()).unwrap();
    let rb = serde_json::to_value(trikelab::kin::analyse(b).unwrap()).unwrap();
    let mut n = Vec::new();
    numbers(&ra, &rb, "", &mut n);
    for (path, x, y) in &n {
        // Report units (mm, deg); figures of order 1e3 mm and far-off roll
        // centres of a tilting front (1e4–1e5 mm) relative.
        if path.ends_with("design_residual") {
            continue;
        }
        let tol = 1e-6 * x.abs().max(1.0);
        assert!((x - y).abs() <= tol, "{what}: {path}: {x} vs {y}");
    }
}

/// Sliding every pivot's `at` point along its axis describes the same
/// mechanism: every figure of the kinematics report is unchanged, on every
/// shipped vehicle, the rig, and the rig with inclined pivot axes.
#[test]
fn sliding_every_pivot_along_its_axis_changes_no_figure() {
    let mut files: Vec<(String, String)> = ["research_2f1r", "reference_2f1r", "benchmark_bicycle"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                shipped_text(&format!("configs/vehicles/{n}.toml")),
            )
        })
        .collect();
    files.push(("rig".into(), shipped_text(RIG)));
    files.push(("inclined rig".into(), inclined_rig()));
    files.push(("rack vehicle".into(), rack_vehicle()));
    for (name, text) in &files {
        let v0 = spec::parse_str(text, Path::new("slide.toml")).unwrap();
        for seed in [1.0, -1.7] {
            let mut v1 = v0.clone();
            let n = slide_pivots(&mut v1, &|k| seed * (0.05 + 0.031 * k as f64));
            assert!(n > 0 || name == "benchmark_bicycle", "{name}");
            assert_same_report(&v0, &v1, name);
        }
    }
}

/// On the inclined rig the old construction (pivot `at` point to ball) moved
/// with the `at` points; the instant centre now sits where the two arm
/// planes meet the wheel-centre plane, computed here from the hardpoints.
#[test]
fn inclined_rig_instant_centre_from_the_arm_planes() {
    let v = spec::parse_str(&inclined_rig(), Path::new("inclined.toml")).unwrap();
    let r = trikelab::kin::analyse(&v).unwrap();
    let ic = r.sections[0].instant_centres[0].ic_mm.unwrap();
    type V = nalgebra::Vector3<f64>;
    let pt = |x: f64, y: f64, z: f64| V::new(x, y, z);
    let plane = |a: V, b: V, ball: V| {
        let n = (b - a).cross(&(ball - a));
        (n, n.dot(&a))
    };
    let (n1, c1) = plane(
        pt(150., 350., 150.),
        pt(-150., 320., 175.),
        pt(0., 700., 130.),
    );
    let (n2, c2) = plane(
        pt(120., 420., 450.),
        pt(-120., 460., 420.),
        pt(0., 650., 480.),
    );
    // x = 0 (the wheel centre's): n_y y + n_z z = c in both planes.
    let det = n1.y * n2.z - n1.z * n2.y;
    let y = (c1 * n2.z - n1.z * c2) / det;
    let z = (n1.y * c2 - c1 * n2.y) / det;
    assert!(
        (ic[0] - y).abs() < 1e-6 && (ic[1] - z).abs() < 1e-6,
        "{ic:?} vs ({y}, {z})"
    );
}

/// Every command on the rack rig: steering input in mm wherever it shows,
/// never a handlebar angle.
#[test]
fn every_command_on_the_rack_rig_shows_the_rack_in_mm() {
    let no_handlebar = |what: &str, s: &str| {
        assert!(!s.contains("handlebar"), "{what}: {s}");
    };
    let (code, out, err) = trike(&["check", RIG]);
    assert_eq!(code, 0, "{err}");
    no_handlebar("check", &out);
    for format in ["text", "json"] {
        let (code, out, err) = trike(&["kinematics", RIG, "--format", format]);
        assert_eq!(code, 0, "{err}");
        no_handlebar("kinematics", &out);
        if format == "text" {
            assert!(out.contains("wheel rad per m of rack"), "{out}");
        }
    }
    for format in ["text", "json"] {
        let (code, out, err) = trike(&["sensitivity", RIG, "--format", format]);
        assert_eq!(code, 0, "sensitivity on a rack: {err}");
        assert!(out.contains("wheel.steer_ratio_rad_per_m"), "{out}");
        assert!(!err.contains("singular"), "{err}");
    }
    let (code, _, err) = trike(&["kinematics", RIG, "--clearance"]);
    assert_eq!(code, 0, "{err}");
    for kind in ["travel", "single", "steer", "grid"] {
        let (code, out, err) = trike(&["kinematics", RIG, "--sweep", kind]);
        assert_eq!(code, 0, "{kind}: {err}");
        let header = out.lines().nth(1).unwrap();
        assert!(header.starts_with("rack_mm,"), "{kind}: {header}");
        no_handlebar(kind, &out);
        if kind == "steer" {
            let first: f64 = out
                .lines()
                .nth(2)
                .unwrap()
                .split(',')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!(
                (first + 40.0).abs() < 1e-9,
                "the rack starts at −40 mm: {first}"
            );
        }
    }
    // Two-wheel sweeps do not apply to one corner: a clear error.
    for kind in ["opposite", "tilt"] {
        let (code, _, err) = trike(&["kinematics", RIG, "--sweep", kind]);
        assert_eq!(code, 1);
        assert!(err.contains("does not apply"), "{err}");
    }
    // Static loads need two contacts: an error, not a panic.
    let (code, _, err) = trike(&["springs", RIG]);
    assert_eq!(code, 1);
    assert!(err.contains("contact"), "{err}");
    // A pose error names the rack travel in mm: a rack lock far past the
    // lock-out fails on the way.
    let far = replace(&shipped_text(RIG), "lock_mm = 40", "lock_mm = 600");
    let v = spec::parse_str(&far, Path::new("far.toml")).unwrap();
    let rows = trikelab::kin::run_sweep(&v.front, trikelab::kin::SweepKind::Steer).unwrap();
    let e = rows
        .iter()
        .find_map(|r| r.error.clone())
        .expect("a pose fails past the lock-out");
    assert!(
        e.contains("rack") && e.contains(" mm") && !e.contains('°'),
        "{e}"
    );
}

/// A two-wheel rack vehicle: full lock and clearance poses in mm, the turning
/// radii named and ordered, sensitivity solvable.
#[test]
fn rack_vehicle_full_lock_in_mm_and_turning_radii() {
    let path = write_tmp("rack_vehicle.toml", &rack_vehicle());
    let p = path.to_str().unwrap();
    let (code, out, err) = trike(&["kinematics", p]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("full lock rack 30.0 mm:"), "{out}");
    let (code, json, err) = trike(&["kinematics", p, "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    let lock = &j["sections"][0]["lock"];
    assert_eq!(lock["rack_mm"].as_f64(), Some(30.0));
    assert!(lock.get("handlebar_deg").is_none(), "{lock}");
    let (rear, outer, kerb) = (
        lock["rear_centre_radius_mm"].as_f64().unwrap(),
        lock["outer_front_radius_mm"].as_f64().unwrap(),
        lock["kerb_to_kerb_diameter_mm"].as_f64().unwrap(),
    );
    assert!(rear < outer && (kerb - 2.0 * outer).abs() < 1e-9, "{lock}");
    assert_eq!(lock["turning_radius_mm"].as_f64(), Some(outer));
    let (code, out, err) = trike(&["sensitivity", p]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("front_l.steer_ratio_rad_per_m"), "{out}");
    let (code, out, err) = trike(&["kinematics", p, "--sweep", "steer"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("# section front\nrack_mm,"), "{out}");
    let _ = std::fs::remove_file(path);
}

/// The rear-centre radius is the distance from the turn centre to the rear
/// contact: for the research vehicle (rear wheel on the centreline) it is
/// the outer front radius less the outer front contact's lateral offset,
/// by Pythagoras on the rear-axle line.
#[test]
fn research_turning_radii_are_consistent() {
    let v = spec::load(&root().join("configs/vehicles/research_2f1r.toml")).unwrap();
    let r = trikelab::kin::analyse(&v).unwrap();
    let front = &r.sections[0];
    let k = front.lock.as_ref().unwrap();
    let rear_x = v.rear.wheels[0].design_contact_m().x * 1e3;
    // The outer (right) front wheel at full lock.
    let rows = trikelab::kin::run_sweep(&v.front, trikelab::kin::SweepKind::Steer).unwrap();
    let last = rows.last().unwrap().wheels.as_ref().unwrap();
    let outer = &last[1];
    let (dx, yc) = (outer.contact_mm[0] - rear_x, outer.contact_mm[1]);
    // |centre − outer|² = dx² + (Y − yc)², Y the centre's lateral position.
    let y_centre = yc + (k.outer_front_radius_mm.powi(2) - dx * dx).sqrt();
    assert!(
        (k.rear_centre_radius_mm - y_centre.abs()).abs() < 1e-6,
        "{k:?}"
    );
    assert!(k.rear_centre_radius_mm < k.outer_front_radius_mm);
    // The steer sweep's Ackermann columns at full lock are the lock row's
    // (the two poses are reached along different paths and solved to the
    // 1e-10 residual: they agree to ~1e-5 mm of radius); the sweep is
    // mirror-symmetric (left lock = right lock).
    let c = v.rear.wheels[0].design_contact_m();
    let ranges = trikelab::kin::SweepRanges {
        rear_contact_m: Some([c.x, c.y]),
        ..Default::default()
    };
    let rows =
        trikelab::kin::run_sweep_with(&v.front, trikelab::kin::SweepKind::Steer, &ranges).unwrap();
    let (first, last) = (
        rows[0].ackermann.unwrap(),
        rows.last().unwrap().ackermann.unwrap(),
    );
    assert!((last[0] - k.ideal_outer_deg).abs() < 1e-6 && (last[2] - k.percent_exact).abs() < 1e-5);
    assert!((last[3] - k.rear_centre_radius_mm).abs() < 1e-4, "{last:?}");
    // Magnitudes (the Ackermann figures of a right turn are those of the
    // mirrored left turn).
    for i in 0..4 {
        assert!((first[i] - last[i]).abs() < 1e-4, "{first:?} {last:?}");
    }
    assert!(rows[rows.len() / 2].ackermann.is_none());
}

/// Outputs with closed forms: a parallelogram front (arms parallel and
/// equal, wheels translate relative to the body) rolls its wheels with the
/// body, so camber to the road changes by ∓1°/° and there is no roll steer;
/// the motion ratio is 1/VR and the wheel rate k/VR²; bump toe is bump steer
/// with the toe-in sign of the side.
#[test]
fn rate_outputs_with_closed_forms() {
    let v = spec::load(&root().join("configs/vehicles/reference_2f1r.toml")).unwrap();
    let r = trikelab::kin::analyse(&v).unwrap();
    let front = &r.sections[0];
    let (l, rr) = (&front.rates[0], &front.rates[1]);
    assert!(
        (l.roll_camber_deg_per_deg.unwrap() + 1.0).abs() < 1e-6,
        "{l:?}"
    );
    assert!(
        (rr.roll_camber_deg_per_deg.unwrap() - 1.0).abs() < 1e-6,
        "{rr:?}"
    );
    assert!(l.roll_steer_deg_per_deg.unwrap().abs() < 1e-6);
    for x in &front.ratios {
        assert!((x.motion_ratio * x.velocity_ratio - 1.0).abs() < 1e-12);
    }
    // The rig with a 30 N/mm spring: wheel rate 30 / VR².
    let t = replace(
        &shipped_text(RIG),
        "to = { link = \"body\", point = \"spring_upper\" }",
        "to = { link = \"body\", point = \"spring_upper\" }\nrate_n_per_mm = 30",
    );
    let v = spec::parse_str(&t, Path::new("rate.toml")).unwrap();
    let r = trikelab::kin::analyse(&v).unwrap();
    let s = &r.sections[0];
    let vr = s.ratios[0].velocity_ratio;
    assert!((s.ratios[0].wheel_rate_n_per_mm.unwrap() - 30.0 / (vr * vr)).abs() < 1e-9);
    // Left wheel: toe-in = −steer; °/mm = °/m × 1e-3.
    let w = &s.rates[0];
    let bs = w.bump_steer_deg_per_m.unwrap();
    assert!((w.bump_toe_deg_per_m.unwrap() + bs).abs() < 1e-9 && bs.abs() > 1.0);
    assert!((w.bump_toe_deg_per_mm.unwrap() * 1e3 - w.bump_toe_deg_per_m.unwrap()).abs() < 1e-12);
}

/// Sweep ranges from the command line, in the units of the steering joint,
/// and the new CSV columns; ranges without a sweep are a usage error.
#[test]
fn sweep_ranges_on_the_command_line() {
    let (code, out, err) = trike(&["kinematics", RIG, "--sweep", "steer", "--steer=-30:30:10mm"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().skip(2).collect();
    let rack: Vec<f64> = lines
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(rack.len(), 7);
    for (i, x) in rack.iter().enumerate() {
        assert!((x - (-30.0 + 10.0 * i as f64)).abs() < 1e-9, "{rack:?}");
    }
    let (code, out, err) = trike(&[
        "kinematics",
        "configs/vehicles/research_2f1r.toml",
        "--sweep",
        "travel",
        "--travel=-10:20:5mm",
    ]);
    assert_eq!(code, 0, "{err}");
    let front: Vec<&str> = out
        .split("# section rear")
        .next()
        .unwrap()
        .lines()
        .collect();
    let header: Vec<&str> = front[1].split(',').collect();
    for c in [
        "front_l_mechanical_trail_mm",
        "front_l_kingpin_offset_mm",
        "front_spring_velocity_ratio",
        "beyond_stroke",
    ] {
        assert!(header.contains(&c), "no column {c}");
    }
    assert_eq!(front.len() - 2, 7);
    let vr = header
        .iter()
        .position(|h| *h == "front_spring_velocity_ratio")
        .unwrap();
    let t = header
        .iter()
        .position(|h| *h == "travel_front_l_mm")
        .unwrap();
    let design = front[2..]
        .iter()
        .find(|l| l.split(',').nth(t) == Some("0"))
        .unwrap();
    let v: f64 = design.split(',').nth(vr).unwrap().parse().unwrap();
    assert!((v - 1.165).abs() < 5e-4, "{v}");
    let (code, out, err) = trike(&[
        "kinematics",
        "configs/vehicles/research_2f1r.toml",
        "--sweep",
        "tilt",
        "--roll=10:30:10",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().skip(2).count(), 3);
    let (code, _, err) = trike(&["kinematics", RIG, "--travel=-10:10:1mm"]);
    assert_eq!(code, 2);
    assert!(err.contains("--sweep"), "{err}");
    let (code, _, err) = trike(&[
        "kinematics",
        RIG,
        "--sweep",
        "travel",
        "--travel=-10mm:10:1m",
    ]);
    assert_eq!(code, 2, "{err}");
}

/// Side view: the reference rear swing arm pivots about y at x −900, z 330
/// mm, its contact at x −1490: side-view centre at the pivot, swing arm
/// 590 mm, anti angle atan(330/590), anti-lift 100 tanθ L/h with the
/// wheelbase and centre-of-mass height summed here from the file. The front
/// arms have x-parallel axes: side-view centre at infinity, no anti-dive.
#[test]
fn side_view_geometry_of_the_reference_trike() {
    let v = spec::load(&root().join("configs/vehicles/reference_2f1r.toml")).unwrap();
    let r = trikelab::kin::analyse(&v).unwrap();
    let rear = r.sections.iter().find(|s| s.section == "rear").unwrap();
    let sv = &rear.side_view[0];
    let ic = sv.ic_mm.unwrap();
    assert!(
        (ic[0] + 900.0).abs() < 1e-9 && (ic[1] - 330.0).abs() < 1e-9,
        "{ic:?}"
    );
    let c = v.rear.wheels[0].design_contact_m();
    assert!((sv.swing_arm_length_mm.unwrap() - (c.x * 1e3 + 900.0).abs()).abs() < 1e-9);
    let theta = (330.0f64).atan2(-900.0 - c.x * 1e3);
    assert!(
        (sv.anti_angle_deg - theta.to_degrees()).abs() < 1e-9,
        "{sv:?}"
    );
    let mut m = 0.0;
    let mut mz = 0.0;
    for p in &v.parts {
        m += p.mass_kg;
        mz += p.mass_kg * p.com_m.z;
    }
    for w in v.front.wheels.iter().chain(&v.rear.wheels) {
        m += w.mass_kg;
        mz += w.mass_kg * w.center_m.z;
    }
    let front_x: f64 = v
        .front
        .wheels
        .iter()
        .map(|w| w.design_contact_m().x)
        .sum::<f64>()
        / 2.0;
    let (wb, h) = (front_x - c.x, mz / m);
    let want = 100.0 * theta.tan() * wb / h;
    assert!(
        (sv.anti_percent.unwrap() - want).abs() < 1e-9 * want,
        "{sv:?} vs {want}"
    );
    let front = r.sections.iter().find(|s| s.section == "front").unwrap();
    for sv in &front.side_view {
        assert!(
            sv.ic_mm.is_none() && sv.anti_angle_deg.abs() < 1e-9,
            "{sv:?}"
        );
    }
}

/// Hub trail: with the contact under the wheel centre (no camber or steer
/// at the design position) the steering axis is `h tan(caster)` further
/// back at the centre's height h than on the road: hub trail = ground trail
/// − h tan(caster).
#[test]
fn hub_trail_from_ground_trail_and_caster() {
    for name in ["research_2f1r", "reference_2f1r"] {
        let v = spec::load(&root().join(format!("configs/vehicles/{name}.toml"))).unwrap();
        let r = trikelab::kin::analyse(&v).unwrap();
        for w in &r.sections[0].wheels {
            let h = w.center_mm[2] - w.contact_mm[2];
            let want = w.ground_trail_mm - h * w.caster_deg.to_radians().tan();
            assert!(
                (w.hub_trail_mm - want).abs() < 1e-9,
                "{name} {}: {} vs {want}",
                w.wheel,
                w.hub_trail_mm
            );
        }
    }
}

//! Rendering of the kinematics reports: the design report and the
//! sensitivity table as text, sweeps as CSV and SVG plots
//! ([`crate::plot`]), the clearance check as text. Pure functions of the
//! reports; the bytes are part of the CLI's interface (golden tests).

use crate::plot::{Series, line_plot};
use crate::spec::Section;
use crate::vehicle::kinematics::{
    ClearanceRow, KinematicsReport, Role, SectionKinematics, SensitivityReport, SweepKind,
    SweepRow, WheelRow,
};
use std::fmt::Write as _;

/// Renders the design report for a designer.
pub fn render_text(r: &KinematicsReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Kinematics — {} (design position; ISO 8855; deg, mm)",
        r.vehicle
    );
    let parts: [fn(&mut String, &SectionKinematics); 9] = [
        section_head,
        wheel_lines,
        rate_lines,
        ic_lines,
        side_view_lines,
        roll_centre_lines,
        ratio_lines,
        change_lines,
        lock_line,
    ];
    for s in &r.sections {
        for part in parts {
            part(&mut o, s);
        }
    }
    o
}

/// The drivers, mobility and design residual of a section.
fn section_head(o: &mut String, s: &SectionKinematics) {
    let _ = writeln!(
        o,
        "[{}] drivers: {}",
        s.section,
        s.drivers
            .iter()
            .map(|d| match d {
                Role::Steer => "steering input".to_string(),
                Role::Travel(w) => format!("travel {w}"),
                Role::Hold(j) => format!("{j} held"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        o,
        "  mobility: numeric {} + {} passive (reduced) = {}; Grübler {} with {} passive → {}",
        s.numeric_dof,
        s.reduced_passive.len(),
        s.numeric_dof + s.reduced_passive.len(),
        s.grubler_dof,
        s.grubler_passive,
        if s.mobility_agrees {
            "agree"
        } else {
            "DIFFER (special geometry)"
        }
    );
    let _ = writeln!(o, "  design closure residual {:.1e}", s.design_residual);
}

/// Design geometry of each wheel.
fn wheel_lines(o: &mut String, s: &SectionKinematics) {
    for w in &s.wheels {
        let _ = writeln!(
            o,
            "  {:<10} steer {:+.3} toe {:+.3} camber {:+.3} caster {:.3} KPI {:.3} trail {:.1} (normal {:.1}) scrub {:.1} offset {:.1} hub trail {:.1}",
            w.wheel,
            w.steer_deg,
            w.toe_deg,
            w.camber_deg,
            w.caster_deg,
            w.kpi_deg,
            w.ground_trail_mm,
            w.mechanical_trail_mm,
            w.scrub_radius_mm,
            w.kingpin_offset_mm,
            w.hub_trail_mm
        );
    }
}

/// Rates of each wheel.
fn rate_lines(o: &mut String, s: &SectionKinematics) {
    for rr in &s.rates {
        let f = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:+.3} °/m"));
        let _ = write!(
            o,
            "  {:<10} bump steer {}, camber gain {}",
            rr.wheel,
            f(rr.bump_steer_deg_per_m),
            f(rr.camber_gain_deg_per_m)
        );
        if let Some(t) = rr.bump_toe_deg_per_mm {
            let _ = write!(o, ", bump toe {t:+.5} °/mm (toe-in positive)");
        }
        if let (Some(a), Some(b)) = (rr.roll_steer_deg_per_deg, rr.roll_camber_deg_per_deg) {
            let _ = write!(
                o,
                ", roll steer {a:+.4} °/°, roll camber {b:+.4} °/° (to the road)"
            );
        }
        if let Some(k) = rr.steer_ratio {
            let _ = write!(
                o,
                ", steer gain {k:.4} ({})",
                if s.rack_steering {
                    "wheel rad per m of rack"
                } else {
                    "wheel rad per rad of handlebar"
                }
            );
        }
        let _ = writeln!(o);
    }
}

/// Front-view instant centres.
fn ic_lines(o: &mut String, s: &SectionKinematics) {
    for ic in &s.instant_centres {
        match (ic.ic_mm, ic.at_infinity_direction) {
            (Some(p), _) => {
                let _ = write!(
                    o,
                    "  {:<10} front-view IC at y {:.1} z {:.1} mm",
                    ic.wheel, p[0], p[1]
                );
            }
            (_, Some(d)) => {
                let _ = write!(
                    o,
                    "  {:<10} front-view IC at infinity (arms parallel, direction {:.3}, {:.3})",
                    ic.wheel, d[0], d[1]
                );
            }
            _ => {}
        }
        if let Some(m) = ic.tie_rod_misalignment {
            let _ = write!(o, "; tie rod off by {m:.3} {}", ic.misalignment_unit);
        }
        let _ = writeln!(o);
    }
}

/// Side-view geometry.
fn side_view_lines(o: &mut String, s: &SectionKinematics) {
    for sv in &s.side_view {
        let _ = write!(
            o,
            "  {:<10} side-view IC {}",
            sv.wheel,
            sv.ic_mm.map_or("at infinity".to_string(), |p| format!(
                "at x {:.1} z {:.1} mm (swing arm {:.1} mm)",
                p[0],
                p[1],
                sv.swing_arm_length_mm.unwrap_or(f64::NAN)
            ))
        );
        if let Some(f) = sv.front_view_swing_arm_length_mm {
            let _ = write!(o, ", front-view swing arm {f:.1} mm");
        }
        let _ = write!(o, ", anti angle {:+.2}°", sv.anti_angle_deg);
        if let Some(a) = sv.anti_percent {
            let _ = write!(
                o,
                ", {} {a:+.1} % (all braking on this axle)",
                if s.section == "front" {
                    "anti-dive"
                } else {
                    "anti-lift"
                }
            );
        }
        let _ = writeln!(o);
    }
}

/// Roll centres and their migration.
fn roll_centre_lines(o: &mut String, s: &SectionKinematics) {
    if let Some(rc) = &s.roll_centres {
        let p = |x: Option<[f64; 2]>| {
            x.map_or("at infinity".to_string(), |p| {
                format!("at y {:.1} z {:.1} mm", p[0], p[1])
            })
        };
        let range = |x: Option<[f64; 2]>| {
            x.map_or("—".to_string(), |r| {
                format!("{:.1} … {:.1} mm", r[0], r[1])
            })
        };
        if rc.geometric.design_mm.is_some() || rc.geometric.height_over_travel_mm.is_some() {
            let _ = writeln!(
                o,
                "  geometric roll centre {} (height over ± stroke {}, over ± 5° roll {})",
                p(rc.geometric.design_mm),
                range(rc.geometric.height_over_travel_mm),
                range(rc.geometric.height_over_roll_mm)
            );
        }
        let _ = writeln!(
            o,
            "  kinematic roll centre {} (height over ± stroke {}, over ± 5° roll {}, lateral {})",
            p(rc.kinematic.design_mm),
            range(rc.kinematic.height_over_travel_mm),
            range(rc.kinematic.height_over_roll_mm),
            range(rc.kinematic.y_over_roll_mm)
        );
    }
}

/// Velocity ratios of springs and dampers.
fn ratio_lines(o: &mut String, s: &SectionKinematics) {
    for v in &s.ratios {
        let _ = write!(
            o,
            "  velocity ratio {:<14} {:.4}",
            v.element, v.velocity_ratio
        );
        if let Some(f) = v.file_value {
            let _ = write!(o, " (file: {f})");
        }
        let _ = write!(o, ", motion ratio {:.4}", v.motion_ratio);
        if let Some(k) = v.wheel_rate_n_per_mm {
            let _ = write!(o, ", wheel rate {k:.2} N/mm");
        }
        let _ = writeln!(o);
    }
}

/// Track, wheelbase and toe changes over the stroke.
fn change_lines(o: &mut String, s: &SectionKinematics) {
    if let Some(t) = s.track_change_mm {
        let _ = writeln!(o, "  largest track change over ± stroke: {t:+.2} mm");
    }
    if let Some(t) = s.contact_x_change_mm {
        let _ = writeln!(
            o,
            "  largest wheelbase change over ± stroke (contact x): {t:+.2} mm"
        );
    }
    if let Some(t) = s.max_toe_change_deg {
        let _ = writeln!(
            o,
            "  largest toe change over ± stroke (parallel travel): {t:.3}°"
        );
    }
}

/// Full lock: Ackermann figures and turning radii.
fn lock_line(o: &mut String, s: &SectionKinematics) {
    if let Some(k) = &s.lock {
        let input = match (k.handlebar_deg, k.rack_mm) {
            (_, Some(r)) => format!("rack {r:.1} mm"),
            (Some(h), _) => format!("{h:.1}°"),
            _ => String::new(),
        };
        let _ = writeln!(
            o,
            "  full lock {}: inner {:.2}° outer {:.2}° (Ackermann {:.2}°, error {:+.2}°, {:.0} % simple / {:.0} % exact); turning radius: rear centre {:.0} mm, outer front contact {:.0} mm; kerb-to-kerb turning circle {:.0} mm",
            input,
            k.inner_deg,
            k.outer_deg,
            k.ideal_outer_deg,
            k.error_deg,
            k.percent_simple,
            k.percent_exact,
            k.rear_centre_radius_mm,
            k.outer_front_radius_mm,
            k.kerb_to_kerb_diameter_mm
        );
    }
}

/// Renders a sensitivity table: rows are hardpoint coordinates, columns the
/// metrics (change per mm of movement).
pub fn render_sensitivity(r: &SensitivityReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "[{}] sensitivity at the design position: change of each metric per +1 mm of hardpoint movement (mirrored hardpoints move on both sides)",
        r.section
    );
    let _ = write!(o, "{:<22}", "hardpoint");
    for m in &r.metrics {
        let _ = write!(o, " {m:>24}");
    }
    let _ = writeln!(o);
    let _ = write!(o, "{:<22}", "(value)");
    for v in &r.values {
        let _ = write!(o, " {v:>24.5}");
    }
    let _ = writeln!(o);
    for (name, d) in &r.rows {
        if d.iter().all(|x| x.abs() < 1e-12) {
            continue;
        }
        let _ = write!(o, "{name:<22}");
        for v in d {
            let _ = write!(o, " {v:>24.6}");
        }
        let _ = writeln!(o);
    }
    o
}

/// Names of the springs and dampers of a section, springs first.
fn elements(s: &Section) -> impl Iterator<Item = &String> {
    s.springs
        .iter()
        .map(|x| &x.name)
        .chain(s.dampers.iter().map(|x| &x.name))
}

/// Per-wheel columns of a sweep CSV, after `<wheel>_`.
const WHEEL_COLUMNS: [&str; 19] = [
    "steer_deg",
    "toe_deg",
    "camber_deg",
    "caster_deg",
    "kpi_deg",
    "ground_trail_mm",
    "scrub_mm",
    "mechanical_trail_mm",
    "kingpin_offset_mm",
    "hub_trail_mm",
    "center_x_mm",
    "center_y_mm",
    "center_z_mm",
    "contact_x_mm",
    "contact_y_mm",
    "contact_z_mm",
    "road_inclination_deg",
    "road_contact_y_mm",
    "road_contact_z_mm",
];

/// CSV of a sweep: one line per pose; columns documented in docs/schema.md
/// (`handlebar_deg`, `travel_<wheel>_mm`…, `tilt_deg`, then per wheel steer, toe,
/// camber, caster, kpi (deg), trail, scrub (mm), centre and contact x y z
/// (mm), then each spring/damper length (mm), iterations, residual, error).
pub fn sweep_csv(s: &Section, rows: &[SweepRow]) -> String {
    let wheels: Vec<&str> = s.wheels.iter().map(|w| w.name.as_str()).collect();
    let steer_cols = rows.iter().any(|r| !r.wheel_lift_mm.is_empty());
    let mut o = csv_header(s, &wheels, steer_cols);
    for r in rows {
        csv_row(&mut o, s, r, wheels.len(), steer_cols);
    }
    o
}

fn csv_header(s: &Section, wheels: &[&str], steer_cols: bool) -> String {
    let rack = s.steering.as_ref().is_some_and(|x| x.rack_lock_m.is_some());
    let mut o = String::from(if rack { "rack_mm" } else { "handlebar_deg" });
    for w in wheels {
        let _ = write!(o, ",travel_{w}_mm");
    }
    o.push_str(",tilt_deg");
    for w in wheels {
        for c in WHEEL_COLUMNS {
            let _ = write!(o, ",{w}_{c}");
        }
    }
    for e in elements(s) {
        let _ = write!(o, ",{e}_length_mm");
    }
    for e in elements(s) {
        let _ = write!(o, ",{e}_velocity_ratio");
    }
    if steer_cols {
        o.push_str(
            ",ideal_outer_deg,ackermann_error_deg,ackermann_percent_exact,rear_centre_radius_mm",
        );
        for w in wheels {
            let _ = write!(o, ",{w}_lift_mm");
        }
    }
    o.push_str(",iterations,residual,error,limits,beyond_stroke\n");
    o
}

fn csv_wheels(o: &mut String, r: &SweepRow, n_wheels: usize) {
    let Some(ws) = &r.wheels else {
        for _ in 0..19 * n_wheels {
            o.push(',');
        }
        return;
    };
    for (k, w) in ws.iter().enumerate() {
        let road = r.road.get(k).copied().unwrap_or([f64::NAN; 3]);
        for v in [
            w.steer_deg,
            w.toe_deg,
            w.camber_deg,
            w.caster_deg,
            w.kpi_deg,
            w.ground_trail_mm,
            w.scrub_radius_mm,
            w.mechanical_trail_mm,
            w.kingpin_offset_mm,
            w.hub_trail_mm,
            w.center_mm[0],
            w.center_mm[1],
            w.center_mm[2],
            w.contact_mm[0],
            w.contact_mm[1],
            w.contact_mm[2],
            road[0],
            road[1],
            road[2],
        ] {
            let _ = write!(o, ",{v}");
        }
    }
}

/// Appends `,v`, or an empty field when `v` is not finite.
fn field_or_empty(o: &mut String, v: f64) {
    if v.is_finite() {
        let _ = write!(o, ",{v}");
    } else {
        o.push(',');
    }
}

fn csv_row(o: &mut String, s: &Section, r: &SweepRow, n_wheels: usize, steer_cols: bool) {
    let _ = write!(o, "{}", r.steer_input);
    for &t in &r.travel_mm {
        // A failed pose's travel is unknown: an empty field, never "NaN".
        field_or_empty(o, t);
    }
    let _ = write!(o, ",{}", r.tilt_deg);
    csv_wheels(o, r, n_wheels);
    for v in &r.element_lengths_mm {
        let _ = write!(o, ",{v}");
    }
    for &v in &r.element_velocity_ratios {
        field_or_empty(o, v);
    }
    if r.wheels.is_none() {
        for _ in 0..2 * (s.springs.len() + s.dampers.len()) {
            o.push(',');
        }
    }
    if steer_cols {
        match r.ackermann {
            Some(a) => {
                for v in a {
                    let _ = write!(o, ",{v}");
                }
            }
            None => o.push_str(",,,,"),
        }
        for k in 0..n_wheels {
            match r.wheel_lift_mm.get(k) {
                Some(v) => {
                    let _ = write!(o, ",{v}");
                }
                None => o.push(','),
            }
        }
    }
    let clean = |t: &str| t.replace([',', '\n', '"'], " ");
    let err = clean(r.error.as_deref().unwrap_or(""));
    let lim = clean(&r.limit_violations.join("; "));
    let beyond = clean(&r.beyond_stroke.join("; "));
    let _ = writeln!(
        o,
        ",{},{:.3e},{err},{lim},{beyond}",
        r.iterations, r.residual
    );
}

/// One series per wheel of `y` of its geometry against `x` of the row.
fn per_wheel(
    names: &[String],
    rows: &[SweepRow],
    x: &dyn Fn(&SweepRow, usize) -> f64,
    y: &dyn Fn(&WheelRow) -> f64,
) -> Vec<Series> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| Series {
            name: n.clone(),
            points: rows
                .iter()
                .map(|r| (x(r, i), r.wheels.as_ref().map_or(f64::NAN, |w| y(&w[i]))))
                .collect(),
            dashed: false,
        })
        .collect()
}

/// SVG plots of a sweep: toe and camber against wheel travel (travel,
/// opposite, single sweeps), steer angle of each wheel against the handlebar
/// with the ideal (Ackermann) outer-wheel angle (steer sweeps), camber
/// against tilt (tilt sweeps). Returns (file stem suffix, SVG) pairs.
pub fn sweep_plots(
    s: &Section,
    kind: SweepKind,
    rows: &[SweepRow],
    rear_contact_x_m: f64,
) -> Vec<(String, String)> {
    let names: Vec<String> = s.wheels.iter().map(|w| w.name.clone()).collect();
    let travel = |r: &SweepRow, i: usize| r.travel_mm.get(i).copied().unwrap_or(f64::NAN);
    let key = s.id.key();
    match kind {
        SweepKind::Travel | SweepKind::Opposite | SweepKind::Single => vec![
            (
                "toe".to_string(),
                line_plot(
                    &format!("[{key}] toe vs wheel travel ({kind:?})"),
                    "wheel travel [mm]",
                    "toe-in [deg]",
                    &per_wheel(&names, rows, &travel, &|w| w.toe_deg),
                ),
            ),
            (
                "camber".to_string(),
                line_plot(
                    &format!("[{key}] camber vs wheel travel ({kind:?})"),
                    "wheel travel [mm]",
                    "camber [deg]",
                    &per_wheel(&names, rows, &travel, &|w| w.camber_deg),
                ),
            ),
        ],
        SweepKind::Steer => vec![(
            "steer".to_string(),
            steer_plot(s, &names, rows, rear_contact_x_m),
        )],
        SweepKind::Tilt => {
            // One tilt sweep per handlebar angle, handlebar-major: a series
            // per wheel and angle when there are several.
            let blocks: Vec<&[SweepRow]> = rows
                .chunk_by(|a, b| a.steer_input == b.steer_input)
                .collect();
            let series: Vec<Series> = if blocks.len() > 1 {
                blocks
                    .iter()
                    .flat_map(|block| {
                        let b = block[0].steer_input;
                        per_wheel(&names, block, &|r, _| r.tilt_deg, &|w| w.camber_deg)
                            .into_iter()
                            .map(move |mut x| {
                                x.name = format!("{}, handlebar {b}", x.name);
                                x
                            })
                    })
                    .collect()
            } else {
                per_wheel(&names, rows, &|r, _| r.tilt_deg, &|w| w.camber_deg)
            };
            vec![(
                "camber".to_string(),
                line_plot(
                    &format!("[{key}] camber (relative to the body) vs tilt"),
                    "body tilt [deg]",
                    "camber [deg]",
                    &series,
                ),
            )]
        }
        SweepKind::Grid => Vec::new(),
    }
}

/// Wheel steer against the steering input, with the ideal outer angle of
/// a two-wheel section.
fn steer_plot(s: &Section, names: &[String], rows: &[SweepRow], rear_contact_x_m: f64) -> String {
    let mut series = per_wheel(names, rows, &|r, _| r.steer_input, &|w| w.steer_deg);
    if names.len() == 2 {
        // Ideal outer angle for the inner wheel's angle: cot δo − cot δi = t/L.
        let ideal: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| {
                let w = r.wheels.as_ref()?;
                let (l, rr) = (&w[0], &w[1]);
                let wb = 0.5 * (l.contact_mm[0] + rr.contact_mm[0]) - rear_contact_x_m * 1e3;
                let track = (l.contact_mm[1] - rr.contact_mm[1]).abs();
                let inner = if r.steer_input >= 0.0 {
                    l.steer_deg
                } else {
                    rr.steer_deg
                };
                if inner.abs() < 1e-6 {
                    return Some((r.steer_input, 0.0));
                }
                let di = inner.abs().to_radians();
                let o = (1.0 / (1.0 / di.tan() + track / wb)).atan().to_degrees();
                Some((r.steer_input, o * inner.signum()))
            })
            .collect();
        series.push(Series {
            name: "ideal outer (Ackermann)".into(),
            points: ideal,
            dashed: true,
        });
    }
    let rack = s.steering.as_ref().is_some_and(|x| x.rack_lock_m.is_some());
    line_plot(
        &format!(
            "[{}] wheel steer vs {}",
            s.id.key(),
            if rack { "rack travel" } else { "handlebar" }
        ),
        if rack {
            "rack travel [mm]"
        } else {
            "handlebar angle [deg]"
        },
        "wheel steer [deg]",
        &series,
    )
}

/// The clearance report for a designer.
pub fn render_clearances(rows: &[ClearanceRow]) -> String {
    let mut t = String::from("Clearance over the travel × handlebar envelope (mm)\n");
    for r in rows {
        match r.min_found_mm {
            Some(d) => t.push_str(&format!(
                "  {} – {}: min {d:.1} (required {:.1}) at {}, travel {:+.1} mm, {} poses: {}\n",
                r.parts[0],
                r.parts[1],
                r.min_required_mm,
                match (r.at_handlebar_deg, r.at_rack_mm) {
                    (_, Some(x)) => format!("rack {x:+.1} mm"),
                    (h, None) => format!("handlebar {:+.1}°", h.unwrap_or(0.0)),
                },
                r.at_travel_mm,
                r.poses,
                r.verdict
            )),
            None => t.push_str(&format!(
                "  {} – {}: not computed: {}\n",
                r.parts[0], r.parts[1], r.verdict
            )),
        }
    }
    t
}

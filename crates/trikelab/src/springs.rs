//! `trike springs`: sizes every spring of a vehicle (paper §2.5) by feeding
//! `trike-suspension` the static loads, sprung masses, strokes and velocity
//! ratios of the vehicle file, and lays the results out like the paper's
//! Tables 3–5 (one column per spring, one row per quantity, with its formula).

use crate::lower::{LoadCase, load_inputs};
use crate::spec::{Section, SectionId, Vehicle};
use serde::Serialize;
use std::fmt::Write as _;
use trike_suspension::loads::{StaticLoads, static_loads};
use trike_suspension::sizing::{MotionRatio, SizingOptions, SpringCase, SpringChoice, size_spring};

/// Sizing of one spring, in file units (mm, N/mm, N·s/mm) for reports.
#[derive(Debug, Clone, Serialize)]
pub struct SpringRow {
    /// Spring name.
    pub spring: String,
    /// Section.
    pub section: SectionId,
    /// Wheels whose load it carries.
    pub wheels: Vec<String>,
    /// Full-load wheel force carried, N.
    pub wheel_force_n: f64,
    /// Sprung mass carried, kg.
    pub sprung_mass_kg: f64,
    /// Wheel stroke, mm.
    pub stroke_mm: f64,
    /// Velocity ratio at the design position.
    pub velocity_ratio: f64,
    /// Where the velocity ratio came from.
    pub velocity_ratio_source: String,
    /// Velocity ratio computed from the hardpoints: at the design position,
    /// and its minimum and maximum over ± stroke (None when the linkage
    /// gives none).
    pub velocity_ratio_computed: Option<[f64; 3]>,
    /// Spring compression over the stroke, mm.
    pub stroke_spring_compression_mm: f64,
    /// Spring rate from the stroke, N/mm.
    pub stroke_spring_rate_n_per_mm: f64,
    /// Band frequencies, Hz.
    pub band_hz: [f64; 2],
    /// Wheel rates at the band frequencies, N/mm.
    pub band_wheel_rate_n_per_mm: [f64; 2],
    /// Spring rates at the band frequencies, N/mm.
    pub band_spring_rate_n_per_mm: [f64; 2],
    /// Chosen spring rate, N/mm.
    pub chosen_spring_rate_n_per_mm: f64,
    /// Why.
    pub reason: String,
    /// Wheel rate of the chosen spring, N/mm.
    pub wheel_rate_n_per_mm: f64,
    /// Ride frequency of the chosen spring, Hz.
    pub ride_frequency_hz: f64,
    /// Static sag at full load, mm.
    pub static_sag_mm: f64,
    /// Bump travel left at full load, mm.
    pub bump_left_mm: f64,
    /// Static sag without the rider, mm.
    pub riderless_sag_mm: Option<f64>,
    /// Static sag under the sprung load only (`m·g`, the load the dynamics
    /// preloads the spring with: the unsprung weight rests on the tires),
    /// mm; the full-load sag above includes the unsprung weight, as the
    /// paper's stroke criterion does.
    pub sprung_sag_mm: Option<f64>,
    /// Damping ratio asked for.
    pub damping_ratio: Option<f64>,
    /// Damper coefficient at the damper, N·s/mm.
    pub damper_n_s_per_mm: Option<f64>,
}

/// A spring that could not be sized, and why.
#[derive(Debug, Clone, Serialize)]
pub struct SpringProblem {
    /// Spring name.
    pub spring: String,
    /// Why it was not sized.
    pub problem: String,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct SpringsReport {
    /// Vehicle.
    pub vehicle: String,
    /// Conventions used.
    pub conventions: String,
    /// Gravity, m/s².
    pub gravity_mps2: f64,
    /// Sized springs.
    pub springs: Vec<SpringRow>,
    /// Springs not sized.
    pub problems: Vec<SpringProblem>,
}

/// Sizes every spring of `v`. A spring that cannot be sized is reported in
/// `problems` and the others go on.
pub fn size_springs(
    v: &Vehicle,
    band_hz: (f64, f64),
    opt: &SizingOptions,
) -> Result<SpringsReport, String> {
    size_springs_with(v, band_hz, opt, &|s, element| {
        crate::kin::velocity_ratio_curve(s, element)
    })
}

/// The velocity-ratio curve of a section's spring or damper over its
/// stroke: `(wheel travel m, ratio)` points.
pub type RatioCurve<'a> = &'a dyn Fn(&Section, &str) -> Result<Vec<(f64, f64)>, String>;

/// [`size_springs`] with the velocity-ratio curves from `curve` (the
/// library API passes its cached kinematic lowering of each section).
pub fn size_springs_with(
    v: &Vehicle,
    band_hz: (f64, f64),
    opt: &SizingOptions,
    curve: RatioCurve<'_>,
) -> Result<SpringsReport, String> {
    let loads = |case| {
        let (items, contacts) = load_inputs(v, case);
        static_loads(&items, &contacts, v.gravity_mps2).map(|l| (l, contacts))
    };
    let (full, contacts) = loads(LoadCase::FullLoad).map_err(|e| format!("static loads: {e}"))?;
    let riderless = loads(LoadCase::RiderLess).ok().map(|(l, _)| l);
    let mut springs = Vec::new();
    let mut problems = Vec::new();
    for s in v.sections() {
        let n = s.springs.len();
        for sp in &s.springs {
            match size_one(
                v,
                s,
                sp,
                n,
                &full,
                riderless.as_ref(),
                &contacts,
                band_hz,
                opt,
                curve,
            ) {
                Ok(row) => springs.push(row),
                Err(problem) => problems.push(SpringProblem {
                    spring: sp.name.clone(),
                    problem,
                }),
            }
        }
    }
    Ok(SpringsReport {
        vehicle: v.name.clone(),
        conventions: opt.label.to_string(),
        gravity_mps2: v.gravity_mps2,
        springs,
        problems,
    })
}

#[allow(clippy::too_many_arguments)]
fn size_one(
    v: &Vehicle,
    s: &Section,
    sp: &crate::spec::Spring,
    n_springs: usize,
    full: &StaticLoads,
    riderless: Option<&StaticLoads>,
    contacts: &[trike_suspension::loads::Contact],
    band_hz: (f64, f64),
    opt: &SizingOptions,
    curve: RatioCurve<'_>,
) -> Result<SpringRow, String> {
    let axle = |l: &StaticLoads| match s.id {
        SectionId::Front => l.front,
        SectionId::Rear => l.rear,
    };
    // The springs of a section share the axle equally: one shared spring
    // carries all the section's wheels, one spring per side half of them.
    let share = 1.0 / n_springs as f64;
    let a = axle(full);
    // The velocity ratio: the kinematics' curve over the stroke when the
    // linkage gives one; the file's design value takes precedence when typed
    // (and is compared with the computed one in the report).
    let computed = curve(s, &sp.name);
    let (motion_ratio, vr, source) = match (sp.velocity_ratio, &computed) {
        (Some(v), _) => (
            MotionRatio::constant(v).map_err(|e| e.to_string())?,
            v,
            "vehicle file (design value)".to_string(),
        ),
        (None, Ok(curve)) => {
            let (t, r): (Vec<f64>, Vec<f64>) = curve.iter().copied().unzip();
            let c =
                trike_suspension::sizing::MotionRatioCurve::new(t, r).map_err(|e| e.to_string())?;
            let m = MotionRatio::Curve(c);
            let v0 = m.at(0.0).map_err(|e| e.to_string())?;
            (
                m,
                v0,
                "computed from the hardpoints (trike-kinematics), curve over ± stroke".to_string(),
            )
        }
        (None, Err(e)) => {
            return Err(format!(
                "spring `{}` has no velocity_ratio in the file and the kinematics could not compute one: {e}",
                sp.name
            ));
        }
    };
    let computed_range = computed.ok().map(|c| {
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, r)| {
                (a.min(*r), b.max(*r))
            });
        let at0 = c
            .iter()
            .find(|(t, _)| t.abs() < 1e-12)
            .map_or(f64::NAN, |(_, r)| *r);
        [at0, lo, hi]
    });
    let stroke = s.stroke_m.ok_or_else(|| {
        format!(
            "[{}] has no stroke_mm: the stroke sizing needs the maximum wheel stroke",
            s.id.key()
        )
    })?;
    let damper = s
        .dampers
        .iter()
        .find(|d| d.from.point == sp.from.point && d.to.point == sp.to.point)
        .and_then(|d| d.damping_ratio);
    let case = SpringCase {
        name: sp.name.clone(),
        wheel_force_n: a.load_n * share,
        sprung_mass_kg: a.sprung_kg * share,
        stroke_m: stroke,
        motion_ratio,
        preload_n: sp.preload_n.unwrap_or(0.0),
    };
    let c: SpringChoice = size_spring(&case, band_hz, damper, opt).map_err(|e| e.to_string())?;
    // The rider-less sag along the same relation as the full-load one
    // (`trike_suspension::sizing::static_sag`).
    let riderless_sag_mm = riderless.and_then(|l| {
        let rc = SpringCase {
            wheel_force_n: axle(l).load_n * share,
            ..case.clone()
        };
        trike_suspension::sizing::static_sag(&rc, c.chosen_rate_n_per_m)
            .ok()
            .map(|x| x * 1e3)
    });
    let sprung_sag_mm = {
        let sc = SpringCase {
            wheel_force_n: case.sprung_mass_kg * v.gravity_mps2,
            ..case.clone()
        };
        trike_suspension::sizing::static_sag(&sc, c.chosen_rate_n_per_m)
            .ok()
            .map(|x| x * 1e3)
    };
    let wheels = v
        .wheels()
        .filter(|(sec, _)| sec.id == s.id)
        .map(|(_, w)| w.name.clone())
        .filter(|w| contacts.iter().any(|c| &c.name == w))
        .collect();
    Ok(SpringRow {
        spring: sp.name.clone(),
        section: s.id,
        wheels,
        wheel_force_n: case.wheel_force_n,
        sprung_mass_kg: case.sprung_mass_kg,
        stroke_mm: stroke * 1e3,
        velocity_ratio: vr,
        velocity_ratio_source: source,
        velocity_ratio_computed: computed_range,
        stroke_spring_compression_mm: c.stroke.spring_compression_m * 1e3,
        stroke_spring_rate_n_per_mm: c.stroke.spring_rate_n_per_m * 1e-3,
        band_hz: [c.band[0].frequency_hz, c.band[1].frequency_hz],
        band_wheel_rate_n_per_mm: [
            c.band[0].wheel_rate_n_per_m * 1e-3,
            c.band[1].wheel_rate_n_per_m * 1e-3,
        ],
        band_spring_rate_n_per_mm: [
            c.band[0].spring_rate_n_per_m * 1e-3,
            c.band[1].spring_rate_n_per_m * 1e-3,
        ],
        chosen_spring_rate_n_per_mm: c.chosen_rate_n_per_m * 1e-3,
        reason: c.reason.explain().to_string(),
        wheel_rate_n_per_mm: c.wheel_rate_n_per_m * 1e-3,
        ride_frequency_hz: c.ride_frequency_hz,
        static_sag_mm: c.static_sag_m * 1e3,
        // `+ 0.0` turns a −0.0 into 0.0 for printing.
        bump_left_mm: c.bump_left_m * 1e3 + 0.0,
        riderless_sag_mm,
        sprung_sag_mm,
        damping_ratio: damper,
        damper_n_s_per_mm: c.damper.map(|d| d.damper_n_s_per_m * 1e-3),
    })
}

/// Renders the report as the table a designer reads.
pub fn render_text(r: &SpringsReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Spring sizing — {} (paper §2.5; g = {} m/s²; {})",
        r.vehicle, r.gravity_mps2, r.conventions
    );
    if !r.springs.is_empty() {
        fn row(o: &mut String, label: &str, formula: &str, cells: Vec<String>) {
            let _ = write!(o, "  {label:<34}");
            for c in cells {
                let _ = write!(o, "{c:>18}");
            }
            let _ = writeln!(o, "   {formula}");
        }
        let f = |x: f64, d: usize| format!("{x:.d$}");
        let s = &r.springs;
        row(
            &mut o,
            "spring",
            "",
            s.iter().map(|x| x.spring.clone()).collect(),
        );
        row(
            &mut o,
            "wheels carried",
            "",
            s.iter().map(|x| x.wheels.join("+")).collect(),
        );
        row(
            &mut o,
            "full-load wheel force F [N]",
            "Table 3; static loads",
            s.iter().map(|x| f(x.wheel_force_n, 2)).collect(),
        );
        row(
            &mut o,
            "sprung mass m [kg]",
            "Table 4; axle load/g − unsprung",
            s.iter().map(|x| f(x.sprung_mass_kg, 2)).collect(),
        );
        row(
            &mut o,
            "wheel stroke s [mm]",
            "vehicle file",
            s.iter().map(|x| f(x.stroke_mm, 2)).collect(),
        );
        row(
            &mut o,
            "velocity ratio VR (used)",
            "Eq. 3; source below",
            s.iter().map(|x| f(x.velocity_ratio, 4)).collect(),
        );
        row(
            &mut o,
            "VR computed at design",
            "trike-kinematics",
            s.iter()
                .map(|x| x.velocity_ratio_computed.map_or("—".into(), |c| f(c[0], 4)))
                .collect(),
        );
        row(
            &mut o,
            "VR computed, min–max",
            "over ± stroke",
            s.iter()
                .map(|x| {
                    x.velocity_ratio_computed
                        .map_or("—".into(), |c| format!("{:.3}–{:.3}", c[1], c[2]))
                })
                .collect(),
        );
        let _ = writeln!(o, "  — from the wheel stroke (§2.5.1)");
        row(
            &mut o,
            "spring compression [mm]",
            "δs = ∫₀ˢ dx / VR (= s / VR)",
            s.iter()
                .map(|x| f(x.stroke_spring_compression_mm, 2))
                .collect(),
        );
        row(
            &mut o,
            "spring rate [N/mm]",
            "k = F·VR(s) / δs (= F·VR² / s)",
            s.iter()
                .map(|x| f(x.stroke_spring_rate_n_per_mm, 2))
                .collect(),
        );
        let _ = writeln!(
            o,
            "  — from the sprung-mass frequency (§2.5.2, Eq. 4; Table 5)"
        );
        for i in 0..2 {
            let hz = s[0].band_hz[i];
            row(
                &mut o,
                &format!("wheel rate at {hz} Hz [N/mm]"),
                "kw = m (2π f)²",
                s.iter()
                    .map(|x| f(x.band_wheel_rate_n_per_mm[i], 3))
                    .collect(),
            );
        }
        for i in 0..2 {
            let hz = s[0].band_hz[i];
            row(
                &mut o,
                &format!("spring rate at {hz} Hz [N/mm]"),
                "k = kw · VR²",
                s.iter()
                    .map(|x| f(x.band_spring_rate_n_per_mm[i], 3))
                    .collect(),
            );
        }
        let _ = writeln!(o, "  — choice");
        row(
            &mut o,
            "chosen spring rate [N/mm]",
            "see reasons below",
            s.iter()
                .map(|x| f(x.chosen_spring_rate_n_per_mm, 2))
                .collect(),
        );
        row(
            &mut o,
            "wheel rate [N/mm]",
            "kw = k / VR²",
            s.iter().map(|x| f(x.wheel_rate_n_per_mm, 3)).collect(),
        );
        row(
            &mut o,
            "ride frequency [Hz]",
            "f = √(kw/m) / 2π",
            s.iter().map(|x| f(x.ride_frequency_hz, 3)).collect(),
        );
        row(
            &mut o,
            "static sag, full load [mm]",
            "(P + k·δs(x)) / VR(x) = F",
            s.iter().map(|x| f(x.static_sag_mm, 2)).collect(),
        );
        row(
            &mut o,
            "bump travel left [mm]",
            "s − sag",
            s.iter().map(|x| f(x.bump_left_mm, 2)).collect(),
        );
        row(
            &mut o,
            "static sag, rider-less [mm]",
            "",
            s.iter()
                .map(|x| x.riderless_sag_mm.map_or("—".into(), |v| f(v, 2)))
                .collect(),
        );
        row(
            &mut o,
            "static sag, sprung load m·g [mm]",
            "as the dynamics preloads: the unsprung weight rests on the tires",
            s.iter()
                .map(|x| x.sprung_sag_mm.map_or("—".into(), |v| f(v, 2)))
                .collect(),
        );
        row(
            &mut o,
            "damper [N·s/mm]",
            "c = 2ζ√(kw m)·VR²",
            s.iter()
                .map(|x| match (x.damper_n_s_per_mm, x.damping_ratio) {
                    (Some(c), Some(z)) => format!("{c:.3} (ζ {z})"),
                    _ => "—".into(),
                })
                .collect(),
        );
        for x in s {
            let _ = writeln!(
                o,
                "  {}: velocity ratio: {}",
                x.spring, x.velocity_ratio_source
            );
            let _ = writeln!(o, "  {}: {}", x.spring, x.reason);
            if x.bump_left_mm <= 1e-6 {
                let _ = writeln!(
                    o,
                    "  {}: note: sized by the stroke criterion, the fully loaded wheel sits at the end of its stroke; preload or a stiffer spring leaves bump travel",
                    x.spring
                );
            }
        }
    }
    for p in &r.problems {
        // The reason is reported as an error on standard error (cli); the
        // table only marks the spring.
        let _ = writeln!(o, "  not sized: {} (see the error)", p.spring);
    }
    o
}

//! The Serialize reports of the kinematics analyses (report units: deg,
//! mm) and their conversion from the SI results of
//! `trike_kinematics::analysis`. The JSON of every type is part of the CLI's
//! interface (docs/schema.md, the golden tests).

use crate::spec::Section;
use serde::Serialize;
use trike_kinematics::analysis::{self as ka, design, sweep};
use trike_kinematics::linkage::Reduced;
use trike_kinematics::metrics::{self, FrontViewPoint};

/// The role of a driven coordinate.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Handlebar angle, rad.
    Steer,
    /// Wheel centre height above its design height, m.
    Travel(String),
    /// Joint held at an angle, rad.
    Hold(String),
}

/// Geometry of one wheel, in report units (deg, mm).
#[derive(Debug, Clone, Serialize)]
pub struct WheelRow {
    /// Wheel.
    pub wheel: String,
    /// Steer, deg (left positive).
    pub steer_deg: f64,
    /// Toe-in, deg.
    pub toe_deg: f64,
    /// Camber, deg.
    pub camber_deg: f64,
    /// Caster, deg.
    pub caster_deg: f64,
    /// Kingpin inclination, deg.
    pub kpi_deg: f64,
    /// Ground trail, mm.
    pub ground_trail_mm: f64,
    /// Mechanical (normal) trail, mm.
    pub mechanical_trail_mm: f64,
    /// Scrub radius, mm.
    pub scrub_radius_mm: f64,
    /// Kingpin offset at the wheel centre, mm.
    pub kingpin_offset_mm: f64,
    /// Hub trail (steering axis ahead of the wheel centre at its height), mm.
    pub hub_trail_mm: f64,
    /// Wheel centre, mm.
    pub center_mm: [f64; 3],
    /// Contact point, mm.
    pub contact_mm: [f64; 3],
}

fn wheel_row(name: &str, g: &metrics::WheelGeometry) -> WheelRow {
    WheelRow {
        wheel: name.to_string(),
        steer_deg: g.steer_rad.to_degrees(),
        toe_deg: g.toe_rad.to_degrees(),
        camber_deg: g.camber_rad.to_degrees(),
        caster_deg: g.caster_rad.to_degrees(),
        kpi_deg: g.kpi_rad.to_degrees(),
        ground_trail_mm: g.ground_trail_m * 1e3,
        mechanical_trail_mm: g.mechanical_trail_m * 1e3,
        scrub_radius_mm: g.scrub_radius_m * 1e3,
        kingpin_offset_mm: g.kingpin_offset_m * 1e3,
        hub_trail_mm: g.hub_trail_m * 1e3,
        center_mm: [g.center_m.x * 1e3, g.center_m.y * 1e3, g.center_m.z * 1e3],
        contact_mm: [
            g.contact_m.x * 1e3,
            g.contact_m.y * 1e3,
            g.contact_m.z * 1e3,
        ],
    }
}

/// Rates of one wheel at the design position.
#[derive(Debug, Clone, Serialize)]
pub struct RateRow {
    /// Wheel.
    pub wheel: String,
    /// Bump steer, deg per m of the wheel's own travel (None when the
    /// wheel's travel is not a driven coordinate).
    pub bump_steer_deg_per_m: Option<f64>,
    /// Bump steer as toe change, deg per m of the wheel's own travel
    /// (toe-in positive on both sides, as LSA and Adams/Car report it).
    pub bump_toe_deg_per_m: Option<f64>,
    /// The same, deg per mm.
    pub bump_toe_deg_per_mm: Option<f64>,
    /// Camber gain, deg per m of the wheel's own travel.
    pub camber_gain_deg_per_m: Option<f64>,
    /// Steer ratio: wheel steer per handlebar angle (None without steering).
    pub steer_ratio: Option<f64>,
    /// Roll steer: wheel steer (relative to the body) per degree of body
    /// roll with both wheels on the road, deg/deg (two-wheel sections).
    pub roll_steer_deg_per_deg: Option<f64>,
    /// Roll camber: camber relative to the road per degree of body roll,
    /// deg/deg (two-wheel sections).
    pub roll_camber_deg_per_deg: Option<f64>,
}

/// Front-view instant centre and tie-rod alignment of a wheel carrier.
#[derive(Debug, Clone, Serialize)]
pub struct InstantCentreRow {
    /// Wheel.
    pub wheel: String,
    /// The instant centre (y, z) in mm, or None when at infinity.
    pub ic_mm: Option<[f64; 2]>,
    /// Direction (y, z) of the parallel arms when at infinity.
    pub at_infinity_direction: Option<[f64; 2]>,
    /// Tie rod: distance of its line from the centre (mm), or angle to the
    /// arms (deg) when the centre is at infinity.
    pub tie_rod_misalignment: Option<f64>,
    /// Unit of `tie_rod_misalignment`.
    pub misalignment_unit: &'static str,
}

/// Side-view geometry of one wheel (docs/conventions.md).
#[derive(Debug, Clone, Serialize)]
pub struct SideViewRow {
    /// Wheel.
    pub wheel: String,
    /// Side-view instant centre (x, z) mm, in the plane through the wheel
    /// centre; None when at infinity (arms parallel in side view).
    pub ic_mm: Option<[f64; 2]>,
    /// Side-view swing-arm length: longitudinal distance from the contact
    /// to the instant centre, mm (None at infinity).
    pub swing_arm_length_mm: Option<f64>,
    /// Front-view swing-arm length: lateral distance from the contact to the
    /// front-view instant centre, mm (None without one or at infinity).
    pub front_view_swing_arm_length_mm: Option<f64>,
    /// Anti angle: the slope of the line from the contact to the side-view
    /// instant centre, deg, positive when it rises towards the vehicle's
    /// middle (behind a front wheel, ahead of a rear one); with the centre
    /// at infinity the arms' side-view slope, same sign.
    pub anti_angle_deg: f64,
    /// Anti-dive (front) or anti-lift (rear) under braking with outboard
    /// brakes, all the braking on this axle: 100 tan(anti angle) L / h, %
    /// (L wheelbase, h centre-of-mass height of the parts and wheels); None
    /// without a wheelbase (a corner rig).
    pub anti_percent: Option<f64>,
}

/// Velocity ratio of a spring or damper.
#[derive(Debug, Clone, Serialize)]
pub struct RatioRow {
    /// Element.
    pub element: String,
    /// Wheel velocity over compression velocity when every wheel of the
    /// section moves together (parallel travel), at the design position.
    pub velocity_ratio: f64,
    /// Installation (motion) ratio: compression per unit of wheel travel,
    /// 1 / velocity ratio.
    pub motion_ratio: f64,
    /// Wheel rate of a spring with a rate in the file: rate / VR², N/mm
    /// (each wheel of the section moving together; dampers: None).
    pub wheel_rate_n_per_mm: Option<f64>,
    /// Design value typed in the file, if any.
    pub file_value: Option<f64>,
}

/// Steering at full lock.
#[derive(Debug, Clone, Serialize)]
pub struct LockRow {
    /// Handlebar angle, deg (handlebar steering; absent for a rack).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub handlebar_deg: Option<f64>,
    /// Rack travel, mm (rack steering; absent for a handlebar).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rack_mm: Option<f64>,
    /// Inner wheel steer, deg.
    pub inner_deg: f64,
    /// Outer wheel steer, deg.
    pub outer_deg: f64,
    /// Ideal (Ackermann) outer steer, deg.
    pub ideal_outer_deg: f64,
    /// Ackermann error (outer − ideal), deg.
    pub error_deg: f64,
    /// Ackermann percentage, simple definition.
    pub percent_simple: f64,
    /// Ackermann percentage, exact definition.
    pub percent_exact: f64,
    /// Turning radius of the outer front contact point, mm (the same figure
    /// as `outer_front_radius_mm`; the name study files read).
    pub turning_radius_mm: f64,
    /// Turning radius of the outer front contact point about the turn
    /// centre, mm.
    pub outer_front_radius_mm: f64,
    /// Turning radius of the rear contact (the rear-centre radius the
    /// paper's requirement reads), mm.
    pub rear_centre_radius_mm: f64,
    /// Kerb-to-kerb turning circle (diameter), mm.
    pub kerb_to_kerb_diameter_mm: f64,
}

/// One roll centre of a two-wheel section and its migration.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RollCentre {
    /// At the design position, (y, z) mm; None at infinity or undefined.
    pub design_mm: Option<[f64; 2]>,
    /// Range (min, max) of its height over ± stroke of parallel travel, mm.
    pub height_over_travel_mm: Option<[f64; 2]>,
    /// Range of its height above the road over ± 5° of body roll (both
    /// wheels on the road, as in the tilt sweep), mm.
    pub height_over_roll_mm: Option<[f64; 2]>,
    /// Range of its lateral position (body y) over that roll, mm.
    pub y_over_roll_mm: Option<[f64; 2]>,
}

/// Geometric and kinematic roll centres of a two-wheel section
/// (docs/models.md).
#[derive(Debug, Clone, Serialize)]
pub struct RollCentreRow {
    /// Geometric: where the lines from each contact through its carrier's
    /// front-view instant centre cross.
    pub geometric: RollCentre,
    /// Kinematic: the point the body rolls about for a small roll with both
    /// contacts on the road and not sliding sideways, from the linkage's
    /// velocities.
    pub kinematic: RollCentre,
}

/// Kinematics of one section.
#[derive(Debug, Clone, Serialize)]
pub struct SectionKinematics {
    /// Section.
    pub section: String,
    /// Driven coordinates.
    pub drivers: Vec<Role>,
    /// Numeric DoF of the reduced linkage (Jacobian rank).
    pub numeric_dof: usize,
    /// Passive DoF removed by the reduction (S–S links, S–P–S dyads).
    pub reduced_passive: Vec<String>,
    /// Grübler–Kutzbach DoF of the same links and joints.
    pub grubler_dof: i64,
    /// Grübler passive DoF.
    pub grubler_passive: i64,
    /// Whether numeric + reduced passive equals Grübler.
    pub mobility_agrees: bool,
    /// Design-position closure residual.
    pub design_residual: f64,
    /// Design-position geometry.
    pub wheels: Vec<WheelRow>,
    /// Rates.
    pub rates: Vec<RateRow>,
    /// Instant centres.
    pub instant_centres: Vec<InstantCentreRow>,
    /// Side-view instant centres, swing-arm lengths, anti geometry.
    pub side_view: Vec<SideViewRow>,
    /// Geometric roll centre height, mm (two-wheel sections with a finite
    /// geometric roll centre): kept under its former name.
    pub roll_centre_height_mm: Option<f64>,
    /// Geometric and kinematic roll centres and their migration (two-wheel
    /// sections whose wheels both have a front-view instant centre).
    pub roll_centres: Option<RollCentreRow>,
    /// Velocity ratios of springs and dampers.
    pub ratios: Vec<RatioRow>,
    /// Largest toe change over ± stroke of parallel travel, deg.
    pub max_toe_change_deg: Option<f64>,
    /// Largest change of the track between the section's two wheels over ±
    /// stroke, mm (signed: the extreme value).
    pub track_change_mm: Option<f64>,
    /// Largest change of the section's mean contact x over ± stroke (the
    /// wheelbase changes by this against a fixed other axle), mm.
    pub contact_x_change_mm: Option<f64>,
    /// Full lock (left turn).
    pub lock: Option<LockRow>,
    /// Whether the steering input is a rack (mm) rather than a handlebar (deg).
    pub rack_steering: bool,
}

/// Kinematics of the whole vehicle.
#[derive(Debug, Clone, Serialize)]
pub struct KinematicsReport {
    /// Vehicle.
    pub vehicle: String,
    /// Sections.
    pub sections: Vec<SectionKinematics>,
}

/// A kinematic sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepKind {
    /// Every wheel of the section up and down together, ± stroke.
    Travel,
    /// Left up, right down (two-wheel sections), ± stroke.
    Opposite,
    /// The first wheel alone, ± stroke.
    Single,
    /// Handlebar from −lock to +lock.
    Steer,
    /// Body tilt ± 40° with both wheels on the road (two-wheel sections).
    Tilt,
    /// Travel (61 points over ± stroke) × steer (41 points over ± lock).
    Grid,
}

/// One pose of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// Steering input in the unit of its joint: handlebar angle, deg, or
    /// rack travel, mm (the CSV column is `handlebar_deg` or `rack_mm`).
    pub steer_input: f64,
    /// Travel of each wheel, mm (NaN when not driven).
    pub travel_mm: Vec<f64>,
    /// Body tilt, deg (tilt sweeps).
    pub tilt_deg: f64,
    /// Wheel geometry (None when the pose failed).
    pub wheels: Option<Vec<WheelRow>>,
    /// Per wheel: inclination to the road (deg, top outboard positive) and
    /// the contact point on that road (y, z mm, body frame) — in tilt sweeps
    /// the rolled road, otherwise the design road (the camber and contact).
    pub road: Vec<[f64; 3]>,
    /// Spring and damper lengths, mm.
    pub element_lengths_mm: Vec<f64>,
    /// Spring and damper velocity ratios along parallel travel of every
    /// wheel of the section at this pose (NaN in tilt sweeps or when the
    /// wheel travels are not all driven).
    pub element_velocity_ratios: Vec<f64>,
    /// Newton iterations.
    pub iterations: usize,
    /// Closure residual.
    pub residual: f64,
    /// Why the pose failed.
    pub error: Option<String>,
    /// Steer sweeps of two-wheel sections with the rear contact known:
    /// ideal (Ackermann) outer steer, error (outer − ideal), deg, exact
    /// Ackermann percentage, rear-centre turning radius (mm); None when
    /// straight ahead or not applicable.
    pub ackermann: Option<[f64; 4]>,
    /// Steer sweeps: wheel lift of each wheel, mm — how far its contact
    /// rose above the design road with the wheel centre held at its height
    /// (the body is lifted by as much when the contact stays on the road).
    pub wheel_lift_mm: Vec<f64>,
    /// Joint motion limits of the file exceeded at this pose.
    pub limit_violations: Vec<String>,
    /// Wheels whose travel at this pose lies beyond the section's stroke
    /// (tilt sweeps, where the travel follows from the road), or, for a
    /// pose that failed, the reason it is taken to lie beyond the stroke.
    pub beyond_stroke: Vec<String>,
}

/// Sensitivities of the design-position geometry to every hardpoint
/// coordinate of a section.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityReport {
    /// Section.
    pub section: String,
    /// Metric names with units per mm of hardpoint movement.
    pub metrics: Vec<String>,
    /// Metric values at the design position.
    pub values: Vec<f64>,
    /// One row per hardpoint coordinate: (`name.x`, derivatives).
    pub rows: Vec<(String, Vec<f64>)>,
}

/// The smallest separation of a clearance pair over the kinematic envelope.
#[derive(Debug, Clone, Serialize)]
pub struct ClearanceRow {
    /// The two parts.
    pub parts: [String; 2],
    /// Required gap, mm.
    pub min_required_mm: f64,
    /// Smallest separation found, mm (None when it could not be computed).
    pub min_found_mm: Option<f64>,
    /// Where: handlebar angle (deg) of that pose (handlebar steering; 0
    /// without steering; absent for a rack).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_handlebar_deg: Option<f64>,
    /// Where: rack travel (mm) of that pose (rack steering only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_rack_mm: Option<f64>,
    /// Wheel travel of that pose, mm (all wheels of the section together).
    pub at_travel_mm: f64,
    /// Poses examined.
    pub poses: usize,
    /// `ok`, `too close`, `interference` or the reason it was not computed.
    pub verdict: String,
}

impl From<&ka::Role> for Role {
    fn from(r: &ka::Role) -> Role {
        match r {
            ka::Role::Steer => Role::Steer,
            ka::Role::Travel(w) => Role::Travel(w.clone()),
            ka::Role::Hold(j) => Role::Hold(j.clone()),
        }
    }
}

impl From<SweepKind> for sweep::Kind {
    fn from(k: SweepKind) -> sweep::Kind {
        match k {
            SweepKind::Travel => sweep::Kind::Travel,
            SweepKind::Opposite => sweep::Kind::Opposite,
            SweepKind::Single => sweep::Kind::Single,
            SweepKind::Steer => sweep::Kind::Steer,
            SweepKind::Tilt => sweep::Kind::Tilt,
            SweepKind::Grid => sweep::Kind::Grid,
        }
    }
}

/// A steering input in report units: mm of rack travel or deg of handlebar.
pub fn steer_report_value(rack: bool, value: f64) -> f64 {
    if rack {
        value * 1e3
    } else {
        value.to_degrees()
    }
}

fn mm2(p: [f64; 2]) -> [f64; 2] {
    [p[0] * 1e3, p[1] * 1e3]
}

fn rate_row(r: &design::Rates) -> RateRow {
    let bump_toe = r.bump_toe.map(f64::to_degrees);
    RateRow {
        wheel: r.wheel.clone(),
        bump_steer_deg_per_m: r.bump_steer.map(f64::to_degrees),
        bump_toe_deg_per_m: bump_toe,
        bump_toe_deg_per_mm: bump_toe.map(|x| x * 1e-3),
        camber_gain_deg_per_m: r.camber_gain.map(f64::to_degrees),
        steer_ratio: r.steer_ratio,
        roll_steer_deg_per_deg: r.roll_steer,
        roll_camber_deg_per_deg: r.roll_camber,
    }
}

fn instant_centre_row(ic: &design::InstantCentre) -> InstantCentreRow {
    let (ic_mm, dir, unit, mis) = match ic.centre {
        FrontViewPoint::Finite(p) => (
            Some([p.x * 1e3, p.y * 1e3]),
            None,
            "mm",
            ic.tie_rod.map(|t| t * 1e3),
        ),
        FrontViewPoint::AtInfinity(d) => (
            None,
            Some([d.x, d.y]),
            "deg",
            ic.tie_rod.map(f64::to_degrees),
        ),
    };
    InstantCentreRow {
        wheel: ic.wheel.clone(),
        ic_mm,
        at_infinity_direction: dir,
        tie_rod_misalignment: mis,
        misalignment_unit: unit,
    }
}

fn side_view_row(
    sv: &design::SideView,
    wheelbase_and_cg_height_m: Option<(f64, f64)>,
) -> SideViewRow {
    let angle = sv.anti_angle;
    SideViewRow {
        wheel: sv.wheel.clone(),
        ic_mm: sv.centre.map(mm2),
        swing_arm_length_mm: sv.swing_arm_length.map(|x| x * 1e3),
        front_view_swing_arm_length_mm: sv.front_view_swing_arm_length.map(|x| x * 1e3),
        anti_angle_deg: angle.to_degrees(),
        anti_percent: wheelbase_and_cg_height_m.map(|(wb, h)| 100.0 * angle.tan() * wb / h),
    }
}

fn roll_centre(r: &design::RollCentre) -> RollCentre {
    RollCentre {
        design_mm: r.design.map(mm2),
        height_over_travel_mm: r.height_over_travel.map(mm2),
        height_over_roll_mm: r.height_over_roll.map(mm2),
        y_over_roll_mm: r.y_over_roll.map(mm2),
    }
}

fn ratio_row(s: &Section, v: &design::VelocityRatio) -> RatioRow {
    let spring = s.springs.iter().find(|x| v.spring && x.name == v.element);
    let (file_value, rate) = spring.map_or((None, None), |x| (x.velocity_ratio, x.rate_n_per_m));
    let vr = v.ratio;
    RatioRow {
        element: v.element.clone(),
        velocity_ratio: vr,
        motion_ratio: 1.0 / vr,
        wheel_rate_n_per_mm: rate.map(|k| k / (vr * vr) * 1e-3),
        file_value,
    }
}

fn lock_row(k: &design::Lock) -> LockRow {
    let (ak, ang) = (&k.ackermann, k.input);
    LockRow {
        handlebar_deg: (!k.rack).then(|| ang.to_degrees()),
        rack_mm: k.rack.then_some(ang * 1e3),
        inner_deg: ak.inner_rad.to_degrees(),
        outer_deg: ak.outer_rad.to_degrees(),
        ideal_outer_deg: ak.ideal_outer_rad.to_degrees(),
        error_deg: ak.error_rad.to_degrees(),
        percent_simple: ak.percent_simple,
        percent_exact: ak.percent_exact,
        turning_radius_mm: ak.outer_radius_m * 1e3,
        outer_front_radius_mm: ak.outer_radius_m * 1e3,
        rear_centre_radius_mm: ak.rear_centre_radius_m * 1e3,
        kerb_to_kerb_diameter_mm: ak.kerb_to_kerb_diameter_m * 1e3,
    }
}

fn reduced_passive(r: &Reduced) -> String {
    match r {
        Reduced::SsLink { link, .. } => {
            format!("self-spin of `{link}` (S–S link, reduced to a distance)")
        }
        Reduced::SpsDyad { links, .. } => format!(
            "spin of `{}`+`{}` (S–P–S dyad, removed)",
            links[0], links[1]
        ),
    }
}

/// The report of one section from its design analysis; the Grübler count
/// comes from the section's chain graph (`trike-topology`).
pub fn section_report(
    s: &Section,
    d: &design::Design,
    wheelbase_and_cg_height_m: Option<(f64, f64)>,
) -> SectionKinematics {
    let m = trike_topology::spatial_mobility(&crate::lower::chain_graph(s));
    let reduced_passive: Vec<String> = d.reduced.iter().map(reduced_passive).collect();
    let numeric_total = d.mobility + reduced_passive.len();
    let sc = d.stroke_changes.as_ref();
    SectionKinematics {
        section: s.id.key().to_string(),
        drivers: d.roles.iter().map(Role::from).collect(),
        numeric_dof: d.mobility,
        reduced_passive,
        grubler_dof: m.grubler,
        grubler_passive: m.passive_count(),
        mobility_agrees: numeric_total as i64 == m.grubler,
        design_residual: d.design_residual,
        wheels: d
            .wheels
            .iter()
            .map(|w| wheel_row(&w.name, &w.geometry))
            .collect(),
        rates: d.rates.iter().map(rate_row).collect(),
        instant_centres: d.instant_centres.iter().map(instant_centre_row).collect(),
        side_view: d
            .side_view
            .iter()
            .map(|x| side_view_row(x, wheelbase_and_cg_height_m))
            .collect(),
        roll_centre_height_mm: d.roll_centre_height.map(|y| y * 1e3),
        roll_centres: d.roll_centres.as_ref().map(|r| RollCentreRow {
            geometric: roll_centre(&r.geometric),
            kinematic: roll_centre(&r.kinematic),
        }),
        ratios: d.velocity_ratios.iter().map(|v| ratio_row(s, v)).collect(),
        max_toe_change_deg: sc.map(|c| c.max_toe_change.to_degrees()),
        track_change_mm: sc.and_then(|c| c.track_change.map(|t| t * 1e3)),
        contact_x_change_mm: sc.map(|c| c.contact_x_change * 1e3),
        lock: d.lock.as_ref().map(lock_row),
        rack_steering: d.rack,
    }
}

/// A sweep row in report units from a sweep point; `names` are the wheels
/// in linkage order.
pub fn sweep_row(p: &sweep::Point, names: &[String], rack: bool) -> SweepRow {
    let mut row = SweepRow {
        steer_input: steer_report_value(rack, p.steer),
        travel_mm: p.travel_m.iter().map(|t| t * 1e3).collect(),
        tilt_deg: p.tilt.map_or(0.0, f64::to_degrees),
        wheels: None,
        road: Vec::new(),
        element_lengths_mm: Vec::new(),
        element_velocity_ratios: Vec::new(),
        iterations: 0,
        residual: f64::NAN,
        error: None,
        ackermann: None,
        wheel_lift_mm: Vec::new(),
        limit_violations: Vec::new(),
        beyond_stroke: p.beyond_stroke.clone(),
    };
    match &p.outcome {
        Some(Ok(f)) => {
            row.wheels = Some(
                names
                    .iter()
                    .zip(&f.wheels)
                    .map(|(n, g)| wheel_row(n, g))
                    .collect(),
            );
            row.element_lengths_mm = f.element_lengths.iter().map(|x| x * 1e3).collect();
            row.road = f
                .road
                .iter()
                .map(|(c, inc)| [inc.to_degrees(), c.y * 1e3, c.z * 1e3])
                .collect();
            row.element_velocity_ratios = f.element_velocity_ratios.clone();
            row.wheel_lift_mm = f.wheel_lift.iter().map(|z| z * 1e3).collect();
            row.ackermann = f.ackermann.map(|k| {
                [
                    k.ideal_outer_rad.to_degrees(),
                    k.error_rad.to_degrees(),
                    k.percent_exact,
                    k.rear_centre_radius_m * 1e3,
                ]
            });
            row.iterations = f.iterations;
            row.residual = f.residual;
            row.limit_violations = f.limit_violations.clone();
        }
        Some(Err(e)) => row.error = Some(e.to_string()),
        None => row.error = Some("not solved".into()),
    }
    row
}

/// A sensitivity report (per mm of movement) from the crate's result (per m).
pub fn sensitivity_report(section: &str, s: ka::sensitivity::Sensitivity) -> SensitivityReport {
    SensitivityReport {
        section: section.to_string(),
        metrics: s.metrics,
        values: s.values,
        // Per mm of hardpoint movement: the parameters are in metres.
        rows: s
            .rows
            .into_iter()
            .map(|(n, d)| (n, d.into_iter().map(|x| x * 1e-3).collect()))
            .collect(),
    }
}

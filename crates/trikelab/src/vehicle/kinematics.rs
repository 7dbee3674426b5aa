//! The kinematics analyses of a [`Vehicle`]: each section lowered once into
//! a [`Rig`] (`trike_kinematics::analysis`), and asked for the design
//! report, sweeps, sensitivities and clearances in report units.
//!
//! ```no_run
//! use trikelab::Vehicle;
//! use trikelab::vehicle::kinematics::{SweepKind, SweepRanges};
//! let v = Vehicle::load(std::path::Path::new("configs/vehicles/research_2f1r.toml"))?;
//! let k = v.kinematics()?;
//! println!("caster {:.2}°", k.sections[0].wheels[0].caster_deg);
//! for s in v.sweep(SweepKind::Travel, &SweepRanges::default()) {
//!     println!("[{}] {} poses", s.section.key(), s.rows?.len());
//! }
//! # Ok::<(), trikelab::ApiError>(())
//! ```

pub mod report;

pub use report::*;

use super::{ApiError, Vehicle};
use crate::spec::{self, Section, SectionId};
use std::path::Path;
use std::sync::Arc;
use trike_kinematics::analysis::{self as ka, Rig, design, envelope, sweep};

/// Sweep ranges from the command line (`--travel`, `--steer`, `--roll`);
/// None: the defaults of each sweep kind.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepRanges {
    /// Wheel travel START:STOP:STEP, m.
    pub travel_m: Option<[f64; 3]>,
    /// Steering input as typed: an angle range for a handlebar (deg), a
    /// length range for a rack (m; `-30:30:0.5mm`), parsed per section by
    /// [`crate::units`].
    pub steer: Option<String>,
    /// Body roll START:STOP:STEP, deg.
    pub roll_deg: Option<[f64; 3]>,
    /// The vehicle's rear contact (x, y), m: with it a steer sweep of a
    /// two-wheel section reports the Ackermann figures at every pose.
    pub rear_contact_m: Option<[f64; 2]>,
}

/// Most poses one sweep may ask for.
pub const MAX_SWEEP_POSES: usize = sweep::MAX_POSES;

/// The sweep of one section.
#[derive(Debug, Clone)]
pub struct SectionSweep {
    /// Section.
    pub section: SectionId,
    /// Its rows, or why the sweep does not run.
    pub rows: Result<Vec<SweepRow>, ApiError>,
}

/// The message of an error without the file name (what the CLI prints after
/// `file: error:`).
pub fn message(e: &ApiError) -> String {
    match e {
        ApiError::Lowering { message, .. }
        | ApiError::Analysis { message, .. }
        | ApiError::Move { message, .. } => message.clone(),
        ApiError::Spec(e) => e.to_string(),
    }
}

/// The rig of a section, from a vehicle's cache or lowered afresh.
pub(crate) type RigOf<'a> = dyn Fn(&Section) -> Result<Arc<Rig>, ApiError> + 'a;

fn analysis(file: &Path, message: String) -> ApiError {
    ApiError::Analysis {
        file: file.to_path_buf(),
        message,
    }
}

/// Lowers a section (errors as [`ApiError::Lowering`]).
pub(crate) fn lower(file: &Path, s: &Section) -> Result<Arc<Rig>, ApiError> {
    crate::kin::setup(s)
        .map(Arc::new)
        .map_err(|message| ApiError::Lowering {
            file: file.to_path_buf(),
            what: format!("kinematics of [{}]", s.id.key()),
            message,
        })
}

impl Vehicle {
    /// The kinematic lowering of a section (its linkage and driven
    /// coordinates), built once per vehicle.
    pub fn kinematic_rig(&self, id: SectionId) -> Result<Arc<Rig>, ApiError> {
        let (cell, s) = match id {
            SectionId::Front => (&self.rigs[0], &self.spec.front),
            SectionId::Rear => (&self.rigs[1], &self.spec.rear),
        };
        cell.get_or_init(|| lower(&self.path, s)).clone()
    }

    /// The design-position kinematics of every section with a mechanism.
    pub fn kinematics(&self) -> Result<KinematicsReport, ApiError> {
        analyse_with(&self.spec, &self.path, &|s| self.kinematic_rig(s.id))
    }

    /// A sweep of every section with a mechanism.
    pub fn sweep(&self, kind: SweepKind, ranges: &SweepRanges) -> Vec<SectionSweep> {
        mechanisms(&self.spec)
            .map(|s| SectionSweep {
                section: s.id,
                rows: self
                    .kinematic_rig(s.id)
                    .and_then(|rig| sweep_section(&self.path, s, &rig, kind, ranges)),
            })
            .collect()
    }

    /// Hardpoint sensitivities of every section with a mechanism.
    pub fn sensitivity(&self) -> Result<Vec<SensitivityReport>, ApiError> {
        mechanisms(&self.spec)
            .map(|s| {
                let rig = self.kinematic_rig(s.id)?;
                sensitivity_section(&self.path, s, &rig)
            })
            .collect()
    }

    /// Every `[[clearances]]` pair over its section's envelope.
    pub fn clearances(&self) -> Vec<ClearanceRow> {
        clearances_with(&self.spec, &|s| self.kinematic_rig(s.id))
    }
}

/// The sections with a mechanism.
fn mechanisms(v: &spec::Vehicle) -> impl Iterator<Item = &Section> {
    v.sections().into_iter().filter(|s| !s.links.is_empty())
}

/// The rear contact (x, y) and (wheelbase, centre-of-mass height of the
/// parts and wheels), m; the latter None for a rig.
fn context(v: &spec::Vehicle) -> (nalgebra::Vector2<f64>, Option<(f64, f64)>) {
    let rear_contact = v
        .rear
        .wheels
        .first()
        .map(|w| {
            let c = w.design_contact_m();
            nalgebra::Vector2::new(c.x, c.y)
        })
        .unwrap_or_else(nalgebra::Vector2::zeros);
    let front_x: Vec<f64> = v
        .front
        .wheels
        .iter()
        .map(|w| w.design_contact_m().x)
        .collect();
    let wheels = || v.sections().into_iter().flat_map(|s| s.wheels.iter());
    let mass: f64 =
        v.parts.iter().map(|p| p.mass_kg).sum::<f64>() + wheels().map(|w| w.mass_kg).sum::<f64>();
    let moment: f64 = v.parts.iter().map(|p| p.mass_kg * p.com_m.z).sum::<f64>()
        + wheels().map(|w| w.mass_kg * w.center_m.z).sum::<f64>();
    let wheelbase = (!front_x.is_empty() && !v.rear.wheels.is_empty())
        .then(|| front_x.iter().sum::<f64>() / front_x.len() as f64 - rear_contact.x);
    let wb_h = match wheelbase {
        Some(wb) if wb > 0.0 && mass > 0.0 && moment > 0.0 => Some((wb, moment / mass)),
        _ => None,
    };
    (rear_contact, wb_h)
}

/// The design report of a vehicle, each section's rig from `rig`.
pub(crate) fn analyse_with(
    v: &spec::Vehicle,
    file: &Path,
    rig: &RigOf<'_>,
) -> Result<KinematicsReport, ApiError> {
    let (rear_contact, wb_h) = context(v);
    let ctx = design::Context { rear_contact };
    let mut sections = Vec::new();
    for s in mechanisms(v) {
        let r = rig(s)?;
        let d = design::analyse(&r, &ctx).map_err(|e| analysis(file, e.to_string()))?;
        sections.push(report::section_report(s, &d, wb_h));
    }
    Ok(KinematicsReport {
        vehicle: v.name.clone(),
        sections,
    })
}

/// A sweep of one section: the typed ranges parsed in the unit of its
/// steering joint, the poses solved, the rows in report units.
pub(crate) fn sweep_section(
    file: &Path,
    s: &Section,
    rig: &Rig,
    kind: SweepKind,
    ranges: &SweepRanges,
) -> Result<Vec<SweepRow>, ApiError> {
    let key = s.id.key();
    let steer = match &ranges.steer {
        None => None,
        Some(t) if rig.rack() => Some(
            crate::units::parse_length_range(t)
                .map_err(|e| analysis(file, format!("[{key}] --steer (rack travel): {e}")))?,
        ),
        Some(t) => Some(
            crate::units::parse_angle_range(t)
                .map(|r| r.map(f64::to_radians))
                .map_err(|e| analysis(file, format!("[{key}] --steer (handlebar angle): {e}")))?,
        ),
    };
    let r = sweep::Ranges {
        travel_m: ranges.travel_m,
        steer,
        roll_deg: ranges.roll_deg,
        rear_contact: ranges
            .rear_contact_m
            .map(|c| nalgebra::Vector2::new(c[0], c[1])),
    };
    let points = sweep::run(rig, kind.into(), &r).map_err(|e| analysis(file, e.to_string()))?;
    let names: Vec<String> = rig.linkage.wheels.iter().map(|w| w.name.clone()).collect();
    let rack = rig.rack();
    Ok(points
        .iter()
        .map(|p| report::sweep_row(p, &names, rack))
        .collect())
}

/// The hardpoint sensitivities of one section.
pub(crate) fn sensitivity_section(
    file: &Path,
    s: &Section,
    rig: &Rig,
) -> Result<SensitivityReport, ApiError> {
    let r = ka::sensitivity::analyse(rig).map_err(|e| analysis(file, e.to_string()))?;
    Ok(report::sensitivity_report(s.id.key(), r))
}

/// Checks every `[[clearances]]` pair over a travel × handlebar envelope of
/// the section its parts move with (21 travels over ± stroke × 11 handlebar
/// angles over ± lock; travel only without steering). A pair that cannot be
/// placed is reported with the reason and the others go on.
pub(crate) fn clearances_with(v: &spec::Vehicle, rig: &RigOf<'_>) -> Vec<ClearanceRow> {
    v.clearances
        .iter()
        .map(|c| clearance_row(v, c, rig))
        .collect()
}

fn clearance_row(v: &spec::Vehicle, c: &spec::Clearance, rig: &RigOf<'_>) -> ClearanceRow {
    let mut row = ClearanceRow {
        parts: c.parts.clone(),
        min_required_mm: c.min_m * 1e3,
        min_found_mm: None,
        at_handlebar_deg: Some(0.0),
        at_rack_mm: None,
        at_travel_mm: 0.0,
        poses: 0,
        verdict: String::new(),
    };
    let section_of = |name: &str| {
        v.parts
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.section)
    };
    let sec_id = match (section_of(&c.parts[0]), section_of(&c.parts[1])) {
        (Some(a), Some(b)) if a != b => {
            row.verdict = "parts move with different sections; not supported".into();
            return row;
        }
        (Some(a), _) | (None, Some(a)) => a,
        (None, None) => SectionId::Front,
    };
    let s = match sec_id {
        SectionId::Front => &v.front,
        SectionId::Rear => &v.rear,
    };
    let result = (|| -> Result<envelope::Clearance, String> {
        let rig = rig(s).map_err(|e| message(&e))?;
        let l = &rig.linkage;
        let (a, b) = (collider(v, l, &c.parts[0])?, collider(v, l, &c.parts[1])?);
        envelope::clearance(&rig, &a, &b).map_err(|e| e.to_string())
    })();
    match result {
        Ok(e) if e.poses > 0 => {
            let (d, h, rack) = (e.min_distance, e.at_steer, e.rack);
            row.min_found_mm = Some(d * 1e3);
            row.at_handlebar_deg = (!rack).then(|| h.to_degrees());
            row.at_rack_mm = rack.then_some(h * 1e3);
            row.at_travel_mm = e.at_travel * 1e3;
            row.poses = e.poses;
            row.verdict = if d <= 0.0 {
                "interference".into()
            } else if d < c.min_m {
                "too close".into()
            } else {
                "ok".into()
            };
        }
        Ok(_) => row.verdict = "no pose of the envelope could be solved".into(),
        Err(e) => row.verdict = e,
    }
    row
}

fn collider(
    v: &spec::Vehicle,
    l: &trike_kinematics::linkage::Linkage,
    part: &str,
) -> Result<trike_kinematics::clearance::Collider, String> {
    use trike_kinematics::clearance::{Collider, ShapeSpec};
    let p = v
        .parts
        .iter()
        .find(|p| p.name == part)
        .ok_or_else(|| format!("unknown part `{part}`"))?;
    let body = l
        .body(&p.link)
        .ok_or_else(|| format!("part `{part}` is on link `{}`, which the kinematics reduced away (S–S link or S–P–S dyad) or which is in the other section", p.link))?;
    let shape = match p
        .collision
        .as_ref()
        .ok_or_else(|| format!("part `{part}` has no collision shape"))?
    {
        spec::Collision::Box {
            center,
            half_extents,
        } => ShapeSpec::Box {
            center: *center,
            half_extents: *half_extents,
        },
        spec::Collision::Capsule { a, b, radius } => ShapeSpec::Capsule {
            a: *a,
            b: *b,
            radius: *radius,
        },
        spec::Collision::Hull(points) => ShapeSpec::Hull {
            points: points.clone(),
        },
    };
    Ok(Collider {
        name: part.to_string(),
        body,
        shape,
    })
}

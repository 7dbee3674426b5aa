//! Analyses of a whole mechanism, usable without any file format: a
//! [`Mechanism`] (a [`LinkageSpec`] with its steering, wheel travels, held
//! joints, joint limits, stroke, spring and damper mounts and the hardpoints
//! its points come from) becomes a [`Rig`] (the linkage with its driven
//! coordinates chosen), which answers
//!
//! * [`design`]: the design-position geometry of every wheel, rates by
//!   implicit differentiation, front- and side-view instant centres, roll
//!   centres and their migration, velocity ratios, changes over the stroke
//!   and the full-lock Ackermann figures and turning radii;
//! * [`sweep`]: travel, opposite, single-wheel, steer, tilt and
//!   travel × steer sweeps with joint-limit and stroke checks;
//! * [`sensitivity`]: derivatives of the design geometry with respect to
//!   every hardpoint coordinate, by implicit differentiation;
//! * [`envelope`]: the smallest separation of two collision shapes over the
//!   travel × steer envelope, and a spring's velocity ratio over travel.
//!
//! Every result is in SI units (m, rad) unless its field says otherwise;
//! errors are typed ([`AnalysisError`]) and name the mechanism, pose or
//! element.
//!
//! ```
//! use trike_kinematics::analysis::{Rig, design};
//! let rig = Rig::new(trike_kinematics::analysis::examples::double_wishbone_corner())?;
//! let d = design::analyse(&rig, &design::Context::default())?;
//! assert!(d.wheels[0].geometry.caster_rad.abs() < 0.5);
//! # Ok::<(), trike_kinematics::analysis::AnalysisError>(())
//! ```

pub mod design;
pub mod envelope;
pub mod examples;
pub mod sensitivity;
pub mod sweep;

use crate::linkage::{BodyId, JointKind, Linkage, LinkageError, LinkageSpec};
use crate::solve::{
    Driver, Pose, PoseInput, SolveError, SolvedPose, SolverParams, driven_rank, numeric_mobility,
    solve_pose,
};
use nalgebra::Point3;

/// The role of a driven coordinate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Role {
    /// Steering input: handlebar angle (rad) or rack travel (m).
    Steer,
    /// Wheel centre height above its design height, m, of the named wheel.
    Travel(String),
    /// Joint held at its design angle, rad.
    Hold(String),
}

/// Which axle a mechanism carries (the side of the vehicle's middle its
/// wheels are on: sets the sign of the anti angle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axle {
    /// Front: the vehicle's middle lies behind the wheels.
    #[default]
    Front,
    /// Rear: the vehicle's middle lies ahead of the wheels.
    Rear,
}

/// The steering of a mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct Steering {
    /// The steering joint: revolute (handlebar, rad) or prismatic (rack, m).
    pub joint: String,
    /// Lock each way in the unit of the joint (rad or m).
    pub lock: f64,
}

/// A joint motion limit (rad for a revolute joint, m for a prismatic one).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimit {
    /// Joint.
    pub joint: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// A spring or damper: two markers `<name>.from` and `<name>.to` of the
/// linkage spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Name.
    pub name: String,
    /// A spring (a damper otherwise): springs take part in the sensitivity.
    pub spring: bool,
}

/// Where the points of a linkage spec come from: named hardpoints, for the
/// sensitivity to each of them. A pair `<base>_l` / `<base>_r` is mirrored
/// (it moves as one, y mirrored).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Hardpoints {
    /// Hardpoints, m, in the order the sensitivity lists them.
    pub points: Vec<(String, Point3<f64>)>,
    /// Per joint of the spec, in order: the hardpoint it sits at and the one
    /// its axis points to.
    pub joints: Vec<(Option<String>, Option<String>)>,
    /// Per wheel of the spec: the hardpoint at its centre.
    pub wheels: Vec<Option<String>>,
    /// Per marker of the spec: the hardpoint it sits at.
    pub markers: Vec<Option<String>>,
}

/// A mechanism to analyse: everything the analyses need, no file format.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mechanism {
    /// Name used in messages (`front`, `rear`).
    pub name: String,
    /// Links, joints, wheels and markers.
    pub linkage: LinkageSpec,
    /// Which axle.
    pub axle: Axle,
    /// Steering, if the mechanism steers.
    pub steering: Option<Steering>,
    /// Joint motion limits; a revolute one is held as a driven coordinate
    /// when it moves independently of the steering and travels.
    pub limits: Vec<JointLimit>,
    /// Wheel travel each way, m (sweeps and ranges default to ± 30 mm
    /// without one).
    pub stroke_m: Option<f64>,
    /// Springs and dampers, springs first.
    pub elements: Vec<Element>,
    /// Where the points come from.
    pub hardpoints: Hardpoints,
}

/// An error of an analysis, naming the mechanism, pose or element.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The linkage could not be built.
    #[error("[{mechanism}]: {source}")]
    Linkage {
        /// Mechanism.
        mechanism: String,
        /// Why.
        source: LinkageError,
    },
    /// The mobility or a rank could not be computed.
    #[error("[{mechanism}]: {source}")]
    Rank {
        /// Mechanism.
        mechanism: String,
        /// Why.
        source: SolveError,
    },
    /// The driven coordinates found do not match the mobility.
    #[error(
        "[{mechanism}]: the linkage has {dof} DoF at the design position but {found} driven coordinates were found (steering, wheel travel, limited joints; see the mobility rule in docs/schema.md)"
    )]
    Drivers {
        /// Mechanism.
        mechanism: String,
        /// Numeric mobility.
        dof: usize,
        /// Driven coordinates found.
        found: usize,
    },
    /// A pose did not solve (the error names it).
    #[error("{0}")]
    Solve(#[from] SolveError),
    /// A request that does not apply or is too large, described.
    #[error("[{mechanism}]: {message}")]
    Request {
        /// Mechanism.
        mechanism: String,
        /// What.
        message: String,
    },
    /// Any other failure, described (names the element or pose).
    #[error("{0}")]
    Other(String),
}

/// A mechanism with its linkage built and its driven coordinates chosen.
///
/// Drivers are chosen in this order, each kept only if it raises the rank
/// of the driven Jacobian: the steering joint (angle or slide), each wheel
/// centre's height (wheel travel), then the angle of every revolute joint
/// with a motion limit (held at its design angle). Their count equals the
/// numeric mobility of the reduced linkage, or [`Rig::new`] fails.
#[derive(Debug, Clone)]
pub struct Rig {
    /// The description.
    pub mechanism: Mechanism,
    /// The linkage.
    pub linkage: Linkage,
    /// Driver roles, in driver order.
    pub roles: Vec<Role>,
    /// Drivers at their design values, in role order.
    pub base: Vec<Driver>,
    /// Numeric mobility of the reduced linkage at the design position.
    pub mobility: usize,
}

impl Rig {
    /// Builds the linkage and chooses its drivers.
    pub fn new(mechanism: Mechanism) -> Result<Rig, AnalysisError> {
        let name = mechanism.name.clone();
        let linkage =
            Linkage::new(&mechanism.linkage).map_err(|source| AnalysisError::Linkage {
                mechanism: name.clone(),
                source,
            })?;
        let rank_err = |source| AnalysisError::Rank {
            mechanism: name.clone(),
            source,
        };
        let design = Pose::design(&linkage);
        let mobility = numeric_mobility(&linkage, &design).map_err(rank_err)?;
        let rank = |d: &[Driver]| driven_rank(&linkage, d, &design).map_err(rank_err);
        let base_rank = rank(&[])?;
        let mut roles = Vec::new();
        let mut drivers: Vec<Driver> = Vec::new();
        for (role, d) in candidates(&mechanism, &linkage) {
            let mut trial = drivers.clone();
            trial.push(d.clone());
            if rank(&trial)? > base_rank + drivers.len() {
                drivers.push(d);
                roles.push(role);
            }
        }
        if drivers.len() != mobility {
            return Err(AnalysisError::Drivers {
                mechanism: name,
                dof: mobility,
                found: drivers.len(),
            });
        }
        Ok(Rig {
            mechanism,
            linkage,
            roles,
            base: drivers,
            mobility,
        })
    }

    /// The mechanism's name.
    pub fn name(&self) -> &str {
        &self.mechanism.name
    }

    /// Drivers with values: steering input (rad, or m for a rack), travel
    /// per wheel (m, by name), held joints at their design angle.
    pub fn input(&self, steer: f64, travel: &dyn Fn(&str) -> f64) -> PoseInput {
        let drivers = self
            .roles
            .iter()
            .zip(&self.base)
            .map(|(r, d)| match (r, d) {
                (Role::Steer, Driver::JointAngle { joint, .. }) => Driver::JointAngle {
                    joint: *joint,
                    angle_rad: steer,
                },
                // A rack: the steering input is its travel, m.
                (Role::Steer, Driver::JointSlide { joint, .. }) => Driver::JointSlide {
                    joint: *joint,
                    travel_m: steer,
                },
                (Role::Travel(w), Driver::PointHeight { body, point, .. }) => Driver::PointHeight {
                    body: *body,
                    point: *point,
                    z_m: point.z + travel(w),
                },
                (_, d) => d.clone(),
            })
            .collect();
        PoseInput { drivers }
    }

    /// Solves one pose from a warm start with the default solver settings.
    pub fn solve(
        &self,
        inp: &PoseInput,
        warm: &Pose,
        label: &str,
    ) -> Result<SolvedPose, SolveError> {
        solve_pose(&self.linkage, inp, warm, &SolverParams::default(), label)
    }

    /// Whether the mechanism has a steering driver.
    pub fn steers(&self) -> bool {
        self.roles.contains(&Role::Steer)
    }

    /// Whether the steering input is a rack (a prismatic joint's travel, m)
    /// rather than a handlebar angle (rad).
    pub fn rack(&self) -> bool {
        self.base
            .iter()
            .any(|d| matches!(d, Driver::JointSlide { .. }))
            && self.steers()
    }

    /// Index of the driver of `role`.
    pub fn driver_of(&self, role: &Role) -> Option<usize> {
        self.roles.iter().position(|r| r == role)
    }

    /// Whether every wheel's travel is a driven coordinate (parallel travel
    /// is defined).
    pub fn all_wheels_driven(&self) -> bool {
        self.linkage
            .wheels
            .iter()
            .all(|w| self.roles.contains(&Role::Travel(w.name.clone())))
    }

    /// Weights selecting parallel travel of every driven wheel.
    pub fn travel_weights(&self) -> Vec<f64> {
        self.roles
            .iter()
            .map(|r| f64::from(u8::from(matches!(r, Role::Travel(_)))))
            .collect()
    }

    /// The stroke, m (30 mm when the mechanism has none).
    pub fn stroke(&self) -> f64 {
        self.mechanism.stroke_m.unwrap_or(0.03)
    }

    /// The steering lock in the unit of its joint (0 without steering).
    pub fn lock(&self) -> f64 {
        self.mechanism.steering.as_ref().map_or(0.0, |s| s.lock)
    }

    /// The two markers of element `name`.
    pub fn element_markers(&self, name: &str) -> Option<[(BodyId, Point3<f64>); 2]> {
        Some([
            marker(&self.linkage, &format!("{name}.from"))?,
            marker(&self.linkage, &format!("{name}.to"))?,
        ])
    }

    /// The joint limits exceeded at a pose, described (`joint at 12.000°
    /// outside [−10.000, 10.000]°`).
    pub fn limit_violations(&self, pose: &Pose) -> Vec<String> {
        let l = &self.linkage;
        let mut out = Vec::new();
        for lim in &self.mechanism.limits {
            let Some(j) = l.joint(&lim.joint) else {
                continue;
            };
            let (value, unit, scale) = match l.joints[j.0].kind {
                JointKind::Revolute => (
                    crate::solve::joint_angle(l, pose, j),
                    "°",
                    180.0 / std::f64::consts::PI,
                ),
                _ => (crate::solve::joint_slide(l, pose, j), " mm", 1e3),
            };
            if let Some(v) = value
                && (v < lim.min - 1e-12 || v > lim.max + 1e-12)
            {
                out.push(format!(
                    "{} at {:.3}{unit} outside [{:.3}, {:.3}]{unit}",
                    lim.joint,
                    v * scale,
                    lim.min * scale,
                    lim.max * scale
                ));
            }
        }
        out
    }
}

/// Candidate drivers in the order of [`Rig`].
fn candidates(m: &Mechanism, linkage: &Linkage) -> Vec<(Role, Driver)> {
    let mut out: Vec<(Role, Driver)> = Vec::new();
    if let Some(st) = &m.steering
        && let Some(j) = linkage.joint(&st.joint)
    {
        out.push((Role::Steer, Driver::design_of(linkage, j)));
    }
    for w in &linkage.wheels {
        if w.body.0 != 0 {
            out.push((
                Role::Travel(w.name.clone()),
                Driver::PointHeight {
                    body: w.body,
                    point: w.center,
                    z_m: w.center.z,
                },
            ));
        }
    }
    for lim in &m.limits {
        if let Some(j) = linkage.joint(&lim.joint)
            && linkage.joints[j.0].kind == JointKind::Revolute
        {
            out.push((
                Role::Hold(lim.joint.clone()),
                Driver::JointAngle {
                    joint: j,
                    angle_rad: 0.0,
                },
            ));
        }
    }
    out
}

/// A marker of a linkage by name.
pub fn marker(l: &Linkage, name: &str) -> Option<(BodyId, Point3<f64>)> {
    l.markers
        .iter()
        .find(|m| m.name == name)
        .map(|m| (m.body, m.at))
}

/// The steering input in the unit of its joint, for messages: `rack
/// 30.0 mm` for a rack (value in m), `handlebar 1.7°` for a handlebar (value
/// in rad), with `decimals` decimals.
pub fn steer_label(rack: bool, value: f64, decimals: usize) -> String {
    if rack {
        format!("rack {:.*} mm", decimals, value * 1e3)
    } else {
        format!("handlebar {:.*}°", decimals, value.to_degrees())
    }
}

/// Every wheel at travel `w`.
pub(crate) fn all_travel(w: f64) -> impl Fn(&str) -> f64 {
    move |_| w
}

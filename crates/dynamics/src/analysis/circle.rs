//! Steady turns over a list of speeds on one circle (the steady-circle
//! test), each solved from the previous trim, with per wheel the steer,
//! camber, slip and forces and the paper's indexes: roll index `τ/φ`
//! (Eq. 5, [`roll_index`]), acceleration index `τ/(V²/R)` (Eq. 6,
//! [`acceleration_index`]) and steering ratio (Eq. 7,
//! [`steering_ratio`]), optionally the modes about each trim.

use super::AnalysisError;
use super::names::{coordinate_name, rate_name};
use crate::DynamicsError;
use crate::linear::{ModeKind, state_space_about_trim};
use crate::model::{Model, ModelSpec, WheelState};
use crate::trim::{Trim, TurnSpec, acceleration_index, roll_index, steady_turn, steering_ratio};
use nalgebra::Complex;

/// What [`steady_circle`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleOptions {
    /// Speeds, m/s (> 0), solved in order.
    pub speeds_mps: Vec<f64>,
    /// Radius, m: positive turning left, negative right (non-zero).
    pub radius_m: f64,
    /// Wheel whose drive torque holds the speed (`None`: the last wheel,
    /// the rear one).
    pub drive_wheel: Option<String>,
    /// Also linearise about each trim and name its modes.
    pub modes: bool,
}

/// A mode about a trim.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMode {
    /// Its name (kind, or the rate that dominates it).
    pub name: String,
    /// Eigenvalue, 1/s.
    pub eigenvalue: Complex<f64>,
    /// Damped frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
}

/// One wheel of a trim with the quantities derived from it.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelRow {
    /// The wheel's state in the trim (steer, inclination as `camber_rad`,
    /// slips, forces).
    pub state: WheelState,
    /// Camber per docs/conventions.md (positive: the top leans away from
    /// the centreline), rad; `None` for a wheel on the centreline.
    pub camber_rad: Option<f64>,
    /// Eq. 7 for a steered wheel (`None` for one that does not steer).
    pub steering_ratio: Option<f64>,
}

/// One steady turn of the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct TrimRow {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// The trim.
    pub trim: Trim,
    /// Eq. 5, N·m/rad.
    pub roll_index: f64,
    /// Eq. 6, N·m·s²/m.
    pub acceleration_index: f64,
    /// Per wheel, in the trim's order.
    pub wheels: Vec<WheelRow>,
    /// Modes about the trim ([`CircleOptions::modes`]).
    pub modes: Vec<NamedMode>,
}

/// The steady-circle curve: the trims found, in order, and why the curve
/// stopped early (if it did).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyCircle {
    /// The steering joint.
    pub steer_joint: String,
    /// The drive wheel.
    pub drive_wheel: String,
    /// Trims, one per speed up to the first that failed.
    pub rows: Vec<TrimRow>,
    /// Why the curve ended before the last speed (no steady turn there, a
    /// failed linearisation).
    pub failed: Option<CircleStop>,
}

/// Why a trim of the curve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum TrimFailure {
    /// The continuation from straight running stopped short of the turn
    /// ([`DynamicsError::NoSteadyTurn`], which names the speed and why).
    Limit(DynamicsError),
    /// Any other failure of the trim's solve.
    Solve(DynamicsError),
    /// The linearisation about the trim failed (for its modes).
    Linearisation(DynamicsError),
}

/// Where and why the steady-circle curve stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleStop {
    /// Index of the speed in [`CircleOptions::speeds_mps`].
    pub index: usize,
    /// The speed, m/s.
    pub speed_mps: f64,
    /// What failed.
    pub failure: TrimFailure,
}

impl CircleStop {
    /// The message, with the speed written as `speed_kmh` km/h (pass the
    /// value the user gave to keep its digits).
    pub fn message(&self, speed_kmh: f64) -> String {
        match &self.failure {
            TrimFailure::Limit(e) => e.to_string(),
            TrimFailure::Solve(e) => format!("no steady turn at {speed_kmh} km/h: {e}"),
            TrimFailure::Linearisation(e) => {
                format!("no steady turn at {speed_kmh} km/h: linearisation: {e}")
            }
        }
    }
}

impl std::fmt::Display for CircleStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message(self.speed_mps * 3.6))
    }
}

/// Steady turns of `model` (built from `spec`, on tires) over
/// `opts.speeds_mps` on one circle.
///
/// ```no_run
/// # fn demo(model: &trike_dynamics::model::Model, spec: &trike_dynamics::model::ModelSpec)
/// # -> Result<(), trike_dynamics::analysis::AnalysisError> {
/// use trike_dynamics::analysis::{CircleOptions, steady_circle};
/// let opts = CircleOptions { speeds_mps: vec![3.0, 4.0, 5.0], radius_m: 20.0,
///     drive_wheel: None, modes: false };
/// for r in steady_circle(model, spec, &opts)?.rows {
///     println!("{} m/s: roll index {} N·m/rad", r.speed_mps, r.roll_index);
/// }
/// # Ok(()) }
/// ```
///
/// # Errors
/// A model without tires, a zero or non-finite radius. A speed without a
/// steady turn ends the curve there ([`SteadyCircle::failed`]).
pub fn steady_circle(
    model: &Model,
    spec: &ModelSpec,
    opts: &CircleOptions,
) -> Result<SteadyCircle, AnalysisError> {
    if !model.has_tires() {
        return Err(AnalysisError::NeedsTires);
    }
    if opts.radius_m == 0.0 || !opts.radius_m.is_finite() {
        return Err(AnalysisError::InvalidOption(format!(
            "the radius must be a non-zero number of metres ({})",
            opts.radius_m
        )));
    }
    let steer_joint = coordinate_name(spec, model.internal(0));
    let drive_wheel = drive_wheel_of(spec, opts.drive_wheel.as_ref());
    let mut rows: Vec<TrimRow> = Vec::new();
    let mut failed = None;
    for (index, &v) in opts.speeds_mps.iter().enumerate() {
        let turn = TurnSpec {
            speed_mps: v,
            radius_m: opts.radius_m,
            steer_joint: steer_joint.clone(),
            drive_wheel: drive_wheel.clone(),
        };
        match trim_row(model, spec, &turn, rows.last().map(|r| &r.trim), opts.modes) {
            Ok(r) => rows.push(r),
            Err(failure) => {
                failed = Some(CircleStop {
                    index,
                    speed_mps: v,
                    failure,
                });
                break;
            }
        }
    }
    Ok(SteadyCircle {
        steer_joint,
        drive_wheel,
        rows,
        failed,
    })
}

/// The wheel given, or the last wheel (the rear one).
pub fn drive_wheel_of(spec: &ModelSpec, given: Option<&String>) -> String {
    given.cloned().unwrap_or_else(|| {
        spec.linkage
            .wheels
            .last()
            .map_or_else(String::new, |w| w.name.clone())
    })
}

/// One trim with its indexes and modes, or why there is none.
fn trim_row(
    model: &Model,
    spec: &ModelSpec,
    turn: &TurnSpec,
    warm: Option<&Trim>,
    with_modes: bool,
) -> Result<TrimRow, TrimFailure> {
    let trim = match steady_turn(model, turn, warm) {
        Ok(t) => t,
        Err(e @ DynamicsError::NoSteadyTurn { .. }) => return Err(TrimFailure::Limit(e)),
        Err(e) => return Err(TrimFailure::Solve(e)),
    };
    let modes = if with_modes {
        trim_modes(model, spec, &trim, turn).map_err(TrimFailure::Linearisation)?
    } else {
        Vec::new()
    };
    let rear_slip = trim.wheels.last().map_or(0.0, |w| w.alpha_rad);
    let wheels = trim
        .wheels
        .iter()
        .map(|w| WheelRow {
            state: w.clone(),
            camber_rad: camber_of(wheel_side(spec, &w.wheel), w.camber_rad),
            steering_ratio: steering_ratio_of(rear_slip, w),
        })
        .collect();
    Ok(TrimRow {
        speed_mps: turn.speed_mps,
        roll_index: roll_index(trim.steer_torque_nm, trim.roll_rad),
        acceleration_index: acceleration_index(trim.steer_torque_nm, turn.speed_mps, turn.radius_m),
        wheels,
        modes,
        trim,
    })
}

/// The named modes about a trim.
fn trim_modes(
    model: &Model,
    spec: &ModelSpec,
    trim: &Trim,
    turn: &TurnSpec,
) -> Result<Vec<NamedMode>, DynamicsError> {
    let ss = state_space_about_trim(model, trim, turn)?;
    let modes = ss.modes(model.internal(0))?;
    Ok(modes
        .iter()
        .map(|m| NamedMode {
            name: match m.kind {
                ModeKind::Coordinate(k) => format!("{} mode", rate_name(spec, ss.rate_coords[k])),
                k => k.name(),
            },
            eigenvalue: m.eigenvalue,
            frequency_hz: m.frequency_hz(),
            damping_ratio: m.damping_ratio(),
        })
        .collect())
}

/// Which side of the centreline a wheel is on: +1 left, −1 right, 0 on it
/// (within 1 mm), from its design centre; 0 for an unknown wheel.
pub fn wheel_side(spec: &ModelSpec, wheel: &str) -> f64 {
    spec.linkage
        .wheels
        .iter()
        .find(|w| w.name == wheel)
        .map_or(0.0, |w| {
            if w.center.y > 1e-3 {
                1.0
            } else if w.center.y < -1e-3 {
                -1.0
            } else {
                0.0
            }
        })
}

/// Camber per docs/conventions.md (positive: the top leans away from the
/// centreline) from the inclination (positive: the top leans left): the
/// inclination on a left wheel (`side` +1), its negative on a right one
/// (−1), none on the centreline (0) (issue 18: a left turn printed +11.8°
/// for every wheel).
///
/// ```
/// use trike_dynamics::analysis::circle::camber_of;
/// assert_eq!(camber_of(1.0, 0.2), Some(0.2));
/// assert_eq!(camber_of(-1.0, 0.2), Some(-0.2));
/// assert_eq!(camber_of(0.0, 0.2), None);
/// ```
pub fn camber_of(side: f64, inclination_rad: f64) -> Option<f64> {
    (side != 0.0).then_some(side * inclination_rad)
}

/// Eq. 7 for a steered wheel (`None` for a wheel that does not steer):
/// rear slip `λ_R` is the last wheel's.
pub fn steering_ratio_of(rear_slip: f64, w: &WheelState) -> Option<f64> {
    (w.steer_rad.abs() > 1e-9).then(|| steering_ratio(rear_slip, w.alpha_rad, w.steer_rad))
}

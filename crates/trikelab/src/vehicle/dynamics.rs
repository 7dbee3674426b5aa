//! The dynamics analyses of a [`Vehicle`]: linear stability over speed
//! ([`Vehicle::stability`]), the steady-circle trims ([`Vehicle::trim`])
//! and runs after a kick with their channels ([`Vehicle::simulate`]). Each
//! lowers the vehicle once ([`Vehicle::dynamics`]), calls one analysis of
//! `trike_dynamics::analysis` and returns a typed report that serialises
//! to the JSON of the matching `trike` command (`crate::render::dynamics`
//! writes it as text, CSV and SVG).
//!
//! ```no_run
//! use trikelab::Vehicle;
//! use trikelab::vehicle::dynamics::StabilityOptions;
//! let v = Vehicle::load(std::path::Path::new("configs/vehicles/benchmark_bicycle.toml"))?;
//! let speeds = (0..=100).map(|k| 0.1 * k as f64).collect();
//! let s = v.stability(&StabilityOptions { speeds_mps: speeds, ..Default::default() })?;
//! println!("weave {:?} m/s, capsize {:?} m/s", s.weave_speed_mps, s.capsize_speed_mps);
//! # Ok::<(), trikelab::ApiError>(())
//! ```

use super::{ApiError, Contact, Dynamics, Vehicle};
use crate::dynamics::ElementInfo;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use trike_dynamics::analysis::stability::{Linearisation, Stability, lag_s};
use trike_dynamics::analysis::{self, AnalysisError};
use trike_dynamics::sim::{Outcome, Profile, Simulation, Stats};

pub use trike_dynamics::analysis::{ChannelTable, SpeedHoldOptions};

/// What [`Vehicle::stability`] computes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StabilityOptions {
    /// Speeds, m/s, increasing.
    pub speeds_mps: Vec<f64>,
    /// Lower end of the crossing scan, m/s (default: the first speed).
    pub scan_start_mps: Option<f64>,
    /// Rolling without slip instead of the file's tires.
    pub rolling: bool,
    /// Frequencies of the roll-per-steering-torque response, Hz.
    pub frf_hz: Option<Vec<f64>>,
}

/// A crossing of the imaginary axis with what it means.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossingRow {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// A complex pair (or a real mode).
    pub oscillatory: bool,
    /// It becomes stable with rising speed.
    pub stabilising: bool,
    /// What it is.
    pub label: String,
}

/// The wobble at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WobbleRow {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Damped frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
}

/// A named mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeRow {
    /// Name, unique at its speed.
    pub name: String,
    /// Eigenvalue `[re, im]`, 1/s.
    pub eigenvalue: [f64; 2],
    /// Damped frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
}

/// Eigenvalues and modes at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedRow {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Eigenvalues `[re, im]`, 1/s, sorted by real part then imaginary.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Modes (complex pairs once).
    pub modes: Vec<ModeRow>,
}

/// The response at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Real part, rad/(N·m).
    pub re: f64,
    /// Imaginary part, rad/(N·m).
    pub im: f64,
    /// Magnitude, rad/(N·m).
    pub magnitude_rad_per_nm: f64,
    /// Phase, deg.
    pub phase_deg: f64,
    /// Lag of the roll behind the torque, s.
    pub lag_s: f64,
}

/// The response at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrfRow {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// One point per frequency.
    pub points: Vec<FrfPoint>,
}

/// The benchmark-form matrices (rolling contact).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct Matrices {
    /// Mass matrix.
    pub M: Vec<Vec<f64>>,
    /// Speed-proportional damping.
    pub C1: Vec<Vec<f64>>,
    /// Gravity stiffness.
    pub K0: Vec<Vec<f64>>,
    /// Speed-squared stiffness.
    pub K2: Vec<Vec<f64>>,
    /// Force-element stiffness.
    pub Ke: Vec<Vec<f64>>,
    /// Force-element damping.
    pub Ce: Vec<Vec<f64>>,
}

/// The report of [`Vehicle::stability`] (`trike eigen`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// Vehicle name.
    pub vehicle: String,
    /// Coordinates (rolling contact) or rates (tires) that name modes.
    pub coordinates: Vec<String>,
    /// Weave speed, m/s.
    pub weave_speed_mps: Option<f64>,
    /// The wobble against speed.
    pub wobble: Vec<WobbleRow>,
    /// Capsize speed, m/s.
    pub capsize_speed_mps: Option<f64>,
    /// What the range says when it holds no weave or capsize crossing.
    pub range_notes: Vec<String>,
    /// Every crossing with its label, by speed.
    pub crossings: Vec<CrossingRow>,
    /// Forward-speed coupling of the benchmark form (rolling contact).
    pub coupling: Option<f64>,
    /// Generalised force left at the reference (rolling contact).
    pub reference_residual: Option<f64>,
    /// The benchmark-form matrices (rolling contact).
    pub matrices: Option<Matrices>,
    /// What the state space on tires is (tires).
    pub state_space: Option<String>,
    /// Force elements and where their numbers came from.
    pub force_elements: Vec<ElementInfo>,
    /// Largest generalised force left at the design position at rest.
    pub equilibrium_residual: f64,
    /// The steering joint.
    pub steer_joint: String,
    /// Eigenvalues and modes per speed.
    pub speeds: Vec<SpeedRow>,
    /// The roll-per-steering-torque response per speed.
    pub frequency_response: Option<Vec<FrfRow>>,
}

/// What [`Vehicle::trim`] computes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrimOptions {
    /// Speeds, km/h (the unit of the trim rows; m/s = km/h / 3.6 is what
    /// the model gets), solved in order.
    pub speeds_kmh: Vec<f64>,
    /// Radius, m: positive turning left, negative right.
    pub radius_m: f64,
    /// Drive wheel (default: the last, the rear).
    pub drive_wheel: Option<String>,
    /// Also the modes about each trim.
    pub modes: bool,
}

/// One wheel of a trim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrimWheel {
    /// Wheel name.
    pub wheel: String,
    /// Steer angle, deg.
    pub steer_deg: f64,
    /// Camber (top away from the centreline positive), deg; none on the
    /// centreline.
    pub camber_deg: Option<f64>,
    /// Inclination (top leaning left positive), deg.
    pub inclination_deg: f64,
    /// Slip angle, deg.
    pub slip_deg: f64,
    /// Vertical force, N.
    pub fz_n: f64,
    /// Lateral force, N.
    pub fy_n: f64,
    /// Longitudinal force, N.
    pub fx_n: f64,
    /// Aligning moment, N·m.
    pub mz_nm: f64,
    /// Eq. 7 (steered wheels).
    #[serde(skip)]
    pub steering_ratio: Option<f64>,
}

/// One steady turn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrimRowReport {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Roll, deg.
    pub roll_deg: f64,
    /// Steering torque, N·m (positive left).
    pub steer_torque_nm: f64,
    /// Drive torque, N·m.
    pub drive_torque_nm: f64,
    /// Lateral acceleration, m/s² (positive left).
    pub lateral_accel_mps2: f64,
    /// Every independent coordinate by name (rad, m).
    pub coordinates: BTreeMap<String, f64>,
    /// Eq. 5, N·m/rad.
    pub roll_index: f64,
    /// Eq. 6, N·m·s²/m.
    pub acceleration_index: f64,
    /// Modes about the trim.
    pub modes: Vec<ModeRow>,
    /// Per wheel.
    pub wheels: Vec<TrimWheel>,
    /// Newton iterations.
    #[serde(skip)]
    pub iterations: usize,
    /// Largest generalised force left.
    #[serde(skip)]
    pub residual: f64,
}

/// The report of [`Vehicle::trim`] (`trike trim`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrimReport {
    /// Vehicle name.
    pub vehicle: String,
    /// Radius, m.
    pub radius_m: f64,
    /// The trims found, in order.
    pub trims: Vec<TrimRowReport>,
    /// Why the curve ended early, naming the speed.
    pub failed: Option<String>,
    /// The same as data when the curve ran into a limit of the vehicle
    /// (no steady turn at that speed and radius): where the steady turns
    /// end and every reason found there.
    pub limit: Option<TurnLimitReport>,
    /// Gravity, m/s².
    #[serde(skip)]
    pub gravity_mps2: f64,
}

/// Where the steady turns end on the way to a turn beyond the vehicle's
/// limit, and why ([`trike_dynamics::trim::TurnLimit`]), in the report's
/// units (deg, mm; signs as the trim rows').
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TurnLimitReport {
    /// Speed asked for, km/h.
    pub speed_kmh: f64,
    /// Radius asked for, m (positive turning left).
    pub radius_m: f64,
    /// Largest lateral acceleration reached (magnitude), m/s².
    pub reached_lateral_accel_mps2: f64,
    /// Roll of the last steady turn found, deg.
    pub reached_roll_deg: f64,
    /// Every reason found at the last steady turn.
    pub reasons: Vec<TurnLimitReason>,
}

/// One reason of a [`TurnLimitReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TurnLimitReason {
    /// A joint beyond its motion limit (`unit`: `deg` or `mm`).
    JointStop {
        /// The joint.
        joint: String,
        /// Its coordinate.
        value: f64,
        /// The limit it is beyond.
        limit: f64,
        /// `deg` (an angle) or `mm` (a slide).
        unit: &'static str,
    },
    /// A spring on its bump or rebound stop.
    SpringStop {
        /// The spring.
        spring: String,
        /// Its length, mm.
        length_mm: f64,
        /// The stop's length, mm.
        stop_mm: f64,
        /// `bump` or `rebound`.
        stop: &'static str,
    },
    /// A tire whose side force no longer grows with slip.
    TireSaturated {
        /// The wheel.
        wheel: String,
        /// Its side slip, deg.
        slip_deg: f64,
    },
    /// A wheel whose load fell below a tenth of its straight-running load.
    WheelLift {
        /// The wheel.
        wheel: String,
        /// Its load, N.
        load_n: f64,
        /// Its load in straight running, N.
        straight_load_n: f64,
    },
    /// The lean stopped growing with the lateral acceleration.
    LeanLimit {
        /// Roll gained per lateral acceleration over the last step,
        /// deg per m/s² (of the roll's magnitude).
        roll_gain_deg_per_mps2: f64,
        /// A point mass's, deg per m/s².
        point_mass_gain_deg_per_mps2: f64,
        /// The internal joints turned furthest from design, deg.
        joints: Vec<JointAngle>,
    },
    /// The branch of steady turns folds back to smaller lateral
    /// accelerations.
    Fold {
        /// The internal joints turned furthest from design, deg.
        joints: Vec<JointAngle>,
    },
    /// The linkage does not assemble a little further.
    NotAssembling {
        /// The pose solver's message.
        message: String,
    },
    /// Newton finds no steady state a little further, for no reason above.
    NewtonStall {
        /// Largest generalised force left, N or N·m.
        residual: f64,
        /// The internal joints turned furthest from design, deg.
        joints: Vec<JointAngle>,
    },
    /// The next step failed otherwise.
    NextStep {
        /// The failure.
        message: String,
    },
}

/// A joint's angle from design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointAngle {
    /// The joint.
    pub joint: String,
    /// Its angle from design, deg.
    pub angle_deg: f64,
}

/// Joint angles (rad) in the report's form (deg).
fn joint_angles(joints: &[(String, f64)]) -> Vec<JointAngle> {
    joints
        .iter()
        .map(|(j, a)| JointAngle {
            joint: j.clone(),
            angle_deg: a.to_degrees(),
        })
        .collect()
}

impl TurnLimitReason {
    /// The report's form of one [`trike_dynamics::trim::TurnLimit`].
    pub fn from_limit(l: &trike_dynamics::trim::TurnLimit) -> TurnLimitReason {
        use trike_dynamics::trim::TurnLimit as L;
        match l {
            L::JointStop {
                joint,
                value,
                limit,
                slide,
            } => {
                let (f, unit) = if *slide {
                    (1e3, "mm")
                } else {
                    (180.0 / std::f64::consts::PI, "deg")
                };
                TurnLimitReason::JointStop {
                    joint: joint.clone(),
                    value: value * f,
                    limit: limit * f,
                    unit,
                }
            }
            L::SpringStop {
                element,
                length_m,
                stop_m,
                bump,
            } => TurnLimitReason::SpringStop {
                spring: element.clone(),
                length_mm: length_m * 1e3,
                stop_mm: stop_m * 1e3,
                stop: if *bump { "bump" } else { "rebound" },
            },
            L::TireSaturated { wheel, slip_rad } => TurnLimitReason::TireSaturated {
                wheel: wheel.clone(),
                slip_deg: slip_rad.to_degrees(),
            },
            L::WheelLift {
                wheel,
                load_n,
                straight_load_n,
            } => TurnLimitReason::WheelLift {
                wheel: wheel.clone(),
                load_n: *load_n,
                straight_load_n: *straight_load_n,
            },
            L::LeanLimit {
                roll_gain,
                point_mass_gain,
                joints,
            } => TurnLimitReason::LeanLimit {
                roll_gain_deg_per_mps2: roll_gain.to_degrees(),
                point_mass_gain_deg_per_mps2: point_mass_gain.to_degrees(),
                joints: joint_angles(joints),
            },
            L::Fold { joints } => TurnLimitReason::Fold {
                joints: joint_angles(joints),
            },
            L::NotAssembling(m) => TurnLimitReason::NotAssembling { message: m.clone() },
            L::NewtonStall { residual, joints } => TurnLimitReason::NewtonStall {
                residual: *residual,
                joints: joint_angles(joints),
            },
            L::NextStep(m) => TurnLimitReason::NextStep { message: m.clone() },
        }
    }
}

/// What [`Vehicle::simulate`] runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateOptions {
    /// Start speed, roll and steer added to the equilibrium's (rad), their
    /// rates, torque profiles, speed hold, drive wheel, integrator.
    pub kick: analysis::KickOptions,
    /// Rolling without slip instead of the file's tires.
    pub rolling: bool,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunEnd {
    /// The whole duration was simulated.
    Completed,
    /// |roll| exceeded the capsize limit.
    Capsized {
        /// Time, s.
        t_s: f64,
        /// Roll, rad.
        roll_rad: f64,
    },
    /// A step failed; the samples end at the last good state.
    Failed {
        /// Time of the last good state, s.
        t_s: f64,
        /// What failed.
        error: String,
    },
}

/// Work done by a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RunStats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Evaluations of the equations of motion.
    pub evaluations: usize,
}

/// The channels as a serialisable table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channels {
    /// Column names, each ending in its unit.
    pub names: Vec<String>,
    /// SI unit of each column.
    pub units: Vec<&'static str>,
    /// Columns, one value per sample.
    pub columns: Vec<Vec<f64>>,
}

/// The report of [`Vehicle::simulate`] (`trike simulate`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulateReport {
    /// Vehicle name.
    pub vehicle: String,
    /// The steering joint.
    pub steer_joint: String,
    /// How the run ended.
    pub end: RunEnd,
    /// Work done.
    pub stats: RunStats,
    /// Every channel of every sample.
    pub channels: Channels,
}

impl SimulateReport {
    /// The column named `name` (empty if there is none).
    pub fn column(&self, name: &str) -> &[f64] {
        self.channels
            .names
            .iter()
            .position(|n| n == name)
            .map_or(&[], |k| self.channels.columns[k].as_slice())
    }
}

impl Vehicle {
    fn analysis_error(&self, e: AnalysisError) -> ApiError {
        ApiError::Analysis {
            file: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn lowered(&self, rolling: bool) -> Result<Arc<Dynamics>, ApiError> {
        self.dynamics(if rolling {
            Contact::Rolling
        } else {
            Contact::AsFile
        })
    }

    /// Linear stability of upright straight running over speed: named
    /// modes, wobble, weave and capsize speeds, the roll-per-steering-torque
    /// response (`trike eigen`).
    pub fn stability(&self, opts: &StabilityOptions) -> Result<StabilityReport, ApiError> {
        let d = self.lowered(opts.rolling)?;
        let a = analysis::StabilityOptions {
            speeds_mps: opts.speeds_mps.clone(),
            scan_start_mps: opts.scan_start_mps,
            frf_hz: opts.frf_hz.clone(),
        };
        let s = analysis::stability(&d.model, &d.spec, &a).map_err(|e| self.analysis_error(e))?;
        Ok(stability_report(self.name(), &s, &d))
    }

    /// Steady turns on one circle over a list of speeds, with the indexes
    /// of Eqs. 5–7 and optionally the modes about each trim (`trike
    /// trim`). A speed without a steady turn ends the list
    /// ([`TrimReport::failed`]).
    pub fn trim(&self, opts: &TrimOptions) -> Result<TrimReport, ApiError> {
        let d = self.lowered(false)?;
        let a = analysis::CircleOptions {
            speeds_mps: opts.speeds_kmh.iter().map(|v| v / 3.6).collect(),
            radius_m: opts.radius_m,
            drive_wheel: opts.drive_wheel.clone(),
            modes: opts.modes,
        };
        let c =
            analysis::steady_circle(&d.model, &d.spec, &a).map_err(|e| self.analysis_error(e))?;
        let trims = c
            .rows
            .iter()
            .zip(&opts.speeds_kmh)
            .map(|(r, kmh)| trim_row(&d, r, *kmh))
            .collect();
        Ok(TrimReport {
            vehicle: self.name().to_string(),
            radius_m: opts.radius_m,
            trims,
            limit: c.failed.as_ref().and_then(|f| match &f.failure {
                analysis::TrimFailure::Limit(trike_dynamics::DynamicsError::NoSteadyTurn {
                    radius_m,
                    reached_lateral_accel_mps2,
                    reached_roll_rad,
                    why,
                    ..
                }) => Some(TurnLimitReport {
                    speed_kmh: opts.speeds_kmh.get(f.index).copied().unwrap_or(0.0),
                    radius_m: *radius_m,
                    reached_lateral_accel_mps2: *reached_lateral_accel_mps2,
                    reached_roll_deg: reached_roll_rad.to_degrees(),
                    reasons: why.iter().map(TurnLimitReason::from_limit).collect(),
                }),
                _ => None,
            }),
            failed: c
                .failed
                .map(|f| f.message(opts.speeds_kmh.get(f.index).copied().unwrap_or(0.0))),
            gravity_mps2: d.model.gravity(),
        })
    }

    /// A run from upright straight running after a kick, with its
    /// channels (`trike simulate`). A run that stops on a failed step is a
    /// report ([`RunEnd::Failed`]), not an error.
    pub fn simulate(&self, opts: &SimulateOptions) -> Result<SimulateReport, ApiError> {
        let d = self.lowered(opts.rolling)?;
        let r = analysis::kick_run(&d.model, &d.spec, &opts.kick)
            .map_err(|e| self.analysis_error(e))?;
        let t = analysis::channel_table(&d.model, &r).map_err(|e| self.analysis_error(e))?;
        Ok(SimulateReport {
            vehicle: self.name().to_string(),
            steer_joint: r.steer_joint,
            end: match r.run.outcome {
                Outcome::Completed => RunEnd::Completed,
                Outcome::Capsized { t_s, roll_rad } => RunEnd::Capsized { t_s, roll_rad },
                Outcome::ConstraintFailure { t_s, error } => RunEnd::Failed {
                    t_s,
                    error: error.to_string(),
                },
            },
            stats: stats(r.run.stats),
            channels: Channels {
                names: t.names,
                units: t.units,
                columns: t.columns,
            },
        })
    }
}

fn stats(s: Stats) -> RunStats {
    RunStats {
        accepted_steps: s.accepted_steps,
        rejected_steps: s.rejected_steps,
        evaluations: s.evaluations,
    }
}

/// The simulation options of `trike simulate`: `integrator` for
/// `duration_s`, a sample every `dt_s`, the other options their defaults.
pub fn simulation(
    integrator: trike_dynamics::sim::Integrator,
    dt_s: f64,
    duration_s: f64,
) -> Simulation {
    Simulation {
        integrator,
        duration_s,
        output_step_s: dt_s,
        ..Simulation::default()
    }
}

/// The sum of several profiles, `None` if none.
pub fn summed(mut profiles: Vec<Profile>) -> Option<Profile> {
    match profiles.len() {
        0 => None,
        1 => profiles.pop(),
        _ => Some(Profile::Sum(profiles)),
    }
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn pair(z: Complex<f64>) -> [f64; 2] {
    [z.re, z.im]
}

fn stability_report(name: &str, s: &Stability, d: &Dynamics) -> StabilityReport {
    let form = match &s.linearisation {
        Linearisation::Benchmark(f) => Some(f),
        Linearisation::OnTires { .. } => None,
    };
    let state_space = match s.linearisation {
        Linearisation::OnTires { sink_m } => Some(format!(
            "linear equations on tires about straight running (static equilibrium: body {:.2} mm down on the tires), state = positions [z, roll, pitch, internal], every rate but the forward speed (held), 2 lagged slips per tire",
            sink_m * 1e3
        )),
        Linearisation::Benchmark(_) => None,
    };
    StabilityReport {
        vehicle: name.to_string(),
        coordinates: s.coords.clone(),
        weave_speed_mps: s.weave_speed(),
        wobble: s
            .wobble()
            .iter()
            .map(|w| WobbleRow {
                speed_mps: w.speed_mps,
                frequency_hz: w.frequency_hz,
                damping_ratio: w.damping_ratio,
            })
            .collect(),
        capsize_speed_mps: s.capsize_speed(),
        range_notes: s.outside_range_notes(),
        crossings: s
            .labelled_crossings()
            .iter()
            .map(|c| CrossingRow {
                speed_mps: c.crossing.speed_mps,
                oscillatory: c.crossing.oscillatory,
                stabilising: c.crossing.stabilising,
                label: c.label.to_string(),
            })
            .collect(),
        coupling: form.map(|f| f.coupling),
        reference_residual: form.map(|f| f.reference_residual),
        matrices: form.map(|f| Matrices {
            M: rows(&f.m),
            C1: rows(&f.c1),
            K0: rows(&f.k0),
            K2: rows(&f.k2),
            Ke: rows(&f.ke),
            Ce: rows(&f.ce),
        }),
        state_space,
        force_elements: d.elements.clone(),
        equilibrium_residual: d.residual,
        steer_joint: s.steer_joint.clone(),
        speeds: speed_rows(s),
        frequency_response: frf_rows(s),
    }
}

fn speed_rows(s: &Stability) -> Vec<SpeedRow> {
    s.speeds
        .iter()
        .zip(&s.eigenvalues)
        .zip(s.modes.iter().zip(&s.mode_names))
        .map(|((v, ev), (ms, names))| SpeedRow {
            speed_mps: *v,
            eigenvalues: ev.iter().map(|z| pair(*z)).collect(),
            modes: ms
                .iter()
                .zip(names)
                .map(|(m, name)| ModeRow {
                    name: name.clone(),
                    eigenvalue: pair(m.eigenvalue),
                    frequency_hz: m.frequency_hz(),
                    damping_ratio: m.damping_ratio(),
                })
                .collect(),
        })
        .collect()
}

fn frf_rows(s: &Stability) -> Option<Vec<FrfRow>> {
    let frf = s.frf.as_ref()?;
    let fs = &frf.frequencies_hz;
    Some(
        s.speeds
            .iter()
            .zip(&frf.response)
            .map(|(v, hv)| FrfRow {
                speed_mps: *v,
                points: fs
                    .iter()
                    .zip(hv)
                    .map(|(f, z)| FrfPoint {
                        frequency_hz: *f,
                        re: z.re,
                        im: z.im,
                        magnitude_rad_per_nm: z.norm(),
                        phase_deg: z.arg().to_degrees(),
                        lag_s: lag_s(*z, *f),
                    })
                    .collect(),
            })
            .collect(),
    )
}

fn trim_row(d: &Dynamics, r: &analysis::TrimRow, speed_kmh: f64) -> TrimRowReport {
    let t = &r.trim;
    TrimRowReport {
        speed_kmh,
        roll_deg: t.roll_rad.to_degrees(),
        steer_torque_nm: t.steer_torque_nm,
        drive_torque_nm: t.drive_torque_nm,
        lateral_accel_mps2: t.lateral_accel_mps2,
        coordinates: d
            .model
            .independent_coords()
            .iter()
            .map(|&c| (analysis::coordinate_name(&d.spec, c), t.q[c]))
            .collect(),
        roll_index: r.roll_index,
        acceleration_index: r.acceleration_index,
        modes: r
            .modes
            .iter()
            .map(|m| ModeRow {
                name: m.name.clone(),
                eigenvalue: pair(m.eigenvalue),
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
            })
            .collect(),
        wheels: r
            .wheels
            .iter()
            .map(|w| TrimWheel {
                wheel: w.state.wheel.clone(),
                steer_deg: w.state.steer_rad.to_degrees(),
                camber_deg: w.camber_rad.map(f64::to_degrees),
                inclination_deg: w.state.camber_rad.to_degrees(),
                slip_deg: w.state.alpha_rad.to_degrees(),
                fz_n: w.state.fz_n,
                fy_n: w.state.fy_n,
                fx_n: w.state.fx_n,
                mz_nm: w.state.mz_nm,
                steering_ratio: w.steering_ratio,
            })
            .collect(),
        iterations: t.iterations,
        residual: t.residual,
    }
}

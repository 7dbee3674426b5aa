//! A run from upright straight running after a kick (roll and steer
//! angles and rates added to the static equilibrium), under a steering-
//! torque profile, a drive-torque profile and an optional speed hold
//! ([`kick_run`]), and the channels of a run as a typed table
//! ([`channel_table`]): time, position and heading, roll, steer and their
//! rates, forward speed, torques, energy, every force element's length and
//! force and, on tires, every wheel's steer, camber, slips and forces.

use super::AnalysisError;
use super::circle::drive_wheel_of;
use super::names::coordinate_name;
use crate::DynamicsError;
use crate::control::{Controller, SpeedHold, WheelDrive};
use crate::model::{Coord, Model, ModelSpec};
use crate::sim::{Input, Profile, Run, Simulation, State, run_controlled};
use nalgebra::DVector;

/// The speed hold of a run: a PI controller on the drive wheel's torque
/// holding the start speed ([`SpeedHold`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedHoldOptions {
    /// Time constant, s (critically damped).
    pub time_constant_s: f64,
    /// Largest drive torque, N·m.
    pub max_drive_torque_nm: f64,
    /// Largest brake torque, N·m.
    pub max_brake_torque_nm: f64,
}

/// What [`kick_run`] simulates.
#[derive(Debug, Clone, PartialEq)]
pub struct KickOptions {
    /// Initial forward speed, m/s.
    pub speed_mps: f64,
    /// Roll added to the static equilibrium's, rad (ISO: positive right).
    pub roll_rad: f64,
    /// Steer added to the static equilibrium's, rad (positive left).
    pub steer_rad: f64,
    /// Initial roll rate, rad/s.
    pub roll_rate_radps: f64,
    /// Initial steering rate, rad/s.
    pub steer_rate_radps: f64,
    /// Steering torque about the steering joint, N·m (positive left).
    pub steer_torque: Option<Profile>,
    /// Drive (positive) or brake torque on the drive wheel, N·m.
    pub drive_torque: Option<Profile>,
    /// Hold the start speed.
    pub hold: Option<SpeedHoldOptions>,
    /// Drive wheel (`None`: the last wheel, the rear one).
    pub drive_wheel: Option<String>,
    /// Integrator, duration, output step, capsize limit.
    pub simulation: Simulation,
}

impl Default for KickOptions {
    fn default() -> Self {
        KickOptions {
            speed_mps: 5.0,
            roll_rad: 0.0,
            steer_rad: 0.0,
            roll_rate_radps: 0.5,
            steer_rate_radps: 0.0,
            steer_torque: None,
            drive_torque: None,
            hold: None,
            drive_wheel: None,
            simulation: Simulation::default(),
        }
    }
}

/// A run after a kick.
#[derive(Debug, Clone, PartialEq)]
pub struct KickRun {
    /// The run (samples, outcome, work done).
    pub run: Run,
    /// Index in `q` of the steering angle (the first internal coordinate).
    pub steer: usize,
    /// Its joint's name.
    pub steer_joint: String,
}

/// Simulates `model` (built from `spec`) from upright straight running
/// after a kick.
///
/// ```no_run
/// # fn demo(model: &trike_dynamics::model::Model, spec: &trike_dynamics::model::ModelSpec)
/// # -> Result<(), trike_dynamics::analysis::AnalysisError> {
/// use trike_dynamics::analysis::{KickOptions, channel_table, kick_run};
/// let r = kick_run(model, spec, &KickOptions { speed_mps: 5.0, ..Default::default() })?;
/// let table = channel_table(model, &r)?;
/// println!("{} channels, {} samples", table.names.len(), table.rows());
/// # Ok(()) }
/// ```
///
/// # Errors
/// No free steering coordinate, a start that does not assemble, a
/// controller naming an unknown wheel. A failure during the run is its
/// [`Outcome`](crate::sim::Outcome), not an error.
pub fn kick_run(
    model: &Model,
    spec: &ModelSpec,
    opts: &KickOptions,
) -> Result<KickRun, AnalysisError> {
    // The steering angle is the first internal coordinate when it is free.
    let steer = model.internal(0);
    if !model.independent_coords().contains(&steer) {
        return Err(AnalysisError::NoFreeSteer);
    }
    let steer_joint = coordinate_name(spec, steer);
    let inputs: Vec<Input> = opts
        .steer_torque
        .iter()
        .map(|p| Input {
            joint: steer_joint.clone(),
            torque_nm: p.clone(),
        })
        .collect();
    let drive_wheel = drive_wheel_of(spec, opts.drive_wheel.as_ref());
    let start = kick_start(model, steer, opts)?;
    let mut controllers: Vec<Box<dyn Controller>> = Vec::new();
    if let Some(p) = &opts.drive_torque {
        controllers.push(Box::new(WheelDrive::new(model, &drive_wheel, p.clone())?));
    }
    if let Some(h) = &opts.hold {
        controllers.push(Box::new(SpeedHold::new(
            model,
            &drive_wheel,
            Profile::Constant {
                value: opts.speed_mps,
            },
            h.time_constant_s,
            h.max_drive_torque_nm,
            h.max_brake_torque_nm,
        )?));
    }
    let controllers: Vec<&dyn Controller> = controllers.iter().map(|c| c.as_ref()).collect();
    let run = run_controlled(model, &start, &inputs, &controllers, &opts.simulation)?;
    Ok(KickRun {
        run,
        steer,
        steer_joint,
    })
}

/// The start: the static equilibrium with the kick's angles added (the
/// contacts re-solved), straight running at the speed, the kick's rates.
fn kick_start(model: &Model, steer: usize, opts: &KickOptions) -> Result<State, DynamicsError> {
    let mut q0 = model.static_equilibrium(&DVector::zeros(model.n_coords()))?;
    q0[Coord::Roll as usize] += opts.roll_rad;
    q0[steer] += opts.steer_rad;
    let q0 = model.assemble(&q0)?;
    let mut u = model.forward_speeds(&q0, opts.speed_mps)?;
    let ir = model
        .speed_of(Coord::Roll as usize)
        .ok_or(DynamicsError::NoForwardSpeed)?;
    u[ir] = opts.roll_rate_radps;
    if opts.steer_rate_radps != 0.0 {
        let is = model.speed_of(steer).ok_or_else(|| {
            DynamicsError::InvalidOption(
                "the steering angle has no independent speed (rolling contact makes it dependent?)"
                    .into(),
            )
        })?;
        u[is] = opts.steer_rate_radps;
    }
    Ok(State::new(0.0, q0, u))
}

/// Channels of a run: one column per quantity, one row per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChannelTable {
    /// Column names, each ending in its unit (`t_s`, `roll_rad`,
    /// `front_l_fz_n`, `kappa`).
    pub names: Vec<String>,
    /// SI unit of each column (`1` for a ratio).
    pub units: Vec<&'static str>,
    /// Columns, each with one value per sample.
    pub columns: Vec<Vec<f64>>,
}

impl ChannelTable {
    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }

    fn push(&mut self, name: String, unit: &'static str) {
        self.names.push(name);
        self.units.push(unit);
        self.columns.push(Vec::new());
    }
}

/// The columns before the force elements' and wheels' (name, unit).
pub const BODY_CHANNELS: [(&str, &str); 13] = [
    ("t_s", "s"),
    ("x_m", "m"),
    ("y_m", "m"),
    ("yaw_rad", "rad"),
    ("yaw_rate_radps", "rad/s"),
    ("roll_rad", "rad"),
    ("steer_rad", "rad"),
    ("roll_rate_radps", "rad/s"),
    ("steer_rate_radps", "rad/s"),
    ("forward_speed_mps", "m/s"),
    ("steer_torque_nm", "N·m"),
    ("drive_torque_nm", "N·m"),
    ("energy_j", "J"),
];

/// The columns per wheel on tires (`<wheel>_<name>`, unit).
pub const WHEEL_CHANNELS: [(&str, &str); 9] = [
    ("steer_rad", "rad"),
    ("camber_rad", "rad"),
    ("slip_rad", "rad"),
    ("kappa", "1"),
    ("fz_n", "N"),
    ("fx_n", "N"),
    ("fy_n", "N"),
    ("mz_nm", "N·m"),
    ("speed_mps", "m/s"),
];

/// The channels of a run ([`BODY_CHANNELS`], then per force element
/// `<element>_length_m`, `<element>_force_n`, then on tires
/// [`WHEEL_CHANNELS`] per wheel); the time column holds the samples' times,
/// the torques the sums of the inputs and of the controllers.
///
/// # Errors
/// A sample whose pose or wheels cannot be evaluated, naming its time.
pub fn channel_table(model: &Model, r: &KickRun) -> Result<ChannelTable, AnalysisError> {
    let mut t = table_header(model, &r.run)?;
    let wheels = t.names.len() > BODY_CHANNELS.len() + 2 * model.elements().len();
    let (ir, is) = (
        model.speed_of(Coord::Roll as usize),
        model.speed_of(r.steer),
    );
    // Each row's pose is solved from the previous row's.
    let mut warm = None;
    for x in &r.run.samples {
        let st = &x.state;
        let rate = |k: Option<usize>| k.map_or(0.0, |k| st.u[k]);
        let (ch, next) = model
            .channels_from(&st.q, &st.u, &st.aux, warm.as_ref())
            .map_err(|error| AnalysisError::Channel { t_s: st.t, error })?;
        warm = Some(next);
        let qd = &ch.coordinate_rates;
        let mut row = vec![
            st.t,
            st.q[Coord::X as usize],
            st.q[Coord::Y as usize],
            st.q[Coord::Yaw as usize],
            qd[Coord::Yaw as usize],
            st.q[Coord::Roll as usize],
            st.q[r.steer],
            rate(ir),
            rate(is),
            x.forward_speed_mps,
            x.inputs.iter().sum::<f64>(),
            x.controls.iter().sum::<f64>(),
            x.energy_j,
        ];
        for [l, _, f] in &ch.elements {
            row.extend([*l, *f]);
        }
        if wheels {
            for w in &ch.wheels {
                row.extend([
                    w.steer_rad,
                    w.camber_rad,
                    w.alpha_rad,
                    w.kappa,
                    w.fz_n,
                    w.fx_n,
                    w.fy_n,
                    w.mz_nm,
                    w.speed_mps,
                ]);
            }
        }
        for (c, v) in t.columns.iter_mut().zip(row) {
            c.push(v);
        }
    }
    Ok(t)
}

/// The table's columns, empty: the wheels' only on tires, named from the
/// first sample.
fn table_header(model: &Model, run: &Run) -> Result<ChannelTable, AnalysisError> {
    let mut t = ChannelTable::default();
    for (n, u) in BODY_CHANNELS {
        t.push(n.to_string(), u);
    }
    for e in model.elements() {
        t.push(format!("{}_length_m", e.name), "m");
        t.push(format!("{}_force_n", e.name), "N");
    }
    if let Some(x) = run.samples.first()
        && model.has_tires()
    {
        for w in model.wheel_states(&x.state.q, &x.state.u, &x.state.aux)? {
            for (c, u) in WHEEL_CHANNELS {
                t.push(format!("{}_{c}", w.wheel), u);
            }
        }
    }
    Ok(t)
}

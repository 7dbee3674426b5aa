//! Nonlinear time integration of Kane's equations on the state `(q, u)`
//! (with the tires' lagged slips and the controllers' states) with
//! `q̇ = B(q) u` and `M(q) u̇ = F(q, u) + Q(q, u, t)` (`Q`: force elements,
//! tires, the rider's inputs [`Input`] and the loads of
//! [`crate::control::Controller`]s in [`run_controlled`]):
//!
//! * [`Integrator::Dopri5`] — the Dormand–Prince 5(4) embedded pair with
//!   error control (mixed absolute/relative RMS norm; PI step control
//!   `h ← 0.8 h err^(−0.17) err_old^(0.04)` limited to [0.2, 5] × h) and
//!   Shampine's fourth-order dense output for the recorded samples (Hairer, Nørsett & Wanner,
//!   *Solving Ordinary Differential Equations I*, §II.4–II.6);
//! * [`Integrator::Rk43`] — classical RK4 with a first-same-as-last fifth
//!   stage and its third-order embedded estimate, error control as above
//!   (PI exponents scaled to the estimate's order) and cubic Hermite
//!   samples: the route runs' integrator, whose stability per evaluation
//!   along lightly damped eigenvalues is 1.5–1.75 times DOPRI5's;
//! * [`Integrator::Rk4`] — the classical fixed-step method (kept as a
//!   reference and for step studies).
//!
//! After every accepted step the dependent coordinates are projected back
//! onto the holonomic contact constraints ([`Model::assemble`]), so
//! constraint drift never accumulates. [`run`] (and [`free_motion`])
//! return a typed [`Outcome`]: completed, capsized, or a constraint failure
//! with the time and the error — never a panic or a non-finite sample.

use crate::DynamicsError;
use crate::control::{Controller, load_torque};
use crate::model::{Load, Model, Warm};
use nalgebra::DVector;
use std::cell::RefCell;

/// A state of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time, s.
    pub t: f64,
    /// Generalised coordinates.
    pub q: DVector<f64>,
    /// Independent speeds.
    pub u: DVector<f64>,
    /// Auxiliary states ([`Model::n_aux`]: the tires' lagged slips; empty
    /// for rolling contact — and, at the start of a run, empty means "the
    /// steady slips of the start state").
    pub aux: DVector<f64>,
}

impl State {
    /// A state without auxiliary states (rolling contact, or a start whose
    /// tire slips are to be initialised to their steady values).
    pub fn new(t: f64, q: DVector<f64>, u: DVector<f64>) -> Self {
        State {
            t,
            q,
            u,
            aux: DVector::zeros(0),
        }
    }
}

/// A time history of one input quantity (N·m for a torque).
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// `value` at all times.
    Constant {
        /// Value.
        value: f64,
    },
    /// 0 before `t_s`, `value` from `t_s` on.
    Step {
        /// Time of the step, s.
        t_s: f64,
        /// Value after it.
        value: f64,
    },
    /// 0 before `t0_s`, rising linearly to `value` at `t1_s`, held after.
    Ramp {
        /// Start, s.
        t0_s: f64,
        /// End, s (> `t0_s`).
        t1_s: f64,
        /// Value reached.
        value: f64,
    },
    /// `value` between `t0_s` and `t1_s`, 0 elsewhere.
    Pulse {
        /// Start, s.
        t0_s: f64,
        /// End, s (> `t0_s`).
        t1_s: f64,
        /// Value.
        value: f64,
    },
    /// `amplitude · sin(2π f (t − t0))` from `t0_s` on, for `cycles` full
    /// cycles (0: for ever), 0 elsewhere.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency, Hz (> 0).
        frequency_hz: f64,
        /// Start, s.
        t0_s: f64,
        /// Number of cycles (0: no end).
        cycles: f64,
    },
    /// Linear interpolation in a table (times strictly increasing), the end
    /// values held outside it.
    Table {
        /// Times, s.
        t_s: Vec<f64>,
        /// Values.
        value: Vec<f64>,
    },
    /// The sum of several profiles.
    Sum(Vec<Profile>),
}

impl Profile {
    /// The value at time `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Profile::Constant { value } => *value,
            Profile::Step { t_s, value } => {
                if t >= *t_s {
                    *value
                } else {
                    0.0
                }
            }
            Profile::Ramp { t0_s, t1_s, value } => {
                if t <= *t0_s {
                    0.0
                } else if t >= *t1_s {
                    *value
                } else {
                    value * (t - t0_s) / (t1_s - t0_s)
                }
            }
            Profile::Pulse { t0_s, t1_s, value } => {
                if t >= *t0_s && t < *t1_s {
                    *value
                } else {
                    0.0
                }
            }
            Profile::Sine {
                amplitude,
                frequency_hz,
                t0_s,
                cycles,
            } => {
                let tau = t - t0_s;
                if tau < 0.0 || (*cycles > 0.0 && tau * frequency_hz > *cycles) {
                    0.0
                } else {
                    amplitude * (2.0 * std::f64::consts::PI * frequency_hz * tau).sin()
                }
            }
            Profile::Table { t_s, value } => {
                let (Some(first), Some(last)) = (t_s.first(), t_s.last()) else {
                    return 0.0;
                };
                if t <= *first {
                    return value[0];
                }
                if t >= *last {
                    return value[value.len() - 1];
                }
                let k = t_s.partition_point(|x| *x <= t).clamp(1, t_s.len() - 1);
                let (ta, tb) = (t_s[k - 1], t_s[k]);
                value[k - 1] + (value[k] - value[k - 1]) * (t - ta) / (tb - ta)
            }
            Profile::Sum(parts) => parts.iter().map(|p| p.at(t)).sum(),
        }
    }

    /// Checks the profile: finite numbers, ordered intervals, a positive
    /// frequency, a table of equal lengths with increasing times.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let bad = |m: String| Err(DynamicsError::InvalidOption(m));
        let fin = |w: &str, x: f64| -> Result<(), DynamicsError> {
            if x.is_finite() {
                Ok(())
            } else {
                Err(DynamicsError::NotFinite {
                    what: format!("input profile {w}"),
                    value: x,
                })
            }
        };
        match self {
            Profile::Constant { value } => fin("value", *value),
            Profile::Step { t_s, value } => {
                fin("time", *t_s)?;
                fin("value", *value)
            }
            Profile::Ramp { t0_s, t1_s, value } | Profile::Pulse { t0_s, t1_s, value } => {
                fin("start", *t0_s)?;
                fin("end", *t1_s)?;
                fin("value", *value)?;
                if t1_s <= t0_s {
                    return bad(format!(
                        "input profile: end {t1_s} s is not after start {t0_s} s"
                    ));
                }
                Ok(())
            }
            Profile::Sine {
                amplitude,
                frequency_hz,
                t0_s,
                cycles,
            } => {
                fin("amplitude", *amplitude)?;
                fin("frequency", *frequency_hz)?;
                fin("start", *t0_s)?;
                fin("cycles", *cycles)?;
                if *frequency_hz <= 0.0 {
                    return bad(format!(
                        "input profile: frequency {frequency_hz} Hz must be positive"
                    ));
                }
                if *cycles < 0.0 {
                    return bad(format!("input profile: {cycles} cycles must be ≥ 0"));
                }
                Ok(())
            }
            Profile::Table { t_s, value } => {
                if t_s.is_empty() || t_s.len() != value.len() {
                    return bad(format!(
                        "input table: {} times and {} values (need equal, non-zero counts)",
                        t_s.len(),
                        value.len()
                    ));
                }
                for (k, (t, v)) in t_s.iter().zip(value).enumerate() {
                    fin(&format!("table time (row {})", k + 1), *t)?;
                    fin(&format!("table value (row {})", k + 1), *v)?;
                    if k > 0 && *t <= t_s[k - 1] {
                        return bad(format!(
                            "input table: time {t} s (row {}) does not increase",
                            k + 1
                        ));
                    }
                }
                Ok(())
            }
            Profile::Sum(parts) => parts.iter().try_for_each(Profile::validate),
        }
    }
}

/// A rider input: a torque about a joint's axis (the steering joint: the
/// rider's steering torque, positive turning left) following a profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// Joint name.
    pub joint: String,
    /// Torque history, N·m.
    pub torque_nm: Profile,
}

fn loads_at(inputs: &[Input], t: f64) -> Vec<Load> {
    inputs
        .iter()
        .map(|i| Load::JointTorque {
            joint: i.joint.clone(),
            torque_nm: i.torque_nm.at(t),
        })
        .collect()
}

/// Accelerations `u̇ = M⁻¹ (F + Q)` (by [`Model::kane_directional`], the
/// force elements and `loads`) and coordinate rates `q̇ = B u`.
pub fn rates_with(
    model: &Model,
    q: &DVector<f64>,
    u: &DVector<f64>,
    loads: &[Load],
) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
    let aux = DVector::zeros(model.n_aux());
    rates_warm(model, q, u, &aux, loads, None).map(|(qd, ud, _, _)| (qd, ud))
}

/// The error for a generalised mass `m` that is not positive definite at
/// `q`: its smallest eigenvalue against its largest, the coordinate its
/// eigenvector moves most, and the body's roll. `M = Wᵀ M_b W` is positive
/// definite wherever the independent speeds parametrise the linkage's
/// motion, so this names a pose at or next to a singular one (a linkage
/// toggling, or two coordinates moving it the same way).
fn singular_mass(model: &Model, m: &nalgebra::DMatrix<f64>, q: &DVector<f64>) -> DynamicsError {
    let roll = q.get(4).map_or(f64::NAN, |r| r.to_degrees());
    if m.iter().any(|x| !x.is_finite()) {
        return DynamicsError::Singular(format!(
            "generalised mass has a non-finite entry at {roll:.1}° of roll"
        ));
    }
    // Bounded iterations (an unbounded eigen solve is a hang risk, as
    // issue 18 found for the SVD).
    let Some(eig) = nalgebra::SymmetricEigen::try_new(m.clone(), f64::EPSILON, 1000) else {
        return DynamicsError::Singular(format!(
            "generalised mass not positive definite at {roll:.1}° of roll (its eigenvalues did not converge either)"
        ));
    };
    let (mut lo, mut hi) = (0, 0);
    for (k, l) in eig.eigenvalues.iter().enumerate() {
        if *l < eig.eigenvalues[lo] {
            lo = k;
        }
        if *l > eig.eigenvalues[hi] {
            hi = k;
        }
    }
    let along = |k: usize| {
        let c = eig.eigenvectors.column(k).iamax();
        model
            .independent_speeds()
            .get(c)
            .map_or_else(|| format!("speed {c}"), |&qi| model.coordinate_label(qi))
    };
    DynamicsError::Singular(format!(
        "generalised mass not positive definite at {roll:.1}° of roll: eigenvalues from {:.3e} (mostly `{}`) to {:.3e} (mostly `{}`) — the linkage is at or next to a singular pose, where a small motion of one coordinate moves the other joints without bound",
        eig.eigenvalues[lo],
        along(lo),
        eig.eigenvalues[hi],
        along(hi)
    ))
}

/// `(q̇, u̇, aux˙)` and the warm start they leave for the next evaluation.
pub type StateRates = (DVector<f64>, DVector<f64>, DVector<f64>, Warm);

/// Rates of a whole state `(q̇, u̇, aux˙)` with the linkage pose solved
/// from `warm` (the design pose when `None`); returns the warm start for
/// the next nearby evaluation too.
pub fn rates_warm(
    model: &Model,
    q: &DVector<f64>,
    u: &DVector<f64>,
    aux: &DVector<f64>,
    loads: &[Load],
    warm: Option<&Warm>,
) -> Result<StateRates, DynamicsError> {
    let ((m, f, qd), next, aux_dot) = model.kane_directional_rates(q, u, aux, loads, warm)?;
    let Some(chol) = m.cholesky() else {
        // The factorisation consumed `M`: evaluated again for the message
        // (off the hot path).
        let ((m, _, _), _, _) = model.kane_directional_rates(q, u, aux, loads, warm)?;
        return Err(singular_mass(model, &m, q));
    };
    let ud = chol.solve(&f);
    if let Some(x) = ud
        .iter()
        .chain(qd.iter())
        .chain(aux_dot.iter())
        .find(|x| !x.is_finite())
    {
        return Err(DynamicsError::NotFinite {
            what: "state rate".into(),
            value: *x,
        });
    }
    Ok((qd, ud, aux_dot, next))
}

/// [`rates_with`] without applied loads (force elements included).
pub fn rates(
    model: &Model,
    q: &DVector<f64>,
    u: &DVector<f64>,
) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
    rates_with(model, q, u, &[])
}

/// One RK4 step of length `dt`, then the dependent coordinates re-solved.
pub fn rk4_step(model: &Model, s: &State, dt: f64) -> Result<State, DynamicsError> {
    rk4_step_with(model, s, dt, &[])
}

/// [`rk4_step`] with rider inputs.
pub fn rk4_step_with(
    model: &Model,
    s: &State,
    dt: f64,
    inputs: &[Input],
) -> Result<State, DynamicsError> {
    let aux0 = if s.aux.len() == model.n_aux() {
        s.aux.clone()
    } else {
        model.steady_slips(&s.q, &s.u)?
    };
    let f = |t: f64, q: &DVector<f64>, u: &DVector<f64>, a: &DVector<f64>| {
        rates_warm(model, q, u, a, &loads_at(inputs, t), None).map(|(qd, ud, ad, _)| (qd, ud, ad))
    };
    let h2 = dt / 2.0;
    let (k1q, k1u, k1a) = f(s.t, &s.q, &s.u, &aux0)?;
    let (k2q, k2u, k2a) = f(
        s.t + h2,
        &(&s.q + &k1q * h2),
        &(&s.u + &k1u * h2),
        &(&aux0 + &k1a * h2),
    )?;
    let (k3q, k3u, k3a) = f(
        s.t + h2,
        &(&s.q + &k2q * h2),
        &(&s.u + &k2u * h2),
        &(&aux0 + &k2a * h2),
    )?;
    let (k4q, k4u, k4a) = f(
        s.t + dt,
        &(&s.q + &k3q * dt),
        &(&s.u + &k3u * dt),
        &(&aux0 + &k3a * dt),
    )?;
    let q = &s.q + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
    let u = &s.u + (k1u + k2u * 2.0 + k3u * 2.0 + k4u) * (dt / 6.0);
    let aux = &aux0 + (k1a + k2a * 2.0 + k3a * 2.0 + k4a) * (dt / 6.0);
    Ok(State {
        t: s.t + dt,
        q: model.assemble(&q)?,
        u,
        aux,
    })
}

/// `steps` RK4 steps of length `dt` from `start`; returns every state, the
/// start included.
pub fn simulate(
    model: &Model,
    start: &State,
    dt: f64,
    steps: usize,
) -> Result<Vec<State>, DynamicsError> {
    let mut out = Vec::with_capacity(steps + 1);
    out.push(start.clone());
    let mut s = start.clone();
    for _ in 0..steps {
        s = rk4_step(model, &s, dt)?;
        out.push(s.clone());
    }
    Ok(out)
}

/// Options of a free-motion run ([`free_motion`]): fixed-step RK4, one
/// sample per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeMotion {
    /// RK4 step, s (> 0). The last step is shortened to end at `duration_s`.
    pub dt_s: f64,
    /// Length of the run, s (≥ 0).
    pub duration_s: f64,
    /// The run stops as capsized once |roll| exceeds this, rad (> 0).
    pub capsize_roll_rad: f64,
    /// Largest number of steps allowed (guards against a tiny `dt_s`).
    pub max_steps: usize,
}

impl Default for FreeMotion {
    fn default() -> Self {
        FreeMotion {
            dt_s: 0.01,
            duration_s: 10.0,
            capsize_roll_rad: 80f64.to_radians(),
            max_steps: 10_000_000,
        }
    }
}

/// The time integrator of a [`Simulation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical RK4 with a fixed step; a sample at every output time,
    /// which must be a whole number of steps apart.
    Rk4 {
        /// Step, s (> 0).
        dt_s: f64,
    },
    /// Dormand–Prince 5(4) with error control; samples by dense output.
    Dopri5 {
        /// Relative tolerance (> 0).
        rtol: f64,
        /// Absolute tolerance, in the units of each state component (> 0).
        atol: f64,
        /// Largest step, s (> 0).
        max_step_s: f64,
    },
    /// Classical RK4 with error control: a third-order embedded solution
    /// from a fifth, first-same-as-last stage (the derivative at the new
    /// state, which starts the next step), so four evaluations a step;
    /// samples by cubic Hermite interpolation. Per evaluation its
    /// stability interval along lightly damped oscillatory eigenvalues is
    /// 1.5–1.75 times DOPRI5's (docs/dynamics.md).
    Rk43 {
        /// Relative tolerance (> 0).
        rtol: f64,
        /// Absolute tolerance, in the units of each state component (> 0).
        atol: f64,
        /// Largest step, s (> 0).
        max_step_s: f64,
    },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Dopri5 {
            rtol: 1e-8,
            atol: 1e-8,
            max_step_s: 0.05,
        }
    }
}

/// Options of a run ([`run`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Simulation {
    /// The integrator.
    pub integrator: Integrator,
    /// Length of the run, s (≥ 0).
    pub duration_s: f64,
    /// Time between samples, s (> 0); the last sample is at the end.
    pub output_step_s: f64,
    /// The run stops as capsized once |roll| exceeds this, rad (> 0).
    pub capsize_roll_rad: f64,
    /// Largest number of integration steps (accepted and rejected).
    pub max_steps: usize,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            integrator: Integrator::default(),
            duration_s: 10.0,
            output_step_s: 0.01,
            capsize_roll_rad: 80f64.to_radians(),
            max_steps: 10_000_000,
        }
    }
}

/// One recorded state of a run with its energy, forward speed and inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The state.
    pub state: State,
    /// Kinetic plus potential energy (`Σ m g z` and the springs), J.
    pub energy_j: f64,
    /// Forward speed ([`Model::forward_speed`]), m/s.
    pub forward_speed_mps: f64,
    /// Each tire's steer angle ([`crate::model::WheelState::steer_rad`],
    /// from the same pose solve as the energy), rad; empty for rolling
    /// contact.
    pub wheel_steer_rad: Vec<f64>,
    /// The value of each input at this time (N·m), in the order given.
    pub inputs: Vec<f64>,
    /// The torque of each controller load at this time (N·m), in the order
    /// of the controllers and their loads ([`run_controlled`]).
    pub controls: Vec<f64>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The whole duration was simulated.
    Completed,
    /// |roll| exceeded the capsize limit; the last sample is the first
    /// beyond it.
    Capsized {
        /// Time, s.
        t_s: f64,
        /// Roll there, rad.
        roll_rad: f64,
    },
    /// A step failed (the contacts or the linkage could not be solved, a
    /// singular mass matrix, a non-finite state, or the step size fell
    /// below 1e-10 s); the samples end at the last good state.
    ConstraintFailure {
        /// Time of the last good state, s.
        t_s: f64,
        /// What failed.
        error: DynamicsError,
    },
}

/// Work done by a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (error too large or a failed evaluation).
    pub rejected_steps: usize,
    /// Evaluations of the equations of motion.
    pub evaluations: usize,
}

/// The result of [`run`] or [`free_motion`].
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Every sample from the start, all finite.
    pub samples: Vec<Sample>,
    /// How the run ended.
    pub outcome: Outcome,
    /// Work done.
    pub stats: Stats,
}

fn sample(
    model: &Model,
    s: State,
    inputs: &[Input],
    controllers: &[&dyn Controller],
    x: &[f64],
    warm: Option<&Warm>,
) -> Result<Sample, DynamicsError> {
    if let Some(x) = s.q.iter().chain(s.u.iter()).find(|x| !x.is_finite()) {
        return Err(DynamicsError::NotFinite {
            what: format!("state at t = {} s", s.t),
            value: *x,
        });
    }
    let (t, v, fs, wheel_steer_rad) = model.energy_and_speed_from(&s.q, &s.u, warm)?;
    let energy_j = finite_or(t + v, "energy", s.t)?;
    let forward_speed_mps = finite_or(fs, "forward speed", s.t)?;
    let inputs = inputs.iter().map(|i| i.torque_nm.at(s.t)).collect();
    let mut controls = Vec::new();
    let mut off = 0;
    for c in controllers {
        let n = c.n_states();
        let a = c.actuate(model, s.t, &s.q, &s.u, &s.aux, &x[off..off + n])?;
        off += n;
        controls.extend(a.loads.iter().map(load_torque));
    }
    Ok(Sample {
        state: s,
        energy_j,
        forward_speed_mps,
        wheel_steer_rad,
        inputs,
        controls,
    })
}

fn finite_or(x: f64, what: &str, t: f64) -> Result<f64, DynamicsError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(DynamicsError::NotFinite {
            what: format!("{what} at t = {t} s"),
            value: x,
        })
    }
}

/// Free motion (no applied loads but the force elements) from `start`
/// (its dependent coordinates are re-solved first): RK4 steps of
/// `opts.dt_s` until `opts.duration_s`, stopping early on capsize or on a
/// failed step. Errors only for bad options or a start state that cannot
/// be evaluated; anything that goes wrong later is an [`Outcome`].
pub fn free_motion(model: &Model, start: &State, opts: &FreeMotion) -> Result<Run, DynamicsError> {
    if !(opts.dt_s.is_finite() && opts.dt_s > 0.0) {
        return Err(DynamicsError::InvalidOption(format!(
            "time step {} s must be positive",
            opts.dt_s
        )));
    }
    run(
        model,
        start,
        &[],
        &Simulation {
            integrator: Integrator::Rk4 { dt_s: opts.dt_s },
            duration_s: opts.duration_s,
            output_step_s: opts.dt_s,
            capsize_roll_rad: opts.capsize_roll_rad,
            max_steps: opts.max_steps,
        },
    )
}

fn check(opts: &Simulation, inputs: &[Input]) -> Result<(), DynamicsError> {
    let bad = |m: String| Err(DynamicsError::InvalidOption(m));
    let pos = |x: f64| x.is_finite() && x > 0.0;
    if !(opts.duration_s.is_finite() && opts.duration_s >= 0.0) {
        return bad(format!("duration {} s must be ≥ 0", opts.duration_s));
    }
    if !pos(opts.output_step_s) {
        return bad(format!(
            "output step {} s must be positive",
            opts.output_step_s
        ));
    }
    if !pos(opts.capsize_roll_rad) {
        return bad(format!(
            "capsize roll {} rad must be positive",
            opts.capsize_roll_rad
        ));
    }
    match opts.integrator {
        Integrator::Rk4 { dt_s } => {
            if !pos(dt_s) {
                return bad(format!("time step {dt_s} s must be positive"));
            }
            let steps = (opts.duration_s / dt_s - 1e-9).ceil().max(0.0);
            if steps > opts.max_steps as f64 {
                return bad(format!(
                    "{} s in steps of {dt_s} s is more than {} steps",
                    opts.duration_s, opts.max_steps
                ));
            }
            let ratio = opts.output_step_s / dt_s;
            if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
                return bad(format!(
                    "output step {} s is not a whole number of RK4 steps of {dt_s} s",
                    opts.output_step_s
                ));
            }
        }
        Integrator::Dopri5 {
            rtol,
            atol,
            max_step_s,
        }
        | Integrator::Rk43 {
            rtol,
            atol,
            max_step_s,
        } => {
            for (w, x) in [
                ("relative tolerance", rtol),
                ("absolute tolerance", atol),
                ("largest step", max_step_s),
            ] {
                if !pos(x) {
                    return bad(format!("{w} {x} must be positive"));
                }
            }
        }
    }
    for i in inputs {
        i.torque_nm.validate()?;
    }
    Ok(())
}

/// How one attempted step ended.
enum Attempt {
    /// The new state, the error norm and the stages (for dense output).
    Done {
        y: DVector<f64>,
        err: f64,
        k: Vec<DVector<f64>>,
    },
    /// An evaluation failed.
    Failed(DynamicsError),
}

// Dormand–Prince 5(4) coefficients.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus the embedded fourth-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Safety factor of the step-size controller (0.8 as in Shampine's
/// `ode45`: fewer rejected steps where an oscillation limits the step).
const SAFETY: f64 = 0.8;
/// Exponents of the PI step-size controller: `h ∝ err^(−α) err_old^β`.
const PI_BETA: f64 = 0.04;
const PI_ALPHA: f64 = 0.2 - 0.75 * PI_BETA;
/// Shampine's dense-output weights.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// An embedded explicit Runge–Kutta pair whose last stage is the
/// derivative at the new state (first same as last): nodes, stage rows
/// (row `s` uses its first `s` entries; the last row is the propagated
/// solution's weights), the weights of the error estimate `y − ŷ`, the
/// dense-output weights (Shampine's for DOPRI5; all zero for the cubic
/// Hermite between the step's ends) and the PI controller's exponents
/// `h ∝ err^(−α) err_old^β`.
struct Pair {
    c: &'static [f64],
    a: &'static [[f64; 6]],
    e: &'static [f64],
    d: &'static [f64],
    alpha: f64,
    beta: f64,
}

const DOPRI5: Pair = Pair {
    c: &C,
    a: &A,
    e: &E,
    d: &D,
    alpha: PI_ALPHA,
    beta: PI_BETA,
};

/// PI exponent `β` of [`RK43`]: DOPRI5's 0.04 scaled to the error
/// estimate's order (h⁴ instead of h⁵).
const RK43_BETA: f64 = 0.05;

/// Classical RK4 (Kutta 1901) with the FSAL stage `k₅ = f(t + h, y₁)`.
/// The embedded `ŷ = y + h (k₁/6 + k₂/3 + k₃/3 + k₅/6)` uses the derivative
/// at the new state in place of `k₄`. With the nodes `(0, ½, ½, 1, 1)`,
/// `b − b̂ = (0, 0, 0, γ, −γ)` is the only family meeting the
/// third-order conditions (`Σ b̂ = 1`, `Σ b̂ c = ½`, `Σ b̂ c² = ⅓`,
/// `Σ b̂ A c = ⅙`), and it fails `Σ b̂ A c² = 1/12` by `γ/12` (and
/// `Σ b̂ A A c = 1/24` by `−γ/12`): an estimate of order h⁴ for every
/// `γ ≠ 0` (here `γ = 1/6`).
const RK43: Pair = Pair {
    c: &[0.0, 0.5, 0.5, 1.0, 1.0],
    a: &[
        [0.0; 6],
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0, 0.0],
    ],
    e: &[0.0, 0.0, 0.0, 1.0 / 6.0, -1.0 / 6.0],
    d: &[0.0; 5],
    alpha: 0.25 - 0.75 * RK43_BETA,
    beta: RK43_BETA,
};

/// Integrates `model` from `start` (dependent coordinates re-solved first)
/// with the rider `inputs` for `opts.duration_s`, recording a [`Sample`]
/// every `opts.output_step_s`. Errors only for bad options or inputs, or a
/// start state that cannot be evaluated; anything that goes wrong later
/// ends the run with an [`Outcome`], keeping every sample computed so far.
pub fn run(
    model: &Model,
    start: &State,
    inputs: &[Input],
    opts: &Simulation,
) -> Result<Run, DynamicsError> {
    run_controlled(model, start, inputs, &[], opts)
}

/// [`run`] with `controllers` evaluated inside the equations of motion:
/// their loads are added to the inputs' at every evaluation, their states
/// are integrated with the vehicle's (started from
/// [`Controller::initial_states`]), and their loads are recorded in
/// [`Sample::controls`].
pub fn run_controlled(
    model: &Model,
    start: &State,
    inputs: &[Input],
    controllers: &[&dyn Controller],
    opts: &Simulation,
) -> Result<Run, DynamicsError> {
    check(opts, inputs)?;
    let nq = start.q.len();
    let nu = start.u.len();
    let q0 = model.assemble(&start.q)?;
    let aux0 = if start.aux.len() == model.n_aux() {
        start.aux.clone()
    } else if start.aux.is_empty() {
        model.steady_slips(&q0, &start.u)?
    } else {
        return Err(DynamicsError::InvalidOption(format!(
            "the start has {} auxiliary states, the model {}",
            start.aux.len(),
            model.n_aux()
        )));
    };
    let mut x0 = Vec::new();
    for c in controllers {
        let x = c.initial_states(model, start.t, &q0, &start.u)?;
        if x.len() != c.n_states() {
            return Err(DynamicsError::InvalidOption(format!(
                "controller `{}` gave {} initial states for {}",
                c.name(),
                x.len(),
                c.n_states()
            )));
        }
        x0.extend(x);
    }
    let x0 = DVector::from_vec(x0);
    let nx = x0.len();
    let na = aux0.len();
    let first = sample(
        model,
        State {
            t: start.t,
            q: q0.clone(),
            u: start.u.clone(),
            aux: aux0.clone(),
        },
        inputs,
        controllers,
        x0.as_slice(),
        None,
    )?;
    let t0 = start.t;
    let t_end = t0 + opts.duration_s;
    let n_out = (opts.duration_s / opts.output_step_s - 1e-9)
        .ceil()
        .max(0.0) as usize;
    let out_time = |k: usize| {
        if k >= n_out {
            t_end
        } else {
            t0 + k as f64 * opts.output_step_s
        }
    };
    let mut samples = Vec::with_capacity(n_out + 1);
    samples.push(first);
    let mut stats = Stats::default();
    let roll_of = |q: &DVector<f64>| q[crate::model::Coord::Roll as usize];
    // y = [q, u, aux, controller states].
    let split = |y: &DVector<f64>| {
        (
            y.rows(0, nq).into_owned(),
            y.rows(nq, nu).into_owned(),
            y.rows(nq + nu, na).into_owned(),
            y.rows(nq + nu + na, nx).into_owned(),
        )
    };
    let join = |q: &DVector<f64>, u: &DVector<f64>, a: &DVector<f64>, x: &DVector<f64>| {
        let mut y = DVector::zeros(q.len() + u.len() + a.len() + x.len());
        y.rows_mut(0, q.len()).copy_from(q);
        y.rows_mut(q.len(), u.len()).copy_from(u);
        y.rows_mut(q.len() + u.len(), a.len()).copy_from(a);
        y.rows_mut(q.len() + u.len() + a.len(), x.len())
            .copy_from(x);
        y
    };
    // The linkage pose of the last evaluation warm-starts the next pose
    // solve (a function of the run's history only, so runs stay
    // deterministic).
    let warm: RefCell<Option<Warm>> = RefCell::new(None);
    let f = |t: f64, y: &DVector<f64>| -> Result<DVector<f64>, DynamicsError> {
        let (q, u, a, x) = split(y);
        let mut loads = loads_at(inputs, t);
        let mut xd = DVector::zeros(nx);
        let mut off = 0;
        for c in controllers {
            let n = c.n_states();
            let act = c.actuate(model, t, &q, &u, &a, &x.as_slice()[off..off + n])?;
            if act.rates.len() != n {
                return Err(DynamicsError::InvalidOption(format!(
                    "controller `{}` gave {} state rates for {n}",
                    c.name(),
                    act.rates.len()
                )));
            }
            xd.rows_mut(off, n).copy_from_slice(&act.rates);
            off += n;
            loads.extend(act.loads);
        }
        let (qd, ud, ad, next) = rates_warm(model, &q, &u, &a, &loads, warm.borrow().as_ref())?;
        *warm.borrow_mut() = Some(next);
        Ok(join(&qd, &ud, &ad, &xd))
    };
    // Records the sample at output `k` (returns the outcome if the run must
    // stop there).
    let push = |samples: &mut Vec<Sample>, st: State, x: &DVector<f64>| -> Option<Outcome> {
        let t_s = st.t;
        let got = sample(
            model,
            st,
            inputs,
            controllers,
            x.as_slice(),
            warm.borrow().as_ref(),
        );
        match got {
            Ok(s) => {
                let r = roll_of(&s.state.q);
                samples.push(s);
                (r.abs() > opts.capsize_roll_rad).then_some(Outcome::Capsized { t_s, roll_rad: r })
            }
            Err(error) => Some(Outcome::ConstraintFailure {
                t_s: samples.last().map_or(t_s, |s| s.state.t),
                error,
            }),
        }
    };
    let mut t = t0;
    let mut y = join(&q0, &start.u, &aux0, &x0);
    let mut next_out = 1usize;
    match opts.integrator {
        Integrator::Rk4 { dt_s } => {
            let steps = (opts.duration_s / dt_s - 1e-9).ceil().max(0.0) as usize;
            let per_out = (opts.output_step_s / dt_s).round().max(1.0) as usize;
            for k in 0..steps {
                let last = k + 1 == steps;
                let dt = if last { t_end - t } else { dt_s };
                stats.evaluations += 4;
                let step = (|| -> Result<DVector<f64>, DynamicsError> {
                    let k1 = f(t, &y)?;
                    let k2 = f(t + dt / 2.0, &(&y + &k1 * (dt / 2.0)))?;
                    let k3 = f(t + dt / 2.0, &(&y + &k2 * (dt / 2.0)))?;
                    let k4 = f(t + dt, &(&y + &k3 * dt))?;
                    let y1 = &y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
                    let (q1, u1, a1, x1) = split(&y1);
                    let qp = model.assemble_from(&q1, warm.borrow().as_ref())?;
                    Ok(join(&qp, &u1, &a1, &x1))
                })();
                match step {
                    Ok(y1) => {
                        y = y1;
                        t = if last {
                            t_end
                        } else {
                            t0 + (k + 1) as f64 * dt_s
                        };
                        stats.accepted_steps += 1;
                        if last || (k + 1) % per_out == 0 {
                            let (q, u, aux, x) = split(&y);
                            if let Some(o) = push(&mut samples, State { t, q, u, aux }, &x) {
                                return Ok(Run {
                                    samples,
                                    outcome: o,
                                    stats,
                                });
                            }
                        }
                    }
                    Err(error) => {
                        let outcome = Outcome::ConstraintFailure { t_s: t, error };
                        return Ok(Run {
                            samples,
                            outcome,
                            stats,
                        });
                    }
                }
            }
            return Ok(Run {
                samples,
                outcome: Outcome::Completed,
                stats,
            });
        }
        Integrator::Dopri5 {
            rtol,
            atol,
            max_step_s,
        }
        | Integrator::Rk43 {
            rtol,
            atol,
            max_step_s,
        } => {
            let pair = if matches!(opts.integrator, Integrator::Rk43 { .. }) {
                &RK43
            } else {
                &DOPRI5
            };
            let stages = pair.c.len();
            let mut k1 = match f(t, &y) {
                Ok(k) => k,
                Err(error) => {
                    let outcome = Outcome::ConstraintFailure { t_s: t, error };
                    return Ok(Run {
                        samples,
                        outcome,
                        stats,
                    });
                }
            };
            stats.evaluations += 1;
            // Initial step: the error estimate of an Euler step (Hairer's
            // first guess), bounded by the largest step.
            let sc0 = y.map(|x| atol + rtol * x.abs());
            let d0 = (y.component_div(&sc0)).norm() / (y.len() as f64).sqrt();
            let d1 = (k1.component_div(&sc0)).norm() / (y.len() as f64).sqrt();
            let mut h = if d0 < 1e-5 || d1 < 1e-5 {
                1e-4
            } else {
                0.01 * d0 / d1
            };
            h = h.min(max_step_s).min(opts.duration_s.max(1e-12));
            let mut last_failure: Option<DynamicsError> = None;
            let mut err_old = 1e-4_f64;
            while t < t_end && next_out <= n_out {
                if stats.accepted_steps + stats.rejected_steps >= opts.max_steps {
                    let outcome = Outcome::ConstraintFailure {
                        t_s: t,
                        error: DynamicsError::InvalidOption(format!(
                            "more than {} integration steps",
                            opts.max_steps
                        )),
                    };
                    return Ok(Run {
                        samples,
                        outcome,
                        stats,
                    });
                }
                if h < 1e-10 {
                    let error = last_failure.take().unwrap_or_else(|| {
                        DynamicsError::Singular(format!(
                            "step size fell below 1e-10 s at t = {t} s"
                        ))
                    });
                    let outcome = Outcome::ConstraintFailure { t_s: t, error };
                    return Ok(Run {
                        samples,
                        outcome,
                        stats,
                    });
                }
                let h_step = h.min(t_end - t);
                let attempt = (|| -> Attempt {
                    let mut k: Vec<DVector<f64>> = Vec::with_capacity(stages);
                    k.push(k1.clone());
                    for s in 1..stages {
                        let mut ys = y.clone();
                        for (j, kj) in k.iter().enumerate() {
                            if pair.a[s][j] != 0.0 {
                                ys.axpy(h_step * pair.a[s][j], kj, 1.0);
                            }
                        }
                        if s == stages - 1 {
                            // The propagated solution (FSAL stage).
                            match f(t + h_step, &ys) {
                                Ok(k7) => {
                                    k.push(k7);
                                    let mut e = DVector::zeros(y.len());
                                    for (j, kj) in k.iter().enumerate() {
                                        if pair.e[j] != 0.0 {
                                            e.axpy(h_step * pair.e[j], kj, 1.0);
                                        }
                                    }
                                    let sc =
                                        y.zip_map(&ys, |a, b| atol + rtol * a.abs().max(b.abs()));
                                    let err = e.component_div(&sc).norm() / (y.len() as f64).sqrt();
                                    return Attempt::Done { y: ys, err, k };
                                }
                                Err(e) => return Attempt::Failed(e),
                            }
                        }
                        match f(t + pair.c[s] * h_step, &ys) {
                            Ok(ks) => k.push(ks),
                            Err(e) => return Attempt::Failed(e),
                        }
                    }
                    Attempt::Failed(DynamicsError::Singular("unreachable stage".into()))
                })();
                match attempt {
                    Attempt::Failed(e) => {
                        stats.evaluations += stages - 1;
                        stats.rejected_steps += 1;
                        last_failure = Some(e);
                        h = h_step * 0.25;
                    }
                    Attempt::Done { y: y1, err, k } => {
                        stats.evaluations += stages - 1;
                        if !err.is_finite() || err > 1.0 {
                            stats.rejected_steps += 1;
                            let fac = if err.is_finite() {
                                (SAFETY * err.powf(-pair.alpha)).clamp(0.2, 1.0)
                            } else {
                                0.2
                            };
                            h = h_step * fac;
                            continue;
                        }
                        last_failure = None;
                        // Dense output for the samples inside the step.
                        let t1 = t + h_step;
                        let ydiff = &y1 - &y;
                        let bspl = &k[0] * h_step - &ydiff;
                        let r4 = &ydiff - &k[stages - 1] * h_step - &bspl;
                        // With no dense weights (RK43) the interpolant
                        // below is the cubic Hermite of the step's ends.
                        let mut r5 = DVector::zeros(y.len());
                        for (j, kj) in k.iter().enumerate() {
                            if pair.d[j] != 0.0 {
                                r5.axpy(h_step * pair.d[j], kj, 1.0);
                            }
                        }
                        while next_out <= n_out
                            && out_time(next_out) <= t1 + 1e-12 * t1.abs().max(1.0)
                        {
                            let to = out_time(next_out);
                            let th = ((to - t) / h_step).clamp(0.0, 1.0);
                            let th1 = 1.0 - th;
                            let yo = &y + (&ydiff + (&bspl + (&r4 + &r5 * th1) * th) * th1) * th;
                            let (q, u, aux, x) = split(&yo);
                            next_out += 1;
                            if let Some(o) = push(&mut samples, State { t: to, q, u, aux }, &x) {
                                return Ok(Run {
                                    samples,
                                    outcome: o,
                                    stats,
                                });
                            }
                        }
                        // Accept: project onto the contact constraints. On
                        // tires there are none, and the FSAL stage has just
                        // solved the linkage at exactly this state (all that
                        // `assemble_from` would check there).
                        let (q1, u1, a1, x1) = split(&y1);
                        let assembled = if model.has_tires() {
                            Ok(q1.clone())
                        } else {
                            model.assemble_from(&q1, warm.borrow().as_ref())
                        };
                        match assembled {
                            Ok(qp) => {
                                let moved = (&qp - &q1).amax();
                                y = join(&qp, &u1, &a1, &x1);
                                t = t1;
                                stats.accepted_steps += 1;
                                let mut k7 = k
                                    .into_iter()
                                    .nth(stages - 1)
                                    .unwrap_or_else(|| DVector::zeros(0));
                                if moved > 1e-12 || k7.len() != y.len() {
                                    match f(t, &y) {
                                        Ok(kk) => {
                                            stats.evaluations += 1;
                                            k7 = kk;
                                        }
                                        Err(error) => {
                                            let outcome =
                                                Outcome::ConstraintFailure { t_s: t, error };
                                            return Ok(Run {
                                                samples,
                                                outcome,
                                                stats,
                                            });
                                        }
                                    }
                                }
                                k1 = k7;
                            }
                            Err(error) => {
                                let outcome = Outcome::ConstraintFailure { t_s: t, error };
                                return Ok(Run {
                                    samples,
                                    outcome,
                                    stats,
                                });
                            }
                        }
                        // PI step control (Gustafsson; Hairer's DOPRI5
                        // constants): smooth steps where stability, not
                        // accuracy, limits them.
                        let e = err.max(1e-10);
                        let fac = (SAFETY * e.powf(-pair.alpha) * err_old.powf(pair.beta))
                            .clamp(0.2, 5.0);
                        err_old = e.max(1e-4);
                        h = (h_step * fac).min(max_step_s);
                    }
                }
            }
        }
    }
    Ok(Run {
        samples,
        outcome: Outcome::Completed,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Σ w_i φ(stage i)` for one order condition of an explicit pair.
    fn weighted(w: &[f64], per_stage: &[f64]) -> f64 {
        w.iter().zip(per_stage).map(|(a, b)| a * b).sum()
    }

    /// Per stage: `c_i^p`, `(A c^p)_i` and `(A A c)_i`.
    fn terms(p: &Pair) -> (Vec<[f64; 4]>, Vec<[f64; 3]>, Vec<f64>) {
        let s = p.c.len();
        let cp: Vec<[f64; 4]> = p.c.iter().map(|c| [1.0, *c, c * c, c * c * c]).collect();
        let ac: Vec<[f64; 3]> = (0..s)
            .map(|i| {
                let row = |k: usize| (0..i).map(|j| p.a[i][j] * cp[j][k]).sum::<f64>();
                [row(1), row(2), row(3)]
            })
            .collect();
        let aac = (0..s)
            .map(|i| (0..i).map(|j| p.a[i][j] * ac[j][0]).sum())
            .collect();
        (cp, ac, aac)
    }

    /// The eight order conditions up to order four of weights `b`:
    /// residuals (zero when met).
    fn conditions(p: &Pair, b: &[f64]) -> [f64; 8] {
        let (cp, ac, aac) = terms(p);
        let col = |k: usize| cp.iter().map(|x| x[k]).collect::<Vec<_>>();
        let cac: Vec<f64> = (0..p.c.len()).map(|i| p.c[i] * ac[i][0]).collect();
        [
            weighted(b, &col(0)) - 1.0,
            weighted(b, &col(1)) - 0.5,
            weighted(b, &col(2)) - 1.0 / 3.0,
            weighted(b, &ac.iter().map(|x| x[0]).collect::<Vec<_>>()) - 1.0 / 6.0,
            weighted(b, &col(3)) - 0.25,
            weighted(b, &cac) - 1.0 / 8.0,
            weighted(b, &ac.iter().map(|x| x[1]).collect::<Vec<_>>()) - 1.0 / 12.0,
            weighted(b, &aac) - 1.0 / 24.0,
        ]
    }

    #[test]
    fn the_pairs_meet_their_order_conditions() {
        for (name, p, order_hat) in [("RK43", &RK43, 3), ("DOPRI5", &DOPRI5, 4)] {
            let s = p.c.len();
            // The last row's weights (DOPRI5's seventh stage has weight 0).
            let b: Vec<f64> = (0..s)
                .map(|i| p.a[s - 1].get(i).copied().unwrap_or(0.0))
                .collect();
            // Row sums are the nodes.
            for i in 0..s {
                let sum: f64 = p.a[i][..i].iter().sum();
                assert!((sum - p.c[i]).abs() < 1e-14, "{name}: row {i}");
            }
            // The propagated solution meets every condition to order 4.
            for (k, r) in conditions(p, &b).iter().enumerate() {
                assert!(r.abs() < 1e-14, "{name}: b, condition {k}: {r}");
            }
            // The embedded ŷ = b − e: order 3 (RK43) or 4 (DOPRI5) met…
            let b_hat: Vec<f64> = (0..s).map(|i| b[i] - p.e[i]).collect();
            let r = conditions(p, &b_hat);
            let met = if order_hat == 3 { 4 } else { 8 };
            for (k, x) in r.iter().take(met).enumerate() {
                assert!(x.abs() < 1e-14, "{name}: b̂, condition {k}: {x}");
            }
            // … and RK43's fails a fourth-order one: a genuine estimate.
            if order_hat == 3 {
                assert!(r[4..].iter().any(|x| x.abs() > 1e-3), "{name}: {r:?}");
            }
            // FSAL: the last stage is at the step's end.
            assert_eq!(p.c[s - 1], 1.0);
        }
    }
}

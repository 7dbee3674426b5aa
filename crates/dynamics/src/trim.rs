//! Steady turning on tires: the trim of a vehicle at a given speed and
//! turn radius, and the steady-circle indexes of the paper (Eqs. 5–7).
//!
//! In a steady turn every body-frame speed is constant: forward speed `V`,
//! yaw rate `V/R`, a constant lateral velocity, constant wheel spins, and
//! no roll, pitch or suspension motion; the lagged slips sit at their
//! steady values. [`steady_turn`] solves Kane's equations `F = 0` (all
//! generalised accelerations zero) for the non-ignorable coordinates (z,
//! roll, pitch, internal — the steering angle among them), the lateral
//! velocity, the wheel spins, the rider's steering torque and the drive
//! torque on one wheel that holds the speed against the tires' drag:
//! as many unknowns as equations, by damped quasi-Newton: a forward
//! difference Jacobian, refreshed only when Broyden's rank-one updates
//! stop making progress (a step that fails, or one that does not halve
//! the residual).

use crate::DynamicsError;
use crate::model::{Coord, Load, Model, WheelState};
use nalgebra::{DMatrix, DVector};

/// What to trim for.
#[derive(Debug, Clone, PartialEq)]
pub struct TurnSpec {
    /// Forward speed, m/s (> 0).
    pub speed_mps: f64,
    /// Turn radius, m: positive turning left, negative right (|R| > 0;
    /// `f64::INFINITY` for straight running).
    pub radius_m: f64,
    /// Joint of the rider's steering torque.
    pub steer_joint: String,
    /// Wheel whose drive torque holds the speed.
    pub drive_wheel: String,
}

/// A steady turn.
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    /// Coordinates (yaw and position 0).
    pub q: DVector<f64>,
    /// Speeds.
    pub u: DVector<f64>,
    /// Lagged slips (steady).
    pub aux: DVector<f64>,
    /// Steering torque the rider applies, N·m (positive left).
    pub steer_torque_nm: f64,
    /// Drive torque on the drive wheel, N·m.
    pub drive_torque_nm: f64,
    /// Roll angle, rad (ISO: positive leaning right).
    pub roll_rad: f64,
    /// Lateral acceleration `V²/R`, m/s² (positive left).
    pub lateral_accel_mps2: f64,
    /// Every wheel's steer angle, slips and forces.
    pub wheels: Vec<WheelState>,
    /// Newton iterations.
    pub iterations: usize,
    /// Largest generalised force left, N or N·m.
    pub residual: f64,
}

/// Eq. 5 of the paper: roll index `τ / φ` (N·m/rad).
pub fn roll_index(steer_torque_nm: f64, roll_rad: f64) -> f64 {
    steer_torque_nm / roll_rad
}

/// Eq. 6: acceleration index `τ / (V²/R)` (N·m per m/s²).
pub fn acceleration_index(steer_torque_nm: f64, speed_mps: f64, radius_m: f64) -> f64 {
    steer_torque_nm / (speed_mps * speed_mps / radius_m)
}

/// Eq. 7: steering ratio `ξ = 1 + (λ_R − λ_F)/Δ` from the rear and front
/// side-slip angles and the tire steering angle (all rad).
pub fn steering_ratio(rear_slip_rad: f64, front_slip_rad: f64, steer_rad: f64) -> f64 {
    1.0 + (rear_slip_rad - front_slip_rad) / steer_rad
}

/// Largest step of lateral acceleration between the trims of the
/// continuation from straight running, m/s².
const CONTINUATION_STEP_MPS2: f64 = 1.0;

/// Solves the steady turn of `spec`, starting from `guess` (a previous
/// trim, e.g. at a nearby speed) or — without one, or when Newton fails
/// from it — by continuation in
/// curvature from straight running at the same speed (the static
/// equilibrium), in steps of at most 1 m/s² of lateral acceleration,
/// each trim starting from the previous one; a step that fails is halved
/// down to 1/64 of that. When even the smallest step fails, the turn
/// asked for lies beyond the vehicle's limit:
/// [`DynamicsError::NoSteadyTurn`] gives the lateral acceleration and
/// roll of the last steady turn found and every reason read off it
/// ([`TurnLimit`]): a joint or a spring on its stop, a saturated tire, a
/// lifting wheel, a lean that stopped growing, the linkage not
/// assembling, or — none of these — Newton stalling.
pub fn steady_turn(
    model: &Model,
    spec: &TurnSpec,
    guess: Option<&Trim>,
) -> Result<Trim, DynamicsError> {
    if spec.radius_m.is_infinite() {
        return newton_turn(model, spec, guess);
    }
    if let Some(g) = guess
        && let Ok(t) = newton_turn(model, spec, Some(g))
    {
        return Ok(t);
    }
    let v = spec.speed_mps;
    let a_lat = (v * v / spec.radius_m).abs();
    let steps = ((a_lat / CONTINUATION_STEP_MPS2).ceil() as usize).clamp(1, 400);
    let straight = TurnSpec {
        radius_m: f64::INFINITY,
        ..spec.clone()
    };
    let mut t = newton_turn(model, &straight, None)?;
    let straight_trim = t.clone();
    let mut before: Option<Trim> = None;
    let mut iterations = t.iterations;
    // Continuation in curvature, κ = λ/R with λ from 0 to 1: a step that
    // fails is halved (down to 1/64 of the first), one that succeeds lets
    // the next grow back; the last steady turn found is the limit.
    let first = 1.0 / steps as f64;
    let (mut lam, mut dlam) = (0.0_f64, first);
    while lam < 1.0 {
        let next = (lam + dlam).min(1.0);
        let step = TurnSpec {
            radius_m: spec.radius_m / next,
            ..spec.clone()
        };
        match newton_turn(model, &step, Some(&t)) {
            Ok(tn) => {
                iterations += tn.iterations;
                before = Some(std::mem::replace(&mut t, tn));
                lam = next;
                dlam = (2.0 * dlam).min(first);
            }
            Err(_) if dlam > first / 64.0 => dlam *= 0.5,
            Err(e) => {
                let seen = Seen {
                    straight: &straight_trim,
                    before: before.as_ref(),
                    last: &t,
                };
                return Err(turn_limit(model, spec, &seen, &e));
            }
        }
    }
    t.iterations = iterations;
    Ok(t)
}

/// Side-slip step of the saturation test, rad.
const SATURATION_PROBE_RAD: f64 = 1e-4;
/// A tire counts as saturated when its lateral force grows with slip at
/// less than this fraction of its cornering stiffness at zero slip.
const SATURATION_FRACTION: f64 = 0.05;

/// Why the steady turns end where they do: one reason found at the last
/// steady turn of the continuation ([`DynamicsError::NoSteadyTurn`]
/// lists every one found).
#[derive(Debug, Clone, PartialEq)]
pub enum TurnLimit {
    /// A joint sits beyond its motion limit (`[[front.limits]]`): angle
    /// and limit in rad, or in m for a slide.
    JointStop {
        /// The joint.
        joint: String,
        /// Its coordinate at the last steady turn.
        value: f64,
        /// The limit it is beyond.
        limit: f64,
        /// Whether the coordinate is a slide (m) rather than an angle.
        slide: bool,
    },
    /// A spring is on its bump or rebound stop.
    SpringStop {
        /// The spring.
        element: String,
        /// Its length at the last steady turn, m.
        length_m: f64,
        /// The stop's length, m.
        stop_m: f64,
        /// Bump (shorter than the stop) rather than rebound.
        bump: bool,
    },
    /// A tire's side force no longer grows with its side slip.
    TireSaturated {
        /// The wheel.
        wheel: String,
        /// Its side slip angle, rad.
        slip_rad: f64,
    },
    /// A wheel is lifting: its load has fallen below
    /// [`WHEEL_LIFT_FRACTION`] of its load in straight running (the
    /// vehicle is capsizing off it).
    WheelLift {
        /// The wheel.
        wheel: String,
        /// Its load at the last steady turn, N.
        load_n: f64,
        /// Its load in straight running at the same speed, N.
        straight_load_n: f64,
    },
    /// The lean has stopped growing with the lateral acceleration: over
    /// the last step the roll grew at less than [`LEAN_GAIN_FRACTION`] of
    /// the rate of a point mass's `atan(a/g)`. The mechanism leans no
    /// further, typically because its linkage has turned far from design;
    /// the internal joints turned furthest are named.
    LeanLimit {
        /// Roll gained per lateral acceleration over the last step,
        /// rad per m/s².
        roll_gain: f64,
        /// The point mass's `g/(g² + a²)` at the last steady turn.
        point_mass_gain: f64,
        /// The internal joint angles (rad) furthest from design, largest
        /// first (at most three).
        joints: Vec<(String, f64)>,
    },
    /// The linkage does not assemble a little further.
    NotAssembling(String),
    /// Newton finds no steady state a little further and no reason above
    /// was found (largest generalised force left, N or N·m); the internal
    /// joint angles furthest from design, for where the linkage was.
    NewtonStall {
        /// Largest generalised force left.
        residual: f64,
        /// The internal joint angles (rad) furthest from design, largest
        /// first (at most three).
        joints: Vec<(String, f64)>,
    },
    /// The next step failed otherwise.
    NextStep(String),
}

impl std::fmt::Display for TurnLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TurnLimit::JointStop {
                joint,
                value,
                limit,
                slide: false,
            } => write!(
                f,
                "joint `{joint}` is on its motion limit ({:.1}°, limit {:.1}°)",
                value.to_degrees(),
                limit.to_degrees()
            ),
            TurnLimit::JointStop {
                joint,
                value,
                limit,
                slide: true,
            } => write!(
                f,
                "joint `{joint}` is on its motion limit ({:.1} mm, limit {:.1} mm)",
                value * 1e3,
                limit * 1e3
            ),
            TurnLimit::SpringStop {
                element,
                length_m,
                stop_m,
                bump,
            } => write!(
                f,
                "spring `{element}` is on its {} stop ({:.1} mm, stop at {:.1} mm)",
                if *bump { "bump" } else { "rebound" },
                length_m * 1e3,
                stop_m * 1e3
            ),
            TurnLimit::TireSaturated { wheel, slip_rad } => write!(
                f,
                "tire of `{wheel}` is saturated (side slip {:.1}°: its lateral force no longer grows with slip)",
                slip_rad.to_degrees()
            ),
            TurnLimit::WheelLift {
                wheel,
                load_n,
                straight_load_n,
            } => write!(
                f,
                "wheel `{wheel}` is lifting (load {load_n:.0} N, {straight_load_n:.0} N in straight running): the vehicle capsizes off it"
            ),
            TurnLimit::LeanLimit {
                roll_gain,
                point_mass_gain,
                joints,
            } => {
                let per = |x: f64| x.to_degrees();
                write!(
                    f,
                    "the lean stops growing (roll {:+.2}°/(m/s²) over the last step, against {:.2}°/(m/s²) for a point mass): the mechanism leans no further",
                    per(*roll_gain),
                    per(*point_mass_gain)
                )?;
                if !joints.is_empty() {
                    write!(f, " (turned furthest from design: {})", joint_list(joints))?;
                }
                Ok(())
            }
            TurnLimit::NotAssembling(s) => write!(f, "the linkage does not assemble beyond ({s})"),
            TurnLimit::NewtonStall { residual, joints } => {
                write!(
                    f,
                    "Newton finds no steady state a little further (generalised force {residual:.3e} left"
                )?;
                if !joints.is_empty() {
                    write!(f, "; turned furthest from design: {}", joint_list(joints))?;
                }
                f.write_str(")")
            }
            TurnLimit::NextStep(s) => write!(f, "the next step fails: {s}"),
        }
    }
}

/// `` `joint` ±a.b°`` for each joint angle, joined by `, `.
fn joint_list(joints: &[(String, f64)]) -> String {
    let list: Vec<String> = joints
        .iter()
        .map(|(j, a)| format!("`{j}` {:+.1}°", a.to_degrees()))
        .collect();
    list.join(", ")
}

/// The reasons of a [`DynamicsError::NoSteadyTurn`], joined by `; `.
pub fn describe_limits(why: &[TurnLimit]) -> String {
    let parts: Vec<String> = why.iter().map(ToString::to_string).collect();
    parts.join("; ")
}

/// A wheel counts as lifting below this fraction of its straight-running
/// load.
pub const WHEEL_LIFT_FRACTION: f64 = 0.1;
/// The lean counts as no longer growing when the roll gained per lateral
/// acceleration falls below this fraction of a point mass's.
pub const LEAN_GAIN_FRACTION: f64 = 0.25;

/// The trims a failed continuation saw: straight running, the last steady
/// turn and the one before it.
struct Seen<'a> {
    straight: &'a Trim,
    before: Option<&'a Trim>,
    last: &'a Trim,
}

/// The error for a turn beyond the last steady turn found on the way to
/// `spec`, with every reason read off the trims seen and the failure `e`
/// of the next step.
fn turn_limit(model: &Model, spec: &TurnSpec, seen: &Seen<'_>, e: &DynamicsError) -> DynamicsError {
    let t = seen.last;
    let mut why = Vec::new();
    let first_internal = model.internal(0);
    for (joint, value, limit) in model.engaged_stops(&t.q) {
        let slide = (0..model.n_internal())
            .filter_map(|k| model.internal_joint(k))
            .find(|(j, _)| *j == joint)
            .is_some_and(|(_, s)| s);
        why.push(TurnLimit::JointStop {
            joint,
            value,
            limit,
            slide,
        });
    }
    if let Ok(states) = model.element_states(&t.q, &t.u) {
        for (el, st) in model.elements().iter().zip(&states) {
            let Some(stops) = &el.stops else { continue };
            let l = st[0];
            if l < stops.min_length_m {
                why.push(TurnLimit::SpringStop {
                    element: el.name.clone(),
                    length_m: l,
                    stop_m: stops.min_length_m,
                    bump: true,
                });
            } else if l > stops.max_length_m {
                why.push(TurnLimit::SpringStop {
                    element: el.name.clone(),
                    length_m: l,
                    stop_m: stops.max_length_m,
                    bump: false,
                });
            }
        }
    }
    why.extend(saturated_tires(model, t));
    for (w, s) in t.wheels.iter().zip(&seen.straight.wheels) {
        if s.fz_n > 0.0 && w.fz_n < WHEEL_LIFT_FRACTION * s.fz_n {
            why.push(TurnLimit::WheelLift {
                wheel: w.wheel.clone(),
                load_n: w.fz_n,
                straight_load_n: s.fz_n,
            });
        }
    }
    // The internal joint angles furthest from design, largest first.
    let furthest = || {
        let mut joints: Vec<(String, f64)> = (0..model.n_internal())
            .filter_map(|k| {
                let (j, slide) = model.internal_joint(k)?;
                let x = *t.q.get(first_internal + k)?;
                (!slide).then(|| (j.to_string(), x))
            })
            .collect();
        joints.sort_by(|x, y| y.1.abs().total_cmp(&x.1.abs()));
        joints.truncate(3);
        joints
    };
    if let Some(b) = seen.before {
        let da = t.lateral_accel_mps2.abs() - b.lateral_accel_mps2.abs();
        if da > 0.0 {
            let g = model.gravity();
            let a = t.lateral_accel_mps2.abs();
            let gain = (t.roll_rad.abs() - b.roll_rad.abs()) / da;
            let point_mass = g / (g * g + a * a);
            if gain < LEAN_GAIN_FRACTION * point_mass {
                why.push(TurnLimit::LeanLimit {
                    roll_gain: gain,
                    point_mass_gain: point_mass,
                    joints: furthest(),
                });
            }
        }
    }
    match e {
        DynamicsError::Solve(s) => why.push(TurnLimit::NotAssembling(s.to_string())),
        DynamicsError::NoSteadyState { residual, .. } if why.is_empty() => {
            why.push(TurnLimit::NewtonStall {
                residual: *residual,
                joints: furthest(),
            })
        }
        DynamicsError::NoSteadyState { .. } => {}
        other => why.push(TurnLimit::NextStep(other.to_string())),
    }
    DynamicsError::NoSteadyTurn {
        speed_mps: spec.speed_mps,
        radius_m: spec.radius_m,
        reached_lateral_accel_mps2: t.lateral_accel_mps2.abs(),
        reached_roll_rad: t.roll_rad,
        why,
    }
}

/// The tires of `t` whose lateral force has stopped growing with slip:
/// `∂F_y/∂α` at the trim's slip below [`SATURATION_FRACTION`] of its
/// value at zero slip (same load, camber and longitudinal slip).
fn saturated_tires(model: &Model, t: &Trim) -> Vec<TurnLimit> {
    let nw = model.n_wheels();
    if model.n_aux() != 2 * nw || t.aux.len() != 2 * nw {
        return Vec::new();
    }
    let fy = |aux: &DVector<f64>, w: usize| {
        model
            .wheel_states(&t.q, &t.u, aux)
            .ok()
            .and_then(|ws| ws.get(w).map(|s| s.fy_n))
    };
    let mut out = Vec::new();
    for w in 0..nw {
        let slope_at = |tan_alpha: f64| {
            let mut a = t.aux.clone();
            a[2 * w + 1] = tan_alpha - SATURATION_PROBE_RAD;
            let lo = fy(&a, w)?;
            a[2 * w + 1] = tan_alpha + SATURATION_PROBE_RAD;
            let hi = fy(&a, w)?;
            Some((hi - lo) / (2.0 * SATURATION_PROBE_RAD))
        };
        let alpha = t.aux[2 * w + 1];
        if let (Some(s), Some(s0)) = (slope_at(alpha), slope_at(0.0))
            && s0 != 0.0
            && s / s0 < SATURATION_FRACTION
        {
            out.push(TurnLimit::TireSaturated {
                wheel: t
                    .wheels
                    .get(w)
                    .map_or_else(|| format!("wheel {w}"), |s| s.wheel.clone()),
                slip_rad: alpha.atan(),
            });
        }
    }
    out
}

/// Damped quasi-Newton on the steady-turn equations from `guess` (or
/// straight running). A Jacobian carried over from a nearby solve was
/// tried and dropped: on very stiff tires its first step can land where
/// the damped iteration stalls.
fn newton_turn(
    model: &Model,
    spec: &TurnSpec,
    guess: Option<&Trim>,
) -> Result<Trim, DynamicsError> {
    if !model.has_tires() {
        return Err(DynamicsError::InvalidOption(
            "a steady turn needs tires (rolling contact has no slip to balance)".into(),
        ));
    }
    let v = spec.speed_mps;
    if !(v.is_finite() && v > 0.0) {
        return Err(DynamicsError::InvalidOption(format!(
            "speed {v} m/s must be positive"
        )));
    }
    let r = spec.radius_m;
    if r.is_nan() || r == 0.0 {
        return Err(DynamicsError::InvalidOption(format!(
            "turn radius {r} m must be non-zero"
        )));
    }
    let yaw_rate = if r.is_infinite() { 0.0 } else { v / r };
    let coords = model.independent_coords().to_vec();
    let n = model.n_speeds();
    let nw = model.n_wheels();
    let spins: Vec<usize> = (0..nw).map(|k| model.spin(k)).collect();
    // Unknowns: coordinates, lateral velocity, spins, steer and drive
    // torques.
    let nx = coords.len() + 1 + nw + 2;
    if nx != n {
        return Err(DynamicsError::InvalidOption(format!(
            "trim: {nx} unknowns for {n} equations"
        )));
    }
    let base_q = match guess {
        Some(g) => g.q.clone(),
        None => model.static_equilibrium(&DVector::zeros(model.n_coords()))?,
    };
    let unpack = |x: &DVector<f64>| -> (DVector<f64>, DVector<f64>, f64, f64) {
        let mut q = base_q.clone();
        for (k, &c) in coords.iter().enumerate() {
            q[c] = x[k];
        }
        let mut u = DVector::zeros(n);
        u[Coord::X as usize] = v;
        u[Coord::Y as usize] = x[coords.len()];
        u[Coord::Yaw as usize] = yaw_rate;
        for (k, &s) in spins.iter().enumerate() {
            u[s] = x[coords.len() + 1 + k];
        }
        (q, u, x[nx - 2], x[nx - 1])
    };
    let loads = |tau: f64, drive: f64| {
        vec![
            Load::JointTorque {
                joint: spec.steer_joint.clone(),
                torque_nm: tau,
            },
            Load::WheelTorque {
                wheel: spec.drive_wheel.clone(),
                torque_nm: drive,
            },
        ]
    };
    let residual = |x: &DVector<f64>| -> Result<DVector<f64>, DynamicsError> {
        let (q, u, tau, drive) = unpack(x);
        let aux = model.steady_slips(&q, &u)?;
        let ((_, f, _), _) = model.full_kane(&q, &u, &aux, &loads(tau, drive))?;
        Ok(f)
    };
    let mut x = DVector::zeros(nx);
    match guess {
        Some(g) => {
            for (k, &c) in coords.iter().enumerate() {
                x[k] = g.q[c];
            }
            x[coords.len()] = g.u[Coord::Y as usize];
            for (k, &s) in spins.iter().enumerate() {
                x[coords.len() + 1 + k] = g.u[s];
            }
            x[nx - 2] = g.steer_torque_nm;
            x[nx - 1] = g.drive_torque_nm;
        }
        None => {
            for (k, &c) in coords.iter().enumerate() {
                x[k] = base_q[c];
            }
            let (q, u, _, _) = unpack(&x);
            let u = model.rolling_spins(&q, &u)?;
            for (k, &s) in spins.iter().enumerate() {
                x[coords.len() + 1 + k] = u[s];
            }
        }
    }
    let scale = model.gravity().max(1.0) * 100.0;
    let mut f = residual(&x)?;
    // Forward differences: the residual is exact to round-off, so the
    // Jacobian's accuracy only sets the rate of convergence, not the
    // answer.
    let fd_jacobian =
        |x: &DVector<f64>, f0: &DVector<f64>| -> Result<DMatrix<f64>, DynamicsError> {
            let mut jac = DMatrix::zeros(n, nx);
            for j in 0..nx {
                let h = 1e-6 * (1.0 + x[j].abs());
                let mut xp = x.clone();
                xp[j] += h;
                jac.set_column(j, &((residual(&xp)? - f0) / h));
            }
            Ok(jac)
        };
    // The Jacobian is made when the first step needs it (a start that is
    // already a steady state costs one evaluation).
    let mut jac = DMatrix::zeros(0, 0);
    let mut fresh = false;
    let mut iterations = 0;
    while iterations < 50 {
        if f.amax() < 1e-8 * scale {
            break;
        }
        if iterations == 0 {
            jac = fd_jacobian(&x, &f)?;
            fresh = true;
        }
        iterations += 1;
        let Some(dx) = jac.clone().lu().solve(&(-&f)) else {
            if fresh {
                return Err(DynamicsError::Singular("steady-turn Jacobian".into()));
            }
            jac = fd_jacobian(&x, &f)?;
            fresh = true;
            continue;
        };
        // Damped: angles and positions move at most 0.05 per iteration;
        // backtrack while the residual does not fall.
        let mut step = 1.0_f64;
        let angle_max = (0..coords.len()).map(|k| dx[k].abs()).fold(0.0, f64::max);
        if angle_max > 0.05 {
            step = 0.05 / angle_max;
        }
        let mut accepted = None;
        for _ in 0..12 {
            let xn = &x + &dx * step;
            if let Ok(fn_) = residual(&xn)
                && fn_.amax() < f.amax()
            {
                accepted = Some((xn, fn_));
                break;
            }
            step *= 0.5;
        }
        match accepted {
            Some((xn, fn_)) => {
                let slow = fn_.amax() > 0.5 * f.amax();
                // Broyden's rank-one update with the step taken.
                let sx = &xn - &x;
                let yf = &fn_ - &f;
                let ss = sx.norm_squared();
                if ss > 0.0 {
                    jac += (&yf - &jac * &sx) * sx.transpose() / ss;
                }
                x = xn;
                f = fn_;
                fresh = false;
                if slow {
                    jac = fd_jacobian(&x, &f)?;
                    fresh = true;
                }
            }
            None if !fresh => {
                jac = fd_jacobian(&x, &f)?;
                fresh = true;
            }
            None => break,
        }
    }
    if f.amax() >= 1e-6 * scale {
        return Err(DynamicsError::NoSteadyState {
            residual: f.amax(),
            iterations,
        });
    }
    let (q, u, tau, drive) = unpack(&x);
    let aux = model.steady_slips(&q, &u)?;
    let wheels = model.wheel_states(&q, &u, &aux)?;
    Ok(Trim {
        roll_rad: q[Coord::Roll as usize],
        q,
        u,
        aux,
        steer_torque_nm: tau,
        drive_torque_nm: drive,
        lateral_accel_mps2: v * yaw_rate,
        wheels,
        iterations,
        residual: f.amax(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every reason reads in the units of docs/conventions.md (degrees for
    /// angles, millimetres for lengths and slides) and names what it is
    /// about; the list joins them with `; `.
    #[test]
    fn turn_limits_read_in_degrees_and_millimetres() {
        let d = |x: f64| x.to_radians();
        let why = [
            TurnLimit::JointStop {
                joint: "colink_pivot".into(),
                value: d(-5.26),
                limit: d(-5.0),
                slide: false,
            },
            TurnLimit::JointStop {
                joint: "shock_slide".into(),
                value: -0.0312,
                limit: -0.03,
                slide: true,
            },
            TurnLimit::SpringStop {
                element: "front_spring".into(),
                length_m: 0.1439,
                stop_m: 0.145,
                bump: true,
            },
            TurnLimit::TireSaturated {
                wheel: "front_l".into(),
                slip_rad: d(-13.5),
            },
            TurnLimit::WheelLift {
                wheel: "front_r".into(),
                load_n: 40.0,
                straight_load_n: 520.0,
            },
            TurnLimit::LeanLimit {
                roll_gain: d(0.5),
                point_mass_gain: d(4.4),
                joints: vec![("uarm_pivot_l".into(), d(-64.5))],
            },
            TurnLimit::NewtonStall {
                residual: 0.7,
                joints: vec![],
            },
        ];
        let text = describe_limits(&why);
        for part in [
            "joint `colink_pivot` is on its motion limit (-5.3°, limit -5.0°)",
            "joint `shock_slide` is on its motion limit (-31.2 mm, limit -30.0 mm)",
            "spring `front_spring` is on its bump stop (143.9 mm, stop at 145.0 mm)",
            "tire of `front_l` is saturated (side slip -13.5°",
            "wheel `front_r` is lifting (load 40 N, 520 N in straight running)",
            "roll +0.50°/(m/s²) over the last step, against 4.40°/(m/s²) for a point mass",
            "(turned furthest from design: `uarm_pivot_l` -64.5°)",
            "Newton finds no steady state a little further (generalised force 7.000e-1 left)",
        ] {
            assert!(text.contains(part), "{part:?} not in {text:?}");
        }
        assert_eq!(text.matches("; ").count(), why.len() - 1, "{text}");
    }
}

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
/// roll of the last steady turn found and why it ends there (a joint
/// stop engaged, a tire saturated, the linkage not assembling, or Newton
/// stalling).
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
                t = tn;
                lam = next;
                dlam = (2.0 * dlam).min(first);
            }
            Err(_) if dlam > first / 64.0 => dlam *= 0.5,
            Err(e) => return Err(turn_limit(model, spec, &t, &e)),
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

/// The error for a turn beyond the last steady turn `t` found on the way
/// to `spec`, with the reason read off `t` and the failure `e` of the
/// next step: a joint stop engaged, a tire saturated, the linkage not
/// assembling, or Newton stalling.
fn turn_limit(model: &Model, spec: &TurnSpec, t: &Trim, e: &DynamicsError) -> DynamicsError {
    let mut why = Vec::new();
    for (joint, x, limit) in model.engaged_stops(&t.q) {
        why.push(format!(
            "joint `{joint}` is on its motion limit ({:.1}°, limit {:.1}°)",
            x.to_degrees(),
            limit.to_degrees()
        ));
    }
    why.extend(saturated_tires(model, t));
    match e {
        DynamicsError::Solve(s) => why.push(format!("the linkage does not assemble beyond ({s})")),
        DynamicsError::NoSteadyState { residual, .. } if why.is_empty() => why.push(format!(
            "Newton finds no steady state a little further (generalised force {residual:.3e} left)"
        )),
        DynamicsError::NoSteadyState { .. } => {}
        other => why.push(format!("the next step fails: {other}")),
    }
    DynamicsError::NoSteadyTurn {
        speed_mps: spec.speed_mps,
        radius_m: spec.radius_m,
        reached_lateral_accel_mps2: t.lateral_accel_mps2.abs(),
        reached_roll_rad: t.roll_rad,
        why: why.join("; "),
    }
}

/// The tires of `t` whose lateral force has stopped growing with slip:
/// `∂F_y/∂α` at the trim's slip below [`SATURATION_FRACTION`] of its
/// value at zero slip (same load, camber and longitudinal slip).
fn saturated_tires(model: &Model, t: &Trim) -> Vec<String> {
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
            out.push(format!(
                "tire of `{}` is saturated (side slip {:.1}°: its lateral force no longer grows with slip)",
                t.wheels.get(w).map_or("?", |s| s.wheel.as_str()),
                alpha.atan().to_degrees()
            ));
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

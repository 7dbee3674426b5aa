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
//!
//! A turn is reached by continuation in curvature from straight running;
//! where that stalls, the branch of steady turns is followed by local
//! parametrisation (fixing whichever unknown changes most along the
//! secant, the curvature then free), so that a branch that only steepens
//! is followed to the turn asked for and one that folds back is reported
//! as a fold ([`TurnLimit::Fold`]). Invariant: a limit reported is a fold,
//! a motion limit, a tire or wheel limit, the linkage not assembling, or —
//! only when none of these is found — a Newton stall.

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
/// down to 1/64 of that. When even the smallest step fails, the branch
/// of steady turns is followed on by arclength (`follow_branch`); where
/// that too ends short of the turn, the turn asked for lies beyond the
/// vehicle's limit:
/// [`DynamicsError::NoSteadyTurn`] gives the lateral acceleration and
/// roll of the last steady turn found and every reason read off it
/// ([`TurnLimit`]): a joint or a spring on its stop, a saturated tire, a
/// lifting wheel, a lean that stopped growing, the linkage not
/// assembling, a fold of the branch ([`TurnLimit::Fold`]), or — none of
/// these — Newton stalling.
pub fn steady_turn(
    model: &Model,
    spec: &TurnSpec,
    guess: Option<&Trim>,
) -> Result<Trim, DynamicsError> {
    if spec.radius_m.is_infinite() {
        return newton_turn(model, spec, guess);
    }
    let straight = TurnSpec {
        radius_m: f64::INFINITY,
        ..spec.clone()
    };
    // Straight running at this speed: the continuation's start, and the
    // loads against which a turn's wheels count as lifting.
    let straight_run = newton_turn(model, &straight, None);
    if let Some(g) = guess
        && let Ok(t) = newton_turn(model, spec, Some(g))
        && straight_run
            .as_ref()
            .map_or(true, |s| loaded(&t, s).is_ok())
    {
        // (Without a straight-running trim to compare with, the turn found
        // from a nearby steady turn stands: the guess was one.)
        return Ok(t);
    }
    let mut t = straight_run?;
    let straight_trim = t.clone();
    let v = spec.speed_mps;
    let a_lat = (v * v / spec.radius_m).abs();
    let steps = ((a_lat / CONTINUATION_STEP_MPS2).ceil() as usize).clamp(1, 400);
    let mut before: Option<(Trim, f64)> = None;
    let mut iterations = t.iterations;
    // Continuation in curvature, κ = λ/R with λ from 0 to 1: a step that
    // fails is halved (down to 1/64 of the first), one that succeeds lets
    // the next grow back. When even the smallest step fails, the branch of
    // steady turns is followed by arclength instead (it may bend past a
    // fold of λ, or only steepen); the last steady turn found is the
    // limit.
    let first = 1.0 / steps as f64;
    let (mut lam, mut dlam) = (0.0_f64, first);
    while lam < 1.0 {
        let next = (lam + dlam).min(1.0);
        let step = TurnSpec {
            radius_m: spec.radius_m / next,
            ..spec.clone()
        };
        match newton_turn(model, &step, Some(&t)).and_then(|tn| {
            loaded(&tn, &straight_trim)?;
            Ok(tn)
        }) {
            Ok(tn) => {
                iterations += tn.iterations;
                before = Some((std::mem::replace(&mut t, tn), lam));
                lam = next;
                dlam = (2.0 * dlam).min(first);
            }
            Err(_) if dlam > first / 64.0 => dlam *= 0.5,
            Err(e) => {
                let mut error = e;
                let mut ending = Ending::Failed;
                // The lean's gain is read over the last step of the
                // continuation in curvature, not over the (short) arclength
                // steps.
                let gain = before.as_ref().map(|b| (b.0.clone(), t.clone()));
                if let Some((b, lam_b)) = before.take() {
                    let branch =
                        follow_branch(model, spec, &straight_trim, (b, lam_b), (t.clone(), lam));
                    iterations += branch.iterations;
                    match branch.end {
                        BranchEnd::Reached(mut tn) => {
                            tn.iterations = iterations;
                            return Ok(tn);
                        }
                        BranchEnd::Folded => ending = Ending::Folded,
                        BranchEnd::Stalled(e) => error = e,
                        BranchEnd::OutOfSteps => ending = Ending::OutOfSteps,
                    }
                    t = branch.last;
                }
                let seen = Seen {
                    straight: &straight_trim,
                    gain: gain.as_ref().map(|(b, l)| (b, l)),
                    last: &t,
                };
                return Err(turn_limit(model, spec, &seen, &error, ending));
            }
        }
    }
    t.iterations = iterations;
    Ok(t)
}

/// Whether every wheel of `t` carries at least [`WHEEL_LIFT_FRACTION`]
/// of its load in `straight` running: [`DynamicsError::WheelOff`] names
/// the first that does not.
fn loaded(t: &Trim, straight: &Trim) -> Result<(), DynamicsError> {
    for (w, s) in t.wheels.iter().zip(&straight.wheels) {
        if s.fz_n > 0.0 && (w.fz_n.is_nan() || w.fz_n < WHEEL_LIFT_FRACTION * s.fz_n) {
            return Err(DynamicsError::WheelOff {
                wheel: w.wheel.clone(),
                load_n: w.fz_n,
                straight_load_n: s.fz_n,
            });
        }
    }
    Ok(())
}

/// A residual `F(x)` of a system of equations.
type Residual<'a> = dyn Fn(&DVector<f64>) -> Result<DVector<f64>, DynamicsError> + 'a;
/// A residual `F(x, λ)` of a family of systems of equations in `λ`.
type BranchResidual<'a> = dyn Fn(&DVector<f64>, f64) -> Result<DVector<f64>, DynamicsError> + 'a;
/// A test a solution `[x; λ]` of a branch must pass to be on it.
type Accept<'a> = dyn Fn(&DVector<f64>) -> Result<(), DynamicsError> + 'a;

/// How following the branch of steady turns ended.
enum BranchEnd {
    /// It reached the turn asked for (λ = 1).
    Reached(Trim),
    /// It turned back: λ fell below the largest reached.
    Folded,
    /// A step failed even at the smallest length.
    Stalled(DynamicsError),
    /// [`BRANCH_STEPS`] steps did not reach λ = 1.
    OutOfSteps,
}

/// How the continuation ended, for [`turn_limit`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ending {
    /// A step failed (the error says how).
    Failed,
    /// The branch of steady turns folded back.
    Folded,
    /// The branch was followed for [`BRANCH_STEPS`] steps.
    OutOfSteps,
}

/// What [`follow_branch`] found: how it ended, the trim of the largest λ
/// reached, and the Newton iterations spent.
struct Branch {
    end: BranchEnd,
    last: Trim,
    iterations: usize,
}

/// How close to its limit a joint stop counts as reached in
/// [`turn_limit`], rad or m.
const STOP_REACHED_TOL: f64 = 1e-4;

/// Most arclength steps when following a branch.
const BRANCH_STEPS: usize = 200;
/// Largest arclength step: 0.05 in λ or in one of the parametrising
/// unknowns (an angle in rad or a position in m for a trim).
const BRANCH_STEP_MAX: f64 = 0.05;

/// How [`walk_branch`] ended.
#[derive(Debug)]
enum Walk {
    /// λ reached 1: the first point found past it.
    Reached(DVector<f64>),
    /// λ fell below the largest reached: a fold.
    Folded,
    /// A step failed at 1/64 of the first step's length.
    Stalled(DynamicsError),
    /// [`BRANCH_STEPS`] steps without reaching λ = 1.
    OutOfSteps,
}

/// What [`walk_branch`] found: how it ended, the point of the largest λ
/// reached with its residual, and the Newton iterations spent.
#[derive(Debug)]
struct WalkResult {
    end: Walk,
    last: DVector<f64>,
    last_residual: f64,
    iterations: usize,
}

/// Follows the solution branch of `residual(x, λ) = 0` through the two
/// points `za`, `zb` (each `[x; λ]`, λ last) towards λ = 1 by local
/// parametrisation (Rheinboldt 1986, *Numerical analysis of parametrized
/// nonlinear equations*): each step extrapolates the secant, fixes the
/// component among `candidates` that changes most along it (λ itself, or
/// an unknown where the branch turns), and solves [`damped_newton`] for
/// the rest, λ free. The first `capped` unknowns are angles or
/// positions. It ends when λ reaches 1, when λ falls back below the
/// largest reached at two points in a row (a fold: past it no solution
/// lies next to the branch at larger λ), when a step fails at 1/64 of the first step's length (the
/// failure is kept), or after [`BRANCH_STEPS`] steps. Step lengths grow by
/// 1.5 after a success up to [`BRANCH_STEP_MAX`] and halve after a
/// failure.
fn walk_branch(
    residual: &BranchResidual<'_>,
    accept: &Accept<'_>,
    za: DVector<f64>,
    zb: DVector<f64>,
    candidates: &[usize],
    capped: usize,
    scale: f64,
) -> WalkResult {
    let nx = zb.len() - 1;
    let chord = |za: &DVector<f64>, zb: &DVector<f64>| {
        candidates
            .iter()
            .map(|&j| (zb[j] - za[j]).abs())
            .fold(0.0, f64::max)
    };
    let mut out = WalkResult {
        end: Walk::OutOfSteps,
        last: zb.clone(),
        last_residual: f64::NAN,
        iterations: 0,
    };
    let (mut za, mut zb) = (za, zb);
    let first = chord(&za, &zb).min(BRANCH_STEP_MAX);
    if first.is_nan() || first <= 0.0 {
        out.end = Walk::Stalled(DynamicsError::Singular(
            "two equal points of the branch: no direction to follow".into(),
        ));
        return out;
    }
    let mut length = first;
    let mut lam_max = zb[nx];
    let mut below = 0usize;
    for _ in 0..BRANCH_STEPS {
        if length < first / 64.0 {
            return out;
        }
        let d = &zb - &za;
        let norm = chord(&za, &zb);
        let zp = &zb + &d * (length / norm);
        let k = candidates
            .iter()
            .copied()
            .max_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
            .unwrap_or(nx);
        let full = |y: &DVector<f64>| {
            DVector::from_iterator(
                nx + 1,
                (0..=nx).map(|j| match j.cmp(&k) {
                    std::cmp::Ordering::Less => y[j],
                    std::cmp::Ordering::Equal => zp[k],
                    std::cmp::Ordering::Greater => y[j - 1],
                }),
            )
        };
        let y0 = DVector::from_iterator(nx, (0..=nx).filter(|&j| j != k).map(|j| zp[j]));
        let f = |y: &DVector<f64>| {
            let z = full(y);
            residual(&z.rows(0, nx).into_owned(), z[nx])
        };
        let capped_here = if k < capped { capped - 1 } else { capped };
        let solved = damped_newton(&f, y0, capped_here, scale).and_then(|(y, fy, it)| {
            let z = full(&y);
            accept(&z)?;
            Ok((z, fy, it))
        });
        match solved {
            Ok((z, fy, it)) => {
                out.iterations += it;
                let lam = z[nx];
                if lam >= 1.0 {
                    out.end = Walk::Reached(z);
                    return out;
                }
                // Two points in a row below the largest λ make a fold (one
                // could be Newton's tolerance on a branch that only stands
                // nearly vertical).
                if lam < lam_max {
                    below += 1;
                    if below >= 2 {
                        out.end = Walk::Folded;
                        return out;
                    }
                } else {
                    below = 0;
                    lam_max = lam;
                    out.last = z.clone();
                    out.last_residual = fy.amax();
                }
                out.end = Walk::OutOfSteps;
                za = std::mem::replace(&mut zb, z);
                length = (1.5 * length).min(BRANCH_STEP_MAX);
            }
            Err(e) => {
                out.end = Walk::Stalled(e);
                length *= 0.5;
            }
        }
    }
    out
}

/// Follows the branch of steady turns of `spec`'s speed through the two
/// trims `a` and `b` (with their fractions λ of `spec`'s curvature) with
/// [`walk_branch`], parametrised by λ or by a coordinate; where it
/// reaches λ = 1, the trim there is solved by Newton at exactly `spec`
/// from the nearer point of the branch.
fn follow_branch(
    model: &Model,
    spec: &TurnSpec,
    straight: &Trim,
    a: (Trim, f64),
    b: (Trim, f64),
) -> Branch {
    let mut out = Branch {
        end: BranchEnd::OutOfSteps,
        last: b.0.clone(),
        iterations: 0,
    };
    let sys = match TurnSystem::new(model, spec, Some(&b.0)) {
        Ok(s) => s,
        Err(e) => {
            out.end = BranchEnd::Stalled(e);
            return out;
        }
    };
    let yaw_per_lam = spec.speed_mps / spec.radius_m;
    let nc = sys.coords.len();
    let nx = sys.nx;
    let z_of = |t: &Trim, lam: f64| {
        let mut z = DVector::zeros(nx + 1);
        z.rows_mut(0, nx).copy_from(&sys.pack(t));
        z[nx] = lam;
        z
    };
    let trim_of = |z: &DVector<f64>, residual: f64| {
        sys.trim(
            &z.rows(0, nx).into_owned(),
            yaw_per_lam * z[nx],
            0,
            residual,
        )
    };
    // The branch may be parametrised by λ or by a coordinate.
    let candidates: Vec<usize> = (0..nc).chain(std::iter::once(nx)).collect();
    let walk = walk_branch(
        &|x: &DVector<f64>, lam: f64| sys.residual(x, yaw_per_lam * lam),
        &|z: &DVector<f64>| loaded(&trim_of(z, 0.0)?, straight),
        z_of(&a.0, a.1),
        z_of(&b.0, b.1),
        &candidates,
        nc,
        sys.scale(),
    );
    out.iterations = walk.iterations;
    if walk.last_residual.is_finite()
        && let Ok(t) = trim_of(&walk.last, walk.last_residual)
    {
        out.last = t;
    }
    out.end = match walk.end {
        Walk::Reached(z) => {
            let past = trim_of(&z, 0.0);
            let done = past
                .and_then(|p| newton_turn(model, spec, Some(&p)))
                .or_else(|_| newton_turn(model, spec, Some(&out.last)))
                .and_then(|t| {
                    loaded(&t, straight)?;
                    Ok(t)
                });
            match done {
                Ok(t) => {
                    out.iterations += t.iterations;
                    BranchEnd::Reached(t)
                }
                Err(e) => BranchEnd::Stalled(e),
            }
        }
        Walk::Folded => BranchEnd::Folded,
        Walk::Stalled(e) => BranchEnd::Stalled(e),
        Walk::OutOfSteps => BranchEnd::OutOfSteps,
    };
    out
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
    /// vehicle is capsizing off it) — at the last steady turn, or, since
    /// the continuation rejects such turns ([`DynamicsError::WheelOff`]),
    /// at the rejected next step, whose load this is.
    WheelLift {
        /// The wheel.
        wheel: String,
        /// Its load at the last steady turn or the rejected next step, N.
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
    /// The branch of steady turns folds back: followed by arclength past
    /// the last steady turn, it returns to smaller curvature, so no steady
    /// turn at a larger lateral acceleration lies next to it. The internal
    /// joint angles furthest from design, for where the linkage was.
    Fold {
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
            TurnLimit::Fold { joints } => {
                f.write_str("the steady turns fold back: followed further, they return to smaller lateral accelerations")?;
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

/// The trims a failed continuation saw: straight running, the last
/// steady turn, and the last step of the continuation in curvature (the
/// trim before it and its end) for the lean's gain.
struct Seen<'a> {
    straight: &'a Trim,
    gain: Option<(&'a Trim, &'a Trim)>,
    last: &'a Trim,
}

/// The error for a turn beyond the last steady turn found on the way to
/// `spec`, with every reason read off the trims seen and the failure `e`
/// of the next step.
fn turn_limit(
    model: &Model,
    spec: &TurnSpec,
    seen: &Seen<'_>,
    e: &DynamicsError,
    ending: Ending,
) -> DynamicsError {
    let t = seen.last;
    let mut why = Vec::new();
    let first_internal = model.internal(0);
    // A stop counts from 1e-4 rad (0.1 mm) before its limit: a branch
    // followed by arclength can end right on the limit's kink.
    for (joint, value, limit) in model.stops_reached(&t.q, STOP_REACHED_TOL) {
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
    if let Some((b, e)) = seen.gain {
        let da = e.lateral_accel_mps2.abs() - b.lateral_accel_mps2.abs();
        if da > 0.0 {
            let g = model.gravity();
            let a = e.lateral_accel_mps2.abs();
            let gain = (e.roll_rad.abs() - b.roll_rad.abs()) / da;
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
    match ending {
        Ending::Failed => {}
        Ending::Folded => why.insert(0, TurnLimit::Fold { joints: furthest() }),
        Ending::OutOfSteps => why.push(TurnLimit::NextStep(format!(
            "the branch of steady turns, followed for {BRANCH_STEPS} steps, has not reached it"
        ))),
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
        DynamicsError::WheelOff {
            wheel,
            load_n,
            straight_load_n,
        } => {
            if !why
                .iter()
                .any(|w| matches!(w, TurnLimit::WheelLift { wheel: x, .. } if x == wheel))
            {
                why.push(TurnLimit::WheelLift {
                    wheel: wheel.clone(),
                    load_n: *load_n,
                    straight_load_n: *straight_load_n,
                });
            }
        }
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
/// The steady-turn equations at one speed, `F(x, ψ̇) = 0`: the unknowns
/// `x = [independent coordinates, lateral velocity, wheel spins, steer
/// torque, drive torque]` for a given yaw rate `ψ̇`.
struct TurnSystem<'a> {
    model: &'a Model,
    spec: &'a TurnSpec,
    /// The independent coordinates (the first unknowns).
    coords: Vec<usize>,
    /// Each wheel's spin coordinate.
    spins: Vec<usize>,
    /// Number of speeds (equations).
    n: usize,
    /// Number of unknowns (= `n`).
    nx: usize,
    /// The coordinates that are not unknowns (yaw, x, y) come from here.
    base_q: DVector<f64>,
}

impl<'a> TurnSystem<'a> {
    fn new(
        model: &'a Model,
        spec: &'a TurnSpec,
        guess: Option<&Trim>,
    ) -> Result<Self, DynamicsError> {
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
        let coords = model.independent_coords().to_vec();
        let n = model.n_speeds();
        let nw = model.n_wheels();
        let spins: Vec<usize> = (0..nw).map(|k| model.spin(k)).collect();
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
        Ok(TurnSystem {
            model,
            spec,
            coords,
            spins,
            n,
            nx,
            base_q,
        })
    }

    fn unpack(&self, x: &DVector<f64>, yaw_rate: f64) -> (DVector<f64>, DVector<f64>, f64, f64) {
        let mut q = self.base_q.clone();
        for (k, &c) in self.coords.iter().enumerate() {
            q[c] = x[k];
        }
        let mut u = DVector::zeros(self.n);
        u[Coord::X as usize] = self.spec.speed_mps;
        u[Coord::Y as usize] = x[self.coords.len()];
        u[Coord::Yaw as usize] = yaw_rate;
        for (k, &s) in self.spins.iter().enumerate() {
            u[s] = x[self.coords.len() + 1 + k];
        }
        (q, u, x[self.nx - 2], x[self.nx - 1])
    }

    fn loads(&self, tau: f64, drive: f64) -> Vec<Load> {
        vec![
            Load::JointTorque {
                joint: self.spec.steer_joint.clone(),
                torque_nm: tau,
            },
            Load::WheelTorque {
                wheel: self.spec.drive_wheel.clone(),
                torque_nm: drive,
            },
        ]
    }

    fn residual(&self, x: &DVector<f64>, yaw_rate: f64) -> Result<DVector<f64>, DynamicsError> {
        let (q, u, tau, drive) = self.unpack(x, yaw_rate);
        let aux = self.model.steady_slips(&q, &u)?;
        let ((_, f, _), _) = self
            .model
            .full_kane(&q, &u, &aux, &self.loads(tau, drive))?;
        Ok(f)
    }

    /// The unknowns of a trim.
    fn pack(&self, g: &Trim) -> DVector<f64> {
        let mut x = DVector::zeros(self.nx);
        for (k, &c) in self.coords.iter().enumerate() {
            x[k] = g.q[c];
        }
        x[self.coords.len()] = g.u[Coord::Y as usize];
        for (k, &s) in self.spins.iter().enumerate() {
            x[self.coords.len() + 1 + k] = g.u[s];
        }
        x[self.nx - 2] = g.steer_torque_nm;
        x[self.nx - 1] = g.drive_torque_nm;
        x
    }

    /// The unknowns at the base pose, the wheels rolling.
    fn start(&self) -> Result<DVector<f64>, DynamicsError> {
        let mut x = DVector::zeros(self.nx);
        for (k, &c) in self.coords.iter().enumerate() {
            x[k] = self.base_q[c];
        }
        let (q, u, _, _) = self.unpack(&x, 0.0);
        let u = self.model.rolling_spins(&q, &u)?;
        for (k, &s) in self.spins.iter().enumerate() {
            x[self.coords.len() + 1 + k] = u[s];
        }
        Ok(x)
    }

    /// The trim at a solution `x` of yaw rate `yaw_rate`.
    fn trim(
        &self,
        x: &DVector<f64>,
        yaw_rate: f64,
        iterations: usize,
        residual: f64,
    ) -> Result<Trim, DynamicsError> {
        let (q, u, tau, drive) = self.unpack(x, yaw_rate);
        let aux = self.model.steady_slips(&q, &u)?;
        let wheels = self.model.wheel_states(&q, &u, &aux)?;
        Ok(Trim {
            roll_rad: q[Coord::Roll as usize],
            q,
            u,
            aux,
            steer_torque_nm: tau,
            drive_torque_nm: drive,
            lateral_accel_mps2: self.spec.speed_mps * yaw_rate,
            wheels,
            iterations,
            residual,
        })
    }

    /// Scale of the generalised forces: a residual below `1e-8` of it is
    /// converged, one above `1e-6` of it after Newton is no steady state.
    fn scale(&self) -> f64 {
        self.model.gravity().max(1.0) * 100.0
    }
}

/// Damped quasi-Newton on `residual(x) = 0` from `x`: a forward-difference
/// Jacobian, refreshed only when Broyden's rank-one updates stop making
/// progress; the first `capped` unknowns (angles and positions) move at
/// most 0.05 per iteration, and each step backtracks while the residual
/// does not fall. Returns the solution, its residual and the iterations;
/// [`DynamicsError::NoSteadyState`] when the residual stays above
/// `1e-6 scale`.
fn damped_newton(
    residual: &Residual<'_>,
    mut x: DVector<f64>,
    capped: usize,
    scale: f64,
) -> Result<(DVector<f64>, DVector<f64>, usize), DynamicsError> {
    let nx = x.len();
    let mut f = residual(&x)?;
    let n = f.len();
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
        let angle_max = (0..capped).map(|k| dx[k].abs()).fold(0.0, f64::max);
        if angle_max > 0.05 {
            step = 0.05 / angle_max;
        }
        let mut accepted = None;
        for _ in 0..12 {
            let xn = &x + &dx * step;
            if let Ok(fn_) = residual(&xn)
                && fn_.norm() < f.norm()
            {
                accepted = Some((xn, fn_));
                break;
            }
            step *= 0.5;
        }
        match accepted {
            Some((xn, fn_)) => {
                let slow = fn_.norm() > 0.5 * f.norm();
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
    Ok((x, f, iterations))
}

fn newton_turn(
    model: &Model,
    spec: &TurnSpec,
    guess: Option<&Trim>,
) -> Result<Trim, DynamicsError> {
    let sys = TurnSystem::new(model, spec, guess)?;
    let r = spec.radius_m;
    if r.is_nan() || r == 0.0 {
        return Err(DynamicsError::InvalidOption(format!(
            "turn radius {r} m must be non-zero"
        )));
    }
    let yaw_rate = if r.is_infinite() {
        0.0
    } else {
        spec.speed_mps / r
    };
    let x0 = match guess {
        Some(g) => sys.pack(g),
        None => sys.start()?,
    };
    let (x, f, iterations) = damped_newton(
        &|x: &DVector<f64>| sys.residual(x, yaw_rate),
        x0,
        sys.coords.len(),
        sys.scale(),
    )?;
    sys.trim(&x, yaw_rate, iterations, f.amax())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: &[f64]) -> DVector<f64> {
        DVector::from_row_slice(x)
    }

    /// A branch with a fold: `x₀² + λ² = 0.81`, `x₁ = 2 x₀`, followed from
    /// two points of its lower half (x₀ < 0) at λ = 0.5 and 0.51. The walk
    /// passes the fold at λ = 0.9 by parametrising with `x₁` (the middle
    /// component, which changes most there) and reports the fold, its
    /// last point on the branch at λ within one step of 0.9.
    #[test]
    fn a_branch_that_folds_is_reported_as_a_fold() {
        let f = |x: &DVector<f64>, lam: f64| -> Result<DVector<f64>, DynamicsError> {
            Ok(v(&[x[0] * x[0] + lam * lam - 0.81, x[1] - 2.0 * x[0]]))
        };
        let at = |lam: f64| {
            let x0 = -(0.81 - lam * lam).sqrt();
            v(&[x0, 2.0 * x0, lam])
        };
        let w = walk_branch(&f, &|_| Ok(()), at(0.5), at(0.51), &[0, 1, 2], 2, 1.0);
        assert!(matches!(w.end, Walk::Folded), "{w:?}");
        let z = &w.last;
        assert!((0.9 - BRANCH_STEP_MAX..=0.9).contains(&z[2]), "{w:?}");
        let r = f(&z.rows(0, 2).into_owned(), z[2]).unwrap();
        assert!(r.amax() < 1e-8, "{w:?}");
        assert!(z[0] < 0.0, "still on the lower half: {w:?}");
    }

    /// A branch that steepens but does not fold: `x³ + 10⁻³ x = λ − ½`
    /// (dx/dλ = 1000 at λ = ½), from λ = 0.2 and 0.21. The walk reaches
    /// λ = 1 and its point there solves the equation.
    #[test]
    fn a_steep_branch_is_followed_to_the_end() {
        let f = |x: &DVector<f64>, lam: f64| -> Result<DVector<f64>, DynamicsError> {
            Ok(v(&[x[0].powi(3) + 1e-3 * x[0] - (lam - 0.5)]))
        };
        let at = |lam: f64| {
            // Newton on the cubic for the starting points.
            let mut x = -0.6_f64;
            for _ in 0..50 {
                x -= (x.powi(3) + 1e-3 * x - (lam - 0.5)) / (3.0 * x * x + 1e-3);
            }
            v(&[x, lam])
        };
        let w = walk_branch(&f, &|_| Ok(()), at(0.2), at(0.21), &[0, 1], 1, 1.0);
        let Walk::Reached(z) = &w.end else {
            panic!("{w:?}")
        };
        assert!(z[1] >= 1.0 && z[1] < 1.0 + BRANCH_STEP_MAX, "{w:?}");
        assert!(f(&z.rows(0, 1).into_owned(), z[1]).unwrap().amax() < 1e-8);
        assert!(z[0] > 0.79, "{w:?}");
    }

    /// A residual that fails past a wall (x₀ > 0.3, like a linkage that
    /// stops assembling) stalls the walk with that failure, its last
    /// point short of the wall.
    #[test]
    fn a_branch_into_a_wall_stalls_with_the_failure() {
        let f = |x: &DVector<f64>, lam: f64| -> Result<DVector<f64>, DynamicsError> {
            if x[0] > 0.3 {
                return Err(DynamicsError::Singular("the wall".into()));
            }
            Ok(v(&[x[0] - lam]))
        };
        let w = walk_branch(
            &f,
            &|_| Ok(()),
            v(&[0.1, 0.1]),
            v(&[0.11, 0.11]),
            &[0, 1],
            1,
            1.0,
        );
        let Walk::Stalled(e) = &w.end else {
            panic!("{w:?}")
        };
        assert!(e.to_string().contains("the wall"), "{e}");
        assert!(w.last[1] <= 0.3 && w.last[1] > 0.29, "{w:?}");
    }

    /// A point the acceptance test rejects (λ > 0.4, like a turn with a
    /// wheel off the ground) stalls the walk as a residual failure would:
    /// with the test's error, its last point short of the rejected
    /// stretch, though the residual there is fine.
    #[test]
    fn a_point_the_test_rejects_ends_the_walk_with_its_error() {
        let f = |x: &DVector<f64>, lam: f64| -> Result<DVector<f64>, DynamicsError> {
            Ok(v(&[x[0] - lam]))
        };
        let accept = |z: &DVector<f64>| {
            if z[1] > 0.4 {
                Err(DynamicsError::WheelOff {
                    wheel: "front_r".into(),
                    load_n: 12.0,
                    straight_load_n: 600.0,
                })
            } else {
                Ok(())
            }
        };
        let w = walk_branch(
            &f,
            &accept,
            v(&[0.1, 0.1]),
            v(&[0.11, 0.11]),
            &[0, 1],
            1,
            1.0,
        );
        let Walk::Stalled(e) = &w.end else {
            panic!("{w:?}")
        };
        assert!(matches!(e, DynamicsError::WheelOff { .. }), "{e}");
        assert!(e.to_string().contains("`front_r` carries 12.0 N"), "{e}");
        assert!(w.last[1] <= 0.4 && w.last[1] > 0.39, "{w:?}");
    }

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
            TurnLimit::Fold {
                joints: vec![
                    ("uca_pivot_l".into(), d(-61.3)),
                    ("colink_pivot".into(), d(4.5)),
                ],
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
            "the steady turns fold back: followed further, they return to smaller lateral accelerations (turned furthest from design: `uca_pivot_l` -61.3°, `colink_pivot` +4.5°)",
        ] {
            assert!(text.contains(part), "{part:?} not in {text:?}");
        }
        assert_eq!(text.matches("; ").count(), why.len() - 1, "{text}");
    }
}

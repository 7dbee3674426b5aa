//! A rider who follows a path by steering torque alone: an optimal linear
//! preview controller after Sharp (2007, "Motorcycle steering control by
//! road preview", J. Dyn. Sys. Meas. Control 129(4)), designed on the
//! vehicle's own linearisation on tires ([`crate::linear::state_space`]).
//!
//! ## The design, at each speed `V` of a grid
//! The plant `ẋ = A x + b τ` (every non-ignorable coordinate, every rate
//! but the forward speed, the tires' lagged slips) is extended by the
//! path-frame errors of the body's reference point and the rider's own
//! states: `z = [x, e_y, e_ψ, ι, τ]` with
//! * `ė_y = v_y + V e_ψ` (lateral error, positive left of the path),
//! * `ė_ψ = ψ̇ − V κ(s)` (heading error; `κ` the path curvature),
//! * `ι̇ = e_y` (integral action: no steady offset on a circle),
//! * `τ̇ = w` (the steering torque is a state, its rate the input, so the
//!   torque is smooth, as a rider's arms make it).
//!
//! The cost `∫ q_y e_y² + q_ψ e_ψ² + q_ι ι² + q_τ τ² + r w² dt` is
//! minimised by `w = −K z − Σ_i k_i κ(s + V σ_i)`: `K = r⁻¹ Bᵀ P` from the
//! continuous algebraic Riccati equation (solved by the matrix sign
//! function of the Hamiltonian), and the preview gains
//! `k_i = r⁻¹ Bᵀ e^{A_clᵀ σ_i} P E Δσ` (trapezoidal weights) of the known
//! future curvature entering through `E = −V e_ψ`, the continuous-time form
//! of Sharp's shift register of previewed road points. The preview is cut
//! where the gains have decayed below [`PREVIEW_DECAY`] of their largest
//! value for good. Gains are computed on a speed grid and interpolated
//! linearly in the measured forward speed.
//!
//! ## Turns
//! Gains designed about upright running do not hold circles much beyond
//! 0.4 g: about a 37° lean their closed loop is unstable.
//! [`Schedule::with_turns`] also designs gains about steady turns
//! ([`crate::trim::steady_turn`], [`crate::linear::state_space_about_trim`])
//! at lateral accelerations up to the path's, and each such point's law
//! is taken about its trim: `w = −K (z − z_ref) − Σ k_i (κ_i − κ_ref)`,
//! `z_ref` holding the trim's state, steering torque and heading offset.
//! The rider blends the points around the curvature under the vehicle as
//! it blends grid speeds; without turn levels the law is the upright one,
//! unchanged.
//!
//! Continuous rather than discrete time, because the rider acts inside
//! the equations of motion ([`crate::control::Controller`]) integrated
//! with error control: a sampled controller would put a discontinuity at
//! every sample. Sharp's discrete design tends to this one as its sample
//! time goes to zero.
//!
//! ## Invariants
//! * The gains come from the model alone (its linearisation, its steady
//!   turns and the weights); no vehicle-specific number is typed in.
//! * The closed loop of the linear model is checked stable at every grid
//!   speed (an error otherwise), and its eigenvalues are kept
//!   ([`GainPoint::closed_loop`]).
//! * The rider is a pure function of `(t, q, u, aux, x)`: runs stay
//!   deterministic.
//!
//! Optionally the rider's body: a reaction delay of the command (first-order
//! Padé) and a neuromuscular lag (first order) between command and applied
//! torque ([`RiderWeights::reaction_delay_s`],
//! [`RiderWeights::neuromuscular_lag_s`]), both part of the design model so
//! that the gains account for them.
//!
//! ## Not here
//! Torque and lean limits (an MPC rider, behind the same [`Rider`] trait),
//! rider body motion.

use crate::DynamicsError;
use crate::control::{Actuation, Controller};
use crate::linear::{StateSpace, eigenvalues, state_space, state_space_about_trim};
use crate::model::{Coord, Load, Model};
use crate::path::{Path, Projection};
use crate::trim::{Trim, TurnSpec, steady_turn};
use nalgebra::{DMatrix, DVector};

/// Relative size below which the preview gains count as decayed.
pub const PREVIEW_DECAY: f64 = 0.01;

/// Spacing of the preview points in time, s.
pub const PREVIEW_STEP_S: f64 = 0.02;

/// Longest preview considered, s.
pub const MAX_PREVIEW_S: f64 = 8.0;

/// Half-width of the window searched around the rider's running station
/// estimate when the path is projected, m.
pub const PROJECTION_WINDOW_M: f64 = 2.0;

/// Weights of the rider's cost (Bryson's rule: one over the square of the
/// acceptable size of each term).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiderWeights {
    /// Acceptable lateral error, m.
    pub lateral_m: f64,
    /// Acceptable heading error, rad (infinity: not weighted).
    pub heading_rad: f64,
    /// Acceptable integral of the lateral error, m·s.
    pub integral_ms: f64,
    /// Acceptable steering torque, N·m.
    pub torque_nm: f64,
    /// Acceptable steering-torque rate, N·m/s.
    pub torque_rate_nmps: f64,
    /// Neuromuscular lag: the torque applied follows the rider's command
    /// through a first-order lag of this time constant, s (0: none).
    pub neuromuscular_lag_s: f64,
    /// Reaction delay of the command, s, as a first-order Padé
    /// approximation `(1 − sD/2)/(1 + sD/2)` (0: none).
    pub reaction_delay_s: f64,
}

impl Default for RiderWeights {
    /// A "tight" rider: 5 cm of lateral error against 50 N·m of torque and
    /// 200 N·m/s of torque rate (the order of what riders apply, Sharp
    /// 2007 §4).
    fn default() -> Self {
        RiderWeights {
            lateral_m: 0.05,
            heading_rad: f64::INFINITY,
            integral_ms: 0.05,
            torque_nm: 50.0,
            torque_rate_nmps: 200.0,
            neuromuscular_lag_s: 0.0,
            reaction_delay_s: 0.0,
        }
    }
}

/// The rider's gains at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct GainPoint {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// State feedback `K` on `z = [x, e_y, e_ψ, ι, τ]`.
    pub k: DVector<f64>,
    /// Preview gains `k_i` at `σ_i = i · PREVIEW_STEP_S`, per unit of
    /// curvature (1/m), trapezoidal weight included.
    pub preview: Vec<f64>,
    /// Preview length where the gains have decayed, s.
    pub preview_s: f64,
    /// Eigenvalues of the closed loop `A_z − B K` (all with negative real
    /// parts).
    pub closed_loop: Vec<nalgebra::Complex<f64>>,
    /// Reference speeds per unit forward speed (straight running, or the
    /// steady turn the point is designed about).
    u_per_v: DVector<f64>,
    /// Reference lagged slips.
    aux_ref: DVector<f64>,
    /// The reference values of the plant's coordinates
    /// ([`Schedule::coords`]): the static equilibrium, or the trim's.
    coords_ref: DVector<f64>,
    /// The reference steering torque, N·m (0 in straight running).
    tau_ref: f64,
    /// The reference path curvature, 1/m (0 in straight running).
    kappa_ref: f64,
    /// The reference heading error, rad: `−v_y/V` of the steady turn, so
    /// that the reference point's velocity is along the path.
    epsi_ref: f64,
}

impl GainPoint {
    /// The lateral acceleration of the point's reference, `V² κ`, m/s²
    /// (positive turning left).
    pub fn lateral_accel_mps2(&self) -> f64 {
        self.speed_mps * self.speed_mps * self.kappa_ref
    }
}

/// A speed schedule of gains for one vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The non-ignorable coordinates of the plant state (indices in `q`).
    pub coords: Vec<usize>,
    /// The reference (static equilibrium) coordinates.
    pub q_ref: DVector<f64>,
    /// Gains at each grid speed, speeds increasing, designed about
    /// straight running.
    pub points: Vec<GainPoint>,
    /// Per grid speed, gains designed about steady turns
    /// ([`Schedule::with_turns`]), lateral accelerations increasing
    /// (left turns positive); empty when the gains are scheduled on speed
    /// alone.
    pub turns: Vec<Vec<GainPoint>>,
    /// The steering joint.
    pub steer_joint: String,
    /// The weights used.
    pub weights: RiderWeights,
}

fn invalid(m: String) -> DynamicsError {
    DynamicsError::InvalidOption(m)
}

/// Solves `Aᵀ P + P A − P S P + Q = 0` (`S = B R⁻¹ Bᵀ`) for the stabilising
/// `P` by the matrix sign function of the Hamiltonian with determinant
/// scaling (Byers 1987), at most 100 iterations.
pub fn care(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, DynamicsError> {
    let n = a.nrows();
    let mut z = DMatrix::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-s));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let m = 2 * n;
    let mut converged = false;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let inv = lu.try_inverse().ok_or_else(|| {
            DynamicsError::Singular(
                "the Riccati sign iteration (a Hamiltonian eigenvalue on the imaginary axis)"
                    .into(),
            )
        })?;
        let lu = z.clone().lu();
        let ld: f64 = (0..m).map(|i| lu.u()[(i, i)].abs().ln()).sum();
        let c = (-ld / m as f64).exp();
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm() / next.norm().max(1e-300);
        z = next;
        if !z.iter().all(|x| x.is_finite()) {
            return Err(DynamicsError::Singular(
                "the Riccati sign iteration diverged".into(),
            ));
        }
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(DynamicsError::Singular(
            "the Riccati sign iteration did not converge in 100 steps".into(),
        ));
    }
    // W = sign(H): [W12; W22 + I] P = −[W11 + I; W21].
    let mut lhs = DMatrix::zeros(m, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::zeros(m, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + DMatrix::identity(n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let lt = lhs.transpose();
    let p = (&lt * &lhs).lu().solve(&(&lt * &rhs)).ok_or_else(|| {
        DynamicsError::Singular("the Riccati solution (the pair is not stabilisable)".into())
    })?;
    let p = (&p + p.transpose()) * 0.5;
    let resid = a.transpose() * &p + &p * a - &p * s * &p + q;
    let scale = q.norm().max(1e-300) + (&p * s * &p).norm();
    if resid.norm().is_nan() || resid.norm() > 1e-6 * scale {
        return Err(DynamicsError::Singular(format!(
            "the Riccati equation: residual {:.3e} of {:.3e}",
            resid.norm(),
            scale
        )));
    }
    Ok(p)
}

/// Indices in `z` of the extended states.
struct Ext {
    n: usize,
    delay: bool,
    lag: bool,
}
impl Ext {
    fn new(n: usize, w: &RiderWeights) -> Ext {
        Ext {
            n,
            delay: w.reaction_delay_s > 0.0,
            lag: w.neuromuscular_lag_s > 0.0,
        }
    }
    /// The Padé state of the delayed command.
    fn xi(&self) -> usize {
        self.n + 4
    }
    /// The applied (lagged) torque.
    fn ta(&self) -> usize {
        self.n + 4 + usize::from(self.delay)
    }
    fn ey(&self) -> usize {
        self.n
    }
    fn epsi(&self) -> usize {
        self.n + 1
    }
    fn iota(&self) -> usize {
        self.n + 2
    }
    fn tau(&self) -> usize {
        self.n + 3
    }
    fn len(&self) -> usize {
        self.n + 4 + usize::from(self.delay) + usize::from(self.lag)
    }
}

fn check_body(w: &RiderWeights) -> Result<(), DynamicsError> {
    for (what, x) in [
        ("neuromuscular lag", w.neuromuscular_lag_s),
        ("reaction delay", w.reaction_delay_s),
    ] {
        if !(x.is_finite() && (0.0..=2.0).contains(&x)) {
            return Err(invalid(format!("rider: {what} {x} s must lie in [0, 2] s")));
        }
    }
    Ok(())
}

/// The rider's design at one speed from the plant's state space.
pub fn design(ss: &StateSpace, w: &RiderWeights) -> Result<GainPoint, DynamicsError> {
    let b = ss.b.as_ref().ok_or_else(|| {
        invalid("the rider needs a state space with the steering torque input".into())
    })?;
    let v = ss.speed_mps;
    if !(v.is_finite() && v > 0.0) {
        return Err(invalid(format!(
            "rider design at speed {v} m/s: must be positive"
        )));
    }
    check_body(w)?;
    let n = ss.a.nrows();
    let e = Ext::new(n, w);
    let iy = ss
        .rate_of(Coord::Y as usize)
        .ok_or_else(|| invalid("the state space has no lateral velocity".into()))?;
    let ir = ss
        .rate_of(Coord::Yaw as usize)
        .ok_or_else(|| invalid("the state space has no yaw rate".into()))?;
    let nz = e.len();
    let mut az = DMatrix::zeros(nz, nz);
    az.view_mut((0, 0), (n, n)).copy_from(&ss.a);
    // The command τ, delayed (Padé: u = 2ξ − τ, ξ̇ = (2/D)(τ − ξ)), then
    // lagged (τ̇_a = (u − τ_a)/T), is the plant's input.
    let feed = |az: &mut DMatrix<f64>, row: usize, gain: f64| {
        if e.delay {
            az[(row, e.xi())] += 2.0 * gain;
            az[(row, e.tau())] -= gain;
        } else {
            az[(row, e.tau())] += gain;
        }
    };
    if e.delay {
        let d = 2.0 / w.reaction_delay_s;
        az[(e.xi(), e.tau())] = d;
        az[(e.xi(), e.xi())] = -d;
    }
    if e.lag {
        let t = w.neuromuscular_lag_s;
        feed(&mut az, e.ta(), 1.0 / t);
        az[(e.ta(), e.ta())] = -1.0 / t;
        for i in 0..n {
            az[(i, e.ta())] = b[i];
        }
    } else {
        for i in 0..n {
            feed(&mut az, i, b[i]);
        }
    }
    az[(e.ey(), iy)] = 1.0;
    az[(e.ey(), e.epsi())] = v;
    az[(e.epsi(), ir)] = 1.0;
    az[(e.iota(), e.ey())] = 1.0;
    let mut bz = DVector::zeros(nz);
    bz[e.tau()] = 1.0;
    let weight = |x: f64| {
        if x.is_finite() && x > 0.0 {
            1.0 / (x * x)
        } else {
            0.0
        }
    };
    let mut q = DMatrix::zeros(nz, nz);
    q[(e.ey(), e.ey())] = weight(w.lateral_m);
    q[(e.epsi(), e.epsi())] = weight(w.heading_rad);
    q[(e.iota(), e.iota())] = weight(w.integral_ms);
    q[(e.tau(), e.tau())] = weight(w.torque_nm);
    let r = weight(w.torque_rate_nmps);
    if r <= 0.0 {
        return Err(invalid(
            "rider weights: the torque rate must be finite and positive".into(),
        ));
    }
    let s = &bz * bz.transpose() / r;
    let p = care(&az, &s, &q)?;
    let k = (bz.transpose() * &p).transpose() / r;
    let acl = &az - &bz * k.transpose();
    let closed_loop = eigenvalues(&acl)?;
    if let Some(l) = closed_loop.iter().find(|l| l.re.is_nan() || l.re >= 0.0) {
        return Err(DynamicsError::Singular(format!(
            "the rider's closed loop at {v} m/s has the eigenvalue {:.4} {:+.4}i",
            l.re, l.im
        )));
    }
    // Preview: k(σ) = r⁻¹ Bᵀ e^{A_clᵀ σ} P E.
    let phi = (acl.transpose() * PREVIEW_STEP_S).exp();
    let mut pe = DVector::zeros(nz);
    for i in 0..nz {
        pe[i] = -v * p[(i, e.epsi())];
    }
    let n_max = (MAX_PREVIEW_S / PREVIEW_STEP_S).round() as usize;
    let mut raw = Vec::with_capacity(n_max + 1);
    let mut vk = pe;
    for _ in 0..=n_max {
        raw.push(vk[e.tau()] / r);
        vk = &phi * vk;
    }
    let peak = raw.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let keep = raw
        .iter()
        .rposition(|x| x.abs() >= PREVIEW_DECAY * peak)
        .map_or(1, |i| i + 1)
        .max(2);
    let mut preview: Vec<f64> = raw[..keep].iter().map(|x| x * PREVIEW_STEP_S).collect();
    if let Some(f) = preview.first_mut() {
        *f *= 0.5;
    }
    if let Some(l) = preview.last_mut() {
        *l *= 0.5;
    }
    let u_ref = &ss.u_ref;
    Ok(GainPoint {
        speed_mps: v,
        k,
        preview_s: (keep - 1) as f64 * PREVIEW_STEP_S,
        preview,
        closed_loop,
        u_per_v: u_ref / v,
        aux_ref: ss.aux_ref.clone(),
        coords_ref: DVector::zeros(0),
        tau_ref: 0.0,
        kappa_ref: 0.0,
        epsi_ref: 0.0,
    })
}

/// [`design`] about the steady turn `trim` (its state space
/// [`crate::linear::state_space_about_trim`]): the point's reference is
/// the turn's coordinates, speeds, slips, steering torque, curvature and
/// heading offset.
fn design_about_trim(
    model: &Model,
    trim: &Trim,
    spec: &TurnSpec,
    w: &RiderWeights,
) -> Result<GainPoint, DynamicsError> {
    let ss = state_space_about_trim(model, trim, spec)?;
    let mut g = design(&ss, w)?;
    g.coords_ref = DVector::from_iterator(ss.coords.len(), ss.coords.iter().map(|&c| trim.q[c]));
    g.tau_ref = trim.steer_torque_nm;
    g.kappa_ref = 1.0 / spec.radius_m;
    g.epsi_ref = -trim.u[Coord::Y as usize] / spec.speed_mps;
    Ok(g)
}

/// Spacing of the lateral accelerations at which [`Schedule::with_turns`]
/// designs gains about steady turns, m/s² (at least; the levels divide
/// the largest one asked for evenly).
pub const TURN_LEVEL_STEP_MPS2: f64 = 2.5;

impl Schedule {
    /// Gains of `model` on tires at each of `speeds_mps` (any order;
    /// sorted and deduplicated), about its static equilibrium `q_ref`,
    /// steering by torque about `steer_joint`.
    pub fn new(
        model: &Model,
        q_ref: &DVector<f64>,
        steer_joint: &str,
        speeds_mps: &[f64],
        weights: &RiderWeights,
    ) -> Result<Schedule, DynamicsError> {
        let mut speeds: Vec<f64> = speeds_mps.to_vec();
        if speeds.is_empty() || speeds.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(invalid(format!(
                "rider schedule: speeds {speeds_mps:?} must be positive and finite (at least one)"
            )));
        }
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        let mut points = Vec::with_capacity(speeds.len());
        let mut coords = Vec::new();
        for v in speeds {
            let ss = state_space(model, q_ref, v, Some(steer_joint))?;
            coords = ss.coords.clone();
            let mut g = design(&ss, weights)?;
            g.coords_ref = DVector::from_iterator(coords.len(), coords.iter().map(|&c| q_ref[c]));
            points.push(g);
        }
        Ok(Schedule {
            coords,
            q_ref: q_ref.clone(),
            turns: vec![Vec::new(); points.len()],
            points,
            steer_joint: steer_joint.to_string(),
            weights: *weights,
        })
    }

    /// [`Schedule::new`] with gains also designed about steady turns, for
    /// paths that turn harder than an upright design can follow: at each
    /// grid speed `V`, about the trims ([`crate::trim::steady_turn`],
    /// the speed held by `drive_wheel`) of lateral accelerations
    /// `±a_max l/n`, `l = 1…n`, `n = ⌊a_max/`[`TURN_LEVEL_STEP_MPS2`]`⌋`,
    /// with `a_max = V² kappa_max` (none below one step: the upright
    /// design follows turns of 4 m/s², docs/routes.md). The rider then interpolates its gains
    /// and their references (the trim's state, torque and heading offset)
    /// in the lateral acceleration `V² κ` of the path under the vehicle as
    /// well as in speed. A level whose steady turn does not exist, or
    /// about whose turn no stable closed loop is found, ends that side's
    /// levels (the schedule holds the last one beyond it); every point
    /// kept has a stable closed loop.
    pub fn with_turns(
        model: &Model,
        q_ref: &DVector<f64>,
        steer_joint: &str,
        drive_wheel: &str,
        speeds_mps: &[f64],
        kappa_max: f64,
        weights: &RiderWeights,
    ) -> Result<Schedule, DynamicsError> {
        if !(kappa_max.is_finite() && kappa_max >= 0.0) {
            return Err(invalid(format!(
                "rider schedule: the largest curvature {kappa_max} 1/m must be finite and not negative"
            )));
        }
        let mut sch = Schedule::new(model, q_ref, steer_joint, speeds_mps, weights)?;
        for (i, p) in sch.points.iter().enumerate() {
            let v = p.speed_mps;
            let a_max = v * v * kappa_max;
            let n = (a_max / TURN_LEVEL_STEP_MPS2).floor() as usize;
            let mut levels = Vec::new();
            for sign in [1.0, -1.0] {
                let mut guess: Option<Trim> = None;
                for l in 1..=n {
                    let a = sign * a_max * l as f64 / n as f64;
                    let spec = TurnSpec {
                        speed_mps: v,
                        radius_m: v * v / a,
                        steer_joint: steer_joint.to_string(),
                        drive_wheel: drive_wheel.to_string(),
                    };
                    let Ok(trim) = steady_turn(model, &spec, guess.as_ref()) else {
                        break;
                    };
                    let Ok(g) = design_about_trim(model, &trim, &spec, weights) else {
                        break;
                    };
                    levels.push(g);
                    guess = Some(trim);
                }
            }
            levels.sort_by(|a, b| a.kappa_ref.total_cmp(&b.kappa_ref));
            sch.turns[i] = levels;
        }
        Ok(sch)
    }

    /// The gain points at grid speed `i` around the path curvature
    /// `kappa` and their weights: two neighbours among the straight point
    /// and the turn levels (the outermost level beyond them), or the
    /// straight point alone.
    fn around(&self, i: usize, kappa: f64) -> [(&GainPoint, f64); 2] {
        let straight = &self.points[i];
        let levels = self.turns.get(i).map_or(&[][..], |t| t.as_slice());
        if levels.is_empty() {
            return [(straight, 1.0), (straight, 0.0)];
        }
        // The points in curvature order, the straight one among them (the
        // levels are sorted by curvature; no allocation: this runs at
        // every evaluation of the equations of motion).
        let n_neg = levels.partition_point(|g| g.kappa_ref < 0.0);
        let count = levels.len() + 1;
        let at = |j: usize| match j.cmp(&n_neg) {
            std::cmp::Ordering::Less => &levels[j],
            std::cmp::Ordering::Equal => straight,
            std::cmp::Ordering::Greater => &levels[j - 1],
        };
        let (first, last) = (at(0), at(count - 1));
        if kappa <= first.kappa_ref {
            return [(first, 1.0), (first, 0.0)];
        }
        if kappa >= last.kappa_ref {
            return [(last, 1.0), (last, 0.0)];
        }
        let j = (1..count)
            .find(|&j| at(j).kappa_ref > kappa)
            .unwrap_or(count - 1);
        let (a, b) = (at(j - 1), at(j));
        let wb = (kappa - a.kappa_ref) / (b.kappa_ref - a.kappa_ref);
        [(a, 1.0 - wb), (b, wb)]
    }

    /// The grid points around `v` and the weight of the upper one.
    fn bracket(&self, v: f64) -> (usize, usize, f64) {
        let n = self.points.len();
        if n == 1 || v <= self.points[0].speed_mps {
            return (0, 0, 0.0);
        }
        if v >= self.points[n - 1].speed_mps {
            return (n - 1, n - 1, 0.0);
        }
        let j = self
            .points
            .iter()
            .position(|p| p.speed_mps > v)
            .unwrap_or(n - 1);
        let (a, b) = (&self.points[j - 1], &self.points[j]);
        (j - 1, j, (v - a.speed_mps) / (b.speed_mps - a.speed_mps))
    }

    /// Longest preview of the schedule, s.
    pub fn preview_s(&self) -> f64 {
        self.points.iter().map(|p| p.preview_s).fold(0.0, f64::max)
    }
}

/// The path-frame errors a rider sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathErrors {
    /// The projection of the body's reference point onto the path.
    pub projection: Projection,
    /// Heading error `ψ − θ_path`, rad (wrapped to (−π, π]).
    pub heading_rad: f64,
}

/// A rider: a controller that steers along a path.
pub trait Rider: Controller {
    /// The path followed.
    fn path(&self) -> &Path;
    /// The path-frame errors at a state.
    fn errors(&self, q: &DVector<f64>, x: &[f64]) -> PathErrors;
}

/// Sharp's optimal preview rider ([module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewRider {
    /// The gain schedule.
    pub schedule: Schedule,
    /// The path.
    pub path: Path,
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a - t * (a / t).round();
    if r <= -std::f64::consts::PI { r + t } else { r }
}

impl PreviewRider {
    /// A rider of `schedule` on `path`.
    pub fn new(schedule: Schedule, path: Path) -> Self {
        PreviewRider { schedule, path }
    }
}

impl Controller for PreviewRider {
    fn name(&self) -> &str {
        "rider"
    }
    /// `[τ, ι, s]` — the commanded steering torque, the integral of the
    /// lateral error and the running station estimate — then the delay's
    /// Padé state and the lagged torque when the rider has them.
    fn n_states(&self) -> usize {
        let w = &self.schedule.weights;
        3 + usize::from(w.reaction_delay_s > 0.0) + usize::from(w.neuromuscular_lag_s > 0.0)
    }
    fn initial_states(
        &self,
        _: &Model,
        _: f64,
        q: &DVector<f64>,
        _: &DVector<f64>,
    ) -> Result<Vec<f64>, DynamicsError> {
        let p = self.path.project(
            q[Coord::X as usize],
            q[Coord::Y as usize],
            0.0,
            self.path.length_m().min(50.0),
        );
        let mut x = vec![0.0; self.n_states()];
        x[2] = p.point.s_m;
        Ok(x)
    }
    fn actuate(
        &self,
        _: &Model,
        _: f64,
        q: &DVector<f64>,
        u: &DVector<f64>,
        aux: &DVector<f64>,
        x: &[f64],
    ) -> Result<Actuation, DynamicsError> {
        if x.len() != self.n_states() {
            return Err(invalid(format!(
                "rider: {} states for {}",
                x.len(),
                self.n_states()
            )));
        }
        let (tau, iota, s_est) = (x[0], x[1], x[2]);
        let sch = &self.schedule;
        let body = Ext::new(0, &sch.weights);
        let xi = if body.delay { x[3] } else { 0.0 };
        let ta = if body.lag { x[x.len() - 1] } else { 0.0 };
        let v = u[Coord::X as usize];
        let (ia, ib, wb) = sch.bracket(v);
        let err = self.errors(q, x);
        let (ey, epsi) = (err.projection.lateral_m, err.heading_rad);
        let kappa = err.projection.point.curvature;
        // The gain points blended: the two grid speeds around `v`, and at
        // each the two points around the curvature under the vehicle
        // (the straight point alone without turn levels).
        // (A fixed array: this runs at every evaluation.)
        let mut slots = [(&sch.points[ia], 0.0); 4];
        let mut nb = 0;
        for (i, wi) in [(ia, 1.0 - wb), (ib, wb)] {
            if wi == 0.0 {
                continue;
            }
            for (g, wk) in sch.around(i, kappa) {
                if wk != 0.0 {
                    slots[nb] = (g, wi * wk);
                    nb += 1;
                }
            }
        }
        let blend = &slots[..nb];
        let ga = blend.first().map_or(&sch.points[ia], |b| b.0);
        let n = ga.k.len() - Ext::new(0, &sch.weights).len();
        let e = Ext::new(n, &sch.weights);
        let nc = sch.coords.len();
        let nu = u.len();
        if nc + nu - 1 + aux.len() != n {
            return Err(invalid(format!(
                "rider: the state has {} components, the gains {n}",
                nc + nu - 1 + aux.len()
            )));
        }
        // The previewed mean curvatures, shared by every blended point.
        let s0 = err.projection.point.s_m;
        let ds = v.max(0.0) * PREVIEW_STEP_S;
        let n_preview = blend
            .iter()
            .map(|(g, _)| g.preview.len())
            .max()
            .unwrap_or(0);
        let mut kbar = Vec::with_capacity(n_preview);
        self.path.mean_curvatures(s0, ds, n_preview, &mut kbar);
        // w = −Σ weight · (K (z − z_ref) + Σ k_i (κ_i − κ_ref)) over the
        // blended points, with z − z_ref = [q_c − q_c,ref, u' − u'_ref,
        // aux − aux_ref, e_y, e_ψ − e_ψ,ref, ι, τ − τ_ref] (the delayed and
        // lagged torques also from τ_ref: about a trim they settle there).
        let mut w = 0.0;
        for &(g, wt) in blend {
            let mut acc = 0.0;
            for (k, &c) in sch.coords.iter().enumerate() {
                // A point made by `design` alone has no reference of its
                // own: the schedule's static equilibrium.
                let r = g.coords_ref.get(k).copied().unwrap_or(sch.q_ref[c]);
                acc += g.k[k] * (q[c] - r);
            }
            for j in 1..nu {
                acc += g.k[nc + j - 1] * (u[j] - v * g.u_per_v[j]);
            }
            for j in 0..aux.len() {
                acc += g.k[nc + nu - 1 + j] * (aux[j] - g.aux_ref[j]);
            }
            acc += g.k[n] * ey
                + g.k[n + 1] * (epsi - g.epsi_ref)
                + g.k[n + 2] * iota
                + g.k[n + 3] * (tau - g.tau_ref);
            if e.delay {
                acc += g.k[e.xi()] * (xi - g.tau_ref);
            }
            if e.lag {
                acc += g.k[e.ta()] * (ta - g.tau_ref);
            }
            for (kp, k) in g.preview.iter().zip(&kbar) {
                acc += kp * (k - g.kappa_ref);
            }
            w -= wt * acc;
        }
        let vy = u[Coord::Y as usize];
        let denom = (1.0 - kappa * ey).max(0.1);
        let s_rate = (v * epsi.cos() - vy * epsi.sin()) / denom;
        // Keep the estimate on the projection (first-order pull, 0.1 s).
        let s_rate = s_rate + (err.projection.point.s_m - s_est) / 0.1;
        let w_body = &sch.weights;
        let commanded = if e.delay { 2.0 * xi - tau } else { tau };
        let mut rates = vec![w, ey, s_rate];
        if e.delay {
            rates.push(2.0 / w_body.reaction_delay_s * (tau - xi));
        }
        let applied = if e.lag {
            rates.push((commanded - ta) / w_body.neuromuscular_lag_s);
            ta
        } else {
            commanded
        };
        Ok(Actuation {
            loads: vec![Load::JointTorque {
                joint: sch.steer_joint.clone(),
                torque_nm: applied,
            }],
            rates,
        })
    }
}

impl Rider for PreviewRider {
    fn path(&self) -> &Path {
        &self.path
    }
    fn errors(&self, q: &DVector<f64>, x: &[f64]) -> PathErrors {
        let s_est = x.get(2).copied().unwrap_or(0.0);
        let projection = self.path.project(
            q[Coord::X as usize],
            q[Coord::Y as usize],
            s_est,
            PROJECTION_WINDOW_M,
        );
        PathErrors {
            projection,
            heading_rad: wrap(q[Coord::Yaw as usize] - projection.point.heading_rad),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn care_of_a_double_integrator_is_the_closed_form() {
        // ẍ = u, cost x² + u²: P = [[√2, 1], [1, √2]] (the (1,1), (1,2)
        // and (2,2) entries of the Riccati equation give p12² = 1,
        // p11 = p12 p22 and 2 p12 = p22²).
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let s = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let p = care(&a, &s, &q).unwrap();
        let r2 = 2f64.sqrt();
        for (x, y) in p.iter().zip([r2, 1.0, 1.0, r2]) {
            assert!((x - y).abs() < 1e-10, "{p}");
        }
    }

    #[test]
    fn care_of_an_unstable_scalar() {
        // ẋ = a x + u, cost q x² + u²: P = a + √(a² + q).
        let (a, q) = (2.0, 3.0);
        let p = care(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::from_element(1, 1, q),
        )
        .unwrap();
        assert!((p[(0, 0)] - (a + (a * a + q).sqrt())).abs() < 1e-12);
    }

    /// A gain point of the given reference curvature (gains irrelevant).
    fn point(kappa: f64) -> GainPoint {
        GainPoint {
            speed_mps: 10.0,
            k: DVector::zeros(4),
            preview: Vec::new(),
            preview_s: 0.0,
            closed_loop: Vec::new(),
            u_per_v: DVector::zeros(0),
            aux_ref: DVector::zeros(0),
            coords_ref: DVector::zeros(0),
            tau_ref: 0.0,
            kappa_ref: kappa,
            epsi_ref: 0.0,
        }
    }

    /// The turn levels are bracketed like the speed grid: the two
    /// neighbours of the curvature with weights summing to one and
    /// reproducing it linearly, the outermost level held beyond the ends,
    /// and the straight point alone when there are no levels.
    #[test]
    fn the_curvature_under_the_vehicle_picks_two_neighbouring_levels() {
        let mut sch = Schedule {
            coords: Vec::new(),
            q_ref: DVector::zeros(0),
            points: vec![point(0.0)],
            turns: vec![Vec::new()],
            steer_joint: "steer".into(),
            weights: RiderWeights::default(),
        };
        let [(a, wa), (_, wb)] = sch.around(0, 0.03);
        assert_eq!((a.kappa_ref, wa, wb), (0.0, 1.0, 0.0));
        sch.turns[0] = vec![point(-0.04), point(-0.02), point(0.02), point(0.04)];
        for kappa in [-0.035, -0.02, -0.01, 0.0, 0.005, 0.03] {
            let [(a, wa), (b, wb)] = sch.around(0, kappa);
            assert!((wa + wb - 1.0).abs() < 1e-15);
            assert!(a.kappa_ref <= kappa && kappa <= b.kappa_ref, "{kappa}");
            assert!((wa * a.kappa_ref + wb * b.kappa_ref - kappa).abs() < 1e-15);
            assert!(b.kappa_ref - a.kappa_ref <= 0.02 + 1e-15);
        }
        let [(a, wa), (_, wb)] = sch.around(0, 0.07);
        assert_eq!((a.kappa_ref, wa, wb), (0.04, 1.0, 0.0));
        let [(a, wa), (_, wb)] = sch.around(0, -0.07);
        assert_eq!((a.kappa_ref, wa, wb), (-0.04, 1.0, 0.0));
    }

    #[test]
    fn wrap_is_into_the_half_open_circle() {
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap(std::f64::consts::TAU + 0.25) - 0.25).abs() < 1e-12);
    }
}

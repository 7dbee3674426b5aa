//! The multibody model: bodies with mass from a linkage, wheels rolling
//! without slip on the road `z = 0`, generalised coordinates and speeds, and
//! Kane's equations evaluated numerically.
//!
//! Generalised coordinates `q` (see [`Coord`]): the pose of the ground link
//! of the linkage — the *vehicle body* (rear frame), free-floating here —
//! `x, y, z, ψ (yaw), φ (roll), θ (pitch)` with `R₀ = R_z(ψ) R_x(φ) R_y(θ)`,
//! then the internal coordinates of the linkage (driven joint angles or
//! slides, one per degree of freedom), then one spin angle per wheel
//! relative to its carrier.
//!
//! Constraints: each wheel's lowest point lies on the road (holonomic, one
//! per wheel) and its material contact point has zero velocity
//! (nonholonomic, three per wheel; the vertical one is the derivative of the
//! holonomic one). [`Model::new`] picks, at the design position and by rank,
//! the *dependent coordinates* (z, then pitch, then internal coordinates
//! from the last, so that the first — a steering angle — stays free) and
//! the *dependent speeds* (those rates, then ẋ, ẏ, ψ̇, the wheel spins, front
//! first); the rest are the independent speeds `u`, so that `q̇ = B(q) u`.
//!
//! Kane: with `W_b = J_b B` the partial velocities (centre-of-mass velocity
//! and angular velocity per `u`) of body `b`,
//! `M(q) = Σ W_bᵀ diag(m_b, I_b) W_b` and
//! `F(q, u) = Σ W_bᵀ [m_b (g − Ẇ_v u); −I_b Ẇ_ω u − ω × I_b ω]`, so that
//! `M u̇ = F`. On tires `Ẇ u` is in closed form: the linkage's pose
//! accelerations `−J⁻¹ γ` from its constraint equations
//! (`trike_kinematics::motion`) carried through the body frame. With
//! rolling contact, `Ẇ u = Σ_j q̇_j (∂W/∂q_j) u` with `∂W/∂q_j` by a
//! fourth-order central difference of the analytic partial velocities
//! (one second-order difference along `q̇` for the time integration).
//! Either way `F` is quadratic in `u` (plus the gravity term).

use crate::DynamicsError;
use crate::tire::{TireInput, TireModel, TireSet};
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Rotation3, Vector3};
use std::sync::Arc;
use trike_kinematics::linkage::{BodyId, JointKind, Linkage, LinkageSpec};
use trike_kinematics::motion::PlanFactor;
use trike_kinematics::solve::{
    Driver, Pose, PoseInput, SolveCache, SolvePlan, SolverParams, displaced, solve_cached,
    solve_factored,
};

/// Mass properties fixed to a linkage body (several per body are summed).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyMass {
    /// Linkage body name (the ground name for the vehicle body).
    pub body: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass, design position, m.
    pub com_m: Point3<f64>,
    /// Inertia tensor about the centre of mass, global axes, design
    /// position, kg·m².
    pub inertia_kgm2: Matrix3<f64>,
}

/// Mass properties of a spinning wheel (an axisymmetric body centred on the
/// wheel centre, spinning on its carrier).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelMass {
    /// Wheel name in the linkage.
    pub wheel: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Moment of inertia about the spin axis, kg·m².
    pub axial_inertia_kgm2: f64,
    /// Moment of inertia about a diameter, kg·m².
    pub diametral_inertia_kgm2: f64,
}

/// An internal coordinate of the linkage (one per degree of freedom).
#[derive(Debug, Clone, PartialEq)]
pub enum InternalCoordinate {
    /// Angle of a revolute (or cylindrical) joint from the design position, rad.
    JointAngle {
        /// Joint name.
        joint: String,
    },
    /// Slide of a prismatic (or cylindrical) joint, m.
    JointSlide {
        /// Joint name.
        joint: String,
    },
}

/// Plain-data description of a model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelSpec {
    /// The linkage; its ground is the free-floating vehicle body.
    pub linkage: LinkageSpec,
    /// Mass properties per body.
    pub masses: Vec<BodyMass>,
    /// Mass properties per wheel (every linkage wheel needs one).
    pub wheels: Vec<WheelMass>,
    /// Internal coordinates, as many as the linkage has degrees of freedom.
    pub coordinates: Vec<InternalCoordinate>,
    /// Gravity, m/s² (acting along −z).
    pub gravity_mps2: f64,
    /// Springs, dampers and bump stops acting along the line between two
    /// points.
    pub forces: Vec<LineElement>,
    /// Tires, one per wheel; empty: every wheel rolls without slip
    /// (nonholonomic contact).
    pub tires: Vec<WheelTire>,
    /// Elastic end stops on internal coordinates (e.g. the co-link's motion
    /// limit).
    pub joint_stops: Vec<JointStop>,
}

/// Names of the body coordinates `q[0..6]`, in order (the [`Coord`]s).
pub const BODY_COORDINATES: [&str; 6] = ["x", "y", "z", "yaw", "roll", "pitch"];

/// An elastic end stop on a joint that carries an internal coordinate.
///
/// Beyond `[min, max]`, at a penetration `d` (rad, or m for a slide), the
/// stop's rate rises linearly from zero to `rate` over its first `onset`
/// and stays there, as a rubber pad stiffens when it is first pressed:
/// torque `k d²/(2δ)` for `d < δ` and `k (d − δ/2)` beyond, restoring,
/// with damping `c min(d/δ, 1) θ̇` growing the same way. The torque and
/// its slope are continuous at the limit (with `onset = 0` the torque is
/// `k d`, kinked there), so a Newton solve or an error-controlled
/// integrator meets no corner when the joint reaches its limit.
/// With `min == max` it is a bushing, always engaged: a linear
/// spring-damper `−k (θ − min) − c θ̇` centred on `min` (`onset` unused).
#[derive(Debug, Clone, PartialEq)]
pub struct JointStop {
    /// Joint name (one of the model's internal coordinates).
    pub joint: String,
    /// Lower limit, rad (m).
    pub min: f64,
    /// Upper limit, rad (m).
    pub max: f64,
    /// Rate once fully engaged, N·m/rad (N/m).
    pub rate: f64,
    /// Damping once fully engaged, N·m·s/rad (N·s/m).
    pub damping: f64,
    /// Penetration over which the rate and damping rise from zero to
    /// their full values, rad (m); `0` for a kinked stop.
    pub onset: f64,
}

impl JointStop {
    /// Generalised force and stored energy at coordinate `x` and rate `xd`.
    pub fn force(&self, x: f64, xd: f64) -> (f64, f64) {
        if self.min == self.max {
            let d = x - self.min;
            return (-self.rate * d - self.damping * xd, 0.5 * self.rate * d * d);
        }
        // Penetration and the direction the stop pushes.
        let (d, push) = if x > self.max {
            (x - self.max, -1.0)
        } else if x < self.min {
            (self.min - x, 1.0)
        } else {
            return (0.0, 0.0);
        };
        let (k, c) = (self.rate, self.damping);
        let (spring, energy, engaged) = progressive(d, k, self.onset);
        (push * spring - c * engaged * xd, energy)
    }
}

/// A stop of full rate `k` pressed by `d ≥ 0` whose rate rises linearly
/// from zero to `k` over its first `delta`: the restoring force, the energy
/// stored, and the fraction of the full rate reached (1 beyond `delta`, and
/// for `delta = 0`, the kinked stop `k d`).
pub fn progressive(d: f64, k: f64, delta: f64) -> (f64, f64, f64) {
    if d < delta {
        (
            k * d * d / (2.0 * delta),
            k * d * d * d / (6.0 * delta),
            d / delta,
        )
    } else {
        (
            k * (d - 0.5 * delta),
            k * (0.5 * d * d - 0.5 * delta * d + delta * delta / 6.0),
            1.0,
        )
    }
}

/// Road axes of a wheel with spin axis `a` (pointing to its left): the
/// heading `a × z` and its left `z × heading`, unit.
fn contact_axes(a: &Vector3<f64>) -> Result<(Vector3<f64>, Vector3<f64>), DynamicsError> {
    let ex = a.cross(&Vector3::z());
    let n = ex.norm();
    if n < 1e-9 {
        return Err(DynamicsError::Singular(
            "a wheel lies flat on the road".into(),
        ));
    }
    let ex = ex / n;
    Ok((ex, Vector3::z().cross(&ex)))
}

/// The spin axis `a` of a wheel turned to point to the wheel's left: its
/// heading `a × z` points along the body's heading `(cos ψ, sin ψ, 0)`.
fn left_axis(a: Vector3<f64>, yaw: f64) -> Vector3<f64> {
    let heading = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    if a.cross(&Vector3::z()).dot(&heading) < 0.0 {
        -a
    } else {
        a
    }
}

/// Steer angle of a wheel with left-pointing spin axis `a` on a body of
/// yaw `yaw`: the heading of its road axis `a × z` less the body's, in
/// (−π, π].
fn wheel_heading(a: &Vector3<f64>, yaw: f64) -> Result<f64, DynamicsError> {
    let (ex, _) = contact_axes(a)?;
    let heading = ex.y.atan2(ex.x) - yaw;
    Ok(
        (heading + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI,
    )
}

/// One tire's contact at a state ([`Model::tire_contact`]).
#[derive(Debug, Clone, Copy)]
struct TireContact {
    ex: Vector3<f64>,
    ey: Vector3<f64>,
    /// Velocity of the wheel's material point at the contact.
    vc: Vector3<f64>,
    speed_mps: f64,
    fz_n: f64,
    gamma_rad: f64,
    /// Mass body of the wheel.
    body: usize,
}

/// The state of one wheel on its tire ([`Model::wheel_states`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelState {
    /// Wheel name.
    pub wheel: String,
    /// Heading relative to the vehicle body, rad (positive left).
    pub steer_rad: f64,
    /// Inclination, rad (positive: top leaning left).
    pub camber_rad: f64,
    /// Forward speed of the wheel centre, m/s.
    pub speed_mps: f64,
    /// Vertical load, N.
    pub fz_n: f64,
    /// Longitudinal slip (lagged).
    pub kappa: f64,
    /// Side-slip angle (lagged), rad.
    pub alpha_rad: f64,
    /// Longitudinal, lateral force (N) and aligning moment (N·m), wheel
    /// axes.
    pub fx_n: f64,
    /// Lateral force, N.
    pub fy_n: f64,
    /// Aligning moment, N·m.
    pub mz_nm: f64,
}

/// Output channels of one state ([`Model::channels`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Channels {
    /// `q̇ = B u`.
    pub coordinate_rates: DVector<f64>,
    /// Per force element: length (m), length rate (m/s), force (N).
    pub elements: Vec<[f64; 3]>,
    /// Per wheel on tires: steer, camber, slips, load, forces.
    pub wheels: Vec<WheelState>,
}

/// The tire of one wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelTire {
    /// Wheel name in the linkage.
    pub wheel: String,
    /// Tire model and parameters.
    pub tire: TireSet,
}

/// Length limits of a [`LineElement`] with the rate of the stops beyond
/// them (a bump stop closing below `min_length_m`, a rebound stop opening
/// above `max_length_m`). Like a [`JointStop`], each stop's rate rises
/// linearly from zero over its first `onset_m` of travel ([`progressive`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthStops {
    /// Shortest length before the bump stop engages, m.
    pub min_length_m: f64,
    /// Longest length before the rebound stop engages, m.
    pub max_length_m: f64,
    /// Rate of either stop once fully engaged, N/m.
    pub rate_n_per_m: f64,
    /// Travel over which a stop's rate rises from zero to `rate_n_per_m`,
    /// m; `0` for a kinked stop.
    pub onset_m: f64,
}

/// A force element acting along the line between a point of one body and a
/// point of another (a coil-over spring, a damper, a stop): with `L` the
/// distance between the points and `L̇` its rate, the force pushing the
/// points apart is
/// `f = k (L₀ − L) − c L̇ + s(L_min − L) − s(L − L_max)`, with `s` the
/// progressive stop force of [`LengthStops`] (zero for a negative
/// argument; `k_s d` beyond its onset, less its first `k_s δ/2`).
#[derive(Debug, Clone, PartialEq)]
pub struct LineElement {
    /// Name, for messages and outputs.
    pub name: String,
    /// The two bodies (linkage body names; the ground name for the vehicle
    /// body).
    pub bodies: [String; 2],
    /// The two points at the design position, m.
    pub points_m: [Point3<f64>; 2],
    /// Rate `k`, N/m (≥ 0).
    pub stiffness_n_per_m: f64,
    /// Free length `L₀`, m: the length at which the spring force is zero
    /// (a spring holding a load at the design position is longer than the
    /// design length by `preload / k`).
    pub free_length_m: f64,
    /// Viscous coefficient `c`, N·s/m (≥ 0).
    pub damping_n_s_per_m: f64,
    /// End stops, if any.
    pub stops: Option<LengthStops>,
}

impl LineElement {
    /// Distance between the points at the design position, m.
    pub fn design_length_m(&self) -> f64 {
        (self.points_m[1] - self.points_m[0]).norm()
    }

    /// The force pushing the points apart at length `l` and rate `l_dot`
    /// (N), and the potential energy stored in the spring and stops (J).
    pub fn force(&self, l: f64, l_dot: f64) -> (f64, f64) {
        let k = self.stiffness_n_per_m;
        let stretch = l - self.free_length_m;
        let mut f = -k * stretch - self.damping_n_s_per_m * l_dot;
        let mut v = 0.5 * k * stretch * stretch;
        if let Some(s) = &self.stops {
            if l < s.min_length_m {
                let (fs, vs, _) = progressive(s.min_length_m - l, s.rate_n_per_m, s.onset_m);
                f += fs;
                v += vs;
            }
            if l > s.max_length_m {
                let (fs, vs, _) = progressive(l - s.max_length_m, s.rate_n_per_m, s.onset_m);
                f -= fs;
                v += vs;
            }
        }
        (f, v)
    }
}

/// An applied load.
#[derive(Debug, Clone, PartialEq)]
pub enum Load {
    /// A torque about a joint's axis (turning with the joint's first body),
    /// acting on the joint's second body and reacted on its first, N·m; for
    /// the steering joint, a rider's steer torque (positive turning left).
    JointTorque {
        /// Joint name.
        joint: String,
        /// Torque, N·m.
        torque_nm: f64,
    },
    /// A torque about a wheel's spin axis, acting on the wheel and reacted
    /// on its carrier (drive positive forward, brake negative), N·m.
    WheelTorque {
        /// Wheel name.
        wheel: String,
        /// Torque, N·m.
        torque_nm: f64,
    },
}

/// Named indices of the first six generalised coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coord {
    /// Body x, m.
    X = 0,
    /// Body y, m.
    Y = 1,
    /// Body z, m.
    Z = 2,
    /// Yaw ψ, rad.
    Yaw = 3,
    /// Roll φ, rad.
    Roll = 4,
    /// Pitch θ, rad.
    Pitch = 5,
}

/// Step sizes of the numerical derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steps {
    /// Step of the fourth-order central difference of the partial
    /// velocities (rad or m). Default 1e-3 (see docs/dynamics.md for the
    /// step study).
    pub partials: f64,
    /// Step of the linearisation's fourth-order central difference (rad or
    /// m). Default 1e-3.
    pub linearisation: f64,
    /// Step of the second-order central difference along `q̇` used by the
    /// time integration with rolling contact ([`Model::kane_directional`];
    /// on tires `Ẇu` is in closed form), rad or m. Default
    /// 1e-4: truncation `h²/6 ∂³W` ≈ 2e-9 relative, pose round-off
    /// 1e-13/h ≈ 1e-9.
    pub directional: f64,
}

impl Default for Steps {
    fn default() -> Self {
        Steps {
            partials: 1e-3,
            linearisation: 1e-3,
            directional: 1e-4,
        }
    }
}

#[derive(Debug, Clone)]
struct MassBody {
    carrier: BodyId,
    /// Wheel index for wheels.
    wheel: Option<usize>,
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

#[derive(Debug, Clone)]
struct ElementGeom {
    spec: LineElement,
    bodies: [BodyId; 2],
    /// The points in their bodies' design frames (= design position).
    points: [Vector3<f64>; 2],
}

#[derive(Debug, Clone)]
struct WheelGeom {
    carrier: BodyId,
    center: Vector3<f64>,
    axis: Vector3<f64>,
    radius: f64,
    crown: f64,
}

/// A model ready to evaluate.
#[derive(Debug, Clone)]
pub struct Model {
    linkage: Linkage,
    drivers: Vec<Driver>,
    /// The pose-solve plan of the driver structure (made once).
    plan: SolvePlan,
    /// The design pose (the cold start of every pose solve).
    design: Pose,
    bodies: Vec<MassBody>,
    wheels: Vec<WheelGeom>,
    elements: Vec<ElementGeom>,
    /// Tire per wheel (empty: rolling without slip).
    tires: Vec<TireSet>,
    /// Joint stops with the index in `q` of their coordinate.
    stops: Vec<(JointStop, usize)>,
    gravity: f64,
    n_internal: usize,
    /// Per internal coordinate: its joint and whether it is a slide.
    internal_joints: Vec<(String, bool)>,
    dependent_coords: Vec<usize>,
    independent_coords: Vec<usize>,
    dependent_speeds: Vec<usize>,
    independent_speeds: Vec<usize>,
    /// Steps of the numerical derivatives.
    pub steps: Steps,
}

/// `M`, `F` and the coordinate rates `q̇` from one evaluation.
pub(crate) type KaneRates = (DMatrix<f64>, DVector<f64>, DVector<f64>);

/// A wheel placed on the road: its centre (linkage frame), spin axis
/// (global), the lowest point of its crown relative to the centre (global)
/// and that point's height, m.
struct WheelPlacement {
    centre: Vector3<f64>,
    axis: Vector3<f64>,
    lowest: Vector3<f64>,
    height: f64,
}

/// A solved linkage pose: the pose, its drivers, the chord factors left and
/// the driven Jacobian's factor when asked for.
type LinkagePose = (Pose, PoseInput, SolveCache, Option<PlanFactor>);

/// Step counts of [`Model::walk_out`], tried in turn.
const WALK_OUT_STEPS: [usize; 3] = [4, 16, 64];
/// An internal coordinate further than this from design (rad, or m for a
/// slide) makes [`Model::linkage_pose`] without a warm start walk out from
/// the design pose at once: Newton from the design pose can land on
/// another assembly of the same drivers there (session 13: the research
/// trike's linearisation about a turn at 47° of arm rotation found a
/// spurious ±38 800 1/s pair, and its steady turns stalled near 0.7 g).
const WALK_OUT_FROM_RAD: f64 = 0.5;
/// Largest rotation of a body in one step of the walk, rad: a step that
/// turns a body further has jumped to another assembly, and the walk is
/// refined (the drivers move at most about 0.4 rad per step).
const WALK_OUT_JUMP_RAD: f64 = 0.6;

/// Kinematics with the partial velocities `W_b` (6 × m) and `B` (n × m).
#[derive(Debug, Clone)]
struct Partials {
    kin: Kin,
    w: Vec<DMatrix<f64>>,
    b: DMatrix<f64>,
}

/// Velocity-level kinematics at one configuration.
#[derive(Debug, Clone)]
struct Kin {
    /// Per mass body: global inertia and partial velocities `J` (6 × n).
    inertia: Vec<Matrix3<f64>>,
    com: Vec<Vector3<f64>>,
    jac: Vec<DMatrix<f64>>,
    /// Contact-point velocity rows (3 per wheel) × n.
    contact: DMatrix<f64>,
    /// Lowest-point height per wheel.
    heights: Vec<f64>,
    /// Per wheel: spin axis (global, pointing to the wheel's left).
    wheel_axis: Vec<Vector3<f64>>,
    /// Yaw of the vehicle body.
    yaw: f64,
    /// The internal coordinates at which the kinematics was evaluated.
    q_internal: Vec<f64>,
    /// Per force element: length and length rate per `q̇` (1 × n rows).
    elem_len: Vec<f64>,
    elem_jac: DMatrix<f64>,
    /// Per linkage body and coordinate (body by body, `n` columns each):
    /// the twist column `(v_ref, w)` — the velocity of the linkage body's
    /// point that lies at the vehicle-body origin `p₀`, and the angular
    /// velocity, per unit coordinate rate.
    twist: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Per linkage body: rotation (global).
    rotation: Vec<Matrix3<f64>>,
    /// The linkage pose.
    pose: Pose,
    /// Pose increments per unit of each internal coordinate.
    sens: Vec<DVector<f64>>,
    /// The factorisation of the driven Jacobian behind `sens` (none without
    /// internal coordinates).
    factor: Option<Arc<PlanFactor>>,
    /// The drivers the pose was solved for.
    inp: PoseInput,
    /// The pose solve's chord factors.
    cache: SolveCache,
}

impl Kin {
    /// Column `c` of linkage body `b`'s angular-velocity Jacobian.
    fn omega_column(&self, b: BodyId, c: usize) -> Vector3<f64> {
        let n = self.twist.len() / self.rotation.len().max(1);
        self.twist[b.0 * n + c].1
    }

    /// A warm start for nearby evaluations.
    fn warm(&self) -> Warm {
        Warm {
            pose: self.pose.clone(),
            q_internal: self.q_internal.clone(),
            sens: self.sens.clone(),
            cache: self.cache.clone(),
        }
    }

    /// [`Kin::warm`], consuming the kinematics.
    fn into_warm(self) -> Warm {
        Warm {
            pose: self.pose,
            q_internal: self.q_internal,
            sens: self.sens,
            cache: self.cache,
        }
    }
}

/// What one evaluation of the kinematics leaves for the next nearby one: the
/// linkage pose with its internal coordinates and pose sensitivities (the
/// next pose solve starts from the first-order prediction) and the pose
/// solve's chord factors. A run that passes each evaluation's warm start to
/// the next is still a deterministic function of its own history.
#[derive(Debug, Clone)]
pub struct Warm {
    pose: Pose,
    q_internal: Vec<f64>,
    sens: Vec<DVector<f64>>,
    cache: SolveCache,
}

fn finite(what: &str, x: f64) -> Result<f64, DynamicsError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(DynamicsError::NotFinite {
            what: what.to_string(),
            value: x,
        })
    }
}

/// Greedy column selection: the candidates (in order) that raise the rank of
/// `a`'s selected columns, starting from `start`.
fn pick_columns(a: &DMatrix<f64>, start: &[usize], candidates: &[usize]) -> Vec<usize> {
    let rank = |cols: &[usize]| -> usize {
        if cols.is_empty() {
            return 0;
        }
        let sub = a.select_columns(cols);
        // A matrix that is not finite or does not decompose has no rank to
        // add (bounded: nalgebra's `svd()` never returns on a NaN).
        let Some(svd) = trike_kinematics::solve::svd_bounded(sub, false, false) else {
            return 0;
        };
        let smax = svd.singular_values.max();
        svd.singular_values
            .iter()
            .filter(|s| **s > 1e-9 * smax.max(1e-300))
            .count()
    };
    let mut chosen: Vec<usize> = start.to_vec();
    let mut r = rank(&chosen);
    for &c in candidates {
        if chosen.contains(&c) {
            continue;
        }
        let mut trial = chosen.clone();
        trial.push(c);
        let rt = rank(&trial);
        if rt > r {
            chosen = trial;
            r = rt;
        }
    }
    chosen
}

/// Rotation `R_z(ψ) R_x(φ) R_y(θ)`.
pub fn body_rotation(yaw: f64, roll: f64, pitch: f64) -> Matrix3<f64> {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), pitch);
    (rz * rx * ry).into_inner()
}

impl Model {
    /// Builds a model: reduces the linkage, sums mass properties per body,
    /// chooses dependent coordinates and speeds at the design position.
    pub fn new(spec: &ModelSpec) -> Result<Model, DynamicsError> {
        let linkage = Linkage::new(&spec.linkage)?;
        let gravity = finite("gravity", spec.gravity_mps2)?;
        let mut drivers = Vec::new();
        for c in &spec.coordinates {
            let (name, slide) = match c {
                InternalCoordinate::JointAngle { joint } => (joint, false),
                InternalCoordinate::JointSlide { joint } => (joint, true),
            };
            let j = linkage
                .joint(name)
                .ok_or_else(|| DynamicsError::UnknownJoint(name.clone()))?;
            let kind = linkage.joints[j.0].kind;
            let ok = if slide {
                matches!(kind, JointKind::Prismatic | JointKind::Cylindrical)
            } else {
                matches!(kind, JointKind::Revolute | JointKind::Cylindrical)
            };
            if !ok {
                return Err(DynamicsError::BadCoordinate(name.clone()));
            }
            drivers.push(Driver::at_design(j, slide));
        }
        let unknowns = linkage.unknown_count();
        let equations = linkage.constraint_count() + drivers.len();
        if unknowns != equations {
            return Err(DynamicsError::CoordinateCount {
                unknowns,
                equations,
            });
        }
        // Mass bodies: one per linkage body with mass, then one per wheel.
        let mut bodies: Vec<MassBody> = Vec::new();
        for (bi, name) in linkage.bodies.iter().enumerate() {
            let items: Vec<&BodyMass> = spec.masses.iter().filter(|m| &m.body == name).collect();
            let mut m = 0.0;
            let mut mc = Vector3::zeros();
            for it in &items {
                let mk = finite(&format!("mass of `{}`", it.body), it.mass_kg)?;
                if mk < 0.0 {
                    return Err(DynamicsError::Negative {
                        what: format!("mass on `{}`", it.body),
                        value: mk,
                    });
                }
                m += mk;
                mc += it.com_m.coords * mk;
            }
            if items.is_empty() || m <= 0.0 {
                continue;
            }
            let com = mc / m;
            let mut inertia = Matrix3::zeros();
            for it in &items {
                let d = it.com_m.coords - com;
                inertia += it.inertia_kgm2
                    + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * it.mass_kg;
            }
            bodies.push(MassBody {
                carrier: BodyId(bi),
                wheel: None,
                mass: m,
                com,
                inertia,
            });
        }
        for m in &spec.masses {
            if linkage.body(&m.body).is_none() {
                return Err(DynamicsError::UnknownBody(m.body.clone()));
            }
        }
        let mut wheels = Vec::new();
        for (wi, w) in linkage.wheels.iter().enumerate() {
            let wm = spec
                .wheels
                .iter()
                .find(|x| x.wheel == w.name)
                .ok_or_else(|| DynamicsError::UnknownWheel(w.name.clone()))?;
            let axis = w.spin_axis.normalize();
            wheels.push(WheelGeom {
                carrier: w.body,
                center: w.center.coords,
                axis,
                radius: w.radius_m,
                crown: w.crown_radius_m,
            });
            let (ia, id) = (
                finite("axial inertia", wm.axial_inertia_kgm2)?,
                finite("diametral inertia", wm.diametral_inertia_kgm2)?,
            );
            let mass = finite("wheel mass", wm.mass_kg)?;
            for (what, x) in [
                ("mass", mass),
                ("axial inertia", ia),
                ("diametral inertia", id),
            ] {
                if x < 0.0 {
                    return Err(DynamicsError::Negative {
                        what: format!("{what} of wheel `{}`", w.name),
                        value: x,
                    });
                }
            }
            bodies.push(MassBody {
                carrier: w.body,
                wheel: Some(wi),
                mass,
                com: w.center.coords,
                inertia: Matrix3::identity() * id + axis * axis.transpose() * (ia - id),
            });
        }
        let mut elements = Vec::with_capacity(spec.forces.len());
        for e in &spec.forces {
            let mut ids = [BodyId(0); 2];
            for (id, name) in ids.iter_mut().zip(&e.bodies) {
                *id = linkage
                    .body(name)
                    .ok_or_else(|| DynamicsError::UnknownBody(name.clone()))?;
            }
            let what = |w: &str| format!("{w} of force element `{}`", e.name);
            for (w, x) in [
                ("rate", e.stiffness_n_per_m),
                ("damping", e.damping_n_s_per_m),
                ("free length", e.free_length_m),
            ] {
                if finite(&what(w), x)? < 0.0 {
                    return Err(DynamicsError::Negative {
                        what: what(w),
                        value: x,
                    });
                }
            }
            for p in &e.points_m {
                for c in p.iter() {
                    finite(&what("mount coordinate"), *c)?;
                }
            }
            if let Some(st) = &e.stops {
                for (w, x) in [
                    ("stop rate", st.rate_n_per_m),
                    ("shortest length", st.min_length_m),
                    ("longest length", st.max_length_m),
                ] {
                    if finite(&what(w), x)? < 0.0 {
                        return Err(DynamicsError::Negative {
                            what: what(w),
                            value: x,
                        });
                    }
                }
                if st.min_length_m >= st.max_length_m {
                    return Err(DynamicsError::InvalidOption(format!(
                        "force element `{}`: the bump-stop length {} m is not below the rebound-stop length {} m",
                        e.name, st.min_length_m, st.max_length_m
                    )));
                }
            }
            if e.design_length_m() < 1e-6 {
                return Err(DynamicsError::Singular(format!(
                    "the ends of force element `{}` coincide",
                    e.name
                )));
            }
            elements.push(ElementGeom {
                spec: e.clone(),
                bodies: ids,
                points: [e.points_m[0].coords, e.points_m[1].coords],
            });
        }
        let n_internal = drivers.len();
        let internal_joints = spec
            .coordinates
            .iter()
            .map(|c| match c {
                InternalCoordinate::JointAngle { joint } => (joint.clone(), false),
                InternalCoordinate::JointSlide { joint } => (joint.clone(), true),
            })
            .collect();
        let plan = SolvePlan::new(
            &linkage,
            &PoseInput {
                drivers: drivers.clone(),
            },
            "dynamics",
        )?;
        let design = Pose::design(&linkage);
        let mut model = Model {
            linkage,
            drivers,
            plan,
            design,
            bodies,
            wheels,
            elements,
            tires: Vec::new(),
            stops: Vec::new(),
            gravity,
            n_internal,
            internal_joints,
            dependent_coords: Vec::new(),
            independent_coords: Vec::new(),
            dependent_speeds: Vec::new(),
            independent_speeds: Vec::new(),
            steps: Steps::default(),
        };
        for st in &spec.joint_stops {
            let k = spec
                .coordinates
                .iter()
                .position(|c| match c {
                    InternalCoordinate::JointAngle { joint }
                    | InternalCoordinate::JointSlide { joint } => joint == &st.joint,
                })
                .ok_or_else(|| {
                    DynamicsError::InvalidOption(format!(
                        "joint stop on `{}`: the joint carries no internal coordinate of the model",
                        st.joint
                    ))
                })?;
            for (w, x) in [("rate", st.rate), ("damping", st.damping)] {
                if finite(&format!("stop {w} on `{}`", st.joint), x)? < 0.0 {
                    return Err(DynamicsError::Negative {
                        what: format!("stop {w} on `{}`", st.joint),
                        value: x,
                    });
                }
            }
            if finite("stop limit", st.min)? > finite("stop limit", st.max)? {
                return Err(DynamicsError::InvalidOption(format!(
                    "joint stop on `{}`: min {} is above max {}",
                    st.joint, st.min, st.max
                )));
            }
            model.stops.push((st.clone(), 6 + k));
        }
        if !spec.tires.is_empty() {
            // Tires: no contact constraints; every coordinate rate is a
            // speed, x and y as the body's forward and leftward velocity.
            let mut tires = Vec::with_capacity(model.linkage.wheels.len());
            for w in &model.linkage.wheels {
                let t = spec
                    .tires
                    .iter()
                    .find(|t| t.wheel == w.name)
                    .ok_or_else(|| DynamicsError::InvalidOption(format!("wheel `{}` has no tire (give every wheel a tire, or none for rolling without slip)", w.name)))?;
                tires.push(t.tire.clone());
            }
            for t in &spec.tires {
                if model.linkage.wheels.iter().all(|w| w.name != t.wheel) {
                    return Err(DynamicsError::UnknownWheel(t.wheel.clone()));
                }
            }
            model.tires = tires;
            let n = model.n_coords();
            let mut indep = vec![
                Coord::Z as usize,
                Coord::Roll as usize,
                Coord::Pitch as usize,
            ];
            indep.extend(6..6 + n_internal);
            model.independent_coords = indep;
            model.independent_speeds = (0..n).collect();
            return Ok(model);
        }
        let q0 = DVector::zeros(model.n_coords());
        let kin = model.kin(&q0)?;
        let nw = model.wheels.len();
        let n = model.n_coords();
        // Holonomic: the vertical contact rows.
        let hz = DMatrix::from_fn(nw, n, |i, j| kin.contact[(3 * i + 2, j)]);
        let internal: Vec<usize> = (6..6 + n_internal).collect();
        let mut cand = vec![Coord::Z as usize, Coord::Pitch as usize];
        cand.extend(internal.iter().rev());
        cand.push(Coord::Roll as usize);
        let dep = pick_columns(&hz, &[], &cand);
        let mut indep: Vec<usize> = vec![Coord::Roll as usize];
        indep.extend(&internal);
        indep.retain(|c| !dep.contains(c));
        // Speeds.
        let mut cand = vec![Coord::X as usize, Coord::Y as usize, Coord::Yaw as usize];
        cand.extend(6 + n_internal..n);
        let dep_speeds = pick_columns(&kin.contact, &dep, &cand);
        let indep_speeds: Vec<usize> = (0..n).filter(|j| !dep_speeds.contains(j)).collect();
        if indep.iter().any(|c| dep_speeds.contains(c)) {
            return Err(DynamicsError::Singular(
                "a roll or internal rate is fixed by the contact constraints".into(),
            ));
        }
        model.dependent_coords = dep;
        model.independent_coords = indep;
        model.dependent_speeds = dep_speeds;
        model.independent_speeds = indep_speeds;
        Ok(model)
    }

    /// Number of generalised coordinates.
    pub fn n_coords(&self) -> usize {
        6 + self.n_internal + self.wheels.len()
    }

    /// Number of independent speeds.
    pub fn n_speeds(&self) -> usize {
        self.independent_speeds.len()
    }

    /// Whether the wheels have tires (else they roll without slip).
    pub fn has_tires(&self) -> bool {
        !self.tires.is_empty()
    }

    /// Number of auxiliary states: the lagged longitudinal and side slips
    /// of each tire (`[κ₁, tan α₁, κ₂, …]`), none for rolling contact.
    pub fn n_aux(&self) -> usize {
        2 * self.tires.len()
    }

    /// The joint stops (not bushings) engaged at `q`: joint name,
    /// coordinate, and the limit it is beyond (rad or m).
    pub fn engaged_stops(&self, q: &DVector<f64>) -> Vec<(String, f64, f64)> {
        self.stops_reached(q, 0.0)
    }

    /// The joint stops (not bushings) reached at `q`: engaged, or within
    /// `tol` (rad or m) of their limit; joint name, coordinate, and the
    /// limit (rad or m).
    pub fn stops_reached(&self, q: &DVector<f64>, tol: f64) -> Vec<(String, f64, f64)> {
        self.stops
            .iter()
            .filter(|(st, _)| st.min < st.max)
            .filter_map(|(st, c)| {
                let x = *q.get(*c)?;
                if x > st.max - tol {
                    Some((st.joint.clone(), x, st.max))
                } else if x < st.min + tol {
                    Some((st.joint.clone(), x, st.min))
                } else {
                    None
                }
            })
            .collect()
    }

    /// The joint of internal coordinate `k` and whether the coordinate is
    /// its slide (m) rather than its angle (rad); `None` out of range.
    pub fn internal_joint(&self, k: usize) -> Option<(&str, bool)> {
        self.internal_joints
            .get(k)
            .map(|(j, slide)| (j.as_str(), *slide))
    }

    /// Name of coordinate `q`: `x`, `y`, `z`, `yaw`, `roll`, `pitch`, the
    /// joint of an internal coordinate, or `spin <wheel>` (as
    /// [`crate::analysis::coordinate_name`] names them from the spec).
    pub fn coordinate_label(&self, q: usize) -> String {
        if let Some(n) = BODY_COORDINATES.get(q) {
            return (*n).to_string();
        }
        let k = q - BODY_COORDINATES.len();
        if let Some((j, _)) = self.internal_joint(k) {
            return j.to_string();
        }
        self.linkage
            .wheels
            .get(k - self.n_internal)
            .map_or_else(|| format!("q{q}"), |w| format!("spin {}", w.name))
    }

    /// Number of internal coordinates (the linkage's joint coordinates).
    pub fn n_internal(&self) -> usize {
        self.n_internal
    }

    /// Number of wheels.
    pub fn n_wheels(&self) -> usize {
        self.wheels.len()
    }

    /// Index of the wheel called `name`.
    pub fn wheel_index(&self, name: &str) -> Option<usize> {
        self.linkage.wheels.iter().position(|w| w.name == name)
    }

    /// Radius of wheel `wi`, m.
    pub fn wheel_radius(&self, wi: usize) -> f64 {
        self.wheels[wi].radius
    }

    /// Design-position centre of wheel `wi` in the body frame, m (`None`
    /// for an index out of range).
    pub fn wheel_design_center(&self, wi: usize) -> Option<nalgebra::Vector3<f64>> {
        self.wheels.get(wi).map(|w| w.center)
    }

    /// Wheel names in model order.
    pub fn wheel_names(&self) -> Vec<String> {
        self.linkage.wheels.iter().map(|w| w.name.clone()).collect()
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// The vehicle's longitudinal inertia with every wheel rolling:
    /// `m + Σ I_axial / r²`, kg.
    pub fn longitudinal_inertia_kg(&self) -> f64 {
        let spin: f64 = self
            .bodies
            .iter()
            .filter_map(|b| {
                let w = &self.wheels[b.wheel?];
                Some(w.axis.dot(&(b.inertia * w.axis)) / (w.radius * w.radius))
            })
            .sum();
        self.total_mass() + spin
    }

    /// The speed a speedometer shows, m/s: on tires the forward velocity of
    /// the body's reference point along the heading (the speed `u[0]`, no
    /// evaluation needed); with rolling contact [`Model::forward_speed`]
    /// (the last wheel's centre along the heading).
    pub fn heading_speed(&self, q: &DVector<f64>, u: &DVector<f64>) -> Result<f64, DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        if self.has_tires() {
            return u.get(Coord::X as usize).copied().ok_or_else(|| {
                DynamicsError::InvalidOption(format!(
                    "{} speeds given, the model has {}",
                    u.len(),
                    self.n_speeds()
                ))
            });
        }
        self.forward_speed(q, u)
    }

    /// Gravity, m/s².
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// Coordinates fixed by the holonomic contact constraints.
    pub fn dependent_coords(&self) -> &[usize] {
        &self.dependent_coords
    }

    /// Non-ignorable independent coordinates (roll and the free internal
    /// coordinates); their rates are independent speeds.
    pub fn independent_coords(&self) -> &[usize] {
        &self.independent_coords
    }

    /// Which coordinate rates are the independent speeds `u`.
    pub fn independent_speeds(&self) -> &[usize] {
        &self.independent_speeds
    }

    /// Index of internal coordinate `k` in `q`.
    pub fn internal(&self, k: usize) -> usize {
        6 + k
    }

    /// Index of wheel `k`'s spin angle in `q`.
    pub fn spin(&self, k: usize) -> usize {
        6 + self.n_internal + k
    }

    /// Coordinates on which the partial velocities depend through a
    /// numerical derivative: roll, pitch and the internal coordinates. Not
    /// x, y, z (the road is flat and uniform: `W` does not depend on them),
    /// not the spin angles (axisymmetric wheels), and not yaw, whose
    /// derivative is analytic: `W(ψ + s) = R_z(s) W(ψ)` block by block.
    fn active_coords(&self) -> std::ops::Range<usize> {
        Coord::Roll as usize..6 + self.n_internal
    }

    /// A state vector's length against the model's.
    fn check_len(
        &self,
        what: &'static str,
        x: &DVector<f64>,
        expected: usize,
    ) -> Result<(), DynamicsError> {
        if x.len() == expected {
            Ok(())
        } else {
            Err(DynamicsError::WrongLength {
                what,
                got: x.len(),
                expected,
            })
        }
    }

    /// The linkage pose at `q`: Newton (chord steps on `warm`'s factors)
    /// from `warm`'s pose moved to first order along its sensitivities, or
    /// from the design pose when `None` — walked out from it in steps
    /// ([`Model::walk_out`]) when an internal coordinate is more than
    /// [`WALK_OUT_FROM_RAD`] from design or Newton from the design pose
    /// fails. Returns the factors it ends with and, with `factored`, the
    /// driven Jacobian's factor at the pose ([`solve_factored`]).
    fn linkage_pose(
        &self,
        q: &DVector<f64>,
        warm: Option<&Warm>,
        factored: bool,
    ) -> Result<LinkagePose, DynamicsError> {
        self.check_len("the coordinates q", q, self.n_coords())?;
        let inp = self.pose_input(q, 1.0);
        let (start, mut cache) = match warm {
            Some(w) => {
                let mut d = DVector::zeros(self.linkage.unknown_count());
                let mut moved = false;
                if w.sens.len() == self.n_internal && w.q_internal.len() == self.n_internal {
                    for (k, sk) in w.sens.iter().enumerate() {
                        let dq = q[6 + k] - w.q_internal[k];
                        if dq != 0.0 && sk.len() == d.len() {
                            d.axpy(dq, sk, 1.0);
                            moved = true;
                        }
                    }
                }
                let start = if moved {
                    displaced(&w.pose, &d, 1.0)
                } else {
                    w.pose.clone()
                };
                (start, w.cache.clone())
            }
            None => (self.design.clone(), SolveCache::default()),
        };
        let far =
            warm.is_none() && (0..self.n_internal).any(|k| q[6 + k].abs() > WALK_OUT_FROM_RAD);
        if far {
            // No direct Newton from the design pose as a last resort: where
            // the walk fails even in 64 steps, the linkage does not assemble
            // on the vehicle's branch, and Newton from the design could only
            // land on another assembly (the reason for walking).
            return self.walk_out(q, factored).map_err(DynamicsError::Solve);
        }
        match self.solve_linkage(&mut cache, &inp, &start, factored, std::f64::consts::PI) {
            Ok((pose, factor)) => Ok((pose, inp, cache, factor)),
            Err(_) if warm.is_none() && self.n_internal > 0 => {
                self.walk_out(q, factored).map_err(DynamicsError::Solve)
            }
            Err(e) => Err(DynamicsError::Solve(e)),
        }
    }

    /// The linkage's drivers at `fraction` of the internal coordinates of
    /// `q` (1: at `q`; 0: the design pose).
    fn pose_input(&self, q: &DVector<f64>, fraction: f64) -> PoseInput {
        let drivers = self
            .drivers
            .iter()
            .enumerate()
            .map(|(k, d)| match d {
                Driver::JointAngle { joint, .. } => Driver::JointAngle {
                    joint: *joint,
                    angle_rad: fraction * q[6 + k],
                },
                Driver::JointSlide { joint, .. } => Driver::JointSlide {
                    joint: *joint,
                    travel_m: fraction * q[6 + k],
                },
                other => other.clone(),
            })
            .collect();
        PoseInput { drivers }
    }

    /// One Newton solve of the linkage from `start`, factored or not; a
    /// body turning more than `max_jump_rad` from `start` is another
    /// assembly branch (an error).
    fn solve_linkage(
        &self,
        cache: &mut SolveCache,
        inp: &PoseInput,
        start: &Pose,
        factored: bool,
        max_jump_rad: f64,
    ) -> Result<(Pose, Option<PlanFactor>), trike_kinematics::solve::SolveError> {
        let params = SolverParams {
            tolerance: 1e-13,
            max_iterations: 60,
            max_branch_jump_rad: max_jump_rad,
            singular_ratio: 1e-12,
        };
        let (l, plan, label) = (&self.linkage, &self.plan, "dynamics");
        if factored {
            let (s, f) = solve_factored(l, plan, cache, inp, start, &params, label)?;
            Ok((s.pose, Some(f)))
        } else {
            Ok((
                solve_cached(l, plan, cache, inp, start, &params, label)?.pose,
                None,
            ))
        }
    }

    /// The linkage pose at `q` reached from the design pose in steps: the
    /// internal coordinates move from design to `q` in [`WALK_OUT_STEPS`]
    /// equal steps (each solve starting from the last pose), and in four
    /// times as many when a step fails or turns a body more than
    /// [`WALK_OUT_JUMP_RAD`]. A pose far from design that
    /// Newton does not reach in one solve is found on the branch of poses
    /// that joins it to the design — the branch the vehicle moves along —
    /// rather than on another assembly of the same drivers. The last
    /// failure when every subdivision fails (the linkage does not
    /// assemble there).
    fn walk_out(
        &self,
        q: &DVector<f64>,
        factored: bool,
    ) -> Result<LinkagePose, trike_kinematics::solve::SolveError> {
        let mut failure = None;
        'refine: for steps in WALK_OUT_STEPS {
            let mut pose = self.design.clone();
            let mut cache = SolveCache::default();
            for i in 1..=steps {
                let inp = self.pose_input(q, i as f64 / steps as f64);
                let last = i == steps;
                match self.solve_linkage(
                    &mut cache,
                    &inp,
                    &pose,
                    factored && last,
                    WALK_OUT_JUMP_RAD,
                ) {
                    Ok((p, factor)) if last => return Ok((p, inp, cache, factor)),
                    Ok((p, _)) => pose = p,
                    Err(e) => {
                        failure = Some(e);
                        continue 'refine;
                    }
                }
            }
        }
        Err(
            failure.unwrap_or_else(|| trike_kinematics::solve::SolveError::NotConverged {
                pose: "dynamics".into(),
                iterations: 0,
                residual: f64::NAN,
                worst: "the walk from the design pose".into(),
            }),
        )
    }

    /// Velocity-level kinematics at `q` (linkage solved from the design
    /// pose).
    fn kin(&self, q: &DVector<f64>) -> Result<Kin, DynamicsError> {
        self.kin_from(q, None)
    }

    /// Velocity-level kinematics at `q`: the linkage pose solved from `warm`
    /// (the design pose when `None`), then the driven
    /// Jacobian factorised along the solve plan's block structure
    /// ([`SolvePlan::factor`]); the pose sensitivities (one column per
    /// internal coordinate) come from that factor, which the
    /// velocity-product accelerations ([`Model::velocity_products`]) reuse.
    fn kin_from(&self, q: &DVector<f64>, warm: Option<&Warm>) -> Result<Kin, DynamicsError> {
        let n = self.n_coords();
        let (pose, inp, cache, factor) = self.linkage_pose(q, warm, self.n_internal > 0)?;
        let (sens, factor): (Vec<DVector<f64>>, _) = match factor {
            None => (Vec::new(), None),
            Some(f) => {
                let x = f.sensitivities().ok_or_else(|| {
                    DynamicsError::Singular("linkage sensitivity (the driven Jacobian)".into())
                })?;
                let big = x.amax();
                if !big.is_finite() || big > 1e12 {
                    return Err(DynamicsError::Singular(
                        "linkage sensitivity (the driven Jacobian is singular)".into(),
                    ));
                }
                (
                    x.column_iter().map(|c| c.into_owned()).collect(),
                    Some(Arc::new(f)),
                )
            }
        };
        let (yaw, roll, pitch) = (q[3], q[4], q[5]);
        let r0 = body_rotation(yaw, roll, pitch);
        let p0 = Vector3::new(q[0], q[1], q[2]);
        let rz = body_rotation(yaw, 0.0, 0.0);
        let rzx = body_rotation(yaw, roll, 0.0);
        let e_rot = [Vector3::z(), rz * Vector3::x(), rzx * Vector3::y()];
        // Twist Jacobian of every linkage body, column by column: the
        // angular velocity `w` and the velocity `v_ref` of the body point
        // at the body origin `p₀`, so that a point at offset `y = R₀ x`
        // from `p₀` moves at `v_ref + w × y`. Translations: `v_ref = e_i`;
        // frame rotations: `w = e_c`; internal coordinate k:
        // `w = R₀ δθ_k`, `v_ref = R₀ (δt_k − δθ_k × t)`.
        let nb = self.linkage.bodies.len();
        let mut twist = vec![(Vector3::zeros(), Vector3::zeros()); nb * n];
        for b in 0..nb {
            let tb = &mut twist[b * n..(b + 1) * n];
            for (i, col) in tb.iter_mut().take(3).enumerate() {
                col.0[i] = 1.0;
            }
            for (c, e) in e_rot.iter().enumerate() {
                tb[3 + c].1 = *e;
            }
            if b != 0 {
                let t = pose.bodies[b].translation;
                let o = 6 * (b - 1);
                for (k, sk) in sens.iter().enumerate() {
                    let dt = Vector3::new(sk[o], sk[o + 1], sk[o + 2]);
                    let dth = Vector3::new(sk[o + 3], sk[o + 4], sk[o + 5]);
                    tb[6 + k] = (r0 * (dt - dth.cross(&t)), r0 * dth);
                }
            }
        }
        let body_twist = |b: BodyId| &twist[b.0 * n..(b.0 + 1) * n];
        let rotation = pose.bodies.iter().map(|bp| r0 * bp.rotation).collect();
        let mut inertia = Vec::with_capacity(self.bodies.len());
        let mut com = Vec::with_capacity(self.bodies.len());
        let mut jac = Vec::with_capacity(self.bodies.len());
        for mb in &self.bodies {
            let bp = pose.body(mb.carrier);
            let rg = r0 * bp.rotation;
            let x_rel = bp.rotation * mb.com + bp.translation;
            let y = r0 * x_rel;
            let mut j = DMatrix::zeros(6, n);
            for (c, (v_ref, w)) in body_twist(mb.carrier).iter().enumerate() {
                let v = v_ref + w.cross(&y);
                for i in 0..3 {
                    j[(i, c)] = v[i];
                    j[(3 + i, c)] = w[i];
                }
            }
            if let Some(wi) = mb.wheel {
                let a = rg * self.wheels[wi].axis;
                let c = self.spin(wi);
                for i in 0..3 {
                    j[(3 + i, c)] = a[i];
                }
            }
            jac.push(j);
            inertia.push(rg * mb.inertia * rg.transpose());
            com.push(y + p0);
        }
        let nw = self.wheels.len();
        let mut contact = DMatrix::zeros(3 * nw, n);
        let mut heights = Vec::with_capacity(nw);
        let mut wheel_axis = Vec::with_capacity(nw);
        for (wi, wg) in self.wheels.iter().enumerate() {
            let WheelPlacement {
                centre: x_rel,
                axis: a,
                lowest: rel,
                height,
            } = self.wheel_placement(wi, &pose, &r0, &p0)?;
            heights.push(height);
            wheel_axis.push(left_axis(a, yaw));
            // The contact point moves with the carrier and the spin.
            let y = r0 * x_rel + rel;
            let sc = self.spin(wi);
            for (c, (v_ref, w)) in body_twist(wg.carrier).iter().enumerate() {
                let vp = v_ref + w.cross(&y);
                for i in 0..3 {
                    contact[(3 * wi + i, c)] = vp[i];
                }
            }
            let vs = a.cross(&rel);
            for i in 0..3 {
                contact[(3 * wi + i, sc)] += vs[i];
            }
        }
        let mut elem_len = Vec::with_capacity(self.elements.len());
        let mut elem_jac = DMatrix::zeros(self.elements.len(), n);
        for (ei, e) in self.elements.iter().enumerate() {
            let mut ys = [Vector3::zeros(); 2];
            for (y, (b, pt)) in ys.iter_mut().zip(e.bodies.iter().zip(&e.points)) {
                let bp = pose.body(*b);
                *y = r0 * (bp.rotation * pt + bp.translation);
            }
            let d = ys[1] - ys[0];
            let l = d.norm();
            if l < 1e-9 {
                return Err(DynamicsError::Singular(format!(
                    "the ends of force element `{}` coincide",
                    e.spec.name
                )));
            }
            let dir = d / l;
            let (t0, t1) = (body_twist(e.bodies[0]), body_twist(e.bodies[1]));
            for c in 0..n {
                let v0 = t0[c].0 + t0[c].1.cross(&ys[0]);
                let v1 = t1[c].0 + t1[c].1.cross(&ys[1]);
                elem_jac[(ei, c)] = dir.dot(&(v1 - v0));
            }
            elem_len.push(l);
        }
        Ok(Kin {
            inertia,
            com,
            jac,
            contact,
            heights,
            wheel_axis,
            yaw,
            q_internal: (0..self.n_internal).map(|k| q[6 + k]).collect(),
            elem_len,
            elem_jac,
            sens,
            factor,
            inp,
            cache,
            twist,
            rotation,
            pose,
        })
    }

    /// The velocity-product accelerations `Ẇ u` of every mass body on tires
    /// (`[a; α]`: centre of mass and angular, global), in closed form from
    /// the coordinate rates `q̇ = B u`: the linkage's pose accelerations
    /// `σ = −J⁻¹ γ` ([`SolvePlan::velocity_terms`], factor of `kin`), carried through
    /// the body frame's rotation (`R_z(ψ) R_x(φ) R_y(θ)`) and the heading
    /// rotation of the x–y speeds. With `u̇ = 0`, a point `x` of a linkage
    /// body (offset `y = R₀ x` from the body origin) accelerates at
    /// `ψ̇ e_z × ṗ₀ + Ω̇ × y + Ω × (Ω × y) + 2 Ω × R₀ ẋ + R₀ ẍ`, with `Ω` the
    /// frame's angular velocity, `Ω̇ = φ̇ ψ̇ e_z × e₁ + θ̇ (ψ̇ e_z + φ̇ e₁) × e₂`
    /// its velocity-product rate and `ẍ = σ_t + σ_ω × r + ω × (ω × r)`;
    /// bodies turn at `Ω̇ + Ω × R₀ ω + R₀ σ_ω`, wheels also at
    /// `ϕ̇ (Ω + R₀ ω) × a` from their spin about the carried axis `a`.
    fn velocity_products(
        &self,
        kin: &Kin,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> Result<Vec<[Vector3<f64>; 2]>, DynamicsError> {
        let nu = self.linkage.unknown_count();
        let mut twist = DVector::zeros(nu);
        for (k, sk) in kin.sens.iter().enumerate() {
            if sk.len() == nu {
                twist.axpy(qd[6 + k], sk, 1.0);
            }
        }
        let sigma = match &kin.factor {
            Some(f) => {
                let gamma = self
                    .plan
                    .velocity_terms(&self.linkage, &kin.inp, &kin.pose, &twist);
                if gamma.len() != f.equations() {
                    return Err(DynamicsError::InvalidOption(
                        "the linkage drivers do not fit the model's solve plan".into(),
                    ));
                }
                let rhs = DMatrix::from_iterator(gamma.len(), 1, gamma.iter().map(|g| -g));
                f.solve(&rhs)
                    .map(|x| x.column(0).into_owned())
                    .ok_or_else(|| {
                        DynamicsError::Singular(
                            "linkage accelerations (the driven Jacobian)".into(),
                        )
                    })?
            }
            None => DVector::zeros(nu),
        };
        let body_vec = |v: &DVector<f64>, b: BodyId, at: usize| {
            if b.0 == 0 {
                Vector3::zeros()
            } else {
                let o = 6 * (b.0 - 1) + at;
                Vector3::new(v[o], v[o + 1], v[o + 2])
            }
        };
        let (yaw, roll, pitch) = (q[3], q[4], q[5]);
        let r0 = body_rotation(yaw, roll, pitch);
        let ez = Vector3::z();
        let e1 = body_rotation(yaw, 0.0, 0.0) * Vector3::x();
        let e2 = body_rotation(yaw, roll, 0.0) * Vector3::y();
        let (yaw_rate, roll_rate, pitch_rate) = (qd[3], qd[4], qd[5]);
        let omega0 = ez * yaw_rate + e1 * roll_rate + e2 * pitch_rate;
        let omega0_dot = ez.cross(&e1) * (roll_rate * yaw_rate)
            + (ez * yaw_rate + e1 * roll_rate).cross(&e2) * pitch_rate;
        let p0_dd = ez.cross(&Vector3::new(qd[0], qd[1], qd[2])) * yaw_rate;
        Ok(self
            .bodies
            .iter()
            .map(|mb| {
                let bp = kin.pose.body(mb.carrier);
                let r = bp.rotation * mb.com;
                let y = r0 * (r + bp.translation);
                let (tv, tw) = (
                    body_vec(&twist, mb.carrier, 0),
                    body_vec(&twist, mb.carrier, 3),
                );
                let (sv, sw) = (
                    body_vec(&sigma, mb.carrier, 0),
                    body_vec(&sigma, mb.carrier, 3),
                );
                let xd = tv + tw.cross(&r);
                let xdd = sv + sw.cross(&r) + tw.cross(&tw.cross(&r));
                let acc = p0_dd
                    + omega0_dot.cross(&y)
                    + omega0.cross(&omega0.cross(&y))
                    + omega0.cross(&(r0 * xd)) * 2.0
                    + r0 * xdd;
                let wb = r0 * tw;
                let mut alpha = omega0_dot + omega0.cross(&wb) + r0 * sw;
                if let Some(wi) = mb.wheel {
                    let a = r0 * bp.rotation * self.wheels[wi].axis;
                    alpha += (omega0 + wb).cross(&a) * qd[self.spin(wi)];
                }
                [acc, alpha]
            })
            .collect())
    }

    /// Wheel `wi` at a linkage pose and body placement `(R₀, p₀)`: its
    /// centre in the linkage frame, its spin axis (global), the lowest point
    /// of its toroidal crown relative to the centre (global) and that
    /// point's height.
    fn wheel_placement(
        &self,
        wi: usize,
        pose: &Pose,
        r0: &Matrix3<f64>,
        p0: &Vector3<f64>,
    ) -> Result<WheelPlacement, DynamicsError> {
        let wg = &self.wheels[wi];
        let bp = pose.body(wg.carrier);
        let x_rel = bp.rotation * wg.center + bp.translation;
        let c = r0 * x_rel + p0;
        let a = r0 * bp.rotation * wg.axis;
        let down = -Vector3::z();
        let inpl = down - a * down.dot(&a);
        let len = inpl.norm();
        if len < 1e-9 {
            return Err(DynamicsError::Singular(format!(
                "wheel {wi} lies flat on the road"
            )));
        }
        let rel = inpl / len * (wg.radius - wg.crown) + down * wg.crown;
        Ok(WheelPlacement {
            centre: x_rel,
            axis: a,
            lowest: rel,
            height: c.z + rel.z,
        })
    }

    /// Energy, forward speed and the tires' steer angles (as
    /// [`WheelState::steer_rad`]) without the partial velocities:
    /// the pose, its factor and one twist `J⁻¹ E q̇_internal` give every
    /// body's velocity (`ṗ₀ + Ω × R₀ x + R₀ ẋ`) and angular velocity.
    fn energy_and_speed_on_tires(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        warm: Option<&Warm>,
    ) -> Result<(f64, f64, f64, Vec<f64>), DynamicsError> {
        let (pose, _, _, factor) = self.linkage_pose(q, warm, self.n_internal > 0)?;
        let (yaw, roll, pitch) = (q[3], q[4], q[5]);
        let (sy, cy) = yaw.sin_cos();
        let p0 = Vector3::new(q[0], q[1], q[2]);
        let p0_dot = Vector3::new(cy * u[0] - sy * u[1], sy * u[0] + cy * u[1], u[2]);
        let r0 = body_rotation(yaw, roll, pitch);
        let e1 = body_rotation(yaw, 0.0, 0.0) * Vector3::x();
        let e2 = body_rotation(yaw, roll, 0.0) * Vector3::y();
        let omega0 = Vector3::z() * u[3] + e1 * u[4] + e2 * u[5];
        let twist = match &factor {
            Some(f) => {
                let rates: Vec<f64> = (0..self.n_internal).map(|k| u[6 + k]).collect();
                f.twist(&rates)
                    .filter(|t| {
                        t.iter().all(|x| x.is_finite()) && t.amax() <= 1e12 * (1.0 + u.amax())
                    })
                    .ok_or_else(|| {
                        DynamicsError::Singular(
                            "linkage twist (the driven Jacobian is singular)".into(),
                        )
                    })?
            }
            None => DVector::zeros(self.linkage.unknown_count()),
        };
        let body_twist = |b: BodyId| {
            if b.0 == 0 {
                (Vector3::zeros(), Vector3::zeros())
            } else {
                let o = 6 * (b.0 - 1);
                (
                    Vector3::new(twist[o], twist[o + 1], twist[o + 2]),
                    Vector3::new(twist[o + 3], twist[o + 4], twist[o + 5]),
                )
            }
        };
        let fwd = self.forward_body()?;
        let heading = Vector3::new(cy, sy, 0.0);
        let (mut t, mut v, mut speed) = (0.0, 0.0, 0.0);
        for (bi, mb) in self.bodies.iter().enumerate() {
            let bp = pose.body(mb.carrier);
            let r = bp.rotation * mb.com;
            let y = r0 * (r + bp.translation);
            let (tv, tw) = body_twist(mb.carrier);
            let vel = p0_dot + omega0.cross(&y) + r0 * (tv + tw.cross(&r));
            let mut om = omega0 + r0 * tw;
            let rg = r0 * bp.rotation;
            if let Some(wi) = mb.wheel {
                om += rg * self.wheels[wi].axis * u[self.spin(wi)];
            }
            if bi == fwd {
                speed = vel.dot(&heading);
            }
            let inertia = rg * mb.inertia * rg.transpose();
            t += 0.5 * mb.mass * vel.norm_squared() + 0.5 * om.dot(&(inertia * om));
            v += mb.mass * self.gravity * (y.z + p0.z);
        }
        for e in &self.elements {
            let mut xs = [Vector3::zeros(); 2];
            for (x, (b, pt)) in xs.iter_mut().zip(e.bodies.iter().zip(&e.points)) {
                let bp = pose.body(*b);
                *x = r0 * (bp.rotation * pt + bp.translation);
            }
            v += e.spec.force((xs[1] - xs[0]).norm(), 0.0).1;
        }
        let mut steer = Vec::with_capacity(self.tires.len());
        for (wi, tire) in self.tires.iter().enumerate() {
            let wp = self.wheel_placement(wi, &pose, &r0, &p0)?;
            let d = (-wp.height).max(0.0);
            v += 0.5 * tire.radial_stiffness_n_per_m() * d * d;
            steer.push(wheel_heading(&left_axis(wp.axis, yaw), yaw)?);
        }
        for (st, c) in &self.stops {
            v += st.force(q[*c], 0.0).1;
        }
        Ok((t, v, speed, steer))
    }

    /// `B(q)`, `q̇ = B u`, from the contact rows.
    fn b_matrix(&self, kin: &Kin) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.n_coords();
        let m = self.n_speeds();
        if self.has_tires() {
            let mut b = DMatrix::identity(n, n);
            let (sy, cy) = kin.yaw.sin_cos();
            b[(0, 0)] = cy;
            b[(0, 1)] = -sy;
            b[(1, 0)] = sy;
            b[(1, 1)] = cy;
            return Ok(b);
        }
        let ad = kin.contact.select_columns(&self.dependent_speeds);
        let ai = kin.contact.select_columns(&self.independent_speeds);
        let lu_solution = (ad.nrows() == ad.ncols())
            .then(|| ad.clone().lu().solve(&(-&ai)))
            .flatten()
            .filter(|x| {
                // Accept the LU solution when it solves the system to
                // round-off (a near-singular contact matrix does not).
                let r = &ad * x + &ai;
                let scale = 1.0 + ad.amax() * x.amax();
                x.iter().all(|v| v.is_finite()) && r.amax() <= 1e-10 * scale
            });
        let sol = match lu_solution {
            Some(x) => x,
            None => {
                let svd =
                    trike_kinematics::solve::svd_bounded(ad, true, true).ok_or_else(|| {
                        DynamicsError::Singular("contact constraints (not finite)".into())
                    })?;
                let smax = svd.singular_values.max();
                if svd.rank(1e-10 * smax) < self.dependent_speeds.len() {
                    return Err(DynamicsError::Singular("contact constraints".into()));
                }
                svd.solve(&(-ai), 1e-10 * smax)
                    .map_err(|e| DynamicsError::Singular(e.to_string()))?
            }
        };
        let mut b = DMatrix::zeros(n, m);
        for (k, &j) in self.independent_speeds.iter().enumerate() {
            b[(j, k)] = 1.0;
        }
        for (r, &j) in self.dependent_speeds.iter().enumerate() {
            for k in 0..m {
                b[(j, k)] = sol[(r, k)];
            }
        }
        Ok(b)
    }

    /// Partial velocities `W_b = J_b B` at `q`, with `B`, the linkage pose
    /// solved from `warm` (the design pose when `None`).
    fn partials_from(
        &self,
        q: &DVector<f64>,
        warm: Option<&Warm>,
    ) -> Result<Partials, DynamicsError> {
        let kin = self.kin_from(q, warm)?;
        let b = self.b_matrix(&kin)?;
        let w = if self.has_tires() {
            // B is the identity but for the heading rotation of the x–y
            // speeds: rotate two columns instead of a full product.
            let (sy, cy) = kin.yaw.sin_cos();
            kin.jac
                .iter()
                .map(|j| {
                    let mut w = j.clone();
                    for r in 0..j.nrows() {
                        let (a, c) = (j[(r, 0)], j[(r, 1)]);
                        w[(r, 0)] = a * cy + c * sy;
                        w[(r, 1)] = -(a * sy) + c * cy;
                    }
                    w
                })
                .collect()
        } else {
            kin.jac.iter().map(|j| j * &b).collect()
        };
        Ok(Partials { kin, w, b })
    }

    /// Solves the holonomic contact constraints for the dependent
    /// coordinates, the others held (Newton, to 1e-15 m).
    pub fn assemble(&self, q: &DVector<f64>) -> Result<DVector<f64>, DynamicsError> {
        self.assemble_from(q, None)
    }

    /// [`Model::assemble`] with the linkage pose solved from `warm`.
    pub fn assemble_from(
        &self,
        q: &DVector<f64>,
        warm: Option<&Warm>,
    ) -> Result<DVector<f64>, DynamicsError> {
        if self.has_tires() {
            // No contact constraints: only check that the linkage solves.
            self.linkage_pose(q, warm, false)?;
            return Ok(q.clone());
        }
        let mut q = q.clone();
        let nw = self.wheels.len();
        let mut last = f64::INFINITY;
        let mut warm: Option<Warm> = warm.cloned();
        for _ in 0..50 {
            let kin = self.kin_from(&q, warm.as_ref())?;
            let res = kin.heights.iter().fold(0.0_f64, |a, h| a.max(h.abs()));
            // Converged, or stagnating at round-off (the linkage pose itself
            // is solved to 1e-13).
            if res < 1e-15 || (res < 1e-10 && res >= 0.5 * last) {
                return Ok(q);
            }
            last = res;
            let hz = DMatrix::from_fn(nw, self.dependent_coords.len(), |i, j| {
                kin.contact[(3 * i + 2, self.dependent_coords[j])]
            });
            let rhs = DVector::from_iterator(nw, kin.heights.iter().map(|h| -h));
            let svd = trike_kinematics::solve::svd_bounded(hz, true, true).ok_or_else(|| {
                DynamicsError::Singular("wheel contact heights (not finite)".into())
            })?;
            let smax = svd.singular_values.max();
            let dq = svd
                .solve(&rhs, 1e-12 * smax)
                .map_err(|e| DynamicsError::Singular(e.to_string()))?;
            for (k, &j) in self.dependent_coords.iter().enumerate() {
                q[j] += dq[k];
            }
            warm = Some(kin.into_warm());
        }
        Err(DynamicsError::NotAssembled {
            residual_m: last,
            iterations: 50,
        })
    }

    /// Coordinate rates `q̇ = B(q) u`.
    pub fn coordinate_rates(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<DVector<f64>, DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        let kin = self.kin(q)?;
        Ok(self.b_matrix(&kin)? * u)
    }

    /// Generalised mass matrix `M(q)` and force `F(q, u)` of Kane's
    /// equations `M u̇ = F` (gravity scaled by `gravity_scale`; 1 for the
    /// model's gravity; no applied forces yet), with `Ẇ u` by fourth-order
    /// central differences of the partial velocities per coordinate
    /// whatever the contact: the numerical reference of the closed form.
    pub fn kane(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        gravity_scale: f64,
    ) -> Result<(DMatrix<f64>, DVector<f64>), DynamicsError> {
        self.kane_with(q, u, gravity_scale, false, None)
            .map(|(m, f, _)| (m, f))
    }

    /// [`Model::kane`] as the time integration ([`crate::sim`]) takes it
    /// (the name is the rolling-contact method's):
    /// on tires `Ẇ u` in closed form (the linkage's constraint
    /// accelerations at one pose); with rolling contact by one second-order central
    /// difference along `q̇` (`d/ds W(q + s q̇) u`, the largest coordinate
    /// step being `Steps::directional`): 2 extra linkage poses instead of 4
    /// per active coordinate, `F` then quadratic in `u` only to the
    /// truncation error (~1e-9 relative).
    pub fn kane_directional(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        gravity_scale: f64,
    ) -> Result<(DMatrix<f64>, DVector<f64>), DynamicsError> {
        self.kane_with(q, u, gravity_scale, true, None)
            .map(|(m, f, _)| (m, f))
    }

    /// [`Model::kane_directional`] with the force elements and `loads`
    /// added to `F`, and the coordinate rates `q̇ = B u`, all from the same
    /// kinematics: what the time integration needs.
    pub(crate) fn kane_directional_rates(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        aux: &DVector<f64>,
        loads: &[Load],
        warm: Option<&Warm>,
    ) -> Result<(KaneRates, Warm, DVector<f64>), DynamicsError> {
        self.kane_warm(q, u, 1.0, true, Some((loads, aux)), warm)
    }

    /// `M`, `F` (inertia, gravity, force elements, tires with lagged slips
    /// `aux`, `loads`) and `q̇`, with an accurate `Ẇu` (on tires in closed
    /// form, with rolling contact fourth-order per coordinate: `F` exactly
    /// quadratic in `u`), and the rates of the lagged slips: what a
    /// linearisation needs.
    pub fn full_kane(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        aux: &DVector<f64>,
        loads: &[Load],
    ) -> Result<(KaneRates, DVector<f64>), DynamicsError> {
        self.kane_warm(q, u, 1.0, false, Some((loads, aux)), None)
            .map(|(r, _, a)| (r, a))
    }

    /// Static equilibrium of a vehicle on tires at rest near `q_guess`:
    /// Newton on the non-ignorable coordinates ([`Model::independent_coords`]:
    /// z, roll, pitch and the internal coordinates) for zero generalised
    /// force (gravity, springs, tire loads), the Jacobian by central
    /// differences, its LU factor kept while the residual falls tenfold
    /// per step (chord steps). For rolling contact the dependent coordinates are
    /// assembled instead. Errors name the residual left.
    pub fn static_equilibrium(
        &self,
        q_guess: &DVector<f64>,
    ) -> Result<DVector<f64>, DynamicsError> {
        if !self.has_tires() {
            return self.assemble(q_guess);
        }
        let coords = self.independent_coords.clone();
        let u0 = DVector::zeros(self.n_speeds());
        let aux0 = DVector::zeros(self.n_aux());
        let resid = |q: &DVector<f64>| -> Result<DVector<f64>, DynamicsError> {
            let ((_, f, _), _) = self.full_kane(q, &u0, &aux0, &[])?;
            Ok(DVector::from_iterator(
                coords.len(),
                coords.iter().map(|&c| f[c]),
            ))
        };
        let mut q = q_guess.clone();
        let mut r = resid(&q)?;
        let scale = self.bodies.iter().map(|b| b.mass).sum::<f64>() * self.gravity.max(1.0);
        // Chord steps: the central-difference Jacobian's LU factor is kept
        // while the residual falls at least tenfold per step.
        let mut lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>> = None;
        let mut prev = f64::INFINITY;
        for _ in 0..40 {
            if r.amax() < 1e-9 * scale {
                return Ok(q);
            }
            if lu.is_none() || r.amax() > 0.1 * prev {
                let h = 1e-7;
                let mut jac = DMatrix::zeros(coords.len(), coords.len());
                for (j, &c) in coords.iter().enumerate() {
                    let mut qp = q.clone();
                    qp[c] += h;
                    let mut qm = q.clone();
                    qm[c] -= h;
                    let d = (resid(&qp)? - resid(&qm)?) / (2.0 * h);
                    jac.set_column(j, &d);
                }
                lu = Some(jac.lu());
            }
            prev = r.amax();
            let dq = lu
                .as_ref()
                .and_then(|f| f.solve(&(-&r)))
                .ok_or_else(|| DynamicsError::Singular("static equilibrium Jacobian".into()))?;
            // Damped step: no coordinate moves more than 0.05 (m or rad).
            let big = dq.amax();
            let damp = if big > 0.05 { 0.05 / big } else { 1.0 };
            for (k, &c) in coords.iter().enumerate() {
                q[c] += damp * dq[k];
            }
            r = resid(&q)?;
        }
        Err(DynamicsError::NoEquilibrium {
            residual: r.amax(),
            iterations: 40,
        })
    }

    /// Generalised forces of the force elements, `loads` and (with `aux`,
    /// the lagged slips) the tires from one kinematics evaluation, with the
    /// rates of the lagged slips.
    fn applied_from(
        &self,
        kin: &Kin,
        b: &DMatrix<f64>,
        u: &DVector<f64>,
        aux: Option<&DVector<f64>>,
        loads: &[Load],
        elements: bool,
    ) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
        // Generalised forces per coordinate rate, mapped to the speeds by
        // `Bᵀ` once at the end.
        let mut fq = DVector::zeros(self.n_coords());
        let mut aux_dot = DVector::zeros(if aux.is_some() { self.n_aux() } else { 0 });
        let qd = b * u;
        if elements && !self.elements.is_empty() {
            let ldot = &kin.elem_jac * &qd;
            let mut fe = DVector::zeros(self.elements.len());
            for (i, e) in self.elements.iter().enumerate() {
                fe[i] = e.spec.force(kin.elem_len[i], ldot[i]).0;
            }
            fq.gemv_tr(1.0, &kin.elem_jac, &fe, 1.0);
        }
        if elements {
            for (st, c) in &self.stops {
                let (t, _) = st.force(kin.q_internal[*c - 6], qd[*c]);
                fq[*c] += t;
            }
        }
        if let Some(aux) = aux
            && self.has_tires()
        {
            if aux.len() != self.n_aux() {
                return Err(DynamicsError::InvalidOption(format!(
                    "{} tire states for {} tires",
                    aux.len(),
                    self.tires.len()
                )));
            }
            for (wi, tire) in self.tires.iter().enumerate() {
                let TireContact {
                    ex,
                    ey,
                    vc,
                    speed_mps: speed,
                    fz_n: fz,
                    gamma_rad: gamma,
                    body: bi,
                } = self.tire_contact(kin, &qd, wi)?;
                let rows = kin.contact.rows(3 * wi, 3);
                let jw = &kin.jac[bi];
                let (kappa, tan_alpha) = (aux[2 * wi], aux[2 * wi + 1]);
                let out = tire.forces(&TireInput {
                    fz_n: fz,
                    kappa,
                    alpha_rad: tan_alpha.atan(),
                    gamma_rad: gamma,
                    speed_mps: speed,
                });
                let force = ex * out.fx_n + ey * out.fy_n + Vector3::z() * fz;
                fq.gemv_tr(1.0, &rows, &force, 1.0);
                // The aligning moment about the vertical.
                fq.axpy(out.mz_nm, &jw.row(5).transpose(), 1.0);
                let (sx, sy) = tire.relaxation_lengths(fz, speed);
                aux_dot[2 * wi] = (-vc.dot(&ex) - speed * kappa) / sx;
                aux_dot[2 * wi + 1] = (-vc.dot(&ey) - speed * tan_alpha) / sy;
            }
        }
        for load in loads {
            match load {
                Load::JointTorque { joint, torque_nm } => {
                    let j = self
                        .linkage
                        .joint(joint)
                        .ok_or_else(|| DynamicsError::UnknownJoint(joint.clone()))?;
                    let jt = &self.linkage.joints[j.0];
                    let [ba, bb] = jt.bodies;
                    let axis = kin.rotation[ba.0] * jt.axis * finite("torque", *torque_nm)?;
                    for (c, f) in fq.iter_mut().enumerate() {
                        *f += axis.dot(&(kin.omega_column(bb, c) - kin.omega_column(ba, c)));
                    }
                }
                Load::WheelTorque { wheel, torque_nm } => {
                    let wi = self
                        .linkage
                        .wheels
                        .iter()
                        .position(|w| &w.name == wheel)
                        .ok_or_else(|| DynamicsError::UnknownWheel(wheel.clone()))?;
                    let bi = self.wheel_body(wi)?;
                    let carrier = self.wheels[wi].carrier;
                    let t = kin.wheel_axis[wi] * finite("wheel torque", *torque_nm)?;
                    fq.gemv_tr(1.0, &kin.jac[bi].rows(3, 3), &t, 1.0);
                    for (c, f) in fq.iter_mut().enumerate() {
                        *f -= t.dot(&kin.omega_column(carrier, c));
                    }
                }
            }
        }
        Ok((b.tr_mul(&fq), aux_dot))
    }

    /// Generalised forces (one per independent speed) of the force elements
    /// (springs, dampers, stops) at `(q, u)`, to be added to `F` of
    /// [`Model::kane`].
    pub fn element_forces(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<DVector<f64>, DynamicsError> {
        let kin = self.kin(q)?;
        let b = self.b_matrix(&kin)?;
        self.applied_from(&kin, &b, u, None, &[], true)
            .map(|(f, _)| f)
    }

    /// Per force element at `(q, u)`: length (m), length rate (m/s) and the
    /// force pushing its ends apart (N).
    pub fn element_states(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<Vec<[f64; 3]>, DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        let kin = self.kin(q)?;
        let qd = self.b_matrix(&kin)? * u;
        Ok(self.element_rows(&kin, &qd))
    }

    /// Length rate of each force element per independent speed at `q`
    /// (rows: elements): the velocity ratio of a spring to a speed.
    pub fn element_rates(&self, q: &DVector<f64>) -> Result<DMatrix<f64>, DynamicsError> {
        let kin = self.kin(q)?;
        let b = self.b_matrix(&kin)?;
        Ok(&kin.elem_jac * b)
    }

    /// Generalised force left at rest at `q` (gravity, contact and the force
    /// elements; one per independent speed): zero at a static equilibrium.
    pub fn rest_residual(&self, q: &DVector<f64>) -> Result<DVector<f64>, DynamicsError> {
        let zero = DVector::zeros(self.n_speeds());
        let f = self.kane(q, &zero, 1.0)?.1;
        Ok(f + self.element_forces(q, &zero)?)
    }

    /// The extra forces `P` (N, pushing the ends apart) of force elements
    /// `free` that balance the model at rest at `q`: the least-squares
    /// solution of `Gᵀ P = −F₀`, with `F₀` the [`Model::rest_residual`] and
    /// `G` the [`Model::element_rates`] of those elements — exact when
    /// the springs carry every suspension coordinate. Singular values below
    /// 1e-10 of the largest are dropped (a spring that cannot act on any
    /// loaded coordinate gets no preload).
    pub fn balancing_forces(
        &self,
        q: &DVector<f64>,
        free: &[usize],
    ) -> Result<Vec<f64>, DynamicsError> {
        if free.is_empty() {
            return Ok(Vec::new());
        }
        let f0 = self.rest_residual(q)?;
        let g = self.element_rates(q)?;
        if let Some(&i) = free.iter().find(|&&i| i >= g.nrows()) {
            return Err(DynamicsError::InvalidOption(format!(
                "force element {i} of {}",
                g.nrows()
            )));
        }
        let gt = DMatrix::from_fn(self.n_speeds(), free.len(), |r, c| g[(free[c], r)]);
        let svd = trike_kinematics::solve::svd_bounded(gt, true, true).ok_or_else(|| {
            DynamicsError::Singular(
                "spring preloads: the spring rate matrix is not finite or does not decompose"
                    .into(),
            )
        })?;
        let smax = svd.singular_values.max();
        let p = svd
            .solve(&(-&f0), 1e-10 * smax.max(1e-300))
            .map_err(|e| DynamicsError::Singular(format!("spring preloads: {e}")))?;
        Ok(p.iter().copied().collect())
    }

    /// Sets the free length of force element `i` (m, finite and ≥ 0).
    pub fn set_free_length(&mut self, i: usize, free_length_m: f64) -> Result<(), DynamicsError> {
        let n = self.elements.len();
        let e = self
            .elements
            .get_mut(i)
            .ok_or_else(|| DynamicsError::InvalidOption(format!("force element {i} of {n}")))?;
        let l0 = finite(&format!("free length of `{}`", e.spec.name), free_length_m)?;
        if l0 < 0.0 {
            return Err(DynamicsError::Negative {
                what: format!("free length of `{}`", e.spec.name),
                value: l0,
            });
        }
        e.spec.free_length_m = l0;
        Ok(())
    }

    /// The force elements, in the order of [`ModelSpec::forces`].
    pub fn elements(&self) -> Vec<&LineElement> {
        self.elements.iter().map(|e| &e.spec).collect()
    }

    fn kane_with(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        gravity_scale: f64,
        directional: bool,
        applied: Option<(&[Load], &DVector<f64>)>,
    ) -> Result<KaneRates, DynamicsError> {
        self.kane_warm(q, u, gravity_scale, directional, applied, None)
            .map(|(r, _, _)| r)
    }

    /// [`Model::kane_with`] with the linkage pose solved from `warm` (the
    /// design pose when `None`); returns the warm start it leaves for the
    /// next nearby evaluation. The numerical derivative's neighbouring
    /// poses start from the first-order prediction along the pose
    /// sensitivities.
    fn kane_warm(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        gravity_scale: f64,
        directional: bool,
        applied: Option<(&[Load], &DVector<f64>)>,
        warm: Option<&Warm>,
    ) -> Result<(KaneRates, Warm, DVector<f64>), DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        let m = self.n_speeds();
        let Partials { kin, w, b } = self.partials_from(q, warm)?;
        let qd = &b * u;
        // Ẇ_b u = Σ_j q̇_j ∂W_b/∂q_j u.
        let mut wdot_u: Vec<DVector<f64>> = vec![DVector::zeros(6); w.len()];
        let h = self.steps.partials;
        // Fourth-order central difference of `W(q + s d) u` at s = 0, step h.
        // On tires (B is the heading rotation only) in closed form for the
        // time integration and the full equations; `kane` keeps the
        // numerical derivative as the reference.
        let analytic = self.has_tires() && (directional || applied.is_some());
        // The neighbouring poses start from the first-order prediction
        // along the pose sensitivities at q.
        let here = (!analytic).then(|| kin.warm());
        let derivative = |d: &DVector<f64>| -> Result<Vec<DVector<f64>>, DynamicsError> {
            let at = |s: f64| -> Result<Vec<DVector<f64>>, DynamicsError> {
                let ww = self.partials_from(&(q + d * s), here.as_ref())?.w;
                Ok(ww.iter().map(|x| x * u).collect())
            };
            if directional {
                // Second-order central difference with the smaller step.
                let hd = self.steps.directional;
                let (p1, m1) = (at(hd)?, at(-hd)?);
                return Ok((0..w.len())
                    .map(|bi| (&p1[bi] - &m1[bi]) / (2.0 * hd))
                    .collect());
            }
            let (p2, p1, m1, m2) = (at(2.0 * h)?, at(h)?, at(-h)?, at(-2.0 * h)?);
            Ok((0..w.len())
                .map(|bi| (&m2[bi] - &p2[bi] + (&p1[bi] - &m1[bi]) * 8.0) / (12.0 * h))
                .collect())
        };
        if analytic {
            for (acc, [a, al]) in wdot_u.iter_mut().zip(self.velocity_products(&kin, q, &qd)?) {
                for i in 0..3 {
                    acc[i] = a[i];
                    acc[3 + i] = al[i];
                }
            }
        } else if directional {
            let mut d = DVector::zeros(q.len());
            for j in self.active_coords() {
                d[j] = qd[j];
            }
            let scale = d.amax();
            if scale > 0.0 {
                let dd = derivative(&(d / scale))?;
                for (acc, x) in wdot_u.iter_mut().zip(dd) {
                    *acc += x * scale;
                }
            }
        } else {
            for j in self.active_coords() {
                if qd[j] == 0.0 {
                    continue;
                }
                let mut e = DVector::zeros(q.len());
                e[j] = 1.0;
                for (acc, x) in wdot_u.iter_mut().zip(derivative(&e)?) {
                    *acc += x * qd[j];
                }
            }
        }
        // Yaw: d/dψ (W u) = e_z × (W u) for the velocity and the angular
        // velocity blocks.
        let yaw_rate = qd[Coord::Yaw as usize];
        if yaw_rate != 0.0 && !analytic {
            for (bi, wb) in w.iter().enumerate() {
                let wu = wb * u;
                for blk in [0, 3] {
                    let x = Vector3::new(wu[blk], wu[blk + 1], wu[blk + 2]);
                    let d = Vector3::z().cross(&x) * yaw_rate;
                    for i in 0..3 {
                        wdot_u[bi][blk + i] += d[i];
                    }
                }
            }
        }
        let g = Vector3::new(0.0, 0.0, -self.gravity * gravity_scale);
        let mut mm = DMatrix::zeros(m, m);
        let mut f = DVector::zeros(m);
        // M += m W_vᵀ W_v + W_ωᵀ I W_ω and F += W_vᵀ f + W_ωᵀ τ over the
        // columns each body moves with (a body ignores most internal
        // coordinates and every other wheel's spin); M is symmetric.
        // (column, W_v, W_ω, I W_ω)
        let mut cols: Vec<(usize, [Vector3<f64>; 3])> = Vec::with_capacity(m);
        for (bi, wb) in w.iter().enumerate() {
            let mass = self.bodies[bi].mass;
            let inertia = kin.inertia[bi];
            cols.clear();
            let mut omega = Vector3::zeros();
            for c in 0..m {
                let v = Vector3::new(wb[(0, c)], wb[(1, c)], wb[(2, c)]);
                let om = Vector3::new(wb[(3, c)], wb[(4, c)], wb[(5, c)]);
                if v != Vector3::zeros() || om != Vector3::zeros() {
                    omega += om * u[c];
                    cols.push((c, [v, om, inertia * om]));
                }
            }
            for (i, (a, [va, wa, _])) in cols.iter().enumerate() {
                for (b, [vb, _, iwb]) in &cols[i..] {
                    let x = mass * va.dot(vb) + wa.dot(iwb);
                    mm[(*a, *b)] += x;
                    if a != b {
                        mm[(*b, *a)] += x;
                    }
                }
            }
            let av = Vector3::new(wdot_u[bi][0], wdot_u[bi][1], wdot_u[bi][2]);
            let aw = Vector3::new(wdot_u[bi][3], wdot_u[bi][4], wdot_u[bi][5]);
            let fv = (g - av) * mass;
            let tw = -(inertia * aw) - omega.cross(&(inertia * omega));
            for (c, [v, om, _]) in &cols {
                f[*c] += v.dot(&fv) + om.dot(&tw);
            }
        }
        let mut aux_dot = DVector::zeros(0);
        if let Some((loads, aux)) = applied {
            let (fa, ad) = self.applied_from(&kin, &b, u, Some(aux), loads, true)?;
            f += fa;
            aux_dot = ad;
        }
        Ok(((mm, f, qd), kin.into_warm(), aux_dot))
    }

    /// Generalised forces (one per independent speed) of applied loads at
    /// `q`, to be added to `F` of [`Model::kane`].
    pub fn generalised_loads(
        &self,
        q: &DVector<f64>,
        loads: &[Load],
    ) -> Result<DVector<f64>, DynamicsError> {
        let kin = self.kin(q)?;
        let b = self.b_matrix(&kin)?;
        let u = DVector::zeros(self.n_speeds());
        self.applied_from(&kin, &b, &u, None, loads, false)
            .map(|(f, _)| f)
    }

    /// Kinetic energy `½ uᵀ M u` and potential energy (`Σ m g z` plus the
    /// energy stored in springs and stops) at a state.
    pub fn energy(&self, q: &DVector<f64>, u: &DVector<f64>) -> Result<(f64, f64), DynamicsError> {
        self.energy_and_speed(q, u).map(|(t, v, _)| (t, v))
    }

    /// Kinetic energy, potential energy and [`Model::forward_speed`] from
    /// one evaluation of the kinematics.
    pub(crate) fn energy_and_speed(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<(f64, f64, f64), DynamicsError> {
        self.energy_and_speed_from(q, u, None)
            .map(|(t, v, s, _)| (t, v, s))
    }

    /// [`Model::energy_and_speed`] with the linkage pose solved from
    /// `warm` (the design pose when `None`), and from the same pose each
    /// tire's steer angle ([`WheelState::steer_rad`]; none for rolling
    /// contact).
    pub(crate) fn energy_and_speed_from(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        warm: Option<&Warm>,
    ) -> Result<(f64, f64, f64, Vec<f64>), DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        if self.has_tires() {
            return self.energy_and_speed_on_tires(q, u, warm);
        }
        let Partials { kin, w, .. } = self.partials_from(q, warm)?;
        let fwd = self.forward_body()?;
        let vel = &w[fwd] * u;
        let (sy, cy) = q[Coord::Yaw as usize].sin_cos();
        let speed = cy * vel[0] + sy * vel[1];
        let mut t = 0.0;
        let mut v = 0.0;
        for (bi, wb) in w.iter().enumerate() {
            let vel = wb * u;
            let vv = Vector3::new(vel[0], vel[1], vel[2]);
            let om = Vector3::new(vel[3], vel[4], vel[5]);
            let mass = self.bodies[bi].mass;
            t += 0.5 * mass * vv.norm_squared() + 0.5 * om.dot(&(kin.inertia[bi] * om));
            v += mass * self.gravity * kin.com[bi].z;
        }
        for (i, e) in self.elements.iter().enumerate() {
            v += e.spec.force(kin.elem_len[i], 0.0).1;
        }
        for (wi, t) in self.tires.iter().enumerate() {
            let d = (-kin.heights[wi]).max(0.0);
            v += 0.5 * t.radial_stiffness_n_per_m() * d * d;
        }
        for (st, c) in &self.stops {
            v += st.force(q[*c], 0.0).1;
        }
        Ok((t, v, speed, Vec::new()))
    }

    /// Mass body of the last wheel (the rear one).
    fn forward_body(&self) -> Result<usize, DynamicsError> {
        let last = self
            .wheels
            .len()
            .checked_sub(1)
            .ok_or(DynamicsError::NoForwardSpeed)?;
        self.bodies
            .iter()
            .position(|b| b.wheel == Some(last))
            .ok_or(DynamicsError::NoForwardSpeed)
    }

    /// Speed vector for straight running at forward speed `v` (m/s) along
    /// the body's heading at `q`: one independent speed that is not a roll
    /// or internal rate (a wheel spin, the last wheel's first) is set so
    /// that the body moves forward at `v`; the others are zero.
    pub fn forward_speeds(&self, q: &DVector<f64>, v: f64) -> Result<DVector<f64>, DynamicsError> {
        let kin = self.kin(q)?;
        let b = self.b_matrix(&kin)?;
        if self.has_tires() {
            // The body moves forward at v; each wheel spins so that its
            // contact does not slip longitudinally.
            let mut u = DVector::zeros(self.n_speeds());
            u[Coord::X as usize] = v;
            return self.rolling_spins_at(&kin, &b, u);
        }
        let (s, c) = q[3].sin_cos();
        let mut u = DVector::zeros(self.n_speeds());
        // Candidates: independent speeds that are not roll or internal rates,
        // wheel spins first (the last wheel, the rear one, first of all).
        let mut fwd: Vec<usize> = (0..self.n_speeds())
            .filter(|&k| {
                !self
                    .independent_coords
                    .contains(&self.independent_speeds[k])
            })
            .collect();
        fwd.sort_by_key(|&k| std::cmp::Reverse(self.independent_speeds[k]));
        let heading = |k: usize| c * b[(0, k)] + s * b[(1, k)];
        let Some(k) = fwd.into_iter().find(|&k| heading(k).abs() > 1e-12) else {
            return Err(DynamicsError::NoForwardSpeed);
        };
        let rate = heading(k);
        u[k] = v / rate;
        Ok(u)
    }

    /// Forward speed at a state, m/s: the velocity of the last wheel's
    /// centre (the rear wheel) along the vehicle body's heading
    /// `(cos ψ, sin ψ, 0)`. It equals `v` of [`Model::forward_speeds`] in
    /// upright straight running.
    pub fn forward_speed(&self, q: &DVector<f64>, u: &DVector<f64>) -> Result<f64, DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        self.energy_and_speed(q, u).map(|(_, _, v)| v)
    }

    /// The instantaneous slips `[κ₁, tan α₁, …]` of the tires at `(q, u)`
    /// (`−v_s / |V|` of each contact; 0 below 0.1 m/s): the steady values
    /// of the lagged slips. Empty for rolling contact.
    pub fn steady_slips(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<DVector<f64>, DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        let mut out = DVector::zeros(self.n_aux());
        if !self.has_tires() {
            return Ok(out);
        }
        let kin = self.kin(q)?;
        let qd = self.b_matrix(&kin)? * u;
        for wi in 0..self.tires.len() {
            let c = self.tire_contact(&kin, &qd, wi)?;
            if c.speed_mps > 0.1 {
                out[2 * wi] = -c.vc.dot(&c.ex) / c.speed_mps;
                out[2 * wi + 1] = -c.vc.dot(&c.ey) / c.speed_mps;
            }
        }
        Ok(out)
    }

    /// Per wheel at `(q, u)` with lagged slips `aux` (tires only): the
    /// wheel's heading relative to the vehicle body's (its steer angle,
    /// positive left), inclination (positive top leaning left), forward
    /// speed, load and the tire's slips and forces.
    pub fn wheel_states(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        aux: &DVector<f64>,
    ) -> Result<Vec<WheelState>, DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        if !self.has_tires() || aux.len() != self.n_aux() {
            return Err(DynamicsError::InvalidOption(
                "wheel states need a vehicle on tires and its lagged slips".into(),
            ));
        }
        let kin = self.kin(q)?;
        let qd = self.b_matrix(&kin)? * u;
        self.wheel_states_at(&kin, &qd, aux)
    }

    /// `[length, rate, force]` of every force element at `kin` moving at
    /// `q̇`.
    fn element_rows(&self, kin: &Kin, qd: &DVector<f64>) -> Vec<[f64; 3]> {
        let ldot = &kin.elem_jac * qd;
        self.elements
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let (l, r) = (kin.elem_len[i], ldot[i]);
                [l, r, e.spec.force(l, r).0]
            })
            .collect()
    }

    /// The output channels of a state from one kinematics evaluation:
    /// coordinate rates [`Model::coordinate_rates`], force elements
    /// [`Model::element_states`] and, on tires, [`Model::wheel_states`]
    /// (empty for rolling contact).
    pub fn channels(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        aux: &DVector<f64>,
    ) -> Result<Channels, DynamicsError> {
        self.channels_from(q, u, aux, None).map(|(c, _)| c)
    }

    /// [`Model::channels`] with the linkage pose solved from `warm` (the
    /// design pose when `None`); returns the warm start for the next
    /// nearby state (a run's samples in order).
    pub fn channels_from(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
        aux: &DVector<f64>,
        warm: Option<&Warm>,
    ) -> Result<(Channels, Warm), DynamicsError> {
        self.check_len("the speeds u", u, self.n_speeds())?;
        let kin = self.kin_from(q, warm)?;
        let b = self.b_matrix(&kin)?;
        let qd = &b * u;
        let elements = self.element_rows(&kin, &qd);
        let wheels = if self.has_tires() && aux.len() == self.n_aux() {
            self.wheel_states_at(&kin, &qd, aux)?
        } else {
            Vec::new()
        };
        let ch = Channels {
            coordinate_rates: qd,
            elements,
            wheels,
        };
        Ok((ch, kin.into_warm()))
    }

    fn wheel_states_at(
        &self,
        kin: &Kin,
        qd: &DVector<f64>,
        aux: &DVector<f64>,
    ) -> Result<Vec<WheelState>, DynamicsError> {
        let mut out = Vec::with_capacity(self.tires.len());
        for (wi, tire) in self.tires.iter().enumerate() {
            let TireContact {
                speed_mps: speed,
                fz_n: fz,
                gamma_rad: gamma,
                ..
            } = self.tire_contact(kin, qd, wi)?;
            let heading = wheel_heading(&kin.wheel_axis[wi], kin.yaw)?;
            let (kappa, tan_alpha) = (aux[2 * wi], aux[2 * wi + 1]);
            let f = tire.forces(&TireInput {
                fz_n: fz,
                kappa,
                alpha_rad: tan_alpha.atan(),
                gamma_rad: gamma,
                speed_mps: speed,
            });
            out.push(WheelState {
                wheel: self.linkage.wheels[wi].name.clone(),
                steer_rad: heading,
                camber_rad: gamma,
                speed_mps: speed,
                fz_n: fz,
                kappa,
                alpha_rad: tan_alpha.atan(),
                fx_n: f.fx_n,
                fy_n: f.fy_n,
                mz_nm: f.mz_nm,
            });
        }
        Ok(out)
    }

    /// Each tire's side-slip angle from the lagged slips `aux`
    /// (`[κ₁, tan α₁, κ₂, tan α₂, …]`), rad, as [`WheelState::alpha_rad`];
    /// empty for rolling contact.
    pub fn slip_angles(&self, aux: &DVector<f64>) -> Vec<f64> {
        (0..self.tires.len())
            .filter_map(|wi| aux.get(2 * wi + 1))
            .map(|t| t.atan())
            .collect()
    }

    /// `u` with every wheel spin set so that its contact does not slip
    /// longitudinally (the other speeds as given; tires only).
    pub fn rolling_spins(
        &self,
        q: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<DVector<f64>, DynamicsError> {
        let kin = self.kin(q)?;
        let b = self.b_matrix(&kin)?;
        self.rolling_spins_at(&kin, &b, u.clone())
    }

    /// [`Model::rolling_spins`] from one kinematics evaluation: each spin
    /// solves `v_sx = 0` (the contact's longitudinal slip velocity is
    /// linear in it).
    fn rolling_spins_at(
        &self,
        kin: &Kin,
        b: &DMatrix<f64>,
        mut u: DVector<f64>,
    ) -> Result<DVector<f64>, DynamicsError> {
        for wi in 0..self.wheels.len() {
            let sc = self.spin(wi);
            u[sc] = 0.0;
            let (ex, _) = contact_axes(&kin.wheel_axis[wi])?;
            let rows = kin.contact.rows(3 * wi, 3);
            let vc = Vector3::from_iterator((rows * (b * &u)).iter().copied());
            let dv = Vector3::new(rows[(0, sc)], rows[(1, sc)], rows[(2, sc)]).dot(&ex);
            if dv.abs() < 1e-12 {
                return Err(DynamicsError::NoForwardSpeed);
            }
            u[sc] = -vc.dot(&ex) / dv;
        }
        Ok(u)
    }

    /// The contact state of tire `wi` at `q̇ = qd`: the wheel's road axes,
    /// the material contact point's velocity, the forward speed, the
    /// vertical load of the radial spring and damper, and the inclination.
    fn tire_contact(
        &self,
        kin: &Kin,
        qd: &DVector<f64>,
        wi: usize,
    ) -> Result<TireContact, DynamicsError> {
        let a = kin.wheel_axis[wi];
        let (ex, ey) = contact_axes(&a)?;
        let vc = Vector3::from_iterator((kin.contact.rows(3 * wi, 3) * qd).iter().copied());
        let bi = self.wheel_body(wi)?;
        let v_centre = Vector3::from_iterator((kin.jac[bi].rows(0, 3) * qd).iter().copied());
        let tire = &self.tires[wi];
        let deflection = -kin.heights[wi];
        let fz_n = if deflection > 0.0 {
            (tire.radial_stiffness_n_per_m() * deflection - tire.radial_damping_n_s_per_m() * vc.z)
                .max(0.0)
        } else {
            0.0
        };
        Ok(TireContact {
            ex,
            ey,
            vc,
            speed_mps: v_centre.dot(&ex).abs(),
            fz_n,
            gamma_rad: (-a.z).clamp(-1.0, 1.0).asin(),
            body: bi,
        })
    }

    /// Mass body of wheel `wi`.
    fn wheel_body(&self, wi: usize) -> Result<usize, DynamicsError> {
        self.bodies
            .iter()
            .position(|m| m.wheel == Some(wi))
            .ok_or_else(|| DynamicsError::UnknownWheel(format!("{wi}")))
    }

    /// Position in `u` of the rate of coordinate `c`, if it is independent.
    pub fn speed_of(&self, c: usize) -> Option<usize> {
        self.independent_speeds.iter().position(|&j| j == c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The progressive stop: force and slope continuous where it engages
    /// and where its onset ends, the energy the integral of the force, and
    /// the full rate's line (less its first `kδ/2`) beyond the onset.
    #[test]
    fn a_progressive_stop_is_smooth_and_conservative() {
        let (k, delta) = (1e3, 0.0175);
        let force = |d: f64| progressive(d, k, delta).0;
        assert_eq!(progressive(0.0, k, delta), (0.0, 0.0, 0.0));
        let h = 1e-7;
        for d in [h, delta - h, delta, delta + h, 3.0 * delta] {
            // Slope: k d / δ in the onset, k beyond.
            let slope = (force(d + h) - force(d - h)) / (2.0 * h);
            let want = k * (d / delta).min(1.0);
            assert!((slope - want).abs() < 1e-4 * k, "d {d}: {slope} vs {want}");
            // Energy: the integral of the force from 0 (Simpson, 200 cells;
            // exact on the quadratic and linear pieces but for the one cell
            // holding δ).
            let n = 200;
            let w = d / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let a = i as f64 * w;
                    w / 6.0 * (force(a) + 4.0 * force(a + 0.5 * w) + force(a + w))
                })
                .sum();
            let e = progressive(d, k, delta).1;
            assert!(
                (e - integral).abs() < 1e-7 * e.max(1e-12),
                "d {d}: {e} vs {integral}"
            );
        }
        assert!((force(2.0 * delta) - k * 1.5 * delta).abs() < 1e-12);
        // δ = 0 is the kinked stop k d.
        assert_eq!(progressive(0.01, k, 0.0), (10.0, 0.05, 1.0));
    }

    /// A joint stop pushes back on both sides, its damping grows with its
    /// rate, and inside its limits it does nothing; a length stop the same.
    #[test]
    fn joint_and_length_stops_push_back_progressively() {
        let st = JointStop {
            joint: "j".into(),
            min: -0.1,
            max: 0.1,
            rate: 1e3,
            damping: 2.0,
            onset: 0.02,
        };
        assert_eq!(st.force(0.05, 3.0), (0.0, 0.0));
        let (up, _) = st.force(0.11, 0.0);
        let (down, _) = st.force(-0.11, 0.0);
        assert!(up < 0.0 && (up + down).abs() < 1e-12, "{up} {down}");
        // Half-way through the onset: half the damping.
        let (f, _) = st.force(0.11, 1.0);
        assert!((f - (up - 0.5 * 2.0)).abs() < 1e-12);
        let e = LineElement {
            name: "s".into(),
            bodies: ["a".into(), "b".into()],
            points_m: [Point3::origin(), Point3::new(0.2, 0.0, 0.0)],
            stiffness_n_per_m: 0.0,
            free_length_m: 0.2,
            damping_n_s_per_m: 0.0,
            stops: Some(LengthStops {
                min_length_m: 0.15,
                max_length_m: 0.25,
                rate_n_per_m: 1e5,
                onset_m: 5e-3,
            }),
        };
        let (bump, _) = e.force(0.15 - 2.5e-3, 0.0);
        let (rebound, _) = e.force(0.25 + 2.5e-3, 0.0);
        // 1e5 · 0.0025² / (2 · 0.005) = 62.5 N, pushing the points apart in
        // bump and together in rebound.
        assert!((bump - 62.5).abs() < 1e-9 && (rebound + 62.5).abs() < 1e-9);
        assert_eq!(e.force(0.2, 0.0), (0.0, 0.0));
    }
}

//! Pose solution: Newton's method on the closure equations with analytic
//! Jacobians.
//!
//! Unknowns are, per non-ground body, a translation increment δt and a
//! rotation increment δθ applied in the global frame (`R ← exp([δθ]×) R`), so
//! that a body point moves by `δt + δθ × (R p)` and a body direction by
//! `δθ × (R v)`. Every constraint and driver differentiates in closed form
//! with these rules.
//!
//! Before Newton runs, bodies joined to an already-known body by a revolute
//! joint whose angle is driven are placed in closed form (a rotation about the
//! joint axis); the remaining unknown bodies split into connected components
//! that are solved one by one. Each component must have as many independent
//! equations as unknowns; otherwise the error names it.

use crate::linkage::{BodyId, Joint, JointId, JointKind, Linkage, WheelId};
use crate::lu::SmallLu;
use crate::motion::PlanFactor;
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Rotation3, Unit, Vector3};

/// Pose of one body: `x = rotation · p + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPose {
    /// Rotation.
    pub rotation: Matrix3<f64>,
    /// Translation, m.
    pub translation: Vector3<f64>,
}

impl BodyPose {
    /// The design position (identity).
    pub fn identity() -> Self {
        BodyPose {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }
    /// A design-position point, moved.
    pub fn point(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * p.coords + self.translation)
    }
    /// A design-position direction, turned.
    pub fn dir(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * v
    }
}

/// Poses of every body (index by [`BodyId`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// One per body; the ground is always the identity.
    pub bodies: Vec<BodyPose>,
}

impl Pose {
    /// Every body at its design position.
    pub fn design(l: &Linkage) -> Pose {
        Pose {
            bodies: vec![BodyPose::identity(); l.bodies.len()],
        }
    }
    /// Pose of a body.
    pub fn body(&self, b: BodyId) -> &BodyPose {
        &self.bodies[b.0]
    }
}

/// A driven coordinate: one scalar equation `g(pose) = value`.
#[derive(Debug, Clone, PartialEq)]
pub enum Driver {
    /// Relative rotation of body b w.r.t. body a about a revolute or
    /// cylindrical joint's axis, rad, from the design position.
    JointAngle {
        /// Joint.
        joint: JointId,
        /// Angle, rad.
        angle_rad: f64,
    },
    /// Slide of a prismatic or cylindrical joint along its axis, m.
    JointSlide {
        /// Joint.
        joint: JointId,
        /// Travel, m.
        travel_m: f64,
    },
    /// Global z of a body point (wheel travel: the wheel centre's height).
    PointHeight {
        /// Body.
        body: BodyId,
        /// Design-position point.
        point: Point3<f64>,
        /// Height, m.
        z_m: f64,
    },
    /// Distance between points of two bodies (spring length).
    Distance {
        /// Bodies.
        bodies: [BodyId; 2],
        /// Design-position points.
        points: [Point3<f64>; 2],
        /// Length, m.
        length_m: f64,
    },
    /// The lowest point of a wheel's torus lies on the plane
    /// `n · x = offset` (a road plane seen from the body).
    WheelOnPlane {
        /// Wheel.
        wheel: WheelId,
        /// Plane normal (up, global).
        normal: Unit<Vector3<f64>>,
        /// Plane offset, m.
        offset_m: f64,
    },
}

impl Driver {
    /// The driver of `joint` at its design position: its slide (travel
    /// 0) when `slide`, else its angle (0 rad).
    pub fn at_design(joint: JointId, slide: bool) -> Driver {
        if slide {
            Driver::JointSlide {
                joint,
                travel_m: 0.0,
            }
        } else {
            Driver::JointAngle {
                joint,
                angle_rad: 0.0,
            }
        }
    }

    /// [`Driver::at_design`] with the kind the joint asks for: a slide for
    /// a prismatic joint, an angle for any other.
    pub fn design_of(l: &Linkage, joint: JointId) -> Driver {
        Driver::at_design(joint, l.joints[joint.0].kind == JointKind::Prismatic)
    }
}

/// What to solve for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseInput {
    /// Driven coordinates.
    pub drivers: Vec<Driver>,
}

/// Solver settings; defaults documented per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    /// Converged when every residual is below this (m or dimensionless).
    /// Default 1e-10: an order below the 1e-9 m closure promised.
    pub tolerance: f64,
    /// Newton iterations per component. Default 40.
    pub max_iterations: usize,
    /// Largest rotation of any body from the warm start in one solve, rad,
    /// before the pose is declared to be on another assembly branch. Default
    /// 0.6 rad (34°): sweeps step far less.
    pub max_branch_jump_rad: f64,
    /// Pivot ratio of the LU factor below which the Jacobian is singular
    /// (toggle, lock-out). Default 1e-10.
    pub singular_ratio: f64,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            tolerance: 1e-10,
            max_iterations: 40,
            max_branch_jump_rad: 0.6,
            singular_ratio: 1e-10,
        }
    }
}

/// A solved pose with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedPose {
    /// Poses.
    pub pose: Pose,
    /// Newton iterations (summed over components).
    pub iterations: usize,
    /// Largest closure residual after the solve (joints, distances, drivers).
    pub max_residual: f64,
}

/// Why a pose could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// Newton did not converge.
    #[error(
        "pose `{pose}`: no convergence after {iterations} iterations; largest residual {residual:.3e} in `{worst}`"
    )]
    NotConverged {
        /// Pose label.
        pose: String,
        /// Iterations done.
        iterations: usize,
        /// Residual left.
        residual: f64,
        /// Worst equation.
        worst: String,
    },
    /// The Jacobian is singular: a toggle / lock-out position.
    #[error("pose `{pose}`: singular Jacobian (toggle or lock-out) in the loop of {bodies}")]
    Singular {
        /// Pose label.
        pose: String,
        /// Bodies of the component.
        bodies: String,
    },
    /// The solution jumped to another assembly branch.
    #[error(
        "pose `{pose}`: body `{body}` turned {angle_deg:.1}° from the warm start — another assembly branch"
    )]
    WrongBranch {
        /// Pose label.
        pose: String,
        /// Body.
        body: String,
        /// Rotation, deg.
        angle_deg: f64,
    },
    /// Unknowns and equations do not match.
    #[error(
        "pose `{pose}`: bodies {bodies} have {unknowns} unknowns but {equations} equations — {hint}"
    )]
    Count {
        /// Pose label.
        pose: String,
        /// Bodies.
        bodies: String,
        /// Unknowns.
        unknowns: usize,
        /// Equations.
        equations: usize,
        /// What to do.
        hint: String,
    },
    /// A driver refers to a joint of the wrong kind.
    #[error("driver on joint `{joint}`: {problem}")]
    BadDriver {
        /// Joint.
        joint: String,
        /// Problem.
        problem: String,
    },
    /// An input that does not fit the linkage (ids out of range, a warm
    /// start of another linkage).
    #[error("input does not fit the linkage: {0}")]
    BadInput(String),
}

/// One scalar equation: which bodies it touches and how to evaluate it.
#[derive(Debug, Clone)]
pub(crate) enum Eq {
    /// Component `k` of joint `j`'s constraint block.
    Joint(usize, usize),
    /// Distance constraint.
    Dist(usize),
    /// Driver.
    Drive(usize),
}

/// Residual and gradients (w.r.t. [δt, δθ] of each of up to two bodies).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Row {
    pub(crate) value: f64,
    pub(crate) grads: [(usize, [f64; 6]); 2],
}

fn g(dt: Vector3<f64>, dth: Vector3<f64>) -> [f64; 6] {
    [dt.x, dt.y, dt.z, dth.x, dth.y, dth.z]
}

/// What equation `k` of a joint's block constrains (shared by the
/// residuals and their velocity-product terms, `crate::motion`).
pub(crate) enum JointEquation<'a> {
    /// Component `k` of the joint point's separation, `(x_a − x_b)·e_k`.
    Point(usize),
    /// `(R_a u)·(R_b v)`.
    Dot(&'a Vector3<f64>, &'a Vector3<f64>),
    /// `(x_b − x_a)·(R_a w)`.
    Slide(&'a Vector3<f64>),
}

/// The equation `k` of joint `jt`.
pub(crate) fn joint_equation(jt: &Joint, k: usize) -> JointEquation<'_> {
    use JointEquation::{Dot, Point, Slide};
    match (jt.kind, k) {
        (JointKind::Spherical | JointKind::Revolute | JointKind::Universal, 0..=2) => Point(k),
        (JointKind::Revolute, 3) | (JointKind::Cylindrical, 0) => Dot(&jt.perp1, &jt.axis),
        (JointKind::Revolute, 4) | (JointKind::Cylindrical, 1) => Dot(&jt.perp2, &jt.axis),
        (JointKind::Universal, 3) => Dot(&jt.axis, &jt.axis2),
        (JointKind::Prismatic, 0) => Dot(&jt.perp1, &jt.axis),
        (JointKind::Prismatic, 1) => Dot(&jt.perp2, &jt.axis),
        (JointKind::Prismatic, 2) => Dot(&jt.perp1, &jt.perp2),
        (JointKind::Prismatic, 3) | (JointKind::Cylindrical, 2) => Slide(&jt.perp1),
        (JointKind::Prismatic, _) | (JointKind::Cylindrical, _) => Slide(&jt.perp2),
        _ => Point(k.min(2)),
    }
}

/// Evaluates one equation.
pub(crate) fn row(l: &Linkage, pose: &Pose, inp: &PoseInput, eq: &Eq) -> Row {
    let zero = Vector3::zeros();
    match *eq {
        Eq::Joint(j, k) => {
            let jt = &l.joints[j];
            let [a, b] = jt.bodies;
            let (pa, pb) = (pose.body(a), pose.body(b));
            let ra = pa.rotation * jt.at.coords;
            let rb = pb.rotation * jt.at.coords;
            let xa = ra + pa.translation;
            let xb = rb + pb.translation;
            let point_rows = |k: usize| {
                let e = Vector3::ith(k, 1.0);
                // (x_a − x_b)·e
                Row {
                    value: (xa - xb)[k],
                    grads: [(a.0, g(e, ra.cross(&e))), (b.0, g(-e, -rb.cross(&e)))],
                }
            };
            // dot(R_a u, R_b v) rows.
            let dot_row = |u: &Vector3<f64>, v: &Vector3<f64>| {
                let (da, db) = (pa.rotation * u, pb.rotation * v);
                Row {
                    value: da.dot(&db),
                    grads: [(a.0, g(zero, da.cross(&db))), (b.0, g(zero, db.cross(&da)))],
                }
            };
            // (x_b − x_a)·(R_a w) rows.
            let slide_row = |w: &Vector3<f64>| {
                let wa = pa.rotation * w;
                let d = xb - xa;
                Row {
                    value: d.dot(&wa),
                    grads: [
                        (a.0, g(-wa, -ra.cross(&wa) + wa.cross(&d))),
                        (b.0, g(wa, rb.cross(&wa))),
                    ],
                }
            };
            match joint_equation(jt, k) {
                JointEquation::Point(k) => point_rows(k),
                JointEquation::Dot(u, v) => dot_row(u, v),
                JointEquation::Slide(w) => slide_row(w),
            }
        }
        Eq::Dist(d) => {
            let dc = &l.distances[d];
            distance_row(pose, dc.bodies, &dc.points, dc.length_m)
        }
        Eq::Drive(i) => match &inp.drivers[i] {
            Driver::JointAngle { joint, angle_rad } => {
                let jt = &l.joints[joint.0];
                let [a, b] = jt.bodies;
                let (pa, pb) = (pose.body(a), pose.body(b));
                let a1 = pa.rotation * jt.perp1;
                let b1 = pb.rotation * jt.perp1;
                let ua = pa.rotation * jt.axis;
                let s = a1.cross(&b1).dot(&ua);
                let c = a1.dot(&b1);
                let ds_a = a1.cross(&b1.cross(&ua)) + ua.cross(&a1.cross(&b1));
                let ds_b = b1.cross(&ua.cross(&a1));
                let dc_a = a1.cross(&b1);
                let dc_b = b1.cross(&a1);
                let den = s * s + c * c;
                let ga = (ds_a * c - dc_a * s) / den;
                let gb = (ds_b * c - dc_b * s) / den;
                let mut val = s.atan2(c) - angle_rad;
                // Wrap to (−π, π].
                val = (val + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                Row {
                    value: val,
                    grads: [(a.0, g(zero, ga)), (b.0, g(zero, gb))],
                }
            }
            Driver::JointSlide { joint, travel_m } => {
                let jt = &l.joints[joint.0];
                let [a, b] = jt.bodies;
                let (pa, pb) = (pose.body(a), pose.body(b));
                let ra = pa.rotation * jt.at.coords;
                let rb = pb.rotation * jt.at.coords;
                let d = (rb + pb.translation) - (ra + pa.translation);
                let wa = pa.rotation * jt.axis;
                Row {
                    value: d.dot(&wa) - travel_m,
                    grads: [
                        (a.0, g(-wa, -ra.cross(&wa) + wa.cross(&d))),
                        (b.0, g(wa, rb.cross(&wa))),
                    ],
                }
            }
            Driver::PointHeight { body, point, z_m } => {
                let p = pose.body(*body);
                let r = p.rotation * point.coords;
                let e = Vector3::z();
                Row {
                    value: r.z + p.translation.z - z_m,
                    grads: [(body.0, g(e, r.cross(&e))), (0, [0.0; 6])],
                }
            }
            Driver::Distance {
                bodies,
                points,
                length_m,
            } => distance_row(pose, *bodies, points, *length_m),
            Driver::WheelOnPlane {
                wheel,
                normal,
                offset_m,
            } => {
                let w = &l.wheels[wheel.0];
                let p = pose.body(w.body);
                let n = normal.into_inner();
                let rc = p.rotation * w.center.coords;
                let c = rc + p.translation;
                let a = p.rotation * w.spin_axis;
                let na = n.dot(&a);
                let sq = (1.0 - na * na).max(1e-12).sqrt();
                let rr = w.radius_m - w.crown_radius_m;
                let value = n.dot(&c) - rr * sq - w.crown_radius_m - offset_m;
                let dth = rc.cross(&n) + a.cross(&n) * (rr * na / sq);
                Row {
                    value,
                    grads: [(w.body.0, g(n, dth)), (0, [0.0; 6])],
                }
            }
        },
    }
}

fn distance_row(pose: &Pose, bodies: [BodyId; 2], points: &[Point3<f64>; 2], length: f64) -> Row {
    let (pa, pb) = (pose.body(bodies[0]), pose.body(bodies[1]));
    let ra = pa.rotation * points[0].coords;
    let rb = pb.rotation * points[1].coords;
    let d = (rb + pb.translation) - (ra + pa.translation);
    let len = d.norm().max(1e-15);
    let n = d / len;
    Row {
        value: len - length,
        grads: [
            (bodies[0].0, g(-n, -ra.cross(&n))),
            (bodies[1].0, g(n, rb.cross(&n))),
        ],
    }
}

fn eq_name(l: &Linkage, inp: &PoseInput, eq: &Eq) -> String {
    match *eq {
        Eq::Joint(j, k) => format!("joint {} (equation {})", l.joints[j].name, k + 1),
        Eq::Dist(d) => format!("link {} (length)", l.distances[d].name),
        Eq::Drive(i) => format!("driver {} ({:?})", i + 1, driver_kind(&inp.drivers[i])),
    }
}

fn driver_kind(d: &Driver) -> &'static str {
    match d {
        Driver::JointAngle { .. } => "joint angle",
        Driver::JointSlide { .. } => "joint slide",
        Driver::PointHeight { .. } => "point height",
        Driver::Distance { .. } => "distance",
        Driver::WheelOnPlane { .. } => "wheel on plane",
    }
}

/// Bodies an equation touches (ground excluded, deduplicated).
fn eq_bodies(l: &Linkage, inp: &PoseInput, eq: &Eq) -> Vec<usize> {
    let v: Vec<usize> = match *eq {
        Eq::Joint(j, _) => l.joints[j].bodies.iter().map(|b| b.0).collect(),
        Eq::Dist(d) => l.distances[d].bodies.iter().map(|b| b.0).collect(),
        Eq::Drive(i) => match &inp.drivers[i] {
            Driver::JointAngle { joint, .. } | Driver::JointSlide { joint, .. } => {
                l.joints[joint.0].bodies.iter().map(|b| b.0).collect()
            }
            Driver::PointHeight { body, .. } => vec![body.0],
            Driver::Distance { bodies, .. } => bodies.iter().map(|b| b.0).collect(),
            Driver::WheelOnPlane { wheel, .. } => vec![l.wheels[wheel.0].body.0],
        },
    };
    let mut v: Vec<usize> = v.into_iter().filter(|b| *b != 0).collect();
    v.sort_unstable();
    v.dedup();
    v
}

pub(crate) fn all_equations(l: &Linkage, inp: &PoseInput) -> Vec<Eq> {
    let mut eqs = Vec::new();
    for (j, jt) in l.joints.iter().enumerate() {
        for k in 0..jt.kind.constraints() {
            eqs.push(Eq::Joint(j, k));
        }
    }
    for d in 0..l.distances.len() {
        eqs.push(Eq::Dist(d));
    }
    for i in 0..inp.drivers.len() {
        eqs.push(Eq::Drive(i));
    }
    eqs
}

fn validate_drivers(l: &Linkage, inp: &PoseInput) -> Result<(), SolveError> {
    let nb = l.bodies.len();
    for d in &inp.drivers {
        let bad = SolveError::BadInput;
        match d {
            Driver::PointHeight { body, .. } if body.0 >= nb => {
                return Err(bad(format!("body id {} does not exist", body.0)));
            }
            Driver::Distance { bodies, .. } if bodies.iter().any(|b| b.0 >= nb) => {
                return Err(bad("a body id does not exist".into()));
            }
            Driver::WheelOnPlane { wheel, .. } if wheel.0 >= l.wheels.len() => {
                return Err(bad(format!("wheel id {} does not exist", wheel.0)));
            }
            _ => {}
        }
        if let Driver::JointAngle { joint, .. } | Driver::JointSlide { joint, .. } = d {
            let Some(jt) = l.joints.get(joint.0) else {
                return Err(SolveError::BadDriver {
                    joint: format!("#{}", joint.0),
                    problem: "no such joint".into(),
                });
            };
            let ok = match d {
                Driver::JointAngle { .. } => {
                    matches!(jt.kind, JointKind::Revolute | JointKind::Cylindrical)
                }
                _ => matches!(jt.kind, JointKind::Prismatic | JointKind::Cylindrical),
            };
            if !ok {
                return Err(SolveError::BadDriver {
                    joint: jt.name.clone(),
                    problem: format!(
                        "a {} driver does not apply to a {:?} joint",
                        driver_kind(d),
                        jt.kind
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Applies an increment to a body pose.
fn apply(p: &mut BodyPose, dt: Vector3<f64>, dth: Vector3<f64>) {
    let r = Rotation3::new(dth);
    p.rotation = r.matrix() * p.rotation;
    p.translation += dt;
}

/// Re-orthonormalises a rotation matrix (guards drift over long sweeps).
fn orthonormalize(m: &mut Matrix3<f64>) {
    // Gram–Schmidt on the columns; the third is the cross product, so the
    // result is a proper rotation.
    let c0 = m.column(0).normalize();
    let c1 = m.column(1) - c0 * c0.dot(&m.column(1));
    let c1 = c1.normalize();
    let c2 = c0.cross(&c1);
    *m = Matrix3::from_columns(&[c0, c1, c2]);
}

/// Identity of a driver for plan reuse: its kind and the ids it refers to
/// (values excluded).
fn driver_key(d: &Driver) -> (u8, usize) {
    match d {
        Driver::JointAngle { joint, .. } => (0, joint.0),
        Driver::JointSlide { joint, .. } => (1, joint.0),
        Driver::PointHeight { body, .. } => (2, body.0),
        Driver::Distance { bodies, .. } => (3, bodies[0].0 * 65_536 + bodies[1].0),
        Driver::WheelOnPlane { wheel, .. } => (4, wheel.0),
    }
}

/// A closed-form placement: `child` turns about `joint` of a known `parent`.
#[derive(Debug, Clone)]
pub(crate) struct Placement {
    driver: usize,
    joint: usize,
    parent: usize,
    pub(crate) child: usize,
    sign: f64,
    /// The equations the placement satisfies (the joint's and the driver's).
    pub(crate) eqs: Vec<usize>,
}

/// A connected set of unknown bodies with its equations.
#[derive(Debug, Clone)]
pub(crate) struct Component {
    pub(crate) members: Vec<usize>,
    pub(crate) eqs: Vec<usize>,
}

/// What a solve does for a given linkage and driver structure, computed once
/// and reused for every pose of a sweep: the equations, the closed-form
/// placements and the components Newton solves.
#[derive(Debug, Clone)]
pub struct SolvePlan {
    /// The linkage the plan was made for.
    shape: PlanShape,
    pub(crate) eqs: Vec<Eq>,
    keys: Vec<(u8, usize)>,
    pub(crate) placements: Vec<Placement>,
    /// Equations satisfied by the closed-form placements (checked after each solve).
    placed: Vec<usize>,
    pub(crate) components: Vec<Component>,
}

impl SolvePlan {
    /// Plans the solve of `inp`'s driver structure (its values do not matter).
    pub fn new(l: &Linkage, inp: &PoseInput, label: &str) -> Result<SolvePlan, SolveError> {
        validate_drivers(l, inp)?;
        let nb = l.bodies.len();
        let eqs = all_equations(l, inp);
        let mut known = vec![false; nb];
        known[0] = true;
        let mut used = vec![false; eqs.len()];
        let mut placements = Vec::new();
        loop {
            let mut progress = false;
            for (i, d) in inp.drivers.iter().enumerate() {
                let Driver::JointAngle { joint, .. } = d else {
                    continue;
                };
                let jt = &l.joints[joint.0];
                if jt.kind != JointKind::Revolute {
                    continue;
                }
                let [a, b] = jt.bodies;
                let (parent, child, sign) = if known[a.0] && !known[b.0] {
                    (a.0, b.0, 1.0)
                } else if known[b.0] && !known[a.0] {
                    (b.0, a.0, -1.0)
                } else {
                    continue;
                };
                known[child] = true;
                let mut own = Vec::new();
                for (k, e) in eqs.iter().enumerate() {
                    match e {
                        Eq::Drive(x) if *x == i => own.push(k),
                        Eq::Joint(jj, _) if *jj == joint.0 => own.push(k),
                        _ => {}
                    }
                }
                for k in &own {
                    used[*k] = true;
                }
                placements.push(Placement {
                    driver: i,
                    joint: joint.0,
                    parent,
                    child,
                    sign,
                    eqs: own,
                });
                progress = true;
            }
            if !progress {
                break;
            }
        }
        let pairs: Vec<Vec<usize>> = eqs.iter().map(|e| eq_bodies(l, inp, e)).collect();
        let mut comp = vec![usize::MAX; nb];
        let mut components = Vec::new();
        for start in 1..nb {
            if known[start] || comp[start] != usize::MAX {
                continue;
            }
            let c = components.len();
            let mut stack = vec![start];
            comp[start] = c;
            while let Some(v) = stack.pop() {
                for (bs, _) in pairs.iter().zip(&used).filter(|(_, u)| !**u) {
                    if bs.contains(&v) {
                        for &b in bs {
                            if !known[b] && comp[b] == usize::MAX {
                                comp[b] = c;
                                stack.push(b);
                            }
                        }
                    }
                }
            }
            let members: Vec<usize> = (1..nb).filter(|b| comp[*b] == c).collect();
            let ceqs: Vec<usize> = (0..eqs.len())
                .filter(|k| !used[*k] && pairs[*k].iter().any(|b| comp[*b] == c))
                .collect();
            let n = 6 * members.len();
            if ceqs.len() < n {
                return Err(SolveError::Count {
                    pose: label.into(),
                    bodies: body_names(l, &members),
                    unknowns: n,
                    equations: ceqs.len(),
                    hint: format!(
                        "{} coordinate(s) are free: add drivers (travel, steer, co-link angle...)",
                        n - ceqs.len()
                    ),
                });
            }
            components.push(Component { members, eqs: ceqs });
        }
        // Checked after each solve: the placements' own equations and any
        // equation no component solves (a redundant constraint among ground
        // and placed bodies).
        let in_component: Vec<bool> = (0..eqs.len())
            .map(|k| components.iter().any(|c| c.eqs.contains(&k)))
            .collect();
        let placed = (0..eqs.len())
            .filter(|k| used[*k] || !in_component[*k])
            .collect();
        Ok(SolvePlan {
            shape: PlanShape::of(l),
            eqs,
            keys: inp.drivers.iter().map(driver_key).collect(),
            placements,
            placed,
            components,
        })
    }

    /// Whether this plan applies to `inp` (same drivers on the same items).
    pub fn fits(&self, inp: &PoseInput) -> bool {
        self.keys.len() == inp.drivers.len()
            && self
                .keys
                .iter()
                .zip(&inp.drivers)
                .all(|(k, d)| *k == driver_key(d))
    }

    /// Whether this plan was made for `l` (its bodies, joints and distance
    /// constraints) and applies to `inp`.
    pub fn matches(&self, l: &Linkage, inp: &PoseInput) -> bool {
        self.fits(inp) && self.shape.is_of(l)
    }
}

/// The structure of a linkage a plan indexes into.
#[derive(Debug, Clone, PartialEq)]
struct PlanShape {
    bodies: usize,
    joints: Vec<(JointKind, [usize; 2])>,
    distances: Vec<[usize; 2]>,
}

impl PlanShape {
    fn of(l: &Linkage) -> PlanShape {
        PlanShape {
            bodies: l.bodies.len(),
            joints: l
                .joints
                .iter()
                .map(|j| (j.kind, [j.bodies[0].0, j.bodies[1].0]))
                .collect(),
            distances: l
                .distances
                .iter()
                .map(|d| [d.bodies[0].0, d.bodies[1].0])
                .collect(),
        }
    }

    fn is_of(&self, l: &Linkage) -> bool {
        self.bodies == l.bodies.len()
            && self.joints.len() == l.joints.len()
            && self.distances.len() == l.distances.len()
            && self
                .joints
                .iter()
                .zip(&l.joints)
                .all(|((k, b), j)| *k == j.kind && b[0] == j.bodies[0].0 && b[1] == j.bodies[1].0)
            && self
                .distances
                .iter()
                .zip(&l.distances)
                .all(|(b, d)| b[0] == d.bodies[0].0 && b[1] == d.bodies[1].0)
    }
}

fn body_names(l: &Linkage, members: &[usize]) -> String {
    members
        .iter()
        .map(|b| format!("`{}`", l.bodies[*b]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Solves a pose starting from `warm` (use [`Pose::design`] for a cold start).
pub fn solve_pose(
    l: &Linkage,
    inp: &PoseInput,
    warm: &Pose,
    params: &SolverParams,
    label: &str,
) -> Result<SolvedPose, SolveError> {
    let plan = SolvePlan::new(l, inp, label)?;
    solve_planned(l, &plan, inp, warm, params, label)
}

/// Factorisations kept between the poses of a sweep: the chord steps of the
/// next pose start from the previous pose's Jacobian factor, refreshed only
/// when convergence slows (a tenfold residual drop per step is required).
#[derive(Debug, Clone, Default)]
pub struct SolveCache {
    pub(crate) lus: Vec<Option<SmallLu>>,
}

/// Solves a pose with a plan made for the same driver structure.
pub fn solve_planned(
    l: &Linkage,
    plan: &SolvePlan,
    inp: &PoseInput,
    warm: &Pose,
    params: &SolverParams,
    label: &str,
) -> Result<SolvedPose, SolveError> {
    solve_cached(
        l,
        plan,
        &mut SolveCache::default(),
        inp,
        warm,
        params,
        label,
    )
}

/// [`solve_planned`] reusing (and updating) factorisations from `cache`.
pub fn solve_cached(
    l: &Linkage,
    plan: &SolvePlan,
    cache: &mut SolveCache,
    inp: &PoseInput,
    warm: &Pose,
    params: &SolverParams,
    label: &str,
) -> Result<SolvedPose, SolveError> {
    if !plan.matches(l, inp) {
        return solve_pose(l, inp, warm, params, label);
    }
    solve_inner(l, plan, cache, inp, warm, params, label, None)
}

/// [`solve_cached`], then the driven Jacobian at the solved pose factorised
/// along the plan ([`SolvePlan::factor`]) from the equations Newton
/// evaluated last (no extra pass over them); the factors of the Newton
/// components replace the cached chord factors.
pub fn solve_factored(
    l: &Linkage,
    plan: &SolvePlan,
    cache: &mut SolveCache,
    inp: &PoseInput,
    warm: &Pose,
    params: &SolverParams,
    label: &str,
) -> Result<(SolvedPose, PlanFactor), SolveError> {
    if !plan.matches(l, inp) {
        // As `solve_cached`: a plan of another structure is replaced.
        let fresh = SolvePlan::new(l, inp, label)?;
        return solve_factored(
            l,
            &fresh,
            &mut SolveCache::default(),
            inp,
            warm,
            params,
            label,
        );
    }
    let mut rows = vec![None; plan.eqs.len()];
    let s = solve_inner(l, plan, cache, inp, warm, params, label, Some(&mut rows))?;
    let rows = rows
        .into_iter()
        .enumerate()
        .map(|(k, r)| r.unwrap_or_else(|| row(l, &s.pose, inp, &plan.eqs[k])))
        .collect::<Vec<_>>();
    let f = plan.factor_rows(l, inp, &rows, params.singular_ratio, label)?;
    for (ci, lu) in f.component_lus().enumerate() {
        if let (Some(slot), Some(lu)) = (cache.lus.get_mut(ci), lu) {
            *slot = Some(lu.clone());
        }
    }
    Ok((s, f))
}

/// The solve of [`solve_cached`] for a plan that fits; with `keep`, the
/// equations at the solved pose are stored there (by equation index).
#[allow(clippy::too_many_arguments)]
fn solve_inner(
    l: &Linkage,
    plan: &SolvePlan,
    cache: &mut SolveCache,
    inp: &PoseInput,
    warm: &Pose,
    params: &SolverParams,
    label: &str,
    mut keep: Option<&mut Vec<Option<Row>>>,
) -> Result<SolvedPose, SolveError> {
    if warm.bodies.len() != l.bodies.len() {
        return Err(SolveError::BadInput(format!(
            "the warm start has {} body poses, the linkage {} bodies",
            warm.bodies.len(),
            l.bodies.len()
        )));
    }
    if cache.lus.len() != plan.components.len() {
        cache.lus = vec![None; plan.components.len()];
    }
    let nb = l.bodies.len();
    let mut pose = warm.clone();
    pose.bodies[0] = BodyPose::identity();
    for p in &plan.placements {
        let Driver::JointAngle { angle_rad, .. } = inp.drivers[p.driver] else {
            continue;
        };
        let jt = &l.joints[p.joint];
        let pp = pose.bodies[p.parent];
        let axis = Unit::new_normalize(pp.rotation * jt.axis);
        let rel = Rotation3::from_axis_angle(&axis, p.sign * angle_rad);
        let rot = rel.matrix() * pp.rotation;
        let x = pp.point(&jt.at);
        pose.bodies[p.child] = BodyPose {
            rotation: rot,
            translation: x.coords - rot * jt.at.coords,
        };
    }
    let mut iterations = 0;
    let mut worst_component: f64 = 0.0;
    for (ci_comp, c) in plan.components.iter().enumerate() {
        let n = 6 * c.members.len();
        let m = c.eqs.len();
        let mut local = vec![usize::MAX; nb];
        for (ci, b) in c.members.iter().enumerate() {
            local[*b] = ci;
        }
        let col = |b: usize| (local[b] != usize::MAX).then(|| local[b]);
        let mut rows: Vec<Row> = Vec::with_capacity(m);
        let mut rhs = DVector::<f64>::zeros(m);
        // The component's Jacobian (row-major) from the rows' gradients.
        let assemble = |rows: &[Row]| {
            let mut jac = vec![0.0; m * n];
            for (k, r) in rows.iter().enumerate() {
                for (b, gr) in &r.grads {
                    if let Some(ci) = col(*b) {
                        for q in 0..6 {
                            jac[k * n + 6 * ci + q] += gr[q];
                        }
                    }
                }
            }
            jac
        };
        let mut last_res = f64::INFINITY;
        let mut prev_res = f64::INFINITY;
        let mut lu = cache.lus[ci_comp].take();
        let mut fresh = false;
        let mut converged = false;
        let mut worst = 0;
        for _ in 0..params.max_iterations {
            rows.clear();
            let mut res = 0.0_f64;
            for (k, &e) in c.eqs.iter().enumerate() {
                let r = row(l, &pose, inp, &plan.eqs[e]);
                if r.value.is_nan() {
                    res = f64::NAN;
                    worst = k;
                } else if r.value.abs() > res {
                    res = r.value.abs();
                    worst = k;
                }
                rhs[k] = -r.value;
                rows.push(r);
            }
            last_res = res;
            if !res.is_finite() {
                return Err(SolveError::NotConverged {
                    pose: label.into(),
                    iterations,
                    residual: res,
                    worst: eq_name(l, inp, &plan.eqs[c.eqs[worst]]),
                });
            }
            if res < params.tolerance {
                converged = true;
                worst_component = worst_component.max(res);
                if let Some(k) = keep.as_deref_mut() {
                    for (r, &e) in rows.iter().zip(&c.eqs) {
                        if let Some(slot) = k.get_mut(e) {
                            *slot = Some(*r);
                        }
                    }
                }
                break;
            }
            iterations += 1;
            let singular = || SolveError::Singular {
                pose: label.into(),
                bodies: body_names(l, &c.members),
            };
            let step = if m == n {
                // Chord (modified Newton) steps: the LU factor is reused while
                // the residual falls at least tenfold per step, and refreshed
                // otherwise; near a warm start one factorisation usually does.
                let stale = lu.as_ref().is_none_or(|f| f.order() != n);
                if stale || res > 0.1 * prev_res || (iterations > 6 && !fresh) {
                    fresh = true;
                    let f = SmallLu::new(n, assemble(&rows));
                    if f.is_singular(params.singular_ratio) {
                        return Err(singular());
                    }
                    lu = Some(f);
                }
                prev_res = res;
                lu.as_ref().map(|f| {
                    f.solve(rhs.as_mut_slice());
                    rhs.clone()
                })
            } else {
                // Overdetermined but consistent (redundant constraints): least squares.
                let jac = DMatrix::from_row_slice(m, n, &assemble(&rows));
                if jac.iter().any(|x| !x.is_finite()) {
                    return Err(singular());
                }
                let Some(svd) = svd_bounded(jac, true, true) else {
                    return Err(singular());
                };
                let smax = svd.singular_values.max();
                if svd.rank(params.singular_ratio * smax) < n {
                    return Err(singular());
                }
                svd.solve(&rhs, params.singular_ratio * smax).ok()
            };
            let Some(step) = step else {
                return Err(singular());
            };
            for (ci, b) in c.members.iter().enumerate() {
                let dt = Vector3::new(step[6 * ci], step[6 * ci + 1], step[6 * ci + 2]);
                let dth = Vector3::new(step[6 * ci + 3], step[6 * ci + 4], step[6 * ci + 5]);
                apply(&mut pose.bodies[*b], dt, dth);
            }
        }
        if !converged {
            return Err(SolveError::NotConverged {
                pose: label.into(),
                iterations,
                residual: last_res,
                worst: eq_name(l, inp, &plan.eqs[c.eqs[worst]]),
            });
        }
        cache.lus[ci_comp] = lu;
    }
    for b in pose.bodies.iter_mut().skip(1) {
        orthonormalize(&mut b.rotation);
    }
    // Branch check against the warm start.
    for b in 1..nb {
        let rel = pose.bodies[b].rotation * warm.bodies[b].rotation.transpose();
        let cosang = ((rel.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
        let angle = cosang.acos();
        if angle > params.max_branch_jump_rad {
            return Err(SolveError::WrongBranch {
                pose: label.into(),
                body: l.bodies[b].clone(),
                angle_deg: angle.to_degrees(),
            });
        }
    }
    // Newton's components converged below the tolerance at their last
    // evaluation; the closed-form placements are checked here.
    let max_residual = plan
        .placed
        .iter()
        .map(|k| {
            let r = row(l, &pose, inp, &plan.eqs[*k]);
            if let Some(slot) = keep.as_deref_mut().and_then(|v| v.get_mut(*k)) {
                *slot = Some(r);
            }
            r.value.abs()
        })
        .fold(worst_component, f64::max);
    if max_residual.is_nan() || max_residual >= 10.0 * params.tolerance {
        return Err(SolveError::NotConverged {
            pose: label.into(),
            iterations,
            residual: max_residual,
            worst: "closure check".into(),
        });
    }
    Ok(SolvedPose {
        pose,
        iterations,
        max_residual,
    })
}

/// Whether a pose and an input belong to this linkage (the functions below
/// return empty results otherwise instead of indexing out of range).
pub(crate) fn fits(l: &Linkage, inp: &PoseInput, pose: &Pose) -> bool {
    pose.bodies.len() == l.bodies.len() && validate_drivers(l, inp).is_ok()
}

/// Iteration budget of every singular value decomposition: nalgebra's
/// `svd()` iterates without bound and never returns on a matrix with a NaN
/// or an overflowing entry (issue 18: a hardpoint at 1e300 hung
/// `trike kinematics`). Implicit-shift QR needs a few sweeps per singular
/// value; 100 per singular value plus 100 is far above what a finite
/// matrix of this crate's sizes takes.
pub fn svd_iteration_budget(nrows: usize, ncols: usize) -> usize {
    100 * nrows.min(ncols) + 100
}

/// Singular value decomposition with a bounded iteration count: `None` when
/// the matrix has a non-finite entry or the iteration does not converge
/// within [`svd_iteration_budget`].
pub fn svd_bounded(
    m: DMatrix<f64>,
    compute_u: bool,
    compute_v: bool,
) -> Option<nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    if m.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let budget = svd_iteration_budget(m.nrows(), m.ncols());
    m.try_svd(compute_u, compute_v, 5.0 * f64::EPSILON, budget)
}

/// Numerical rank of a matrix (singular values above `1e-9` of the
/// largest); `None` when the decomposition fails ([`svd_bounded`]).
fn numeric_rank(m: DMatrix<f64>) -> Option<usize> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Some(0);
    }
    let svd = svd_bounded(m, false, false)?;
    let smax = svd.singular_values.max();
    Some(
        svd.singular_values
            .iter()
            .filter(|s| **s > 1e-9 * smax.max(1e-300))
            .count(),
    )
}

/// Absolute residual of every closure equation and driver at a pose; empty
/// when the pose or input does not fit the linkage.
pub fn residuals(l: &Linkage, inp: &PoseInput, pose: &Pose) -> Vec<f64> {
    if !fits(l, inp, pose) {
        return Vec::new();
    }
    all_equations(l, inp)
        .iter()
        .map(|e| row(l, pose, inp, e).value.abs())
        .collect()
}

/// Full Jacobian of closure equations (rows) and drivers w.r.t. the
/// increments of every non-ground body (columns), at a pose.
pub fn jacobian(l: &Linkage, inp: &PoseInput, pose: &Pose) -> DMatrix<f64> {
    if !fits(l, inp, pose) {
        return DMatrix::zeros(0, l.unknown_count());
    }
    let eqs = all_equations(l, inp);
    let n = l.unknown_count();
    let mut jac = DMatrix::<f64>::zeros(eqs.len(), n);
    for (k, e) in eqs.iter().enumerate() {
        let r = row(l, pose, inp, e);
        for (b, gr) in &r.grads {
            if *b == 0 {
                continue;
            }
            for m in 0..6 {
                jac[(k, 6 * (b - 1) + m)] += gr[m];
            }
        }
    }
    jac
}

/// Numeric mobility at a pose: unknowns minus the rank of the closure
/// Jacobian (drivers excluded). Counts the DoF of the *reduced* linkage; add
/// one per reduced S–S link and S–P–S dyad for the passive spins.
///
/// # Errors
/// [`SolveError::BadInput`] when the Jacobian has a non-finite entry (a
/// point or axis that overflows) or its decomposition does not converge.
pub fn numeric_mobility(l: &Linkage, pose: &Pose) -> Result<usize, SolveError> {
    let j = jacobian(l, &PoseInput::default(), pose);
    if j.nrows() == 0 {
        return Ok(l.unknown_count());
    }
    let rank = numeric_rank(j).ok_or_else(|| {
        SolveError::BadInput(
            "the closure Jacobian at the design position is not finite or its rank cannot be computed"
                .into(),
        )
    })?;
    Ok(l.unknown_count().saturating_sub(rank))
}

/// Derivative of every body's increment with respect to driver `k`'s value
/// at a solved pose (implicit differentiation: J dq = e_k), as one column of
/// 6 per non-ground body. `None` where the system is singular.
pub fn pose_sensitivity(
    l: &Linkage,
    inp: &PoseInput,
    pose: &Pose,
    k: usize,
) -> Option<DVector<f64>> {
    if !fits(l, inp, pose) || k >= inp.drivers.len() {
        return None;
    }
    let j = jacobian(l, inp, pose);
    let ncons = j.nrows() - inp.drivers.len();
    let mut rhs = DVector::zeros(j.nrows());
    rhs[ncons + k] = 1.0;
    if j.nrows() == j.ncols() {
        j.lu().solve(&rhs)
    } else {
        let svd = svd_bounded(j, true, true)?;
        let smax = svd.singular_values.max();
        svd.solve(&rhs, 1e-10 * smax).ok()
    }
}

/// Solves a sequence of inputs, each warm-started from the previous
/// successful pose (the design position first). A failed pose is recorded and
/// the sweep goes on from the last good pose.
pub fn sweep(
    l: &Linkage,
    inputs: &[PoseInput],
    params: &SolverParams,
    label: &dyn Fn(usize) -> String,
) -> Vec<Result<SolvedPose, SolveError>> {
    sweep_from(l, inputs, &Pose::design(l), params, label)
}

/// [`sweep`] from a given first warm start. After two successful poses the
/// warm start is the secant extrapolation of the last two (rotation and
/// translation increments repeated), which is second-order accurate for
/// evenly spaced inputs and saves Newton iterations. A step that does not
/// converge from either warm start is subdivided (halved down to
/// [`MIN_SUBSTEP`] of it) from the last solved pose, so a sweep fails only
/// where the mechanism stops assembling or locks, not where it was asked
/// to step too far; the pose reported is the one at the requested input.
pub fn sweep_from(
    l: &Linkage,
    inputs: &[PoseInput],
    start: &Pose,
    params: &SolverParams,
    label: &dyn Fn(usize) -> String,
) -> Vec<Result<SolvedPose, SolveError>> {
    let mut prev: Option<Pose> = None;
    let mut last = start.clone();
    let mut out = Vec::with_capacity(inputs.len());
    let mut plan: Option<SolvePlan> = None;
    let mut cache = SolveCache::default();
    let mut last_input: Option<&PoseInput> = None;
    for (i, inp) in inputs.iter().enumerate() {
        let warm = match &prev {
            Some(p) => extrapolate(p, &last),
            None => last.clone(),
        };
        if !plan.as_ref().is_some_and(|p| p.fits(inp)) {
            plan = SolvePlan::new(l, inp, &label(i)).ok();
            cache = SolveCache::default();
        }
        let mut solve = |w: &Pose| match &plan {
            Some(p) => solve_cached(l, p, &mut cache, inp, w, params, &label(i)),
            None => solve_pose(l, inp, w, params, &label(i)),
        };
        let mut r = solve(&warm);
        if r.is_err() && prev.is_some() {
            // The prediction overshot (near a limit): retry from the last pose.
            r = solve(&last);
        }
        if r.is_err()
            && let Some(a) = last_input
            && let Some(s) = subdivided(l, a, &last, inp, params, &label(i))
        {
            // The step was too long for Newton: reached in shorter steps
            // along the straight line of driver values.
            r = Ok(s);
        }
        match &r {
            Ok(s) => {
                prev = Some(std::mem::replace(&mut last, s.pose.clone()));
                last_input = Some(inp);
            }
            Err(_) => prev = None,
        }
        out.push(r);
    }
    out
}

/// Driver values a fraction `t` of the way from `a` to `b` (linear in every
/// value; a road-plane normal is interpolated and renormalised). `None` when
/// the two inputs do not have the same drivers in the same order.
pub fn interpolate_input(a: &PoseInput, b: &PoseInput, t: f64) -> Option<PoseInput> {
    if a.drivers.len() != b.drivers.len() {
        return None;
    }
    let lerp = |x: f64, y: f64| x + (y - x) * t;
    let drivers = a
        .drivers
        .iter()
        .zip(&b.drivers)
        .map(|(da, db)| match (da, db) {
            (
                Driver::JointAngle { joint, angle_rad },
                Driver::JointAngle {
                    joint: j2,
                    angle_rad: b2,
                },
            ) if joint == j2 => Some(Driver::JointAngle {
                joint: *joint,
                angle_rad: lerp(*angle_rad, *b2),
            }),
            (
                Driver::JointSlide { joint, travel_m },
                Driver::JointSlide {
                    joint: j2,
                    travel_m: b2,
                },
            ) if joint == j2 => Some(Driver::JointSlide {
                joint: *joint,
                travel_m: lerp(*travel_m, *b2),
            }),
            (
                Driver::PointHeight { body, point, z_m },
                Driver::PointHeight {
                    body: b2,
                    point: p2,
                    z_m: z2,
                },
            ) if body == b2 && point == p2 => Some(Driver::PointHeight {
                body: *body,
                point: *point,
                z_m: lerp(*z_m, *z2),
            }),
            (
                Driver::Distance {
                    bodies,
                    points,
                    length_m,
                },
                Driver::Distance {
                    bodies: b2,
                    points: p2,
                    length_m: l2,
                },
            ) if bodies == b2 && points == p2 => Some(Driver::Distance {
                bodies: *bodies,
                points: *points,
                length_m: lerp(*length_m, *l2),
            }),
            (
                Driver::WheelOnPlane {
                    wheel,
                    normal,
                    offset_m,
                },
                Driver::WheelOnPlane {
                    wheel: w2,
                    normal: n2,
                    offset_m: o2,
                },
            ) if wheel == w2 => {
                let n = normal.into_inner() * (1.0 - t) + n2.into_inner() * t;
                (n.norm() > 1e-12).then(|| Driver::WheelOnPlane {
                    wheel: *wheel,
                    normal: Unit::new_normalize(n),
                    offset_m: lerp(*offset_m, *o2),
                })
            }
            _ => None,
        })
        .collect::<Option<Vec<_>>>()?;
    Some(PoseInput { drivers })
}

/// Finest fraction of a sweep step [`sweep_from`] subdivides to: 1/64.
pub const MIN_SUBSTEP: f64 = 1.0 / 64.0;

/// Solves `target` from a pose solved for `from` in steps along the straight
/// line of driver values, halving a step that does not converge and
/// doubling it again after a success, down to [`MIN_SUBSTEP`] of the whole.
/// The continuous solution through well-conditioned poses is followed; a
/// toggle or lock-out on the way stops it (`None`).
fn subdivided(
    l: &Linkage,
    from: &PoseInput,
    start: &Pose,
    target: &PoseInput,
    params: &SolverParams,
    label: &str,
) -> Option<SolvedPose> {
    let mut t: f64 = 0.0;
    let mut h: f64 = 0.5;
    let mut pose = start.clone();
    let mut iterations = 0;
    while t < 1.0 {
        let next = (t + h).min(1.0);
        let inp = interpolate_input(from, target, next)?;
        match solve_pose(l, &inp, &pose, params, label) {
            Ok(s) => {
                iterations += s.iterations;
                if next >= 1.0 {
                    return Some(SolvedPose { iterations, ..s });
                }
                pose = s.pose;
                t = next;
                h = (2.0 * h).min(1.0 - t);
            }
            Err(_) => {
                h *= 0.5;
                if h < MIN_SUBSTEP * (1.0 - 1e-12) {
                    return None;
                }
            }
        }
    }
    None
}

/// Secant extrapolation `b + (b − a)` of two poses.
fn extrapolate(a: &Pose, b: &Pose) -> Pose {
    let bodies = a
        .bodies
        .iter()
        .zip(&b.bodies)
        .map(|(pa, pb)| {
            let d = pb.rotation * pa.rotation.transpose();
            let mut rot = d * pb.rotation;
            orthonormalize(&mut rot);
            BodyPose {
                rotation: rot,
                translation: pb.translation * 2.0 - pa.translation,
            }
        })
        .collect();
    Pose { bodies }
}

/// Rank of the Jacobian rows of the closure equations plus `drivers`.
///
/// # Errors
/// [`SolveError::BadInput`] when the Jacobian has a non-finite entry or its
/// decomposition does not converge ([`svd_bounded`]).
pub fn driven_rank(l: &Linkage, drivers: &[Driver], pose: &Pose) -> Result<usize, SolveError> {
    let j = jacobian(
        l,
        &PoseInput {
            drivers: drivers.to_vec(),
        },
        pose,
    );
    numeric_rank(j).ok_or_else(|| {
        SolveError::BadInput(
            "the driven Jacobian is not finite or its rank cannot be computed".into(),
        )
    })
}

/// Tangent of the solution manifold at a solved pose for a combined change
/// of the drivers (`weights[k]` per unit of the parameter): the increments
/// `dq/dv` from `J dq = Σ w_k e_k`. `None` when singular.
pub fn tangent(l: &Linkage, inp: &PoseInput, pose: &Pose, weights: &[f64]) -> Option<DVector<f64>> {
    if !fits(l, inp, pose) || weights.len() > inp.drivers.len() {
        return None;
    }
    let mut sum: Option<DVector<f64>> = None;
    for (k, w) in weights.iter().enumerate() {
        if *w == 0.0 {
            continue;
        }
        let d = pose_sensitivity(l, inp, pose, k)? * *w;
        sum = Some(match sum {
            Some(s) => s + d,
            None => d,
        });
    }
    sum.or_else(|| Some(DVector::zeros(l.unknown_count())))
}

/// The pose moved by `eps` along the increments `dq` (first order).
pub fn displaced(pose: &Pose, dq: &DVector<f64>, eps: f64) -> Pose {
    let mut p = pose.clone();
    for b in 1..p.bodies.len() {
        let i = 6 * (b - 1);
        if i + 5 >= dq.len() {
            break;
        }
        let dt = Vector3::new(dq[i], dq[i + 1], dq[i + 2]) * eps;
        let dth = Vector3::new(dq[i + 3], dq[i + 4], dq[i + 5]) * eps;
        apply(&mut p.bodies[b], dt, dth);
    }
    p
}

/// Derivative of a scalar function of the pose along a tangent: central
/// difference on the first-order displaced poses (no re-solve), exact to
/// O(ε²) with ε = 1e-6.
pub fn derivative_along(pose: &Pose, dq: &DVector<f64>, f: &dyn Fn(&Pose) -> f64) -> f64 {
    let eps = 1e-6;
    (f(&displaced(pose, dq, eps)) - f(&displaced(pose, dq, -eps))) / (2.0 * eps)
}

/// A scalar measured on a (linkage, input, pose).
pub type Metric<'a> = dyn Fn(&Linkage, &PoseInput, &Pose) -> f64 + 'a;

/// Builds the linkage and its pose input for a parameter vector.
pub type Builder<'a> = dyn Fn(&[f64]) -> Option<(Linkage, PoseInput)> + 'a;

/// Total derivatives of metrics with respect to design parameters θ (for
/// example hardpoint coordinates) at a solved pose, by implicit
/// differentiation of the closure: `dq/dθᵢ = −J⁻¹ ∂f/∂θᵢ`, with the partial
/// `∂f/∂θᵢ` taken by central differences of the residuals at the fixed pose
/// (no re-solve), and each metric differentiated along
/// `(θ ± h eᵢ, q ± h dq/dθᵢ)`. `build` makes the linkage and pose input for a
/// parameter vector (same structure for every θ); `metrics` are evaluated on
/// (linkage, input, pose). Returns one row per parameter, one column per
/// metric; `None` where the Jacobian is singular.
pub fn parameter_sensitivity(
    build: &Builder<'_>,
    theta: &[f64],
    pose: &Pose,
    metrics: &[&Metric<'_>],
    h: f64,
) -> Option<DMatrix<f64>> {
    let (l0, inp0) = build(theta)?;
    let j = jacobian(&l0, &inp0, pose);
    if j.nrows() != j.ncols() {
        return None;
    }
    let lu = j.lu();
    let mut out = DMatrix::zeros(theta.len(), metrics.len());
    for i in 0..theta.len() {
        let mut tp = theta.to_vec();
        let mut tm = theta.to_vec();
        tp[i] += h;
        tm[i] -= h;
        let (lp, ip) = build(&tp)?;
        let (lm, im) = build(&tm)?;
        let eqs = all_equations(&l0, &inp0);
        let mut df = DVector::zeros(eqs.len());
        for (k, e) in eqs.iter().enumerate() {
            df[k] = (row(&lp, pose, &ip, e).value - row(&lm, pose, &im, e).value) / (2.0 * h);
        }
        let dq = lu.solve(&(-df))?;
        let (pp, pm) = (displaced(pose, &dq, h), displaced(pose, &dq, -h));
        for (m, f) in metrics.iter().enumerate() {
            out[(i, m)] = (f(&lp, &ip, &pp) - f(&lm, &im, &pm)) / (2.0 * h);
        }
    }
    Some(out)
}

/// Relative rotation of a revolute or cylindrical joint's second body with
/// respect to its first about the joint axis, rad, from the design position
/// (the quantity a [`Driver::JointAngle`] drives). `None` for other kinds or
/// an unknown joint.
pub fn joint_angle(l: &Linkage, pose: &Pose, joint: JointId) -> Option<f64> {
    let jt = l.joints.get(joint.0)?;
    if !matches!(jt.kind, JointKind::Revolute | JointKind::Cylindrical)
        || pose.bodies.len() != l.bodies.len()
    {
        return None;
    }
    let (pa, pb) = (pose.body(jt.bodies[0]), pose.body(jt.bodies[1]));
    let a1 = pa.rotation * jt.perp1;
    let b1 = pb.rotation * jt.perp1;
    let ua = pa.rotation * jt.axis;
    Some(a1.cross(&b1).dot(&ua).atan2(a1.dot(&b1)))
}

/// Slide of a prismatic or cylindrical joint along its axis, m, from the
/// design position. `None` for other kinds or an unknown joint.
pub fn joint_slide(l: &Linkage, pose: &Pose, joint: JointId) -> Option<f64> {
    let jt = l.joints.get(joint.0)?;
    if !matches!(jt.kind, JointKind::Prismatic | JointKind::Cylindrical)
        || pose.bodies.len() != l.bodies.len()
    {
        return None;
    }
    let (pa, pb) = (pose.body(jt.bodies[0]), pose.body(jt.bodies[1]));
    let d = pb.point(&jt.at) - pa.point(&jt.at);
    Some(d.dot(&(pa.rotation * jt.axis)))
}

//! # trike-kinematics
//!
//! Closed-loop linkages solved from hardpoints: links are rigid bodies,
//! joints (revolute, spherical, prismatic, cylindrical, universal) sit at
//! points with axes, binary S–S links become distance constraints and S–P–S
//! dyads (shock absorbers) drop out ([`linkage`]); driven coordinates (joint
//! angles, wheel heights, spring lengths, wheels on a tilted road) select a
//! pose, which Newton's method finds with analytic Jacobians ([`solve`]);
//! velocities and accelerations of a solved pose follow from the driven
//! Jacobian factorised along the solve plan's blocks and the closed-form
//! velocity-product terms of every equation ([`motion`]); wheel and
//! steering geometry is measured on the result ([`metrics`]); the
//! distance between collision shapes on bodies of a pose is measured with
//! parry3d ([`clearance`]). A whole mechanism — a linkage with its
//! steering, wheel travels, joint limits, stroke, spring markers and
//! hardpoints ([`analysis::Mechanism`]) — is analysed by [`analysis`]: the
//! design-position geometry, rates, instant and roll centres, velocity
//! ratios and full lock ([`analysis::design`]), sweeps ([`analysis::sweep`]),
//! sensitivities to every hardpoint coordinate ([`analysis::sensitivity`]),
//! and envelopes over travel × steer ([`analysis::envelope`]).
//!
//! ```
//! use nalgebra::{Point3, Unit, Vector3};
//! use trike_kinematics::linkage::*;
//! use trike_kinematics::solve::*;
//! // A pendulum: one body on a revolute joint about x, driven to 0.1 rad.
//! let spec = LinkageSpec {
//!     ground: "ground".into(),
//!     bodies: vec!["arm".into()],
//!     joints: vec![JointSpec {
//!         name: "pivot".into(),
//!         kind: JointKind::Revolute,
//!         bodies: ["ground".into(), "arm".into()],
//!         at: Point3::origin(),
//!         axis: Some(Unit::new_normalize(Vector3::x())),
//!         axis2: None,
//!     }],
//!     ..Default::default()
//! };
//! let l = Linkage::new(&spec).unwrap();
//! let inp = PoseInput { drivers: vec![Driver::JointAngle { joint: JointId(0), angle_rad: 0.1 }] };
//! let s = solve_pose(&l, &inp, &Pose::design(&l), &SolverParams::default(), "demo").unwrap();
//! let tip = s.pose.body(BodyId(1)).point(&Point3::new(0.0, 1.0, 0.0));
//! assert!((tip.z - 0.1f64.sin()).abs() < 1e-12);
//! ```
//!
//! ## Not in this crate
//! Forces, masses, springs as elements (a spring is two markers whose
//! distance is measured), TOML and files, serde, report units (results are
//! SI: m, rad), printing.
//!
//! ## Invariants
//! * Every body's frame coincides with the global frame in the design
//!   position; a [`solve::Pose`] is a rigid motion per body.
//! * A returned pose satisfies every closure equation and driver within the
//!   solver tolerance (1e-10 by default) and reports its residual and
//!   iterations; failures are typed ([`solve::SolveError`]) and name the pose.
//! * Pure functions: no I/O, no global state, deterministic (sweeps solve
//!   outwards from the design position in a fixed order).
//! * A [`analysis::Rig`] has as many driven coordinates as the numeric
//!   mobility of its reduced linkage; analyses fail with a typed
//!   [`analysis::AnalysisError`] naming the mechanism, pose or element.

pub mod analysis;
pub mod clearance;
pub mod linkage;
mod lu;
pub mod metrics;
pub mod motion;
pub mod solve;

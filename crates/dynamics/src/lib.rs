//! # trike-dynamics
//!
//! Rigid multibody dynamics of vehicles on wheels on a flat road: the
//! bodies of a `trike-kinematics` linkage (its ground is the free-floating
//! vehicle body) carry mass, wheels spin on their carriers and touch the
//! road `z = 0` on their toroidal crowns, either rolling without slip
//! (nonholonomic contact) or on tires ([`tire`]: Magic Formula motorcycle
//! tires with combined slip, camber, load dependence, relaxation and
//! radial stiffness, or a linear tire for validation); springs, dampers and
//! end stops act along lines between body points or on joints, a rider's
//! steering torque about the steering joint and drive or brake torques on
//! the wheels. Kane's equations are evaluated numerically from the bodies
//! ([`model`]; on tires the convective accelerations `Ẇu` in closed form
//! from the linkage's constraint accelerations, with rolling contact by
//! central differences); linearised about upright straight running in the form of
//! the Whipple bicycle benchmark (Meijaard et al. 2007) extended by the
//! force elements, or as a state space on tires, with eigenvalues,
//! eigenvectors and named modes (faer), critical speeds and frequency
//! responses ([`linear`]); solved for steady turns ([`trim`]: roll, steer,
//! slips, forces, steering torque and the steady-circle indexes); and
//! integrated in time by Dormand–Prince 5(4) or by RK4 with an FSAL
//! third-order estimate (the route runs'), both with error control and
//! dense output, or by fixed-step RK4, under input profiles and controllers
//! ([`sim`], [`control`]: open-loop drive/brake, PI speed hold). The same
//! code serves a bicycle and a 2F1R vehicle whose front wheels sit on a
//! linkage.
//!
//! The analyses built on these, each one function with a plain options
//! struct and typed results, live in [`analysis`]: stability over a speed
//! list with named modes, wobble, weave and capsize speeds and the
//! roll-per-steering-torque response and lag
//! ([`analysis::stability()`]); steady turns over a speed list with the
//! steady-circle indexes of Eqs. 5–7 ([`analysis::steady_circle`]); runs
//! after a kick and their channels as a table ([`analysis::kick_run`],
//! [`analysis::channel_table`]). `examples/whipple_stability.rs` builds the
//! benchmark bicycle in code and prints its weave and capsize speeds.
//!
//! ```
//! use nalgebra::{DVector, Matrix3, Point3, Unit, Vector3};
//! use trike_kinematics::linkage::{LinkageSpec, WheelSpec};
//! use trike_dynamics::model::{BodyMass, Model, ModelSpec, WheelMass};
//! // A single wheel fixed to a body: a rolling disc with a massless frame.
//! let spec = ModelSpec {
//!     linkage: LinkageSpec {
//!         ground: "body".into(),
//!         wheels: vec![WheelSpec {
//!             name: "w".into(),
//!             body: "body".into(),
//!             center: Point3::new(0.0, 0.0, 0.3),
//!             spin_axis: Unit::new_normalize(Vector3::y()),
//!             radius_m: 0.3,
//!             crown_radius_m: 0.0,
//!         }],
//!         ..Default::default()
//!     },
//!     masses: vec![],
//!     wheels: vec![WheelMass { wheel: "w".into(), mass_kg: 2.0,
//!         axial_inertia_kgm2: 0.09, diametral_inertia_kgm2: 0.045 }],
//!     coordinates: vec![],
//!     gravity_mps2: 9.81,
//!     forces: vec![],
//!     tires: vec![],
//!     joint_stops: vec![],
//! };
//! let model = Model::new(&spec).unwrap();
//! let q = DVector::zeros(model.n_coords());
//! let u = model.forward_speeds(&q, 3.0).unwrap();
//! let (t, _) = model.energy(&q, &u).unwrap();
//! // ½ m v² + ½ I_axial (v/r)²
//! assert!((t - (0.5 * 2.0 * 9.0 + 0.5 * 0.09 * 100.0)).abs() < 1e-9);
//! ```
//!
//! ## Not in this crate
//! Uneven roads, aerodynamic drag, tire rolling resistance, a rider that
//! steers along a route (built on [`control::Controller`]), TOML, files and
//! printing; vehicle files are lowered to a [`model::ModelSpec`] (with
//! spring rates, dampers, equilibrium preloads and tire parameter files)
//! by `trikelab::dynamics`.
//!
//! ## Invariants
//! * Axes are ISO 8855 (x forward, y left, z up), SI units, the road is
//!   `z = 0`; design-position data as in `trike-kinematics`.
//! * A [`model::Model`] evaluates Kane's equations `M(q) u̇ = F(q, u)` with
//!   `M` symmetric and `F` quadratic in `u` plus gravity; everything is
//!   deterministic and pure, and bad input returns a typed
//!   [`DynamicsError`].
//! * Eigenvalues and matrices do not depend on where the vehicle stands on
//!   the road or which way it points (tested).
//! * A run is a function of its inputs only (warm starts come from the
//!   run's own history; faer runs sequentially): bit-identical outputs
//!   whatever the machine's thread count.
//! * Without dissipation or inputs the integrated energy (kinetic,
//!   gravity, springs) is conserved to the integrator's tolerance (tested
//!   to 1e-8 over 10 s).

pub mod analysis;
pub mod control;
pub mod linear;
pub mod model;
pub mod path;
pub mod rider;
pub mod route;
pub mod sim;
pub mod tire;
pub mod trim;

/// Errors of model building and evaluation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// The linkage description is invalid.
    #[error(transparent)]
    Linkage(#[from] trike_kinematics::linkage::LinkageError),
    /// The linkage pose could not be solved.
    #[error(transparent)]
    Solve(#[from] trike_kinematics::solve::SolveError),
    /// A mass item names a body that is not in the linkage.
    #[error("mass properties name `{0}`, which is not a body of the linkage")]
    UnknownBody(String),
    /// A linkage wheel without mass properties.
    #[error("wheel `{0}` has no mass properties")]
    UnknownWheel(String),
    /// An internal coordinate names an unknown joint.
    #[error("internal coordinate on unknown joint `{0}`")]
    UnknownJoint(String),
    /// An internal coordinate of the wrong kind for its joint.
    #[error(
        "joint `{0}` cannot carry that internal coordinate (angle: revolute/cylindrical; slide: prismatic/cylindrical)"
    )]
    BadCoordinate(String),
    /// Internal coordinates do not match the linkage's mobility.
    #[error(
        "the linkage has {unknowns} pose unknowns but its joints and internal coordinates give {equations} equations"
    )]
    CoordinateCount {
        /// Pose unknowns.
        unknowns: usize,
        /// Closure equations plus internal coordinates.
        equations: usize,
    },
    /// A steady turn found with a wheel carrying less than
    /// [`trim::WHEEL_LIFT_FRACTION`] of its straight-running load: the
    /// vehicle balances on the others, which is no steady turn of a
    /// three-wheeler (the continuation stops before it).
    #[error(
        "wheel `{wheel}` carries {load_n:.1} N, under {:.0} % of its {straight_load_n:.1} N in straight running",
        100.0 * trim::WHEEL_LIFT_FRACTION
    )]
    WheelOff {
        /// The wheel.
        wheel: String,
        /// Its load in the turn, N.
        load_n: f64,
        /// Its load in straight running at the same speed, N.
        straight_load_n: f64,
    },
    /// A number is not finite.
    #[error("{what} is not finite ({value})")]
    NotFinite {
        /// What.
        what: String,
        /// Value.
        value: f64,
    },
    /// A number is negative.
    #[error("{what} is negative ({value})")]
    Negative {
        /// What.
        what: String,
        /// Value.
        value: f64,
    },
    /// A singular system.
    #[error("singular system: {0}")]
    Singular(String),
    /// The wheels could not be put on the road.
    #[error(
        "the contact constraints could not be solved: wheel height residual {residual_m:.3e} m after {iterations} Newton iterations"
    )]
    NotAssembled {
        /// Largest wheel-height residual left, m.
        residual_m: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// Newton found no static equilibrium (at rest, on the tires).
    #[error(
        "no static equilibrium found: generalised force {residual:.3e} left after {iterations} Newton iterations"
    )]
    NoEquilibrium {
        /// Largest generalised force left, N or N·m.
        residual: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// No independent speed moves the vehicle forward.
    #[error("no independent speed moves the vehicle forward")]
    NoForwardSpeed,
    /// Newton found no steady state (trim) from the start given.
    #[error(
        "no steady state found: generalised force {residual:.3e} left after {iterations} Newton iterations"
    )]
    NoSteadyState {
        /// Largest generalised force left, N or N·m.
        residual: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// Continuation from straight running found steady turns only up to
    /// a lateral acceleration below the one asked for: the turn asked
    /// for lies beyond a limit of the vehicle, named in `why`.
    #[error(
        "no steady turn at {:.1} km/h on the {radius_m} m circle ({:.2} m/s²): the steady turns end at {reached_lateral_accel_mps2:.2} m/s² and {:.1}° of roll, where {}",
        speed_mps * 3.6,
        speed_mps * speed_mps / radius_m.abs(),
        reached_roll_rad.to_degrees().abs(),
        trim::describe_limits(why)
    )]
    NoSteadyTurn {
        /// Speed asked for, m/s.
        speed_mps: f64,
        /// Radius asked for, m.
        radius_m: f64,
        /// Largest lateral acceleration reached (magnitude), m/s².
        reached_lateral_accel_mps2: f64,
        /// Roll at the last steady turn found, rad.
        reached_roll_rad: f64,
        /// Why the continuation stopped there, every reason found at the
        /// last steady turn ([`trim::TurnLimit`]): a joint or spring on its
        /// stop, a saturated tire, a lifting wheel, a lean that no longer
        /// grows, a fold of the branch of steady turns, the linkage not
        /// assembling, or Newton stalling.
        why: Vec<trim::TurnLimit>,
    },
    /// An option of a computation is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// A state vector of the wrong length for the model.
    #[error("{what} has {got} entries; the model has {expected}")]
    WrongLength {
        /// Which vector (coordinates, speeds, tire states).
        what: &'static str,
        /// Its length.
        got: usize,
        /// The model's.
        expected: usize,
    },
}

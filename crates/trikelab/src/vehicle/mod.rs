//! The library API of trikelab: a vehicle file loaded once, lowered once,
//! and asked for each analysis.
//!
//! ```no_run
//! use trikelab::Vehicle;
//! let v = Vehicle::load(std::path::Path::new("configs/vehicles/research_2f1r.toml"))?;
//! let summary = v.check();
//! println!("{} parts, wheelbase {:.1} mm", summary.parts, summary.wheelbase_mm);
//! let moved = v.with_moves(&[trikelab::Move::translate(&["front.tierod_outer"], [-1.0, 0.0, 0.0], 10.0)])?;
//! assert_ne!(moved.spec().front.hardpoints, v.spec().front.hardpoints);
//! # Ok::<(), trikelab::ApiError>(())
//! ```
//!
//! A [`Vehicle`] holds the validated file ([`crate::spec::Vehicle`]), the
//! text it was parsed from (so that [`Vehicle::with_moves`] can edit the
//! file's own numbers, in the file's units, and validate the result like any
//! file), and the lowerings into the domain crates, each built the first
//! time an analysis needs it and kept for the next: the kinematic
//! [`Rig`](trike_kinematics::analysis::Rig) of each section, the dynamics
//! model on tires and on rolling contact, and the route model the rider
//! drives.
//!
//! ## Invariants
//! * A `Vehicle` has passed every rule of `docs/schema.md` (it is only made
//!   by [`Vehicle::load`], [`Vehicle::parse_str`] or [`Vehicle::with_moves`],
//!   which validate).
//! * Each lowering is computed at most once per `Vehicle`; the analyses are
//!   pure functions of the file, so a cached lowering gives the same bytes
//!   as a fresh one.
//! * Methods never print, never read other files than those the vehicle
//!   file names (tire coefficient sets), and return typed errors.

pub mod dynamics;
pub mod kinematics;
pub mod moves;
mod routes;
mod springs;

pub use moves::Move;

use crate::spec::{self, SpecError};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// An error of the library API.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ApiError {
    /// The file could not be read, parsed or validated.
    #[error("{0}")]
    Spec(#[from] Box<SpecError>),
    /// A move could not be applied to the file (unknown hardpoint or key,
    /// a value that is not a number).
    #[error("{file}: {message}")]
    Move {
        /// The vehicle file.
        file: PathBuf,
        /// What went wrong, naming the hardpoint or key.
        message: String,
    },
    /// The vehicle could not be lowered into a domain crate's input (a
    /// mechanism that does not assemble, a dynamics model that cannot be
    /// built).
    #[error("{file}: cannot build the {what}: {message}")]
    Lowering {
        /// The vehicle file.
        file: PathBuf,
        /// Which lowering (`kinematics of [front]`, `dynamics model`, …).
        what: String,
        /// The domain crate's error.
        message: String,
    },
    /// An analysis failed (a pose that does not solve, a trim that does not
    /// exist, a simulation that stopped), with the domain crate's message.
    #[error("{file}: {message}")]
    Analysis {
        /// The vehicle file.
        file: PathBuf,
        /// The domain crate's error, naming the pose, state or speed.
        message: String,
    },
}

impl From<SpecError> for ApiError {
    fn from(e: SpecError) -> Self {
        ApiError::Spec(Box::new(e))
    }
}

/// Which contact model a dynamics lowering uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// The file's tires (rolling contact where a wheel has none).
    AsFile,
    /// Every wheel rolls without slip (the Whipple idealisation).
    Rolling,
}

/// The dynamics lowering of a vehicle: its model spec, the model, the force
/// elements with where their numbers came from, and the generalised force
/// left at the design position at rest.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// The model description.
    pub spec: trike_dynamics::model::ModelSpec,
    /// The model.
    pub model: trike_dynamics::model::Model,
    /// Force elements (springs, dampers, stops) and their sources.
    pub elements: Vec<crate::dynamics::ElementInfo>,
    /// Largest generalised force left at the design position at rest (N or
    /// N·m), with rolling contact.
    pub residual: f64,
}

type Cached<T> = OnceLock<Result<Arc<T>, ApiError>>;

/// A vehicle file loaded, validated and ready for every analysis.
#[derive(Debug)]
pub struct Vehicle {
    path: PathBuf,
    source: Arc<String>,
    spec: Arc<spec::Vehicle>,
    dynamics_as_file: Cached<Dynamics>,
    dynamics_rolling: Cached<Dynamics>,
    rigs: [Cached<trike_kinematics::analysis::Rig>; 2],
    route_vehicle: Cached<crate::routes::RouteVehicle>,
}

impl Clone for Vehicle {
    /// A clone shares the file and its validated form; its lowerings are
    /// rebuilt on demand.
    fn clone(&self) -> Self {
        Vehicle::from_parts(self.path.clone(), self.source.clone(), self.spec.clone())
    }
}

impl Vehicle {
    fn from_parts(path: PathBuf, source: Arc<String>, spec: Arc<spec::Vehicle>) -> Vehicle {
        Vehicle {
            path,
            source,
            spec,
            dynamics_as_file: OnceLock::new(),
            dynamics_rolling: OnceLock::new(),
            rigs: [OnceLock::new(), OnceLock::new()],
            route_vehicle: OnceLock::new(),
        }
    }

    /// Reads, parses and validates a vehicle file.
    pub fn load(path: &Path) -> Result<Vehicle, ApiError> {
        let bytes = std::fs::read(path).map_err(|e| SpecError::io(path, &e))?;
        let text = String::from_utf8(bytes)
            .map_err(|e| SpecError::utf8(path, e.as_bytes(), e.utf8_error()))?;
        Vehicle::parse_str(&text, path)
    }

    /// Parses and validates vehicle-file text; `path` names the file in
    /// messages and anchors the relative paths it contains (tire sets).
    pub fn parse_str(text: &str, path: &Path) -> Result<Vehicle, ApiError> {
        let v = spec::parse_str(text, path)?;
        Ok(Vehicle::from_parts(
            path.to_path_buf(),
            Arc::new(text.to_string()),
            Arc::new(v),
        ))
    }

    /// The file this vehicle was read from (or named by
    /// [`Vehicle::parse_str`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file's text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The validated file, SI units.
    pub fn spec(&self) -> &spec::Vehicle {
        &self.spec
    }

    /// The vehicle's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The same file with `moves` applied to its hardpoints and scalars (in
    /// the file's units: mm, deg), validated again. Relative paths in the
    /// file (tire sets) keep resolving against this vehicle's directory.
    pub fn with_moves(&self, moves: &[Move]) -> Result<Vehicle, ApiError> {
        let text = moves::apply_all(&self.source, &self.path, moves)?;
        Vehicle::parse_str(&text, &self.path)
    }

    /// The vehicle check: parts, masses, centre of gravity, static loads,
    /// sprung and unsprung masses, mobility of each mechanism.
    pub fn check(&self) -> crate::check::CheckSummary {
        crate::check::summarize(&self.spec)
    }

    /// The dynamics lowering with a contact model, built once.
    pub fn dynamics(&self, contact: Contact) -> Result<Arc<Dynamics>, ApiError> {
        let cell = match contact {
            Contact::AsFile => &self.dynamics_as_file,
            Contact::Rolling => &self.dynamics_rolling,
        };
        cell.get_or_init(|| self.lower_dynamics(contact).map(Arc::new))
            .clone()
    }

    fn lower_dynamics(&self, contact: Contact) -> Result<Dynamics, ApiError> {
        let lowering = |message: String| ApiError::Lowering {
            file: self.path.clone(),
            what: "dynamics model".into(),
            message,
        };
        // Springs the file leaves to be sized take their rates from the
        // sizing of §2.5 on this vehicle's cached kinematic lowering.
        let sized = if crate::dynamics::needs_sizing(&self.spec) {
            let opt = trike_suspension::sizing::SizingOptions::default();
            let r = self
                .springs(crate::dynamics::SIZING_BAND_HZ, &opt)
                .map_err(|e| lowering(kinematics::message(&e)))?;
            Some(r)
        } else {
            None
        };
        let c = match contact {
            Contact::AsFile => crate::dynamics::Contact::AsFile,
            Contact::Rolling => crate::dynamics::Contact::Rolling,
        };
        let crate::dynamics::Lowered {
            spec,
            model,
            elements,
            residual,
        } = crate::dynamics::lower(&self.spec, c, sized.as_ref()).map_err(lowering)?;
        Ok(Dynamics {
            spec,
            model,
            elements,
            residual,
        })
    }
}

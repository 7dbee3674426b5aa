//! The analyses of a model, usable without any file format: linear
//! stability over a list of speeds with named modes, wobble, weave and
//! capsize speeds and the roll-per-steering-torque frequency response
//! ([`stability()`]); steady turns over a list of speeds with the
//! steady-circle indexes of the paper's Eqs. 5–7 ([`circle`]); runs from
//! upright straight running after a kick, under steering- and
//! drive-torque profiles, and their channels as a typed table ([`kick`]).
//!
//! Each analysis is one function of a [`Model`](crate::model::Model) and
//! the [`ModelSpec`](crate::model::ModelSpec) it was built from (the spec
//! names the coordinates and wheels) with a plain options struct in SI
//! units, returning plain structs or an [`AnalysisError`]. They do not
//! print, read files or know any output format: `trikelab` formats them.

pub mod circle;
pub mod kick;
pub mod names;
pub mod stability;

pub use circle::{CircleOptions, CircleStop, SteadyCircle, TrimFailure, TrimRow, steady_circle};
pub use kick::{ChannelTable, KickOptions, SpeedHoldOptions, channel_table, kick_run};
pub use names::{coordinate_name, rate_name, unique_names};
pub use stability::{Stability, StabilityOptions, stability};

use crate::DynamicsError;

/// An error of an analysis, naming what failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The model's own error (a pose, a linearisation, an eigenvalue
    /// solve).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// No static equilibrium on the tires to linearise about.
    #[error("static equilibrium on tires: {0}")]
    Equilibrium(DynamicsError),
    /// The roll angle is not a state of the linear model (no frequency
    /// response of the roll).
    #[error("{0}")]
    NoRoll(&'static str),
    /// The steering angle is not a free coordinate.
    #[error("the model has no free steering coordinate")]
    NoFreeSteer,
    /// A steady turn needs tires (rolling contact has no slip to balance).
    #[error(
        "a steady turn needs tire models ([tires.NAME] with model = \"linear\" or \"magic_formula\"); rolling without slip has no slip to balance"
    )]
    NeedsTires,
    /// An option out of range.
    #[error("{0}")]
    InvalidOption(String),
    /// A channel could not be evaluated at a sample of a run.
    #[error("at t = {t_s} s: {error}")]
    Channel {
        /// Time of the sample, s.
        t_s: f64,
        /// The model's error.
        error: DynamicsError,
    },
}

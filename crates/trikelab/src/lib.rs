//! # trikelab
//!
//! The glue of the trikelab workspace: the TOML vehicle-file format
//! ([`spec`]), its lowering into the inputs of the domain crates ([`lower`]),
//! the reports of the `trike` command line ([`check`]) and the CLI itself
//! ([`cli`]).
//!
//! ```no_run
//! let v = trikelab::spec::load(std::path::Path::new("configs/vehicles/research_2f1r.toml"))?;
//! let summary = trikelab::check::summarize(&v);
//! println!("{}", trikelab::check::render_text(&summary));
//! # Ok::<(), trikelab::spec::SpecError>(())
//! ```
//!
//! ## Not in this crate
//! Physics and statistics: mobility lives in `trike-topology`, loads and
//! spring sizing in `trike-suspension`. This crate parses, validates,
//! converts, calls, and formats.
//!
//! ## Invariants
//! * Only this crate reads files, knows TOML, prints, or picks output formats.
//! * Inside, everything is SI (m, rad, kg, N, s); file units (mm, deg, N/mm)
//!   are converted once, in [`spec`].
//! * A vehicle that [`spec::load`] returns has passed every validation rule of
//!   `docs/schema.md`: every reference resolves and every number is finite.

pub mod check;
pub mod cli;
#[cfg(test)]
mod cmd_dynamics_tests;
pub mod cmd_eigen;
pub mod cmd_kinematics;
pub mod cmd_route;
pub mod cmd_run;
pub mod cmd_simulate;
pub mod cmd_study;
pub mod cmd_taguchi;
pub mod cmd_topology;
pub mod cmd_trim;
pub mod dyn_args;
pub mod dynamics;
pub mod kin;
pub mod lower;
pub mod pipeline;
pub mod plot;
pub mod progress;
pub mod render;
#[cfg(test)]
mod robustness;
pub mod routes;
pub mod sheet;
pub mod spec;
pub mod springs;
pub mod study;
pub mod study_html;
pub mod tires;
pub mod units;
pub mod vehicle;

pub use vehicle::{ApiError, Move, Vehicle};

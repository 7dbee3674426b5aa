//! # trikelab
//!
//! The orchestrator of the trikelab workspace: it reads the TOML vehicle
//! files ([`spec`]), lowers them into the inputs of the domain crates
//! ([`kin`], [`dynamics`], [`lower`]), and offers one library API,
//! [`Vehicle`]: a file loaded once, lowered once, asked for each analysis,
//! each answer a typed `Serialize` report. The `trike` command line
//! ([`cli`], the `cmd_*` modules), the design loop ([`study`]) and the
//! benches are its clients; [`render`] and [`plot`] turn the reports into
//! text, JSON, CSV, SVG and HTML.
//!
//! ```no_run
//! use trikelab::{Move, Vehicle};
//! let v = Vehicle::load(std::path::Path::new("configs/vehicles/research_2f1r.toml"))?;
//! let k = v.kinematics()?;
//! println!("caster {:.2}°", k.sections[0].wheels[0].caster_deg);
//! // The same design with the tie-rod outer points 10 mm back.
//! let moved = v.with_moves(&[Move::translate(&["front.tierod_outer"], [-1.0, 0.0, 0.0], 10.0)])?;
//! let route = moved.route(std::path::Path::new("configs/routes/lane_change.toml"))?;
//! for run in moved.drive(&route, &[30.0 / 3.6], 1)? {
//!     let run = run.map_err(|message| trikelab::ApiError::Analysis {
//!         file: moved.path().to_path_buf(),
//!         message,
//!     })?;
//!     println!("{}: {} samples", run.route, run.samples.len());
//! }
//! # Ok::<(), trikelab::ApiError>(())
//! ```
//!
//! ## Not in this crate
//! Physics and statistics: mobility lives in `trike-topology`, linkage
//! analyses in `trike-kinematics`, loads and spring sizing in
//! `trike-suspension`, motion, stability, trims, the rider and the route
//! indexes in `trike-dynamics`, the design-of-experiments statistics in
//! `trike-taguchi`. This crate parses, validates, lowers, calls, and
//! formats; `tests/e2e.rs` checks that it never reimplements them
//! (docs/architecture.md, "What the orchestrator may call").
//!
//! ## Invariants
//! * Only this crate reads files, knows TOML, prints, picks output formats,
//!   runs threads or draws progress bars.
//! * Inside, everything is SI (m, rad, kg, N, s); file units (mm, deg, N/mm)
//!   are converted once, in [`spec`], and report units (mm, deg, km/h)
//!   once, in the reports of [`vehicle`].
//! * A [`Vehicle`] has passed every validation rule of `docs/schema.md`:
//!   every reference resolves and every number is finite and plausible;
//!   each of its lowerings is made at most once.
//! * Results never depend on the thread count: parallel work is collected
//!   in input order.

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

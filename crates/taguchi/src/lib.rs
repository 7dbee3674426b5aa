//! # trike-taguchi
//!
//! Taguchi design of experiments, for any product (the paper's §3 uses it
//! to tune the steering geometry of a tilting three-wheeler, but nothing
//! here knows about vehicles):
//!
//! * [`array`](mod@array) — orthogonal arrays *constructed* over GF(2), GF(3), GF(4)
//!   and GF(5) in Taguchi's standard column order (L4, L8, L16, L32, L9,
//!   L27, L81, L16(4^5), L64(4^21), L25(5^6)), the tabulated L12(2^11),
//!   the mixed arrays L8(4^1 2^4), L18(2^1 3^7), L18(6^1 3^6), L32(2^1 4^9),
//!   L36(2^11 3^12), L50(2^1 5^11) and L54(2^1 3^25) built from difference
//!   schemes; a strict name parser; names derived from the columns; a
//!   strength-2 balance self-test; interaction tables and 4-level column
//!   merging.
//! * [`sn`] — SN ratios: smaller-, larger-, nominal-the-best (both forms)
//!   and dynamic.
//! * [`analysis`] — response tables, delta, ranks, optimum, additive-model
//!   prediction.
//! * [`anova`] — ANOVA with F and p values, pooling, pure sums of squares,
//!   percent contribution, confidence intervals, confirmation check.
//! * [`worksheet`] — reading an experiment kept as a worksheet (parsed
//!   cells): factor columns matched to or checked against the array,
//!   responses, replicates, long format.
//! * [`experiment`] — the whole analysis of one response in one call (SN,
//!   means, tables, both ANOVAs, optimum, predictions with intervals).
//! * [`refine`] — two-stage refinement around a chosen combination.
//! * [`assign`] — choosing the smallest array for factors and interactions.
//! * [`extras`] — Lenth's pseudo standard error, multi-response selection
//!   (weighted, or under a limit on a second response), a consistency
//!   checker for published response tables, and inner × outer arrays.
//!
//! ```
//! use trike_taguchi::{array::OrthogonalArray, analysis::{Design, ResponseTable}, sn};
//! let design = Design::new(OrthogonalArray::by_name("L9(3^4)")?, &["A", "B", "C", "D"])?;
//! // One steering torque per run (N·m), smaller the better.
//! let torque = [[80.0], [82.0], [85.0], [70.0], [75.0], [77.0], [90.0], [88.0], [86.0]];
//! let data: Vec<Vec<f64>> = torque.iter().map(|r| r.to_vec()).collect();
//! let sn = sn::sn_per_run(sn::SnKind::SmallerTheBetter, &data)?;
//! let table = ResponseTable::compute(&design, &sn)?;
//! assert_eq!(table.best_levels_max()[0], 2); // A2: the lowest torques
//! assert_eq!(table.factors[0].rank, 1);
//! # Ok::<(), trike_taguchi::TaguchiError>(())
//! ```
//!
//! ## Not in this crate
//! Files, printing, CSV/JSON/SVG, command lines (all in the `trikelab` glue
//! crate); simulation of the experiments themselves; vehicle knowledge.
//!
//! ## Invariants
//! * Every shipped array passes [`array::OrthogonalArray::check_strength2`];
//!   level labels are `1..=levels` and run 1 is all level 1.
//! * Every function is pure; undefined results (log of zero, zero variance,
//!   no error estimate) are typed [`TaguchiError`]s, never NaN or a panic.
//! * Results do not depend on the order of the runs (up to rounding), and
//!   ties are broken by documented, deterministic rules.

pub mod analysis;
pub mod anova;
pub mod array;
pub mod assign;
pub mod error;
pub mod experiment;
pub mod extras;
pub mod gf;
pub mod refine;
pub mod sn;
pub mod stats;
pub mod worksheet;

pub use error::{Result, TaguchiError};

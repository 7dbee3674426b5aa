//! Rendering of the library API's reports as text, CSV and SVG for the
//! command line. Pure functions of the reports.

pub mod kinematics;

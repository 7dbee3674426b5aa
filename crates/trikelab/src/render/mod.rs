//! Rendering: every report of the library API to text, JSON, CSV and SVG.
//! The analyses return typed reports; the commands pick a format and call
//! one function here. SVG plots are drawn by [`crate::plot`], the one
//! plotting layer (docs/decisions/0003-plotting.md).

pub mod csv;
pub mod dynamics;
pub mod kinematics;
pub mod route;
pub mod run;
pub mod taguchi;
pub mod topology;

/// Text escaped for XML and HTML, in element content and in attribute
/// values alike (`&`, `<`, `>`, `"`).
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

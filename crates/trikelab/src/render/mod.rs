//! Rendering: every report of the library API to text, JSON, CSV and SVG.

pub mod dynamics;

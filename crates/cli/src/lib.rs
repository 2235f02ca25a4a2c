//! The shell of the `eppo` binary beyond its argument parsing: the paper's
//! figures drawn as SVG with plotters (`eppo figures`).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod figures;

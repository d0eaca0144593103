//! Analysis of lab and simulated results: summary statistics, the R2 budget of a prediction
//! (with the t and F distributions its tests need), the lab-data audit and why a
//! calibration missed a target.

pub mod audit;
pub mod budget;
pub mod dist;
pub mod misses;
pub mod redraw;
pub mod stats;

pub use audit::{audit, Finding};
pub use budget::{GroupComparison, R2Budget};
pub use redraw::{redraw_r2, Redraw};
pub use stats::{linear_fit, mean, sample_sd, Stats, StatsError};

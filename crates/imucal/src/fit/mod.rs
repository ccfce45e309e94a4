//! Calibration fits: the 2-D ellipse, naive six-position and min/max, and 3-D ellipsoids.

pub mod accuracy;
pub mod coverage;
pub mod ellipse;
pub mod ellipsoid;
pub mod lm;
pub mod naive;
mod orthogonal;
mod parallel;
pub mod quadric;
mod radial;
pub mod still;

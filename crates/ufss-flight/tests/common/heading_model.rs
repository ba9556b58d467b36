//! `models/ufss_heading.toml` (the 6-DOF UFSS's heading plane at 5 kn, 100 ft, reduced to
//! sway velocity (ft/s), yaw rate (deg/s) and heading (deg), rudder in deg) and the schedule
//! grid of `controllers/ufss_heading.toml`: one copy of their constants for the flight tests
//! and `ccs_cycles` (the flight crate reads no files; `crates/ufss-sim/tests/sil_stc.rs`
//! checks them against the files).
#![allow(dead_code)]

/// A.
pub const A: [[f64; 3]; 3] = [
    [-0.683302, -0.034661, 0.0],
    [-3.831046, -1.308792, 0.0],
    [0.0, 0.999615, 0.0],
];
/// B (rudder, deg).
pub const B: [[f64; 1]; 3] = [[-0.009725], [0.310424], [0.0]];
/// H: heading, yaw rate.
pub const H: [[f64; 3]; 2] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]];
/// Process noise on the sway and yaw-rate derivatives (ft/s^2, deg/s^2).
pub const SIGMA_W: [f64; 2] = [0.02, 0.05];
/// Measurement noise: compass (deg), rate gyro (deg/s).
pub const SIGMA_Z: [f64; 2] = [0.2, 0.05];
/// Output names and units.
pub const OUTPUTS: [&str; 2] = ["heading", "yaw_rate"];
pub const UNITS: [&str; 2] = ["deg", "deg/s"];
/// The controller file's schedule axes: name, first and last level, levels.
pub const SCHEDULE_AXES: [(&str, f64, f64, usize); 2] =
    [("A22", -2.0, -0.65, 8), ("B21", 0.05, 0.7, 14)];

//! `models/ufss_depth_vehicle.toml` (the 6-DOF UFSS reduced at 5 kn, 100 ft; states x1, pitch
//! rate, pitch, depth rate, depth; elevator; deg, ft, s) for the flight crate's tests and
//! examples, which do not read model files: one copy, included with `#[path]`.
#![allow(dead_code)]

/// A (5 x 5).
pub const A: [[f64; 5]; 5] = [
    [-2.00664, -0.822072, -0.0326127, 0.0, 0.0],
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.999573, 0.0, 0.0, 0.0],
    [0.0, -0.112497, -0.101577, -0.689577, 0.0],
    [0.0, 0.0, 0.0, 1.0, 0.0],
];
/// B (5 x 1), the elevator.
pub const B: [[f64; 1]; 5] = [[-0.371536], [0.310423], [0.0], [0.009716], [0.0]];
/// H (3 x 5): depth, pitch, pitch rate.
pub const H: [[f64; 5]; 3] = [
    [0.0, 0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
];
/// Measurement noise standard deviations (ft, deg, deg/s).
pub const SIGMA_Z: [f64; 3] = [0.32, 0.1, 0.05];

//! Reduction of the vehicle's linear depth plane to the seed paper's 5-state depth/pitch
//! structure (eq. (1)), used to make `models/ufss_depth_vehicle.toml` (derivation in
//! `docs/identifier.md`, "Vehicle-derived model").

use ufss_flight::units::FT;

/// The 5-state model x = (x1 (deg/s^2), pitch rate (deg/s), pitch (deg), depth rate (ft/s),
/// depth (ft)), u = elevator (deg), from the depth plane (w (m/s), q (rad/s), z (m),
/// theta (rad); elevator (rad)) by exact elimination of w with x1 = q' - b_q delta_e and
/// x4 = z' (the buoyancy-with-depth column is dropped). Returns (A 5 x 5, B 5 x 1).
pub fn depth_plane_to_paper(a: &[Vec<f64>], b: &[f64]) -> ([[f64; 5]; 5], [f64; 5]) {
    let ft = 1.0 / FT;
    let dg = 180.0 / std::f64::consts::PI;
    // x_new = S x_old, A_new = S A S^-1, b_new = S b / dg (elevator rad -> deg).
    let s = [ft, dg, ft, dg];
    let mut an = [[0.0; 4]; 4];
    let mut bn = [0.0; 4];
    for i in 0..4 {
        for j in 0..4 {
            an[i][j] = s[i] * a[i][j] / s[j];
        }
        bn[i] = s[i] * b[i] / dg;
    }
    let (w, q, z, th) = (0, 1, 2, 3);
    let mut a5 = [[0.0; 5]; 5];
    let mut b5 = [0.0; 5];
    a5[0][0] = an[w][w] + an[q][q];
    a5[0][1] = an[q][w] * an[w][q] - an[w][w] * an[q][q] + an[q][th] * an[th][q];
    a5[0][2] = an[q][w] * an[w][th] - an[w][w] * an[q][th];
    b5[0] = an[q][w] * bn[w] + an[q][q] * bn[q];
    a5[1][0] = 1.0;
    b5[1] = bn[q];
    a5[2][1] = an[th][q];
    a5[3][3] = an[w][w];
    a5[3][1] = an[z][w] * an[w][q] + an[z][th] * an[th][q];
    a5[3][2] = an[z][w] * an[w][th] - an[w][w] * an[z][th];
    b5[3] = an[z][w] * bn[w];
    a5[4][3] = 1.0;
    (a5, b5)
}

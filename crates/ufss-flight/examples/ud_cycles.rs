//! Runs N n = 7 U-D filter cycles (Thornton time update with two noise inputs, three scalar
//! Bierman updates with the gate), for instruction counting:
//! `valgrind --tool=callgrind target/release/examples/ud_cycles 100000` and divide by N.
use std::hint::black_box;
use ufss_flight::ud::{CovarianceFilter, UdFilter};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let mut phi = [[0.0f64; 7]; 7];
    for (i, row) in phi.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = if i == j {
                0.95
            } else {
                0.0025 * ((i * 7 + j * 3) % 5) as f64 - 0.005
            };
        }
    }
    let mut g = [[0.0; 7]; 2];
    g[0][0] = 1.0;
    g[1][3] = 1.0;
    let mut h = [[0.0; 7]; 3];
    h[0][4] = 1.0;
    h[1][2] = 1.0;
    h[2][1] = 1.0;
    let r = [0.1, 0.01, 0.01];
    let mut f = UdFilter::<f64, 7>::from_diagonal([0.0; 7], [1.0; 7]).expect("valid prior");
    for k in 0..n {
        f.predict(&phi, &g, &[1e-3, 2e-3]).expect("valid inputs");
        for (a, row) in h.iter().enumerate() {
            f.update(black_box(0.01 * (k % 7) as f64), row, r[a], Some(5.0))
                .expect("valid inputs");
        }
    }
    println!("{:?}", f.x());
}

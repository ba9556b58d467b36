//! The 1000-point gain grid of `benches/lqg.rs` (the shipped depth controller's 10 x 10 x 10
//! grid over A12, A13, B11), computed `REPS` times by one [`Designer`] (`designer`, what
//! `ufss schedule` does) or by [`design`] at each point (`design`), for a load-independent
//! measure on the shared machine: run it under `perf stat -e task-clock,instructions:u` and
//! divide by the repetitions (the CPU time excludes the time the process waits for a core).
//!
//! Run: `cargo build --release -p ufss-flight --example grid_cost` then
//! `perf stat -e task-clock,instructions:u target/release/examples/grid_cost designer 100`.

use std::hint::black_box;
use ufss_flight::lqg::{bryson, design, Designer, Plant, Spec};
use ufss_flight::riccati::Options;

const A: [[f64; 5]; 5] = [
    [-11.564649, -8.043377, -0.319678, 0.0, 0.0],
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
    [-0.058782, -0.129303, -0.023765, -0.154180, 0.0],
    [0.0, 0.0, 0.0, 1.0, 0.0],
];
const B: [[f64; 1]; 5] = [[2.534855], [0.0], [0.0], [0.0], [0.0]];
const H: [[f64; 5]; 3] = [
    [0.0, 0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(which), Some(reps)) = (args.get(1), args.get(2).and_then(|r| r.parse::<u32>().ok()))
    else {
        eprintln!("usage: grid_cost designer|design REPS");
        std::process::exit(2);
    };
    let inf = f64::INFINITY;
    let spec: Spec<f64, 5, 6, 1, 3> = Spec {
        period: 1.0,
        integral: Some(4),
        q: bryson(&[inf, inf, 10.0, inf, 25.0, 250.0]).unwrap(),
        r: [[1.0 / 625.0]],
        process_var: [4e-4, 0.0, 0.0, 4e-4, 0.0],
        measurement_var: [0.1024, 0.01, 0.0025],
    };
    let plant = Plant { a: A, b: B, h: H };
    let opts = Options::default();
    let lv = |a: f64, b: f64| -> Vec<f64> {
        (0..10).map(|i| a + (b - a) * f64::from(i) / 9.0).collect()
    };
    let (a12, a13, b11) = (lv(-12.0, -4.0), lv(-0.8, 0.2), lv(1.5, 3.5));
    let start = std::time::Instant::now();
    let mut sum = 0.0;
    for _ in 0..reps {
        let mut designer = Designer::new(spec, opts);
        for &x in &a12 {
            for &y in &a13 {
                for &z in &b11 {
                    let mut p = plant;
                    p.a[0][1] = x;
                    p.a[0][2] = y;
                    p.b[0][0] = z;
                    sum += match which.as_str() {
                        "design" => design(black_box(&p), &spec, &opts).unwrap().gains.k[0][5],
                        _ => designer.gains(black_box(&p)).unwrap().k[0][5],
                    };
                }
            }
        }
    }
    let wall = start.elapsed().as_secs_f64() / f64::from(reps);
    println!(
        "{which}: {reps} grids, wall {:.2} ms per grid (checksum {sum:.6e})",
        wall * 1e3
    );
}

//! Phase II design and lookup costs on the paper's depth/pitch model (models/ufss_depth.toml,
//! eq. (1)) with the integral of depth (6 augmented states), 3 measurements, 1 Hz: the ZOH,
//! the LQ gain, the Kalman gain, the whole design, and the schedule lookup on a 10 x 10 x 10
//! grid (3-axis multilinear interpolation of K (1 x 6) and L (5 x 3)), and the 1000 designs of
//! that grid (each by [`design`], and by one [`Designer`] as `ufss schedule` does).
//!
//! Run: `cargo bench -p ufss-flight --bench lqg`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use ufss_flight::lqg::{
    augment_integral, bryson, design, kalman, process_covariance, zoh, Designer, GainSchedule,
    Gains, Plant, Spec,
};
use ufss_flight::riccati::{dlqr, Options};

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

fn spec() -> Spec<f64, 5, 6, 1, 3> {
    let inf = f64::INFINITY;
    Spec {
        period: 1.0,
        integral: Some(4),
        q: bryson(&[inf, inf, 10.0, inf, 25.0, 250.0]).unwrap(),
        r: [[1.0 / 625.0]],
        process_var: [4e-4, 0.0, 0.0, 4e-4, 0.0],
        measurement_var: [0.1024, 0.01, 0.0025],
    }
}

type Table = GainSchedule<f64, 3, 16, 1000, 1, 6, 5, 3>;

fn benches(c: &mut Criterion) {
    let plant = Plant { a: A, b: B, h: H };
    let s = spec();
    let opts = Options::default();
    c.bench_function("zoh_depth5", |b| b.iter(|| zoh(black_box(&A), &B, 1.0)));
    let (phi, gamma, psi) = zoh(&A, &B, 1.0).unwrap();
    let (pa, ga) = augment_integral::<f64, 5, 6, 1>(&phi, &gamma, Some(4), 1.0).unwrap();
    c.bench_function("dlqr_depth_integral6", |b| {
        b.iter(|| dlqr(black_box(&pa), &ga, &s.q, &s.r, &opts))
    });
    let qd = process_covariance(&psi, &s.process_var).unwrap();
    c.bench_function("kalman_depth5x3", |b| {
        b.iter(|| kalman(black_box(&phi), &H, &qd, &s.measurement_var, &opts))
    });
    c.bench_function("design_depth_lqg", |b| {
        b.iter(|| design(black_box(&plant), &s, &opts))
    });
    // The 10 x 10 x 10 grid of the shipped depth controller: A12 -12..-4, A13 -0.8..0.2,
    // B11 1.5..3.5 (what `ufss schedule` designs, without the file parsing).
    let lv = |a: f64, b: f64| -> Vec<f64> {
        (0..10).map(|i| a + (b - a) * f64::from(i) / 9.0).collect()
    };
    let (a12, a13, b11) = (lv(-12.0, -4.0), lv(-0.8, 0.2), lv(1.5, 3.5));
    let mut group = c.benchmark_group("grid");
    group.sample_size(10);
    group.bench_function("grid_1000_designs", |bn| {
        bn.iter(|| {
            let mut sum = 0.0;
            for &x in &a12 {
                for &y in &a13 {
                    for &z in &b11 {
                        let mut p = plant;
                        p.a[0][1] = x;
                        p.a[0][2] = y;
                        p.b[0][0] = z;
                        sum += design(&p, &s, &opts).unwrap().gains.k[0][5];
                    }
                }
            }
            sum
        })
    });
    // The same grid as `ufss schedule` designs it: one `Designer` (gains verified without
    // reporting the spectra, which the certification computes; Phi, Psi and L shared along
    // the B11 axis, which they do not depend on).
    group.bench_function("grid_1000_designer", |bn| {
        bn.iter(|| {
            let mut designer = Designer::new(s, opts);
            let mut sum = 0.0;
            for &x in &a12 {
                for &y in &a13 {
                    for &z in &b11 {
                        let mut p = plant;
                        p.a[0][1] = x;
                        p.a[0][2] = y;
                        p.b[0][0] = z;
                        sum += designer.gains(&p).unwrap().k[0][5];
                    }
                }
            }
            sum
        })
    });
    group.finish();
    let g = design(&plant, &s, &opts).unwrap().gains;
    let levels: Vec<f64> = (0..10).map(f64::from).collect();
    let gains: Vec<Gains<f64, 1, 6, 5, 3>> = (0..1000)
        .map(|i| {
            let mut x = g;
            x.k[0][0] += f64::from(i);
            x
        })
        .collect();
    let table = Box::new(
        Table::from_parts(&["A12", "A13", "B11"], &[&levels, &levels, &levels], &gains).unwrap(),
    );
    c.bench_function("lookup_3axes_10x10x10", |b| {
        b.iter(|| table.lookup(black_box(&[3.3, 7.1, 0.4])))
    });
}

criterion_group!(lqg, benches);
criterion_main!(lqg);

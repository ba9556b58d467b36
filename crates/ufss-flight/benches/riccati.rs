//! The 5-state, 1-input DARE of the paper's depth/pitch model (models/ufss_depth.toml, eq. (1))
//! sampled at 1 s (Phi, Gamma by the matrix exponential, `linalg::phi_psi`), Q = I, R = 1:
//! the verified `dlqr` (SDA + verification) in f64 and f32, with and without one Newton step.
//!
//! Run: `cargo bench -p ufss-flight --bench riccati`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use ufss_flight::linalg::{identity, mat_vec, phi_psi};
use ufss_flight::riccati::{dlqr, Options};
use ufss_flight::Real;

fn depth_model<T: Real>() -> ([[T; 5]; 5], [[T; 1]; 5]) {
    let a = [
        [-11.564649, -8.043377, -0.319678, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-0.058782, -0.129303, -0.023765, -0.154180, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
    ];
    let b = [2.534855, 0.0, 0.0, 0.0, 0.0];
    let (phi, psi) = phi_psi(&a, 1.0).expect("the depth model discretizes");
    let g = mat_vec(&psi, &b);
    (phi.map(|r| r.map(T::lit)), g.map(|v| [T::lit(v)]))
}

fn bench_word<T: Real>(c: &mut Criterion) {
    let (a, b) = depth_model::<T>();
    let q = identity::<T, 5>();
    let r = [[T::one()]];
    for (label, opts) in [
        ("sda", Options::default()),
        (
            "sda+newton",
            Options {
                refine_steps: 1,
                ..Options::default()
            },
        ),
    ] {
        c.bench_function(&format!("dlqr_depth5x1_{label}_{}", T::NAME), |bn| {
            bn.iter(|| {
                dlqr(
                    black_box(&a),
                    black_box(&b),
                    black_box(&q),
                    black_box(&r),
                    &opts,
                )
            })
        });
    }
}

fn benches(c: &mut Criterion) {
    bench_word::<f64>(c);
    bench_word::<f32>(c);
}

criterion_group!(riccati, benches);
criterion_main!(riccati);

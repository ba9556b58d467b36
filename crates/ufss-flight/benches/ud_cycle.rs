//! One filter cycle: Thornton time update with two process-noise inputs, then three scalar
//! Bierman measurement updates (the identifier's depth/pitch cycle shape), for n = 7 and
//! n = 12, in f64 and f32; the conventional and Joseph forms beside it.
//!
//! Run: `cargo bench -p ufss-flight --bench ud_cycle`.

#![allow(clippy::needless_range_loop)] // matrix set-up by (i, j), as the formulas read

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use std::hint::black_box;
use ufss_flight::ud::{CovarianceFilter, CovarianceForm, DenseFilter, UdFilter};
use ufss_flight::Real;

struct Problem<T, const N: usize> {
    phi: [[T; N]; N],
    g: [[T; N]; 2],
    q: [T; 2],
    h: [[T; N]; 3],
    r: [T; 3],
}

/// A stable, fully coupled transition (0.95 on the diagonal, off-diagonal entries within
/// +-0.005, so every Gershgorin disc lies inside the unit circle), noise on states 0 and 3,
/// measurements of states 1, 2 and 4 (the seed paper's depth-model pattern).
fn problem<T: Real, const N: usize>() -> Problem<T, N> {
    let mut phi = [[T::zero(); N]; N];
    for i in 0..N {
        for j in 0..N {
            let v = if i == j {
                0.95
            } else {
                0.0025 * ((i * 7 + j * 3) % 5) as f64 - 0.005
            };
            phi[i][j] = T::lit(v);
        }
    }
    let mut g = [[T::zero(); N]; 2];
    g[0][0] = T::one();
    g[1][3] = T::one();
    let mut h = [[T::zero(); N]; 3];
    h[0][4] = T::one();
    h[1][2] = T::one();
    h[2][1] = T::one();
    Problem {
        phi,
        g,
        q: [T::lit(1e-3), T::lit(2e-3)],
        h,
        r: [T::lit(0.1), T::lit(0.01), T::lit(0.01)],
    }
}

fn cycle<T: Real, const N: usize, F: CovarianceFilter<T, N>>(f: &mut F, p: &Problem<T, N>, z: T) {
    f.predict(&p.phi, &p.g, &p.q).unwrap();
    for (h, &r) in p.h.iter().zip(&p.r) {
        f.update(z, h, r, Some(T::lit(5.0))).unwrap();
    }
}

fn bench_n<T: Real, const N: usize>(c: &mut Criterion) {
    let p = problem::<T, N>();
    let mut group = c.benchmark_group(format!("cycle_n{N}_{}", T::NAME));
    // Each batch of iterations starts from the same prior, so the figure is the cost of a
    // cycle, not of wherever a long run of one synthetic problem happens to drift.
    let ud = UdFilter::<T, N>::from_diagonal([T::zero(); N], [T::one(); N]).unwrap();
    group.bench_function(BenchmarkId::from_parameter("ud"), |b| {
        b.iter_batched_ref(
            || ud,
            |f| cycle(f, &p, black_box(T::lit(0.1))),
            BatchSize::SmallInput,
        )
    });
    let mut eye = [[T::zero(); N]; N];
    for (i, row) in eye.iter_mut().enumerate() {
        row[i] = T::one();
    }
    for form in [CovarianceForm::Conventional, CovarianceForm::Joseph] {
        let d = DenseFilter::<T, N>::new([T::zero(); N], &eye, form).unwrap();
        group.bench_function(
            BenchmarkId::from_parameter(format!("{form:?}").to_lowercase()),
            |b| {
                b.iter_batched_ref(
                    || d,
                    |f| cycle(f, &p, black_box(T::lit(0.1))),
                    BatchSize::SmallInput,
                )
            },
        );
    }
    group.finish();
}

/// The two halves of the n = 7 f64 U-D cycle, to see where the time goes.
fn bench_parts(c: &mut Criterion) {
    let p = problem::<f64, 7>();
    let ud = UdFilter::<f64, 7>::from_diagonal([0.0; 7], [1.0; 7]).unwrap();
    let mut group = c.benchmark_group("parts_n7_f64_ud");
    group.bench_function("thornton_predict", |b| {
        b.iter_batched_ref(
            || ud,
            |f| f.predict(&p.phi, &p.g, &p.q).unwrap(),
            BatchSize::SmallInput,
        )
    });
    group.bench_function("batch_overhead", |b| {
        b.iter_batched_ref(|| ud, |f| black_box(f.x()[0]), BatchSize::SmallInput)
    });
    group.bench_function("bierman_update_x3", |b| {
        b.iter_batched_ref(
            || ud,
            |f| {
                for (h, &r) in p.h.iter().zip(&p.r) {
                    f.update(black_box(0.1), h, r, Some(5.0)).unwrap();
                }
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_parts(c);
    bench_n::<f64, 7>(c);
    bench_n::<f32, 7>(c);
    bench_n::<f64, 12>(c);
    bench_n::<f32, 12>(c);
}

criterion_group!(ud_cycle, benches);
criterion_main!(ud_cycle);

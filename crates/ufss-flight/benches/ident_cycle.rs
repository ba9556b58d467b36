//! Cost of one 1 s measurement cycle of the seed paper's identifier (5 states + 2 parameters,
//! 3 scalar measurements): one fine-step time update (eqs. (5), (6), (11)) and the sequential
//! measurement update of Fig. 8, with and without the batch-boundary fold and recompute of
//! Phi_x and Psi (Fig. 9, eq. (4)). Results in benches/RESULTS.md, section "Identifier".

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use std::hint::black_box;
use ufss_flight::ident::{
    Entry, Identifier, LinearModel, ParameterSpec, Settings, UdIdentifierState,
};
use ufss_flight::linalg::{mat_vec, phi_psi};

type Id = Identifier<f64, 5, 1, 3, 2, 7>;
type State = UdIdentifierState<f64, 5, 1, 3, 2, 7>;

fn model() -> LinearModel<f64, 5, 1, 3> {
    let mut m = LinearModel::<f64, 5, 1, 3>::zeros();
    m.a = [
        [-1.0, -0.5, -0.08, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-0.002, -0.01, -0.0589, -0.4, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
    ];
    m.b = [[0.04], [0.0], [0.0], [0.0], [0.0]];
    m.gamma[0][0] = 1.0;
    m.gamma[1][3] = 1.0;
    m.n_w = 2;
    m.q = [4e-4, 4e-4, 0.0, 0.0, 0.0];
    m.h = [
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
    ];
    m.r = [0.1, 0.01, 0.0025];
    m
}

/// Noise-free square-wave data (the cost does not depend on the noise).
fn data(n: usize) -> Vec<([f64; 1], [Option<f64>; 3])> {
    let m = model();
    let (phi, psi) = phi_psi(&m.a, 1.0).unwrap();
    let mut x = [0.0; 5];
    (0..n)
        .map(|k| {
            let u = if (k / 30) % 2 == 0 { 5.0 } else { -5.0 };
            let f = mat_vec(&psi, &m.b_times(&[u]));
            let px = mat_vec(&phi, &x);
            for i in 0..5 {
                x[i] = px[i] + f[i];
            }
            ([u], [Some(x[4]), Some(x[2]), Some(x[1])])
        })
        .collect()
}

fn identifier() -> (Id, State) {
    let p = |n: &str, s: f64| ParameterSpec {
        entry: Entry::parse(n).unwrap(),
        initial: 0.0,
        sigma: s,
        tau_s: 1e6,
    };
    let id = Identifier::new(model(), [p("A12", 1.0), p("A13", 0.3)], Settings::paper()).unwrap();
    let st = id.init_ud([0.0; 5], [1.0; 5]).unwrap();
    (id, st)
}

fn bench(c: &mut Criterion) {
    let d = data(400);
    // Position the filter 200 s into a run (converged), at the start of a batch.
    let (id, mut base) = identifier();
    for (u, z) in &d[..200] {
        id.step(&mut base, u).unwrap();
        id.measure(&mut base, z).unwrap();
    }
    assert_eq!(base.steps() % 5, 0);
    let mut g = c.benchmark_group("ident_cycle_5x2_3meas");
    g.bench_function("batch_of_5_cycles_incl_boundary", |b| {
        b.iter_batched(
            || base.clone(),
            |mut st| {
                for (u, z) in &d[200..205] {
                    id.step(&mut st, black_box(u)).unwrap();
                    id.measure(&mut st, black_box(z)).unwrap();
                }
                st
            },
            BatchSize::SmallInput,
        )
    });
    let mut inner = base.clone();
    for (u, z) in &d[200..201] {
        id.step(&mut inner, u).unwrap();
        id.measure(&mut inner, z).unwrap();
    }
    g.bench_function("inner_cycle", |b| {
        b.iter_batched(
            || inner.clone(),
            |mut st| {
                id.step(&mut st, black_box(&d[201].0)).unwrap();
                id.measure(&mut st, black_box(&d[201].1)).unwrap();
                st
            },
            BatchSize::SmallInput,
        )
    });
    let mut before_boundary = base.clone();
    for (u, z) in &d[200..204] {
        id.step(&mut before_boundary, u).unwrap();
        id.measure(&mut before_boundary, z).unwrap();
    }
    g.bench_function("boundary_cycle", |b| {
        b.iter_batched(
            || before_boundary.clone(),
            |mut st| {
                id.step(&mut st, black_box(&d[204].0)).unwrap();
                assert_eq!(st.steps() % 5, 0);
                id.measure(&mut st, black_box(&d[204].1)).unwrap();
                st
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("phi_psi_5x5_dt1", |b| {
        let a = model().a;
        b.iter(|| phi_psi(black_box(&a), black_box(1.0)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Property tests of every U-D update against the plain dense formula (f64 to 1e-10
//! relative, f32 to 2e-4 relative on well-conditioned problems), and the gate and
//! bad-input contracts.

use super::*;
use proptest::prelude::*;
use std::vec::Vec;

type M<const N: usize> = [[f64; N]; N];

fn matmul<const N: usize>(a: &M<N>, b: &M<N>) -> M<N> {
    let mut c = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

fn transpose<const N: usize>(a: &M<N>) -> M<N> {
    let mut t = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            t[j][i] = a[i][j];
        }
    }
    t
}

fn rel_err<const N: usize>(a: &M<N>, b: &M<N>) -> f64 {
    let mut num: f64 = 0.0;
    let mut den: f64 = 0.0;
    for i in 0..N {
        for j in 0..N {
            num = num.max((a[i][j] - b[i][j]).abs());
            den = den.max(b[i][j].abs());
        }
    }
    num / den
}

fn vec_err<const N: usize>(a: &[f64; N], b: &[f64; N], scale: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// A random SPD matrix L L' + n/4 I from entries in [-1, 1].
fn spd<const N: usize>(e: &[f64]) -> M<N> {
    let mut l = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            l[i][j] = e[i * N + j];
        }
    }
    let mut p = matmul(&l, &transpose(&l));
    for (i, row) in p.iter_mut().enumerate() {
        row[i] += N as f64 / 4.0;
    }
    p
}

fn mat<const N: usize>(e: &[f64]) -> M<N> {
    let mut a = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            a[i][j] = e[i * N + j];
        }
    }
    a
}

fn arr<const N: usize>(e: &[f64]) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(&e[..N]);
    a
}

fn entries(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-1.0f64..1.0, n)
}

/// Dense scalar update: K = P h / S, P+ = P - K h P, x+ = x + K y.
fn dense_update<const N: usize>(
    x: &[f64; N],
    p: &M<N>,
    z: f64,
    h: &[f64; N],
    r: f64,
) -> ([f64; N], M<N>, f64, f64) {
    let mut ph = [0.0; N];
    for i in 0..N {
        for k in 0..N {
            ph[i] += p[i][k] * h[k];
        }
    }
    let s: f64 = h.iter().zip(&ph).map(|(a, b)| a * b).sum::<f64>() + r;
    let y = z - h.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
    let mut xn = *x;
    let mut pn = *p;
    for i in 0..N {
        xn[i] += ph[i] / s * y;
        for j in 0..N {
            pn[i][j] -= ph[i] * ph[j] / s;
        }
    }
    (xn, pn, y, s)
}

const N: usize = 6;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn factorize_round_trips(e in entries(N * N)) {
        let p = spd::<N>(&e);
        let f = UdFactors::<f64, N>::factorize(&p).unwrap();
        prop_assert!(rel_err(&f.covariance(), &p) < 1e-12);
        for i in 0..N {
            prop_assert!(f.d()[i] > 0.0);
            prop_assert_eq!(f.u()[i][i], 1.0);
            for j in 0..i {
                prop_assert_eq!(f.u()[i][j], 0.0);
            }
        }
    }

    #[test]
    fn variance_along_matches_quadratic_form(e in entries(N * N), v in entries(N)) {
        let p = spd::<N>(&e);
        let v = arr::<N>(&v);
        let f = UdFactors::<f64, N>::factorize(&p).unwrap();
        let mut want = 0.0;
        for i in 0..N { for j in 0..N { want += v[i] * p[i][j] * v[j]; } }
        prop_assert!((f.variance_along(&v) - want).abs() <= 1e-12 * want.abs().max(1.0));
        let filt = UdFilter::new([0.0; N], &p).unwrap();
        let diag = filt.covariance_diagonal();
        for i in 0..N {
            prop_assert!((diag[i] - p[i][i]).abs() <= 1e-12 * p[i][i]);
        }
    }

    #[test]
    fn bierman_matches_dense(e in entries(N * N), x in entries(N), h in entries(N),
                             z in -3.0f64..3.0, r in 0.01f64..4.0) {
        let p = spd::<N>(&e);
        let (x, h) = (arr::<N>(&x), arr::<N>(&h));
        let mut f = UdFilter::new(x, &p).unwrap();
        let out = f.update(z, &h, r, None).unwrap();
        let (xw, pw, yw, sw) = dense_update(&x, &p, z, &h, r);
        prop_assert!(out.accepted);
        prop_assert!((out.y - yw).abs() < 1e-12 * yw.abs().max(1.0));
        prop_assert!((out.s - sw).abs() < 1e-12 * sw);
        prop_assert!(rel_err(&f.covariance(), &pw) < 1e-10);
        prop_assert!(vec_err(f.x(), &xw, 1.0 + xw.iter().fold(0.0f64, |a, b| a.max(b.abs()))) < 1e-10);
        prop_assert!(f.d().iter().all(|&d| d > 0.0));
        // Conventional and Joseph give the same answer on a well-conditioned problem.
        for form in [CovarianceForm::Conventional, CovarianceForm::Joseph] {
            let mut g = DenseFilter::new(x, &p, form).unwrap();
            g.update(z, &h, r, None).unwrap();
            prop_assert!(rel_err(&g.covariance(), &pw) < 1e-10);
            prop_assert!(vec_err(g.x(), &xw, 1.0 + xw.iter().fold(0.0f64, |a, b| a.max(b.abs()))) < 1e-10);
        }
    }

    #[test]
    fn thornton_matches_dense(e in entries(N * N), ph in entries(N * N), g in entries(3 * N),
                              q in proptest::collection::vec(0.0f64..2.0, 3), x in entries(N)) {
        let p = spd::<N>(&e);
        let phi = mat::<N>(&ph);
        let x = arr::<N>(&x);
        let cols: [[f64; N]; 3] = [arr(&g[0..N]), arr(&g[N..2 * N]), arr(&g[2 * N..])];
        let mut want = matmul(&matmul(&phi, &p), &transpose(&phi));
        for (c, col) in cols.iter().enumerate() {
            for i in 0..N { for j in 0..N { want[i][j] += col[i] * q[c] * col[j]; } }
        }
        let mut xw = [0.0; N];
        for i in 0..N { for k in 0..N { xw[i] += phi[i][k] * x[k]; } }
        let mut f = UdFilter::new(x, &p).unwrap();
        f.predict(&phi, &cols, &q).unwrap();
        prop_assert!(rel_err(&f.covariance(), &want) < 1e-10);
        prop_assert!(vec_err(f.x(), &xw, 1.0 + xw.iter().fold(0.0f64, |a, b| a.max(b.abs()))) < 1e-12);
        prop_assert!(f.d().iter().all(|&d| d >= 0.0));
        for form in [CovarianceForm::Conventional, CovarianceForm::Joseph] {
            let mut d = DenseFilter::new(x, &p, form).unwrap();
            d.predict(&phi, &cols, &q).unwrap();
            prop_assert!(rel_err(&d.covariance(), &want) < 1e-12);
        }
    }

    #[test]
    fn correlated_process_noise_matches_dense(e in entries(N * N), ph in entries(N * N),
                                              g in entries(2 * N), qe in entries(4)) {
        let p = spd::<N>(&e);
        let phi = mat::<N>(&ph);
        let cols: [[f64; N]; 2] = [arr(&g[0..N]), arr(&g[N..])];
        // Q = L L' + 0.1 I (2x2), full.
        let l = [[qe[0], qe[1]], [qe[2], qe[3]]];
        let mut qf = [0.0; 4];
        for i in 0..2 { for j in 0..2 {
            qf[i * 2 + j] = l[i][0] * l[j][0] + l[i][1] * l[j][1] + if i == j { 0.1 } else { 0.0 };
        } }
        let mut want = matmul(&matmul(&phi, &p), &transpose(&phi));
        for i in 0..N { for j in 0..N { for a in 0..2 { for b in 0..2 {
            want[i][j] += cols[a][i] * qf[a * 2 + b] * cols[b][j];
        } } } }
        let mut f = UdFilter::new([0.0; N], &p).unwrap();
        f.predict_correlated(&phi, &cols, &qf).unwrap();
        prop_assert!(rel_err(&f.covariance(), &want) < 1e-10);
    }

    #[test]
    fn markov_matches_dense(e in entries(N * N), j in 0usize..N, m in -1.0f64..1.0,
                            q in 0.0f64..2.0, x in entries(N)) {
        let p = spd::<N>(&e);
        let x = arr::<N>(&x);
        let mut phi = [[0.0; N]; N];
        for (i, row) in phi.iter_mut().enumerate() { row[i] = 1.0; }
        phi[j][j] = m;
        let mut want = matmul(&matmul(&phi, &p), &transpose(&phi));
        want[j][j] += q;
        let mut f = UdFilter::new(x, &p).unwrap();
        f.markov(j, m, q).unwrap();
        prop_assert!(rel_err(&f.covariance(), &want) < 1e-10, "err {}", rel_err(&f.covariance(), &want));
        prop_assert!((f.x()[j] - m * x[j]).abs() < 1e-15);
        prop_assert!(f.d().iter().all(|&d| d >= 0.0));
        let mut d = DenseFilter::new(x, &p, CovarianceForm::Conventional).unwrap();
        d.markov(j, m, q).unwrap();
        prop_assert!(rel_err(&d.covariance(), &want) < 1e-12);
    }

    #[test]
    fn vector_update_matches_batch_formula(e in entries(N * N), hs in entries(3 * N),
                                           z in entries(3), re in entries(9), correlated in any::<bool>()) {
        let p = spd::<N>(&e);
        let h: [[f64; N]; 3] = [arr(&hs[0..N]), arr(&hs[N..2 * N]), arr(&hs[2 * N..])];
        // R = L L' + 0.2 I, or its diagonal.
        let mut rf = [0.0; 9];
        for i in 0..3 { for j in 0..3 {
            let mut s = if i == j { 0.2 } else { 0.0 };
            for k in 0..3 { s += re[i * 3 + k] * re[j * 3 + k]; }
            rf[i * 3 + j] = if correlated || i == j { s } else { 0.0 };
        } }
        // Batch formula: S = H P H' + R, K = P H' S^-1, P+ = P - K H P.
        let mut pht = [[0.0; 3]; N];
        for i in 0..N { for a in 0..3 { for k in 0..N { pht[i][a] += p[i][k] * h[a][k]; } } }
        let mut s = [[0.0; 3]; 3];
        for a in 0..3 { for b in 0..3 {
            s[a][b] = rf[a * 3 + b];
            for k in 0..N { s[a][b] += h[a][k] * pht[k][b]; }
        } }
        let det = s[0][0] * (s[1][1] * s[2][2] - s[1][2] * s[2][1])
            - s[0][1] * (s[1][0] * s[2][2] - s[1][2] * s[2][0])
            + s[0][2] * (s[1][0] * s[2][1] - s[1][1] * s[2][0]);
        let mut si = [[0.0; 3]; 3];
        for a in 0..3 { for b in 0..3 {
            let (r0, r1) = ((b + 1) % 3, (b + 2) % 3);
            let (c0, c1) = ((a + 1) % 3, (a + 2) % 3);
            si[a][b] = (s[r0][c0] * s[r1][c1] - s[r0][c1] * s[r1][c0]) / det;
        } }
        let mut k = [[0.0; 3]; N];
        for i in 0..N { for a in 0..3 { for b in 0..3 { k[i][a] += pht[i][b] * si[b][a]; } } }
        let mut want = p;
        for i in 0..N { for j in 0..N { for a in 0..3 { want[i][j] -= k[i][a] * pht[j][a]; } } }
        let mut xw = [0.0; N];
        for i in 0..N { for a in 0..3 { xw[i] += k[i][a] * z[a]; } }
        let mut f = UdFilter::new([0.0; N], &p).unwrap();
        let mut out = [ScalarUpdate::default(); 3];
        if correlated {
            f.update_correlated(&z, &h, &rf, None, &mut out).unwrap();
        } else {
            f.update_vector(&z, &h, &[rf[0], rf[4], rf[8]], None, &mut out).unwrap();
        }
        prop_assert!(rel_err(&f.covariance(), &want) < 1e-9, "err {}", rel_err(&f.covariance(), &want));
        prop_assert!(vec_err(f.x(), &xw, 1.0 + xw.iter().fold(0.0f64, |a, b| a.max(b.abs()))) < 1e-9);
    }

    #[test]
    fn f32_cycle_tracks_f64(e in entries(N * N), ph in entries(N * N), h in entries(N),
                            z in -3.0f64..3.0) {
        let p = spd::<N>(&e);
        let mut phi = mat::<N>(&ph);
        for row in phi.iter_mut() { for v in row.iter_mut() { *v *= 0.4; } }
        let h = arr::<N>(&h);
        let g = [[1.0; N]];
        let mut f64f = UdFilter::new([0.0; N], &p).unwrap();
        let p32 = p.map(|r| r.map(|v| v as f32));
        let mut f32f = UdFilter::new([0.0f32; N], &p32).unwrap();
        for _ in 0..5 {
            f64f.predict(&phi, &g, &[0.5]).unwrap();
            f64f.update(z, &h, 0.3, None).unwrap();
            f32f.predict(&phi.map(|r| r.map(|v| v as f32)), &[[1.0f32; N]], &[0.5]).unwrap();
            f32f.update(z as f32, &h.map(|v| v as f32), 0.3, None).unwrap();
        }
        let c32 = f32f.covariance().map(|r| r.map(|v| v as f64));
        prop_assert!(rel_err(&c32, &f64f.covariance()) < 2e-4, "err {}", rel_err(&c32, &f64f.covariance()));
    }
}

#[test]
fn gate_rejection_changes_nothing() {
    let p = spd::<4>(&[
        0.3, -0.2, 0.5, 0.1, 0.0, 0.7, -0.4, 0.2, 0.9, 0.1, -0.3, 0.6, 0.2, 0.8, -0.1, 0.4,
    ]);
    let h = [1.0, 0.0, 0.5, 0.0];
    let mut f = UdFilter::new([0.1, 0.2, 0.3, 0.4], &p).unwrap();
    let before = f;
    // Innovation y = 100, S about 1: far outside a 3-sigma gate.
    let out = f.update(100.0, &h, 0.5, Some(3.0)).unwrap();
    assert!(!out.accepted);
    assert!(out.y * out.y > 9.0 * out.s);
    assert_eq!(f, before);
    // The same measurement passes a wide enough gate and then does change the filter.
    let k = (out.y * out.y / out.s).sqrt() * 1.01;
    let out2 = f.update(100.0, &h, 0.5, Some(k)).unwrap();
    assert!(out2.accepted);
    assert_ne!(f, before);
    for form in [CovarianceForm::Conventional, CovarianceForm::Joseph] {
        let mut d = DenseFilter::new([0.1, 0.2, 0.3, 0.4], &p, form).unwrap();
        let b = d;
        assert!(!d.update(100.0, &h, 0.5, Some(3.0)).unwrap().accepted);
        assert_eq!(d, b);
    }
}

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let mut f = UdFilter::<f64, 3>::from_diagonal([0.0; 3], [1.0; 3]).unwrap();
    let before = f;
    let eye = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let nan = f64::NAN;
    assert_eq!(
        f.update(nan, &[1.0, 0.0, 0.0], 1.0, None),
        Err(FilterError::NonFinite {
            operand: Operand::Z,
            index: 0
        })
    );
    assert_eq!(
        f.update(1.0, &[1.0, f64::INFINITY, 0.0], 1.0, None),
        Err(FilterError::NonFinite {
            operand: Operand::H,
            index: 1
        })
    );
    assert_eq!(
        f.update(1.0, &[1.0, 0.0, 0.0], 0.0, None),
        Err(FilterError::NotPositive {
            operand: Operand::R,
            index: 0
        })
    );
    assert_eq!(
        f.update(1.0, &[1.0, 0.0, 0.0], 1.0, Some(-1.0)),
        Err(FilterError::NotPositive {
            operand: Operand::Gate,
            index: 0
        })
    );
    let mut bad_phi = eye;
    bad_phi[2][1] = nan;
    assert_eq!(
        f.predict(&bad_phi, &[[1.0, 0.0, 0.0]], &[1.0]),
        Err(FilterError::NonFinite {
            operand: Operand::Phi,
            index: 7
        })
    );
    assert_eq!(
        f.predict(&eye, &[[1.0, 0.0, 0.0]], &[-1.0]),
        Err(FilterError::Negative {
            operand: Operand::Q,
            index: 0
        })
    );
    assert_eq!(
        f.predict(&eye, &[[1.0, 0.0, 0.0]], &[1.0, 2.0]),
        Err(FilterError::Dimension {
            operand: Operand::Q,
            expected: 1,
            found: 2
        })
    );
    assert_eq!(
        f.predict(&eye, &[[0.0; 3]; 4], &[1.0; 4]),
        Err(FilterError::TooMany {
            operand: Operand::G,
            limit: 3,
            found: 4
        })
    );
    assert_eq!(
        f.markov(3, 0.5, 0.1),
        Err(FilterError::BadIndex { index: 3 })
    );
    assert_eq!(
        f.markov_decay(&[0, 0], &[1.0, 1.0], &[1.0, 1.0], 1.0),
        Err(FilterError::BadIndex { index: 0 })
    );
    assert_eq!(
        f.markov_decay(&[0], &[-1.0], &[1.0], 1.0),
        Err(FilterError::Negative {
            operand: Operand::Tau,
            index: 0
        })
    );
    let mut out = [ScalarUpdate::default(); 2];
    assert_eq!(
        f.update_vector(
            &[1.0, nan],
            &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[1.0, 1.0],
            None,
            &mut out
        ),
        Err(FilterError::NonFinite {
            operand: Operand::Z,
            index: 0
        })
    );
    assert_eq!(
        f.update_correlated(
            &[1.0, 1.0],
            &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[1.0, 2.0, 2.0, 1.0],
            None,
            &mut out
        ),
        Err(FilterError::NotPositiveDefinite {
            operand: Operand::R,
            index: 1
        })
    );
    assert_eq!(f, before);
    // Covariances that are not positive definite or not symmetric.
    assert_eq!(
        UdFilter::new([0.0; 2], &[[1.0, 2.0], [2.0, 1.0]]),
        Err(FilterError::NotPositiveDefinite {
            operand: Operand::P,
            index: 0
        })
    );
    assert_eq!(
        UdFilter::new([0.0; 2], &[[1.0, 0.5], [0.4, 1.0]]),
        Err(FilterError::NotSymmetric {
            operand: Operand::P,
            row: 0,
            col: 1
        })
    );
    assert_eq!(
        UdFilter::new([0.0; 2], &[[1.0, 0.0], [0.0, -1.0]]),
        Err(FilterError::NotPositiveDefinite {
            operand: Operand::P,
            index: 1
        })
    );
}

#[test]
fn markov_limits() {
    let (m, q) = markov_coefficients(f64::INFINITY, 2.0, 1.0).unwrap();
    assert_eq!((m, q), (1.0, 0.0));
    let (m, q) = markov_coefficients(0.0, 2.0, 1.0).unwrap();
    assert_eq!((m, q), (0.0, 4.0));
    let (m, q) = markov_coefficients(10.0, 2.0, 1.0).unwrap();
    assert!((m - (-0.1f64).exp()).abs() < 1e-15);
    assert!((q - 4.0 * (1.0 - m * m)).abs() < 1e-15);
    // A long run of Markov steps drives the variance to sigma^2 from any start.
    let mut f = UdFilter::<f64, 2>::new([1.0, 0.0], &[[9.0, 1.0], [1.0, 1.0]]).unwrap();
    for _ in 0..2000 {
        f.markov_decay(&[0], &[10.0], &[2.0], 1.0).unwrap();
    }
    let c = f.covariance();
    assert!((c[0][0] - 4.0).abs() < 1e-9);
    assert!(c[0][1].abs() < 1e-9);
    assert!((c[1][1] - 1.0).abs() < 1e-12);
}

/// f32 runs of every update against the f64 dense formula on the same (f32-rounded) inputs.
/// Stated tolerance: 5e-4 relative (the random problems have condition numbers up to about
/// 1e2, and f32 epsilon is 1.2e-7).
mod single_precision {
    use super::*;

    const TOL32: f64 = 5e-4;

    fn r32(v: f64) -> f64 {
        v as f32 as f64
    }

    fn m32<const K: usize>(m: &M<K>) -> M<K> {
        m.map(|r| r.map(r32))
    }

    fn to32<const K: usize>(m: &M<K>) -> [[f32; K]; K] {
        m.map(|r| r.map(|v| v as f32))
    }

    fn widen<const K: usize>(m: &[[f32; K]; K]) -> M<K> {
        m.map(|r| r.map(|v| v as f64))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100))]

        #[test]
        fn factorize_f32(e in entries(N * N)) {
            let p = m32(&spd::<N>(&e));
            let f = UdFactors::<f32, N>::factorize(&to32(&p)).unwrap();
            prop_assert!(rel_err(&widen(&f.covariance()), &p) < TOL32);
        }

        #[test]
        fn bierman_f32(e in entries(N * N), h in entries(N), z in -3.0f64..3.0, r in 0.01f64..4.0) {
            let p = m32(&spd::<N>(&e));
            let h = arr::<N>(&h).map(r32);
            let (z, r) = (r32(z), r32(r));
            let mut f = UdFilter::new([0.0f32; N], &to32(&p)).unwrap();
            f.update(z as f32, &h.map(|v| v as f32), r as f32, None).unwrap();
            let (xw, pw, _, _) = dense_update(&[0.0; N], &p, z, &h, r);
            prop_assert!(rel_err(&widen(&f.covariance()), &pw) < TOL32);
            prop_assert!(vec_err(&f.x().map(|v| v as f64), &xw, 1.0 + xw.iter().fold(0.0f64, |a, b| a.max(b.abs()))) < TOL32);
            prop_assert!(f.d().iter().all(|&d| d > 0.0));
        }

        #[test]
        fn thornton_f32(e in entries(N * N), ph in entries(N * N), g in entries(2 * N),
                        q in proptest::collection::vec(0.0f64..2.0, 2)) {
            let p = m32(&spd::<N>(&e));
            let phi = m32(&mat::<N>(&ph));
            let cols: [[f64; N]; 2] = [arr::<N>(&g[0..N]).map(r32), arr::<N>(&g[N..]).map(r32)];
            let q: Vec<f64> = q.iter().map(|&v| r32(v)).collect();
            let mut want = matmul(&matmul(&phi, &p), &transpose(&phi));
            for (c, col) in cols.iter().enumerate() {
                for i in 0..N { for j in 0..N { want[i][j] += col[i] * q[c] * col[j]; } }
            }
            let mut f = UdFilter::new([0.0f32; N], &to32(&p)).unwrap();
            let q32: Vec<f32> = q.iter().map(|&v| v as f32).collect();
            f.predict(&to32(&phi), &cols.map(|c| c.map(|v| v as f32)), &q32).unwrap();
            prop_assert!(rel_err(&widen(&f.covariance()), &want) < TOL32);
        }

        #[test]
        fn markov_f32(e in entries(N * N), j in 0usize..N, m in -1.0f64..1.0, q in 0.0f64..2.0) {
            let p = m32(&spd::<N>(&e));
            let (m, q) = (r32(m), r32(q));
            let mut want = p;
            for k in 0..N { want[j][k] *= m; want[k][j] *= m; }
            want[j][j] += q;
            let mut f = UdFilter::new([0.0f32; N], &to32(&p)).unwrap();
            f.markov(j, m as f32, q as f32).unwrap();
            prop_assert!(rel_err(&widen(&f.covariance()), &want) < TOL32);
        }

        #[test]
        fn correlated_update_f32(e in entries(N * N), hs in entries(2 * N), z in entries(2)) {
            let p = m32(&spd::<N>(&e));
            let h: [[f64; N]; 2] = [arr::<N>(&hs[0..N]).map(r32), arr::<N>(&hs[N..]).map(r32)];
            let rf = [0.5, 0.125, 0.125, 0.375];
            // Two correlated scalars, as a batch: S = H P H' + R, P+ = P - P H' S^-1 H P.
            let mut pht = [[0.0; 2]; N];
            for i in 0..N { for a in 0..2 { for k in 0..N { pht[i][a] += p[i][k] * h[a][k]; } } }
            let mut s = [[0.0; 2]; 2];
            for a in 0..2 { for b in 0..2 {
                s[a][b] = rf[a * 2 + b];
                for k in 0..N { s[a][b] += h[a][k] * pht[k][b]; }
            } }
            let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
            let si = [[s[1][1] / det, -s[0][1] / det], [-s[1][0] / det, s[0][0] / det]];
            let mut want = p;
            for i in 0..N { for j in 0..N { for a in 0..2 { for b in 0..2 {
                want[i][j] -= pht[i][a] * si[a][b] * pht[j][b];
            } } } }
            let mut f = UdFilter::new([0.0f32; N], &to32(&p)).unwrap();
            let mut out = [ScalarUpdate::default(); 2];
            let z32 = [r32(z[0]) as f32, r32(z[1]) as f32];
            f.update_correlated(&z32, &h.map(|r| r.map(|v| v as f32)), &rf.map(|v| v as f32), None, &mut out).unwrap();
            prop_assert!(rel_err(&widen(&f.covariance()), &want) < TOL32);
        }
    }
}

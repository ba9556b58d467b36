//! Why a Riccati problem has no stabilizing solution: the Popov-Belevitch-Hautus tests at the
//! eigenvalues of A on or outside the stability boundary (Hautus 1969). (A, B) is stabilizable
//! iff `[A - lambda I, B]` has full row rank at every such eigenvalue; a mode on the boundary
//! with `[A' - conj(lambda) I, Q]` rank deficient is unobservable from Q and puts an eigenvalue
//! of the Hamiltonian (symplectic pencil) on the boundary. Run only after a failure.

use super::dense::{fro, transpose, Rect};
use super::eig::eigenvalues;
use super::verify::Kind;
use super::RiccatiError;
use crate::Real;
use num_traits::Float;

/// The reason, if one of the PBH tests finds it.
pub(crate) fn diagnose<T: Real, const N: usize, const M: usize>(
    kind: Kind,
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
) -> Option<RiccatiError> {
    let ev = eigenvalues(a)?;
    let tol = Float::cbrt(T::epsilon().wide());
    let scale = fro(a).max(1.0);
    let at = transpose(a);
    for &(re, im) in ev.iter().filter(|e| e.1 >= T::zero()) {
        let (wr, wi) = (re.wide(), im.wide());
        let (unstable, boundary) = match kind {
            Kind::Discrete => {
                let m = Float::hypot(wr, wi);
                (m >= 1.0 - tol, (m - 1.0).abs() <= tol)
            }
            Kind::Continuous => (wr >= -tol * scale, wr.abs() <= tol * scale),
        };
        let eigenvalue = (wr, wi);
        if unstable && !full_row_rank(a, (re, im), b, tol) {
            return Some(RiccatiError::NotStabilizable { eigenvalue });
        }
        if boundary && !full_row_rank(&at, (re, -im), q, tol) {
            return Some(RiccatiError::NotDetectable { eigenvalue });
        }
    }
    None
}

/// Whether the complex `N x (N + K)` matrix `[C - lambda I, D]` has full row rank: modified
/// Gram-Schmidt with pivoting on its rows (largest remaining row first, two passes), rank
/// deficient when a remaining row's norm falls below `tol` times the norm of `[C, D]`.
fn full_row_rank<T: Real, const N: usize, const K: usize>(
    c: &Rect<T, N, N>,
    lambda: (T, T),
    d: &Rect<T, N, K>,
    tol: f64,
) -> bool {
    // Rows as complex vectors, in f64: (re, im) for the N + K entries.
    let mut cr = [[0.0f64; N]; N];
    let mut ci = [[0.0f64; N]; N];
    let mut dr = [[0.0f64; K]; N];
    let mut di = [[0.0f64; K]; N];
    for i in 0..N {
        for j in 0..N {
            cr[i][j] = c[i][j].wide();
        }
        cr[i][i] -= lambda.0.wide();
        ci[i][i] = -lambda.1.wide();
        for j in 0..K {
            dr[i][j] = d[i][j].wide();
        }
    }
    let thresh = tol * (fro(c) + fro(d)).max(f64::MIN_POSITIVE);
    let norm2 = |i: usize,
                 cr: &[[f64; N]; N],
                 ci: &[[f64; N]; N],
                 dr: &[[f64; K]; N],
                 di: &[[f64; K]; N]| {
        let s: f64 = (0..N)
            .map(|j| cr[i][j] * cr[i][j] + ci[i][j] * ci[i][j])
            .sum();
        s + (0..K)
            .map(|j| dr[i][j] * dr[i][j] + di[i][j] * di[i][j])
            .sum::<f64>()
    };
    let mut done = [false; N];
    for _ in 0..N {
        let mut best = usize::MAX;
        let mut best_n = -1.0;
        for i in 0..N {
            if !done[i] {
                let n = norm2(i, &cr, &ci, &dr, &di);
                if n > best_n {
                    best_n = n;
                    best = i;
                }
            }
        }
        if best == usize::MAX {
            break;
        }
        let nrm = Float::sqrt(best_n);
        if nrm.is_nan() || nrm <= thresh {
            return false;
        }
        done[best] = true;
        for j in 0..N {
            cr[best][j] /= nrm;
            ci[best][j] /= nrm;
        }
        for j in 0..K {
            dr[best][j] /= nrm;
            di[best][j] /= nrm;
        }
        for _pass in 0..2 {
            for i in 0..N {
                if done[i] {
                    continue;
                }
                // <row_i, q> = sum row_i * conj(q); row_i -= <row_i, q> q.
                let (mut pr, mut pi) = (0.0f64, 0.0f64);
                for j in 0..N {
                    pr += cr[i][j] * cr[best][j] + ci[i][j] * ci[best][j];
                    pi += ci[i][j] * cr[best][j] - cr[i][j] * ci[best][j];
                }
                for j in 0..K {
                    pr += dr[i][j] * dr[best][j] + di[i][j] * di[best][j];
                    pi += di[i][j] * dr[best][j] - dr[i][j] * di[best][j];
                }
                for j in 0..N {
                    let (qr, qi) = (cr[best][j], ci[best][j]);
                    cr[i][j] -= pr * qr - pi * qi;
                    ci[i][j] -= pr * qi + pi * qr;
                }
                for j in 0..K {
                    let (qr, qi) = (dr[best][j], di[best][j]);
                    dr[i][j] -= pr * qr - pi * qi;
                    di[i][j] -= pr * qi + pi * qr;
                }
            }
        }
    }
    true
}

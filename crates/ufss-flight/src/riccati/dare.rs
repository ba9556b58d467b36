//! The discrete algebraic Riccati equation by the structure-preserving doubling algorithm.
//!
//! SDA (Chu, Fan, Lin & Wang 2004, Alg. 2.1; Lin & Xu 2006): with `A_0 = A`,
//! `G_0 = B R^-1 B'`, `H_0 = Q` and `W_k = I + G_k H_k`,
//!
//! ```text
//! A_{k+1} = A_k W_k^-1 A_k
//! G_{k+1} = G_k + A_k W_k^-1 G_k A_k'
//! H_{k+1} = H_k + A_k' H_k W_k^-1 A_k
//! ```
//!
//! `H_k` converges quadratically to the stabilizing X when the symplectic pencil has no
//! eigenvalue on the unit circle (the error after k steps is O(rho^(2^k)), rho the spectral
//! radius of the closed loop). One LU of `W_k` serves both solves.
//!
//! Newton-Hewer refinement (Hewer 1971), in correction form: with `K`, `A_c = A - BK` from X
//! and the residual `Res(X)`, the Newton iterate is `X + E` where `E - A_c' E A_c = Res(X)`
//! (a Stein equation, solved here by Smith's squared iteration: `E <- E + P' E P`, `P <- P^2`).

use super::dense::{
    axpy, finite, fro, mul, mul_nt, right_solve_lt, sum_abs, symmetrize, zeros, Lu, Rect,
};
use super::diagnose::diagnose;
use super::verify::{check, discrete_parts, validate, Checked, Kind, Report};
use super::{Gain, Options, RiccatiError, Solution};
use crate::Real;
use num_traits::Float;

/// Solves the DARE `X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q` for its stabilizing solution,
/// verified (see [`super::verify_dare`]).
///
/// Errors: [`RiccatiError::NonFinite`], [`RiccatiError::NotSymmetric`],
/// [`RiccatiError::RNotPositiveDefinite`], [`RiccatiError::QNotPositiveSemidefinite`] for bad
/// input; [`RiccatiError::NotStabilizable`], [`RiccatiError::NotDetectable`],
/// [`RiccatiError::UnitCircleEigenvalue`] when no stabilizing solution exists;
/// [`RiccatiError::NotConverged`] or [`RiccatiError::VerificationFailed`] otherwise.
pub fn dare<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Solution<T, N, M>, RiccatiError> {
    let c = solve(a, b, q, r, opts, Report::Full)?;
    let closed_loop = c.ev.ok_or(RiccatiError::VerificationFailed {
        which: super::Check::ClosedLoop,
        value: f64::NAN,
        tolerance: 0.0,
    })?;
    Ok(Solution {
        x: c.x,
        k: c.k,
        closed_loop,
        verification: c.v,
    })
}

/// [`dare`] for the gain alone: the same solver, the same checks with the same tolerances
/// (relative residual, symmetry, X >= 0, spectral radius of `A - BK` at most `1 - margin`),
/// each first tried by a cheap sufficient test and settled by the eigenvalues only when that
/// test is inconclusive (see [`super::Gain`]); the eigenvalues are not reported.
pub fn dare_gain<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Gain<T, N, M>, RiccatiError> {
    let c = solve(a, b, q, r, opts, Report::Gain)?;
    Ok(Gain {
        x: c.x,
        k: c.k,
        relative_residual: c.v.relative_residual,
        iterations: c.v.iterations,
        refinement_steps: c.v.refinement_steps,
    })
}

fn solve<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
    report: Report,
) -> Result<Checked<T, N, M>, RiccatiError> {
    let w = validate(a, b, q, r, opts)?;
    // G = B R^-1 B' = Z Z', Z = B L^-T: symmetric and >= 0 by construction.
    let z = right_solve_lt(b, &w.r_chol);
    let g = mul_nt(&z, &z);
    let outcome = sda(a, &g, q, opts.max_iterations)
        .and_then(|(x, its)| settle(a, b, q, r, &w, x, its, opts, report));
    match outcome {
        Err(RiccatiError::VerificationFailed { .. }) if w.q_psd => {
            // With Q >= 0 the doubling meets a non-stabilizing solution when Q does not see an
            // unstable mode (Q = 0: H_k stays 0). Start Newton-Hewer from the stabilizing gain
            // of the problem with Q + c I, which converges to the stabilizing solution from
            // any stabilizing gain (Hewer 1971).
            let mut qp = *q;
            let c = T::lit(fro(q).max(1.0));
            for i in 0..N {
                qp[i][i] = qp[i][i] + c;
            }
            sda(a, &g, &qp, opts.max_iterations)
                .and_then(|(x0, its)| {
                    let x = newton_hewer(a, b, q, r, x0, opts.max_iterations)
                        .ok_or(RiccatiError::NotConverged { iterations: its })?;
                    settle(a, b, q, r, &w, x, its, opts, report)
                })
                .map_err(|e| explain(Kind::Discrete, a, b, q, e))
        }
        other => other.map_err(|e| explain(Kind::Discrete, a, b, q, e)),
    }
}

/// Newton-Hewer from the gain of `x0` (stabilizing): `X_{k+1}` solves
/// `X = A_c' X A_c + Q + K'RK` with `K` from `X_k`, until the change is at round-off.
fn newton_hewer<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    mut x: Rect<T, N, N>,
    max_iterations: u32,
) -> Option<Rect<T, N, N>> {
    for _ in 0..max_iterations {
        let (k, ac, _) = discrete_parts(a, b, q, r, &x)?;
        let mut c = *q;
        axpy(&mut c, T::one(), &super::dense::mul_tn(&k, &mul(r, &k)));
        let xn = stein(&ac, &c)?;
        let mut d = xn;
        axpy(&mut d, -T::one(), &x);
        x = xn;
        if fro(&d) <= 8.0 * T::epsilon().wide() * fro(&x) {
            break;
        }
    }
    Some(x)
}

/// Replaces a numerical failure by the structural reason when the PBH tests find one, and a
/// closed loop on the stability boundary by the boundary-eigenvalue error.
pub(crate) fn explain<T: Real, const N: usize, const M: usize>(
    kind: Kind,
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    e: RiccatiError,
) -> RiccatiError {
    let numerical = matches!(
        e,
        RiccatiError::NotConverged { .. } | RiccatiError::VerificationFailed { .. }
    );
    if !numerical {
        return e;
    }
    if let Some(reason) = diagnose(kind, a, b, q) {
        return reason;
    }
    // A closed loop left on the boundary (within the square root of the margin) with every
    // mode stabilizable and detectable: the pencil has an eigenvalue there (indefinite Q).
    if let RiccatiError::VerificationFailed {
        which: super::Check::ClosedLoop,
        value,
        tolerance,
    } = e
    {
        let margin = super::default_margin::<T>();
        let near = Float::sqrt(margin);
        // Continuous: tolerance = -margin (||A||_F + ||BK||_F), the scale of the loop.
        let scale = tolerance.abs() / margin;
        match kind {
            Kind::Discrete if (value - 1.0).abs() <= near => {
                return RiccatiError::UnitCircleEigenvalue {
                    spectral_radius: value,
                };
            }
            Kind::Continuous if value.abs() <= near * scale => {
                return RiccatiError::ImaginaryAxisEigenvalue {
                    max_real_part: value,
                };
            }
            _ => {}
        }
    }
    e
}

/// The SDA iteration; `(X, iterations)`.
pub(crate) fn sda<T: Real, const N: usize>(
    a0: &Rect<T, N, N>,
    g0: &Rect<T, N, N>,
    h0: &Rect<T, N, N>,
    max_iterations: u32,
) -> Result<(Rect<T, N, N>, u32), RiccatiError> {
    let (mut a, mut g, mut h) = (*a0, *g0, *h0);
    symmetrize(&mut g);
    symmetrize(&mut h);
    let tol = T::epsilon() * T::lit((N as f64).max(1.0));
    for it in 1..=max_iterations {
        let mut wk = mul(&g, &h);
        for i in 0..N {
            wk[i][i] = wk[i][i] + T::one();
        }
        let Some(lu) = Lu::new(&wk) else {
            return Err(RiccatiError::NotConverged { iterations: it });
        };
        let y1 = lu.solve(&a); // W^-1 A
        let y2 = lu.solve(&g); // W^-1 G
                               // The increments A' H W^-1 A and A W^-1 G A' are symmetric: the upper triangles are
                               // formed and mirrored, so H and G stay exactly symmetric.
        let hy = mul(&h, &y1);
        let ay = mul(&a, &y2);
        let mut dh = zeros::<T, N, N>();
        let mut dg = zeros::<T, N, N>();
        for i in 0..N {
            for j in i..N {
                let (mut sh, mut sg) = (T::zero(), T::zero());
                for k in 0..N {
                    sh = sh + a[k][i] * hy[k][j];
                    sg = sg + ay[i][k] * a[j][k];
                }
                dh[i][j] = sh;
                dh[j][i] = sh;
                dg[i][j] = sg;
                dg[j][i] = sg;
            }
        }
        a = mul(&a, &y1);
        axpy(&mut h, T::one(), &dh);
        axpy(&mut g, T::one(), &dg);
        // Entrywise 1-norms: cheap, and non-finite exactly when an entry is.
        let (step, hn, an) = (sum_abs(&dh), sum_abs(&h), sum_abs(&a));
        if !(hn + an + sum_abs(&g)).is_finite() {
            return Err(RiccatiError::NotConverged { iterations: it });
        }
        // Converged when the step is at round-off, or when A_k has vanished (the next step is
        // O(||A_k||^2) relative: on an ill-conditioned problem round-off noise in H can keep
        // the step above the first test while nothing more is gained).
        if step <= tol * hn || an * an <= T::epsilon() {
            return Ok((h, it));
        }
    }
    Err(RiccatiError::NotConverged {
        iterations: max_iterations,
    })
}

/// Up to `steps` Newton-Hewer corrections, each kept only if it lowers the residual; returns X
/// and the number kept.
fn refine<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    mut x: Rect<T, N, N>,
    steps: u32,
) -> (Rect<T, N, N>, u32) {
    let mut kept = 0;
    for _ in 0..steps {
        let Some((k, ac, rel)) = discrete_parts(a, b, q, r, &x) else {
            break;
        };
        if rel == 0.0 {
            break;
        }
        let res = residual(a, b, q, &x, &k);
        let Some(e) = stein(&ac, &res) else { break };
        let mut xn = x;
        axpy(&mut xn, T::one(), &e);
        symmetrize(&mut xn);
        match discrete_parts(a, b, q, r, &xn) {
            Some((_, _, reln)) if reln < rel => {
                x = xn;
                kept += 1;
            }
            _ => break,
        }
    }
    (x, kept)
}

/// Res(X) = Q + A'XA - A'XB K - X with K given.
fn residual<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    x: &Rect<T, N, N>,
    k: &Rect<T, M, N>,
) -> Rect<T, N, N> {
    // A'XA - A'XBK = A'X (A - BK).
    let ac = super::verify::closed_loop(a, b, k);
    let xac = mul(x, &ac);
    let mut res = *q;
    for i in 0..N {
        for j in 0..N {
            let mut s = T::zero();
            for l in 0..N {
                s = s + a[l][i] * xac[l][j];
            }
            res[i][j] = res[i][j] + s - x[i][j];
        }
    }
    symmetrize(&mut res);
    res
}

/// Solves the Stein equation `E - P' E P = C` for a stable P by Smith's squared iteration
/// (E = sum_k P'^k C P^k, doubling the number of terms each step); `None` if it does not
/// settle in 64 squarings.
pub(crate) fn stein<T: Real, const N: usize>(
    p0: &Rect<T, N, N>,
    c: &Rect<T, N, N>,
) -> Option<Rect<T, N, N>> {
    let mut e = *c;
    let mut p = *p0;
    let tol = T::epsilon().wide();
    for _ in 0..64 {
        let ep = mul(&e, &p);
        let mut d = zeros::<T, N, N>();
        for k in 0..N {
            for i in 0..N {
                let pki = p[k][i];
                for j in 0..N {
                    d[i][j] = d[i][j] + pki * ep[k][j];
                }
            }
        }
        axpy(&mut e, T::one(), &d);
        symmetrize(&mut e);
        if !finite(&e) {
            return None;
        }
        if fro(&d) <= tol * fro(&e) {
            return Some(e);
        }
        p = mul(&p, &p);
    }
    None
}

/// Refinement as asked, then the verification; a residual over its tolerance gets up to
/// [`super::AUTO_REFINE_STEPS`] further Newton steps before the answer is refused.
#[allow(clippy::too_many_arguments)]
fn settle<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    w: &super::verify::Weights<T, M>,
    x: Rect<T, N, N>,
    its: u32,
    opts: &Options,
    report: Report,
) -> Result<Checked<T, N, M>, RiccatiError> {
    let (x, kept) = refine(a, b, q, r, x, opts.refine_steps);
    let d = Kind::Discrete;
    match check(d, a, b, q, r, &x, w, opts, (its, kept), report) {
        Err(RiccatiError::VerificationFailed {
            which: super::Check::Residual,
            ..
        }) => {
            let (x, more) = refine(a, b, q, r, x, super::AUTO_REFINE_STEPS);
            check(d, a, b, q, r, &x, w, opts, (its, kept + more), report)
        }
        other => other,
    }
}

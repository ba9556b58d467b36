//! Input validation and the verification every solution passes (and any candidate X can be
//! put through): relative residual, symmetry, X >= 0 (when Q >= 0), closed-loop stability by
//! the eigenvalues of A - B K (Hessenberg QR, [`super::eigenvalues`]).

use super::dense::{asymmetry, axpy, cholesky, finite, fro, mul, mul_tn, symmetrize, Lu, Rect};
use super::eig::{eigenvalues, max_real_part, spectral_radius, Complex};
use super::{Argument, Check, Options, RiccatiError, Solution, Verification};
use crate::Real;
use num_traits::Float;

/// What validation learned about the weights.
pub(crate) struct Weights<T, const M: usize> {
    /// Lower Cholesky factor of R.
    pub(crate) r_chol: Rect<T, M, M>,
    /// Whether Q >= 0 (then X >= 0 is required of a solution).
    pub(crate) q_psd: bool,
}

/// Checks A, B, Q, R: finite, Q and R symmetric, R > 0, Q >= 0 (unless allowed indefinite).
pub(crate) fn validate<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Weights<T, M>, RiccatiError> {
    for (ok, argument) in [
        (finite(a), Argument::A),
        (finite(b), Argument::B),
        (finite(q), Argument::Q),
        (finite(r), Argument::R),
    ] {
        if !ok {
            return Err(RiccatiError::NonFinite { argument });
        }
    }
    let sym_tol = 100.0 * T::epsilon().wide();
    for (asym, argument) in [(asymmetry(q), Argument::Q), (asymmetry(r), Argument::R)] {
        if asym > sym_tol {
            return Err(RiccatiError::NotSymmetric {
                argument,
                asymmetry: asym,
            });
        }
    }
    let r_chol = cholesky(r).ok_or(RiccatiError::RNotPositiveDefinite)?;
    // A positive definite Q (the usual case) is settled by its Cholesky factorization; only
    // otherwise are its eigenvalues computed.
    if cholesky(q).is_some() {
        return Ok(Weights {
            r_chol,
            q_psd: true,
        });
    }
    // A semidefinite Q (unweighted states) is mostly settled by a shifted factorization.
    if semidefinite_within(q, sym_tol) {
        return Ok(Weights {
            r_chol,
            q_psd: true,
        });
    }
    let (qmin, qmax) = symmetric_extremes(q).ok_or(RiccatiError::NonFinite {
        argument: Argument::Q,
    })?;
    let q_psd = qmin >= -sym_tol * qmax.max(f64::MIN_POSITIVE);
    if !q_psd && !opts.allow_indefinite_q {
        return Err(RiccatiError::QNotPositiveSemidefinite {
            min_eigenvalue: qmin,
        });
    }
    Ok(Weights { r_chol, q_psd })
}

/// The smallest eigenvalue and the largest |eigenvalue| of a symmetric matrix.
pub(crate) fn symmetric_extremes<T: Real, const N: usize>(s: &Rect<T, N, N>) -> Option<(f64, f64)> {
    let mut m = *s;
    symmetrize(&mut m);
    let ev = eigenvalues(&m)?;
    let min = ev.iter().map(|e| e.0.wide()).fold(f64::INFINITY, f64::min);
    let max = ev.iter().map(|e| e.0.wide().abs()).fold(0.0, f64::max);
    Some((if N == 0 { 0.0 } else { min }, max))
}

fn fail(which: Check, value: f64, tolerance: f64) -> RiccatiError {
    RiccatiError::VerificationFailed {
        which,
        value,
        tolerance,
    }
}

/// Which equation a candidate is checked against.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Discrete,
    Continuous,
}

/// How much a verification reports beyond passing its checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Report {
    /// Everything: the closed-loop eigenvalues and the extreme eigenvalues of X.
    Full,
    /// The gain only: the same checks with the same tolerances, each first tried by a cheap
    /// sufficient test (a shifted Cholesky factorization for X >= 0, a norm of a power of the
    /// closed loop for its spectral radius) and settled by the eigenvalues only when that
    /// test is inconclusive; the eigenvalues are then not reported.
    Gain,
}

/// A candidate that passed: X, K, the closed-loop eigenvalues (when computed) and the values
/// (with `min_eigenvalue`, `max_eigenvalue` and `closed_loop` NaN when not computed).
pub(crate) struct Checked<T, const N: usize, const M: usize> {
    pub(crate) x: Rect<T, N, N>,
    pub(crate) k: Rect<T, M, N>,
    pub(crate) ev: Option<[Complex<T>; N]>,
    pub(crate) v: Verification,
}

/// The gain, closed loop, residual and verification of a candidate X (symmetrized first);
/// `Err` when a check fails. `iterations` and `refinement_steps` are recorded as given.
#[allow(clippy::too_many_arguments)] // the four matrices of the equation, X, and the context
pub(crate) fn finish<T: Real, const N: usize, const M: usize>(
    kind: Kind,
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    x: &Rect<T, N, N>,
    w: &Weights<T, M>,
    opts: &Options,
    counts: (u32, u32),
) -> Result<Solution<T, N, M>, RiccatiError> {
    let c = check(kind, a, b, q, r, x, w, opts, counts, Report::Full)?;
    let closed_loop = c.ev.ok_or(fail(Check::ClosedLoop, f64::NAN, 0.0))?;
    Ok(Solution {
        x: c.x,
        k: c.k,
        closed_loop,
        verification: c.v,
    })
}

/// [`finish`] with the report asked for.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check<T: Real, const N: usize, const M: usize>(
    kind: Kind,
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    x: &Rect<T, N, N>,
    w: &Weights<T, M>,
    opts: &Options,
    counts: (u32, u32),
    report: Report,
) -> Result<Checked<T, N, M>, RiccatiError> {
    if !finite(x) {
        return Err(RiccatiError::NonFinite {
            argument: Argument::X,
        });
    }
    let tol = opts.residual_tol::<T>();
    let asym = asymmetry(x);
    let mut xs = *x;
    symmetrize(&mut xs);
    let parts = match kind {
        Kind::Discrete => discrete_parts(a, b, q, r, &xs),
        Kind::Continuous => continuous_parts(a, b, q, w, &xs),
    };
    let Some((k, ac, rel)) = parts else {
        return Err(fail(Check::Residual, f64::INFINITY, tol));
    };
    // A discrete loop in the gain-only report is first tried by the power test; the
    // continuous check and an inconclusive power test take the eigenvalues.
    let margin = opts.margin::<T>();
    let powers_pass =
        report == Report::Gain && kind == Kind::Discrete && stable_by_powers(&ac, 1.0 - margin);
    let ev = if powers_pass {
        None
    } else {
        Some(eigenvalues(&ac).ok_or(fail(Check::ClosedLoop, f64::NAN, 0.0))?)
    };
    let psd_pass = report == Report::Gain && semidefinite_within(&xs, tol);
    let (xmin, xmax) = if psd_pass {
        (f64::NAN, f64::NAN)
    } else {
        symmetric_extremes(&xs).ok_or(fail(Check::PositiveSemidefinite, f64::NAN, 0.0))?
    };
    let (closed, cl_ok, cl_tol) = match (kind, &ev) {
        (_, None) => (f64::NAN, true, 1.0 - margin),
        (Kind::Discrete, Some(ev)) => {
            let rho = spectral_radius(ev);
            (rho, rho <= 1.0 - margin, 1.0 - margin)
        }
        (Kind::Continuous, Some(ev)) => {
            let re = max_real_part(ev);
            let scale = fro(a) + fro(&mul(b, &k));
            let lim = -margin * scale.max(f64::MIN_POSITIVE);
            (re, re <= lim, lim)
        }
    };
    let v = Verification {
        relative_residual: rel,
        asymmetry: asym,
        min_eigenvalue: xmin,
        max_eigenvalue: xmax,
        closed_loop: closed,
        iterations: counts.0,
        refinement_steps: counts.1,
    };
    if rel.is_nan() || rel > tol {
        return Err(fail(Check::Residual, rel, tol));
    }
    if asym.is_nan() || asym > tol {
        return Err(fail(Check::Symmetry, asym, tol));
    }
    if w.q_psd && !psd_pass {
        let rel_min = if xmax > 0.0 { xmin / xmax } else { 0.0 };
        if rel_min.is_nan() || rel_min < -tol {
            return Err(fail(Check::PositiveSemidefinite, rel_min, -tol));
        }
    }
    if !cl_ok {
        return Err(fail(Check::ClosedLoop, closed, cl_tol));
    }
    Ok(Checked { x: xs, k, ev, v })
}

/// A sufficient test of `lambda_min(X) >= -tol lambda_max(X)` (the X >= 0 check): the
/// Cholesky factorization of `X + tol d I`, `d = max |x_ii| <= lambda_max`, exists only if
/// `lambda_min > -tol d >= -tol lambda_max`. `false` means "not shown", not "fails".
pub(crate) fn semidefinite_within<T: Real, const N: usize>(x: &Rect<T, N, N>, tol: f64) -> bool {
    let d = x
        .iter()
        .enumerate()
        .fold(0.0f64, |m, (i, row)| m.max(row[i].wide().abs()));
    if !(d > 0.0 && d.is_finite()) {
        return false;
    }
    let mut s = *x;
    let shift = T::lit(tol * d);
    for (i, row) in s.iter_mut().enumerate() {
        row[i] = row[i] + shift;
    }
    cholesky(&s).is_some()
}

/// Squarings tried by [`stable_by_powers`] (powers up to `A^256`: the closed loop of the
/// depth regulator, spectral radius 0.94, is non-normal enough that its powers grow to 23
/// before they decay, and only `A^128` shows it).
const POWER_SQUARINGS: u32 = 8;

/// A sufficient test of `rho(A) <= bound`: `rho(A)^m = rho(A^m) <= ||A^m||_F` for every m,
/// so `||A^m||_F^(1/m) <= bound` for one of m = 1, 2, 4, ..., 256 (repeated squaring, Golub &
/// Van Loan 2013, section 7.3.1: the power of a stable matrix decays like `rho^m` once its
/// non-normal transient is over) proves it. `false` means "not shown", not "fails".
pub(crate) fn stable_by_powers<T: Real, const N: usize>(a: &Rect<T, N, N>, bound: f64) -> bool {
    if bound.is_nan() || bound <= 0.0 {
        return false;
    }
    let mut p = *a;
    let mut m = 1.0f64;
    for s in 0..=POWER_SQUARINGS {
        let n = fro(&p);
        if !n.is_finite() {
            return false;
        }
        // ||A^m||^(1/m) <= bound  <=>  ln ||A^m|| <= m ln bound.
        if n == 0.0 || Float::ln(n) <= m * Float::ln(bound) {
            return true;
        }
        if s < POWER_SQUARINGS {
            p = mul(&p, &p);
            m *= 2.0;
        }
    }
    false
}

/// Discrete: K = (R + B'XB)^-1 B'XA, A - BK and the relative residual of
/// Res = Q + A'XA - A'XB K - X over ||Q|| + ||A'XA|| + ||A'XBK|| + ||X||.
pub(crate) fn discrete_parts<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    x: &Rect<T, N, N>,
) -> Option<(Rect<T, M, N>, Rect<T, N, N>, f64)> {
    let xa = mul(x, a);
    let xb = mul(x, b);
    let btxa = mul_tn(b, &xa);
    let mut s = mul_tn(b, &xb);
    axpy(&mut s, T::one(), r);
    let k = Lu::new(&s)?.solve(&btxa);
    let atxa = mul_tn(a, &xa);
    let corr = mul_tn(&btxa, &k);
    let mut res = *q;
    axpy(&mut res, T::one(), &atxa);
    axpy(&mut res, -T::one(), &corr);
    axpy(&mut res, -T::one(), x);
    symmetrize(&mut res);
    let den = fro(q) + fro(&atxa) + fro(&corr) + fro(x);
    let rel = relative(fro(&res), den);
    Some((k, closed_loop(a, b, &k), rel))
}

/// Continuous: K = R^-1 B'X, A - BK and the relative residual of
/// Res = A'X + XA - XBK + Q over 2 ||XA|| + ||XBK|| + ||Q||.
pub(crate) fn continuous_parts<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    w: &Weights<T, M>,
    x: &Rect<T, N, N>,
) -> Option<(Rect<T, M, N>, Rect<T, N, N>, f64)> {
    let k = r_inv_btx(b, &w.r_chol, x);
    let res = continuous_residual(a, b, q, x, &k);
    let xa = mul(x, a);
    let xbk = mul(&mul(x, b), &k);
    let den = 2.0 * fro(&xa) + fro(&xbk) + fro(q);
    Some((k, closed_loop(a, b, &k), relative(fro(&res), den)))
}

/// R^-1 B'X by the Cholesky factor of R.
pub(crate) fn r_inv_btx<T: Real, const N: usize, const M: usize>(
    b: &Rect<T, N, M>,
    l: &Rect<T, M, M>,
    x: &Rect<T, N, N>,
) -> Rect<T, M, N> {
    let mut y = mul_tn(b, x); // B'X, M x N
                              // L L' K = Y: forward then backward substitution, column by column.
    for j in 0..N {
        for i in 0..M {
            let mut s = y[i][j];
            for k in 0..i {
                s = s - l[i][k] * y[k][j];
            }
            y[i][j] = s / l[i][i];
        }
        for i in (0..M).rev() {
            let mut s = y[i][j];
            for k in (i + 1)..M {
                s = s - l[k][i] * y[k][j];
            }
            y[i][j] = s / l[i][i];
        }
    }
    y
}

/// A'X + XA - XBK + Q (symmetrized), K = R^-1 B'X.
pub(crate) fn continuous_residual<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    x: &Rect<T, N, N>,
    k: &Rect<T, M, N>,
) -> Rect<T, N, N> {
    let xa = mul(x, a);
    let xbk = mul(&mul(x, b), k);
    let mut res = *q;
    for i in 0..N {
        for j in 0..N {
            res[i][j] = res[i][j] + xa[i][j] + xa[j][i] - xbk[i][j];
        }
    }
    symmetrize(&mut res);
    res
}

/// A - B K.
pub(crate) fn closed_loop<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    k: &Rect<T, M, N>,
) -> Rect<T, N, N> {
    let mut ac = *a;
    axpy(&mut ac, -T::one(), &mul(b, k));
    ac
}

fn relative(num: f64, den: f64) -> f64 {
    if num == 0.0 {
        0.0
    } else if den > 0.0 {
        num / den
    } else {
        f64::INFINITY
    }
}

/// Verifies a candidate stabilizing solution `x` of the DARE `X = A'XA - A'XB (R + B'XB)^-1
/// B'XA + Q`: inputs validated as by [`super::dare`], then relative residual and asymmetry
/// within [`Options::residual_tol`], X >= 0 (when Q >= 0), spectral radius of A - BK within
/// [`Options::stability_margin`] of 1. Returns the gain, the closed loop and the values.
pub fn verify_dare<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    x: &Rect<T, N, N>,
    opts: &Options,
) -> Result<Solution<T, N, M>, RiccatiError> {
    let w = validate(a, b, q, r, opts)?;
    finish(Kind::Discrete, a, b, q, r, x, &w, opts, (0, 0))
}

/// Verifies a candidate stabilizing solution `x` of the CARE `A'X + XA - XBR^-1B'X + Q = 0`,
/// as [`verify_dare`] does, with the closed loop's largest real part below
/// `-margin (||A||_F + ||BK||_F)`.
pub fn verify_care<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    x: &Rect<T, N, N>,
    opts: &Options,
) -> Result<Solution<T, N, M>, RiccatiError> {
    let w = validate(a, b, q, r, opts)?;
    finish(Kind::Continuous, a, b, q, r, x, &w, opts, (0, 0))
}

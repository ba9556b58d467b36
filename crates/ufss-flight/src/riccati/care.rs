//! The continuous algebraic Riccati equation by a Cayley transform and doubling.
//!
//! With `G = B R^-1 B'` the stabilizing X spans the stable invariant subspace of the
//! Hamiltonian `[[A, -G], [-Q, -A']]`. For a shift `gamma > 0` the Cayley transform
//! `(H + gamma I)(H - gamma I)^-1` maps the open left half plane into the unit disc, and
//! brought to the standard symplectic form it is (Chu, Fan & Lin 2005, Linear Algebra Appl.
//! 396, Sec. 3), with `A_g = A - gamma I` and `W = A_g' + Q A_g^-1 G`:
//!
//! ```text
//! A_0 = I + 2 gamma W^-T,  G_0 = 2 gamma A_g^-1 G W^-1,  H_0 = 2 gamma W^-1 Q A_g^-1
//! ```
//!
//! and the SDA of [`super::dare`] on `(A_0, G_0, H_0)` converges to the CARE's X. Newton-
//! Kleinman refinement (Kleinman 1968), in correction form: `E` solves the Lyapunov equation
//! `A_c' E + E A_c + Res(X) = 0`, turned into the Stein equation
//! `E - F' E F = 2 c (A_c - c I)^-T Res (A_c - c I)^-1`, `F = (A_c - c I)^-1 (A_c + c I)`.

use super::dare::{explain, sda, stein};
use super::dense::{
    axpy, fro, identity, mul, mul_nt, right_solve_lt, symmetrize, transpose, Lu, Rect,
};
use super::verify::{continuous_parts, continuous_residual, finish, validate, Kind};
use super::{Options, RiccatiError, Solution};
use crate::Real;
use num_traits::Float;

/// Solves the CARE `A'X + XA - X B R^-1 B' X + Q = 0` for its stabilizing solution, verified
/// (see [`super::verify_care`]). Errors as for [`super::dare`], with
/// [`RiccatiError::ImaginaryAxisEigenvalue`] for the continuous boundary.
pub fn care<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Solution<T, N, M>, RiccatiError> {
    let w = validate(a, b, q, r, opts)?;
    let z = right_solve_lt(b, &w.r_chol);
    let g = mul_nt(&z, &z);
    let base = Float::sqrt(
        2.0 * Float::powi(fro(a), 2) + Float::powi(fro(&g), 2) + Float::powi(fro(q), 2),
    );
    let base = if base > 0.0 { base } else { 1.0 };
    let mut last = RiccatiError::NotConverged { iterations: 0 };
    // The shift only has to avoid the Hamiltonian's eigenvalues (|lambda| <= ||H||_F); two
    // fall-backs in case the first meets a near-singular A_g or W.
    for factor in [1.0, 2.7, 0.45] {
        let gamma = T::lit(base * factor);
        let outcome = doubling(a, &g, q, gamma, opts)
            .and_then(|(x, its)| settle(a, b, q, r, &w, x, its, opts));
        match outcome {
            Ok(s) => return Ok(s),
            // Keep the most telling refusal: a failed check over a breakdown.
            Err(e) if !matches!(last, RiccatiError::VerificationFailed { .. }) => last = e,
            Err(_) => {}
        }
    }
    if w.q_psd && matches!(last, RiccatiError::VerificationFailed { .. }) {
        // As in `dare`: Q blind to an unstable mode leaves the doubling on a non-stabilizing
        // solution; Newton-Kleinman from the stabilizing gain of the problem with Q + c I
        // converges to the stabilizing one (Kleinman 1968).
        let mut qp = *q;
        let c = T::lit(fro(q).max(1.0));
        for i in 0..N {
            qp[i][i] = qp[i][i] + c;
        }
        let outcome = doubling(a, &g, &qp, T::lit(base + fro(&qp)), opts).and_then(|(x0, its)| {
            let x = newton_kleinman(a, b, q, &w, x0, opts.max_iterations)
                .ok_or(RiccatiError::NotConverged { iterations: its })?;
            settle(a, b, q, r, &w, x, its, opts)
        });
        match outcome {
            Ok(s) => return Ok(s),
            Err(e) => last = e,
        }
    }
    Err(explain(Kind::Continuous, a, b, q, last))
}

/// The Cayley transform at `gamma`, then the SDA.
fn doubling<T: Real, const N: usize>(
    a: &Rect<T, N, N>,
    g: &Rect<T, N, N>,
    q: &Rect<T, N, N>,
    gamma: T,
    opts: &Options,
) -> Result<(Rect<T, N, N>, u32), RiccatiError> {
    let (a0, g0, h0) =
        cayley(a, g, q, gamma).ok_or(RiccatiError::NotConverged { iterations: 0 })?;
    sda(&a0, &g0, &h0, opts.max_iterations)
}

/// Newton-Kleinman from the gain of `x0` (stabilizing): `X_{k+1}` solves
/// `A_c' X + X A_c + Q + K'RK = 0` with `K = R^-1 B'X_k`, until the change is at round-off.
fn newton_kleinman<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    w: &super::verify::Weights<T, M>,
    mut x: Rect<T, N, N>,
    max_iterations: u32,
) -> Option<Rect<T, N, N>> {
    for _ in 0..max_iterations {
        let (k, ac, _) = continuous_parts(a, b, q, w, &x)?;
        // K'RK = X B R^-1 B' X = (B'X)' K.
        let mut c = *q;
        axpy(
            &mut c,
            T::one(),
            &super::dense::mul_tn(&super::dense::mul_tn(b, &x), &k),
        );
        let xn = lyapunov(&ac, &c)?;
        let mut d = xn;
        axpy(&mut d, -T::one(), &x);
        x = xn;
        if fro(&d) <= 8.0 * T::epsilon().wide() * fro(&x) {
            break;
        }
    }
    Some(x)
}

/// `(A_0, G_0, H_0)` of the Cayley-transformed Hamiltonian; `None` when `A - gamma I` or `W`
/// is singular.
fn cayley<T: Real, const N: usize>(
    a: &Rect<T, N, N>,
    g: &Rect<T, N, N>,
    q: &Rect<T, N, N>,
    gamma: T,
) -> Option<(Rect<T, N, N>, Rect<T, N, N>, Rect<T, N, N>)> {
    let mut ag = *a;
    for i in 0..N {
        ag[i][i] = ag[i][i] - gamma;
    }
    let lu_ag = Lu::new(&ag)?;
    let ag_inv_g = lu_ag.solve(g); // A_g^-1 G
    let q_ag_inv = lu_ag.solve_right(q); // Q A_g^-1
    let mut w = transpose(&ag);
    axpy(&mut w, T::one(), &mul(q, &ag_inv_g));
    let w_inv = Lu::new(&w)?.solve(&identity::<T, N>());
    let two_g = T::lit(2.0) * gamma;
    let mut a0 = identity::<T, N>();
    axpy(&mut a0, two_g, &transpose(&w_inv));
    let mut g0 = mul(&ag_inv_g, &w_inv);
    let mut h0 = mul(&w_inv, &q_ag_inv);
    for m in [&mut g0, &mut h0] {
        for v in m.iter_mut().flatten() {
            *v = *v * two_g;
        }
        symmetrize(m);
    }
    Some((a0, g0, h0))
}

/// Up to `steps` Newton-Kleinman corrections, each kept only if it lowers the residual.
fn refine<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    w: &super::verify::Weights<T, M>,
    mut x: Rect<T, N, N>,
    steps: u32,
) -> (Rect<T, N, N>, u32) {
    let mut kept = 0;
    for _ in 0..steps {
        let Some((k, ac, rel)) = continuous_parts(a, b, q, w, &x) else {
            break;
        };
        if rel == 0.0 {
            break;
        }
        let res = continuous_residual(a, b, q, &x, &k);
        let Some(e) = lyapunov(&ac, &res) else { break };
        let mut xn = x;
        axpy(&mut xn, T::one(), &e);
        symmetrize(&mut xn);
        match continuous_parts(a, b, q, w, &xn) {
            Some((_, _, reln)) if reln < rel => {
                x = xn;
                kept += 1;
            }
            _ => break,
        }
    }
    (x, kept)
}

/// Solves `A_c' E + E A_c + C = 0` for a stable `A_c` through the Cayley transform to a Stein
/// equation; `None` if `A_c - c I` is singular or the Stein iteration does not settle.
fn lyapunov<T: Real, const N: usize>(
    ac: &Rect<T, N, N>,
    c: &Rect<T, N, N>,
) -> Option<Rect<T, N, N>> {
    let shift = fro(ac);
    let shift = T::lit(if shift > 0.0 { shift } else { 1.0 });
    let mut fm = *ac; // A_c - c I
    let mut fp = *ac; // A_c + c I
    for i in 0..N {
        fm[i][i] = fm[i][i] - shift;
        fp[i][i] = fp[i][i] + shift;
    }
    let lu = Lu::new(&fm)?;
    let phi = lu.solve(&fp);
    let z = lu.solve_right(c); // C F^-1
    let mut m = transpose(&lu.solve_right(&transpose(&z))); // F^-T C F^-1
    for v in m.iter_mut().flatten() {
        *v = *v * T::lit(2.0) * shift;
    }
    symmetrize(&mut m);
    stein(&phi, &m)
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
) -> Result<Solution<T, N, M>, RiccatiError> {
    let (x, kept) = refine(a, b, q, w, x, opts.refine_steps);
    match finish(Kind::Continuous, a, b, q, r, &x, w, opts, (its, kept)) {
        Err(RiccatiError::VerificationFailed {
            which: super::Check::Residual,
            ..
        }) => {
            let (x, more) = refine(a, b, q, w, x, super::AUTO_REFINE_STEPS);
            finish(
                Kind::Continuous,
                a,
                b,
                q,
                r,
                &x,
                w,
                opts,
                (its, kept + more),
            )
        }
        other => other,
    }
}

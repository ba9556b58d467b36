//! Linear-quadratic regulator design: the gains minimizing `sum x'Qx + u'Ru` (discrete) or
//! `int x'Qx + u'Ru dt` (continuous) with `u = -K x`, from the stabilizing Riccati solution.
//! The weights of a design must be Q >= 0 and R > 0, whatever [`Options::allow_indefinite_q`]
//! says.

use super::dense::Rect;
use super::{care, dare, dare_gain, Gain, Options, RiccatiError, Solution};
use crate::Real;

/// The discrete LQ regulator for `x[k+1] = A x[k] + B u[k]`: `K = (R + B'XB)^-1 B'XA` with X
/// the stabilizing DARE solution, and the closed-loop eigenvalues of `A - BK`.
pub fn dlqr<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Solution<T, N, M>, RiccatiError> {
    let opts = Options {
        allow_indefinite_q: false,
        ..*opts
    };
    dare(a, b, q, r, &opts)
}

/// [`dlqr`] for the gain alone (verified as [`Gain`] says, no eigenvalues reported).
pub fn dlqr_gain<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Gain<T, N, M>, RiccatiError> {
    let opts = Options {
        allow_indefinite_q: false,
        ..*opts
    };
    dare_gain(a, b, q, r, &opts)
}

/// The continuous LQ regulator for `x' = A x + B u`: `K = R^-1 B'X` with X the stabilizing
/// CARE solution, and the closed-loop eigenvalues of `A - BK`.
pub fn lqr<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    q: &Rect<T, N, N>,
    r: &Rect<T, M, M>,
    opts: &Options,
) -> Result<Solution<T, N, M>, RiccatiError> {
    let opts = Options {
        allow_indefinite_q: false,
        ..*opts
    };
    care(a, b, q, r, &opts)
}

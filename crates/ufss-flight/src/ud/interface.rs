//! What every covariance filter offers, and the errors it reports.

use super::factors::{cholesky_lower, UdFactors};
use crate::Real;

/// The largest vector measurement [`CovarianceFilter::update_correlated`] decorrelates at once
/// (its scratch space lives on the stack: no heap in flight code).
pub const MAX_MEASUREMENTS: usize = 16;

/// Which argument of a call was at fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operand {
    /// Initial state estimate.
    X,
    /// Covariance matrix.
    P,
    /// State transition matrix.
    Phi,
    /// Process-noise input matrix (its columns).
    G,
    /// Process-noise variances or covariance.
    Q,
    /// Measurement value(s).
    Z,
    /// Measurement row(s).
    H,
    /// Measurement-noise variance(s) or covariance.
    R,
    /// Residual-gate width (in standard deviations).
    Gate,
    /// State index.
    Index,
    /// Markov correlation time.
    Tau,
    /// Markov steady-state standard deviation.
    Sigma,
    /// Markov propagation interval.
    Dt,
    /// Markov transition coefficient m.
    M,
    /// Output buffer.
    Out,
}

impl Operand {
    /// The argument's name as the Python API spells it.
    pub const fn name(self) -> &'static str {
        match self {
            Operand::X => "x",
            Operand::P => "P",
            Operand::Phi => "Phi",
            Operand::G => "G",
            Operand::Q => "q",
            Operand::Z => "z",
            Operand::H => "h",
            Operand::R => "r",
            Operand::Gate => "gate",
            Operand::Index => "indices",
            Operand::Tau => "tau",
            Operand::Sigma => "sigma",
            Operand::Dt => "dt",
            Operand::M => "m",
            Operand::Out => "out",
        }
    }
}

/// Why a filter call was refused. The filter's state is unchanged whenever one is returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterError {
    /// An argument holds NaN or an infinity (at flat element `index`).
    NonFinite {
        /// The argument.
        operand: Operand,
        /// Row-major flat index of the first bad element.
        index: usize,
    },
    /// An argument has the wrong length.
    Dimension {
        /// The argument.
        operand: Operand,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A matrix that must be symmetric is not (first offending pair `row`, `col`).
    NotSymmetric {
        /// The argument.
        operand: Operand,
        /// Row of the offending pair.
        row: usize,
        /// Column of the offending pair.
        col: usize,
    },
    /// A matrix that must be positive definite is not: its U-D factorization met a pivot
    /// that is not positive at `index`.
    NotPositiveDefinite {
        /// The argument.
        operand: Operand,
        /// Index of the first non-positive pivot.
        index: usize,
    },
    /// A variance that must be positive (measurement noise r) is zero or negative.
    NotPositive {
        /// The argument.
        operand: Operand,
        /// Element index.
        index: usize,
    },
    /// A variance that must be non-negative (process noise q, sigma) is negative.
    Negative {
        /// The argument.
        operand: Operand,
        /// Element index.
        index: usize,
    },
    /// A state index is out of range or repeated.
    BadIndex {
        /// The offending index value.
        index: usize,
    },
    /// The innovation variance S = h P h' + r came out non-positive or non-finite: the
    /// covariance has lost positive definiteness (only the conventional and Joseph forms can
    /// get here; a U-D filter's S is a sum of non-negative terms plus r > 0).
    InnovationVariance,
    /// More process-noise inputs than states, or more measurements than [`MAX_MEASUREMENTS`].
    TooMany {
        /// The argument.
        operand: Operand,
        /// The maximum allowed.
        limit: usize,
        /// The number given.
        found: usize,
    },
}

impl core::fmt::Display for FilterError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            FilterError::NonFinite { operand, index } => write!(
                f,
                "{}: element {} is NaN or infinite; all elements must be finite",
                operand.name(),
                index
            ),
            FilterError::Dimension {
                operand,
                expected,
                found,
            } => write!(
                f,
                "{}: has {} elements, expected {}",
                operand.name(),
                found,
                expected
            ),
            FilterError::NotSymmetric { operand, row, col } => write!(
                f,
                "{}: not symmetric at ({}, {}); a covariance must equal its transpose",
                operand.name(),
                row,
                col
            ),
            FilterError::NotPositiveDefinite { operand, index } => write!(
                f,
                "{}: not positive definite (U-D pivot {} is not > 0)",
                operand.name(),
                index
            ),
            FilterError::NotPositive { operand, index } => write!(
                f,
                "{}: element {} must be > 0 (a measurement-noise variance)",
                operand.name(),
                index
            ),
            FilterError::Negative { operand, index } => {
                write!(f, "{}: element {} must be >= 0", operand.name(), index)
            }
            FilterError::BadIndex { index } => write!(
                f,
                "indices: state index {} is out of range or repeated",
                index
            ),
            FilterError::InnovationVariance => write!(
                f,
                "innovation variance h P h' + r is not positive: the covariance has lost \
                 positive definiteness"
            ),
            FilterError::TooMany {
                operand,
                limit,
                found,
            } => write!(
                f,
                "{}: {} given, at most {} allowed",
                operand.name(),
                found,
                limit
            ),
        }
    }
}

/// The outcome of one scalar measurement (FilterPy names: `y` innovation, `s` its variance).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScalarUpdate<T> {
    /// False when the residual gate rejected the measurement (nothing was updated).
    pub accepted: bool,
    /// Innovation y = z - h x (prior).
    pub y: T,
    /// Innovation variance S = h P h' + r (prior).
    pub s: T,
}

/// First-order Markov coefficients for p' = m p + w over `dt`: m = exp(-dt / tau) and
/// var(w) = sigma^2 (1 - m^2) (seed paper, "Parameter Model"; Bierman 1977, p. 135).
///
/// `tau = +inf` gives a random constant (m = 1, q = 0); `tau = 0` gives white noise (m = 0).
pub fn markov_coefficients<T: Real>(tau: T, sigma: T, dt: T) -> Result<(T, T), FilterError> {
    if tau.is_nan() {
        return Err(FilterError::NonFinite {
            operand: Operand::Tau,
            index: 0,
        });
    }
    if tau < T::zero() {
        return Err(FilterError::Negative {
            operand: Operand::Tau,
            index: 0,
        });
    }
    check_finite(Operand::Sigma, &[sigma])?;
    check_finite(Operand::Dt, &[dt])?;
    if sigma < T::zero() {
        return Err(FilterError::Negative {
            operand: Operand::Sigma,
            index: 0,
        });
    }
    if dt < T::zero() {
        return Err(FilterError::Negative {
            operand: Operand::Dt,
            index: 0,
        });
    }
    let m = if tau.is_infinite() {
        T::one()
    } else if tau == T::zero() {
        T::zero()
    } else {
        (-dt / tau).exp()
    };
    Ok((m, sigma * sigma * (T::one() - m * m)))
}

/// True when every element is finite; branch-free so the common case vectorizes.
#[inline(always)]
fn all_finite<T: Real>(v: &[T]) -> bool {
    v.iter().fold(true, |ok, e| ok & e.is_finite())
}

pub(crate) fn check_finite<T: Real>(operand: Operand, v: &[T]) -> Result<(), FilterError> {
    if all_finite(v) {
        return Ok(());
    }
    match v.iter().position(|e| !e.is_finite()) {
        Some(index) => Err(FilterError::NonFinite { operand, index }),
        None => Ok(()),
    }
}

pub(crate) fn check_matrix<T: Real, const N: usize>(
    operand: Operand,
    m: &[[T; N]],
) -> Result<(), FilterError> {
    if m.iter().fold(true, |ok, row| ok & all_finite(row)) {
        return Ok(());
    }
    for (i, row) in m.iter().enumerate() {
        if let Some(j) = row.iter().position(|e| !e.is_finite()) {
            return Err(FilterError::NonFinite {
                operand,
                index: i * N + j,
            });
        }
    }
    Ok(())
}

pub(crate) fn check_len(
    operand: Operand,
    expected: usize,
    found: usize,
) -> Result<(), FilterError> {
    if expected == found {
        Ok(())
    } else {
        Err(FilterError::Dimension {
            operand,
            expected,
            found,
        })
    }
}

/// Validates the arguments of a time update `x' = Phi x + G w`, `w ~ (0, diag(q))`.
pub(crate) fn check_predict<T: Real, const N: usize>(
    phi: &[[T; N]; N],
    g_columns: &[[T; N]],
    q: &[T],
) -> Result<(), FilterError> {
    check_matrix(Operand::Phi, phi)?;
    check_matrix(Operand::G, g_columns)?;
    check_len(Operand::Q, g_columns.len(), q.len())?;
    if g_columns.len() > N {
        return Err(FilterError::TooMany {
            operand: Operand::G,
            limit: N,
            found: g_columns.len(),
        });
    }
    check_finite(Operand::Q, q)?;
    if let Some(index) = q.iter().position(|&v| v < T::zero()) {
        return Err(FilterError::Negative {
            operand: Operand::Q,
            index,
        });
    }
    Ok(())
}

/// Validates one scalar measurement `z = h x + v`, `v ~ (0, r)`.
pub(crate) fn check_scalar<T: Real, const N: usize>(
    z: T,
    h: &[T; N],
    r: T,
    gate: Option<T>,
) -> Result<(), FilterError> {
    check_finite(Operand::Z, &[z])?;
    check_finite(Operand::H, h)?;
    check_finite(Operand::R, &[r])?;
    if r <= T::zero() {
        return Err(FilterError::NotPositive {
            operand: Operand::R,
            index: 0,
        });
    }
    if let Some(k) = gate {
        if k.is_nan() || k <= T::zero() {
            return Err(FilterError::NotPositive {
                operand: Operand::Gate,
                index: 0,
            });
        }
    }
    Ok(())
}

/// Validates a Markov step's arguments (state index, m, q >= 0).
pub(crate) fn check_markov<T: Real, const N: usize>(
    index: usize,
    m: T,
    q: T,
) -> Result<(), FilterError> {
    if index >= N {
        return Err(FilterError::BadIndex { index });
    }
    check_finite(Operand::M, &[m])?;
    check_finite(Operand::Q, &[q])?;
    if q < T::zero() {
        return Err(FilterError::Negative {
            operand: Operand::Q,
            index: 0,
        });
    }
    Ok(())
}

/// x' = Phi x.
#[inline]
pub(crate) fn transition<T: Real, const N: usize>(phi: &[[T; N]; N], x: &[T; N]) -> [T; N] {
    let mut out = [T::zero(); N];
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = T::zero();
        for k in 0..N {
            s = s + phi[i][k] * x[k];
        }
        *o = s;
    }
    out
}

/// x += B u, refusing a non-finite `bu` (the estimate is unchanged then).
pub(crate) fn add_input<T: Real, const N: usize>(
    x: &mut [T; N],
    bu: &[T; N],
) -> Result<(), FilterError> {
    check_finite(Operand::X, bu)?;
    for i in 0..N {
        x[i] = x[i] + bu[i];
    }
    Ok(())
}

/// The residual test of the seed paper's Fig. 8: reject when y^2 > k^2 S.
#[inline]
pub(crate) fn gate_rejects<T: Real>(y: T, s: T, gate: Option<T>) -> bool {
    match gate {
        Some(k) => y * y > k * k * s,
        None => false,
    }
}

/// The operations common to the U-D, conventional and Joseph filters.
///
/// Time update: `x' = Phi x + G w` with `w ~ (0, Q)`; measurement: `z = h x + v`,
/// `v ~ (0, r)`. G is passed as the slice of its columns (each an N-vector), the form in which
/// the seed paper writes Gamma (eq. 3c gives Gamma').
pub trait CovarianceFilter<T: Real, const N: usize>: Clone {
    /// Current state estimate.
    fn x(&self) -> &[T; N];
    /// Current covariance, as a dense matrix (rebuilt from the factors for U-D).
    fn covariance(&self) -> [[T; N]; N];
    /// The diagonal of P (for U-D: P_ii = sum_{k>=i} U_ik^2 D_k, n (n + 1) / 2 multiply-adds).
    fn covariance_diagonal(&self) -> [T; N] {
        let p = self.covariance();
        let mut d = [T::zero(); N];
        for i in 0..N {
            d[i] = p[i][i];
        }
        d
    }
    /// Variance along direction `v`, v' P v (for U-D computed from the factors as
    /// sum_i d_i (U' v)_i^2, which keeps thin directions that a rebuilt P rounds away).
    fn variance_along(&self, v: &[T; N]) -> T;
    /// Adds the effect of a known input to the estimate, x += B u (FilterPy's `B u` term of
    /// `predict`); the covariance is unchanged. Refuses non-finite `bu`.
    fn add_known_input(&mut self, bu: &[T; N]) -> Result<(), FilterError>;
    /// Time update with diagonal process noise `q` (one variance per column of G).
    fn predict(
        &mut self,
        phi: &[[T; N]; N],
        g_columns: &[[T; N]],
        q: &[T],
    ) -> Result<(), FilterError>;
    /// One scalar measurement with an optional residual gate `k` (reject when y^2 > k^2 S,
    /// leaving the filter untouched).
    fn update(
        &mut self,
        z: T,
        h: &[T; N],
        r: T,
        gate: Option<T>,
    ) -> Result<ScalarUpdate<T>, FilterError>;
    /// First-order Markov propagation of state `index`: x_i' = m x_i + w, var(w) = q, all
    /// other states held (Bierman 1977, ch. VI, colored-noise update).
    fn markov(&mut self, index: usize, m: T, q: T) -> Result<(), FilterError>;

    /// Time update with a full process-noise covariance Q (r x r, row-major, r = number of
    /// columns of G): Q is U-D factored, Q = Uq Dq Uq', and the update runs on G Uq with the
    /// diagonal weights Dq (Bierman 1977, p. 124).
    fn predict_correlated(
        &mut self,
        phi: &[[T; N]; N],
        g_columns: &[[T; N]],
        q_full: &[T],
    ) -> Result<(), FilterError> {
        let r = g_columns.len();
        if r > N {
            return Err(FilterError::TooMany {
                operand: Operand::G,
                limit: N,
                found: r,
            });
        }
        check_len(Operand::Q, r * r, q_full.len())?;
        check_finite(Operand::Q, q_full)?;
        let mut qm = [[T::zero(); N]; N];
        for i in 0..r {
            for j in 0..r {
                qm[i][j] = q_full[i * r + j];
            }
        }
        let (uq, dq) = UdFactors::<T, N>::factor_leading(&qm, r, Operand::Q, true)?;
        // G' = G Uq: column j of G' is sum_{i<=j} Uq[i][j] g_i.
        let mut g2 = [[T::zero(); N]; N];
        for (j, col) in g2.iter_mut().enumerate().take(r) {
            for (i, g) in g_columns.iter().enumerate().take(j + 1) {
                let c = if i == j { T::one() } else { uq[i][j] };
                for k in 0..N {
                    col[k] = col[k] + c * g[k];
                }
            }
        }
        self.predict(phi, &g2[..r], &dq[..r])
    }

    /// Markov propagation of several states over `dt`, each with its correlation time `tau`
    /// and steady-state deviation `sigma` (m = exp(-dt/tau), q = sigma^2 (1 - m^2); seed paper,
    /// "Parameter Model"). All arguments are checked before any state changes.
    fn markov_decay(
        &mut self,
        indices: &[usize],
        tau: &[T],
        sigma: &[T],
        dt: T,
    ) -> Result<(), FilterError> {
        check_len(Operand::Tau, indices.len(), tau.len())?;
        check_len(Operand::Sigma, indices.len(), sigma.len())?;
        for (a, &i) in indices.iter().enumerate() {
            if i >= N || indices[..a].contains(&i) {
                return Err(FilterError::BadIndex { index: i });
            }
            markov_coefficients(tau[a], sigma[a], dt)?;
        }
        for (a, &i) in indices.iter().enumerate() {
            let (m, q) = markov_coefficients(tau[a], sigma[a], dt)?;
            self.markov(i, m, q)?;
        }
        Ok(())
    }

    /// A vector measurement with diagonal noise `r`, processed as sequential scalars (seed
    /// paper, Fig. 8: "the measurements are sequentially processed"), each with the gate.
    /// Results go to `out` (one per row of `h`). On error the filter is left as it was.
    fn update_vector(
        &mut self,
        z: &[T],
        h: &[[T; N]],
        r: &[T],
        gate: Option<T>,
        out: &mut [ScalarUpdate<T>],
    ) -> Result<(), FilterError> {
        let m = h.len();
        check_len(Operand::Z, m, z.len())?;
        check_len(Operand::R, m, r.len())?;
        check_len(Operand::Out, m, out.len())?;
        for i in 0..m {
            check_scalar(z[i], &h[i], r[i], gate)?;
        }
        let saved = self.clone();
        for i in 0..m {
            match self.update(z[i], &h[i], r[i], gate) {
                Ok(u) => out[i] = u,
                Err(e) => {
                    *self = saved;
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// A vector measurement with full noise covariance `r_full` (m x m, row-major): R = L L'
    /// by Cholesky, the measurement is whitened (z~ = L^-1 z, H~ = L^-1 H, unit variances) and
    /// processed as sequential scalars (Bierman 1977, p. 47). The gate then acts on the
    /// whitened residuals. At most [`MAX_MEASUREMENTS`] rows.
    fn update_correlated(
        &mut self,
        z: &[T],
        h: &[[T; N]],
        r_full: &[T],
        gate: Option<T>,
        out: &mut [ScalarUpdate<T>],
    ) -> Result<(), FilterError> {
        let m = h.len();
        if m > MAX_MEASUREMENTS {
            return Err(FilterError::TooMany {
                operand: Operand::H,
                limit: MAX_MEASUREMENTS,
                found: m,
            });
        }
        check_len(Operand::Z, m, z.len())?;
        check_len(Operand::R, m * m, r_full.len())?;
        check_finite(Operand::Z, z)?;
        check_matrix(Operand::H, h)?;
        check_finite(Operand::R, r_full)?;
        let mut l = [[T::zero(); MAX_MEASUREMENTS]; MAX_MEASUREMENTS];
        for i in 0..m {
            for j in 0..m {
                l[i][j] = r_full[i * m + j];
            }
        }
        cholesky_lower(&mut l, m, Operand::R)?;
        let mut zw = [T::zero(); MAX_MEASUREMENTS];
        let mut hw = [[T::zero(); N]; MAX_MEASUREMENTS];
        let mut rw = [T::one(); MAX_MEASUREMENTS];
        for i in 0..m {
            let mut zi = z[i];
            let mut hi = h[i];
            for k in 0..i {
                zi = zi - l[i][k] * zw[k];
                for c in 0..N {
                    hi[c] = hi[c] - l[i][k] * hw[k][c];
                }
            }
            let inv = T::one() / l[i][i];
            zw[i] = zi * inv;
            for c in 0..N {
                hw[i][c] = hi[c] * inv;
            }
            rw[i] = T::one();
        }
        self.update_vector(&zw[..m], &hw[..m], &rw[..m], gate, out)
    }
}

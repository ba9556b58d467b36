//! The U-D factorized Kalman filter: state estimate plus U-D covariance factors.

use super::factors::UdFactors;
use super::interface::{
    add_input, check_finite, check_markov, check_predict, check_scalar, gate_rejects, transition,
    CovarianceFilter, FilterError, Operand, ScalarUpdate,
};
use crate::Real;

/// Kalman filter whose covariance is kept as U-D factors (Bierman 1977; seed paper, Figs. 8
/// and 9). Fixed size, no heap: `size_of::<UdFilter<f64, 7>>()` is 7 * (7 + 2) * 8 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UdFilter<T, const N: usize> {
    x: [T; N],
    f: UdFactors<T, N>,
}

impl<T: Real, const N: usize> UdFilter<T, N> {
    /// A filter at estimate `x` with covariance `p` (factored; see [`UdFactors::factorize`]).
    pub fn new(x: [T; N], p: &[[T; N]; N]) -> Result<Self, FilterError> {
        check_finite(Operand::X, &x)?;
        Ok(Self {
            x,
            f: UdFactors::factorize(p)?,
        })
    }

    /// A filter at `x` with a diagonal covariance `variances` (each > 0).
    pub fn from_diagonal(x: [T; N], variances: [T; N]) -> Result<Self, FilterError> {
        check_finite(Operand::X, &x)?;
        check_finite(Operand::P, &variances)?;
        if let Some(index) = variances.iter().position(|&v| v <= T::zero()) {
            return Err(FilterError::NotPositiveDefinite {
                operand: Operand::P,
                index,
            });
        }
        Ok(Self {
            x,
            f: UdFactors::diagonal(variances),
        })
    }

    /// A filter from existing factors (e.g. carried over from another filter, or restored);
    /// refuses a D that is not finite and non-negative, and checks U's strict upper triangle
    /// is finite.
    pub fn from_factors(x: [T; N], factors: UdFactors<T, N>) -> Result<Self, FilterError> {
        check_finite(Operand::X, &x)?;
        check_finite(Operand::P, &factors.d)?;
        if let Some(index) = factors.d.iter().position(|&v| v < T::zero()) {
            return Err(FilterError::NotPositiveDefinite {
                operand: Operand::P,
                index,
            });
        }
        super::interface::check_matrix(Operand::P, &factors.u)?;
        Ok(Self {
            x,
            f: UdFactors::from_parts(factors.u, factors.d),
        })
    }

    /// The U-D factors.
    pub fn factors(&self) -> &UdFactors<T, N> {
        &self.f
    }

    /// The unit upper-triangular factor U.
    pub fn u(&self) -> &[[T; N]; N] {
        &self.f.u
    }

    /// The diagonal factor D.
    pub fn d(&self) -> &[T; N] {
        &self.f.d
    }

    /// Overwrites the state estimate (e.g. when a batch correction is folded into a nominal).
    pub fn set_x(&mut self, x: [T; N]) -> Result<(), FilterError> {
        check_finite(Operand::X, &x)?;
        self.x = x;
        Ok(())
    }
}

impl<T: Real, const N: usize> CovarianceFilter<T, N> for UdFilter<T, N> {
    fn x(&self) -> &[T; N] {
        &self.x
    }

    fn add_known_input(&mut self, bu: &[T; N]) -> Result<(), FilterError> {
        add_input(&mut self.x, bu)
    }

    fn covariance(&self) -> [[T; N]; N] {
        self.f.covariance()
    }

    fn variance_along(&self, v: &[T; N]) -> T {
        self.f.variance_along(v)
    }

    fn covariance_diagonal(&self) -> [T; N] {
        let mut p = [T::zero(); N];
        for i in 0..N {
            let mut s = self.f.d[i];
            for k in (i + 1)..N {
                s = s + self.f.u[i][k] * self.f.u[i][k] * self.f.d[k];
            }
            p[i] = s;
        }
        p
    }

    /// Thornton's MWGS time update (Bierman 1977, p. 127) and x' = Phi x.
    fn predict(
        &mut self,
        phi: &[[T; N]; N],
        g_columns: &[[T; N]],
        q: &[T],
    ) -> Result<(), FilterError> {
        check_predict(phi, g_columns, q)?;
        self.x = transition(phi, &self.x);
        self.f.thornton(phi, g_columns, q);
        Ok(())
    }

    /// Bierman's scalar update (Bierman 1977, p. 100) with the residual gate of the seed
    /// paper's Fig. 8.
    fn update(
        &mut self,
        z: T,
        h: &[T; N],
        r: T,
        gate: Option<T>,
    ) -> Result<ScalarUpdate<T>, FilterError> {
        check_scalar(z, h, r, gate)?;
        let mut hx = T::zero();
        for k in 0..N {
            hx = hx + h[k] * self.x[k];
        }
        let y = z - hx;
        let mut f = [T::zero(); N];
        let mut v = [T::zero(); N];
        let s = self.f.project(h, &mut f, &mut v) + r;
        if gate_rejects(y, s, gate) {
            return Ok(ScalarUpdate {
                accepted: false,
                y,
                s,
            });
        }
        let (b, alpha) = self.f.bierman(&f, &v, r);
        let gain = y / alpha;
        for k in 0..N {
            self.x[k] = self.x[k] + b[k] * gain;
        }
        Ok(ScalarUpdate {
            accepted: true,
            y,
            s,
        })
    }

    /// Colored-noise update on the factors (see [`UdFactors`] internals; Bierman 1977, ch. VI).
    fn markov(&mut self, index: usize, m: T, q: T) -> Result<(), FilterError> {
        check_markov::<T, N>(index, m, q)?;
        self.x[index] = m * self.x[index];
        self.f.colored(index, m, q);
        Ok(())
    }
}

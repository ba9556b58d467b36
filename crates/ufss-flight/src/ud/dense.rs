//! Covariance-matrix Kalman filters, kept as references beside the U-D filter.

use super::interface::{
    add_input, check_finite, check_markov, check_predict, check_scalar, gate_rejects, transition,
    CovarianceFilter, FilterError, Operand, ScalarUpdate,
};
use crate::Real;

/// Which covariance measurement update a [`DenseFilter`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CovarianceForm {
    /// P+ = P - K h P, the textbook (Kalman 1960) form, not symmetrized: the "covariance
    /// mechanized" filter the seed paper calls numerically unreliable.
    Conventional,
    /// P+ = (I - K h) P (I - K h)' + K r K' (Bucy & Joseph 1968; Bierman 1977, p. 82).
    Joseph,
}

/// Kalman filter carrying the full covariance matrix P.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseFilter<T, const N: usize> {
    x: [T; N],
    p: [[T; N]; N],
    form: CovarianceForm,
}

impl<T: Real, const N: usize> DenseFilter<T, N> {
    /// A filter at `x` with covariance `p`. P is only checked for finite entries, symmetry and
    /// a positive diagonal: the point of this filter is to show what the covariance form does,
    /// so it is given the same start as the U-D filter and left to run.
    pub fn new(x: [T; N], p: &[[T; N]; N], form: CovarianceForm) -> Result<Self, FilterError> {
        check_finite(Operand::X, &x)?;
        // Same admission test as the U-D filter: factorizable, so both start identically.
        super::factors::UdFactors::factorize(p)?;
        Ok(Self { x, p: *p, form })
    }

    /// The measurement-update form.
    pub fn form(&self) -> CovarianceForm {
        self.form
    }

    /// Overwrites the state estimate.
    pub fn set_x(&mut self, x: [T; N]) -> Result<(), FilterError> {
        check_finite(Operand::X, &x)?;
        self.x = x;
        Ok(())
    }
}

impl<T: Real, const N: usize> CovarianceFilter<T, N> for DenseFilter<T, N> {
    fn x(&self) -> &[T; N] {
        &self.x
    }

    fn add_known_input(&mut self, bu: &[T; N]) -> Result<(), FilterError> {
        add_input(&mut self.x, bu)
    }

    fn covariance(&self) -> [[T; N]; N] {
        self.p
    }

    fn variance_along(&self, v: &[T; N]) -> T {
        let mut s = T::zero();
        for i in 0..N {
            for j in 0..N {
                s = s + v[i] * self.p[i][j] * v[j];
            }
        }
        s
    }

    /// P' = Phi P Phi' + G diag(q) G', x' = Phi x.
    fn predict(
        &mut self,
        phi: &[[T; N]; N],
        g_columns: &[[T; N]],
        q: &[T],
    ) -> Result<(), FilterError> {
        check_predict(phi, g_columns, q)?;
        let mut fp = [[T::zero(); N]; N];
        for i in 0..N {
            for j in 0..N {
                let mut s = T::zero();
                for k in 0..N {
                    s = s + phi[i][k] * self.p[k][j];
                }
                fp[i][j] = s;
            }
        }
        let mut p = [[T::zero(); N]; N];
        for i in 0..N {
            for j in 0..N {
                let mut s = T::zero();
                for k in 0..N {
                    s = s + fp[i][k] * phi[j][k];
                }
                for (c, g) in g_columns.iter().enumerate() {
                    s = s + g[i] * q[c] * g[j];
                }
                p[i][j] = s;
            }
        }
        self.x = transition(phi, &self.x);
        self.p = p;
        Ok(())
    }

    fn update(
        &mut self,
        z: T,
        h: &[T; N],
        r: T,
        gate: Option<T>,
    ) -> Result<ScalarUpdate<T>, FilterError> {
        check_scalar(z, h, r, gate)?;
        let mut ph = [T::zero(); N];
        let mut hx = T::zero();
        for i in 0..N {
            let mut s = T::zero();
            for k in 0..N {
                s = s + self.p[i][k] * h[k];
            }
            ph[i] = s;
            hx = hx + h[i] * self.x[i];
        }
        let mut hph = T::zero();
        for i in 0..N {
            hph = hph + h[i] * ph[i];
        }
        let s = hph + r;
        let y = z - hx;
        if s <= T::zero() || !s.is_finite() {
            return Err(FilterError::InnovationVariance);
        }
        if gate_rejects(y, s, gate) {
            return Ok(ScalarUpdate {
                accepted: false,
                y,
                s,
            });
        }
        let mut k = [T::zero(); N];
        for i in 0..N {
            k[i] = ph[i] / s;
        }
        match self.form {
            CovarianceForm::Conventional => {
                // P - K (h P); h P = (P h)' for symmetric P, as the textbook writes it.
                for i in 0..N {
                    for j in 0..N {
                        self.p[i][j] = self.p[i][j] - k[i] * ph[j];
                    }
                }
            }
            CovarianceForm::Joseph => {
                // A = I - K h; P = A P A' + K r K'.
                let mut a = [[T::zero(); N]; N];
                for i in 0..N {
                    for j in 0..N {
                        let id = if i == j { T::one() } else { T::zero() };
                        a[i][j] = id - k[i] * h[j];
                    }
                }
                let mut ap = [[T::zero(); N]; N];
                for i in 0..N {
                    for j in 0..N {
                        let mut acc = T::zero();
                        for l in 0..N {
                            acc = acc + a[i][l] * self.p[l][j];
                        }
                        ap[i][j] = acc;
                    }
                }
                for i in 0..N {
                    for j in 0..N {
                        let mut acc = T::zero();
                        for l in 0..N {
                            acc = acc + ap[i][l] * a[j][l];
                        }
                        self.p[i][j] = acc + k[i] * r * k[j];
                    }
                }
            }
        }
        for i in 0..N {
            self.x[i] = self.x[i] + k[i] * y;
        }
        Ok(ScalarUpdate {
            accepted: true,
            y,
            s,
        })
    }

    /// Row and column `index` of P scaled by m, q added to the diagonal entry.
    fn markov(&mut self, index: usize, m: T, q: T) -> Result<(), FilterError> {
        check_markov::<T, N>(index, m, q)?;
        for k in 0..N {
            self.p[index][k] = m * self.p[index][k];
            self.p[k][index] = m * self.p[k][index];
        }
        self.p[index][index] = self.p[index][index] + q;
        self.x[index] = m * self.x[index];
        Ok(())
    }
}

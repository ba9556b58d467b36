//! The U-D factors and the kernels that update them (Bierman 1977).
//!
//! U is stored as a full `N x N` array whose strict lower triangle is zero and whose diagonal
//! is one; only the strict upper triangle is ever read or written by the kernels.

use super::interface::{check_matrix, FilterError, Operand, MAX_MEASUREMENTS};
use crate::Real;

/// C = U D U' with U unit upper triangular and D diagonal, D >= 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UdFactors<T, const N: usize> {
    pub(crate) u: [[T; N]; N],
    pub(crate) d: [T; N],
}

/// Relative asymmetry tolerated in a covariance handed to the filter, in units of epsilon.
const SYMMETRY_ULPS: f64 = 1024.0;

impl<T: Real, const N: usize> UdFactors<T, N> {
    /// Factors of a diagonal covariance (U = I).
    pub fn diagonal(d: [T; N]) -> Self {
        let mut u = [[T::zero(); N]; N];
        for (i, row) in u.iter_mut().enumerate() {
            row[i] = T::one();
        }
        Self { u, d }
    }

    /// Factors from their parts: the strict upper triangle of `u` and the diagonal `d` are
    /// taken as they are (the rest of `u` is set to the identity's). [`super::UdFilter`]'s
    /// `from_factors` checks that D is finite and non-negative.
    pub fn from_parts(mut u: [[T; N]; N], d: [T; N]) -> Self {
        for i in 0..N {
            for j in 0..=i {
                u[i][j] = if i == j { T::one() } else { T::zero() };
            }
        }
        Self { u, d }
    }

    /// U-D factorization of a symmetric positive-definite `p` (Bierman 1977, p. 52,
    /// upper-triangular U-D factorization algorithm; backward column sweep).
    ///
    /// Refuses NaN/Inf, an asymmetric matrix (beyond 1024 eps relative) and a matrix that is not
    /// positive definite, naming the first offending pivot.
    pub fn factorize(p: &[[T; N]; N]) -> Result<Self, FilterError> {
        let (u, d) = Self::factor_leading(p, N, Operand::P, false)?;
        Ok(Self { u, d })
    }

    /// Factorization of the leading `n x n` block of `p` (n <= N). With `semidefinite`, zero
    /// pivots are accepted (used for a process-noise covariance Q that may be singular).
    pub(crate) fn factor_leading(
        p: &[[T; N]; N],
        n: usize,
        operand: Operand,
        semidefinite: bool,
    ) -> Result<([[T; N]; N], [T; N]), FilterError> {
        check_matrix(operand, p)?;
        let tol = T::lit(SYMMETRY_ULPS) * T::epsilon();
        for i in 0..n {
            for j in (i + 1)..n {
                let (a, b) = (p[i][j], p[j][i]);
                if (a - b).abs() > tol * a.abs().max(b.abs()) {
                    return Err(FilterError::NotSymmetric {
                        operand,
                        row: i,
                        col: j,
                    });
                }
            }
        }
        let mut w = *p;
        let mut u = [[T::zero(); N]; N];
        let mut d = [T::zero(); N];
        for j in (0..n).rev() {
            let dj = w[j][j];
            let bad = if semidefinite {
                dj < T::zero()
            } else {
                dj <= T::zero()
            };
            if bad || !dj.is_finite() {
                return Err(FilterError::NotPositiveDefinite { operand, index: j });
            }
            d[j] = dj;
            u[j][j] = T::one();
            if dj == T::zero() {
                // Semidefinite and this direction is empty: its column must be zero too.
                for k in 0..j {
                    if w[k][j] != T::zero() {
                        return Err(FilterError::NotPositiveDefinite { operand, index: j });
                    }
                }
                continue;
            }
            let alpha = T::one() / dj;
            for k in 0..j {
                let beta = w[k][j];
                u[k][j] = alpha * beta;
                for i in 0..=k {
                    w[i][k] = w[i][k] - beta * u[i][j];
                }
            }
        }
        for (i, row) in u.iter_mut().enumerate().skip(n) {
            row[i] = T::one();
        }
        Ok((u, d))
    }

    /// The unit upper-triangular factor U.
    pub fn u(&self) -> &[[T; N]; N] {
        &self.u
    }

    /// The diagonal factor D.
    pub fn d(&self) -> &[T; N] {
        &self.d
    }

    /// C = U D U' (Bierman 1977, p. 52).
    pub fn covariance(&self) -> [[T; N]; N] {
        let mut c = [[T::zero(); N]; N];
        for i in 0..N {
            for j in i..N {
                let mut s = T::zero();
                for k in j..N {
                    s = s + self.u[i][k] * self.d[k] * self.u[j][k];
                }
                c[i][j] = s;
                c[j][i] = s;
            }
        }
        c
    }

    /// v' C v computed from the factors, sum_i d_i (U' v)_i^2: never negative, and accurate
    /// along directions so thin that a rebuilt C would round them away.
    pub fn variance_along(&self, v: &[T; N]) -> T {
        let mut s = T::zero();
        for j in 0..N {
            let mut f = v[j];
            for i in 0..j {
                f = f + self.u[i][j] * v[i];
            }
            s = s + self.d[j] * f * f;
        }
        s
    }

    /// f = U' h and v = D f, the first step of Bierman's update; returns h C h'.
    #[inline(always)]
    pub(crate) fn project(&self, h: &[T; N], f: &mut [T; N], v: &mut [T; N]) -> T {
        let mut hch = T::zero();
        for j in 0..N {
            let mut fj = h[j];
            for i in 0..j {
                fj = fj + self.u[i][j] * h[i];
            }
            f[j] = fj;
            v[j] = self.d[j] * fj;
            hch = hch + fj * v[j];
        }
        hch
    }

    /// Bierman's scalar measurement update on the factors (Bierman 1977, p. 100, Algorithm
    /// V.3.1 "U-D measurement update"), given f = U' h and v = D f from [`Self::project`].
    /// Returns the unnormalized gain b; the Kalman gain is K = b / S with S = r + f'v.
    ///
    /// Cost: n (n - 1) multiply-adds for U, 4 n multiplies and n + 1 divisions for D and the
    /// gain, after f = U' h (n (n - 1) / 2 multiply-adds) and v = D f (n multiplies); with
    /// y = z - h x, S and the state correction, a whole scalar update is 3 n (n - 1) / 2 + 8 n
    /// multiply-adds and n + 1 divisions.
    #[inline(always)]
    pub(crate) fn bierman(&mut self, f: &[T; N], v: &[T; N], r: T) -> ([T; N], T) {
        let mut b = [T::zero(); N];
        let mut alpha = r;
        // One division per state: 1/alpha_j serves as 1/beta for state j + 1.
        let mut inv_alpha = T::one() / r;
        for j in 0..N {
            let beta = alpha;
            let inv_beta = inv_alpha;
            alpha = alpha + f[j] * v[j];
            inv_alpha = T::one() / alpha;
            let lambda = -f[j] * inv_beta;
            self.d[j] = self.d[j] * beta * inv_alpha;
            for i in 0..j {
                let uij = self.u[i][j];
                self.u[i][j] = uij + b[i] * lambda;
                b[i] = b[i] + v[j] * uij;
            }
            b[j] = v[j];
        }
        (b, alpha)
    }

    /// Thornton's modified weighted Gram-Schmidt time update (Bierman 1977, p. 127, eqs.
    /// VI.4.9-VI.4.13; Thornton & Bierman 1977): the factors of Phi C Phi' + G diag(q) G' from
    /// W = [Phi U | G] orthogonalized from the last row up with weights [D | q].
    ///
    /// Cost for n states and r noise inputs: n^2 (n - 1) / 2 multiply-adds for Phi U and
    /// (n + r) n (n + 1) useful multiply-adds and n divisions for MWGS (n = 7, r = 2: 147 +
    /// 504); the full-width loops issue 2 n^2 (n + r) (882), in vector registers.
    pub(crate) fn thornton(&mut self, phi: &[[T; N]; N], g_columns: &[[T; N]], q: &[T]) {
        let r = g_columns.len();
        // W is held by columns (wa[k][i] = W[i][k]) so that every inner loop runs over the row
        // index i at full, compile-time width N: the compiler unrolls and vectorizes it, and
        // no loop carries a long floating-point dependency chain. Rows i >= j take a zero
        // coefficient, which costs a few wasted lanes but no branches.
        let mut phit = [[T::zero(); N]; N];
        for i in 0..N {
            for k in 0..N {
                phit[k][i] = phi[i][k];
            }
        }
        // Columns of Phi U: (Phi U)_{.k} = Phi_{.k} + sum_{l<k} U_{lk} Phi_{.l}.
        let mut wa = phit;
        for k in 1..N {
            for l in 0..k {
                let c = self.u[l][k];
                for i in 0..N {
                    wa[k][i] = wa[k][i] + c * phit[l][i];
                }
            }
        }
        let mut wb = [[T::zero(); N]; N];
        wb[..r].copy_from_slice(g_columns);
        let dw = self.d;
        for j in (0..N).rev() {
            let mut ca = [T::zero(); N];
            for k in 0..N {
                ca[k] = dw[k] * wa[k][j];
            }
            // s_i = <w_i, w_j> weighted by [D | q], for every row i at once; s_j is D~_j.
            // Two partial sums halve the dependency chain.
            let mut s0 = [T::zero(); N];
            let mut s1 = [T::zero(); N];
            for k in 0..N {
                let c = ca[k];
                if k % 2 == 0 {
                    for i in 0..N {
                        s0[i] = s0[i] + wa[k][i] * c;
                    }
                } else {
                    for i in 0..N {
                        s1[i] = s1[i] + wa[k][i] * c;
                    }
                }
            }
            for k in 0..r {
                let c = q[k] * wb[k][j];
                for i in 0..N {
                    s1[i] = s1[i] + wb[k][i] * c;
                }
            }
            let dj = s0[j] + s1[j];
            self.d[j] = dj;
            if dj <= T::zero() {
                // Row j carries no weight: nothing to remove from the rows above.
                for i in 0..j {
                    self.u[i][j] = T::zero();
                }
                continue;
            }
            let inv = T::one() / dj;
            let mut coef = [T::zero(); N];
            for i in 0..j {
                coef[i] = (s0[i] + s1[i]) * inv;
                self.u[i][j] = coef[i];
            }
            for k in 0..N {
                let w = wa[k][j];
                for i in 0..N {
                    wa[k][i] = wa[k][i] - coef[i] * w;
                }
            }
            for k in 0..r {
                let w = wb[k][j];
                for i in 0..N {
                    wb[k][i] = wb[k][i] - coef[i] * w;
                }
            }
        }
    }

    /// Agee-Turner positive rank-one update: the factors of C + c a a' for c >= 0 (Bierman
    /// 1977, p. 55, Theorem V.2.2; numerically stable for c >= 0). `a` is overwritten.
    /// Only indices below `top` are touched (a must be zero from `top` on).
    pub(crate) fn rank_one(&mut self, mut c: T, a: &mut [T; N], top: usize) {
        for j in (0..top).rev() {
            if c <= T::zero() {
                return;
            }
            let s = a[j];
            let dj = self.d[j];
            let dn = dj + c * s * s;
            if dn <= T::zero() {
                continue;
            }
            let bj = c * s / dn;
            c = c * dj / dn;
            self.d[j] = dn;
            for i in 0..j {
                a[i] = a[i] - s * self.u[i][j];
                self.u[i][j] = self.u[i][j] + bj * a[i];
            }
        }
    }

    /// Colored-noise (first-order Markov) update of state `j` on the factors: the factors of
    /// Phi C Phi' + q e_j e_j' with Phi = I except Phi_jj = m (Bierman 1977, ch. VI.4,
    /// colored-noise processing, done here for any state position).
    ///
    /// Row j of Phi U is m times row j of U. Its column-j term D_j (a; m)(a; m)' plus the
    /// noise q e_j e_j' is rewritten as d~ (v; 1)(v; 1)' + (D_j q / d~) (a; 0)(a; 0)' with
    /// d~ = m^2 D_j + q and v = (m D_j / d~) a, and the second term is folded in by an
    /// Agee-Turner update over the states above j. No division by m, so m = 0 (white noise)
    /// is exact. Cost: about 3 j^2 / 2 + 2 (N - j) multiply-adds.
    pub(crate) fn colored(&mut self, j: usize, m: T, q: T) {
        for k in (j + 1)..N {
            self.u[j][k] = m * self.u[j][k];
        }
        let dj = self.d[j];
        let dn = m * m * dj + q;
        let mut a = [T::zero(); N];
        for (i, ai) in a.iter_mut().enumerate().take(j) {
            *ai = self.u[i][j];
        }
        let c;
        if dn > T::zero() {
            let g = m * dj / dn;
            for i in 0..j {
                self.u[i][j] = g * a[i];
            }
            self.d[j] = dn;
            c = dj * q / dn;
        } else {
            // m^2 D_j = 0 and q = 0: the state collapses to zero variance; what it shared with
            // the states above stays with them (c = D_j when m = 0).
            for i in 0..j {
                self.u[i][j] = T::zero();
            }
            self.d[j] = T::zero();
            c = dj;
        }
        self.rank_one(c, &mut a, j);
    }
}

/// In-place lower Cholesky factor of the leading `m x m` block (R = L L'), for decorrelating a
/// vector measurement (Bierman 1977, p. 47). Refuses asymmetric or non-positive-definite R.
pub(crate) fn cholesky_lower<T: Real>(
    l: &mut [[T; MAX_MEASUREMENTS]; MAX_MEASUREMENTS],
    m: usize,
    operand: Operand,
) -> Result<(), FilterError> {
    let tol = T::lit(SYMMETRY_ULPS) * T::epsilon();
    for i in 0..m {
        for j in (i + 1)..m {
            let (a, b) = (l[i][j], l[j][i]);
            if (a - b).abs() > tol * a.abs().max(b.abs()) {
                return Err(FilterError::NotSymmetric {
                    operand,
                    row: i,
                    col: j,
                });
            }
        }
    }
    for j in 0..m {
        let mut s = l[j][j];
        for k in 0..j {
            s = s - l[j][k] * l[j][k];
        }
        if s <= T::zero() || !s.is_finite() {
            return Err(FilterError::NotPositiveDefinite { operand, index: j });
        }
        let ljj = s.sqrt();
        l[j][j] = ljj;
        for i in (j + 1)..m {
            let mut t = l[i][j];
            for k in 0..j {
                t = t - l[i][k] * l[j][k];
            }
            l[i][j] = t / ljj;
        }
        for i in 0..j {
            l[i][j] = T::zero();
        }
    }
    Ok(())
}

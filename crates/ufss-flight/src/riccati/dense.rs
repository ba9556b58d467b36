//! Rectangular fixed-size kernels for the Riccati solvers: products with and without
//! transposes, Frobenius norms, an LU factorization with partial pivoting and a Cholesky
//! factorization (Golub & Van Loan 2013, Algs. 3.4.1 and 4.2.1). Matrices are `[[T; C]; R]`
//! (R rows of C columns), stored by rows like [`crate::linalg::Mat`].

use crate::Real;
use num_traits::Float;

/// An `R x C` matrix stored by rows.
pub type Rect<T, const R: usize, const C: usize> = [[T; C]; R];

pub(crate) fn zeros<T: Real, const R: usize, const C: usize>() -> Rect<T, R, C> {
    [[T::zero(); C]; R]
}

/// A B.
pub(crate) fn mul<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &Rect<T, R, K>,
    b: &Rect<T, K, C>,
) -> Rect<T, R, C> {
    let mut c = zeros::<T, R, C>();
    for i in 0..R {
        for k in 0..K {
            let aik = a[i][k];
            for j in 0..C {
                c[i][j] = c[i][j] + aik * b[k][j];
            }
        }
    }
    c
}

/// A' B.
pub(crate) fn mul_tn<T: Real, const K: usize, const R: usize, const C: usize>(
    a: &Rect<T, K, R>,
    b: &Rect<T, K, C>,
) -> Rect<T, R, C> {
    let mut c = zeros::<T, R, C>();
    for k in 0..K {
        for i in 0..R {
            let aki = a[k][i];
            for j in 0..C {
                c[i][j] = c[i][j] + aki * b[k][j];
            }
        }
    }
    c
}

/// A B'.
pub(crate) fn mul_nt<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &Rect<T, R, K>,
    b: &Rect<T, C, K>,
) -> Rect<T, R, C> {
    let mut c = zeros::<T, R, C>();
    for i in 0..R {
        for j in 0..C {
            let mut s = T::zero();
            for k in 0..K {
                s = s + a[i][k] * b[j][k];
            }
            c[i][j] = s;
        }
    }
    c
}

/// A'.
pub(crate) fn transpose<T: Real, const R: usize, const C: usize>(
    a: &Rect<T, R, C>,
) -> Rect<T, C, R> {
    let mut t = zeros::<T, C, R>();
    for i in 0..R {
        for j in 0..C {
            t[j][i] = a[i][j];
        }
    }
    t
}

/// A + s B, in place.
pub(crate) fn axpy<T: Real, const R: usize, const C: usize>(
    a: &mut Rect<T, R, C>,
    s: T,
    b: &Rect<T, R, C>,
) {
    for (ra, rb) in a.iter_mut().zip(b.iter()) {
        for (x, y) in ra.iter_mut().zip(rb.iter()) {
            *x = *x + s * *y;
        }
    }
}

/// (A + A') / 2, in place.
pub(crate) fn symmetrize<T: Real, const N: usize>(a: &mut Rect<T, N, N>) {
    let half = T::lit(0.5);
    for i in 0..N {
        for j in (i + 1)..N {
            let m = (a[i][j] + a[j][i]) * half;
            a[i][j] = m;
            a[j][i] = m;
        }
    }
}

/// Frobenius norm, in f64 (scaled when needed, so no overflow or underflow for any finite
/// input).
pub(crate) fn fro<T: Real, const R: usize, const C: usize>(a: &Rect<T, R, C>) -> f64 {
    // One plain pass first: a sum of squares in [1e-200, 1e200] neither overflowed nor lost
    // its largest term to underflow (that term is at least 1e-200 / (R C)), so its root is the
    // norm to round-off. Otherwise (and for NaN or an infinity) the scaled passes decide.
    let mut s = 0.0f64;
    for row in a {
        for v in row {
            let x = v.wide();
            s += x * x;
        }
    }
    if (1e-200..=1e200).contains(&s) {
        return Float::sqrt(s);
    }
    let mut big = 0.0f64;
    for row in a {
        for v in row {
            big = big.max(v.wide().abs());
        }
    }
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    let mut s = 0.0f64;
    for row in a {
        for v in row {
            let x = v.wide() / big;
            s += x * x;
        }
    }
    big * Float::sqrt(s)
}

/// The sum of the absolute values of the entries (an upper bound of the Frobenius norm; NaN
/// or infinite exactly when an entry is): the iterations' cheap norm.
pub(crate) fn sum_abs<T: Real, const R: usize, const C: usize>(a: &Rect<T, R, C>) -> T {
    let mut s = T::zero();
    for row in a {
        for &v in row {
            s = s + v.abs();
        }
    }
    s
}

/// Whether every entry is finite.
pub(crate) fn finite<T: Real, const R: usize, const C: usize>(a: &Rect<T, R, C>) -> bool {
    a.iter().flatten().all(|v| v.is_finite())
}

/// ||A - A'||_F / ||A||_F (0 for the zero matrix).
pub(crate) fn asymmetry<T: Real, const N: usize>(a: &Rect<T, N, N>) -> f64 {
    let mut d = zeros::<T, N, N>();
    for i in 0..N {
        for j in 0..N {
            d[i][j] = a[i][j] - a[j][i];
        }
    }
    let na = fro(a);
    if na == 0.0 {
        0.0
    } else {
        fro(&d) / na
    }
}

/// An LU factorization P A = L U with partial pivoting.
pub(crate) struct Lu<T, const N: usize> {
    lu: Rect<T, N, N>,
    piv: [usize; N],
}

impl<T: Real, const N: usize> Lu<T, N> {
    /// Factors `a`; `None` for a zero or non-finite pivot (singular to working precision).
    pub(crate) fn new(a: &Rect<T, N, N>) -> Option<Self> {
        let mut lu = *a;
        let mut piv = [0usize; N];
        for k in 0..N {
            let mut p = k;
            let mut best = lu[k][k].abs();
            for i in (k + 1)..N {
                if lu[i][k].abs() > best {
                    best = lu[i][k].abs();
                    p = i;
                }
            }
            if best == T::zero() || !best.is_finite() {
                return None;
            }
            piv[k] = p;
            lu.swap(k, p);
            let inv = T::one() / lu[k][k];
            for i in (k + 1)..N {
                let l = lu[i][k] * inv;
                lu[i][k] = l;
                if l != T::zero() {
                    for j in (k + 1)..N {
                        lu[i][j] = lu[i][j] - l * lu[k][j];
                    }
                }
            }
        }
        Some(Self { lu, piv })
    }

    /// Solves A X = B.
    pub(crate) fn solve<const C: usize>(&self, b: &Rect<T, N, C>) -> Rect<T, N, C> {
        let mut x = *b;
        for k in 0..N {
            x.swap(k, self.piv[k]);
        }
        for i in 0..N {
            for k in 0..i {
                let l = self.lu[i][k];
                for j in 0..C {
                    x[i][j] = x[i][j] - l * x[k][j];
                }
            }
        }
        for i in (0..N).rev() {
            for k in (i + 1)..N {
                let u = self.lu[i][k];
                for j in 0..C {
                    x[i][j] = x[i][j] - u * x[k][j];
                }
            }
            let inv = T::one() / self.lu[i][i];
            for j in 0..C {
                x[i][j] = x[i][j] * inv;
            }
        }
        x
    }

    /// Solves X A = B (B is R x N), as (A' X' = B').
    pub(crate) fn solve_right<const R: usize>(&self, b: &Rect<T, R, N>) -> Rect<T, R, N> {
        // A = P' L U, so X A = B  <=>  (X P') L U = B: solve Y U = B, Z L = Y, X = Z P.
        let mut y = *b;
        for r in 0..R {
            for j in 0..N {
                let mut s = y[r][j];
                for k in 0..j {
                    s = s - y[r][k] * self.lu[k][j];
                }
                y[r][j] = s / self.lu[j][j];
            }
            for j in (0..N).rev() {
                let mut s = y[r][j];
                for k in (j + 1)..N {
                    s = s - y[r][k] * self.lu[k][j];
                }
                y[r][j] = s;
            }
            for k in (0..N).rev() {
                let p = self.piv[k];
                y[r].swap(k, p);
            }
        }
        y
    }
}

/// The lower Cholesky factor L of a symmetric positive definite `a` (A = L L'), or `None`
/// when a pivot is not positive (A is not positive definite to working precision).
pub(crate) fn cholesky<T: Real, const N: usize>(a: &Rect<T, N, N>) -> Option<Rect<T, N, N>> {
    let mut l = zeros::<T, N, N>();
    for j in 0..N {
        let mut d = a[j][j];
        for k in 0..j {
            d = d - l[j][k] * l[j][k];
        }
        if d <= T::zero() || !d.is_finite() {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in (j + 1)..N {
            let mut s = a[i][j];
            for k in 0..j {
                s = s - l[i][k] * l[j][k];
            }
            l[i][j] = s / ljj;
        }
    }
    Some(l)
}

/// Z = B L^-T for a lower triangular L (so Z Z' = B (L L')^-1 B').
pub(crate) fn right_solve_lt<T: Real, const N: usize, const M: usize>(
    b: &Rect<T, N, M>,
    l: &Rect<T, M, M>,
) -> Rect<T, N, M> {
    // Z L' = B: row by row, z_j = (b_j - sum_{k<j} z_k l_jk) / l_jj.
    let mut z = *b;
    for row in z.iter_mut() {
        for j in 0..M {
            let mut s = row[j];
            for k in 0..j {
                s = s - row[k] * l[j][k];
            }
            row[j] = s / l[j][j];
        }
    }
    z
}

#[cfg(test)]
impl<T: Real, const N: usize> Lu<T, N> {
    pub(crate) fn diag(&self, i: usize) -> T {
        self.lu[i][i]
    }
    pub(crate) fn sign(&self) -> T {
        let swaps = self.piv.iter().enumerate().filter(|(k, p)| k != *p).count();
        if swaps % 2 == 0 {
            T::one()
        } else {
            -T::one()
        }
    }
}

/// The identity matrix.
pub(crate) fn identity<T: Real, const N: usize>() -> Rect<T, N, N> {
    let mut m = zeros::<T, N, N>();
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = T::one();
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_from_both_sides() {
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let b = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]];
        let lu = Lu::new(&a).unwrap();
        let x = lu.solve(&b);
        let ax = mul(&a, &x);
        let y = lu.solve_right(&transpose(&b));
        let ya = mul(&y, &a);
        for i in 0..3 {
            for j in 0..2 {
                assert!((ax[i][j] - b[i][j]).abs() < 1e-14);
                assert!((ya[j][i] - b[i][j]).abs() < 1e-14);
            }
        }
        assert!(Lu::new(&[[1.0, 2.0], [2.0, 4.0]]).is_none());
    }

    #[test]
    fn cholesky_and_triangular_solve() {
        let r = [[4.0, 2.0], [2.0, 3.0]];
        let l = cholesky(&r).unwrap();
        let llt = mul_nt(&l, &l);
        assert!(llt
            .iter()
            .flatten()
            .zip(r.iter().flatten())
            .all(|(u, v)| (u - v).abs() < 1e-14));
        let b = [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
        let z = right_solve_lt(&b, &l);
        // Z Z' = B R^-1 B'.
        let g = mul_nt(&z, &z);
        let rinv = Lu::new(&r).unwrap().solve(&identity::<f64, 2>());
        let want = mul_nt(&mul(&b, &rinv), &b);
        assert!(g
            .iter()
            .flatten()
            .zip(want.iter().flatten())
            .all(|(u, v)| (u - v).abs() < 1e-14));
        assert!(cholesky(&[[1.0, 2.0], [2.0, 1.0]]).is_none());
        assert!(cholesky(&[[f64::NAN]]).is_none());
    }
}

//! Small dense linear algebra on fixed-size arrays (no heap): products, an LU solve, and the
//! transition matrices of a linear system held constant over a step.
//!
//! The key routine is [`phi_psi`], which returns Phi = exp(A h) and Psi = int_0^h exp(A s) ds
//! together, as the blocks of the exponential of the augmented matrix
//! `C = [[A, I], [0, 0]]`: `exp(C h) = [[Phi, Psi], [0, I]]` (Van Loan 1978, "Computing
//! integrals involving the matrix exponential", IEEE TAC 23(3), Theorem 1). The exponential is
//! computed by Higham's scaling and squaring with diagonal Padé approximants (Higham 2005,
//! "The scaling and squaring method for the matrix exponential revisited", SIAM J. Matrix Anal.
//! Appl. 26(4), Algorithm 2.3), applied to `C` with its block structure exploited so that only
//! `N x N` products and one `N x N` LU solve are needed.

use crate::Real;
use num_traits::Float;

/// An `N x N` matrix stored by rows.
pub type Mat<T, const N: usize> = [[T; N]; N];

/// Why a linear-algebra routine refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinalgError {
    /// An input holds NaN or an infinity.
    NonFinite,
    /// The matrix to be solved with is singular to working precision.
    Singular,
    /// The step norm is so large that the scaling exponent exceeds 64 (the exponential would
    /// overflow).
    TooLarge,
}

impl core::fmt::Display for LinalgError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LinalgError::NonFinite => write!(f, "matrix holds NaN or an infinity"),
            LinalgError::Singular => write!(f, "matrix is singular to working precision"),
            LinalgError::TooLarge => {
                write!(
                    f,
                    "||A h|| too large: the matrix exponential would overflow"
                )
            }
        }
    }
}

/// The identity matrix.
pub fn identity<T: Real, const N: usize>() -> Mat<T, N> {
    let mut m = [[T::zero(); N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = T::one();
    }
    m
}

/// C = A B.
pub fn mat_mul<T: Real, const N: usize>(a: &Mat<T, N>, b: &Mat<T, N>) -> Mat<T, N> {
    let mut c = [[T::zero(); N]; N];
    for i in 0..N {
        for k in 0..N {
            let aik = a[i][k];
            if aik == T::zero() {
                continue;
            }
            for j in 0..N {
                c[i][j] = c[i][j] + aik * b[k][j];
            }
        }
    }
    c
}

/// y = A x.
pub fn mat_vec<T: Real, const N: usize>(a: &Mat<T, N>, x: &[T; N]) -> [T; N] {
    let mut y = [T::zero(); N];
    for i in 0..N {
        let mut s = T::zero();
        for j in 0..N {
            s = s + a[i][j] * x[j];
        }
        y[i] = s;
    }
    y
}

/// The 1-norm (largest absolute column sum).
pub fn norm1<T: Real, const N: usize>(a: &Mat<T, N>) -> T {
    let mut best = T::zero();
    for j in 0..N {
        let mut s = T::zero();
        for row in a.iter() {
            s = s + row[j].abs();
        }
        if s > best {
            best = s;
        }
    }
    best
}

/// Solves A X = B for the two right-hand sides `b1`, `b2` (each `N x N`, overwritten with the
/// solutions) by Gaussian elimination with partial pivoting (Golub & Van Loan 2013, Alg. 3.4.1).
/// Refuses a singular `A` (a zero or non-finite pivot) without touching `b1`, `b2`.
pub fn solve2<T: Real, const N: usize>(
    a: &Mat<T, N>,
    b1: &mut Mat<T, N>,
    b2: &mut Mat<T, N>,
) -> Result<(), LinalgError> {
    let mut lu = *a;
    let mut x1 = *b1;
    let mut x2 = *b2;
    for k in 0..N {
        let mut piv = k;
        let mut best = lu[k][k].abs();
        for (i, row) in lu.iter().enumerate().skip(k + 1) {
            if row[k].abs() > best {
                best = row[k].abs();
                piv = i;
            }
        }
        if best == T::zero() || !best.is_finite() {
            return Err(LinalgError::Singular);
        }
        lu.swap(k, piv);
        x1.swap(k, piv);
        x2.swap(k, piv);
        let inv = T::one() / lu[k][k];
        for i in (k + 1)..N {
            let l = lu[i][k] * inv;
            if l == T::zero() {
                continue;
            }
            for j in k..N {
                lu[i][j] = lu[i][j] - l * lu[k][j];
            }
            for j in 0..N {
                x1[i][j] = x1[i][j] - l * x1[k][j];
                x2[i][j] = x2[i][j] - l * x2[k][j];
            }
        }
    }
    for k in (0..N).rev() {
        let inv = T::one() / lu[k][k];
        for j in 0..N {
            let mut s1 = x1[k][j];
            let mut s2 = x2[k][j];
            for i in (k + 1)..N {
                s1 = s1 - lu[k][i] * x1[i][j];
                s2 = s2 - lu[k][i] * x2[i][j];
            }
            x1[k][j] = s1 * inv;
            x2[k][j] = s2 * inv;
        }
    }
    if x1.iter().chain(x2.iter()).flatten().any(|v| !v.is_finite()) {
        return Err(LinalgError::Singular);
    }
    *b1 = x1;
    *b2 = x2;
    Ok(())
}

/// Higham 2005, Table 2.3: the largest ||X||_1 for which the [m/m] Padé approximant of exp(X)
/// has backward error below the unit roundoff of IEEE double, for m = 3, 5, 7, 9, 13.
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.53939833006323e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

/// Phi = exp(A h) and Psi = int_0^h exp(A s) ds for a matrix `a` held constant over a step `h`
/// (seed paper eqs. (4)-(5): the transition matrices over a fine step Dt with A, u and w
/// piecewise constant).
///
/// Both come from `exp(C h) = [[Phi, Psi], [0, I]]`, `C = [[A, I], [0, 0]]` (Van Loan 1978,
/// Theorem 1), computed by Higham 2005, Algorithm 2.3 (scaling and squaring, [m/m] Padé with
/// m chosen from ||C h||_1 = h max(||A||_1, 1)). For the block matrix `X = C h'` the powers are
/// `X^k = [[Y^k, h' Y^(k-1)], [0, 0]]` (`Y = A h'`), so the Padé numerator and denominator are
/// block upper triangular and `r(X) = q(X)^-1 p(X)` gives
/// `Phi = q(Y)^-1 p(Y)` and `Psi = q(Y)^-1 h' sum_{k odd} 2 c_k Y^(k-1)`.
/// Squaring uses `Phi(2h) = Phi(h)^2`, `Psi(2h) = (I + Phi(h)) Psi(h)`.
pub fn phi_psi<T: Real, const N: usize>(
    a: &Mat<T, N>,
    h: T,
) -> Result<(Mat<T, N>, Mat<T, N>), LinalgError> {
    if !h.is_finite() || a.iter().flatten().any(|v| !v.is_finite()) {
        return Err(LinalgError::NonFinite);
    }
    let habs = h.abs();
    let eta = habs.wide() * norm1(a).wide().max(1.0);
    let mut m = 13usize;
    let mut s: i32 = 0;
    let mut found = false;
    for &(deg, theta) in THETA.iter().take(4) {
        if eta <= theta {
            m = deg;
            found = true;
            break;
        }
    }
    if !found {
        let ratio = eta / THETA[4].1;
        if ratio > 1.0 {
            s = Float::ceil(Float::log2(ratio)) as i32;
        }
        if s > 64 {
            return Err(LinalgError::TooLarge);
        }
    }
    let hs = h / T::lit(Float::powi(2.0f64, s));
    // Padé coefficients c_k = (2m - k)! m! / ((2m)! k! (m - k)!), c_0 = 1.
    let mut c = [0.0f64; 14];
    c[0] = 1.0;
    for k in 1..=m {
        c[k] = c[k - 1] * (m - k + 1) as f64 / (k as f64 * (2 * m - k + 1) as f64);
    }
    let mut y = *a;
    for row in y.iter_mut() {
        for v in row.iter_mut() {
            *v = *v * hs;
        }
    }
    // Even/odd splitting (Higham 2005, eq. (2.3)): with V = sum_{k even} c_k Y^k and
    // E = sum_{k odd} c_k Y^(k-1) (even powers only), the numerator is p = V + Y E, the
    // denominator q = V - Y E, and the Psi sum is 2 E. Only even powers are formed.
    let eye = identity::<T, N>();
    let y2 = mat_mul(&y, &y);
    let mut v = [[T::zero(); N]; N];
    let mut e = [[T::zero(); N]; N];
    let mut pow = eye; // Y^(2i)
    let mut i = 0usize;
    loop {
        let ce = T::lit(c[2 * i]);
        let co = if 2 * i < m {
            T::lit(c[2 * i + 1])
        } else {
            T::zero()
        };
        for r in 0..N {
            for col in 0..N {
                v[r][col] = v[r][col] + ce * pow[r][col];
                e[r][col] = e[r][col] + co * pow[r][col];
            }
        }
        i += 1;
        if 2 * i > m {
            break;
        }
        pow = mat_mul(&pow, &y2);
    }
    let u = mat_mul(&y, &e);
    let mut p = v;
    let mut q = v;
    let mut w = e;
    let two_hs = T::lit(2.0) * hs;
    for r in 0..N {
        for col in 0..N {
            p[r][col] = p[r][col] + u[r][col];
            q[r][col] = q[r][col] - u[r][col];
            w[r][col] = w[r][col] * two_hs;
        }
    }
    solve2(&q, &mut p, &mut w)?;
    let (mut phi, mut psi) = (p, w);
    for _ in 0..s {
        let mut ip = phi;
        for (i, row) in ip.iter_mut().enumerate() {
            row[i] = row[i] + T::one();
        }
        psi = mat_mul(&ip, &psi);
        phi = mat_mul(&phi, &phi);
    }
    if phi
        .iter()
        .chain(psi.iter())
        .flatten()
        .any(|v| !v.is_finite())
    {
        return Err(LinalgError::TooLarge);
    }
    Ok((phi, psi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference by a long Taylor series of exp(C h) in f64 with many halvings.
    fn reference<const N: usize>(a: &Mat<f64, N>, h: f64) -> (Mat<f64, N>, Mat<f64, N>) {
        let eta = h * norm1(a).max(1.0) / 0.05;
        let s = if eta > 1.0 {
            eta.log2().ceil() as u32
        } else {
            0
        };
        let hs = h / (1u64 << s) as f64;
        // Phi = sum Y^k/k!, Psi = hs sum Y^k/(k+1)!
        let mut y = *a;
        for row in y.iter_mut() {
            for v in row.iter_mut() {
                *v *= hs;
            }
        }
        let mut phi = identity::<f64, N>();
        let mut psi = identity::<f64, N>();
        let mut term = identity::<f64, N>();
        for k in 1..30 {
            term = mat_mul(&term, &y);
            let f1 = (1..=k).map(|i| i as f64).product::<f64>();
            for i in 0..N {
                for j in 0..N {
                    phi[i][j] += term[i][j] / f1;
                    psi[i][j] += term[i][j] / (f1 * (k + 1) as f64);
                }
            }
        }
        for row in psi.iter_mut() {
            for v in row.iter_mut() {
                *v *= hs;
            }
        }
        for _ in 0..s {
            let mut ip = phi;
            for (i, row) in ip.iter_mut().enumerate() {
                row[i] += 1.0;
            }
            psi = mat_mul(&ip, &psi);
            phi = mat_mul(&phi, &phi);
        }
        (phi, psi)
    }

    fn max_rel<const N: usize>(x: &Mat<f64, N>, r: &Mat<f64, N>) -> f64 {
        let scale = r
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-300);
        x.iter()
            .flatten()
            .zip(r.iter().flatten())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / scale))
    }

    #[test]
    fn scalar_closed_form() {
        for &(a, h) in &[(-0.5, 1.0), (2.0, 0.1), (-3.0, 7.0), (1e-9, 1.0)] {
            let (phi, psi) = phi_psi(&[[a]], h).unwrap();
            let e = Float::exp(a * h);
            assert!((phi[0][0] - e).abs() < 1e-14 * e.max(1.0));
            let want = Float::exp_m1(a * h) / a;
            assert!((psi[0][0] - want).abs() < 1e-13 * want.abs(), "{a} {h}");
        }
    }

    #[test]
    fn nilpotent_closed_form() {
        let a = [[0.0, 1.0], [0.0, 0.0]];
        let (phi, psi) = phi_psi(&a, 2.0).unwrap();
        assert_eq!(phi, [[1.0, 2.0], [0.0, 1.0]]);
        for (x, w) in psi.iter().flatten().zip([2.0, 2.0, 0.0, 2.0]) {
            assert!((x - w).abs() < 1e-15);
        }
    }

    #[test]
    fn matches_taylor_reference_on_the_depth_model() {
        let a = [
            [-2.0, -0.6, -0.1, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [-0.005, -0.02, -0.07, -0.5, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
        ];
        for &h in &[0.01, 0.2, 1.0, 5.0, 30.0] {
            let (phi, psi) = phi_psi(&a, h).unwrap();
            let (rp, rs) = reference(&a, h);
            assert!(
                max_rel(&phi, &rp) < 1e-12,
                "phi h={h} {}",
                max_rel(&phi, &rp)
            );
            assert!(max_rel(&psi, &rs) < 1e-12, "psi h={h}");
            let (p32, s32) = phi_psi(&a.map(|r| r.map(|v| v as f32)), h as f32).unwrap();
            assert!(max_rel(&p32.map(|r| r.map(|v| v as f64)), &rp) < 1e-5);
            assert!(max_rel(&s32.map(|r| r.map(|v| v as f64)), &rs) < 1e-5);
        }
    }

    #[test]
    fn refuses_non_finite_and_overflow() {
        assert_eq!(
            phi_psi(&[[f64::NAN]], 1.0).unwrap_err(),
            LinalgError::NonFinite
        );
        assert_eq!(
            phi_psi(&[[1.0]], f64::INFINITY).unwrap_err(),
            LinalgError::NonFinite
        );
        assert!(phi_psi(&[[1e6]], 1e6).is_err());
    }

    proptest::proptest! {
        /// Against the long Taylor reference, and the identity A Psi = Phi - I.
        #[test]
        fn random_matrices(v in proptest::collection::vec(-2.0f64..2.0, 16), h in 0.01f64..10.0) {
            let mut a = [[0.0; 4]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    a[i][j] = v[4 * i + j];
                }
            }
            let (phi, psi) = phi_psi(&a, h).unwrap();
            let (rp, rs) = reference(&a, h);
            proptest::prop_assert!(max_rel(&phi, &rp) < 1e-9);
            proptest::prop_assert!(max_rel(&psi, &rs) < 1e-9);
            let mut ap = mat_mul(&a, &psi);
            for (i, row) in ap.iter_mut().enumerate() {
                row[i] += 1.0;
            }
            proptest::prop_assert!(max_rel(&ap, &phi) < 1e-9);
        }
    }

    #[test]
    fn solve_refuses_singular() {
        let mut b1 = identity::<f64, 2>();
        let mut b2 = identity::<f64, 2>();
        let before = (b1, b2);
        assert_eq!(
            solve2(&[[1.0, 2.0], [2.0, 4.0]], &mut b1, &mut b2),
            Err(LinalgError::Singular)
        );
        assert_eq!((b1, b2), before);
    }
}

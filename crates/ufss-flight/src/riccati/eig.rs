//! Eigenvalues of a small real matrix: Householder reduction to upper Hessenberg form, then
//! the Francis implicit double-shift QR iteration with deflation on negligible subdiagonal
//! entries and Wilkinson's exceptional shifts after 10 and 20 stalled sweeps (Francis 1961;
//! Golub & Van Loan 2013, Algs. 7.4.2 and 7.5.1-7.5.2; Wilkinson & Reinsch 1971, II/14).
//! Eigenvalues only: the transformations are not accumulated.

use super::dense::Rect;
use crate::Real;
use num_traits::Float;

/// A complex number (re, im) in the word of the computation.
pub type Complex<T> = (T, T);

/// Eigenvalues of `a` (in no particular order; complex ones come in conjugate pairs), or
/// `None` when the QR iteration does not converge in 30 sweeps per eigenvalue or the input is
/// not finite.
pub fn eigenvalues<T: Real, const N: usize>(a: &Rect<T, N, N>) -> Option<[Complex<T>; N]> {
    if !a.iter().flatten().all(|v| v.is_finite()) {
        return None;
    }
    let mut h = *a;
    hessenberg(&mut h);
    francis_qr(&mut h)
}

/// Reduces `h` to upper Hessenberg form in place by Householder similarity transformations.
fn hessenberg<T: Real, const N: usize>(h: &mut Rect<T, N, N>) {
    if N < 3 {
        return;
    }
    for k in 0..(N - 2) {
        // Householder vector v annihilating h[k+2.., k].
        let scale = (k + 1..N).fold(T::zero(), |s, i| s + h[i][k].abs());
        if scale == T::zero() {
            continue;
        }
        let mut v = [T::zero(); N];
        let mut sigma = T::zero();
        for i in (k + 1)..N {
            v[i] = h[i][k] / scale;
            sigma = sigma + v[i] * v[i];
        }
        let alpha = if v[k + 1] >= T::zero() {
            -sigma.sqrt()
        } else {
            sigma.sqrt()
        };
        // v = x - alpha e1, beta = 2 / v'v = 1 / (sigma - alpha x1).
        let denom = sigma - alpha * v[k + 1];
        v[k + 1] = v[k + 1] - alpha;
        if denom == T::zero() {
            continue;
        }
        let beta = T::one() / denom;
        // H = (I - beta v v') H (I - beta v v').
        for j in 0..N {
            let mut s = T::zero();
            for i in (k + 1)..N {
                s = s + v[i] * h[i][j];
            }
            s = s * beta;
            for i in (k + 1)..N {
                h[i][j] = h[i][j] - s * v[i];
            }
        }
        for row in h.iter_mut() {
            let mut s = T::zero();
            for j in (k + 1)..N {
                s = s + row[j] * v[j];
            }
            s = s * beta;
            for j in (k + 1)..N {
                row[j] = row[j] - s * v[j];
            }
        }
        for i in (k + 2)..N {
            h[i][k] = T::zero();
        }
    }
}

fn sign<T: Real>(a: T, b: T) -> T {
    if b >= T::zero() {
        a.abs()
    } else {
        -a.abs()
    }
}

/// The eigenvalues of an upper Hessenberg `h` (destroyed) by the double-shift QR iteration.
fn francis_qr<T: Real, const N: usize>(h: &mut Rect<T, N, N>) -> Option<[Complex<T>; N]> {
    let mut out = [(T::zero(), T::zero()); N];
    let eps = T::epsilon();
    let anorm = h.iter().flatten().fold(T::zero(), |s, v| s + v.abs());
    let mut shift = T::zero();
    let mut nn = N; // active window is rows/columns l..nn (exclusive end)
    while nn > 0 {
        let last = nn - 1;
        let mut its = 0u32;
        loop {
            // Find the start l of the unreduced block ending at `last`.
            let mut l = last;
            while l > 0 {
                let mut s = h[l - 1][l - 1].abs() + h[l][l].abs();
                if s == T::zero() {
                    s = anorm;
                }
                if h[l][l - 1].abs() <= eps * s {
                    h[l][l - 1] = T::zero();
                    break;
                }
                l -= 1;
            }
            let x = h[last][last];
            if l == last {
                out[last] = (x + shift, T::zero());
                nn -= 1;
                break;
            }
            let y = h[last - 1][last - 1];
            let w = h[last][last - 1] * h[last - 1][last];
            if l + 1 == last {
                // A 2 x 2 block: its two eigenvalues in closed form.
                let p = T::lit(0.5) * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                let xs = x + shift;
                if q >= T::zero() {
                    let z = p + sign(z, p);
                    let hi = xs + z;
                    let lo = if z != T::zero() { xs - w / z } else { hi };
                    out[last - 1] = (hi, T::zero());
                    out[last] = (lo, T::zero());
                } else {
                    out[last - 1] = (xs + p, z);
                    out[last] = (xs + p, -z);
                }
                nn -= 2;
                break;
            }
            if its >= 30 {
                return None;
            }
            let (mut x, mut y, mut w) = (x, y, w);
            if its == 10 || its == 20 {
                // Exceptional shift.
                shift = shift + x;
                for i in 0..=last {
                    h[i][i] = h[i][i] - x;
                }
                let s = h[last][last - 1].abs() + h[last - 1][last - 2].abs();
                x = T::lit(0.75) * s;
                y = x;
                w = T::lit(-0.4375) * s * s;
            }
            its += 1;
            // Look for two consecutive small subdiagonal entries (start m of the bulge).
            let mut m = last - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = h[m][m];
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / h[m + 1][m] + h[m][m + 1];
                q = h[m + 1][m + 1] - z - rr - ss;
                r = h[m + 2][m + 1];
                let s = p.abs() + q.abs() + r.abs();
                p = p / s;
                q = q / s;
                r = r / s;
                if m == l {
                    break;
                }
                let u = h[m][m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (h[m - 1][m - 1].abs() + z.abs() + h[m + 1][m + 1].abs());
                if u <= eps * v {
                    break;
                }
                m -= 1;
            }
            for i in (m + 2)..=last {
                h[i][i - 2] = T::zero();
                if i != m + 2 {
                    h[i][i - 3] = T::zero();
                }
            }
            // The double QR step on rows l..=last, columns m..=last.
            let mut k = m;
            while k < last {
                let mut xk = T::zero();
                if k != m {
                    p = h[k][k - 1];
                    q = h[k + 1][k - 1];
                    r = if k + 1 != last {
                        h[k + 2][k - 1]
                    } else {
                        T::zero()
                    };
                    xk = p.abs() + q.abs() + r.abs();
                    if xk != T::zero() {
                        p = p / xk;
                        q = q / xk;
                        r = r / xk;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s != T::zero() {
                    if k == m {
                        if l != m {
                            h[k][k - 1] = -h[k][k - 1];
                        }
                    } else {
                        h[k][k - 1] = -s * xk;
                    }
                    p = p + s;
                    let xx = p / s;
                    let yy = q / s;
                    let zz = r / s;
                    q = q / p;
                    r = r / p;
                    for j in k..=last {
                        let mut pp = h[k][j] + q * h[k + 1][j];
                        if k + 1 != last {
                            pp = pp + r * h[k + 2][j];
                            h[k + 2][j] = h[k + 2][j] - pp * zz;
                        }
                        h[k + 1][j] = h[k + 1][j] - pp * yy;
                        h[k][j] = h[k][j] - pp * xx;
                    }
                    let top = if last < k + 3 { last } else { k + 3 };
                    for i in l..=top {
                        let mut pp = xx * h[i][k] + yy * h[i][k + 1];
                        if k + 1 != last {
                            pp = pp + zz * h[i][k + 2];
                            h[i][k + 2] = h[i][k + 2] - pp * r;
                        }
                        h[i][k + 1] = h[i][k + 1] - pp * q;
                        h[i][k] = h[i][k] - pp;
                    }
                }
                k += 1;
            }
        }
    }
    if out.iter().all(|(re, im)| re.is_finite() && im.is_finite()) {
        Some(out)
    } else {
        None
    }
}

/// The largest modulus of `ev`, in f64.
pub(crate) fn spectral_radius<T: Real, const N: usize>(ev: &[Complex<T>; N]) -> f64 {
    ev.iter()
        .map(|(re, im)| Float::hypot(re.wide(), im.wide()))
        .fold(0.0, f64::max)
}

/// The largest real part of `ev`, in f64 (-inf for N = 0).
pub(crate) fn max_real_part<T: Real, const N: usize>(ev: &[Complex<T>; N]) -> f64 {
    ev.iter()
        .map(|(re, _)| re.wide())
        .fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted<const N: usize>(ev: [Complex<f64>; N]) -> [Complex<f64>; N] {
        let mut e = ev;
        e.sort_by(|a, b| {
            a.0.partial_cmp(&b.0)
                .unwrap()
                .then(a.1.partial_cmp(&b.1).unwrap())
        });
        e
    }

    #[test]
    fn companion_matrix_roots() {
        // (s-1)(s-2)(s-3)(s^2+1): s^5 - 6 s^4 + 12 s^3 - 12 s^2 + 11 s - 6.
        let c = [-6.0, 12.0, -12.0, 11.0, -6.0];
        let mut a = [[0.0; 5]; 5];
        for j in 0..5 {
            a[0][j] = -c[j];
        }
        for i in 1..5 {
            a[i][i - 1] = 1.0;
        }
        let e = sorted(eigenvalues(&a).unwrap());
        let want = [(0.0, -1.0), (0.0, 1.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)];
        for (g, w) in e.iter().zip(want.iter()) {
            assert!(
                (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9,
                "{e:?}"
            );
        }
    }

    #[test]
    fn triangular_and_small() {
        assert_eq!(eigenvalues(&[[3.0]]).unwrap(), [(3.0, 0.0)]);
        let e = sorted(eigenvalues(&[[0.0, 1.0], [-4.0, 0.0]]).unwrap());
        assert!((e[0].1 + 2.0).abs() < 1e-15 && (e[1].1 - 2.0).abs() < 1e-15);
        let mut a = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in i..6 {
                a[i][j] = (i + 2 * j) as f64 + 1.0;
            }
        }
        let e = sorted(eigenvalues(&a).unwrap());
        for (i, v) in e.iter().enumerate() {
            assert!((v.0 - (3 * i + 1) as f64).abs() < 1e-12 && v.1 == 0.0);
        }
        assert!(eigenvalues(&[[f64::NAN]]).is_none());
    }

    proptest::proptest! {
        /// Sum and product of the eigenvalues against the trace and the determinant (by LU).
        #[test]
        fn trace_and_determinant(v in proptest::collection::vec(-3.0f64..3.0, 49)) {
            let mut a = [[0.0; 7]; 7];
            for i in 0..7 { for j in 0..7 { a[i][j] = v[7 * i + j]; } }
            let e = eigenvalues(&a).unwrap();
            let tr: f64 = (0..7).map(|i| a[i][i]).sum();
            let sum: f64 = e.iter().map(|z| z.0).sum();
            proptest::prop_assert!((tr - sum).abs() < 1e-10 * (1.0 + tr.abs()));
            let (mut pr, mut pi) = (1.0f64, 0.0f64);
            for z in e.iter() { let r = pr * z.0 - pi * z.1; pi = pr * z.1 + pi * z.0; pr = r; }
            let lu = super::super::dense::Lu::new(&a);
            let det = lu.map(|f| {
                let mut d = 1.0;
                for i in 0..7 { d *= f.diag(i); }
                d * f.sign()
            }).unwrap_or(0.0);
            proptest::prop_assert!((pr - det).abs() < 1e-8 * (1.0 + det.abs()), "{pr} {det}");
            proptest::prop_assert!(pi.abs() < 1e-8 * (1.0 + det.abs()));
        }
    }
}

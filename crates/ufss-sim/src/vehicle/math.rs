//! Small fixed-size linear algebra for the 6-DOF model (no heap in the hot path).

/// 3-vector.
pub type V3 = [f64; 3];
/// 6-vector (generalized velocity or force, Fossen 2021, eq. (2.3)).
pub type V6 = [f64; 6];
/// 6x6 matrix, row major.
pub type M6 = [[f64; 6]; 6];

/// Cross product `a x b`.
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Dot product.
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `M x`.
#[inline]
pub fn mat6_vec(m: &M6, x: &V6) -> V6 {
    let mut y = [0.0; 6];
    for (yi, row) in y.iter_mut().zip(m.iter()) {
        *yi = row.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
    }
    y
}

/// Inverse of a 6x6 matrix by Gauss-Jordan elimination with partial pivoting.
/// Returns `None` if the matrix is singular to working precision.
pub fn mat6_inv(m: &M6) -> Option<M6> {
    let mut a = *m;
    let mut inv = [[0.0; 6]; 6];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let scale = m
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |s, v| s.max(v.abs()));
    if scale == 0.0 {
        return None;
    }
    for col in 0..6 {
        let piv = (col..6)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[piv][col].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col];
        for k in 0..6 {
            a[col][k] /= d;
            inv[col][k] /= d;
        }
        for r in 0..6 {
            if r != col {
                let f = a[r][col];
                if f != 0.0 {
                    for k in 0..6 {
                        a[r][k] -= f * a[col][k];
                        inv[r][k] -= f * inv[col][k];
                    }
                }
            }
        }
    }
    Some(inv)
}

/// Solve the dense square system `A x = b` (Gaussian elimination, partial pivoting).
/// `a` is row major `n x n`. Returns `None` if singular.
pub fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..n {
            let f = a[r][col] / a[col][col];
            if f != 0.0 {
                for k in col..n {
                    a[r][k] -= f * a[col][k];
                }
                b[r] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| a[i][k] * x[k]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    Some(x)
}

/// Rotation matrix body to NED, zyx Euler angles (Fossen 2021, eq. (2.18)).
#[inline]
pub fn rzyx(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    [
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ]
}

/// `R x`.
#[inline]
pub fn mat3_vec(r: &[[f64; 3]; 3], x: V3) -> V3 {
    [dot(r[0], x), dot(r[1], x), dot(r[2], x)]
}

/// `R^T x`.
#[inline]
pub fn mat3t_vec(r: &[[f64; 3]; 3], x: V3) -> V3 {
    [
        r[0][0] * x[0] + r[1][0] * x[1] + r[2][0] * x[2],
        r[0][1] * x[0] + r[1][1] * x[1] + r[2][1] * x[2],
        r[0][2] * x[0] + r[1][2] * x[1] + r[2][2] * x[2],
    ]
}

/// Piecewise-linear interpolation in a table with ascending `xs`, held constant outside.
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    match xs.len() {
        0 => 0.0,
        1 => ys[0],
        n => {
            if x <= xs[0] {
                return ys[0];
            }
            if x >= xs[n - 1] {
                return ys[n - 1];
            }
            let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1);
            let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            ys[i - 1] + t * (ys[i] - ys[i - 1])
        }
    }
}

/// Slope of the piecewise-linear table at `x` (zero outside the table).
pub fn interp_slope(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n < 2 || x <= xs[0] || x >= xs[n - 1] {
        return 0.0;
    }
    let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1);
    (ys[i] - ys[i - 1]) / (xs[i] - xs[i - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity() {
        let mut m = [[0.0; 6]; 6];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j {
                    10.0 + i as f64
                } else {
                    0.3 * (i + 2 * j) as f64 / 7.0
                };
            }
        }
        let inv = mat6_inv(&m).expect("regular");
        for i in 0..6 {
            for j in 0..6 {
                let s: f64 = (0..6).map(|k| m[i][k] * inv[k][j]).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn rotation_is_orthonormal() {
        let r = rzyx(0.3, -0.2, 2.0);
        let x = [1.0, -2.0, 0.5];
        let y = mat3t_vec(&r, mat3_vec(&r, x));
        for k in 0..3 {
            assert!((x[k] - y[k]).abs() < 1e-14);
        }
    }
}

//! The seed paper's 5-state depth/pitch model (eq. (1)) derived from the 6-DOF vehicle:
//! `x = (x1, theta_dot, theta, h_dot, h)`, `u = delta_e`, with the paper's sparsity (non-zero
//! A11 A12 A13 A21 A32 A41 A42 A43 A44 A54 and B11 only), in the paper's units (deg, ft, s;
//! `h` is depth, down positive, so that `h_dot ~ -U theta`).
//!
//! Method: identification from a simulated manoeuvre. The full nonlinear model, with its fin
//! servos, is flown from trim under a square-wave elevator (the excitation of the paper's
//! Fig. 10); the eight free entries are fitted by output error (Levenberg-Marquardt on the
//! simulated depth, pitch and pitch rate, each normalised by its variance), starting from an
//! equation-error least-squares fit. The fin-servo lag and the heave dynamics are absorbed
//! into A11 and the depth-rate row. The result reports the fit per output,
//! `fit = 100 (1 - |y - y_hat| / |y - mean(y)|)` (Ljung 1999, the `compare` measure).
use super::actuators::Command;
use super::dynamics::{idx, Dynamics};
use super::math::solve_dense;
use super::sim::Simulator;
use super::trim::{trim_level, Trim};

use ufss_flight::units::FT;

/// The identified 5-state depth/pitch model.
#[derive(Debug, Clone)]
pub struct DepthModel {
    /// A (5 x 5), rows/columns (x1, theta_dot, theta, h_dot, h); deg, ft, s.
    pub a: [[f64; 5]; 5],
    /// B (5), elevator in deg (positive: nose-up moment).
    pub b: [f64; 5],
    /// Fit (%) of depth, pitch and pitch rate to the 6-DOF response.
    pub fit_percent: [f64; 3],
    /// The trim about which the model holds.
    pub trim: Trim,
    /// Excitation: amplitude (deg), period (s), duration (s), sample step (s).
    pub excitation: (f64, f64, f64, f64),
}

/// Simulate the 5-state model with inputs `u` (deg) held over steps of `h` s (RK4), starting
/// at zero; returns (depth ft, pitch deg, pitch rate deg/s) per sample.
pub fn simulate_depth_model(a: &[[f64; 5]; 5], b: &[f64; 5], u: &[f64], h: f64) -> Vec<[f64; 3]> {
    let f = |x: &[f64; 5], u: f64| {
        let mut d = [0.0; 5];
        for i in 0..5 {
            d[i] = (0..5).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i] * u;
        }
        d
    };
    let mut x = [0.0; 5];
    let mut out = Vec::with_capacity(u.len());
    for &uk in u {
        out.push([x[4], x[2], x[1]]);
        let k1 = f(&x, uk);
        let x2: [f64; 5] = std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
        let k2 = f(&x2, uk);
        let x3: [f64; 5] = std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]);
        let k3 = f(&x3, uk);
        let x4: [f64; 5] = std::array::from_fn(|i| x[i] + h * k3[i]);
        let k4 = f(&x4, uk);
        for i in 0..5 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    out
}

fn build(p: &[f64; 8]) -> ([[f64; 5]; 5], [f64; 5]) {
    let mut a = [[0.0; 5]; 5];
    a[0][0] = p[0];
    a[0][1] = p[1];
    a[0][2] = p[2];
    a[1][0] = 1.0;
    a[2][1] = 1.0;
    a[3][0] = p[4];
    a[3][1] = p[5];
    a[3][2] = p[6];
    a[3][3] = p[7];
    a[4][3] = 1.0;
    let mut b = [0.0; 5];
    b[0] = p[3];
    (a, b)
}

/// Fit per output (%), `100 (1 - |y - y_hat| / |y - mean(y)|)`.
pub fn fit_percent(y: &[[f64; 3]], yh: &[[f64; 3]]) -> [f64; 3] {
    std::array::from_fn(|k| {
        let n = y.len() as f64;
        let mean = y.iter().map(|r| r[k]).sum::<f64>() / n;
        let e: f64 = y.iter().zip(yh).map(|(a, b)| (a[k] - b[k]).powi(2)).sum();
        let d: f64 = y.iter().map(|a| (a[k] - mean).powi(2)).sum();
        100.0 * (1.0 - (e / d).sqrt())
    })
}

/// Derive the paper's depth/pitch model at `speed` (m/s) and `depth` (m) from a square-wave
/// elevator of `amplitude_deg` about trim, period `period_s`, flown for `duration_s` with the
/// 6-DOF model (rudder held at trim), sampled every `h` s.
pub fn depth_model(
    d: &Dynamics,
    speed: f64,
    depth: f64,
    amplitude_deg: f64,
    period_s: f64,
    duration_s: f64,
    h: f64,
) -> Result<DepthModel, String> {
    let tr = trim_level(d, speed, depth, 0.0).map_err(|e| e.to_string())?;
    let mut sim = Simulator::from_trim(d.clone(), &tr, h);
    let amp = amplitude_deg.to_radians();
    let sq = |t: f64| {
        if (t / period_s).fract() < 0.5 {
            1.0
        } else {
            -1.0
        }
    };
    let mut u = Vec::new();
    let rec = sim
        .run(duration_s, 1, |t, _| {
            let s = sq(t);
            u.push(s * amplitude_deg);
            Command::mixed(tr.rudder, tr.elevator + s * amp, 0.0, tr.inputs.rpm)
        })
        .map_err(|e| e.to_string())?;
    // Samples y_k at t_k = k h (k = 0..n-1) with the input held over [t_k, t_k+1).
    let n = u.len();
    let y: Vec<[f64; 3]> = rec.rows[..n]
        .iter()
        .map(|r| {
            // A record row starts with the state, in `idx` order.
            [
                (r[idx::DEPTH] - tr.x[idx::DEPTH]) / FT,
                (r[idx::PITCH] - tr.x[idx::PITCH]).to_degrees(),
                r[idx::Q].to_degrees(),
            ]
        })
        .collect();
    // Equation error: theta''' and h'' by central differences.
    let th: Vec<f64> = y.iter().map(|r| r[1]).collect();
    let q: Vec<f64> = y.iter().map(|r| r[2]).collect();
    let z: Vec<f64> = y.iter().map(|r| r[0]).collect();
    let dq = |v: &[f64], i: usize| (v[i + 1] - v[i - 1]) / (2.0 * h);
    let mut ata = vec![vec![0.0; 8]; 8];
    let mut atb = vec![0.0; 8];
    for i in 2..n - 2 {
        let qd = dq(&q, i);
        let qdd = (q[i + 1] - 2.0 * q[i] + q[i - 1]) / (h * h);
        let zd = dq(&z, i);
        let zdd = (z[i + 1] - 2.0 * z[i] + z[i - 1]) / (h * h);
        // x1 row: qdd = A11 qd + A12 q + A13 th + B11 u (u lagged one sample for the servo).
        let r1 = [qd, q[i], th[i], u[i - 1], 0.0, 0.0, 0.0, 0.0];
        let r2 = [0.0, 0.0, 0.0, 0.0, qd, q[i], th[i], zd];
        for (row, rhs) in [(r1, qdd), (r2, zdd)] {
            for a in 0..8 {
                atb[a] += row[a] * rhs;
                for b in 0..8 {
                    ata[a][b] += row[a] * row[b];
                }
            }
        }
    }
    let equation_error: Option<[f64; 8]> =
        solve_dense(ata, atb).map(|v| std::array::from_fn(|i| v[i]));
    // Output error, Levenberg-Marquardt.
    let scale: [f64; 3] = std::array::from_fn(|k| {
        let m = y.iter().map(|r| r[k]).sum::<f64>() / n as f64;
        (y.iter().map(|r| (r[k] - m).powi(2)).sum::<f64>() / n as f64)
            .sqrt()
            .max(1e-12)
    });
    let resid = |p: &[f64; 8]| -> Vec<f64> {
        let (a, b) = build(p);
        let yh = simulate_depth_model(&a, &b, &u, h);
        let mut r = Vec::with_capacity(3 * n);
        for (yy, hh) in y.iter().zip(&yh) {
            for k in 0..3 {
                let e = (yy[k] - hh[k]) / scale[k];
                r.push(if e.is_finite() { e } else { 1e6 });
            }
        }
        r
    };
    let finite_fit = |p: &[f64; 8]| {
        let (a, b) = build(p);
        let yh = simulate_depth_model(&a, &b, &u, h);
        let f = fit_percent(&y, &yh);
        f.iter().all(|v| v.is_finite()).then_some(f)
    };
    // Starts: the equation-error fit, and when its output-error refinement is not finite
    // (an unstable start whose simulation overflows has a zero Jacobian, so Levenberg-Marquardt
    // cannot leave it: REMUS 100 at most speeds), the exact reduction of the central-difference
    // depth plane (`ident::reduce::depth_plane_to_paper`, the paper's pattern entries).
    let mut best = None;
    if let Some(p0) = equation_error {
        let p = levenberg_marquardt(p0, &resid);
        if let Some(f) = finite_fit(&p) {
            best = Some((p, f));
        }
    }
    if best.is_none() {
        let p0 = linear_start(d, &tr);
        let p = levenberg_marquardt(p0, &resid);
        if let Some(f) = finite_fit(&p) {
            best = Some((p, f));
        }
    }
    let Some((p, fit)) = best else {
        return Err(format!(
            "no finite 5-state depth/pitch fit at {speed} m/s, {depth} m: the model simulated \
             from both the equation-error and the linearized start overflows (try another \
             --amplitude or --period)"
        ));
    };
    let (a, b) = build(&p);
    Ok(DepthModel {
        a,
        b,
        fit_percent: fit,
        trim: tr,
        excitation: (amplitude_deg, period_s, duration_s, h),
    })
}

/// The paper's pattern entries of the exact reduction of the linearized depth plane
/// (`ident::reduce::depth_plane_to_paper`): A11 A12 A13 B11 A41 (0) A42 A43 A44.
fn linear_start(d: &Dynamics, tr: &Trim) -> [f64; 8] {
    let p = super::trim::linearize(d, &tr.x, &tr.inputs).depth_plane();
    let (a, b) = crate::ident::reduce::depth_plane_to_paper(&p.a, &p.b);
    [
        a[0][0], a[0][1], a[0][2], b[0], a[3][0], a[3][1], a[3][2], a[3][3],
    ]
}

/// Levenberg-Marquardt on the residuals `resid` from `p` (central-difference Jacobian, at most
/// 60 iterations, stops when the relative cost decrease is below 1e-10).
fn levenberg_marquardt(mut p: [f64; 8], resid: &dyn Fn(&[f64; 8]) -> Vec<f64>) -> [f64; 8] {
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut r = resid(&p);
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    for _ in 0..60 {
        let mut jac = vec![vec![0.0; 8]; r.len()];
        for j in 0..8 {
            let hj = 1e-6 * p[j].abs().max(1e-3);
            let mut pp = p;
            let mut pm = p;
            pp[j] += hj;
            pm[j] -= hj;
            let rp = resid(&pp);
            let rm = resid(&pm);
            for i in 0..r.len() {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * hj);
            }
        }
        let mut jtj = vec![vec![0.0; 8]; 8];
        let mut jtr = vec![0.0; 8];
        for (row, ri) in jac.iter().zip(&r) {
            for a in 0..8 {
                jtr[a] -= row[a] * ri;
                for b in 0..8 {
                    jtj[a][b] += row[a] * row[b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..12 {
            let mut m = jtj.clone();
            for k in 0..8 {
                m[k][k] *= 1.0 + lambda;
                m[k][k] += 1e-12;
            }
            let Some(dp) = solve_dense(m, jtr.clone()) else {
                lambda *= 10.0;
                continue;
            };
            let pn: [f64; 8] = std::array::from_fn(|i| p[i] + dp[i]);
            let rn = resid(&pn);
            let cn = cost(&rn);
            if cn < c {
                let rel = (c - cn) / c.max(1e-300);
                p = pn;
                r = rn;
                c = cn;
                lambda = (lambda / 3.0).max(1e-9);
                improved = rel > 1e-10;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    p
}

//! Trim for steady level flight and numerical linearization about it.
use super::dynamics::{idx, Dynamics, Inputs, State, NX};
use super::math::solve_dense;

/// Number of inputs of the linear model: four fins (rad) and shaft speed (rpm).
pub const NU: usize = 5;
/// Input names of the linear model.
pub const INPUT_NAMES: [&str; NU] = [
    "upper_rudder",
    "lower_rudder",
    "port_elevator",
    "starboard_elevator",
    "rpm",
];

/// A trimmed equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    /// Equilibrium state (north = east = 0).
    pub x: State,
    /// Equilibrium inputs (rudder pair equal, elevator pair equal, no differential).
    pub inputs: Inputs,
    /// Rudder (rad), elevator (rad).
    pub rudder: f64,
    /// Elevator (rad).
    pub elevator: f64,
    /// Through-water speed (m/s).
    pub speed: f64,
    /// Angle of attack (rad).
    pub alpha: f64,
    /// Largest |x_dot| over all states but north and east (SI units).
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Why a trim failed.
#[derive(Debug, Clone, PartialEq)]
pub struct TrimError(pub String);

impl std::fmt::Display for TrimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for TrimError {}

fn unpack(y: &[f64; 8], depth: f64, heading: f64) -> (State, Inputs) {
    let mut x = [0.0; NX];
    x[idx::DEPTH] = depth;
    x[idx::ROLL] = y[3];
    x[idx::PITCH] = y[4];
    x[idx::YAW] = heading;
    x[idx::U] = y[0];
    x[idx::V] = y[1];
    x[idx::W] = y[2];
    let inp = Inputs {
        fins: Inputs::mix(y[5], y[6], 0.0),
        rpm: y[7],
    };
    (x, inp)
}

fn residual(d: &Dynamics, y: &[f64; 8], depth: f64, heading: f64, speed: f64) -> [f64; 8] {
    let (x, inp) = unpack(y, depth, heading);
    let f = d.derivative(0.0, &x, &inp);
    [
        f[idx::U],
        f[idx::V],
        f[idx::W],
        f[idx::P],
        f[idx::Q],
        f[idx::R],
        f[idx::DEPTH],
        (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt() - speed,
    ]
}

/// Trim for straight, level flight at through-water `speed` (m/s) and `depth` (m) with the
/// model's ballast and trim mass: solves `nu_dot = 0`, `z_dot = 0`, `|v| = speed` for
/// (u, v, w, phi, theta, rudder, elevator, rpm) by Newton's method with central-difference
/// Jacobians and a backtracking line search (Fossen 2021, Section 7.6 for the problem).
/// Still water is assumed (the current does not enter the trim).
pub fn trim_level(d: &Dynamics, speed: f64, depth: f64, heading: f64) -> Result<Trim, TrimError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(TrimError(format!(
            "speed must be positive; got {speed} m/s"
        )));
    }
    let max_rpm = d.params().file.propeller.max_rpm;
    // Initial rpm: thrust = drag guess from the axial drag coefficient.
    let mut y = [speed, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3 * max_rpm];
    // Scan rpm for the best starting point (surge balance).
    let mut best = (f64::INFINITY, y[7]);
    for k in 1..=40 {
        let rpm = max_rpm * 1.5 * k as f64 / 40.0;
        let mut yy = y;
        yy[7] = rpm;
        let r = residual(d, &yy, depth, heading, speed)[0].abs();
        if r < best.0 {
            best = (r, rpm);
        }
    }
    y[7] = best.1;
    let scale = [speed, speed, speed, 1.0, 1.0, 1.0, 1.0, max_rpm];
    let norm = |r: &[f64; 8]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut r = residual(d, &y, depth, heading, speed);
    let mut it = 0;
    while norm(&r) > 1e-13 && it < 100 {
        it += 1;
        let mut jac = vec![vec![0.0; 8]; 8];
        for j in 0..8 {
            let h = 1e-6 * scale[j];
            let mut yp = y;
            let mut ym = y;
            yp[j] += h;
            ym[j] -= h;
            let rp = residual(d, &yp, depth, heading, speed);
            let rm = residual(d, &ym, depth, heading, speed);
            for i in 0..8 {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let Some(dy) = solve_dense(jac, r.iter().map(|v| -v).collect()) else {
            return Err(TrimError("trim Jacobian is singular".into()));
        };
        let n0 = norm(&r);
        let mut lam = 1.0;
        loop {
            let mut yn = y;
            for j in 0..8 {
                yn[j] += lam * dy[j];
            }
            let rn = residual(d, &yn, depth, heading, speed);
            if norm(&rn) < n0 || lam < 1e-4 {
                y = yn;
                r = rn;
                break;
            }
            lam *= 0.5;
        }
        if lam < 1e-4 && norm(&r) >= n0 {
            break;
        }
    }
    let (x, inputs) = unpack(&y, depth, heading);
    let f = d.derivative(0.0, &x, &inputs);
    let res = f[2..].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if res.is_nan() || res > 1e-9 {
        return Err(TrimError(format!(
            "no level-flight trim found at {speed:.3} m/s, {depth:.1} m (residual {res:.3e} after {it} iterations); the speed may be beyond what the propeller ({max_rpm:.0} rpm) and fins can hold"
        )));
    }
    let lim = d.params().fins[2].max_deflection;
    if y[6].abs() > lim || y[5].abs() > d.params().fins[0].max_deflection {
        return Err(TrimError(format!(
            "trim needs rudder {:.1} deg, elevator {:.1} deg, beyond the fin limit {:.1} deg",
            y[5].to_degrees(),
            y[6].to_degrees(),
            lim.to_degrees()
        )));
    }
    if y[7] > max_rpm || y[7] < 0.0 {
        return Err(TrimError(format!(
            "trim needs {:.0} rpm, outside 0..{max_rpm:.0} rpm",
            y[7]
        )));
    }
    Ok(Trim {
        x,
        inputs,
        rudder: y[5],
        elevator: y[6],
        speed,
        alpha: y[2].atan2(y[0]),
        residual: res,
        iterations: it,
    })
}

/// A linear model `x_dot = A x + B u` about a trim (row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Linear {
    /// 12 x 12.
    pub a: Vec<Vec<f64>>,
    /// 12 x 5 (inputs in [`INPUT_NAMES`] order).
    pub b: Vec<Vec<f64>>,
}

/// Central-difference linearization of the 12-state model about `(x0, u0)`, with a step
/// per state `h_i = eps^(1/3) max(|x_i|, s_i)` (s_i = 1 in SI units; 1 rpm for the shaft),
/// the optimal step for central differences (Nocedal & Wright 2006, eq. (8.9)).
pub fn linearize(d: &Dynamics, x0: &State, u0: &Inputs) -> Linear {
    let eps3 = f64::EPSILON.powf(1.0 / 3.0);
    let mut a = vec![vec![0.0; NX]; NX];
    for j in 0..NX {
        let h = eps3 * x0[j].abs().max(1.0);
        let mut xp = *x0;
        let mut xm = *x0;
        xp[j] += h;
        xm[j] -= h;
        let fp = d.derivative(0.0, &xp, u0);
        let fm = d.derivative(0.0, &xm, u0);
        for i in 0..NX {
            a[i][j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut b = vec![vec![0.0; NU]; NX];
    for j in 0..NU {
        let mut up = *u0;
        let mut um = *u0;
        let h = if j < 4 {
            eps3 * u0.fins[j].abs().max(1.0)
        } else {
            eps3 * u0.rpm.abs().max(1.0)
        };
        if j < 4 {
            up.fins[j] += h;
            um.fins[j] -= h;
        } else {
            up.rpm += h;
            um.rpm -= h;
        }
        let fp = d.derivative(0.0, x0, &up);
        let fm = d.derivative(0.0, x0, &um);
        for i in 0..NX {
            b[i][j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    Linear { a, b }
}

/// A reduced linear model: chosen states and one combined input.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneModel {
    /// State names.
    pub states: Vec<&'static str>,
    /// Input name.
    pub input: &'static str,
    /// A (n x n).
    pub a: Vec<Vec<f64>>,
    /// B (n x 1).
    pub b: Vec<f64>,
}

impl Linear {
    fn plane(
        &self,
        idx: &[usize],
        names: Vec<&'static str>,
        cols: &[usize],
        input: &'static str,
    ) -> PlaneModel {
        let a = idx
            .iter()
            .map(|&i| idx.iter().map(|&j| self.a[i][j]).collect())
            .collect();
        let b = idx
            .iter()
            .map(|&i| cols.iter().map(|&c| self.b[i][c]).sum())
            .collect();
        PlaneModel {
            states: names,
            input,
            a,
            b,
        }
    }

    /// Depth-plane model: states (w, q, depth, pitch), input elevator (both elevators).
    pub fn depth_plane(&self) -> PlaneModel {
        self.plane(
            &[8, 10, 2, 4],
            vec!["w", "q", "depth", "pitch"],
            &[2, 3],
            "elevator",
        )
    }

    /// Heading-plane model: states (v, p, r, roll, yaw), input rudder (both rudders).
    pub fn heading_plane(&self) -> PlaneModel {
        self.plane(
            &[7, 9, 11, 3, 5],
            vec!["v", "p", "r", "roll", "yaw"],
            &[0, 1],
            "rudder",
        )
    }
}

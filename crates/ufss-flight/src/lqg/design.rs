//! The LQG design at one model: zero-order hold at the CCS period, the integral-of-error
//! state, Bryson's-rule weights, the discrete LQ gain (verified DARE, [`crate::riccati::dlqr`])
//! and the steady-state Kalman gain of the current (measurement-updated) estimator.
//!
//! The loop this designs, at the CCS period `h` (seed paper, Fig. 7, with the estimate of the
//! plant state from the model at the current parameters):
//!
//! ```text
//! plant:      x[k+1] = Phi x[k] + Gamma u[k] + w[k],      y[k] = H x[k] + v[k]
//! estimator:  xh[k]  = xb[k] + L (y[k] - H xb[k]),        xb[k+1] = Phi xh[k] + Gamma u[k]
//! integral:   xi[k+1] = xi[k] + h y_j[k]                 (y_j: the measurement of state i)
//! control:    u[k]   = -K [xh[k]; xi[k]]
//! ```
//!
//! With the estimator's model equal to the plant the closed loop's eigenvalues are those of
//! the LQ loop `Phi_a - Gamma_a K` (with the integral) and of the estimator error
//! `Phi (I - L H)` (the separation principle), whatever K and L are; the certification of a
//! schedule checks both. The integral accumulates the *measured* regulated state: the
//! estimate of it carries the bias of an unmodelled constant disturbance (the buoyancy offset
//! the integral is there for), and integrating it would leave that bias as a standing error
//! (`tests/lqg.rs` shows both).

use super::super::linalg::{phi_psi, LinalgError};
use crate::riccati::dense::Rect;
use crate::riccati::{
    dare, dare_gain, dlqr, dlqr_gain, eigenvalues, Complex, Options, RiccatiError,
};

use crate::Real;
use num_traits::Float;

/// Why a design refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DesignError {
    /// The matrix exponential of the discretization failed.
    Discretization(LinalgError),
    /// The augmented size is not the plant's plus one (`NA = N + 1`).
    AugmentedSize {
        /// N + 1.
        expected: usize,
        /// NA.
        found: usize,
    },
    /// The integrated state's index is not a state.
    IntegralState {
        /// The index given.
        index: usize,
        /// The number of states.
        states: usize,
    },
    /// A Bryson limit (or a noise variance) is NaN, negative, or zero where it must be positive.
    Weight {
        /// The index of the entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The period is not finite and positive.
    Period,
    /// The regulator's DARE refused (e.g. `(Phi_a, Gamma_a)` not stabilizable).
    Regulator(RiccatiError),
    /// The estimator's DARE refused (e.g. `(H, Phi)` not detectable).
    Estimator(RiccatiError),
    /// The innovation covariance `H P H' + R` is singular.
    Estimate,
}

impl core::fmt::Display for DesignError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DesignError::Discretization(e) => write!(f, "discretization: {e}"),
            DesignError::AugmentedSize { expected, found } => write!(
                f,
                "augmented size {found}, expected {expected} (the plant's states plus one)"
            ),
            DesignError::IntegralState { index, states } => write!(
                f,
                "integral of state {index} asked for; the model has states 0 to {}",
                states.saturating_sub(1)
            ),
            DesignError::Weight { index, value } => write!(
                f,
                "entry {index} is {value}; a Bryson limit must be positive (or infinite: no \
                 weight), a noise variance finite and non-negative (measurement: positive)"
            ),
            DesignError::Period => write!(f, "the period must be finite and positive"),
            DesignError::Regulator(e) => write!(f, "LQ regulator: {e}"),
            DesignError::Estimator(e) => write!(f, "Kalman estimator: {e}"),
            DesignError::Estimate => write!(
                f,
                "Kalman estimator: the innovation covariance H P H' + R is singular"
            ),
        }
    }
}

/// A continuous linear plant `x' = A x + B u`, `y = H x`, in the model file's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant<T, const N: usize, const M: usize, const Z: usize> {
    /// A, N x N.
    pub a: Rect<T, N, N>,
    /// B, N x M.
    pub b: Rect<T, N, M>,
    /// H, Z x N.
    pub h: Rect<T, Z, N>,
}

/// What to design: period, integral action, weights and noise levels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec<T, const N: usize, const NA: usize, const M: usize, const Z: usize> {
    /// The CCS period h (s).
    pub period: T,
    /// The state whose integral is the extra state (`None`: no integral action; the slot is
    /// then a decoupled state with zero gain).
    pub integral: Option<usize>,
    /// LQ state weight on the augmented state (NA x NA), e.g. from [`bryson`].
    pub q: Rect<T, NA, NA>,
    /// LQ input weight (M x M), positive definite.
    pub r: Rect<T, M, M>,
    /// Variance of the piecewise-constant process noise entering the derivative of each state
    /// (the model file's `process_noise`, squared; 0: none). Its discrete covariance is
    /// `Psi diag(var) Psi'` (seed paper eq. (3d) with Gamma's columns unit vectors).
    pub process_var: [T; N],
    /// Variance of each measurement's noise (positive).
    pub measurement_var: [T; Z],
}

/// The gains of one design: `u = -K [xh; xi]`, `xh = xb + L (y - H xb)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<T, const M: usize, const NA: usize, const N: usize, const Z: usize> {
    /// The LQ gain on the augmented state (M x NA; the last column is the integral gain).
    pub k: Rect<T, M, NA>,
    /// The current estimator's steady-state Kalman gain (N x Z).
    pub l: Rect<T, N, Z>,
}

/// One verified design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design<T, const N: usize, const NA: usize, const M: usize, const Z: usize> {
    /// The gains.
    pub gains: Gains<T, M, NA, N, Z>,
    /// The augmented discrete plant `Phi_a` (NA x NA).
    pub phi_a: Rect<T, NA, NA>,
    /// The augmented discrete input matrix `Gamma_a` (NA x M).
    pub gamma_a: Rect<T, NA, M>,
    /// The eigenvalues of the LQ loop `Phi_a - Gamma_a K`.
    pub regulator_poles: [Complex<T>; NA],
    /// The eigenvalues of the estimator error `Phi (I - L H)`.
    pub estimator_poles: [Complex<T>; N],
}

/// Zero-order-hold discretization at period `h`: `Phi = exp(A h)`,
/// `Gamma = int_0^h exp(A s) ds B` (Van Loan 1978, Theorem 1; Higham 2005, Alg. 2.3, through
/// [`phi_psi`]). Also returns `Psi = int_0^h exp(A s) ds`.
#[allow(clippy::type_complexity)]
pub fn zoh<T: Real, const N: usize, const M: usize>(
    a: &Rect<T, N, N>,
    b: &Rect<T, N, M>,
    h: T,
) -> Result<(Rect<T, N, N>, Rect<T, N, M>, Rect<T, N, N>), DesignError> {
    if !(h.is_finite() && h > T::zero()) {
        return Err(DesignError::Period);
    }
    let (phi, psi) = phi_psi(a, h).map_err(DesignError::Discretization)?;
    Ok((phi, mul(&psi, b), psi))
}

/// The plant augmented with the integral of state `i`, forward Euler at the period as the
/// flight code accumulates it: `xi[k+1] = xi[k] + h x_i[k]`. With `i = None` the extra state
/// is decoupled (`xi[k+1] = 0`).
#[allow(clippy::type_complexity)]
pub fn augment_integral<T: Real, const N: usize, const NA: usize, const M: usize>(
    phi: &Rect<T, N, N>,
    gamma: &Rect<T, N, M>,
    i: Option<usize>,
    h: T,
) -> Result<(Rect<T, NA, NA>, Rect<T, NA, M>), DesignError> {
    if NA != N + 1 {
        return Err(DesignError::AugmentedSize {
            expected: N + 1,
            found: NA,
        });
    }
    if let Some(index) = i.filter(|&i| i >= N) {
        return Err(DesignError::IntegralState { index, states: N });
    }
    let mut pa = [[T::zero(); NA]; NA];
    let mut ga = [[T::zero(); M]; NA];
    for r in 0..N {
        pa[r][..N].copy_from_slice(&phi[r]);
        ga[r] = gamma[r];
    }
    if let Some(i) = i {
        pa[N][i] = h;
        pa[N][N] = T::one();
    }
    Ok((pa, ga))
}

/// Bryson's rule (Bryson & Ho 1975, section 5.4): the diagonal weight `1 / max_i^2` for the
/// largest acceptable value of each entry; an infinite limit gives weight 0 (not penalized).
pub fn bryson<T: Real, const N: usize>(max: &[T; N]) -> Result<Rect<T, N, N>, DesignError> {
    let mut q = [[T::zero(); N]; N];
    for (i, &m) in max.iter().enumerate() {
        if m.is_nan() || m <= T::zero() {
            return Err(DesignError::Weight {
                index: i,
                value: m.wide(),
            });
        }
        if m.is_finite() {
            q[i][i] = T::one() / (m * m);
        }
    }
    Ok(q)
}

/// The steady-state gain of the current (measurement-updated) Kalman estimator for
/// `x[k+1] = Phi x[k] + w[k]`, `y = H x + v`, `cov w = Qd`, `cov v = diag(rv)`: the a-priori
/// covariance P is the stabilizing solution of the filter DARE (the dual of the regulator's:
/// `dare(Phi', H', Qd, R)`), and `L = P H' (H P H' + R)^-1` (Franklin, Powell & Workman 1998,
/// section 8.3). Returns L and the eigenvalues of the error dynamics `Phi (I - L H)`.
#[allow(clippy::type_complexity)]
pub fn kalman<T: Real, const N: usize, const Z: usize>(
    phi: &Rect<T, N, N>,
    h: &Rect<T, Z, N>,
    qd: &Rect<T, N, N>,
    rv: &[T; Z],
    opts: &Options,
) -> Result<(Rect<T, N, Z>, [Complex<T>; N]), DesignError> {
    let (r, phit, ht) = filter_problem(phi, h, rv)?;
    let sol = dare(&phit, &ht, qd, &r, opts).map_err(DesignError::Estimator)?;
    let l = filter_gain(h, &ht, &r, &sol.x)?;
    // The filter DARE's closed loop is `Phi' - H' K'` with `K' = Phi P H' S^-1 = Phi L`: its
    // transpose is `Phi (I - L H)`, the estimator error, so its verified eigenvalues are the
    // estimator's poles.
    Ok((l, sol.closed_loop))
}

/// [`kalman`] for the gain alone: the filter DARE by [`crate::riccati::dare_gain`] (the same
/// checks, the estimator's poles not computed).
pub fn kalman_gain<T: Real, const N: usize, const Z: usize>(
    phi: &Rect<T, N, N>,
    h: &Rect<T, Z, N>,
    qd: &Rect<T, N, N>,
    rv: &[T; Z],
    opts: &Options,
) -> Result<Rect<T, N, Z>, DesignError> {
    let (r, phit, ht) = filter_problem(phi, h, rv)?;
    let sol = dare_gain(&phit, &ht, qd, &r, opts).map_err(DesignError::Estimator)?;
    filter_gain(h, &ht, &r, &sol.x)
}

/// The filter DARE's data: `R = diag(rv)`, `Phi'`, `H'`.
#[allow(clippy::type_complexity)]
fn filter_problem<T: Real, const N: usize, const Z: usize>(
    phi: &Rect<T, N, N>,
    h: &Rect<T, Z, N>,
    rv: &[T; Z],
) -> Result<(Rect<T, Z, Z>, Rect<T, N, N>, Rect<T, N, Z>), DesignError> {
    for (index, &v) in rv.iter().enumerate() {
        if !(v.is_finite() && v > T::zero()) {
            return Err(DesignError::Weight {
                index,
                value: v.wide(),
            });
        }
    }
    let mut r = [[T::zero(); Z]; Z];
    for i in 0..Z {
        r[i][i] = rv[i];
    }
    Ok((r, transpose(phi), transpose(h)))
}

/// `L = P H' (H P H' + R)^-1`.
fn filter_gain<T: Real, const N: usize, const Z: usize>(
    h: &Rect<T, Z, N>,
    ht: &Rect<T, N, Z>,
    r: &Rect<T, Z, Z>,
    p: &Rect<T, N, N>,
) -> Result<Rect<T, N, Z>, DesignError> {
    let pht = mul(p, ht); // N x Z
    let mut s = mul(h, &pht); // Z x Z
    for i in 0..Z {
        s[i][i] = s[i][i] + r[i][i];
    }
    let sinv = inverse(&s).ok_or(DesignError::Estimate)?;
    Ok(mul(&pht, &sinv))
}

/// The estimator error dynamics `Phi (I - L H)`.
pub fn estimator_error<T: Real, const N: usize, const Z: usize>(
    phi: &Rect<T, N, N>,
    h: &Rect<T, Z, N>,
    l: &Rect<T, N, Z>,
) -> Rect<T, N, N> {
    let mut ilh = mul(l, h);
    for (i, row) in ilh.iter_mut().enumerate() {
        for v in row.iter_mut() {
            *v = -*v;
        }
        row[i] = row[i] + T::one();
    }
    mul(phi, &ilh)
}

/// The LQ loop `Phi_a - Gamma_a K`.
pub fn regulator_loop<T: Real, const NA: usize, const M: usize>(
    phi_a: &Rect<T, NA, NA>,
    gamma_a: &Rect<T, NA, M>,
    k: &Rect<T, M, NA>,
) -> Rect<T, NA, NA> {
    let gk = mul(gamma_a, k);
    let mut c = *phi_a;
    for i in 0..NA {
        for j in 0..NA {
            c[i][j] = c[i][j] - gk[i][j];
        }
    }
    c
}

/// The spectral radius of `a` in f64 (`None` when the QR iteration does not converge or `a` is
/// not finite).
pub fn spectral_radius<T: Real, const N: usize>(a: &Rect<T, N, N>) -> Option<f64> {
    let ev = eigenvalues(a)?;
    Some(ev.iter().fold(0.0f64, |m, &(re, im)| {
        m.max(Float::hypot(re.wide(), im.wide()))
    }))
}

/// The whole design at one plant: ZOH at `spec.period`, the integral augmentation, the
/// verified discrete LQ gain on the augmented plant (`u = -K [x; xi]`) and the steady-state
/// Kalman gain of the current estimator with the discretized process noise
/// `Qd = Psi diag(process_var) Psi'`.
pub fn design<T: Real, const N: usize, const NA: usize, const M: usize, const Z: usize>(
    plant: &Plant<T, N, M, Z>,
    spec: &Spec<T, N, NA, M, Z>,
    opts: &Options,
) -> Result<Design<T, N, NA, M, Z>, DesignError> {
    let (phi, gamma, psi) = zoh(&plant.a, &plant.b, spec.period)?;
    let (phi_a, gamma_a) =
        augment_integral::<T, N, NA, M>(&phi, &gamma, spec.integral, spec.period)?;
    let reg = dlqr(&phi_a, &gamma_a, &spec.q, &spec.r, opts).map_err(DesignError::Regulator)?;
    let qd = process_covariance(&psi, &spec.process_var)?;
    let (l, estimator_poles) = kalman(&phi, &plant.h, &qd, &spec.measurement_var, opts)?;
    Ok(Design {
        gains: Gains { k: reg.k, l },
        phi_a,
        gamma_a,
        regulator_poles: reg.closed_loop,
        estimator_poles,
    })
}

/// The designs of a gain grid: one [`Spec`], many plants. Each call gives the gains that
/// [`design`] gives at that plant, verified by the same checks ([`crate::riccati::dlqr_gain`],
/// [`kalman_gain`]: the closed loops' spectra are not reported; the schedule's certification
/// computes them at every grid point anyway). Consecutive plants with the same `A` and `H`
/// (a grid's axes over entries of `B`) share the discretization `Phi`, `Psi` and the Kalman
/// gain, which do not depend on `B`: only `Gamma = Psi B` and the regulator are redone.
#[derive(Clone, Debug)]
pub struct Designer<T, const N: usize, const NA: usize, const M: usize, const Z: usize> {
    spec: Spec<T, N, NA, M, Z>,
    opts: Options,
    last: Option<Estimation<T, N, Z>>,
}

/// What depends on `A` and `H` alone.
#[derive(Clone, Copy, Debug)]
struct Estimation<T, const N: usize, const Z: usize> {
    a: Rect<T, N, N>,
    h: Rect<T, Z, N>,
    phi: Rect<T, N, N>,
    psi: Rect<T, N, N>,
    /// The Kalman gain, once designed.
    l: Option<Rect<T, N, Z>>,
}

impl<T: Real, const N: usize, const NA: usize, const M: usize, const Z: usize>
    Designer<T, N, NA, M, Z>
{
    /// A designer for `spec` with the solvers' `opts`.
    pub fn new(spec: Spec<T, N, NA, M, Z>, opts: Options) -> Self {
        Self {
            spec,
            opts,
            last: None,
        }
    }

    /// The gains at `plant` (see [`Designer`]); the errors are those of [`design`], in its
    /// order (discretization, regulator, estimator).
    pub fn gains(
        &mut self,
        plant: &Plant<T, N, M, Z>,
    ) -> Result<Gains<T, M, NA, N, Z>, DesignError> {
        let s = self.spec;
        let mut est = match self.last {
            Some(e) if e.a == plant.a && e.h == plant.h => e,
            _ => {
                self.last = None;
                let (phi, _, psi) = zoh(&plant.a, &plant.b, s.period)?;
                Estimation {
                    a: plant.a,
                    h: plant.h,
                    phi,
                    psi,
                    l: None,
                }
            }
        };
        let gamma = mul(&est.psi, &plant.b);
        let (phi_a, gamma_a) =
            augment_integral::<T, N, NA, M>(&est.phi, &gamma, s.integral, s.period)?;
        let reg =
            dlqr_gain(&phi_a, &gamma_a, &s.q, &s.r, &self.opts).map_err(DesignError::Regulator)?;
        let l = match est.l {
            Some(l) => l,
            None => {
                let qd = process_covariance(&est.psi, &s.process_var)?;
                kalman_gain(&est.phi, &plant.h, &qd, &s.measurement_var, &self.opts)?
            }
        };
        est.l = Some(l);
        self.last = Some(est);
        Ok(Gains { k: reg.k, l })
    }
}

/// `Psi diag(var) Psi'`, symmetrized (the discrete covariance of piecewise-constant noise
/// entering the state derivatives, seed paper eq. (3d)).
pub fn process_covariance<T: Real, const N: usize>(
    psi: &Rect<T, N, N>,
    var: &[T; N],
) -> Result<Rect<T, N, N>, DesignError> {
    for (index, &v) in var.iter().enumerate() {
        if !(v.is_finite() && v >= T::zero()) {
            return Err(DesignError::Weight {
                index,
                value: v.wide(),
            });
        }
    }
    let mut q = [[T::zero(); N]; N];
    for i in 0..N {
        for j in i..N {
            let mut s = T::zero();
            for k in 0..N {
                s = s + psi[i][k] * var[k] * psi[j][k];
            }
            q[i][j] = s;
            q[j][i] = s;
        }
    }
    Ok(q)
}

fn mul<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &Rect<T, R, K>,
    b: &Rect<T, K, C>,
) -> Rect<T, R, C> {
    crate::riccati::dense::mul(a, b)
}

fn transpose<T: Real, const R: usize, const C: usize>(a: &Rect<T, R, C>) -> Rect<T, C, R> {
    crate::riccati::dense::transpose(a)
}

/// The inverse of a small matrix by LU with partial pivoting (`None` when singular).
fn inverse<T: Real, const N: usize>(a: &Rect<T, N, N>) -> Option<Rect<T, N, N>> {
    let lu = crate::riccati::dense::Lu::new(a)?;
    Some(lu.solve(&crate::riccati::dense::identity::<T, N>()))
}

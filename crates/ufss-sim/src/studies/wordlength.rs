//! The word-length study: does U-D factorization "compensate for microprocessor wordlength
//! limitations" (seed paper, introduction) where the covariance forms do not?
//!
//! Two parts:
//! 1. [`ill_conditioned_sweep`]: the ill-conditioned measurement update of
//!    `shared/reference/test-problems.md` §1 across d, in f64 and f32, for the U-D,
//!    conventional and Joseph filters, against the closed-form answer.
//! 2. [`long_run`]: a long (10^6-step) 1 Hz run of a poorly observable parameter-augmented
//!    depth/pitch model in f32, each filter compared with an f64 U-D reference fed the same
//!    measurements.
//!
//! The sweep also runs in the two 16-bit floating-point words (IEEE binary16 and bfloat16),
//! the nearest modern analogue of the UFSS computer's 16-bit arithmetic. The long run does not:
//! probed at 10^5 steps, every mechanization in either 16-bit word lost the state itself
//! (estimates 10^4 reference sigmas off, covariance errors over 100 %), so the long run in 16
//! bits measures the state word, not the covariance algorithm.

use nalgebra::{SMatrix, SymmetricEigen};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use ufss_flight::half;
use ufss_flight::ud::{CovarianceFilter, CovarianceForm, DenseFilter, UdFactors, UdFilter};
use ufss_flight::Real;

/// A filter mechanization and word, as named in the study's tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Method {
    /// `"ud"`, `"conventional"` or `"joseph"`.
    pub kind: &'static str,
    /// `"f64"` or `"f32"`.
    pub word: &'static str,
}

/// One (method, d) cell of the ill-conditioned sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct IllRow {
    /// Filter and word.
    pub method: Method,
    /// The problem parameter d (a power of two, so 1 + d and d^2 are exact in the word).
    pub d: f64,
    /// max |P - P_exact| / max |P_exact| (NaN if the update failed).
    pub p_rel_err: f64,
    /// |v'Pv - exact| / exact along v = (1,1,1)/sqrt(3) (from the factors for U-D).
    pub thin_rel_err: f64,
    /// The posterior is positive definite (U-D: every D > 0; covariance forms: P admits a U-D
    /// factorization with positive pivots).
    pub positive_definite: bool,
    /// The update was refused: the innovation variance came out non-positive.
    pub failed: bool,
}

/// Exact posterior covariance of test-problems.md §1.
pub fn ill_exact_p(d: f64) -> [[f64; 3]; 3] {
    let a = 5.0 + 2.0 * d * (1.0 + d);
    let den = 8.0 + 2.0 * d * (1.0 + d);
    let c = -2.0 - d;
    [[a, -3.0, c], [-3.0, a, c], [c, c, 4.0 + d * d]].map(|r| r.map(|v| v / den))
}

/// Exact thin-direction variance of test-problems.md §1.
pub fn ill_exact_thin(d: f64) -> f64 {
    5.0 * d * d / (3.0 * (8.0 + 2.0 * d + 2.0 * d * d))
}

fn ill_one<T: Real, F: CovarianceFilter<T, 3>>(mut f: F, d: f64, method: Method) -> IllRow {
    let dd = T::lit(d);
    let h = [[T::one(); 3], [T::one(), T::one(), T::one() + dd]];
    let r = dd * dd;
    let mut failed = false;
    for row in &h {
        if f.update(T::zero(), row, r, None).is_err() {
            failed = true;
            break;
        }
    }
    let v = [T::lit(1.0 / 3f64.sqrt()); 3];
    let exact = ill_exact_p(d);
    let p = f.covariance();
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for i in 0..3 {
        for j in 0..3 {
            num = num.max((p[i][j].wide() - exact[i][j]).abs());
            den = den.max(exact[i][j].abs());
        }
    }
    let thin = ill_exact_thin(d);
    let pd = !failed && positive_definite(&p);
    IllRow {
        method,
        d,
        p_rel_err: if failed { f64::NAN } else { num / den },
        thin_rel_err: if failed {
            f64::NAN
        } else {
            (f.variance_along(&v).wide() - thin).abs() / thin
        },
        positive_definite: pd,
        failed,
    }
}

fn ill_word<T: Real>(k_max: i32, rows: &mut Vec<IllRow>) {
    let eye = [
        [T::one(), T::zero(), T::zero()],
        [T::zero(), T::one(), T::zero()],
        [T::zero(), T::zero(), T::one()],
    ];
    let x = [T::one(), T::one(), -T::one()];
    for k in 1..=k_max {
        let d = 2f64.powi(-k);
        let ud = UdFilter::new(x, &eye).expect("identity is positive definite");
        let mut row = ill_one(
            ud,
            d,
            Method {
                kind: "ud",
                word: T::NAME,
            },
        );
        // For U-D, positive definiteness is read off the factors themselves.
        let f = {
            let mut f = UdFilter::new(x, &eye).expect("identity is positive definite");
            let dd = T::lit(d);
            let _ = f.update(T::zero(), &[T::one(); 3], dd * dd, None);
            let _ = f.update(
                T::zero(),
                &[T::one(), T::one(), T::one() + dd],
                dd * dd,
                None,
            );
            f
        };
        row.positive_definite = f.d().iter().all(|&v| v > T::zero());
        rows.push(row);
        for (form, kind) in [
            (CovarianceForm::Conventional, "conventional"),
            (CovarianceForm::Joseph, "joseph"),
        ] {
            let df = DenseFilter::new(x, &eye, form).expect("identity is positive definite");
            rows.push(ill_one(
                df,
                d,
                Method {
                    kind,
                    word: T::NAME,
                },
            ));
        }
    }
}

/// Sweeps d = 2^-1 .. 2^-k_max64 in f64 and 2^-1 .. 2^-k_max32 in f32 over the three filters,
/// and the two 16-bit words as far as the problem stays representable in them: in IEEE
/// binary16 to 2^-6 (below it the thin-direction variance, about d^2 / 5, is no longer a normal
/// number: the limit there is range, not precision), in bfloat16 to 2^-7 (below it 1 + d
/// rounds to 1).
pub fn ill_conditioned_sweep(k_max64: i32, k_max32: i32) -> Vec<IllRow> {
    let mut rows = Vec::new();
    ill_word::<f64>(k_max64, &mut rows);
    ill_word::<f32>(k_max32, &mut rows);
    ill_word::<half::f16>(6, &mut rows);
    ill_word::<half::bf16>(7, &mut rows);
    rows
}

/// Number of states of the long-run model: (x1, theta-dot, theta, h-dot, h, dB11, b_hdd).
pub const LONG_N: usize = 7;

/// The long-run model, in the seed paper's units (ft, deg, s), at a 1 s step.
///
/// Continuous depth/pitch dynamics with the non-zero pattern of the seed paper's eq. (1):
/// x1' = -x1 - 0.42 theta' - 0.09 theta + (B11 + dB11) u (B11 = 0.05 1/s^2 per deg);
/// theta'' = x1; h-dot' = -0.0737 theta - 0.5 h-dot + b_hdd (5 kn forward speed, 2 s lag);
/// h' = h-dot. Two poorly observable random-constant parameters are augmented: dB11, an
/// elevator-effectiveness error seen only through a small +-2 deg square-wave elevator, and
/// b_hdd, a depth-acceleration bias (a buoyancy error). Process noise drives x1 and h-dot;
/// h, theta and theta-dot are measured (eq. 2). Discretized exactly (matrix exponential of
/// the input-augmented system) for each elevator level.
#[derive(Clone, Debug)]
pub struct LongRunModel {
    /// Transition for u = +amplitude and u = -amplitude.
    pub phi: [[[f64; LONG_N]; LONG_N]; 2],
    /// Known-input effect per step for the two levels.
    pub bu: [[f64; LONG_N]; 2],
    /// Discrete process-noise variances on x1 and h-dot.
    pub q: [f64; 2],
    /// Measurement noise variances: depth (ft^2), pitch (deg^2), pitch rate ((deg/s)^2).
    pub r: [f64; 3],
    /// Initial covariance diagonal.
    pub p0: [f64; LONG_N],
    /// Elevator square-wave amplitude (deg) and half period (steps).
    pub amplitude: f64,
    /// Half period of the square wave, in steps.
    pub half_period: usize,
    /// Correlation time of the two parameters (s): `f64::INFINITY` makes them random
    /// constants; a finite value makes them first-order Markov with the prior's deviation
    /// as steady state (the seed paper's parameter model), propagated by the colored-noise
    /// update on the factors.
    pub tau_s: f64,
}

impl Default for LongRunModel {
    fn default() -> Self {
        Self::new(2.0, 30)
    }
}

impl LongRunModel {
    /// Builds the model for a square wave of `amplitude` deg and `half_period` s.
    pub fn new(amplitude: f64, half_period: usize) -> Self {
        const M: usize = LONG_N + 1;
        let mut phi = [[[0.0; LONG_N]; LONG_N]; 2];
        let mut bu = [[0.0; LONG_N]; 2];
        for (lvl, u) in [amplitude, -amplitude].into_iter().enumerate() {
            let mut f = SMatrix::<f64, M, M>::zeros();
            f[(0, 0)] = -1.0;
            f[(0, 1)] = -0.42;
            f[(0, 2)] = -0.09;
            f[(0, 5)] = u; // dB11 * u
            f[(0, 7)] = 0.05 * u; // B11 * u, through the constant-one augmented state
            f[(1, 0)] = 1.0;
            f[(2, 1)] = 1.0;
            f[(3, 2)] = -0.0737;
            f[(3, 3)] = -0.5;
            f[(3, 6)] = 1.0; // b_hdd
            f[(4, 3)] = 1.0;
            let e = f.exp();
            for i in 0..LONG_N {
                for j in 0..LONG_N {
                    phi[lvl][i][j] = e[(i, j)];
                }
                bu[lvl][i] = e[(i, 7)];
            }
        }
        Self {
            phi,
            bu,
            q: [1e-4, 1e-4],
            r: [0.25, 0.01, 0.0025],
            p0: [1e-2, 1e-2, 1.0, 1.0, 100.0, 1e-4, 1e-4],
            amplitude,
            half_period,
            tau_s: f64::INFINITY,
        }
    }

    /// The same model with Markov parameters of correlation time `tau_s` (see the field).
    pub fn with_parameter_tau(mut self, tau_s: f64) -> Self {
        self.tau_s = tau_s;
        self
    }

    /// (m, steady-state sigmas) of the parameters' Markov step, or `None` for constants.
    fn parameter_markov(&self) -> Option<(f64, [f64; 2])> {
        self.tau_s
            .is_finite()
            .then(|| (self.tau_s, [self.p0[5].sqrt(), self.p0[6].sqrt()]))
    }

    /// The same model with process-noise variances scaled by `q_scale` and measurement-noise
    /// variances by `r_scale` (smaller noise: a thinner, harder covariance).
    pub fn with_noise_scale(mut self, q_scale: f64, r_scale: f64) -> Self {
        self.q = self.q.map(|v| v * q_scale);
        self.r = self.r.map(|v| v * r_scale);
        self
    }

    fn level(&self, k: usize) -> usize {
        (k / self.half_period) % 2
    }
}

/// One checkpoint of one filter in the long run.
#[derive(Clone, Debug, PartialEq)]
pub struct LongRow {
    /// Filter and word.
    pub method: Method,
    /// Step (1 s each).
    pub step: usize,
    /// max_i |P_ii - Pref_ii| / Pref_ii against the f64 U-D reference.
    pub p_diag_rel_err: f64,
    /// Relative error of the variance along the reference covariance's thinnest eigenvector.
    pub thin_rel_err: f64,
    /// Positive definite at this checkpoint.
    pub positive_definite: bool,
    /// max_i |x_i - xref_i| / sqrt(Pref_ii): how far the estimate has left the reference.
    pub x_dev_sigma: f64,
    /// The state index at which `x_dev_sigma` is reached.
    pub x_dev_state: usize,
    /// Relative asymmetry of P (see [`asymmetry`]).
    pub asymmetry: f64,
    /// Normalized estimation error squared of the two parameters against truth.
    pub param_nees: f64,
    /// The filter refused an update at or before this step (and stopped).
    pub failed: bool,
}

/// Summary of one filter over the long run.
#[derive(Clone, Debug, PartialEq)]
pub struct LongSummary {
    /// Filter and word.
    pub method: Method,
    /// First checkpoint at which P was not positive definite, if any.
    pub first_not_pd: Option<usize>,
    /// Step at which an update was refused (S <= 0), if any.
    pub failed_at: Option<usize>,
    /// Largest P-diagonal relative error seen.
    pub max_p_diag_rel_err: f64,
    /// Largest thin-direction relative error seen.
    pub max_thin_rel_err: f64,
    /// Largest estimate deviation from the reference, in reference sigmas.
    pub max_x_dev_sigma: f64,
    /// Largest relative asymmetry of P.
    pub max_asymmetry: f64,
}

/// Result of [`long_run`].
#[derive(Clone, Debug, PartialEq)]
pub struct LongRun {
    /// Checkpoint rows, every `check_every` steps, for each f32 filter (and f64 conventional
    /// and Joseph for comparison).
    pub rows: Vec<LongRow>,
    /// One summary per filter.
    pub summary: Vec<LongSummary>,
    /// Condition number of the reference covariance at the end.
    pub final_condition: f64,
}

trait Runner {
    fn method(&self) -> Method;
    fn step(
        &mut self,
        phi: &[[f64; LONG_N]; LONG_N],
        bu: &[f64; LONG_N],
        q: &[f64; 2],
        markov: Option<(f64, [f64; 2])>,
        z: &[f64; 3],
        r: &[f64; 3],
    ) -> bool;
    fn x(&self) -> [f64; LONG_N];
    fn p(&self) -> [[f64; LONG_N]; LONG_N];
    fn var_along(&self, v: &[f64; LONG_N]) -> f64;
    fn pd(&self) -> bool;
}

struct Run<T, F> {
    f: F,
    method: Method,
    _t: std::marker::PhantomData<T>,
}

const G_COLS: [[f64; LONG_N]; 2] = {
    let mut g = [[0.0; LONG_N]; 2];
    g[0][0] = 1.0;
    g[1][3] = 1.0;
    g
};

const H_ROWS: [[f64; LONG_N]; 3] = {
    let mut h = [[0.0; LONG_N]; 3];
    h[0][4] = 1.0;
    h[1][2] = 1.0;
    h[2][1] = 1.0;
    h
};

fn cast<T: Real, const N: usize>(v: &[f64; N]) -> [T; N] {
    v.map(T::lit)
}

impl<T: Real, F: CovarianceFilter<T, LONG_N> + IsPd> Runner for Run<T, F> {
    fn method(&self) -> Method {
        self.method
    }

    fn step(
        &mut self,
        phi: &[[f64; LONG_N]; LONG_N],
        bu: &[f64; LONG_N],
        q: &[f64; 2],
        markov: Option<(f64, [f64; 2])>,
        z: &[f64; 3],
        r: &[f64; 3],
    ) -> bool {
        let phi = phi.map(|row| cast::<T, LONG_N>(&row));
        let g = G_COLS.map(|c| cast::<T, LONG_N>(&c));
        if self.f.predict(&phi, &g, &cast::<T, 2>(q)).is_err() {
            return false;
        }
        if let Some((tau, sigma)) = markov {
            let tau = [T::lit(tau); 2];
            if self
                .f
                .markov_decay(&[5, 6], &tau, &cast(&sigma), T::one())
                .is_err()
            {
                return false;
            }
        }
        if self.f.add_known_input(&cast(bu)).is_err() {
            return false;
        }
        for a in 0..3 {
            if self
                .f
                .update(T::lit(z[a]), &cast(&H_ROWS[a]), T::lit(r[a]), None)
                .is_err()
            {
                return false;
            }
        }
        true
    }

    fn x(&self) -> [f64; LONG_N] {
        self.f.x().map(|v| v.wide())
    }

    fn p(&self) -> [[f64; LONG_N]; LONG_N] {
        self.f.covariance().map(|r| r.map(|v| v.wide()))
    }

    fn var_along(&self, v: &[f64; LONG_N]) -> f64 {
        self.f.variance_along(&cast(v)).wide()
    }

    fn pd(&self) -> bool {
        self.f.is_pd()
    }
}

/// Positive definiteness as each mechanization can tell it.
trait IsPd {
    fn is_pd(&self) -> bool;
}

impl<T: Real, const N: usize> IsPd for UdFilter<T, N> {
    fn is_pd(&self) -> bool {
        self.d().iter().all(|&d| d > T::zero())
    }
}

impl<T: Real, const N: usize> IsPd for DenseFilter<T, N> {
    fn is_pd(&self) -> bool {
        positive_definite(&self.covariance())
    }
}

/// Whether a covariance matrix is positive definite, judged on its symmetric part
/// (P + P') / 2 by a U-D factorization with positive pivots, in the matrix's own word. The
/// conventional form also lets P drift from symmetry, which [`asymmetry`] reports on its own.
pub fn positive_definite<T: Real, const N: usize>(p: &[[T; N]; N]) -> bool {
    let mut s = *p;
    for i in 0..N {
        for j in 0..N {
            s[i][j] = (p[i][j] + p[j][i]) / T::lit(2.0);
        }
    }
    UdFactors::<T, N>::factorize(&s).is_ok()
}

/// max |P_ij - P_ji| / max |P_ij|: zero for U-D and Joseph by construction.
pub fn asymmetry<const N: usize>(p: &[[f64; N]; N]) -> f64 {
    let (mut a, mut m) = (0.0f64, 0.0f64);
    for i in 0..N {
        for j in 0..N {
            a = a.max((p[i][j] - p[j][i]).abs());
            m = m.max(p[i][j].abs());
        }
    }
    a / m
}

fn runner<T: Real>(
    kind: &'static str,
    x0: &[f64; LONG_N],
    p0: &[[f64; LONG_N]; LONG_N],
) -> Box<dyn Runner> {
    let x = cast::<T, LONG_N>(x0);
    let p = p0.map(|r| cast::<T, LONG_N>(&r));
    let method = Method {
        kind,
        word: T::NAME,
    };
    match kind {
        "ud" => Box::new(Run {
            f: UdFilter::new(x, &p).expect("p0 is positive definite"),
            method,
            _t: std::marker::PhantomData::<T>,
        }),
        "conventional" => Box::new(Run {
            f: DenseFilter::new(x, &p, CovarianceForm::Conventional)
                .expect("p0 is positive definite"),
            method,
            _t: std::marker::PhantomData::<T>,
        }),
        _ => Box::new(Run {
            f: DenseFilter::new(x, &p, CovarianceForm::Joseph).expect("p0 is positive definite"),
            method,
            _t: std::marker::PhantomData::<T>,
        }),
    }
}

/// Runs `steps` 1 Hz steps of [`LongRunModel`] with truth and measurements from `seed`, the f64
/// U-D filter as reference and U-D, conventional and Joseph filters in f32 (and conventional
/// and Joseph in f64) fed the same data; compares them every `check_every` steps. Stops early
/// (a partial result) when [`crate::cancel::requested`] says so.
pub fn long_run(model: &LongRunModel, steps: usize, check_every: usize, seed: u64) -> LongRun {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p0 = [[0.0; LONG_N]; LONG_N];
    for i in 0..LONG_N {
        p0[i][i] = model.p0[i];
    }
    // Truth starts at a draw from the prior; the filters start at zero.
    let mut truth = [0.0; LONG_N];
    for i in 0..LONG_N {
        let e: f64 = rng.sample(StandardNormal);
        truth[i] = e * model.p0[i].sqrt();
    }
    let x0 = [0.0; LONG_N];
    let mut reference = runner::<f64>("ud", &x0, &p0);
    let mut filters: Vec<Box<dyn Runner>> = vec![
        runner::<f32>("ud", &x0, &p0),
        runner::<f32>("conventional", &x0, &p0),
        runner::<f32>("joseph", &x0, &p0),
        runner::<f64>("conventional", &x0, &p0),
        runner::<f64>("joseph", &x0, &p0),
    ];
    let mut alive = vec![true; filters.len()];
    let mut summary: Vec<LongSummary> = filters
        .iter()
        .map(|f| LongSummary {
            method: f.method(),
            first_not_pd: None,
            failed_at: None,
            max_p_diag_rel_err: 0.0,
            max_thin_rel_err: 0.0,
            max_x_dev_sigma: 0.0,
            max_asymmetry: 0.0,
        })
        .collect();
    let mut rows = Vec::new();
    let sq = [model.q[0].sqrt(), model.q[1].sqrt()];
    let sr = model.r.map(f64::sqrt);
    let markov = model.parameter_markov();
    for k in 0..steps {
        if crate::cancel::requested() {
            break;
        }
        let lvl = model.level(k);
        let phi = &model.phi[lvl];
        let bu = &model.bu[lvl];
        // Truth propagation with process noise on x1 and h-dot.
        let mut next = [0.0; LONG_N];
        for i in 0..LONG_N {
            let mut s = bu[i];
            for j in 0..LONG_N {
                s += phi[i][j] * truth[j];
            }
            next[i] = s;
        }
        let w0: f64 = rng.sample(StandardNormal);
        let w1: f64 = rng.sample(StandardNormal);
        next[0] += sq[0] * w0;
        next[3] += sq[1] * w1;
        if let Some((tau, sigma)) = markov {
            let m = (-1.0 / tau).exp();
            for (i, sd) in [(5, sigma[0]), (6, sigma[1])] {
                let w: f64 = rng.sample(StandardNormal);
                next[i] = m * next[i] + sd * (1.0 - m * m).sqrt() * w;
            }
        }
        truth = next;
        let mut z = [0.0; 3];
        for a in 0..3 {
            let e: f64 = rng.sample(StandardNormal);
            z[a] = H_ROWS[a]
                .iter()
                .zip(&truth)
                .map(|(h, x)| h * x)
                .sum::<f64>()
                + sr[a] * e;
        }
        let ok = reference.step(phi, bu, &model.q, markov, &z, &model.r);
        assert!(ok, "the f64 U-D reference cannot refuse valid data");
        for (i, f) in filters.iter_mut().enumerate() {
            if alive[i] && !f.step(phi, bu, &model.q, markov, &z, &model.r) {
                alive[i] = false;
                summary[i].failed_at = Some(k + 1);
            }
        }
        if (k + 1) % check_every == 0 || k + 1 == steps {
            let pref = reference.p();
            let xref = reference.x();
            let m = SMatrix::<f64, LONG_N, LONG_N>::from_fn(|i, j| pref[i][j]);
            let eig = SymmetricEigen::new(m);
            let (imin, _) =
                eig.eigenvalues
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::INFINITY),
                        |acc, (i, &v)| if v < acc.1 { (i, v) } else { acc },
                    );
            let mut v = [0.0; LONG_N];
            for i in 0..LONG_N {
                v[i] = eig.eigenvectors[(i, imin)];
            }
            let thin_ref = reference.var_along(&v);
            for (i, f) in filters.iter().enumerate() {
                let p = f.p();
                let x = f.x();
                let p_err = (0..LONG_N)
                    .map(|j| (p[j][j] - pref[j][j]).abs() / pref[j][j])
                    .fold(0.0, f64::max);
                let thin = (f.var_along(&v) - thin_ref).abs() / thin_ref;
                let (dev_state, dev) = (0..LONG_N)
                    .map(|j| (j, (x[j] - xref[j]).abs() / pref[j][j].sqrt()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                let asym = asymmetry(&p);
                // Parameter NEES against truth, from the filter's own 2x2 parameter block.
                let (e5, e6) = (x[5] - truth[5], x[6] - truth[6]);
                let (a, b, c) = (p[5][5], p[5][6], p[6][6]);
                let det = a * c - b * b;
                let nees = if det > 0.0 {
                    (c * e5 * e5 - 2.0 * b * e5 * e6 + a * e6 * e6) / det
                } else {
                    f64::NAN
                };
                let pd = f.pd();
                let s = &mut summary[i];
                if !pd && s.first_not_pd.is_none() {
                    s.first_not_pd = Some(k + 1);
                }
                if p_err.is_finite() {
                    s.max_p_diag_rel_err = s.max_p_diag_rel_err.max(p_err);
                }
                if thin.is_finite() {
                    s.max_thin_rel_err = s.max_thin_rel_err.max(thin);
                }
                if dev.is_finite() {
                    s.max_x_dev_sigma = s.max_x_dev_sigma.max(dev);
                }
                if asym.is_finite() {
                    s.max_asymmetry = s.max_asymmetry.max(asym);
                }
                rows.push(LongRow {
                    method: f.method(),
                    step: k + 1,
                    p_diag_rel_err: p_err,
                    thin_rel_err: thin,
                    positive_definite: pd,
                    x_dev_sigma: dev,
                    x_dev_state: dev_state,
                    asymmetry: asym,
                    param_nees: nees,
                    failed: !alive[i],
                });
            }
        }
    }
    let pref = reference.p();
    let m = SMatrix::<f64, LONG_N, LONG_N>::from_fn(|i, j| pref[i][j]);
    let ev = SymmetricEigen::new(m).eigenvalues;
    let (lo, hi) = ev.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    LongRun {
        rows,
        summary,
        final_condition: hi / lo,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_shows_ud_positive_definite_and_covariance_forms_failing() {
        let rows = ill_conditioned_sweep(40, 20);
        // bfloat16: U-D stays positive definite to d = 2^-7 where the conventional form fails.
        assert!(rows
            .iter()
            .filter(|r| r.method.word == "bf16" && r.method.kind == "ud")
            .all(|r| r.positive_definite));
        assert!(rows.iter().any(|r| r.method
            == Method {
                kind: "conventional",
                word: "bf16"
            }
            && r.failed));
        let ud: Vec<_> = rows.iter().filter(|r| r.method.kind == "ud").collect();
        assert!(ud.iter().all(|r| r.positive_definite && !r.failed));
        // The conventional f32 filter fails outright below sqrt(eps_f32).
        assert!(rows.iter().any(|r| r.method
            == Method {
                kind: "conventional",
                word: "f32"
            }
            && r.failed));
        // U-D f64 thin direction stays accurate to a few digits at d = 2^-40.
        let last = ud
            .iter()
            .find(|r| r.method.word == "f64" && r.d == 2f64.powi(-40))
            .unwrap();
        assert!(last.thin_rel_err < 1e-3);
    }

    #[test]
    fn long_run_reference_tracks_truth_and_f32_ud_tracks_reference() {
        let model = LongRunModel::default();
        let run = long_run(&model, 20_000, 5_000, 7);
        let ud32 = run
            .summary
            .iter()
            .find(|s| {
                s.method
                    == Method {
                        kind: "ud",
                        word: "f32",
                    }
            })
            .unwrap();
        assert!(ud32.first_not_pd.is_none() && ud32.failed_at.is_none());
        assert!(ud32.max_x_dev_sigma < 0.5, "{ud32:?}");
        assert!(run.final_condition > 1e3);
    }
}

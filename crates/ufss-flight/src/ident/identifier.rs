//! The batch-sequential extended Kalman filter of the seed paper (eqs. (3)-(11), Figs. 8-9)
//! and the per-measurement EKF it is contrasted with.

use super::model::{b_times, set_entry, Entry, LinearModel, Matrix};
use crate::linalg::{mat_vec, phi_psi, LinalgError, Mat};
use crate::ud::{CovarianceFilter, CovarianceForm, DenseFilter, FilterError, UdFactors, UdFilter};
use crate::Real;

/// One identified parameter: an entry of A or B with its a-priori statistics (seed paper,
/// "Parameter Model": p = p-bar + delta-p, delta-p first-order Markov with correlation time
/// `tau_s` and steady-state deviation `sigma`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParameterSpec<T> {
    /// Which entry of A or B.
    pub entry: Entry,
    /// Initial nominal value p-bar(t_0).
    pub initial: T,
    /// A-priori standard deviation about the nominal (sigma_i; also the initial sigma).
    pub sigma: T,
    /// Correlation time tau_i in seconds (`T::infinity()` for a random constant).
    pub tau_s: T,
}

/// When the dynamics are re-linearized and delta-p folded into p-bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// The seed paper's design: A frozen at p-bar over a batch of `fine_steps` steps, delta-p
    /// held and folded at each batch time t_j (eq. (3a), Fig. 9).
    BatchSequential,
    /// The "normal EKF" the paper contrasts with (Jazwinski 1970, sec. 8.3): delta-p folded
    /// into p-bar and Phi_x, Psi recomputed at every fine step, i.e. after every measurement.
    PerMeasurement,
}

/// Identifier settings (the `[identifier]` table of a model file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<T> {
    /// Batch interval Delta t in seconds (seed paper: "for example, 5 to 10 seconds").
    pub batch_s: T,
    /// Fine steps per batch n_Dt = Delta t / Dt (seed paper: 5).
    pub fine_steps: usize,
    /// Residual gate in standard deviations (Fig. 8); `None` accepts everything.
    pub gate_sigma: Option<T>,
    /// Batch-sequential (paper) or per-measurement (baseline).
    pub scheme: Scheme,
    /// Lock-out recovery: after this many consecutive gate rejections of one output, the
    /// filter re-initializes the measured states from that output (see
    /// [`Identifier::measure`]); 0 never does. Only acts with a gate. Default in model files:
    /// [`Settings::DEFAULT_REINIT_AFTER`].
    pub reinit_after: u32,
    /// Input delay d in seconds, 0 <= d <= [`MAX_INPUT_DELAY_STEPS`] Dt (not in the paper):
    /// the plant receives the held command late, by a fin servo's lag for example (a
    /// first-order servo of time constant tau reaches a new command with an average lag of
    /// tau). With d = (m + f) Dt, m whole steps and 0 <= f < 1, the plant sees u_{k-m-1} for
    /// f Dt and u_{k-m} for the rest of step k; the identifier holds their mean
    /// (1 - f) u_{k-m} + f u_{k-m-1} over the step (exact for whole steps, first order in f
    /// otherwise; [`delayed_input`]). 0 is the paper's zero-order hold.
    pub input_delay_s: T,
}

impl Settings<f64> {
    /// The model files' default `reinit_after`: 5 consecutive rejections of one output. With
    /// the default 4-sigma gate on residuals that match their variance, five in a row happen
    /// with probability (6.3e-5)^5, so a log the model fits is processed exactly as without
    /// the monitor.
    pub const DEFAULT_REINIT_AFTER: u32 = 5;
}

impl<T: Real> Settings<T> {
    /// The seed paper's design: batches of Delta t = 5 s in n_Dt = 5 fine steps, the 4-sigma
    /// residual gate of Fig. 8, batch-sequential, the lock-out recovery after
    /// [`Settings::DEFAULT_REINIT_AFTER`] rejections, no input delay (zero-order hold).
    pub fn paper() -> Self {
        Self {
            batch_s: T::lit(5.0),
            fine_steps: 5,
            gate_sigma: Some(T::lit(4.0)),
            scheme: Scheme::BatchSequential,
            reinit_after: Settings::<f64>::DEFAULT_REINIT_AFTER,
            input_delay_s: T::zero(),
        }
    }

    /// The fine step Dt = Delta t / n_Dt.
    pub fn dt(&self) -> T {
        self.batch_s / T::lit(self.fine_steps.max(1) as f64)
    }
}

/// What was wrong with a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterProblem {
    /// The entry is outside A (NX x NX) or B (NX x NU).
    NotAnEntry,
    /// The same entry is named twice.
    Duplicate,
    /// The initial value is not finite.
    Initial,
    /// sigma is not finite and > 0.
    Sigma,
    /// tau is NaN or negative.
    Tau,
}

/// Why the identifier refused a call. Its state is unchanged whenever one is returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IdentError {
    /// The filter refused (bad numbers reaching it, or a lost covariance for the dense forms).
    Filter(FilterError),
    /// Phi_x / Psi could not be computed from the current A (non-finite or overflowing).
    Transition(LinalgError),
    /// The augmented size `N` is not `NX + NP`.
    AugmentedSize {
        /// NX + NP.
        expected: usize,
        /// N.
        found: usize,
    },
    /// Parameter `index` is unusable.
    Parameter {
        /// Index into the parameter list.
        index: usize,
        /// What is wrong.
        problem: ParameterProblem,
    },
    /// A model entry is unusable (non-finite, negative variance, too many noise inputs).
    Model(&'static str),
    /// A setting is unusable.
    Settings(&'static str),
    /// The control input `index` is NaN or infinite.
    NonFiniteInput {
        /// Input index.
        index: usize,
    },
    /// The measurement `index` is NaN or infinite (use `None` for a missing one).
    NonFiniteMeasurement {
        /// Output index.
        index: usize,
    },
    /// The initial state or its variance is not usable (finite, variance > 0).
    InitialState {
        /// State index.
        index: usize,
    },
}

impl From<FilterError> for IdentError {
    fn from(e: FilterError) -> Self {
        IdentError::Filter(e)
    }
}

impl core::fmt::Display for IdentError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            IdentError::Filter(e) => write!(f, "filter: {e}"),
            IdentError::Transition(e) => write!(f, "transition matrices: {e}"),
            IdentError::AugmentedSize { expected, found } => write!(
                f,
                "augmented size N = {found}, must be states + parameters = {expected}"
            ),
            IdentError::Parameter { index, problem } => {
                let what = match problem {
                    ParameterProblem::NotAnEntry => "is not an entry of A or B",
                    ParameterProblem::Duplicate => "names an entry already named",
                    ParameterProblem::Initial => "initial value must be finite",
                    ParameterProblem::Sigma => "sigma must be finite and > 0",
                    ParameterProblem::Tau => "tau_s must be >= 0 (inf for a constant)",
                };
                write!(f, "parameter {index} {what}")
            }
            IdentError::Model(w) => write!(f, "model: {w}"),
            IdentError::Settings(w) => write!(f, "settings: {w}"),
            IdentError::NonFiniteInput { index } => {
                write!(f, "input {index} is NaN or infinite")
            }
            IdentError::NonFiniteMeasurement { index } => {
                write!(
                    f,
                    "measurement {index} is NaN or infinite (pass None when missing)"
                )
            }
            IdentError::InitialState { index } => write!(
                f,
                "initial state {index}: value must be finite and variance finite and > 0"
            ),
        }
    }
}

/// A covariance filter whose state vector can be overwritten (needed to fold corrections
/// delta-x and delta-p into the nominals, seed paper eq. (8)).
pub trait FoldableFilter<T: Real, const N: usize>: CovarianceFilter<T, N> {
    /// Overwrites the estimate, keeping the covariance.
    fn set_state(&mut self, x: [T; N]) -> Result<(), FilterError>;
}

impl<T: Real, const N: usize> FoldableFilter<T, N> for UdFilter<T, N> {
    fn set_state(&mut self, x: [T; N]) -> Result<(), FilterError> {
        self.set_x(x)
    }
}

impl<T: Real, const N: usize> FoldableFilter<T, N> for DenseFilter<T, N> {
    fn set_state(&mut self, x: [T; N]) -> Result<(), FilterError> {
        self.set_x(x)
    }
}

/// What one measurement time did (Fig. 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasurementReport<T, const NZ: usize> {
    /// Per output: `Some(true)` accepted, `Some(false)` rejected by the residual test, `None`
    /// not present.
    pub accepted: [Option<bool>; NZ],
    /// Innovations y = z - H x (prior to each scalar update).
    pub y: [T; NZ],
    /// Innovation variances S (before any re-initialization).
    pub s: [T; NZ],
    /// Per output: true when this measurement ended a run of `reinit_after` consecutive
    /// rejections and re-initialized the measured states (it is then also accepted).
    pub reinitialized: [bool; NZ],
}

/// The seed paper's batch-sequential extended Kalman filter for state and parameter
/// identification (eqs. (3)-(11), Figs. 8-9): the validated configuration (model, parameter
/// list, settings, fine step) built once by [`Identifier::new`]. All mutable state (the
/// covariance filter, the nominal state and p-bar, Phi_x and Psi in force, counters) lives in
/// an [`IdentifierState`] made by [`Identifier::init`] (or [`Identifier::init_ud`],
/// [`Identifier::init_dense`]) and advanced by [`Identifier::step`] and
/// [`Identifier::measure`]; the configuration is never mutated, so one configuration can drive
/// any number of independent states (e.g. one per log), each with its own covariance filter
/// `F` (U-D for the paper's design, a dense covariance filter for the baseline). A state must
/// only be advanced by the configuration that made it.
///
/// Sizes: `NX` states, `NU` inputs, `NZ` outputs, `NP` parameters, `N = NX + NP` (the
/// augmented correction vector (delta-x, delta-p) of eq. (6)).
///
/// Per fine step Dt ([`Identifier::step`]): the nominal is propagated by eq. (5) with Phi_x, Psi
/// from the frozen A(p-bar) (eqs. (3a), (4)), the corrections by eq. (6) with Phi_xp from the
/// trapezoid rule (eq. (11)), process noise through Psi Gamma (eqs. (3c)-(3d)); the predicted
/// delta-x is folded into the nominal (the "extended" part: eq. (11) uses the estimates). At a
/// batch time ([`Scheme::BatchSequential`], every `fine_steps` steps) delta-p is folded into
/// p-bar, delta-p reset to 0 (Fig. 9), the parameter corrections get the Markov update of the
/// "Parameter Model" and Phi_x, Psi are recomputed. Measurements ([`Identifier::measure`]) are
/// processed as sequential scalars with the residual test of Fig. 8.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Identifier<
    T,
    const NX: usize,
    const NU: usize,
    const NZ: usize,
    const NP: usize,
    const N: usize,
> {
    model: LinearModel<T, NX, NU, NZ>,
    params: [ParameterSpec<T>; NP],
    settings: Settings<T>,
    dt: T,
    fold_dt: T,
}

/// The mutable state of one identification run (one log), made by [`Identifier::init`] and
/// advanced by [`Identifier::step`] / [`Identifier::measure`]. Phi_x, Psi and A, B are derived
/// from the current nominal p-bar and so belong here, not to the configuration.
#[derive(Clone, Debug)]
pub struct IdentifierState<
    T,
    F,
    const NX: usize,
    const NU: usize,
    const NZ: usize,
    const NP: usize,
    const N: usize,
> {
    filter: F,
    x_nom: [T; NX],
    p_bar: [T; NP],
    a: Mat<T, NX>,
    b: [[T; NU]; NX],
    phi: Mat<T, NX>,
    psi: Mat<T, NX>,
    g: [[T; N]; NX],
    k: usize,
    steps: u64,
    folds: u64,
    accepted: u64,
    rejected: u64,
    run: [u32; NZ],
    reinits: u64,
    /// The inputs of the last fine steps, newest first (for the input delay), and how many
    /// have been given (the oldest stands in for those before the first).
    u_hist: [[T; NU]; MAX_INPUT_DELAY_STEPS + 2],
    u_count: usize,
}

/// The state of the paper's identifier on U-D factors (made by [`Identifier::init_ud`]).
pub type UdIdentifierState<
    T,
    const NX: usize,
    const NU: usize,
    const NZ: usize,
    const NP: usize,
    const N: usize,
> = IdentifierState<T, UdFilter<T, N>, NX, NU, NZ, NP, N>;

/// The state of the identifier on a dense covariance matrix (baseline (b) with
/// [`CovarianceForm::Conventional`]; made by [`Identifier::init_dense`]).
pub type DenseIdentifierState<
    T,
    const NX: usize,
    const NU: usize,
    const NZ: usize,
    const NP: usize,
    const N: usize,
> = IdentifierState<T, DenseFilter<T, N>, NX, NU, NZ, NP, N>;

impl<T, const NX: usize, const NU: usize, const NZ: usize, const NP: usize, const N: usize>
    Identifier<T, NX, NU, NZ, NP, N>
where
    T: Real,
{
    /// Validates the configuration: `N = NX + NP`, the model, the settings and the parameter
    /// list (entries of A or B, distinct, finite initial values, sigma > 0, tau >= 0). The
    /// model's named entries are set to the parameters' `initial` values.
    pub fn new(
        model: LinearModel<T, NX, NU, NZ>,
        params: [ParameterSpec<T>; NP],
        settings: Settings<T>,
    ) -> Result<Self, IdentError> {
        if N != NX + NP {
            return Err(IdentError::AugmentedSize {
                expected: NX + NP,
                found: N,
            });
        }
        validate_model(&model)?;
        if !(settings.batch_s.is_finite() && settings.batch_s > T::zero()) {
            return Err(IdentError::Settings("batch_s must be finite and > 0"));
        }
        if settings.fine_steps == 0 {
            return Err(IdentError::Settings("fine_steps must be >= 1"));
        }
        if let Some(g) = settings.gate_sigma {
            if !(g.is_finite() && g > T::zero()) {
                return Err(IdentError::Settings("gate_sigma must be finite and > 0"));
            }
        }
        let d = settings.input_delay_s;
        if !(d.is_finite()
            && d >= T::zero()
            && d <= settings.dt() * T::lit(MAX_INPUT_DELAY_STEPS as f64))
        {
            return Err(IdentError::Settings(
                "input_delay_s must be finite, >= 0 and at most MAX_INPUT_DELAY_STEPS fine steps",
            ));
        }
        let mut model = model;
        for (i, p) in params.iter().enumerate() {
            let bad = |problem| IdentError::Parameter { index: i, problem };
            if !model.contains(&p.entry) {
                return Err(bad(ParameterProblem::NotAnEntry));
            }
            if params[..i].iter().any(|q| q.entry == p.entry) {
                return Err(bad(ParameterProblem::Duplicate));
            }
            if !p.initial.is_finite() {
                return Err(bad(ParameterProblem::Initial));
            }
            if !(p.sigma.is_finite() && p.sigma > T::zero()) {
                return Err(bad(ParameterProblem::Sigma));
            }
            if p.tau_s.is_nan() || p.tau_s < T::zero() {
                return Err(bad(ParameterProblem::Tau));
            }
            model.set(&p.entry, p.initial);
        }
        let dt = settings.dt();
        let fold_dt = match settings.scheme {
            Scheme::BatchSequential => settings.batch_s,
            Scheme::PerMeasurement => dt,
        };
        Ok(Self {
            model,
            params,
            settings,
            dt,
            fold_dt,
        })
    }

    /// A fresh state at initial state `x0` (variances `x0_var`) and parameters at their
    /// `initial` values (variances `sigma^2`, uncorrelated). `make_filter` is handed the initial
    /// correction vector (zeros, eq. (7)) and the initial diagonal covariance and returns the
    /// filter to use. Phi_x, Psi are computed from A(p-bar(t_0)) (eqs. (3a), (4)).
    pub fn init<F: FoldableFilter<T, N>>(
        &self,
        x0: [T; NX],
        x0_var: [T; NX],
        make_filter: impl FnOnce([T; N], [T; N]) -> Result<F, FilterError>,
    ) -> Result<IdentifierState<T, F, NX, NU, NZ, NP, N>, IdentError> {
        for i in 0..NX {
            if !(x0[i].is_finite() && x0_var[i].is_finite() && x0_var[i] > T::zero()) {
                return Err(IdentError::InitialState { index: i });
            }
        }
        let mut var = [T::zero(); N];
        var[..NX].copy_from_slice(&x0_var);
        for (i, p) in self.params.iter().enumerate() {
            var[NX + i] = p.sigma * p.sigma;
        }
        let filter = make_filter([T::zero(); N], var)?;
        let mut p_bar = [T::zero(); NP];
        for (pb, p) in p_bar.iter_mut().zip(self.params.iter()) {
            *pb = p.initial;
        }
        let (phi, psi) = phi_psi(&self.model.a, self.dt).map_err(IdentError::Transition)?;
        Ok(IdentifierState {
            filter,
            x_nom: x0,
            p_bar,
            a: self.model.a,
            b: self.model.b,
            phi,
            psi,
            g: self.noise_columns(&psi),
            k: 0,
            steps: 0,
            folds: 0,
            accepted: 0,
            rejected: 0,
            run: [0; NZ],
            reinits: 0,
            u_hist: [[T::zero(); NU]; MAX_INPUT_DELAY_STEPS + 2],
            u_count: 0,
        })
    }

    /// The paper's design: a fresh state with the covariance kept as U-D factors (Bierman 1977).
    pub fn init_ud(
        &self,
        x0: [T; NX],
        x0_var: [T; NX],
    ) -> Result<UdIdentifierState<T, NX, NU, NZ, NP, N>, IdentError> {
        self.init(x0, x0_var, |x, var| {
            UdFilter::from_factors(x, UdFactors::diagonal(var))
        })
    }

    /// Baseline (b): a fresh state on a dense covariance matrix of the given form.
    pub fn init_dense(
        &self,
        x0: [T; NX],
        x0_var: [T; NX],
        form: CovarianceForm,
    ) -> Result<DenseIdentifierState<T, NX, NU, NZ, NP, N>, IdentError> {
        self.init(x0, x0_var, |x, var| {
            let mut p = [[T::zero(); N]; N];
            for i in 0..N {
                p[i][i] = var[i];
            }
            DenseFilter::new(x, &p, form)
        })
    }

    /// Process-noise input columns in the augmented space: Psi Gamma (eq. (6), (3c)).
    fn noise_columns(&self, psi: &Mat<T, NX>) -> [[T; N]; NX] {
        let mut g = [[T::zero(); N]; NX];
        for (j, gj) in g.iter_mut().enumerate().take(self.model.n_w) {
            let col = mat_vec(psi, &self.model.gamma[j]);
            gj[..NX].copy_from_slice(&col);
        }
        g
    }

    /// Folds delta-p into p-bar and resets delta-p to 0 (Fig. 9, eq. (8)); applies the Markov
    /// model over the fold interval (m = exp(-dt/tau), q = sigma^2 (1 - m^2)); recomputes A(p-bar),
    /// Phi_x and Psi (eqs. (3a), (4)). All-or-nothing.
    fn fold<F: FoldableFilter<T, N>>(
        &self,
        st: &mut IdentifierState<T, F, NX, NU, NZ, NP, N>,
    ) -> Result<(), IdentError> {
        let xs = *st.filter.x();
        let mut p_bar = st.p_bar;
        let (mut a, mut b) = (st.a, st.b);
        for i in 0..NP {
            p_bar[i] = p_bar[i] + xs[NX + i];
            set_entry(&mut a, &mut b, &self.params[i].entry, p_bar[i]);
        }
        let (phi, psi) = phi_psi(&a, self.dt).map_err(IdentError::Transition)?;
        let mut filter = st.filter.clone();
        let mut zero = xs;
        for v in zero.iter_mut().skip(NX) {
            *v = T::zero();
        }
        filter.set_state(zero)?;
        let mut idx = [0usize; NP];
        let mut tau = [T::zero(); NP];
        let mut sig = [T::zero(); NP];
        for i in 0..NP {
            idx[i] = NX + i;
            tau[i] = self.params[i].tau_s;
            sig[i] = self.params[i].sigma;
        }
        filter.markov_decay(&idx, &tau, &sig, self.fold_dt)?;
        st.filter = filter;
        st.p_bar = p_bar;
        st.a = a;
        st.b = b;
        st.phi = phi;
        st.psi = psi;
        st.g = self.noise_columns(&psi);
        st.folds += 1;
        Ok(())
    }

    /// Phi_xp(j, k): eq. (11) for A entries, the trapezoid rule applied to eq. (9) with
    /// F_xp column i = e_row x(col); for B entries F_xp column i = e_row u(col) is constant over
    /// the step (eq. (3b)), so eq. (9) is integrated exactly: Psi e_row u(col).
    fn phi_xp(
        &self,
        phi: &Mat<T, NX>,
        psi: &Mat<T, NX>,
        x_k: &[T; NX],
        x_k1: &[T; NX],
        u: &[T; NU],
    ) -> [[T; NP]; NX] {
        let half = self.dt * T::lit(0.5);
        let mut out = [[T::zero(); NP]; NX];
        for (i, p) in self.params.iter().enumerate() {
            let (r, c) = (p.entry.row, p.entry.col);
            match p.entry.matrix {
                Matrix::A => {
                    for (row, o) in out.iter_mut().enumerate() {
                        let mut v = phi[row][r] * x_k[c];
                        if row == r {
                            v = v + x_k1[c];
                        }
                        o[i] = half * v;
                    }
                }
                Matrix::B => {
                    for (row, o) in out.iter_mut().enumerate() {
                        o[i] = psi[row][r] * u[c];
                    }
                }
            }
        }
        out
    }

    /// The input the plant sees over the step, on average, for the command `u` held from
    /// now: the commands of the last steps delayed by [`Settings::input_delay_s`].
    fn delayed<F>(
        &self,
        st: &mut IdentifierState<T, F, NX, NU, NZ, NP, N>,
        u: &[T; NU],
    ) -> [T; NU] {
        st.u_hist.copy_within(..MAX_INPUT_DELAY_STEPS + 1, 1);
        st.u_hist[0] = *u;
        st.u_count = (st.u_count + 1).min(MAX_INPUT_DELAY_STEPS + 2);
        let steps = self.settings.input_delay_s / self.dt;
        let n = st.u_count;
        core::array::from_fn(|i| delayed_input(|back| st.u_hist[back.min(n - 1)][i], steps))
    }

    /// Time update of `st` over one fine step Dt with input `u` held constant (seed paper
    /// eqs. (5), (6), Fig. 9); at a batch time the fold of Fig. 9. All-or-nothing: `st` is
    /// unchanged when an error is returned.
    pub fn step<F: FoldableFilter<T, N>>(
        &self,
        st: &mut IdentifierState<T, F, NX, NU, NZ, NP, N>,
        u: &[T; NU],
    ) -> Result<(), IdentError> {
        if let Some(index) = u.iter().position(|v| !v.is_finite()) {
            return Err(IdentError::NonFiniteInput { index });
        }
        let mut next = st.clone();
        self.step_inner(&mut next, u)?;
        *st = next;
        Ok(())
    }

    fn step_inner<F: FoldableFilter<T, N>>(
        &self,
        st: &mut IdentifierState<T, F, NX, NU, NZ, NP, N>,
        u: &[T; NU],
    ) -> Result<(), IdentError> {
        if self.settings.scheme == Scheme::PerMeasurement && st.steps > 0 {
            self.fold(st)?;
        }
        let x_k = st.x_nom;
        let u = &self.delayed(st, u);
        let bu = b_times(&st.b, u);
        let pbu = mat_vec(&st.psi, &bu);
        let mut x_k1 = mat_vec(&st.phi, &x_k);
        for i in 0..NX {
            x_k1[i] = x_k1[i] + pbu[i];
        }
        let pxp = self.phi_xp(&st.phi, &st.psi, &x_k, &x_k1, u);
        let mut phi_aug = [[T::zero(); N]; N];
        for i in 0..NX {
            phi_aug[i][..NX].copy_from_slice(&st.phi[i]);
            phi_aug[i][NX..].copy_from_slice(&pxp[i]);
        }
        for (i, row) in phi_aug.iter_mut().enumerate().skip(NX) {
            row[i] = T::one();
        }
        let n_w = self.model.n_w;
        st.filter
            .predict(&phi_aug, &st.g[..n_w], &self.model.q[..n_w])?;
        let mut xs = *st.filter.x();
        for i in 0..NX {
            x_k1[i] = x_k1[i] + xs[i];
            xs[i] = T::zero();
        }
        if let Some(index) = x_k1.iter().position(|v| !v.is_finite()) {
            return Err(IdentError::Filter(FilterError::NonFinite {
                operand: crate::ud::Operand::X,
                index,
            }));
        }
        st.filter.set_state(xs)?;
        st.x_nom = x_k1;
        st.steps += 1;
        st.k += 1;
        if self.settings.scheme == Scheme::BatchSequential && st.k >= self.settings.fine_steps {
            st.k = 0;
            self.fold(st)?;
        }
        Ok(())
    }

    /// Measurement update of `st` at the current time (Fig. 8): each present output `z[i]` is
    /// processed as a scalar (Bierman's update on U-D factors for the paper's design), after the
    /// residual test y^2 <= gate^2 S with the full innovation variance S = h P h' + r (P of
    /// (delta-x, delta-p), so parameter uncertainty propagated into the states widens the
    /// gate); a rejected scalar changes nothing. delta-x is folded into the nominal afterwards;
    /// delta-p is held until the batch time. All-or-nothing: `st` is unchanged when an error
    /// is returned.
    ///
    /// Lock-out recovery (not in the paper): when output `i` has been rejected
    /// `reinit_after` times in a row, the nominal state has drifted away from the data and the
    /// gate would reject it forever. The measurement that makes the run that long is then
    /// used to re-initialize the states it measures: the variance of each state j with
    /// h_ij != 0 is increased by y^2 / (m h_ij^2) (m such states), so S grows by y^2, and the
    /// scalar is processed without the gate. The parameters, their covariance and the other
    /// states' variances are kept; the parameters move only through their correlation with
    /// the re-initialized states, by a gain reduced by S / (S + y^2).
    pub fn measure<F: FoldableFilter<T, N>>(
        &self,
        st: &mut IdentifierState<T, F, NX, NU, NZ, NP, N>,
        z: &[Option<T>; NZ],
    ) -> Result<MeasurementReport<T, NZ>, IdentError> {
        for (index, zi) in z.iter().enumerate() {
            if let Some(v) = zi {
                if !v.is_finite() {
                    return Err(IdentError::NonFiniteMeasurement { index });
                }
            }
        }
        let mut filter = st.filter.clone();
        let mut report = MeasurementReport {
            accepted: [None; NZ],
            y: [T::zero(); NZ],
            s: [T::zero(); NZ],
            reinitialized: [false; NZ],
        };
        let mut run = st.run;
        let (mut acc, mut rej, mut reinits) = (0u64, 0u64, 0u64);
        for i in 0..NZ {
            let Some(zi) = z[i] else { continue };
            let mut hx = T::zero();
            let mut h = [T::zero(); N];
            for j in 0..NX {
                hx = hx + self.model.h[i][j] * st.x_nom[j];
                h[j] = self.model.h[i][j];
            }
            let mut u = filter.update(zi - hx, &h, self.model.r[i], self.settings.gate_sigma)?;
            report.y[i] = u.y;
            report.s[i] = u.s;
            if !u.accepted {
                run[i] = run[i].saturating_add(1);
                if self.settings.reinit_after > 0 && run[i] >= self.settings.reinit_after {
                    self.inflate_measured(&mut filter, &h, u.y)?;
                    u = filter.update(zi - hx, &h, self.model.r[i], None)?;
                    report.reinitialized[i] = true;
                    reinits += 1;
                }
            }
            if u.accepted {
                run[i] = 0;
            }
            report.accepted[i] = Some(u.accepted);
            if u.accepted {
                acc += 1;
            } else {
                rej += 1;
            }
        }
        let mut xs = *filter.x();
        let mut x_nom = st.x_nom;
        for i in 0..NX {
            x_nom[i] = x_nom[i] + xs[i];
            xs[i] = T::zero();
        }
        filter.set_state(xs)?;
        st.filter = filter;
        st.x_nom = x_nom;
        st.accepted += acc;
        st.rejected += rej;
        st.run = run;
        st.reinits += reinits;
        Ok(report)
    }

    /// Adds y^2 / (m h_j^2) to the variance of each of the m states j with h_j != 0 (an
    /// identity time update with one noise column per such state, which keeps the U-D
    /// factors and the parameter block intact).
    fn inflate_measured<F: FoldableFilter<T, N>>(
        &self,
        filter: &mut F,
        h: &[T; N],
        y: T,
    ) -> Result<(), IdentError> {
        let mut cols = [[T::zero(); N]; NX];
        let mut q = [T::zero(); NX];
        let m = h[..NX].iter().filter(|v| **v != T::zero()).count();
        let mut k = 0;
        for j in 0..NX {
            if h[j] != T::zero() {
                cols[k][j] = T::one();
                q[k] = y * y / (T::lit(m as f64) * h[j] * h[j]);
                k += 1;
            }
        }
        let mut eye = [[T::zero(); N]; N];
        for (i, row) in eye.iter_mut().enumerate() {
            row[i] = T::one();
        }
        filter.predict(&eye, &cols[..k], &q[..k])?;
        Ok(())
    }

    /// The model with the parameters' entries of A, B at their `initial` values (the state's
    /// current A, B at p-bar are [`IdentifierState::linearization`]).
    pub fn model(&self) -> &LinearModel<T, NX, NU, NZ> {
        &self.model
    }

    /// The fine step Dt.
    pub fn dt(&self) -> T {
        self.dt
    }

    /// The settings.
    pub fn settings(&self) -> &Settings<T> {
        &self.settings
    }

    /// The parameter list.
    pub fn parameters(&self) -> &[ParameterSpec<T>; NP] {
        &self.params
    }
}

impl<T, F, const NX: usize, const NU: usize, const NZ: usize, const NP: usize, const N: usize>
    IdentifierState<T, F, NX, NU, NZ, NP, N>
where
    T: Real,
    F: FoldableFilter<T, N>,
{
    /// Current parameter estimates p-hat = p-bar + delta-p-hat (eq. (8)).
    pub fn estimate(&self) -> [T; NP] {
        let xs = self.filter.x();
        let mut p = self.p_bar;
        for i in 0..NP {
            p[i] = p[i] + xs[NX + i];
        }
        p
    }

    /// Standard deviations of the parameter estimates (from the factors for U-D).
    pub fn sigma(&self) -> [T; NP] {
        let mut s = [T::zero(); NP];
        for (i, si) in s.iter_mut().enumerate() {
            let mut v = [T::zero(); N];
            v[NX + i] = T::one();
            *si = self.filter.variance_along(&v).max(T::zero()).sqrt();
        }
        s
    }

    /// Parameter error covariance block (NP x NP).
    pub fn parameter_covariance(&self) -> [[T; NP]; NP] {
        let c = self.filter.covariance();
        let mut out = [[T::zero(); NP]; NP];
        for i in 0..NP {
            for j in 0..NP {
                out[i][j] = c[NX + i][NX + j];
            }
        }
        out
    }

    /// Current state estimate x-hat = x_k + delta-x-hat (eq. (8); delta-x is kept folded).
    pub fn state(&self) -> [T; NX] {
        let xs = self.filter.x();
        let mut x = self.x_nom;
        for i in 0..NX {
            x[i] = x[i] + xs[i];
        }
        x
    }

    /// Standard deviations of the state estimate.
    pub fn state_sigma(&self) -> [T; NX] {
        let mut s = [T::zero(); NX];
        for (i, si) in s.iter_mut().enumerate() {
            let mut v = [T::zero(); N];
            v[i] = T::one();
            *si = self.filter.variance_along(&v).max(T::zero()).sqrt();
        }
        s
    }

    /// The nominal p-bar in force over the current batch.
    pub fn nominal(&self) -> &[T; NP] {
        &self.p_bar
    }

    /// A and B at the current nominal p-bar (eqs. (3a), (3b)).
    pub fn linearization(&self) -> (&Mat<T, NX>, &[[T; NU]; NX]) {
        (&self.a, &self.b)
    }

    /// The covariance filter on (delta-x, delta-p).
    pub fn filter(&self) -> &F {
        &self.filter
    }

    /// Phi_x and Psi in force (eq. (4)).
    pub fn transition(&self) -> (&Mat<T, NX>, &Mat<T, NX>) {
        (&self.phi, &self.psi)
    }

    /// Fine steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Folds done (batch times for the paper's scheme).
    pub fn folds(&self) -> u64 {
        self.folds
    }

    /// Scalar measurements accepted.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Scalar measurements rejected by the residual test (a re-initializing one is counted
    /// as accepted).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Lock-out re-initializations done (see [`Identifier::measure`]).
    pub fn reinits(&self) -> u64 {
        self.reinits
    }

    /// Per output, the current run of consecutive rejections.
    pub fn rejection_run(&self) -> &[u32; NZ] {
        &self.run
    }
}

/// The longest input delay the identifier holds, in fine steps ([`Settings::input_delay_s`]).
pub const MAX_INPUT_DELAY_STEPS: usize = 16;

/// The mean input over a fine step for a command series delayed by `steps` fine steps
/// (`steps` = m + f, 0 <= f < 1): (1 - f) u(m) + f u(m + 1), `u(back)` the command held
/// `back` steps before this one (0: this step's). A few operations, shared by the
/// identifier, its fit and the model simulation ([`Settings::input_delay_s`]).
pub fn delayed_input<T: Real>(u: impl Fn(usize) -> T, steps: T) -> T {
    let m = steps.floor();
    let f = steps - m;
    let m = m.wide() as usize;
    let now = u(m);
    if f == T::zero() {
        now
    } else {
        now + f * (u(m + 1) - now)
    }
}

fn validate_model<T: Real, const NX: usize, const NU: usize, const NZ: usize>(
    m: &LinearModel<T, NX, NU, NZ>,
) -> Result<(), IdentError> {
    if !m.a.iter().flatten().all(|v| v.is_finite()) {
        return Err(IdentError::Model("A must be finite"));
    }
    if !m.b.iter().flatten().all(|v| v.is_finite()) {
        return Err(IdentError::Model("B must be finite"));
    }
    if !m.gamma.iter().flatten().all(|v| v.is_finite()) {
        return Err(IdentError::Model("Gamma must be finite"));
    }
    if !m.h.iter().flatten().all(|v| v.is_finite()) {
        return Err(IdentError::Model("H must be finite"));
    }
    if m.n_w > NX {
        return Err(IdentError::Model("more process-noise inputs than states"));
    }
    if m.q.iter().any(|v| !v.is_finite() || *v < T::zero()) {
        return Err(IdentError::Model(
            "process noise variances must be finite and >= 0",
        ));
    }
    if m.r.iter().any(|v| !v.is_finite() || *v <= T::zero()) {
        return Err(IdentError::Model(
            "measurement noise variances must be finite and > 0",
        ));
    }
    Ok(())
}

//! Run-time sized access to the const-generic flight identifier.
//!
//! The flight code is sized at compile time; a model file is sized at run time. This module
//! picks the smallest compiled size that holds the model and pads it exactly: padded states
//! have zero rows and columns in A, no noise and no measurement (they never move); padded
//! inputs are always zero; padded parameters are entries of B on a padded input column (their
//! sensitivity Psi e_r u_c is identically zero, so they never couple to anything). The padded
//! filter therefore computes the same numbers as an exactly sized one, plus inert extras.

use super::model_file::{ModelSpec, MAX_INPUTS, MAX_OUTPUTS};
use ufss_flight::ident::{
    Entry, FoldableFilter, IdentError, Identifier, IdentifierState, LinearModel, Matrix,
    ParameterSpec, Scheme, Settings,
};
use ufss_flight::linalg::{phi_psi, LinalgError};
use ufss_flight::ud::{CovarianceForm, DenseFilter, UdFactors, UdFilter};
use ufss_flight::Real;

/// Padded input count (one more than the largest model, for the inert padded parameters).
pub const NU_PAD: usize = MAX_INPUTS + 1;
/// Padded output count.
pub const NZ_PAD: usize = MAX_OUTPUTS;

/// Word length of the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// IEEE double.
    F64,
    /// IEEE single.
    F32,
}

/// Covariance mechanization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Covariance {
    /// U-D factors (the paper's design).
    Ud,
    /// Conventional covariance P - K h P (baseline (b)).
    Conventional,
    /// Joseph-form covariance.
    Joseph,
}

/// How to build an identifier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdConfig {
    /// Batch-sequential (paper) or per-measurement EKF.
    pub scheme: Scheme,
    /// Covariance mechanization.
    pub covariance: Covariance,
    /// Word length.
    pub scalar: Scalar,
    /// Residual gate (None: accept everything).
    pub gate_sigma: Option<f64>,
    /// Lock-out recovery after this many consecutive rejections of one output (0: never).
    pub reinit_after: u32,
}

/// The identifier seen through f64 slices of the model's own sizes.
pub trait DynIdentifier: Send {
    /// One fine step with input `u` (length nu).
    fn step(&mut self, u: &[f64]) -> Result<(), IdentError>;
    /// One measurement time: `z` (length nz, NaN = missing); per output accepted flag out.
    fn measure(&mut self, z: &[f64], accepted: &mut [Option<bool>]) -> Result<(), IdentError>;
    /// Parameter estimates (np).
    fn estimate(&self, out: &mut [f64]);
    /// Parameter standard deviations (np).
    fn sigma(&self, out: &mut [f64]);
    /// Parameter covariance (np x np, row-major).
    fn parameter_covariance(&self, out: &mut [f64]);
    /// State estimate (nx).
    fn state(&self, out: &mut [f64]);
    /// Phi_x and Psi in force (nx x nx each, row-major).
    fn transition(&self, phi: &mut [f64], psi: &mut [f64]);
    /// Rejected scalar measurements.
    fn rejected(&self) -> u64;
    /// Lock-out re-initializations (see [`Identifier::measure`]).
    fn reinits(&self) -> u64;
    /// Per output (nz): whether the last measurement re-initialized the measured states.
    fn last_reinitialized(&self, out: &mut [bool]);
    /// Per output (nz): the last measurement's innovation y and its variance S (NaN when the
    /// output was missing).
    fn last_innovation(&self, y: &mut [f64], s: &mut [f64]);
}

/// The ground-side owner of one flight configuration and the one state it drives.
struct Wrap<T: Real, F, const NX: usize, const NP: usize, const N: usize> {
    id: Identifier<T, NX, NU_PAD, NZ_PAD, NP, N>,
    st: IdentifierState<T, F, NX, NU_PAD, NZ_PAD, NP, N>,
    nx: usize,
    nu: usize,
    nz: usize,
    np: usize,
    last_reinit: [bool; NZ_PAD],
    last_innovation: [(f64, f64); NZ_PAD],
}

impl<T, F, const NX: usize, const NP: usize, const N: usize> DynIdentifier for Wrap<T, F, NX, NP, N>
where
    T: Real,
    F: FoldableFilter<T, N> + Send,
{
    fn step(&mut self, u: &[f64]) -> Result<(), IdentError> {
        let mut up = [T::zero(); NU_PAD];
        for (d, s) in up.iter_mut().zip(u.iter().take(self.nu)) {
            *d = T::lit(*s);
        }
        self.id.step(&mut self.st, &up)
    }
    fn measure(&mut self, z: &[f64], accepted: &mut [Option<bool>]) -> Result<(), IdentError> {
        let mut zp = [None; NZ_PAD];
        for (d, s) in zp.iter_mut().zip(z.iter().take(self.nz)) {
            if !s.is_nan() {
                *d = Some(T::lit(*s));
            }
        }
        let r = self.id.measure(&mut self.st, &zp)?;
        self.last_reinit = r.reinitialized;
        for i in 0..NZ_PAD {
            self.last_innovation[i] = match (zp[i], r.accepted[i]) {
                (Some(_), Some(_)) => (r.y[i].wide(), r.s[i].wide()),
                _ => (f64::NAN, f64::NAN),
            };
        }
        for (a, b) in accepted.iter_mut().zip(r.accepted.iter()) {
            *a = *b;
        }
        Ok(())
    }
    fn estimate(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.st.estimate().iter().take(self.np)) {
            *o = v.wide();
        }
    }
    fn sigma(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.st.sigma().iter().take(self.np)) {
            *o = v.wide();
        }
    }
    fn parameter_covariance(&self, out: &mut [f64]) {
        let c = self.st.parameter_covariance();
        for i in 0..self.np {
            for j in 0..self.np {
                out[i * self.np + j] = c[i][j].wide();
            }
        }
    }
    fn state(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.st.state().iter().take(self.nx)) {
            *o = v.wide();
        }
    }
    fn transition(&self, phi: &mut [f64], psi: &mut [f64]) {
        let (p, s) = self.st.transition();
        for i in 0..self.nx {
            for j in 0..self.nx {
                phi[i * self.nx + j] = p[i][j].wide();
                psi[i * self.nx + j] = s[i][j].wide();
            }
        }
    }
    fn rejected(&self) -> u64 {
        self.st.rejected()
    }
    fn reinits(&self) -> u64 {
        self.st.reinits()
    }
    fn last_reinitialized(&self, out: &mut [bool]) {
        for (o, v) in out.iter_mut().zip(self.last_reinit.iter()) {
            *o = *v;
        }
    }
    fn last_innovation(&self, y: &mut [f64], s: &mut [f64]) {
        for i in 0..self.nz.min(y.len()).min(s.len()) {
            (y[i], s[i]) = self.last_innovation[i];
        }
    }
}

/// The padded flight model of a model file (A, B at their nominal values).
fn padded_model<T: Real, const NX: usize>(spec: &ModelSpec) -> LinearModel<T, NX, NU_PAD, NZ_PAD> {
    let mut m = LinearModel::<T, NX, NU_PAD, NZ_PAD>::zeros();
    for i in 0..spec.nx() {
        for j in 0..spec.nx() {
            m.a[i][j] = T::lit(spec.a[i][j]);
        }
        for j in 0..spec.nu() {
            m.b[i][j] = T::lit(spec.b[i][j]);
        }
    }
    for (k, &(state, sigma)) in spec.process_noise.iter().enumerate() {
        m.gamma[k][state] = T::one();
        m.q[k] = T::lit(sigma * sigma);
    }
    m.n_w = spec.process_noise.len();
    for i in 0..spec.nz() {
        for j in 0..spec.nx() {
            m.h[i][j] = T::lit(spec.h[i][j]);
        }
        m.r[i] = T::lit(spec.measurement_sigma[i] * spec.measurement_sigma[i]);
    }
    m
}

fn build_typed<T, F, const NX: usize, const NP: usize, const N: usize>(
    spec: &ModelSpec,
    cfg: &IdConfig,
    x0: &[f64],
    prior: Option<&Prior<'_>>,
    make: impl FnOnce([T; N], [[T; N]; N]) -> Result<F, ufss_flight::ud::FilterError>,
) -> Result<Box<dyn DynIdentifier>, IdentError>
where
    T: Real,
    F: FoldableFilter<T, N> + Send + 'static,
{
    let model = padded_model::<T, NX>(spec);
    let nu = spec.nu();
    let mut params = [ParameterSpec {
        entry: Entry::new(Matrix::B, 0, nu),
        initial: T::zero(),
        sigma: T::one(),
        tau_s: T::infinity(),
    }; NP];
    for (k, p) in params.iter_mut().enumerate() {
        if let Some(q) = spec.parameters.get(k) {
            *p = ParameterSpec {
                entry: q.entry,
                initial: T::lit(prior.map_or(q.initial, |pr| pr.estimate[k])),
                sigma: T::lit(q.sigma),
                tau_s: T::lit(q.tau_s),
            };
        } else {
            p.entry = Entry::new(Matrix::B, k, nu);
        }
    }
    let settings = Settings {
        batch_s: T::lit(spec.batch_s),
        fine_steps: spec.fine_steps,
        gate_sigma: cfg.gate_sigma.map(T::lit),
        scheme: cfg.scheme,
        reinit_after: cfg.reinit_after,
        input_delay_s: T::lit(spec.input_delay_s),
    };
    let mut xs = [T::zero(); NX];
    let mut xv = [T::one(); NX];
    for i in 0..spec.nx() {
        xs[i] = T::lit(x0.get(i).copied().unwrap_or(0.0));
        xv[i] = T::lit(spec.initial_state_sigma[i] * spec.initial_state_sigma[i]);
    }
    let id = Identifier::new(model, params, settings)?;
    let np = spec.np();
    let st = id.init(xs, xv, |x, var| {
        // Initial covariance: diagonal (eq. (7)), the parameter block replaced by a carried one.
        let mut p = [[T::zero(); N]; N];
        for i in 0..N {
            p[i][i] = var[i];
        }
        if let Some(pr) = prior {
            for i in 0..np {
                for j in 0..np {
                    p[NX + i][NX + j] = T::lit(pr.covariance[i * np + j]);
                }
            }
        }
        make(x, p)
    })?;
    Ok(Box::new(Wrap {
        id,
        st,
        nx: spec.nx(),
        nu,
        nz: spec.nz(),
        np: spec.np(),
        last_reinit: [false; NZ_PAD],
        last_innovation: [(f64::NAN, f64::NAN); NZ_PAD],
    }))
}

fn build_scalar<T: Real, const NX: usize, const NP: usize, const N: usize>(
    spec: &ModelSpec,
    cfg: &IdConfig,
    x0: &[f64],
    prior: Option<&Prior<'_>>,
) -> Result<Box<dyn DynIdentifier>, IdentError> {
    match cfg.covariance {
        Covariance::Ud => {
            build_typed::<T, UdFilter<T, N>, NX, NP, N>(spec, cfg, x0, prior, |x, p| {
                UdFilter::from_factors(x, UdFactors::factorize(&p)?)
            })
        }
        Covariance::Conventional | Covariance::Joseph => {
            let form = if cfg.covariance == Covariance::Joseph {
                CovarianceForm::Joseph
            } else {
                CovarianceForm::Conventional
            };
            build_typed::<T, DenseFilter<T, N>, NX, NP, N>(spec, cfg, x0, prior, |x, p| {
                DenseFilter::new(x, &p, form)
            })
        }
    }
}

fn build_sized<const NX: usize, const NP: usize, const N: usize>(
    spec: &ModelSpec,
    cfg: &IdConfig,
    x0: &[f64],
    prior: Option<&Prior<'_>>,
) -> Result<Box<dyn DynIdentifier>, IdentError> {
    match cfg.scalar {
        Scalar::F64 => build_scalar::<f64, NX, NP, N>(spec, cfg, x0, prior),
        Scalar::F32 => build_scalar::<f32, NX, NP, N>(spec, cfg, x0, prior),
    }
}

/// Parameters carried into a fresh identifier (a new log segment): the estimate becomes
/// p-bar(t0) and the covariance the initial parameter block of eq. (7), cross terms with the
/// (re-initialized) state zero.
#[derive(Clone, Copy, Debug)]
pub struct Prior<'a> {
    /// Parameter estimates (np).
    pub estimate: &'a [f64],
    /// Parameter covariance (np x np, row-major).
    pub covariance: &'a [f64],
}

/// Builds the identifier for a model file at initial state `x0` (length nx). Sizes are
/// dispatched to (states, parameters) in {5, 12} x {2, 3, 6}.
pub fn build(
    spec: &ModelSpec,
    cfg: &IdConfig,
    x0: &[f64],
) -> Result<Box<dyn DynIdentifier>, IdentError> {
    build_with_prior(spec, cfg, x0, None)
}

/// [`build`] with the parameters' initial values and covariance taken from `prior` instead of
/// the model file (a new segment of a log carrying what the previous ones taught).
pub fn build_with_prior(
    spec: &ModelSpec,
    cfg: &IdConfig,
    x0: &[f64],
    prior: Option<&Prior<'_>>,
) -> Result<Box<dyn DynIdentifier>, IdentError> {
    let (nx, np) = (spec.nx(), spec.np());
    if let Some(pr) = prior {
        if pr.estimate.len() != np || pr.covariance.len() != np * np {
            return Err(IdentError::Model(
                "carried prior does not match the parameter count",
            ));
        }
    }
    macro_rules! pick {
        ($(($a:literal, $b:literal, $c:literal)),*) => {
            $( if nx <= $a && np <= $b {
                return build_sized::<$a, $b, $c>(spec, cfg, x0, prior);
            } )*
        };
    }
    pick!(
        (5, 2, 7),
        (5, 3, 8),
        (5, 6, 11),
        (12, 2, 14),
        (12, 3, 15),
        (12, 6, 18)
    );
    Err(IdentError::Model(
        "model too large for the compiled sizes (12 states, 6 parameters)",
    ))
}

/// A pair of run-time sized matrices (Phi, Psi).
pub type MatrixPair = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// Phi = exp(A dt), Psi = int_0^dt exp(A s) ds for a run-time sized A (padded to 5 or 12).
pub fn transition(a: &[Vec<f64>], dt: f64) -> Result<MatrixPair, LinalgError> {
    fn sized<const M: usize>(a: &[Vec<f64>], dt: f64) -> Result<MatrixPair, LinalgError> {
        let n = a.len();
        let mut m = [[0.0; M]; M];
        for i in 0..n {
            for j in 0..n {
                m[i][j] = a[i][j];
            }
        }
        let (p, s) = phi_psi(&m, dt)?;
        Ok((
            p[..n].iter().map(|r| r[..n].to_vec()).collect(),
            s[..n].iter().map(|r| r[..n].to_vec()).collect(),
        ))
    }
    if a.len() <= 5 {
        sized::<5>(a, dt)
    } else if a.len() <= 12 {
        sized::<12>(a, dt)
    } else {
        Err(LinalgError::TooLarge)
    }
}

//! Runtime-sized access to the flight filters, for ground tools and the Python bindings.
//!
//! The flight code is sized at compile time (const generics). Ground tools often learn the size
//! from data, so [`AnyFilter`] picks the instantiation for the requested size (1 to
//! [`MAX_STATES`]), word (f64 or f32) and covariance form at run time and takes row-major `f64`
//! slices, converting to the filter's word at the edge. [`AnyFilter::run`] runs a whole
//! predict/update sequence in one call.

use std::fmt;
use ufss_flight::ud::{
    CovarianceFilter, CovarianceForm, DenseFilter, FilterError, Operand, ScalarUpdate, UdFactors,
    UdFilter, MAX_MEASUREMENTS,
};
use ufss_flight::Real;

/// The largest state dimension [`AnyFilter`] instantiates.
pub const MAX_STATES: usize = 16;

/// Which covariance mechanization a filter uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mechanization {
    /// U-D factors (Bierman/Thornton).
    UD,
    /// Covariance matrix, P - K h P.
    Conventional,
    /// Covariance matrix, Joseph form.
    Joseph,
}

impl Mechanization {
    /// Lower-case name (`"ud"`, `"conventional"`, `"joseph"`).
    pub fn name(self) -> &'static str {
        match self {
            Mechanization::UD => "ud",
            Mechanization::Conventional => "conventional",
            Mechanization::Joseph => "joseph",
        }
    }
}

/// The filter word.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Word {
    /// IEEE double.
    F64,
    /// IEEE single.
    F32,
}

impl Word {
    /// Parses `"f64"` / `"f32"` (also `"float64"`, `"float32"`, `"double"`, `"single"`).
    pub fn parse(s: &str) -> Option<Word> {
        match s {
            "f64" | "float64" | "double" => Some(Word::F64),
            "f32" | "float32" | "single" => Some(Word::F32),
            _ => None,
        }
    }

    /// `"f64"` or `"f32"`.
    pub fn name(self) -> &'static str {
        match self {
            Word::F64 => "f64",
            Word::F32 => "f32",
        }
    }
}

/// Why a runtime-sized call was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyError {
    /// The flight filter refused (state unchanged).
    Filter(FilterError),
    /// The flight filter refused at step `step` of a sequence run; steps before it were
    /// applied and their outputs written.
    AtStep {
        /// Zero-based step index.
        step: usize,
        /// The refusal.
        error: FilterError,
    },
    /// A size outside what is instantiated.
    Size {
        /// What was sized.
        what: &'static str,
        /// The size given.
        found: usize,
        /// The largest allowed.
        max: usize,
    },
    /// An operation not offered by this mechanization (e.g. U-D factors of a dense filter).
    Unsupported(&'static str),
}

impl fmt::Display for AnyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnyError::Filter(e) => write!(f, "{e}"),
            AnyError::AtStep { step, error } => write!(f, "step {step}: {error}"),
            AnyError::Size { what, found, max } => {
                write!(f, "{what}: {found} given, allowed 1 to {max}")
            }
            AnyError::Unsupported(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for AnyError {}

impl From<FilterError> for AnyError {
    fn from(e: FilterError) -> Self {
        AnyError::Filter(e)
    }
}

/// A per-step series in a [`Sequence`]: either one value used at every step (`per_step =
/// false`) or `steps` consecutive blocks of `block` values.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    /// The values, row-major.
    pub data: &'a [f64],
    /// True when `data` holds one block per step.
    pub per_step: bool,
}

impl<'a> Series<'a> {
    /// A series constant over the run.
    pub fn constant(data: &'a [f64]) -> Self {
        Self {
            data,
            per_step: false,
        }
    }

    /// A series with one block per step.
    pub fn per_step(data: &'a [f64]) -> Self {
        Self {
            data,
            per_step: true,
        }
    }

    fn at(&self, k: usize, block: usize) -> &'a [f64] {
        if self.per_step {
            &self.data[k * block..(k + 1) * block]
        } else {
            &self.data[..block]
        }
    }

    fn check(&self, steps: usize, block: usize, operand: Operand) -> Result<(), AnyError> {
        let want = if self.per_step { steps * block } else { block };
        if self.data.len() != want {
            return Err(FilterError::Dimension {
                operand,
                expected: want,
                found: self.data.len(),
            }
            .into());
        }
        Ok(())
    }
}

/// A whole filter run: at each step `predict(Phi, G, q)` then the `m` measurements of `z`
/// (rows of H, diagonal noise r) as sequential scalars with the optional gate; FilterPy's
/// predict-then-update order.
#[derive(Clone, Copy, Debug)]
pub struct Sequence<'a> {
    /// Number of steps.
    pub steps: usize,
    /// Number of process-noise inputs r (columns of G).
    pub noise_inputs: usize,
    /// Number of measurements per step m.
    pub measurements: usize,
    /// Transition matrices (n x n).
    pub phi: Series<'a>,
    /// Noise input matrices (n x r, row-major).
    pub g: Series<'a>,
    /// Process-noise variances (r).
    pub q: Series<'a>,
    /// Measurements, steps x m (always per step).
    pub z: &'a [f64],
    /// Measurement matrices (m x n).
    pub h: Series<'a>,
    /// Measurement-noise variances (m).
    pub r: Series<'a>,
    /// Optional mask, steps x m: false skips that measurement.
    pub valid: Option<&'a [bool]>,
    /// Residual gate in standard deviations.
    pub gate: Option<f64>,
}

/// Outputs of [`AnyFilter::run`], each `steps x ...` row-major, after each step's updates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunOutput {
    /// State estimates, steps x n.
    pub x: Vec<f64>,
    /// Covariance diagonals, steps x n.
    pub p_diag: Vec<f64>,
    /// Full covariances, steps x n x n (only when asked for).
    pub p: Option<Vec<f64>>,
    /// Innovations, steps x m (NaN where masked).
    pub y: Vec<f64>,
    /// Innovation variances, steps x m (NaN where masked).
    pub s: Vec<f64>,
    /// Accepted by the gate, steps x m (false where masked).
    pub accepted: Vec<bool>,
}

trait Dyn: Send + Sync {
    fn n(&self) -> usize;
    fn x(&self) -> Vec<f64>;
    fn p(&self) -> Vec<f64>;
    fn ud(&self) -> Option<(Vec<f64>, Vec<f64>)>;
    fn variance_along(&self, v: &[f64]) -> f64;
    fn predict(
        &mut self,
        phi: &[f64],
        g: &[f64],
        r: usize,
        q: &[f64],
        full: bool,
    ) -> Result<(), FilterError>;
    fn update(
        &mut self,
        z: &[f64],
        h: &[f64],
        r: &[f64],
        full: bool,
        gate: Option<f64>,
        out: &mut [ScalarUpdate<f64>],
    ) -> Result<(), FilterError>;
    fn markov(
        &mut self,
        idx: &[usize],
        tau: &[f64],
        sigma: &[f64],
        dt: f64,
    ) -> Result<(), FilterError>;
    fn run(
        &mut self,
        seq: &Sequence<'_>,
        out: &mut RunOutput,
        full_p: bool,
    ) -> Result<(), AnyError>;
    fn boxed_clone(&self) -> Box<dyn Dyn>;
}

struct Typed<T, const N: usize, F> {
    f: F,
    _word: std::marker::PhantomData<T>,
}

fn vec_of<T: Real, const N: usize>(s: &[f64]) -> [T; N] {
    let mut a = [T::zero(); N];
    for (d, &v) in a.iter_mut().zip(s) {
        *d = T::lit(v);
    }
    a
}

fn mat_of<T: Real, const N: usize>(s: &[f64]) -> [[T; N]; N] {
    let mut a = [[T::zero(); N]; N];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, d) in row.iter_mut().enumerate() {
            *d = T::lit(s[i * N + j]);
        }
    }
    a
}

/// Columns of an n x r row-major G (r <= n, else left to the filter to refuse).
fn columns_of<T: Real, const N: usize>(g: &[f64], r: usize) -> [[T; N]; N] {
    let mut c = [[T::zero(); N]; N];
    for k in 0..r.min(N) {
        for i in 0..N {
            c[k][i] = T::lit(g[i * r + k]);
        }
    }
    c
}

fn rows_of<T: Real, const N: usize>(h: &[f64], m: usize) -> Vec<[T; N]> {
    (0..m)
        .map(|a| vec_of::<T, N>(&h[a * N..(a + 1) * N]))
        .collect()
}

fn flat<T: Real, const N: usize>(m: &[[T; N]; N]) -> Vec<f64> {
    m.iter().flat_map(|r| r.iter().map(|v| v.wide())).collect()
}

fn widen(u: ScalarUpdate<impl Real>) -> ScalarUpdate<f64> {
    ScalarUpdate {
        accepted: u.accepted,
        y: u.y.wide(),
        s: u.s.wide(),
    }
}

fn lits<T: Real>(s: &[f64]) -> Vec<T> {
    s.iter().map(|&v| T::lit(v)).collect()
}

fn len_check(operand: Operand, expected: usize, found: usize) -> Result<(), FilterError> {
    if expected == found {
        Ok(())
    } else {
        Err(FilterError::Dimension {
            operand,
            expected,
            found,
        })
    }
}

trait Factors<T, const N: usize> {
    fn ud_factors(&self) -> Option<&UdFactors<T, N>>;
}

impl<T: Real, const N: usize> Factors<T, N> for UdFilter<T, N> {
    fn ud_factors(&self) -> Option<&UdFactors<T, N>> {
        Some(self.factors())
    }
}

impl<T: Real, const N: usize> Factors<T, N> for DenseFilter<T, N> {
    fn ud_factors(&self) -> Option<&UdFactors<T, N>> {
        None
    }
}

impl<T, const N: usize, F> Dyn for Typed<T, N, F>
where
    T: Real,
    F: CovarianceFilter<T, N> + Factors<T, N> + Send + Sync + 'static,
{
    fn n(&self) -> usize {
        N
    }

    fn x(&self) -> Vec<f64> {
        self.f.x().iter().map(|v| v.wide()).collect()
    }

    fn p(&self) -> Vec<f64> {
        flat(&self.f.covariance())
    }

    fn ud(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        self.f
            .ud_factors()
            .map(|u| (flat(u.u()), u.d().iter().map(|v| v.wide()).collect()))
    }

    fn variance_along(&self, v: &[f64]) -> f64 {
        self.f.variance_along(&vec_of::<T, N>(v)).wide()
    }

    fn predict(
        &mut self,
        phi: &[f64],
        g: &[f64],
        r: usize,
        q: &[f64],
        full: bool,
    ) -> Result<(), FilterError> {
        len_check(Operand::Phi, N * N, phi.len())?;
        len_check(Operand::G, N * r, g.len())?;
        if r > N {
            return Err(FilterError::TooMany {
                operand: Operand::G,
                limit: N,
                found: r,
            });
        }
        let cols = columns_of::<T, N>(g, r);
        // q (r <= n variances or an r x r covariance) on the stack: a per-step call from
        // Python allocates nothing here.
        let mut stack = [[T::zero(); N]; N];
        let heap;
        let q: &[T] = if q.len() <= N * N {
            let flat = stack.as_flattened_mut();
            for (d, &v) in flat.iter_mut().zip(q) {
                *d = T::lit(v);
            }
            &flat[..q.len()]
        } else {
            heap = lits::<T>(q);
            &heap
        };
        if full {
            self.f.predict_correlated(&mat_of(phi), &cols[..r], q)
        } else {
            self.f.predict(&mat_of(phi), &cols[..r], q)
        }
    }

    fn update(
        &mut self,
        z: &[f64],
        h: &[f64],
        r: &[f64],
        full: bool,
        gate: Option<f64>,
        out: &mut [ScalarUpdate<f64>],
    ) -> Result<(), FilterError> {
        let m = z.len();
        len_check(Operand::H, m * N, h.len())?;
        len_check(Operand::Z, m, out.len())?;
        let gate = gate.map(T::lit);
        if m <= MAX_MEASUREMENTS && r.len() <= MAX_MEASUREMENTS * MAX_MEASUREMENTS {
            // Up to 16 measurements (the flight code's bound for a correlated update) on the
            // stack: a per-step call from Python allocates nothing here.
            let mut rows = [[T::zero(); N]; MAX_MEASUREMENTS];
            for (a, row) in rows[..m].iter_mut().enumerate() {
                *row = vec_of::<T, N>(&h[a * N..(a + 1) * N]);
            }
            let mut zz = [T::zero(); MAX_MEASUREMENTS];
            let mut res = [ScalarUpdate::<T>::default(); MAX_MEASUREMENTS];
            for (d, &v) in zz.iter_mut().zip(z) {
                *d = T::lit(v);
            }
            // m variances in a small buffer; only a full m x m covariance takes the large one.
            let mut diag = [T::zero(); MAX_MEASUREMENTS];
            let mut cov;
            let rr: &mut [T] = if r.len() <= MAX_MEASUREMENTS {
                &mut diag
            } else {
                cov = [T::zero(); MAX_MEASUREMENTS * MAX_MEASUREMENTS];
                &mut cov
            };
            for (d, &v) in rr.iter_mut().zip(r) {
                *d = T::lit(v);
            }
            let (z, r, res) = (&zz[..m], &rr[..r.len()], &mut res[..m]);
            if full {
                self.f.update_correlated(z, &rows[..m], r, gate, res)?;
            } else {
                self.f.update_vector(z, &rows[..m], r, gate, res)?;
            }
            for (o, u) in out.iter_mut().zip(res.iter()) {
                *o = widen(*u);
            }
        } else {
            let rows = rows_of::<T, N>(h, m);
            let mut res = vec![ScalarUpdate::<T>::default(); m];
            let (z, r) = (lits::<T>(z), lits::<T>(r));
            if full {
                self.f.update_correlated(&z, &rows, &r, gate, &mut res)?;
            } else {
                self.f.update_vector(&z, &rows, &r, gate, &mut res)?;
            }
            for (o, u) in out.iter_mut().zip(res) {
                *o = widen(u);
            }
        }
        Ok(())
    }

    fn markov(
        &mut self,
        idx: &[usize],
        tau: &[f64],
        sigma: &[f64],
        dt: f64,
    ) -> Result<(), FilterError> {
        self.f
            .markov_decay(idx, &lits::<T>(tau), &lits::<T>(sigma), T::lit(dt))
    }

    fn run(
        &mut self,
        seq: &Sequence<'_>,
        out: &mut RunOutput,
        full_p: bool,
    ) -> Result<(), AnyError> {
        let (steps, r, m) = (seq.steps, seq.noise_inputs, seq.measurements);
        seq.phi.check(steps, N * N, Operand::Phi)?;
        seq.g.check(steps, N * r, Operand::G)?;
        seq.q.check(steps, r, Operand::Q)?;
        seq.h.check(steps, m * N, Operand::H)?;
        seq.r.check(steps, m, Operand::R)?;
        len_check(Operand::Z, steps * m, seq.z.len())?;
        if let Some(v) = seq.valid {
            len_check(Operand::Z, steps * m, v.len())?;
        }
        if r > N {
            return Err(AnyError::Size {
                what: "G columns",
                found: r,
                max: N,
            });
        }
        // Noise variances are checked whole up front, so an error names the element as the
        // caller laid it out (the per-step calls would see one element at a time).
        for (operand, data, positive) in [
            (Operand::R, seq.r.data, true),
            (Operand::Q, seq.q.data, false),
        ] {
            if let Some(index) = data.iter().position(|v| !v.is_finite()) {
                return Err(FilterError::NonFinite { operand, index }.into());
            }
            if let Some(index) = data
                .iter()
                .position(|&v| if positive { v <= 0.0 } else { v < 0.0 })
            {
                return Err(if positive {
                    FilterError::NotPositive { operand, index }
                } else {
                    FilterError::Negative { operand, index }
                }
                .into());
            }
        }
        *out = RunOutput {
            x: Vec::with_capacity(steps * N),
            p_diag: Vec::with_capacity(steps * N),
            p: full_p.then(|| Vec::with_capacity(steps * N * N)),
            y: Vec::with_capacity(steps * m),
            s: Vec::with_capacity(steps * m),
            accepted: Vec::with_capacity(steps * m),
        };
        // Constant inputs are converted once, per-step ones at their step.
        let mut phi = mat_of::<T, N>(seq.phi.at(0, N * N));
        let mut g = columns_of::<T, N>(seq.g.at(0, N * r), r);
        let mut q = vec_of::<T, N>(seq.q.at(0, r));
        let mut h = rows_of::<T, N>(seq.h.at(0, m * N), m);
        let mut rr = lits::<T>(seq.r.at(0, m));
        let gate = seq.gate.map(T::lit);
        for k in 0..steps {
            if seq.phi.per_step {
                phi = mat_of::<T, N>(seq.phi.at(k, N * N));
            }
            if seq.g.per_step {
                g = columns_of::<T, N>(seq.g.at(k, N * r), r);
            }
            if seq.q.per_step {
                q = vec_of::<T, N>(seq.q.at(k, r));
            }
            if seq.h.per_step {
                let hk = seq.h.at(k, m * N);
                for (a, row) in h.iter_mut().enumerate() {
                    *row = vec_of::<T, N>(&hk[a * N..(a + 1) * N]);
                }
            }
            if seq.r.per_step {
                for (d, &v) in rr.iter_mut().zip(seq.r.at(k, m)) {
                    *d = T::lit(v);
                }
            }
            let at = |error| AnyError::AtStep { step: k, error };
            self.f.predict(&phi, &g[..r], &q[..r]).map_err(at)?;
            for a in 0..m {
                if seq.valid.is_some_and(|v| !v[k * m + a]) {
                    out.y.push(f64::NAN);
                    out.s.push(f64::NAN);
                    out.accepted.push(false);
                    continue;
                }
                let u = self
                    .f
                    .update(T::lit(seq.z[k * m + a]), &h[a], rr[a], gate)
                    .map_err(at)?;
                out.y.push(u.y.wide());
                out.s.push(u.s.wide());
                out.accepted.push(u.accepted);
            }
            out.x.extend(self.f.x().iter().map(|v| v.wide()));
            out.p_diag
                .extend(self.f.covariance_diagonal().iter().map(|v| v.wide()));
            if let Some(p) = out.p.as_mut() {
                p.extend(
                    self.f
                        .covariance()
                        .iter()
                        .flat_map(|r| r.iter().map(|v| v.wide())),
                );
            }
        }
        Ok(())
    }

    fn boxed_clone(&self) -> Box<dyn Dyn> {
        Box::new(Typed::<T, N, F> {
            f: self.f.clone(),
            _word: std::marker::PhantomData,
        })
    }
}

/// A flight filter of runtime size, word and mechanization.
pub struct AnyFilter {
    inner: Box<dyn Dyn>,
    word: Word,
    kind: Mechanization,
}

impl Clone for AnyFilter {
    fn clone(&self) -> Self {
        Self {
            inner: self.inner.boxed_clone(),
            word: self.word,
            kind: self.kind,
        }
    }
}

impl fmt::Debug for AnyFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("AnyFilter")
            .field("n", &self.n())
            .field("word", &self.word)
            .field("kind", &self.kind)
            .field("x", &self.x())
            .finish()
    }
}

fn build<T: Real, const N: usize>(
    kind: Mechanization,
    x: &[f64],
    p: &[f64],
    d: Option<&[f64]>,
) -> Result<Box<dyn Dyn>, FilterError> {
    let xv = vec_of::<T, N>(x);
    let pm = mat_of::<T, N>(p);
    Ok(match (kind, d) {
        (Mechanization::UD, Some(d)) => Box::new(Typed::<T, N, _> {
            // Restore from factors: `p` holds U, `d` holds D (exactly, no re-factorization).
            f: UdFilter::from_factors(xv, UdFactors::from_parts(pm, vec_of::<T, N>(d)))?,
            _word: std::marker::PhantomData,
        }),
        (Mechanization::UD, None) => Box::new(Typed::<T, N, _> {
            f: UdFilter::new(xv, &pm)?,
            _word: std::marker::PhantomData,
        }),
        (form, _) => {
            let form = if form == Mechanization::Joseph {
                CovarianceForm::Joseph
            } else {
                CovarianceForm::Conventional
            };
            Box::new(Typed::<T, N, _> {
                f: DenseFilter::new(xv, &pm, form)?,
                _word: std::marker::PhantomData,
            })
        }
    })
}

macro_rules! dispatch {
    ($n:expr, $word:expr, $f:ident $args:tt; $($k:literal)*) => {
        match ($n, $word) {
            $(
                ($k, Word::F64) => $f::<f64, $k> $args,
                ($k, Word::F32) => $f::<f32, $k> $args,
            )*
            _ => unreachable!("size checked by the caller"),
        }
    };
}

impl AnyFilter {
    /// A filter with estimate `x` (n) and covariance `p` (n x n row-major).
    pub fn new(kind: Mechanization, word: Word, x: &[f64], p: &[f64]) -> Result<Self, AnyError> {
        let n = x.len();
        Self::check_size(n)?;
        len_check(Operand::P, n * n, p.len())?;
        let inner = dispatch!(n, word, build (kind, x, p, None);
            1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)?;
        Ok(Self { inner, word, kind })
    }

    /// A U-D filter restored from its factors exactly (U: n x n row-major, unit upper
    /// triangular; D: n, non-negative), as written by [`AnyFilter::ud`]: used for pickling.
    pub fn from_ud(word: Word, x: &[f64], u: &[f64], d: &[f64]) -> Result<Self, AnyError> {
        let n = x.len();
        Self::check_size(n)?;
        len_check(Operand::P, n * n, u.len())?;
        len_check(Operand::P, n, d.len())?;
        let inner = dispatch!(n, word, build (Mechanization::UD, x, u, Some(d));
            1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)?;
        Ok(Self {
            inner,
            word,
            kind: Mechanization::UD,
        })
    }

    fn check_size(n: usize) -> Result<(), AnyError> {
        if n == 0 || n > MAX_STATES {
            return Err(AnyError::Size {
                what: "state dimension",
                found: n,
                max: MAX_STATES,
            });
        }
        Ok(())
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.inner.n()
    }

    /// The filter word.
    pub fn word(&self) -> Word {
        self.word
    }

    /// The covariance mechanization.
    pub fn mechanization(&self) -> Mechanization {
        self.kind
    }

    /// State estimate.
    pub fn x(&self) -> Vec<f64> {
        self.inner.x()
    }

    /// Covariance, n x n row-major (rebuilt from the factors for U-D).
    pub fn p(&self) -> Vec<f64> {
        self.inner.p()
    }

    /// The U-D factors (U row-major, D), or `None` for a covariance-matrix filter.
    pub fn ud(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        self.inner.ud()
    }

    /// v' P v (from the factors for U-D).
    pub fn variance_along(&self, v: &[f64]) -> Result<f64, AnyError> {
        len_check(Operand::X, self.n(), v.len())?;
        Ok(self.inner.variance_along(v))
    }

    /// Time update x' = Phi x + G w; `q` is the r variances (`full = false`) or the r x r
    /// covariance (`full = true`); G is n x r row-major.
    pub fn predict(
        &mut self,
        phi: &[f64],
        g: &[f64],
        r: usize,
        q: &[f64],
        full: bool,
    ) -> Result<(), AnyError> {
        Ok(self.inner.predict(phi, g, r, q, full)?)
    }

    /// Measurement update with m = `z.len()` rows of H (m x n row-major); `r` is m variances
    /// (`full = false`, sequential scalars) or the m x m covariance (`full = true`,
    /// decorrelated first).
    pub fn update(
        &mut self,
        z: &[f64],
        h: &[f64],
        r: &[f64],
        full: bool,
        gate: Option<f64>,
    ) -> Result<Vec<ScalarUpdate<f64>>, AnyError> {
        let mut out = vec![ScalarUpdate::default(); z.len()];
        self.update_into(z, h, r, full, gate, &mut out)?;
        Ok(out)
    }

    /// [`AnyFilter::update`] into `out` (`z.len()` results), allocating nothing for up to
    /// 16 measurements.
    pub fn update_into(
        &mut self,
        z: &[f64],
        h: &[f64],
        r: &[f64],
        full: bool,
        gate: Option<f64>,
        out: &mut [ScalarUpdate<f64>],
    ) -> Result<(), AnyError> {
        Ok(self.inner.update(z, h, r, full, gate, out)?)
    }

    /// First-order Markov propagation of the states `idx` over `dt`.
    pub fn markov(
        &mut self,
        idx: &[usize],
        tau: &[f64],
        sigma: &[f64],
        dt: f64,
    ) -> Result<(), AnyError> {
        Ok(self.inner.markov(idx, tau, sigma, dt)?)
    }

    /// Runs a whole sequence (see [`Sequence`]); `full_p` also records every covariance.
    /// On a refusal at step k ([`AnyError::AtStep`]) the filter is where step k stopped (the
    /// refused call itself changed nothing) and no outputs are returned.
    pub fn run(&mut self, seq: &Sequence<'_>, full_p: bool) -> Result<RunOutput, AnyError> {
        let mut out = RunOutput::default();
        self.inner.run(seq, &mut out, full_p)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eye(n: usize) -> Vec<f64> {
        (0..n * n)
            .map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 })
            .collect()
    }

    #[test]
    fn sizes_outside_1_to_16_are_refused() {
        for n in [0usize, 17] {
            let e = AnyFilter::new(Mechanization::UD, Word::F64, &vec![0.0; n], &eye(n));
            assert_eq!(
                e.unwrap_err(),
                AnyError::Size {
                    what: "state dimension",
                    found: n,
                    max: MAX_STATES
                }
            );
        }
    }

    #[test]
    fn run_equals_step_by_step_for_every_size_and_word() {
        for n in 1..=MAX_STATES {
            for word in [Word::F64, Word::F32] {
                for kind in [
                    Mechanization::UD,
                    Mechanization::Conventional,
                    Mechanization::Joseph,
                ] {
                    let mut phi = eye(n);
                    for (k, v) in phi.iter_mut().enumerate() {
                        *v = 0.9 * *v + 0.01 * ((k % 3) as f64 - 1.0);
                    }
                    let g: Vec<f64> = (0..n).map(|i| if i == 0 { 1.0 } else { 0.1 }).collect();
                    let h: Vec<f64> = (0..n).map(|i| if i == n - 1 { 1.0 } else { 0.0 }).collect();
                    let z: Vec<f64> = (0..20).map(|k| (k as f64 * 0.3).sin()).collect();
                    let mut a = AnyFilter::new(kind, word, &vec![0.0; n], &eye(n)).unwrap();
                    let mut b = a.clone();
                    let seq = Sequence {
                        steps: 20,
                        noise_inputs: 1,
                        measurements: 1,
                        phi: Series::constant(&phi),
                        g: Series::constant(&g),
                        q: Series::constant(&[0.01]),
                        z: &z,
                        h: Series::constant(&h),
                        r: Series::constant(&[0.2]),
                        valid: None,
                        gate: Some(6.0),
                    };
                    let out = a.run(&seq, true).unwrap();
                    for (k, &zk) in z.iter().enumerate() {
                        b.predict(&phi, &g, 1, &[0.01], false).unwrap();
                        let u = b.update(&[zk], &h, &[0.2], false, Some(6.0)).unwrap();
                        assert_eq!(out.y[k], u[0].y);
                        assert_eq!(out.x[k * n..(k + 1) * n], b.x()[..]);
                    }
                    assert_eq!(out.p.unwrap()[19 * n * n..], b.p()[..]);
                    assert_eq!(a.x(), b.x());
                    assert_eq!(a.word(), word);
                    assert_eq!(a.mechanization(), kind);
                }
            }
        }
    }

    #[test]
    fn ud_restores_exactly_from_its_factors() {
        let mut f =
            AnyFilter::new(Mechanization::UD, Word::F32, &[0.1, 0.2, 0.3], &eye(3)).unwrap();
        f.update(&[0.5], &[1.0, 1.0, 0.0], &[0.3], false, None)
            .unwrap();
        let (u, d) = f.ud().unwrap();
        let g = AnyFilter::from_ud(Word::F32, &f.x(), &u, &d).unwrap();
        assert_eq!(g.ud().unwrap(), (u, d));
        assert_eq!(g.p(), f.p());
        assert!(AnyFilter::from_ud(Word::F64, &[0.0; 2], &eye(2), &[1.0, -1.0]).is_err());
    }

    #[test]
    fn a_refusal_in_a_run_names_its_step() {
        let mut f = AnyFilter::new(Mechanization::UD, Word::F64, &[0.0], &[1.0]).unwrap();
        let z = [0.0, f64::NAN, 0.0];
        let seq = Sequence {
            steps: 3,
            noise_inputs: 1,
            measurements: 1,
            phi: Series::constant(&[1.0]),
            g: Series::constant(&[1.0]),
            q: Series::constant(&[0.1]),
            z: &z,
            h: Series::constant(&[1.0]),
            r: Series::constant(&[1.0]),
            valid: None,
            gate: None,
        };
        match f.run(&seq, false) {
            Err(AnyError::AtStep { step, error }) => {
                assert_eq!(step, 1);
                assert_eq!(
                    error,
                    FilterError::NonFinite {
                        operand: Operand::Z,
                        index: 0
                    }
                );
            }
            other => panic!("expected a refusal at step 1, got {other:?}"),
        }
    }
}

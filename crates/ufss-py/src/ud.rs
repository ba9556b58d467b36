//! Bindings of the U-D library: `ufss._core.KalmanFilter`, wrapped by `ufss.ud`'s
//! `UDFilter`, `ConventionalFilter` and `JosephFilter`. Arrays are read as row-major `f64`
//! (a float64 array is copied out directly, anything else goes through numpy) and handed to
//! [`ufss_sim::filters::AnyFilter`]; shapes are checked here so the error can name the argument
//! and its expected shape. Results are new numpy-owned arrays in the filter's own word
//! (float64 or float32).
//!
//! A per-step `predict` + `update` costs two native calls: the argument shapes live on the
//! stack, and the results are numpy-owned arrays (a Rust-owned array would need a capsule
//! object per array).

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, Element, IntoPyArray, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods,
    PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyArithmeticError, PyAttributeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyTuple};
use ufss_flight::ud::{FilterError, ScalarUpdate, MAX_MEASUREMENTS};
use ufss_sim::filters::{AnyError, AnyFilter, Mechanization, Sequence, Series, Word, MAX_STATES};

create_exception!(
    _core,
    CovarianceError,
    PyArithmeticError,
    "The covariance lost positive definiteness (innovation variance h P h' + r <= 0)."
);

/// An array argument as Python passed it: a float, a float64 array, or anything numpy can turn
/// into one.
type Arr<'py> = Bound<'py, PyAny>;

/// Most dimensions an argument may have (a per-step series of matrices).
const MAX_DIMS: usize = 3;

/// Row-major values and shape of an array argument (the shape on the stack).
struct Data {
    v: Vec<f64>,
    dims: [usize; MAX_DIMS],
    ndim: usize,
}

impl Data {
    fn shape(&self) -> &[usize] {
        &self.dims[..self.ndim]
    }

    fn new(name: &str, v: Vec<f64>, shape: &[usize]) -> PyResult<Self> {
        if shape.len() > MAX_DIMS {
            return Err(PyValueError::new_err(format!(
                "{name}: expected at most {MAX_DIMS} dimensions, got shape {}",
                shape_str(shape)
            )));
        }
        let mut dims = [0; MAX_DIMS];
        dims[..shape.len()].copy_from_slice(shape);
        Ok(Self {
            v,
            dims,
            ndim: shape.len(),
        })
    }
}

/// Reads an argument without a numpy round trip where it can: a Python float or int directly,
/// a float64 ndarray by copy (or through a borrowed view when strided), anything else through
/// `numpy.asarray(dtype=float64)`.
fn data(name: &str, a: &Arr<'_>) -> PyResult<Data> {
    if a.is_instance_of::<PyFloat>() || a.is_instance_of::<PyInt>() {
        return Data::new(name, vec![a.extract::<f64>()?], &[]);
    }
    let arr: &Bound<'_, PyArrayDyn<f64>> = match a.cast::<PyArrayDyn<f64>>() {
        Ok(x) => x,
        Err(_) => {
            let like: PyArrayLikeDyn<'_, f64, AllowTypeChange> = a.extract().map_err(|e| {
                PyValueError::new_err(format!("{name}: not an array of numbers ({e})"))
            })?;
            return Data::new(name, view_values(&like.as_array()), like.shape());
        }
    };
    // A contiguous array is copied out directly; a strided one goes through a borrowed view.
    if let Ok(v) = arr.to_vec() {
        return Data::new(name, v, arr.shape());
    }
    let ro = arr.try_readonly()?;
    Data::new(name, view_values(&ro.as_array()), arr.shape())
}

fn view_values(view: &numpy::ndarray::ArrayViewD<'_, f64>) -> Vec<f64> {
    match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    }
}

/// A new numpy-owned array of shape `dims` holding `vals` (row-major; `vals` yields exactly
/// the product of `dims` items, else the rest is zero).
fn filled<'py, T: Element + Copy + Default>(
    py: Python<'py>,
    dims: &[usize],
    vals: impl Iterator<Item = T>,
) -> PyResult<Bound<'py, PyAny>> {
    // SAFETY: a C-contiguous array of `dims`; every element is written below before the array
    // is handed to Python, and nothing else refers to its data yet.
    let a = unsafe { PyArrayDyn::<T>::new(py, dims, false) };
    let s = unsafe { a.as_slice_mut() }
        .map_err(|_| PyValueError::new_err("internal: a new array is not contiguous"))?;
    let mut vals = vals;
    for d in s.iter_mut() {
        *d = vals.next().unwrap_or_default();
    }
    Ok(a.into_any())
}

/// `vals` (row-major, shape `dims`) as a new array in the filter's word: float64 for an f64
/// filter, float32 for an f32 one (the f32 values are exact: they were widened from f32).
fn word_array<'py>(
    py: Python<'py>,
    word: Word,
    dims: &[usize],
    vals: &[f64],
) -> PyResult<Bound<'py, PyAny>> {
    match word {
        Word::F64 => filled(py, dims, vals.iter().copied()),
        Word::F32 => filled(py, dims, vals.iter().map(|&v| v as f32)),
    }
}

fn shape_str(s: &[usize]) -> String {
    match s.len() {
        0 => "() (a scalar)".into(),
        1 => format!("({},)", s[0]),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn bad_shape(name: &str, want: &str, got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{name}: expected shape {want}, got {}",
        shape_str(got)
    ))
}

fn to_py(e: AnyError) -> PyErr {
    match e {
        AnyError::Filter(FilterError::InnovationVariance) => {
            CovarianceError::new_err(e.to_string())
        }
        AnyError::AtStep {
            error: FilterError::InnovationVariance,
            ..
        } => CovarianceError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

fn parse_kind(kind: &str) -> PyResult<Mechanization> {
    match kind {
        "ud" => Ok(Mechanization::UD),
        "conventional" => Ok(Mechanization::Conventional),
        "joseph" => Ok(Mechanization::Joseph),
        _ => Err(PyValueError::new_err(format!(
            "kind: '{kind}' is not one of 'ud', 'conventional', 'joseph'"
        ))),
    }
}

fn parse_word(dtype: &str) -> PyResult<Word> {
    Word::parse(dtype).ok_or_else(|| {
        PyValueError::new_err(format!("dtype: '{dtype}' is not one of 'f64', 'f32'"))
    })
}

/// A Kalman filter of 1 to 16 states in f64 or f32 with U-D, conventional or Joseph
/// covariance (see `ufss.ud` for the documented Python classes).
#[pyclass(subclass, module = "ufss._core", name = "KalmanFilter")]
pub struct PyFilter {
    f: AnyFilter,
}

impl PyFilter {
    fn n(&self) -> usize {
        self.f.n()
    }

    fn vector(&self, name: &str, a: &Arr<'_>) -> PyResult<Vec<f64>> {
        let d = data(name, a)?;
        if d.shape() != [self.n()] {
            return Err(bad_shape(name, &format!("({},)", self.n()), d.shape()));
        }
        Ok(d.v)
    }

    fn matrix(&self, name: &str, a: &Arr<'_>) -> PyResult<Vec<f64>> {
        let d = data(name, a)?;
        if d.shape() != [self.n(), self.n()] {
            let n = self.n();
            return Err(bad_shape(name, &format!("({n}, {n})"), d.shape()));
        }
        Ok(d.v)
    }

    /// `vals` as a new array of shape `dims` in this filter's word.
    fn array<'py>(
        &self,
        py: Python<'py>,
        dims: &[usize],
        vals: &[f64],
    ) -> PyResult<Bound<'py, PyAny>> {
        word_array(py, self.f.word(), dims, vals)
    }
}

#[pymethods]
impl PyFilter {
    #[new]
    #[pyo3(signature = (kind, x, P, dtype = "f64"))]
    #[allow(non_snake_case)]
    fn new(kind: &str, x: Arr<'_>, P: Arr<'_>, dtype: &str) -> PyResult<Self> {
        let kind = parse_kind(kind)?;
        let word = parse_word(dtype)?;
        let xd = data("x", &x)?;
        if xd.shape().len() != 1 || xd.shape()[0] == 0 || xd.shape()[0] > MAX_STATES {
            return Err(bad_shape(
                "x",
                &format!("(n,) with 1 <= n <= {MAX_STATES}"),
                xd.shape(),
            ));
        }
        let n = xd.shape()[0];
        let pd = data("P", &P)?;
        if pd.shape() != [n, n] {
            return Err(bad_shape("P", &format!("({n}, {n})"), pd.shape()));
        }
        Ok(Self {
            f: AnyFilter::new(kind, word, &xd.v, &pd.v).map_err(to_py)?,
        })
    }

    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.n()
    }

    /// `"f64"` or `"f32"`.
    #[getter]
    fn dtype(&self) -> &'static str {
        self.f.word().name()
    }

    /// `"ud"`, `"conventional"` or `"joseph"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.f.mechanization().name()
    }

    /// State estimate (a copy, in the filter's word).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, &[self.n()], &self.f.x())
    }

    /// Covariance (rebuilt from the factors for U-D; in the filter's word).
    #[getter]
    #[allow(non_snake_case)]
    fn P<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n();
        self.array(py, &[n, n], &self.f.p())
    }

    /// Unit upper-triangular factor U (U-D filters only; in the filter's word).
    #[getter]
    #[allow(non_snake_case)]
    fn U<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n();
        match self.f.ud() {
            Some((u, _)) => self.array(py, &[n, n], &u),
            None => Err(PyAttributeError::new_err(format!(
                "U: a {} filter carries P, not U-D factors",
                self.kind()
            ))),
        }
    }

    /// Diagonal factor D (U-D filters only; in the filter's word).
    #[getter]
    #[allow(non_snake_case)]
    fn D<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match self.f.ud() {
            Some((_, d)) => self.array(py, &[self.n()], &d),
            None => Err(PyAttributeError::new_err(format!(
                "D: a {} filter carries P, not U-D factors",
                self.kind()
            ))),
        }
    }

    /// v' P v (from the factors for U-D).
    fn variance_along(&self, v: Arr<'_>) -> PyResult<f64> {
        let v = self.vector("v", &v)?;
        self.f.variance_along(&v).map_err(to_py)
    }

    /// Time update x' = Phi x + G w.
    #[pyo3(signature = (Phi, G, q))]
    #[allow(non_snake_case)]
    fn predict(&mut self, Phi: Arr<'_>, G: Arr<'_>, q: Arr<'_>) -> PyResult<()> {
        let n = self.n();
        let phi = self.matrix("Phi", &Phi)?;
        let g = data("G", &G)?;
        let r = match g.shape() {
            [a] if *a == n => 1,
            [a, r] if *a == n => *r,
            _ => return Err(bad_shape("G", &format!("({n}, r) or ({n},)"), g.shape())),
        };
        let q = data("q", &q)?;
        let full = match q.shape() {
            [] if r == 1 => false,
            [a] if *a == r => false,
            [a, b] if *a == r && *b == r => true,
            _ => {
                return Err(bad_shape(
                    "q",
                    &format!("({r},) variances or ({r}, {r}) covariance"),
                    q.shape(),
                ))
            }
        };
        self.f.predict(&phi, &g.v, r, &q.v, full).map_err(to_py)
    }

    /// Measurement update: scalar (z float, h (n,), r float) -> (accepted, y, S), or vector
    /// (z (m,), h (m, n), r (m,) or (m, m)) -> (accepted (m,), y (m,), S (m,)).
    #[pyo3(signature = (z, h, r, gate = None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        z: Arr<'py>,
        h: Arr<'py>,
        r: Arr<'py>,
        gate: Option<f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.n();
        let (z, h, r) = (data("z", &z)?, data("h", &h)?, data("r", &r)?);
        let scalar = z.shape().is_empty();
        let m = if scalar {
            if h.shape() != [n] {
                return Err(bad_shape("h", &format!("({n},) for a scalar z"), h.shape()));
            }
            if !r.shape().is_empty() {
                return Err(bad_shape("r", "() (a scalar) for a scalar z", r.shape()));
            }
            1
        } else {
            if z.shape().len() != 1 {
                return Err(bad_shape("z", "() or (m,)", z.shape()));
            }
            let m = z.shape()[0];
            if h.shape() != [m, n] {
                return Err(bad_shape("h", &format!("({m}, {n})"), h.shape()));
            }
            m
        };
        let full = match r.shape() {
            [] if scalar => false,
            [a] if *a == m && !scalar => false,
            [a, b] if *a == m && *b == m && !scalar => true,
            _ => {
                return Err(bad_shape(
                    "r",
                    &format!("({m},) variances or ({m}, {m}) covariance"),
                    r.shape(),
                ))
            }
        };
        // Results on the stack for up to 16 measurements.
        let mut small = [ScalarUpdate::<f64>::default(); MAX_MEASUREMENTS];
        let mut large = Vec::new();
        let out: &mut [ScalarUpdate<f64>] = if m <= MAX_MEASUREMENTS {
            &mut small[..m]
        } else {
            large.resize(m, ScalarUpdate::default());
            &mut large
        };
        self.f
            .update_into(&z.v, &h.v, &r.v, full, gate, out)
            .map_err(to_py)?;
        let out = &*out;
        if scalar {
            let u = out[0];
            return PyTuple::new(
                py,
                [
                    u.accepted.into_pyobject(py)?.to_owned().into_any(),
                    u.y.into_pyobject(py)?.into_any(),
                    u.s.into_pyobject(py)?.into_any(),
                ],
            );
        }
        // numpy-owned arrays (a copy of m values) are cheaper to make than Rust-owned ones.
        let acc = filled(py, &[m], out.iter().map(|u| u.accepted))?;
        let (y, s) = match self.f.word() {
            Word::F64 => (
                filled(py, &[m], out.iter().map(|u| u.y))?,
                filled(py, &[m], out.iter().map(|u| u.s))?,
            ),
            Word::F32 => (
                filled(py, &[m], out.iter().map(|u| u.y as f32))?,
                filled(py, &[m], out.iter().map(|u| u.s as f32))?,
            ),
        };
        PyTuple::new(py, [acc, y, s])
    }

    /// First-order Markov propagation of the given states over dt.
    #[pyo3(signature = (indices, tau, sigma, dt))]
    fn markov(&mut self, indices: Vec<i64>, tau: Arr<'_>, sigma: Arr<'_>, dt: f64) -> PyResult<()> {
        let n = self.n();
        let idx = indices
            .iter()
            .map(|&i| {
                usize::try_from(i).ok().filter(|&u| u < n).ok_or_else(|| {
                    PyValueError::new_err(format!("indices: {i} is not a state index 0..{n}"))
                })
            })
            .collect::<PyResult<Vec<usize>>>()?;
        let k = idx.len();
        let spread = |name: &str, a: &Arr<'_>| -> PyResult<Vec<f64>> {
            let d = data(name, a)?;
            match d.shape() {
                [] => Ok(vec![d.v[0]; k]),
                [m] if *m == k => Ok(d.v),
                _ => Err(bad_shape(name, &format!("() or ({k},)"), d.shape())),
            }
        };
        let tau = spread("tau", &tau)?;
        let sigma = spread("sigma", &sigma)?;
        self.f.markov(&idx, &tau, &sigma, dt).map_err(to_py)
    }

    /// Restores exact U-D factors (used by pickling).
    #[pyo3(signature = (x, U, D))]
    #[allow(non_snake_case)]
    fn _set_ud(&mut self, x: Arr<'_>, U: Arr<'_>, D: Arr<'_>) -> PyResult<()> {
        if self.f.mechanization() != Mechanization::UD {
            return Err(PyValueError::new_err("_set_ud: not a U-D filter"));
        }
        let x = self.vector("x", &x)?;
        let u = self.matrix("U", &U)?;
        let d = self.vector("D", &D)?;
        self.f = AnyFilter::from_ud(self.f.word(), &x, &u, &d).map_err(to_py)?;
        Ok(())
    }

    /// Runs a whole sequence (predict then update at each step) without returning to Python.
    #[pyo3(signature = (Phi, G, q, z, H, r, gate = None, valid = None, store_P = false))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        Phi: Arr<'py>,
        G: Arr<'py>,
        q: Arr<'py>,
        z: Arr<'py>,
        H: Arr<'py>,
        r: Arr<'py>,
        gate: Option<f64>,
        valid: Option<PyArrayLikeDyn<'py, bool, AllowTypeChange>>,
        store_P: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.n();
        let z = data("z", &z)?;
        let (steps, m) = match z.shape() {
            [t, m] => (*t, *m),
            [t] => (*t, 1),
            _ => return Err(bad_shape("z", "(steps, m) or (steps,)", z.shape())),
        };
        let series = |name: &str, d: &Data, block: &[usize]| -> PyResult<bool> {
            if d.shape() == block {
                Ok(false)
            } else if d.shape().len() == block.len() + 1
                && d.shape()[0] == steps
                && d.shape()[1..] == *block
            {
                Ok(true)
            } else {
                let b = shape_str(block);
                Err(bad_shape(
                    name,
                    &format!("{b} or (steps={steps}, {})", &b[1..b.len() - 1]),
                    d.shape(),
                ))
            }
        };
        let phi = data("Phi", &Phi)?;
        let phi_ps = series("Phi", &phi, &[n, n])?;
        let g = data("G", &G)?;
        let r_in = match g.shape() {
            [a, r] if *a == n => *r,
            [_, a, r] if *a == n => *r,
            _ => {
                return Err(bad_shape(
                    "G",
                    &format!("({n}, r) or (steps, {n}, r)"),
                    g.shape(),
                ))
            }
        };
        let g_ps = series("G", &g, &[n, r_in])?;
        let q = data("q", &q)?;
        let q_ps = series("q", &q, &[r_in])?;
        let h = data("H", &H)?;
        let h_ps = series("H", &h, &[m, n])?;
        let rr = data("r", &r)?;
        let r_ps = series("r", &rr, &[m])?;
        let mask: Option<Vec<bool>> = match valid {
            None => None,
            Some(v) => {
                if v.shape() != [steps, m] && !(m == 1 && v.shape() == [steps]) {
                    return Err(bad_shape("valid", &format!("({steps}, {m})"), v.shape()));
                }
                Some(v.as_array().iter().copied().collect())
            }
        };
        let seq = Sequence {
            steps,
            noise_inputs: r_in,
            measurements: m,
            phi: Series {
                data: &phi.v,
                per_step: phi_ps,
            },
            g: Series {
                data: &g.v,
                per_step: g_ps,
            },
            q: Series {
                data: &q.v,
                per_step: q_ps,
            },
            z: &z.v,
            h: Series {
                data: &h.v,
                per_step: h_ps,
            },
            r: Series {
                data: &rr.v,
                per_step: r_ps,
            },
            valid: mask.as_deref(),
            gate,
        };
        let f = &mut self.f;
        let res = py.detach(|| f.run(&seq, store_P));
        let out = res.map_err(to_py)?;
        let d = PyDict::new(py);
        let word = self.f.word();
        let series = |v: Vec<f64>, dims: &[usize]| -> PyResult<Bound<'py, PyAny>> {
            match word {
                // Handed over without a copy.
                Word::F64 => Ok(ArrayD::from_shape_vec(IxDyn(dims), v)
                    .map_err(|_| PyValueError::new_err("run: output shape mismatch"))?
                    .into_pyarray(py)
                    .into_any()),
                Word::F32 => word_array(py, word, dims, &v),
            }
        };
        d.set_item("x", series(out.x, &[steps, n])?)?;
        d.set_item("P_diag", series(out.p_diag, &[steps, n])?)?;
        if let Some(p) = out.p {
            d.set_item("P", series(p, &[steps, n, n])?)?;
        }
        d.set_item("y", series(out.y, &[steps, m])?)?;
        d.set_item("S", series(out.s, &[steps, m])?)?;
        d.set_item(
            "accepted",
            filled(py, &[steps, m], out.accepted.into_iter())?,
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "KalmanFilter(kind={:?}, n={}, dtype={:?})",
            self.kind(),
            self.n(),
            self.dtype()
        )
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFilter>()?;
    m.add("CovarianceError", m.py().get_type::<CovarianceError>())?;
    m.add("MAX_STATES", MAX_STATES)?;
    Ok(())
}

//! Bindings of the U-D library: `ufss._core.KalmanFilter`, wrapped by `ufss.ud`'s
//! `UDFilter`, `ConventionalFilter` and `JosephFilter`. Arrays are read as row-major `f64`
//! (a C-contiguous float64 array in place, a strided one by copy, anything else through
//! numpy; see [`Pending`]) and handed to [`ufss_sim::filters::AnyFilter`]; shapes are checked
//! here so the error can name the argument and its expected shape (the values are checked by
//! the flight filter, which refuses before changing anything). Results are numpy-owned arrays
//! in the filter's own word (float64 or float32), never shared with a later call.
//!
//! A per-step `predict` + `update` costs two native calls and allocates nothing in Rust: the
//! argument shapes and converted operands live on the stack, float64 arguments are not
//! copied, and a vector update whose previous result the caller has dropped writes into that
//! result instead of making three arrays and a tuple ([`recycle`]). Measured in
//! `benches/ud_python.py` (see `benches/RESULTS.md`).

use numpy::ndarray::{ArrayD, Dimension, IntoDimension, IxDyn};
use numpy::{
    npyffi, AllowTypeChange, Element, IntoPyArray, PyArray, PyArrayDyn, PyArrayLikeDyn,
    PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyArithmeticError, PyAttributeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyTuple};
use std::ffi::{c_char, c_int};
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

/// The values of an array argument, row-major.
enum Values<'a> {
    /// A Python float or int.
    One(f64),
    /// The data of a C-contiguous, aligned float64 ndarray, read in place.
    Borrowed(&'a [f64]),
    /// A copy (a strided array, or numpy's conversion of anything else).
    Owned(Vec<f64>),
}

/// Row-major values and shape of an array argument (the shape on the stack).
struct Data<'a> {
    v: Values<'a>,
    dims: [usize; MAX_DIMS],
    ndim: usize,
}

impl<'a> Data<'a> {
    fn shape(&self) -> &[usize] {
        &self.dims[..self.ndim]
    }

    fn values(&self) -> &[f64] {
        match &self.v {
            Values::One(v) => std::slice::from_ref(v),
            Values::Borrowed(s) => s,
            Values::Owned(v) => v,
        }
    }

    /// The same argument holding its own copy of the values.
    fn into_owned(self) -> Data<'static> {
        let v = match self.v {
            Values::One(v) => Values::One(v),
            Values::Borrowed(s) => Values::Owned(s.to_vec()),
            Values::Owned(v) => Values::Owned(v),
        };
        Data {
            v,
            dims: self.dims,
            ndim: self.ndim,
        }
    }

    fn new(name: &str, v: Values<'a>, shape: &[usize]) -> PyResult<Self> {
        check_ndim(name, shape)?;
        let mut dims = [0; MAX_DIMS];
        for (d, &s) in dims.iter_mut().zip(shape) {
            *d = s;
        }
        Ok(Self {
            v,
            dims,
            ndim: shape.len(),
        })
    }
}

fn check_ndim(name: &str, shape: &[usize]) -> PyResult<()> {
    if shape.len() > MAX_DIMS {
        return Err(PyValueError::new_err(format!(
            "{name}: expected at most {MAX_DIMS} dimensions, got shape {}",
            shape_str(shape)
        )));
    }
    Ok(())
}

/// An array argument on its way in: [`arg`] reads everything but a float64 ndarray at once
/// (numpy's conversion may run Python code: `__array__`, `__float__`, sequences), and
/// [`Pending::read`] then reads a float64 ndarray without running any. A call reads all its
/// arguments with [`arg`] first and only then [`Pending::read`]s them, so no Python code runs
/// while a borrowed slice ([`Values::Borrowed`]) is live; it must not run Python code or
/// release the GIL while it uses them either (a call that releases the GIL takes
/// [`Data::into_owned`] copies).
enum Pending<'a, 'py> {
    Read(Data<'a>),
    Array(&'a str, &'a Bound<'py, PyArrayDyn<f64>>),
}

/// Phase one of reading an argument (see [`Pending`]): a Python float or int directly, anything
/// but a float64 ndarray through `numpy.asarray(dtype=float64)`.
fn arg<'a, 'py>(name: &'a str, a: &'a Arr<'py>) -> PyResult<Pending<'a, 'py>> {
    if a.is_instance_of::<PyFloat>() || a.is_instance_of::<PyInt>() {
        return Ok(Pending::Read(Data::new(
            name,
            Values::One(a.extract::<f64>()?),
            &[],
        )?));
    }
    match a.cast::<PyArrayDyn<f64>>() {
        Ok(arr) => {
            // Checked here too so that errors come in argument order.
            check_ndim(name, arr.shape())?;
            Ok(Pending::Array(name, arr))
        }
        Err(_) => {
            let like: PyArrayLikeDyn<'_, f64, AllowTypeChange> = a.extract().map_err(|e| {
                PyValueError::new_err(format!("{name}: not an array of numbers ({e})"))
            })?;
            let v = view_values(&like.as_array());
            Ok(Pending::Read(Data::new(
                name,
                Values::Owned(v),
                like.shape(),
            )?))
        }
    }
}

impl<'a> Pending<'a, '_> {
    /// Phase two: a C-contiguous aligned float64 ndarray in place (no copy), a strided one by
    /// copy through a borrowed view.
    fn read(self) -> PyResult<Data<'a>> {
        let (name, arr) = match self {
            Pending::Read(d) => return Ok(d),
            Pending::Array(name, arr) => (name, arr),
        };
        // SAFETY: `arr` is a live float64 ndarray (its dtype was checked by the cast, so the
        // elements are native f64) held by the caller for 'a, and the flags say its `len`
        // elements lie contiguously at `data`, aligned. The GIL is held and no Python code
        // runs while the slice is in use (see `Pending`), so nothing can free, resize or
        // write the buffer meanwhile; no Rust code holds a mutable borrow of a caller's array.
        let flags = unsafe { (*npyffi::objects::_PyArray_GET_ITEM_DATA(arr.as_array_ptr())).flags };
        let carray = npyffi::NPY_ARRAY_C_CONTIGUOUS | npyffi::NPY_ARRAY_ALIGNED;
        if flags & carray == carray {
            if arr.len() == 0 {
                return Data::new(name, Values::Borrowed(&[]), arr.shape());
            }
            let s = unsafe { std::slice::from_raw_parts(arr.data().cast_const(), arr.len()) };
            return Data::new(name, Values::Borrowed(s), arr.shape());
        }
        let ro = arr.try_readonly()?;
        Data::new(
            name,
            Values::Owned(view_values(&ro.as_array())),
            arr.shape(),
        )
    }
}

/// Reads one argument (both phases of [`Pending`]).
fn data<'a>(name: &'a str, a: &'a Arr<'_>) -> PyResult<Data<'a>> {
    arg(name, a)?.read()
}

fn view_values(view: &numpy::ndarray::ArrayViewD<'_, f64>) -> Vec<f64> {
    match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    }
}

/// A new numpy-owned array of shape `dims` holding `vals` (row-major; `vals` yields exactly
/// the product of `dims` items, else the rest is zero).
fn filled<'py, T: Element + Copy + Default, D: Dimension>(
    py: Python<'py>,
    dims: impl IntoDimension<Dim = D>,
    vals: impl Iterator<Item = T>,
) -> PyResult<Bound<'py, PyAny>> {
    // SAFETY: a C-contiguous array of `dims`; every element is written below before the array
    // is handed to Python, and nothing else refers to its data yet.
    let a = unsafe { PyArray::<T, D>::new(py, dims, false) };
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

/// Writes a vector update's results into the previous result tuple `last` and says so, when
/// that is indistinguishable from making a new one: nothing but the filter refers to the tuple
/// or to any of its arrays any more (reference count 1: the caller dropped them; a view,
/// memoryview or container holding one counts as a reference), no weak reference was taken,
/// and each array is still a plain, writeable, numpy-owned 1-d array of `m` elements in its
/// dtype (bool, then the filter's word twice). CPython's `zip` reuses its result tuple on the
/// same condition. Otherwise leaves everything as it was and returns false.
fn recycle(last: &Bound<'_, PyTuple>, m: usize, word: Word, out: &[ScalarUpdate<f64>]) -> bool {
    // SAFETY: reads the reference count of a live object.
    if unsafe { pyo3::ffi::Py_REFCNT(last.as_ptr()) } != 1 || last.len() != 3 {
        return false;
    }
    let word_type = match word {
        Word::F64 => npyffi::NPY_TYPES::NPY_DOUBLE,
        Word::F32 => npyffi::NPY_TYPES::NPY_FLOAT,
    };
    let want = [npyffi::NPY_TYPES::NPY_BOOL, word_type, word_type];
    let mut data = [std::ptr::null_mut(); 3];
    for (k, (item, ty)) in last.iter_borrowed().zip(want).enumerate() {
        match own_array(&item, m, ty) {
            Some(p) => data[k] = p,
            None => return false,
        }
    }
    // SAFETY: each pointer is the data of an aligned, contiguous, writeable array of m
    // elements of the checked type, owned by that array, which nothing but `last` refers to.
    unsafe {
        let acc = std::slice::from_raw_parts_mut(data[0].cast::<bool>(), m);
        for (d, u) in acc.iter_mut().zip(out) {
            *d = u.accepted;
        }
        match word {
            Word::F64 => {
                put(data[1].cast::<f64>(), out.iter().map(|u| u.y));
                put(data[2].cast::<f64>(), out.iter().map(|u| u.s));
            }
            Word::F32 => {
                put(data[1].cast::<f32>(), out.iter().map(|u| u.y as f32));
                put(data[2].cast::<f32>(), out.iter().map(|u| u.s as f32));
            }
        }
    }
    true
}

/// Writes `vals` at `p`, one after another.
///
/// # Safety
/// `p` points to at least as many writeable, aligned `T` as `vals` yields.
unsafe fn put<T>(p: *mut T, vals: impl Iterator<Item = T>) {
    for (k, v) in vals.enumerate() {
        unsafe { p.add(k).write(v) };
    }
}

/// The data pointer of `a` when it is an ndarray referred to only by its container, of
/// exact type `numpy.ndarray`, 1-d with `m` elements of native type `ty`, owning its aligned,
/// contiguous, writeable data, with no base and no weak references.
fn own_array(a: &Borrowed<'_, '_, PyAny>, m: usize, ty: npyffi::NPY_TYPES) -> Option<*mut u8> {
    let py = a.py();
    // SAFETY: PyArray_CheckExact only reads the type; the fields are read after it said the
    // object is an ndarray, and the descriptor of a live array is live.
    unsafe {
        if pyo3::ffi::Py_REFCNT(a.as_ptr()) != 1 || npyffi::PyArray_CheckExact(py, a.as_ptr()) == 0
        {
            return None;
        }
        let f = &*npyffi::objects::_PyArray_GET_ITEM_DATA(a.as_ptr().cast());
        let want = npyffi::NPY_ARRAY_C_CONTIGUOUS
            | npyffi::NPY_ARRAY_ALIGNED
            | npyffi::NPY_ARRAY_WRITEABLE
            | npyffi::NPY_ARRAY_OWNDATA;
        let d = &(*f.descr).fields;
        let native = d.byteorder == b'=' as c_char || d.byteorder == b'|' as c_char;
        let ok = f.nd == 1
            && *f.dimensions == m as npyffi::npy_intp
            && f.flags & want == want
            && f.base.is_null()
            && f.weakreflist.is_null()
            && !f.data.is_null()
            && native
            && d.type_num == ty as c_int;
        ok.then_some(f.data.cast::<u8>())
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
    /// The last vector update's result `(accepted, y, S)`, handed out again by the next one
    /// when nothing but this field refers to it any more (see [`recycle`]).
    last: Option<Py<PyTuple>>,
}

impl PyFilter {
    fn n(&self) -> usize {
        self.f.n()
    }

    /// `d` (argument `name`) checked to be an n-vector.
    fn vector<'a>(&self, name: &str, d: Data<'a>) -> PyResult<Data<'a>> {
        if d.shape() != [self.n()] {
            return Err(bad_shape(name, &format!("({},)", self.n()), d.shape()));
        }
        Ok(d)
    }

    /// `d` (argument `name`) checked to be an n x n matrix.
    fn matrix<'a>(&self, name: &str, d: Data<'a>) -> PyResult<Data<'a>> {
        if d.shape() != [self.n(), self.n()] {
            let n = self.n();
            return Err(bad_shape(name, &format!("({n}, {n})"), d.shape()));
        }
        Ok(d)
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
        let (xd, pd) = (arg("x", &x)?, arg("P", &P)?);
        let xd = xd.read()?;
        if xd.shape().len() != 1 || xd.shape()[0] == 0 || xd.shape()[0] > MAX_STATES {
            return Err(bad_shape(
                "x",
                &format!("(n,) with 1 <= n <= {MAX_STATES}"),
                xd.shape(),
            ));
        }
        let n = xd.shape()[0];
        let pd = pd.read()?;
        if pd.shape() != [n, n] {
            return Err(bad_shape("P", &format!("({n}, {n})"), pd.shape()));
        }
        Ok(Self {
            f: AnyFilter::new(kind, word, xd.values(), pd.values()).map_err(to_py)?,
            last: None,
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
        let v = self.vector("v", data("v", &v)?)?;
        self.f.variance_along(v.values()).map_err(to_py)
    }

    /// Time update x' = Phi x + G w.
    #[pyo3(signature = (Phi, G, q))]
    #[allow(non_snake_case)]
    fn predict(&mut self, Phi: Arr<'_>, G: Arr<'_>, q: Arr<'_>) -> PyResult<()> {
        let n = self.n();
        let (phi, g, q) = (arg("Phi", &Phi)?, arg("G", &G)?, arg("q", &q)?);
        let phi = self.matrix("Phi", phi.read()?)?;
        let g = g.read()?;
        let r = match g.shape() {
            [a] if *a == n => 1,
            [a, r] if *a == n => *r,
            _ => return Err(bad_shape("G", &format!("({n}, r) or ({n},)"), g.shape())),
        };
        let q = q.read()?;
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
        self.f
            .predict(phi.values(), g.values(), r, q.values(), full)
            .map_err(to_py)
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
        let (z, h, r) = (arg("z", &z)?, arg("h", &h)?, arg("r", &r)?);
        let (z, h, r) = (z.read()?, h.read()?, r.read()?);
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
            .update_into(z.values(), h.values(), r.values(), full, gate, out)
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
        let word = self.f.word();
        if let Some(last) = self.last.as_ref().map(|t| t.bind(py)) {
            if recycle(last, m, word, out) {
                return Ok(last.clone());
            }
        }
        // numpy-owned arrays (a copy of m values) are cheaper to make than Rust-owned ones.
        let acc = filled(py, [m], out.iter().map(|u| u.accepted))?;
        let (y, s) = match self.f.word() {
            Word::F64 => (
                filled(py, [m], out.iter().map(|u| u.y))?,
                filled(py, [m], out.iter().map(|u| u.s))?,
            ),
            Word::F32 => (
                filled(py, [m], out.iter().map(|u| u.y as f32))?,
                filled(py, [m], out.iter().map(|u| u.s as f32))?,
            ),
        };
        let t = PyTuple::new(py, [acc, y, s])?;
        self.last = Some(t.clone().unbind());
        Ok(t)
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
                [] => Ok(vec![d.values()[0]; k]),
                [m] if *m == k => Ok(d.values().to_vec()),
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
        let (x, u, d) = (arg("x", &x)?, arg("U", &U)?, arg("D", &D)?);
        let x = self.vector("x", x.read()?)?;
        let u = self.matrix("U", u.read()?)?;
        let d = self.vector("D", d.read()?)?;
        self.f =
            AnyFilter::from_ud(self.f.word(), x.values(), u.values(), d.values()).map_err(to_py)?;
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
        // Owned copies: the run releases the GIL.
        let z = data("z", &z)?.into_owned();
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
        let phi = data("Phi", &Phi)?.into_owned();
        let phi_ps = series("Phi", &phi, &[n, n])?;
        let g = data("G", &G)?.into_owned();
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
        let q = data("q", &q)?.into_owned();
        let q_ps = series("q", &q, &[r_in])?;
        let h = data("H", &H)?.into_owned();
        let h_ps = series("H", &h, &[m, n])?;
        let rr = data("r", &r)?.into_owned();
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
                data: phi.values(),
                per_step: phi_ps,
            },
            g: Series {
                data: g.values(),
                per_step: g_ps,
            },
            q: Series {
                data: q.values(),
                per_step: q_ps,
            },
            z: z.values(),
            h: Series {
                data: h.values(),
                per_step: h_ps,
            },
            r: Series {
                data: rr.values(),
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
            filled(py, [steps, m], out.accepted.into_iter())?,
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

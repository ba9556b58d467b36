//! The linear model structure the identifier works on (seed paper eqs. (1)-(3)).

use crate::linalg::Mat;
use crate::Real;

/// Which model matrix a parameter lives in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Matrix {
    /// The dynamics matrix A (states x states).
    A,
    /// The control input matrix B (states x inputs).
    B,
}

/// One entry of A or B, stored 0-based, named 1-based as the seed paper writes it
/// (`A12` = row 1, column 2; `A1,12` style names use a comma when an index exceeds 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The matrix.
    pub matrix: Matrix,
    /// 0-based row.
    pub row: usize,
    /// 0-based column.
    pub col: usize,
}

/// Why a parameter name was not understood.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntryNameError {
    /// Not of the form `A<row><col>` / `B<row><col>` (or `A<row>,<col>`) with 1-based indices.
    Syntax,
}

impl Entry {
    /// An entry from 0-based indices.
    pub const fn new(matrix: Matrix, row: usize, col: usize) -> Self {
        Self { matrix, row, col }
    }

    /// Parses a 1-based name: `A12`, `B11`, `A1,2`, `A10,3` (seed paper notation A_{1,2}).
    /// Without a comma both indices must be single digits.
    pub fn parse(name: &str) -> Result<Self, EntryNameError> {
        let bytes = name.as_bytes();
        let matrix = match bytes.first() {
            Some(b'A') | Some(b'a') => Matrix::A,
            Some(b'B') | Some(b'b') => Matrix::B,
            _ => return Err(EntryNameError::Syntax),
        };
        let rest = &bytes[1..];
        let (r, c) = if let Some(pos) = rest.iter().position(|&b| b == b',') {
            (parse_index(&rest[..pos])?, parse_index(&rest[pos + 1..])?)
        } else if rest.len() == 2 {
            (parse_index(&rest[..1])?, parse_index(&rest[1..])?)
        } else {
            return Err(EntryNameError::Syntax);
        };
        Ok(Self::new(matrix, r - 1, c - 1))
    }

    /// Writes the 1-based name (`A12`, or `A10,3` when an index exceeds 9) into `out`, returning
    /// the used prefix.
    pub fn name<'a>(&self, out: &'a mut [u8; 12]) -> &'a str {
        let mut n = 0;
        out[n] = match self.matrix {
            Matrix::A => b'A',
            Matrix::B => b'B',
        };
        n += 1;
        let comma = self.row >= 9 || self.col >= 9;
        n += write_index(&mut out[n..], self.row + 1);
        if comma {
            out[n] = b',';
            n += 1;
        }
        n += write_index(&mut out[n..], self.col + 1);
        core::str::from_utf8(&out[..n]).unwrap_or("?")
    }
}

fn parse_index(b: &[u8]) -> Result<usize, EntryNameError> {
    if b.is_empty() || b.len() > 3 || !b.iter().all(u8::is_ascii_digit) {
        return Err(EntryNameError::Syntax);
    }
    let v = b.iter().fold(0usize, |a, &d| a * 10 + (d - b'0') as usize);
    if v == 0 {
        return Err(EntryNameError::Syntax);
    }
    Ok(v)
}

fn write_index(out: &mut [u8], v: usize) -> usize {
    let v = v.min(999);
    let mut digits = [0u8; 3];
    let mut n = 0;
    let mut x = v;
    loop {
        digits[n] = b'0' + (x % 10) as u8;
        n += 1;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    for i in 0..n.min(out.len()) {
        out[i] = digits[n - 1 - i];
    }
    n.min(out.len())
}

/// The linear filter model x' = A x + B u + Gamma w, z = H x + v (seed paper eqs. (1)-(3)),
/// `NX` states, `NU` inputs, `NZ` scalar outputs.
///
/// Process noise: `w` has up to `NX` components, each piecewise constant over the fine step Dt
/// with variance `q[i]` (seed paper eq. (3d): "the w_i are piecewise constant random variables
/// ... the variances of w_1 and w_2 are q_theta and q_h"); column `i` of Gamma is
/// `gamma[i]`, and only the first `n_w` are used. Measurement noise: `r[i]` is the variance of
/// output `i` (eq. (2)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearModel<T, const NX: usize, const NU: usize, const NZ: usize> {
    /// Dynamics matrix A (nominal values; entries named as parameters are overwritten by the
    /// identifier's current nominal p-bar).
    pub a: Mat<T, NX>,
    /// Input matrix B, by rows (`b[state][input]`).
    pub b: [[T; NU]; NX],
    /// Columns of Gamma (eq. (3c) gives Gamma').
    pub gamma: [[T; NX]; NX],
    /// Number of process-noise inputs (columns of Gamma in use).
    pub n_w: usize,
    /// Variances of the piecewise-constant process noise inputs.
    pub q: [T; NX],
    /// Measurement rows of H.
    pub h: [[T; NX]; NZ],
    /// Measurement noise variances.
    pub r: [T; NZ],
}

impl<T: Real, const NX: usize, const NU: usize, const NZ: usize> LinearModel<T, NX, NU, NZ> {
    /// A model with all matrices zero (fill in the entries).
    pub fn zeros() -> Self {
        Self {
            a: [[T::zero(); NX]; NX],
            b: [[T::zero(); NU]; NX],
            gamma: [[T::zero(); NX]; NX],
            n_w: 0,
            q: [T::zero(); NX],
            h: [[T::zero(); NX]; NZ],
            r: [T::one(); NZ],
        }
    }

    /// Whether `e` is inside A (NX x NX) or B (NX x NU).
    pub fn contains(&self, e: &Entry) -> bool {
        contains::<NX, NU>(e)
    }

    /// Reads entry `e` (zero when out of range).
    pub fn get(&self, e: &Entry) -> T {
        if !self.contains(e) {
            return T::zero();
        }
        match e.matrix {
            Matrix::A => self.a[e.row][e.col],
            Matrix::B => self.b[e.row][e.col],
        }
    }

    /// Writes entry `e` (ignored when out of range).
    pub fn set(&mut self, e: &Entry, v: T) {
        set_entry(&mut self.a, &mut self.b, e, v);
    }

    /// B u.
    pub fn b_times(&self, u: &[T; NU]) -> [T; NX] {
        b_times(&self.b, u)
    }
}

/// Whether `e` is inside A (NX x NX) or B (NX x NU).
fn contains<const NX: usize, const NU: usize>(e: &Entry) -> bool {
    match e.matrix {
        Matrix::A => e.row < NX && e.col < NX,
        Matrix::B => e.row < NX && e.col < NU,
    }
}

/// Writes entry `e` of (A, B) (ignored when out of range).
pub(super) fn set_entry<T, const NX: usize, const NU: usize>(
    a: &mut Mat<T, NX>,
    b: &mut [[T; NU]; NX],
    e: &Entry,
    v: T,
) {
    if !contains::<NX, NU>(e) {
        return;
    }
    match e.matrix {
        Matrix::A => a[e.row][e.col] = v,
        Matrix::B => b[e.row][e.col] = v,
    }
}

/// B u for B stored by rows.
pub(super) fn b_times<T: Real, const NX: usize, const NU: usize>(
    b: &[[T; NU]; NX],
    u: &[T; NU],
) -> [T; NX] {
    let mut y = [T::zero(); NX];
    for (i, yi) in y.iter_mut().enumerate() {
        let mut s = T::zero();
        for j in 0..NU {
            s = s + b[i][j] * u[j];
        }
        *yi = s;
    }
    y
}

//! Runtime-sized access to the flight Riccati solvers and LQ design, for ground tools and the
//! Python bindings (`ufss.control`).
//!
//! The flight solvers are sized at compile time. [`solve`] takes row-major `f64` slices and
//! runtime sizes (n = 1 to [`MAX_STATES`], m = 1 to [`MAX_INPUTS`]), picks the instantiation
//! for n and the word, and pads the input side to [`MAX_INPUTS`] columns (zero columns of B,
//! an identity block of R), which leaves X, the first m rows of K and the closed loop exactly
//! those of the unpadded problem (R + B'XB and R stay block diagonal); the single-input case,
//! the commonest, has its own unpadded instantiation.

use std::fmt;
use ufss_flight::riccati::{care, dare, dlqr, lqr, verify_care, verify_dare, Solution};
pub use ufss_flight::riccati::{
    Argument, Check, Options, RiccatiError, Verification, MAX_INPUTS, MAX_STATES,
};
use ufss_flight::Real;

use crate::filters::Word;

/// Which equation, and whether as an LQ design (Q >= 0 required).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Problem {
    /// The discrete algebraic Riccati equation.
    Dare,
    /// The continuous algebraic Riccati equation.
    Care,
    /// The discrete LQ regulator (DARE with Q >= 0).
    Dlqr,
    /// The continuous LQ regulator (CARE with Q >= 0).
    Lqr,
}

/// A verified solution in row-major `f64`.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// X, n x n.
    pub x: Vec<f64>,
    /// K, m x n.
    pub k: Vec<f64>,
    /// The closed-loop eigenvalues (re, im), n of them.
    pub eigenvalues: Vec<(f64, f64)>,
    /// The checks passed.
    pub verification: Verification,
}

/// Why [`solve`] refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// A size outside what is instantiated.
    Size {
        /// "states" or "inputs".
        what: &'static str,
        /// The size given.
        found: usize,
        /// The largest allowed.
        max: usize,
    },
    /// A slice of the wrong length.
    Length {
        /// The argument.
        argument: Argument,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// The solver refused.
    Riccati(RiccatiError),
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Size { what, found, max } => {
                write!(f, "{what}: {found} given, allowed 1 to {max}")
            }
            ControlError::Length {
                argument,
                expected,
                found,
            } => write!(
                f,
                "{}: {found} entries given, {expected} expected",
                argument.name()
            ),
            ControlError::Riccati(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ControlError {}

impl From<RiccatiError> for ControlError {
    fn from(e: RiccatiError) -> Self {
        ControlError::Riccati(e)
    }
}

/// The arguments of one call, row-major.
#[derive(Clone, Copy, Debug)]
pub struct Args<'a> {
    /// n x n.
    pub a: &'a [f64],
    /// n x m.
    pub b: &'a [f64],
    /// n x n.
    pub q: &'a [f64],
    /// m x m.
    pub r: &'a [f64],
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// A candidate X (n x n) to verify instead of solving.
    pub x: Option<&'a [f64]>,
}

/// Solves (or, with `args.x`, verifies) `problem` in `word`.
pub fn solve(
    problem: Problem,
    word: Word,
    args: &Args<'_>,
    opts: &Options,
) -> Result<Design, ControlError> {
    let (n, m) = (args.n, args.m);
    for (what, found, max) in [("states", n, MAX_STATES), ("inputs", m, MAX_INPUTS)] {
        if found == 0 || found > max {
            return Err(ControlError::Size { what, found, max });
        }
    }
    let mut lens = vec![
        (Argument::A, n * n, args.a.len()),
        (Argument::B, n * m, args.b.len()),
        (Argument::Q, n * n, args.q.len()),
        (Argument::R, m * m, args.r.len()),
    ];
    if let Some(x) = args.x {
        lens.push((Argument::X, n * n, x.len()));
    }
    for (argument, expected, found) in lens {
        if expected != found {
            return Err(ControlError::Length {
                argument,
                expected,
                found,
            });
        }
    }
    macro_rules! go {
        ($($k:literal)*) => {
            match (n, word, m == 1) {
                $(
                    ($k, Word::F64, true) => typed::<f64, $k, 1>(problem, args, opts),
                    ($k, Word::F32, true) => typed::<f32, $k, 1>(problem, args, opts),
                    ($k, Word::F64, false) => typed::<f64, $k, MAX_INPUTS>(problem, args, opts),
                    ($k, Word::F32, false) => typed::<f32, $k, MAX_INPUTS>(problem, args, opts),
                )*
                _ => unreachable!("size checked above"),
            }
        };
    }
    go!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

fn square<T: Real, const N: usize>(v: &[f64]) -> [[T; N]; N] {
    let mut out = [[T::zero(); N]; N];
    for i in 0..N {
        for j in 0..N {
            out[i][j] = T::lit(v[i * N + j]);
        }
    }
    out
}

/// The problem at N states with the inputs padded to P >= m columns.
fn typed<T: Real, const N: usize, const P: usize>(
    problem: Problem,
    args: &Args<'_>,
    opts: &Options,
) -> Result<Design, ControlError> {
    let m = args.m;
    let a = square::<T, N>(args.a);
    let q = square::<T, N>(args.q);
    let mut b = [[T::zero(); P]; N];
    for (row, src) in b.iter_mut().zip(args.b.chunks_exact(m)) {
        for (v, &w) in row.iter_mut().zip(src) {
            *v = T::lit(w);
        }
    }
    // R padded with an identity block.
    let mut r = [[T::zero(); P]; P];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = if i < m && j < m {
                T::lit(args.r[i * m + j])
            } else if i == j {
                T::one()
            } else {
                T::zero()
            };
        }
    }
    let s: Solution<T, N, P> = match (problem, args.x) {
        (Problem::Dare | Problem::Dlqr, Some(x)) => {
            verify_dare(&a, &b, &q, &r, &square::<T, N>(x), opts)?
        }
        (Problem::Care | Problem::Lqr, Some(x)) => {
            verify_care(&a, &b, &q, &r, &square::<T, N>(x), opts)?
        }
        (Problem::Dare, None) => dare(&a, &b, &q, &r, opts)?,
        (Problem::Care, None) => care(&a, &b, &q, &r, opts)?,
        (Problem::Dlqr, None) => dlqr(&a, &b, &q, &r, opts)?,
        (Problem::Lqr, None) => lqr(&a, &b, &q, &r, opts)?,
    };
    Ok(Design {
        x: s.x.iter().flatten().map(|v| v.wide()).collect(),
        k: s.k[..m].iter().flatten().map(|v| v.wide()).collect(),
        eigenvalues: s
            .closed_loop
            .iter()
            .map(|(re, im)| (re.wide(), im.wide()))
            .collect(),
        verification: s.verification,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_matches_the_unpadded_solve() {
        let a = [[0.9, 0.2], [0.0, 1.1]];
        let b = [[0.0], [1.0]];
        let q = [[1.0, 0.0], [0.0, 2.0]];
        let s = dare(&a, &b, &q, &[[0.5]], &Options::default()).unwrap();
        let args = Args {
            a: &[0.9, 0.2, 0.0, 1.1],
            b: &[0.0, 1.0],
            q: &[1.0, 0.0, 0.0, 2.0],
            r: &[0.5],
            n: 2,
            m: 1,
            x: None,
        };
        let d = solve(Problem::Dare, Word::F64, &args, &Options::default()).unwrap();
        for (u, v) in d.x.iter().zip(s.x.iter().flatten()) {
            assert!((u - v).abs() < 1e-13 * v.abs().max(1.0));
        }
        for (u, v) in d.k.iter().zip(s.k[0].iter()) {
            assert!((u - v).abs() < 1e-13 * v.abs().max(1.0));
        }
        // Two inputs: padded to MAX_INPUTS.
        let b2 = [[0.0, 1.0], [1.0, 0.5]];
        let r2 = [[0.5, 0.1], [0.1, 2.0]];
        let s2 = dare(&a, &b2, &q, &r2, &Options::default()).unwrap();
        let args2 = Args {
            b: &[0.0, 1.0, 1.0, 0.5],
            r: &[0.5, 0.1, 0.1, 2.0],
            m: 2,
            ..args
        };
        let d2 = solve(Problem::Dare, Word::F64, &args2, &Options::default()).unwrap();
        for (u, v) in d2.x.iter().zip(s2.x.iter().flatten()) {
            assert!((u - v).abs() < 1e-13 * v.abs().max(1.0));
        }
        for (u, v) in d2.k.iter().zip(s2.k.iter().flatten()) {
            assert!((u - v).abs() < 1e-13 * v.abs().max(1.0));
        }
        let bad = Args { b: &[0.0], ..args };
        assert_eq!(
            solve(Problem::Dare, Word::F64, &bad, &Options::default()).unwrap_err(),
            ControlError::Length {
                argument: Argument::B,
                expected: 2,
                found: 1
            }
        );
        let big = Args { n: 17, ..args };
        assert!(matches!(
            solve(Problem::Care, Word::F32, &big, &Options::default()),
            Err(ControlError::Size { what: "states", .. })
        ));
    }
}

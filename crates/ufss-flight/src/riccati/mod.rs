//! Algebraic Riccati equations and linear-quadratic design, each answer verified.
//!
//! Discrete (DARE): `X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q`, gain `K = (R + B'XB)^-1 B'XA`,
//! closed loop `A - B K` (spectral radius < 1).
//! Continuous (CARE): `A'X + XA - X B R^-1 B' X + Q = 0`, gain `K = R^-1 B'X`, closed loop
//! `A - B K` (every eigenvalue in the open left half plane).
//!
//! - [`dare`]: the structure-preserving doubling algorithm (SDA) on the standard symplectic
//!   form `(A, G = B R^-1 B', H = Q)` (Chu, Fan, Lin & Wang 2004, "Structure-preserving
//!   algorithms for periodic discrete-time algebraic Riccati equations", Int. J. Control
//!   77(8); convergence: Lin & Xu 2006, SIAM J. Matrix Anal. Appl. 28(1)), then optionally
//!   Newton-Hewer refinement steps in correction form (Hewer 1971, IEEE TAC 16(4)).
//! - [`care`]: a Cayley transform of the Hamiltonian to a symplectic pencil in standard form,
//!   then the same doubling (SDA for CARE: Chu, Fan & Lin 2005, Linear Algebra Appl. 396),
//!   then optionally Newton-Kleinman refinement steps (Kleinman 1968, IEEE TAC 13(1)).
//! - [`dlqr`] and [`lqr`]: the gain, solution and closed-loop eigenvalues of the LQ design.
//! - [`verify_dare`] and [`verify_care`]: the checks every returned solution has passed,
//!   available for a candidate X from anywhere (a small residual alone is not enough: the
//!   other, non-stabilizing solutions of the same equation have residuals at round-off level).
//!
//! Sizes are const generics (`N` states, `M` inputs); no heap, no `unsafe`, no panics. The
//! solvers are meant for N <= 16 and M <= 4 ([`MAX_STATES`], [`MAX_INPUTS`]) but work for any
//! size that fits the stack. A problem with no stabilizing solution is an error naming the
//! reason ([`RiccatiError`]), never a number. Accuracy on the CAREX/DAREX benchmark cases and
//! the f32 behaviour: `docs/riccati.md`.

mod care;
mod dare;
pub mod dense;
mod diagnose;
mod eig;
mod lq;
mod verify;

pub use care::care;
pub use dare::{dare, dare_gain};
pub use eig::{eigenvalues, Complex};
pub use lq::{dlqr, dlqr_gain, lqr};
pub use verify::{verify_care, verify_dare};

use crate::Real;
use dense::Rect;
use num_traits::Float;

/// The largest state dimension the ground-side dispatch instantiates.
pub const MAX_STATES: usize = 16;
/// The largest input dimension the ground-side dispatch instantiates.
pub const MAX_INPUTS: usize = 4;

/// Newton steps added automatically when a solution's residual is over its tolerance (the
/// doubling's answer on an ill-conditioned problem; each step is kept only if it helps).
pub const AUTO_REFINE_STEPS: u32 = 3;

/// An argument of a Riccati problem, for error messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Argument {
    /// The state matrix A.
    A,
    /// The input matrix B.
    B,
    /// The state weight Q.
    Q,
    /// The input weight R.
    R,
    /// A candidate solution X given to a verifier.
    X,
}

impl Argument {
    /// The argument's name as written in the equation (`"A"`, `"B"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Argument::A => "A",
            Argument::B => "B",
            Argument::Q => "Q",
            Argument::R => "R",
            Argument::X => "X",
        }
    }
}

/// Which verification check refused a solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Check {
    /// The relative residual exceeds its tolerance.
    Residual,
    /// X is not symmetric to the tolerance.
    Symmetry,
    /// X has a negative eigenvalue beyond the tolerance (checked when Q >= 0).
    PositiveSemidefinite,
    /// The closed loop is not stable by the margin (spectral radius >= 1 - margin, or largest
    /// real part >= -margin (||A|| + ||BK||)).
    ClosedLoop,
}

impl Check {
    /// Short name of the check.
    pub fn name(self) -> &'static str {
        match self {
            Check::Residual => "relative residual",
            Check::Symmetry => "asymmetry",
            Check::PositiveSemidefinite => "X >= 0 (relative smallest eigenvalue)",
            Check::ClosedLoop => "closed-loop stability",
        }
    }
}

/// Why a Riccati solver or verifier refused. Eigenvalues are `(re, im)` in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RiccatiError {
    /// An argument holds NaN or an infinity.
    NonFinite {
        /// The offending argument.
        argument: Argument,
    },
    /// Q or R (or a candidate X) is not symmetric to working precision.
    NotSymmetric {
        /// The offending argument.
        argument: Argument,
        /// ||M - M'||_F / ||M||_F.
        asymmetry: f64,
    },
    /// R is not positive definite (its Cholesky factorization fails).
    RNotPositiveDefinite,
    /// Q has a negative eigenvalue (and indefinite Q was not allowed).
    QNotPositiveSemidefinite {
        /// The smallest eigenvalue of Q.
        min_eigenvalue: f64,
    },
    /// (A, B) has an uncontrollable mode on or outside the stability boundary.
    NotStabilizable {
        /// The uncontrollable eigenvalue of A.
        eigenvalue: (f64, f64),
    },
    /// (Q, A) has an unobservable mode on the stability boundary (the unit circle, or the
    /// imaginary axis), so the Hamiltonian / symplectic pencil has an eigenvalue there.
    NotDetectable {
        /// The unobservable eigenvalue of A.
        eigenvalue: (f64, f64),
    },
    /// The symplectic pencil has an eigenvalue on the unit circle (discrete): no stabilizing
    /// solution (the best candidate's closed loop stays on the circle).
    UnitCircleEigenvalue {
        /// The spectral radius of the best candidate's closed loop.
        spectral_radius: f64,
    },
    /// The Hamiltonian has an eigenvalue on the imaginary axis (continuous): no stabilizing
    /// solution (the best candidate's closed loop stays on the axis).
    ImaginaryAxisEigenvalue {
        /// The largest real part of the best candidate's closed loop.
        max_real_part: f64,
    },
    /// The doubling iteration did not converge (or broke down) within the iteration limit.
    NotConverged {
        /// Iterations done.
        iterations: u32,
    },
    /// A solution was found but failed a verification check.
    VerificationFailed {
        /// The check that failed.
        which: Check,
        /// Its value.
        value: f64,
        /// Its tolerance.
        tolerance: f64,
    },
}

impl core::fmt::Display for RiccatiError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RiccatiError::NonFinite { argument } => {
                write!(f, "{} holds NaN or an infinity", argument.name())
            }
            RiccatiError::NotSymmetric {
                argument,
                asymmetry,
            } => write!(
                f,
                "{} is not symmetric (||M - M'|| / ||M|| = {asymmetry:.3e})",
                argument.name()
            ),
            RiccatiError::RNotPositiveDefinite => write!(f, "R is not positive definite"),
            RiccatiError::QNotPositiveSemidefinite { min_eigenvalue } => write!(
                f,
                "Q is not positive semidefinite (smallest eigenvalue {min_eigenvalue:.3e})"
            ),
            RiccatiError::NotStabilizable {
                eigenvalue: (re, im),
            } => write!(
                f,
                "(A, B) is not stabilizable: the mode {re:.6} {im:+.6}i of A is uncontrollable"
            ),
            RiccatiError::NotDetectable {
                eigenvalue: (re, im),
            } => write!(
                f,
                "(Q, A) is not detectable: the mode {re:.6} {im:+.6}i of A on the stability \
                 boundary is unobservable from Q"
            ),
            RiccatiError::UnitCircleEigenvalue { spectral_radius } => write!(
                f,
                "no stabilizing solution to working precision: the symplectic pencil has an \
                 eigenvalue on (or within the stability margin of) the unit circle (closed-loop \
                 spectral radius {spectral_radius:.9})"
            ),
            RiccatiError::ImaginaryAxisEigenvalue { max_real_part } => write!(
                f,
                "no stabilizing solution to working precision: the Hamiltonian has an eigenvalue \
                 on (or within the stability margin of) the imaginary axis (closed-loop largest \
                 real part {max_real_part:.3e})"
            ),
            RiccatiError::NotConverged { iterations } => write!(
                f,
                "the doubling iteration did not converge in {iterations} iterations"
            ),
            RiccatiError::VerificationFailed {
                which,
                value,
                tolerance,
            } => write!(
                f,
                "the solution failed verification: {} = {value:.3e} (tolerance {tolerance:.3e})",
                which.name()
            ),
        }
    }
}

/// Solver settings. [`Options::default`] suits both words.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Doubling iterations allowed (each doubles the number of steps the iterate sums).
    pub max_iterations: u32,
    /// Newton refinement steps after the doubling (0: none, unless the residual is over its
    /// tolerance: then up to [`AUTO_REFINE_STEPS`]). Each costs a Stein/Lyapunov solve; a
    /// step that does not reduce the residual is discarded.
    pub refine_steps: u32,
    /// Accept an indefinite Q (the Riccati equation is then solved as given and X >= 0 is
    /// reported but not required, since a stabilizing X need not be semidefinite).
    pub allow_indefinite_q: bool,
    /// Tolerance on the relative residual and the asymmetry of X; `None`: `sqrt(eps)` of the
    /// word (1.5e-8 in f64, 3.5e-4 in f32).
    pub residual_tol: Option<f64>,
    /// Stability margin of the closed loop: spectral radius <= 1 - margin (discrete), largest
    /// real part <= -margin (||A||_F + ||BK||_F) (continuous); `None`: `3 sqrt(eps)` of the
    /// word (4.5e-8 in f64, 1.0e-3 in f32).
    pub stability_margin: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 64,
            refine_steps: 0,
            allow_indefinite_q: false,
            residual_tol: None,
            stability_margin: None,
        }
    }
}

impl Options {
    pub(crate) fn residual_tol<T: Real>(&self) -> f64 {
        self.residual_tol
            .unwrap_or_else(|| Float::sqrt(T::epsilon().wide()))
    }
    pub(crate) fn margin<T: Real>(&self) -> f64 {
        self.stability_margin.unwrap_or_else(default_margin::<T>)
    }
}

/// The default stability margin, `3 sqrt(eps)` (4.5e-8 in f64, 1.0e-3 in f32). A critical
/// problem (pencil eigenvalue on the boundary, where the doubling converges only linearly)
/// leaves a closed-loop eigenvalue about `sqrt(eps)` inside the boundary (3.2e-8 and, relative
/// to the loop's scale, 8e-9 in the tests), which no margin below that can tell from a stable
/// one; the closest genuinely stable benchmark loop (CAREX 2.5, e = 1e-6) is at 8e-8.
pub(crate) fn default_margin<T: Real>() -> f64 {
    3.0 * Float::sqrt(T::epsilon().wide())
}

/// The checks a solution passed, in f64.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Verification {
    /// ||Res(X)||_F over the sum of the Frobenius norms of the equation's terms.
    pub relative_residual: f64,
    /// ||X - X'||_F / ||X||_F.
    pub asymmetry: f64,
    /// The smallest eigenvalue of X.
    pub min_eigenvalue: f64,
    /// The largest |eigenvalue| of X (its 2-norm).
    pub max_eigenvalue: f64,
    /// Discrete: the spectral radius of A - BK; continuous: its largest real part.
    pub closed_loop: f64,
    /// Doubling iterations used (0 for a verified candidate).
    pub iterations: u32,
    /// Newton refinement steps kept.
    pub refinement_steps: u32,
}

/// A verified stabilizing solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution<T, const N: usize, const M: usize> {
    /// The stabilizing solution X (symmetric).
    pub x: Rect<T, N, N>,
    /// The gain K (M x N), u = -K x.
    pub k: Rect<T, M, N>,
    /// The closed-loop eigenvalues, of A - B K.
    pub closed_loop: [Complex<T>; N],
    /// The checks it passed.
    pub verification: Verification,
}

/// A verified stabilizing solution without the spectra ([`dare_gain`], [`dlqr_gain`]): it
/// passed every check [`Solution`] passes, with the same tolerances, but the checks that
/// need eigenvalues were first tried by cheap sufficient tests, and the eigenvalues were
/// computed (and the check settled by them) only where those were inconclusive:
///
/// - X >= 0 (`lambda_min >= -tol lambda_max`): the Cholesky factorization of
///   `X + tol max|x_ii| I` exists only if `lambda_min > -tol max|x_ii| >= -tol lambda_max`;
/// - `rho(A - BK) <= 1 - margin`: `rho(A_c) <= ||A_c^m||_F^(1/m)` for m = 1, 2, 4, ..., 256.
///
/// For a grid of designs whose closed loops are certified afterwards (`ufss schedule`), this
/// halves the cost of each design without weakening any check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gain<T, const N: usize, const M: usize> {
    /// The stabilizing solution X (symmetric).
    pub x: Rect<T, N, N>,
    /// The gain K (M x N), u = -K x.
    pub k: Rect<T, M, N>,
    /// ||Res(X)||_F over the sum of the Frobenius norms of the equation's terms.
    pub relative_residual: f64,
    /// Doubling iterations used.
    pub iterations: u32,
    /// Newton refinement steps kept.
    pub refinement_steps: u32,
}

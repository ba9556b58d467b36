//! UFSS flight code: what the vehicle's command-and-control computer runs.
//!
//! `#![no_std]`, no heap, no `unsafe`, no panics on bad data: every fallible entry point returns
//! a [`Result`] and leaves its state untouched when it refuses. Sizes are const generics; the
//! scalar is generic ([`Real`], implemented for `f64` and `f32`) so the same code can be run at
//! the word length of the target processor.
//!
//! Modules:
//! - [`ud`]: Bierman's U-D covariance factorization (C = U D U'), the scalar measurement update,
//!   Thornton's MWGS time update, colored-noise (Markov) propagation on the factors, and the
//!   conventional and Joseph covariance filters kept beside it as references (seed paper,
//!   section "Filter design time and measurement aspects"; Bierman 1977).
//! - [`ident`]: the seed paper's Phase II identifier, the batch-sequential U-D extended Kalman
//!   filter (eqs. (1)-(11), Figs. 8-9), with its per-measurement and dense-covariance baselines.
//! - [`linalg`]: small fixed-size dense helpers (Phi and Psi by the augmented matrix exponential,
//!   Van Loan 1978; Higham 2005).
//! - [`autopilot`]: the Phase I heading and depth/pitch autopilots (seed paper, "Heading
//!   Control", "Depth/Pitch Control", Figs. 4-6), a roll loop and the four-fin mixer.
//! - [`nav`]: dead reckoning in WGS-84 latitude/longitude as a U-D Kalman filter on position
//!   and water current, with gated position fixes ("Navigation and Guidance").
//! - [`guidance`]: waypoint (steer-to, LOS, integral LOS) and time-scheduled guidance,
//!   pop-ups for fixes, open-loop speed/trim/ballast commands.
//! - [`mission`]: the fixed-capacity mission control table and its validation.
//! - [`probe`]: square-wave and PRBS probing signals superposed on the fin commands of chosen
//!   legs, for identification (issue #10 item 11).
//! - [`acoustic`]: the acoustic command link's decoder and the transponder's status reply.
//! - [`ccs`]: one command-and-control cycle: sensor frame in, actuator frame and telemetry out.
//! - [`riccati`]: verified discrete and continuous algebraic Riccati solvers (structure-preserving
//!   doubling, Newton refinement) and LQ regulator design, for the Phase II self-tuning regulator.
//! - [`lqg`]: the Phase II LQG design at the CCS period (zero-order hold, integral state,
//!   Bryson weights, steady-state Kalman gain) and the gain-schedule table with its clamped
//!   multilinear lookup.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Matrix kernels index rows and columns by name (i, j, k) as the book writes them.
#![allow(clippy::needless_range_loop)]

#[cfg(test)]
extern crate std;

pub mod acoustic;
pub mod autopilot;
pub mod ccs;
pub mod guidance;
pub mod ident;
pub mod linalg;
pub mod lqg;
pub mod mission;
pub mod nav;
pub mod probe;
pub mod real;
pub mod riccati;
pub mod stc;
pub mod ud;
pub mod units;
pub mod word;

pub use real::Real;

/// The 16-bit float crate behind the `half` feature's [`Real`] words (`f16`, `bf16`).
#[cfg(feature = "half")]
pub use half;

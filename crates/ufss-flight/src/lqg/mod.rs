//! Phase II design: the LQ regulator with an integral state and the steady-state Kalman
//! estimator at the CCS period, and the gain-schedule table the self-tuning regulator reads
//! (seed paper, "Phase II", Fig. 7: the identifier's parameter estimate selects the gains).
//!
//! - [`design`]: zero-order-hold discretization ([`zoh`], by the augmented matrix exponential
//!   of [`crate::linalg::phi_psi`]: Van Loan 1978; Higham 2005), the integral-of-error
//!   augmentation ([`augment_integral`]), Bryson's-rule weights ([`bryson`]), the
//!   steady-state Kalman gain ([`kalman`]) and the whole LQG design at one model ([`design`]).
//! - [`schedule`]: [`GainSchedule`], a fixed-capacity table of (K, L) on a grid of up to
//!   [`MAX_AXES`] model parameters, read by multilinear interpolation that clamps to the grid's
//!   edge and flags it ([`GainSchedule::lookup`]); no allocation, no panics.
//!
//! Sizes are const generics: `N` plant states, `NA = N + 1` augmented states (the integral
//! slot; a design without integral action leaves it decoupled, with zero gain), `M` inputs,
//! `Z` measurements. Design and format notes: `docs/phase2.md`.

pub mod design;
pub mod schedule;

pub use design::{
    augment_integral, bryson, design, estimator_error, kalman, kalman_gain, process_covariance,
    regulator_loop, spectral_radius, zoh, Design, DesignError, Designer, Gains, Plant, Spec,
};
pub use schedule::{AxisName, Clamp, GainSchedule, GridRef, LookupFlags, ScheduleError, MAX_AXES};

//! The supervisor of the self-tuning regulator (issue 10, item 10): every cycle it decides,
//! from the identifier's health and the estimate, whether the LQG adapts (new gains from the
//! schedule at the estimate), holds the last good gains, or hands the elevator back to the
//! Phase I autopilot (fallback), and why. A pure function of the cycle's [`Health`], so each
//! condition is tested on its own and the CCS acts on the decision in the same cycle.
//! Generic over the number of identified parameters `P` (3 for the depth loop, 2 for the
//! heading loop).

use super::DNP;
use crate::Real;

/// The thresholds (validated by [`Supervisor::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervisor<T, const P: usize = DNP> {
    sigma_max: [T; P],
    nis_hold: T,
    nis_fallback: T,
    reject_hold: T,
    reject_fallback: T,
    window: usize,
}

/// The most cycles a health window holds.
pub const MAX_WINDOW: usize = 64;

/// What the supervisor looks at in one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Health<T, const P: usize = DNP> {
    /// The identifier refused the cycle (filter error, non-finite data).
    pub filter_error: bool,
    /// The parameter estimate.
    pub estimate: [T; P],
    /// Its standard deviations.
    pub sigma: [T; P],
    /// The schedule lookup clamped a coordinate (off the grid, or NaN).
    pub off_grid: bool,
    /// Cycles in the health window so far.
    pub cycles: usize,
    /// Mean normalized innovation squared per scalar measurement over the window.
    pub nis: T,
    /// Fraction of the scalar measurements the residual gate rejected over the window.
    pub rejected: T,
    /// The schedule's gains at the estimate stabilize the current best model (the model at
    /// the estimate: LQ loop and estimator error spectral radius below 1).
    pub candidate_stable: bool,
    /// The last good gains (those held) stabilize the current best model.
    pub held_stable: bool,
}

/// The regulator's decision for one cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// New gains from the schedule at the estimate.
    Adapt,
    /// The last good gains.
    Hold(super::Reason),
    /// The Phase I autopilot.
    Fallback(super::Reason),
}

impl<T: Real, const P: usize> Supervisor<T, P> {
    /// Thresholds: adapt only while every `sigma[i] <= sigma_max[i]`; over `window` cycles
    /// (1 to [`MAX_WINDOW`]) the mean NIS per scalar must stay at most `nis_hold` to adapt and
    /// at most `nis_fallback` (the filter diverging) to fly the LQG at all, the rejected
    /// fraction at most `reject_hold` to adapt and at most `reject_fallback` (the filter
    /// locking itself out) to fly the LQG.
    pub fn new(
        sigma_max: [T; P],
        nis: (T, T),
        rejected: (T, T),
        window: usize,
    ) -> Result<Self, &'static str> {
        let pos = |v: T| v.is_finite() && v > T::zero();
        if !sigma_max.iter().all(|v| pos(*v)) {
            return Err("sigma_max must be finite and positive");
        }
        if !(pos(nis.0) && pos(nis.1) && nis.0 <= nis.1) {
            return Err("the NIS bounds must be positive with hold <= fallback");
        }
        let frac = |v: T| v.is_finite() && v >= T::zero() && v <= T::one();
        if !(frac(rejected.0) && frac(rejected.1) && rejected.0 <= rejected.1) {
            return Err("the rejected fractions must be in 0..1 with hold <= fallback");
        }
        if window == 0 || window > MAX_WINDOW {
            return Err("the window must be 1 to 64 cycles");
        }
        Ok(Self {
            sigma_max,
            nis_hold: nis.0,
            nis_fallback: nis.1,
            reject_hold: rejected.0,
            reject_fallback: rejected.1,
            window,
        })
    }

    /// The health window (cycles).
    pub fn window(&self) -> usize {
        self.window
    }

    /// The sigma thresholds.
    pub fn sigma_max(&self) -> &[T; P] {
        &self.sigma_max
    }

    /// The decision. Fallback conditions first (any one reverts to Phase I): an identifier
    /// error, a non-finite estimate, an estimate off the grid, a diverging filter (window NIS
    /// over `nis_fallback`), a filter locking itself out (rejected fraction over
    /// `reject_fallback`); then the hold conditions: the window not yet full, sigma over its
    /// threshold, NIS or rejected fraction over their hold bounds, the schedule's gains not
    /// stabilizing the current best model. Gains are only ever put in use when they
    /// stabilize the current best model: adapting needs the candidate stable, holding the
    /// held gains (else fallback, [`super::Reason::Unstable`]).
    pub fn decide(&self, h: &Health<T, P>) -> Decision {
        use super::Reason as R;
        let full = h.cycles >= self.window;
        if h.filter_error {
            return Decision::Fallback(R::FilterError);
        }
        if !h
            .estimate
            .iter()
            .chain(h.sigma.iter())
            .all(|v| v.is_finite())
        {
            return Decision::Fallback(R::NotFinite);
        }
        if h.off_grid {
            return Decision::Fallback(R::OffGrid);
        }
        if full && !within(h.nis, self.nis_fallback) {
            return Decision::Fallback(R::Diverging);
        }
        if full && !within(h.rejected, self.reject_fallback) {
            return Decision::Fallback(R::LockedOut);
        }
        let hold = if !full {
            Some(R::WarmingUp)
        } else if h.sigma.iter().zip(&self.sigma_max).any(|(s, m)| s > m) {
            Some(R::SigmaHigh)
        } else if !within(h.nis, self.nis_hold) || !within(h.rejected, self.reject_hold) {
            Some(R::Unhealthy)
        } else if !h.candidate_stable {
            Some(R::CandidateUnstable)
        } else {
            None
        };
        match hold {
            None => Decision::Adapt,
            Some(_) if !h.held_stable => Decision::Fallback(R::Unstable),
            Some(r) => Decision::Hold(r),
        }
    }
}

/// `v <= bound`, false for NaN (a NaN statistic fails every bound).
fn within<T: Real>(v: T, bound: T) -> bool {
    v <= bound
}

impl<T: Real, const P: usize> Supervisor<T, P> {
    /// The supervisor in the word `U`: thresholds checked and validated again by
    /// [`Supervisor::new`] ([`crate::word`]).
    #[allow(clippy::result_large_err)] // crate::word::WordError, by value (no heap)
    pub fn to_word<U: Real>(&self) -> Result<Supervisor<U, P>, crate::word::WordError> {
        use crate::word::{checked, checked_array, Refusal, WordError};
        let sigma_max = checked_array(&self.sigma_max).map_err(|e| e.within("sigma_max"))?;
        #[allow(clippy::result_large_err)]
        let f = |v: T, name| checked(v).map_err(|e: WordError| e.within(name));
        let nis = (
            f(self.nis_hold, "nis_hold")?,
            f(self.nis_fallback, "nis_fallback")?,
        );
        let rejected = (
            f(self.reject_hold, "reject_hold")?,
            f(self.reject_fallback, "reject_fallback")?,
        );
        Supervisor::new(sigma_max, nis, rejected, self.window)
            .map_err(|e| WordError::refused::<U>(Refusal::Supervisor(e)))
    }
}

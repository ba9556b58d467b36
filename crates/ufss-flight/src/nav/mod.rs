//! Horizontal navigation: dead reckoning in geodetic latitude and longitude (WGS-84) from
//! through-water speed and heading, corrected by position fixes (OMEGA or GPS) taken when the
//! vehicle pops up (seed paper, "Navigation and Guidance").
//!
//! The paper's dead reckoning is carried as a small U-D Kalman filter ([`crate::ud::UdFilter`],
//! Bierman 1977) on the state `x = (dn, de, c_n, c_e)`: the north and east offsets (m) of the
//! vehicle from the geodetic point the estimate is anchored at, and the water current (set and
//! drift as north and east components, m/s). Between fixes
//!
//! `dn' = dn + (U cos psi + c_n) dt`, `de' = de + (U sin psi + c_e) dt`, `c' = c + w_c`,
//!
//! with process noise along and across the track from the speed-log and compass errors and a
//! random walk on the current. After every step the position offset is folded into the
//! geodetic anchor with the WGS-84 radii of curvature (Groves 2013, eqs. (2.105)-(2.106),
//! (2.111)), so the tangent plane is re-anchored at the vehicle each cycle and stays small;
//! the covariance, in metres, is unchanged by the move. A fix is converted to metres from the
//! anchor the same way and applied as two scalar updates after a joint chi-square residual
//! gate; because the current is correlated with the position error it accumulates, each fix
//! also estimates the current, and dead reckoning improves between fixes.
//!
//! Two guards keep the covariance honest (they answer the qualification campaign's "GPS fixes
//! locked out", docs/campaigns.md):
//!
//! * **Dead-reckoning drift.** The speed-log and compass errors above are white per step, so
//!   they grow the position sigma only as the square root of the distance run; a real
//!   navigator's error, and the current mis-estimated from a short run of fixes, grows in
//!   proportion to it. The position therefore also gets process noise so that its sigma per axis
//!   grows by at least [`NavConfig::drift_fraction`] of the distance run since the last accepted
//!   fix `d`: each step adds `f^2 ((d + U dt)^2 - d^2)` to the position variances. The default
//!   1 % is the compass sigma (1 deg = 1.7 % cross-track) and speed-log sigma (0.05 m/s at
//!   5 m/s = 1 % along-track) read as errors that persist over a leg.
//! * **Consistent rejections.** After [`NavConfig::reset_after`] rejected fixes in a row that
//!   all lie within `3 sigma_fix` of the first of them (they agree with each other, so the
//!   estimate, not the fixes, is wrong) the navigator resets to the last fix: position sigma the
//!   fix's, current kept but its sigma back to the initial one, reported as accepted with
//!   [`FixReport::reset`].

mod geodesy;

pub use geodesy::{
    meridian_radius, ned_offset, offset_position, transverse_radius, wrap_lon, LatLon, WGS84_A,
    WGS84_E2, WGS84_F,
};

use crate::ud::{CovarianceFilter, FilterError, UdFilter};
use crate::Real;

/// Navigation filter settings (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavConfig<T> {
    /// Step interval (s): the CCS period.
    pub dt: T,
    /// Speed-log error, one sigma (m/s), as white noise on the along-track velocity.
    pub speed_sd: T,
    /// Compass error, one sigma (rad), as white noise on the cross-track velocity (U sd).
    pub heading_sd: T,
    /// Random walk of the current (m/s per sqrt(s)).
    pub current_walk: T,
    /// Initial position uncertainty, one sigma per axis (m).
    pub initial_position_sd: T,
    /// Initial current uncertainty, one sigma per axis (m/s).
    pub initial_current_sd: T,
    /// Fix residual gate: reject when y' S^-1 y exceeds this (chi-square, 2 degrees of
    /// freedom; 13.8 is the 99.9 % point).
    pub fix_gate_chi2: T,
    /// Dead-reckoning drift, one sigma per axis as a fraction of the distance run since the
    /// last accepted fix (see the module notes).
    pub drift_fraction: T,
    /// Rejected fixes in a row, agreeing within 3 fix sigmas, after which the navigator resets
    /// to the fix (0: never).
    pub reset_after: u32,
}

impl<T: Real> NavConfig<T> {
    /// Defaults for the UFSS at 1 Hz: speed log 0.05 m/s, compass 1 deg, current walk
    /// 2e-4 m/s/sqrt(s), launch position 10 m, current 0.3 m/s, gate 13.8, drift 1 % of
    /// distance run, reset after 10 consistent rejections.
    pub fn nominal(dt_s: f64) -> Self {
        Self {
            dt: T::lit(dt_s),
            speed_sd: T::lit(0.05),
            heading_sd: T::lit(1f64.to_radians()),
            current_walk: T::lit(2e-4),
            initial_position_sd: T::lit(10.0),
            initial_current_sd: T::lit(0.3),
            fix_gate_chi2: T::lit(13.8),
            drift_fraction: T::lit(0.01),
            reset_after: 10,
        }
    }

    fn check(&self) -> Result<(), NavError> {
        let pos = [
            self.dt,
            self.initial_position_sd,
            self.initial_current_sd,
            self.fix_gate_chi2,
        ];
        let nonneg = [
            self.speed_sd,
            self.heading_sd,
            self.current_walk,
            self.drift_fraction,
        ];
        if pos.iter().all(|v| v.is_finite() && *v > T::zero())
            && nonneg.iter().all(|v| v.is_finite() && *v >= T::zero())
        {
            Ok(())
        } else {
            Err(NavError::Config)
        }
    }
}

/// Why a navigation call was refused (the state is then unchanged).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NavError {
    /// A setting is not finite or out of range (dt, sigmas, gate must be > 0 or >= 0).
    Config,
    /// A position (launch point or fix) is not a valid latitude/longitude.
    Position,
    /// A fix's standard deviation is not finite and > 0.
    FixSigma,
    /// The U-D filter refused an operation.
    Filter(FilterError),
}

impl From<FilterError> for NavError {
    fn from(e: FilterError) -> Self {
        NavError::Filter(e)
    }
}

/// The outcome of one position fix.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FixReport<T> {
    /// False when the residual gate rejected the fix.
    pub accepted: bool,
    /// Innovation north, east (m): fix minus estimate.
    pub y: [T; 2],
    /// Normalized squared innovation y' S^-1 y.
    pub chi2: T,
    /// True when this fix reset the navigator after a run of consistent rejections
    /// ([`NavConfig::reset_after`]); `accepted` is then true too.
    pub reset: bool,
}

/// The navigation state: geodetic anchor (f64; the estimate) and the U-D filter.
#[derive(Clone, Debug)]
pub struct NavState<T: Real> {
    /// Estimated position.
    pub position: LatLon,
    /// Filter on (dn, de, c_n, c_e); dn and de are zero after every call.
    pub filter: UdFilter<T, 4>,
    /// Number of fixes accepted and rejected.
    pub fixes_accepted: u32,
    /// Fixes rejected by the gate.
    pub fixes_rejected: u32,
    /// The last fix's report.
    pub last_fix: Option<FixReport<T>>,
    /// Distance run through the water since the last accepted fix (m), for the drift noise.
    pub distance_since_fix: T,
    /// Rejected fixes in a row that agree with the first of them, and that first fix.
    pub rejected_run: (u32, LatLon),
}

/// Dead reckoning with fixes: configured once, stepping a [`NavState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Navigator<T> {
    /// Settings.
    pub config: NavConfig<T>,
}

impl<T: Real> Navigator<T> {
    /// A navigator with checked settings.
    pub fn new(config: NavConfig<T>) -> Result<Self, NavError> {
        config.check()?;
        Ok(Self { config })
    }

    /// The initial state at `start` with zero current and the configured uncertainties.
    pub fn init(&self, start: LatLon) -> Result<NavState<T>, NavError> {
        if !start.is_valid() {
            return Err(NavError::Position);
        }
        let p = self.config.initial_position_sd * self.config.initial_position_sd;
        let c = self.config.initial_current_sd * self.config.initial_current_sd;
        Ok(NavState {
            position: start,
            filter: UdFilter::from_diagonal([T::zero(); 4], [p, p, c, c])?,
            fixes_accepted: 0,
            fixes_rejected: 0,
            last_fix: None,
            distance_since_fix: T::zero(),
            rejected_run: (0, start),
        })
    }

    /// One dead-reckoning step over `dt` with through-water speed `speed` (m/s), heading `psi`
    /// (rad from true north) and depth (m, for the radius of curvature at height -depth).
    pub fn predict(
        &self,
        st: &mut NavState<T>,
        speed: T,
        psi: T,
        depth: T,
    ) -> Result<(), NavError> {
        let dt = self.config.dt;
        let (s, c) = psi.sin_cos();
        let z = T::zero();
        let o = T::one();
        let phi = [[o, z, dt, z], [z, o, z, dt], [z, z, o, z], [z, z, z, o]];
        let g = [[c, s, z, z], [-s, c, z, z], [z, z, o, z], [z, z, z, o]];
        let along = self.config.speed_sd * dt;
        let across = self.config.heading_sd * speed.abs() * dt;
        let walk = self.config.current_walk * self.config.current_walk * dt;
        let d0 = st.distance_since_fix;
        let d1 = d0 + speed.abs() * dt;
        let f2 = self.config.drift_fraction * self.config.drift_fraction;
        let drift = f2 * (d1 * d1 - d0 * d0);
        // The drift is isotropic, so it adds to both rotated (along, across) axes alike.
        let q = [along * along + drift, across * across + drift, walk, walk];
        let bu = [speed * c * dt, speed * s * dt, z, z];
        if !(bu.iter().all(|v| v.is_finite()) && depth.is_finite()) {
            return Err(NavError::Filter(FilterError::NonFinite {
                operand: crate::ud::Operand::X,
                index: 0,
            }));
        }
        let saved = st.filter;
        let r = st
            .filter
            .predict(&phi, &g, &q)
            .and_then(|_| st.filter.add_known_input(&bu));
        if let Err(e) = r {
            st.filter = saved;
            return Err(e.into());
        }
        st.distance_since_fix = d1;
        self.fold(st, depth)
    }

    /// Moves the anchor to the estimate: position += (dn, de), then dn = de = 0.
    fn fold(&self, st: &mut NavState<T>, depth: T) -> Result<(), NavError> {
        let x = *st.filter.x();
        st.position = offset_position(&st.position, x[0].wide(), x[1].wide(), -depth.wide());
        let z = T::zero();
        st.filter.add_known_input(&[-x[0], -x[1], z, z])?;
        Ok(())
    }

    /// A position fix at `fix` with one-sigma error `sigma_m` per axis, gated by its residual.
    /// A rejected fix leaves the state unchanged (except the counters and report).
    pub fn fix(
        &self,
        st: &mut NavState<T>,
        fix: &LatLon,
        sigma_m: T,
        depth: T,
    ) -> Result<FixReport<T>, NavError> {
        if !fix.is_valid() {
            return Err(NavError::Position);
        }
        if !(sigma_m.is_finite() && sigma_m > T::zero() && depth.is_finite()) {
            return Err(NavError::FixSigma);
        }
        let (zn, ze) = ned_offset(&st.position, fix, -depth.wide());
        let (zn, ze) = (T::lit(zn), T::lit(ze));
        let x = *st.filter.x();
        let y = [zn - x[0], ze - x[1]];
        let p = st.filter.covariance();
        let r = sigma_m * sigma_m;
        let (a, b, d) = (p[0][0] + r, p[0][1], p[1][1] + r);
        let det = a * d - b * b;
        let chi2 = (d * y[0] * y[0] - (b + b) * y[0] * y[1] + a * y[1] * y[1]) / det;
        let accepted = det > T::zero() && chi2.is_finite() && chi2 <= self.config.fix_gate_chi2;
        let mut report = FixReport {
            accepted,
            y,
            chi2,
            reset: false,
        };
        if !accepted {
            if self.consistent_rejections(st, fix, sigma_m, depth) {
                self.reset_to(st, sigma_m)?;
                report.accepted = true;
                report.reset = true;
                st.last_fix = Some(report);
                st.fixes_accepted = st.fixes_accepted.saturating_add(1);
                self.fold_fix(st, zn, ze, depth)?;
                return Ok(report);
            }
            st.last_fix = Some(report);
            st.fixes_rejected = st.fixes_rejected.saturating_add(1);
            return Ok(report);
        }
        st.last_fix = Some(report);
        st.rejected_run.0 = 0;
        let saved = st.filter;
        let z = T::zero();
        let o = T::one();
        let r1 = st
            .filter
            .update(zn, &[o, z, z, z], r, None)
            .and_then(|_| st.filter.update(ze, &[z, o, z, z], r, None));
        if let Err(e) = r1 {
            st.filter = saved;
            return Err(e.into());
        }
        st.fixes_accepted = st.fixes_accepted.saturating_add(1);
        st.distance_since_fix = T::zero();
        self.fold(st, depth)?;
        Ok(report)
    }

    /// Counts a rejected fix into the run of rejections that agree (within 3 fix sigmas of the
    /// run's first fix); true when the run has reached [`NavConfig::reset_after`].
    fn consistent_rejections(
        &self,
        st: &mut NavState<T>,
        fix: &LatLon,
        sigma_m: T,
        depth: T,
    ) -> bool {
        let (count, first) = st.rejected_run;
        let (dn, de) = ned_offset(&first, fix, -depth.wide());
        // Compared squared: no square root (`hypot` is not in `core` for a no_std build).
        let limit = 3.0 * sigma_m.wide();
        let agrees = count > 0 && dn * dn + de * de <= limit * limit;
        st.rejected_run = if agrees {
            (count.saturating_add(1), first)
        } else {
            (1, *fix)
        };
        self.config.reset_after > 0 && st.rejected_run.0 >= self.config.reset_after
    }

    /// Resets the filter for a position at the fix: position variance the fix's, no
    /// correlations, current kept with its initial variance.
    fn reset_to(&self, st: &mut NavState<T>, sigma_m: T) -> Result<(), NavError> {
        let x = *st.filter.x();
        let r = sigma_m * sigma_m;
        let c = self.config.initial_current_sd * self.config.initial_current_sd;
        st.filter = UdFilter::from_diagonal([x[0], x[1], x[2], x[3]], [r, r, c, c])?;
        st.rejected_run.0 = 0;
        st.distance_since_fix = T::zero();
        Ok(())
    }

    /// Puts the estimate at the fix offset (zn, ze) from the anchor, then folds it.
    fn fold_fix(&self, st: &mut NavState<T>, zn: T, ze: T, depth: T) -> Result<(), NavError> {
        let x = *st.filter.x();
        let z = T::zero();
        st.filter.add_known_input(&[zn - x[0], ze - x[1], z, z])?;
        self.fold(st, depth)
    }
}

impl<T: Real> NavState<T> {
    /// Estimated current (north, east), m/s.
    pub fn current(&self) -> [T; 2] {
        let x = self.filter.x();
        [x[2], x[3]]
    }

    /// Current set (direction toward which it flows, rad from north, 0..2 pi) and drift (m/s).
    pub fn set_and_drift(&self) -> (T, T) {
        let [n, e] = self.current();
        let mut set = e.atan2(n);
        if set < T::zero() {
            set = set + T::lit(core::f64::consts::TAU);
        }
        (set, (n * n + e * e).sqrt())
    }

    /// One-sigma position uncertainty north and east (m).
    pub fn position_sd(&self) -> [T; 2] {
        let d = self.filter.covariance_diagonal();
        [d[0].sqrt(), d[1].sqrt()]
    }
}

//! Heading autopilot (seed paper, "Heading Control", Fig. 4).

use super::{clamp_sym, deg};
use crate::Real;

/// Wraps an angle to (-pi, pi].
///
/// Used on the heading error so that a heading change of any size up to 360 deg turns the
/// short way (350 deg -> 10 deg is +20 deg, through north). A non-finite input gives NaN.
pub fn wrap_pi<T: Real>(a: T) -> T {
    if !a.is_finite() {
        return T::nan();
    }
    let two_pi = T::lit(core::f64::consts::TAU);
    let pi = T::lit(core::f64::consts::PI);
    let mut w = a - two_pi * ((a + pi) / two_pi).floor();
    // floor puts w in [-pi, pi); move -pi to +pi, and guard against rounding at the ends.
    if w <= -pi {
        w = w + two_pi;
    }
    if w > pi {
        w = w - two_pi;
    }
    w
}

/// The Phase I heading law: an outer heading-to-rudder loop and an inner yaw-rate loop,
///
/// `delta_r = K_psi * wrap(psi - psi_c) + K_r * r`, limited to `+-rudder_limit`
///
/// (seed paper, "Heading Control", Fig. 4: nominal K_psi = -0.3 deg/deg, K_r = -0.3 deg/deg/s,
/// rudder command limit 25 deg, 1 Hz). The law is static, so its discretization at the CCS
/// rate is the sample-and-hold of the analog design; it has no state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingAutopilot<T> {
    /// Heading gain (rad of rudder per rad of heading error; equal to deg/deg).
    pub k_psi: T,
    /// Yaw-rate gain (rad of rudder per rad/s, i.e. seconds; equal to deg/deg/s).
    pub k_r: T,
    /// Rudder command limit (rad).
    pub rudder_limit: T,
}

/// One heading-autopilot output, with its internals for telemetry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeadingOutput<T> {
    /// Rudder command after the limit (rad).
    pub rudder: T,
    /// Heading error wrap(psi - psi_c) (rad).
    pub error: T,
    /// Rudder command before the limit (rad).
    pub unlimited: T,
    /// True when the rudder limit was active (or an input was not finite).
    pub saturated: bool,
}

impl<T: Real> HeadingAutopilot<T> {
    /// Gains in the paper's units: `k_psi_deg_per_deg`, `k_r_deg_per_deg_s`, `rudder_limit_deg`.
    pub fn from_paper(
        k_psi_deg_per_deg: f64,
        k_r_deg_per_deg_s: f64,
        rudder_limit_deg: f64,
    ) -> Self {
        Self {
            k_psi: T::lit(k_psi_deg_per_deg),
            k_r: T::lit(k_r_deg_per_deg_s),
            rudder_limit: deg(rudder_limit_deg),
        }
    }

    /// The paper's nominal design: -0.3 deg/deg, -0.3 deg/deg/s, 25 deg.
    pub fn nominal() -> Self {
        Self::from_paper(-0.3, -0.3, 25.0)
    }

    /// One sample: heading `psi` and command `psi_c` (rad, any range), yaw rate `r` (rad/s).
    /// A non-finite input gives a zero rudder and `saturated = true`.
    pub fn step(&self, psi: T, psi_c: T, r: T) -> HeadingOutput<T> {
        let error = wrap_pi(psi - psi_c);
        let unlimited = self.k_psi * error + self.k_r * r;
        let (rudder, saturated) = clamp_sym(unlimited, self.rudder_limit);
        HeadingOutput {
            rudder,
            error,
            unlimited,
            saturated,
        }
    }
}

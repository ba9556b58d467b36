//! Roll loop on differential fin deflection (not in the Phase I paper; an addition of issue 5).

use super::{clamp_sym, deg};
use crate::Real;

/// Roll law `a = K_phi (phi - phi_c) + K_p p`, limited to `+-roll_limit`, applied as a
/// differential deflection by [`super::FinMixer`] (positive `a` rolls starboard down).
///
/// The paper gives no roll loop (the vehicle is roll-stabilised by its 0.5 in CB-CG offset,
/// "Research Vehicle Overview"); this damps the roll due to propeller torque and turns. Gains in
/// the paper's style (negative, deg/deg and deg/deg/s); the nominal values are assumptions
/// (`docs/ccs.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollAutopilot<T> {
    /// Roll gain (rad/rad).
    pub k_phi: T,
    /// Roll-rate gain (s).
    pub k_p: T,
    /// Differential deflection limit (rad).
    pub roll_limit: T,
    /// Loop enabled (disabled: zero deflection).
    pub enabled: bool,
}

/// Roll-loop output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RollOutput<T> {
    /// Differential deflection command after the limit (rad).
    pub roll: T,
    /// Limit active (or an input not finite).
    pub saturated: bool,
}

impl<T: Real> RollAutopilot<T> {
    /// From the paper-style units.
    pub fn from_paper(k_phi_deg_per_deg: f64, k_p_deg_per_deg_s: f64, limit_deg: f64) -> Self {
        Self {
            k_phi: T::lit(k_phi_deg_per_deg),
            k_p: T::lit(k_p_deg_per_deg_s),
            roll_limit: deg(limit_deg),
            enabled: true,
        }
    }

    /// Assumed nominal: -0.5 deg/deg, -0.5 deg/deg/s, 5 deg differential.
    pub fn nominal() -> Self {
        Self::from_paper(-0.5, -0.5, 5.0)
    }

    /// One sample: roll `phi`, command `phi_c` (rad), roll rate `p` (rad/s).
    pub fn step(&self, phi: T, phi_c: T, p: T) -> RollOutput<T> {
        if !self.enabled {
            return RollOutput::default();
        }
        let (roll, saturated) =
            clamp_sym(self.k_phi * (phi - phi_c) + self.k_p * p, self.roll_limit);
        RollOutput { roll, saturated }
    }
}

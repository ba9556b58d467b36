//! The Phase II self-tuning regulator in the CCS (seed paper, "Phase II: Adaptive Control",
//! Fig. 7; docs/phase2.md, "In the CCS").
//!
//! - [`law`]: the LQG depth/pitch law ([`LqgLaw`]: steady-state current estimator, integral
//!   of the measured depth error, fin limit with anti-windup, the unit map between the CCS's
//!   SI sensors and the model's units).
//! - [`DepthLaw`]: which law the CCS flies in depth-keeping mission flight: the paper's
//!   Phase I autopilot, or the LQG on fixed gains. The Phase I autopilot always runs beside
//!   it (its mode decides depth-keeping, its elevator is the hand-over's starting point and
//!   the fallback); pre-dive, the initial dive (the Phase I transition mode), pop-ups,
//!   completion, aborts and depth changes beyond the capture band stay on Phase I.
//!
//! Sizes are those of the UFSS depth/pitch model (docs/phase2.md): [`DN`] states, [`DZ`]
//! outputs, one input.

pub mod law;

pub use law::{LawError, LawOutput, LawState, LoopDesign, LqgLaw, Signals};

use crate::autopilot::DepthOutput;
use crate::ccs::PerSensor;
use crate::Real;

/// Plant states of the depth/pitch model (x1, pitch rate, pitch, depth rate, depth).
pub const DN: usize = 5;
/// Augmented states (the integral of the depth error last).
pub const DNA: usize = DN + 1;
/// Measurements (depth, pitch, pitch rate).
pub const DZ: usize = 3;

/// Which law has the elevator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StcMode {
    /// The Phase I depth autopilot (transition and surface modes, or not configured).
    #[default]
    Phase1,
    /// The LQG on fixed gains.
    Lqg,
}

impl StcMode {
    /// Telemetry code: 0 phase1, 1 lqg.
    pub const fn code(self) -> u8 {
        match self {
            StcMode::Phase1 => 0,
            StcMode::Lqg => 1,
        }
    }

    /// Name in events and files.
    pub const fn name(self) -> &'static str {
        match self {
            StcMode::Phase1 => "phase1",
            StcMode::Lqg => "lqg",
        }
    }
}

/// Why the mode is what it is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Reason {
    /// Flying as configured.
    #[default]
    None,
    /// Phase I flies: not depth-keeping mission flight (pre-dive, the initial dive's
    /// transition mode, a pop-up, completion, an abort).
    NotDepthKeeping,
    /// Phase I flies: the depth error is beyond the capture band (a depth change).
    OutsideBand,
    /// Phase I flies: a depth/pitch input of the Phase I autopilot was not finite.
    InputFault,
}

impl Reason {
    /// Telemetry code.
    pub const fn code(self) -> u8 {
        match self {
            Reason::None => 0,
            Reason::NotDepthKeeping => 1,
            Reason::OutsideBand => 2,
            Reason::InputFault => 3,
        }
    }

    /// Name in events and files.
    pub const fn name(self) -> &'static str {
        match self {
            Reason::None => "none",
            Reason::NotDepthKeeping => "not depth-keeping",
            Reason::OutsideBand => "outside the capture band",
            Reason::InputFault => "input fault",
        }
    }
}

/// The depth law the CCS flies in depth-keeping mission flight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum DepthLaw<T> {
    /// The paper's Phase I depth autopilot throughout (the flown system).
    #[default]
    Classical,
    /// The LQG law on one fixed design (from `lqg::design` or a schedule point).
    Lqg {
        /// The law.
        law: LqgLaw<T>,
        /// Its loop and gains.
        design: LoopDesign<T>,
    },
}

/// The regulator's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StcState<T> {
    /// The LQG law's estimate and integral.
    pub law: LawState<T>,
    /// The mode of the last cycle.
    pub mode: StcMode,
}

/// What the regulator did this cycle (telemetry).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StcTelemetry<T> {
    /// Which law had the elevator.
    pub mode: StcMode,
    /// Why.
    pub reason: Reason,
    /// The LQ gains in use (model units; zero while Phase I flies).
    pub k: [T; DNA],
    /// The integral state (model units x s).
    pub integral: T,
    /// The integral was held by the anti-windup.
    pub integral_held: bool,
}

/// What the cycle's depth situation is, for [`DepthLaw::regulate`].
#[derive(Clone, Copy, Debug)]
pub struct DepthSituation<'a, T> {
    /// The CCS is in mission flight (not pre-dive, pop-up, complete or abort).
    pub mission: bool,
    /// The screened sensor values.
    pub held: &'a PerSensor<T>,
    /// The depth command (m).
    pub depth_c: T,
}

impl<T: Real> DepthLaw<T> {
    /// The elevator of the cycle: the Phase I output `phase1` as it is, or with the elevator
    /// of the LQG law when depth-keeping (bumpless hand-over on engaging).
    pub fn regulate(
        &self,
        st: &mut StcState<T>,
        s: &DepthSituation<T>,
        phase1: DepthOutput<T>,
    ) -> (DepthOutput<T>, StcTelemetry<T>) {
        let DepthLaw::Lqg { law, design } = self else {
            return (phase1, StcTelemetry::default());
        };
        let engaged = st.mode == StcMode::Lqg;
        let reason = if phase1.input_fault {
            Reason::InputFault
        } else if !s.mission || phase1.mode != crate::autopilot::DepthMode::Depth {
            Reason::NotDepthKeeping
        } else if !law.in_band(phase1.error, engaged) {
            Reason::OutsideBand
        } else {
            Reason::None
        };
        if reason != Reason::None {
            st.mode = StcMode::Phase1;
            return (
                phase1,
                StcTelemetry {
                    reason,
                    ..StcTelemetry::default()
                },
            );
        }
        if !engaged {
            law.engage(&mut st.law, design, s.held, s.depth_c, phase1.elevator);
            st.mode = StcMode::Lqg;
        }
        let out = law.step(&mut st.law, design, s.held, s.depth_c);
        let tel = StcTelemetry {
            mode: StcMode::Lqg,
            reason,
            k: design.gains.k[0],
            integral: st.law.xi,
            integral_held: out.integral_held,
        };
        let flown = DepthOutput {
            elevator: out.elevator,
            elevator_saturated: out.saturated,
            ..phase1
        };
        (flown, tel)
    }
}

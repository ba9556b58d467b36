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

pub mod adapt;
pub mod law;
pub mod supervisor;

pub use adapt::{
    closed_loop_radius, stable, AdaptError, AdaptState, AdaptTelemetry, Adaptive, DepthIdentifier,
    DepthSchedule, GainSource, NoSchedule, ScheduleSource, DNI, SCHEDULE_CAPACITY,
};
pub use law::{LawError, LawOutput, LawState, LoopDesign, LqgLaw, Signals};
pub use supervisor::{Decision, Health, Supervisor};

use crate::autopilot::DepthOutput;
use crate::ccs::PerSensor;
use crate::Real;

/// Plant states of the depth/pitch model (x1, pitch rate, pitch, depth rate, depth).
pub const DN: usize = 5;
/// Augmented states (the integral of the depth error last).
pub const DNA: usize = DN + 1;
/// Measurements (depth, pitch, pitch rate).
pub const DZ: usize = 3;
/// Identified parameters (the schedule's axes).
pub const DNP: usize = 3;

/// Which law has the elevator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StcMode {
    /// The Phase I depth autopilot (transition and surface modes, or not configured).
    #[default]
    Phase1,
    /// The LQG on fixed gains.
    Lqg,
    /// The LQG on gains following the estimate.
    Adapting,
    /// The LQG on the last good gains.
    Held,
    /// The Phase I autopilot because a fallback condition holds.
    Fallback,
}

impl StcMode {
    /// Telemetry code: 0 phase1, 1 lqg, 2 adapting, 3 held, 4 fallback.
    pub const fn code(self) -> u8 {
        match self {
            StcMode::Phase1 => 0,
            StcMode::Lqg => 1,
            StcMode::Adapting => 2,
            StcMode::Held => 3,
            StcMode::Fallback => 4,
        }
    }

    /// Name in events and files.
    pub const fn name(self) -> &'static str {
        match self {
            StcMode::Phase1 => "phase1",
            StcMode::Lqg => "lqg",
            StcMode::Adapting => "adapting",
            StcMode::Held => "held",
            StcMode::Fallback => "fallback",
        }
    }

    /// Whether the LQG law has the elevator.
    pub const fn is_lqg(self) -> bool {
        matches!(self, StcMode::Lqg | StcMode::Adapting | StcMode::Held)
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
    /// Held: the health window is not full yet.
    WarmingUp,
    /// Held: a parameter's sigma is over its threshold.
    SigmaHigh,
    /// Held: the NIS or the rejected fraction is over its hold bound.
    Unhealthy,
    /// Held: the new gains would not stabilize the current best model.
    CandidateUnstable,
    /// Fallback: the identifier refused the cycle (filter error, non-finite data).
    FilterError,
    /// Fallback: the estimate or its sigma is not finite.
    NotFinite,
    /// Fallback: the estimate is off the schedule's grid.
    OffGrid,
    /// Fallback: the filter diverges (NIS over its fallback bound).
    Diverging,
    /// Fallback: the filter locks itself out (rejected fraction over its fallback bound).
    LockedOut,
    /// Fallback: no gains at hand stabilize the current best model.
    Unstable,
}

impl Reason {
    /// Telemetry code.
    pub const fn code(self) -> u8 {
        match self {
            Reason::None => 0,
            Reason::NotDepthKeeping => 1,
            Reason::OutsideBand => 2,
            Reason::InputFault => 3,
            Reason::WarmingUp => 4,
            Reason::SigmaHigh => 5,
            Reason::Unhealthy => 6,
            Reason::CandidateUnstable => 7,
            Reason::FilterError => 8,
            Reason::NotFinite => 9,
            Reason::OffGrid => 10,
            Reason::Diverging => 11,
            Reason::LockedOut => 12,
            Reason::Unstable => 13,
        }
    }

    /// Name in events and files.
    pub const fn name(self) -> &'static str {
        match self {
            Reason::None => "none",
            Reason::NotDepthKeeping => "not depth-keeping",
            Reason::OutsideBand => "outside the capture band",
            Reason::InputFault => "input fault",
            Reason::WarmingUp => "warming up",
            Reason::SigmaHigh => "sigma high",
            Reason::Unhealthy => "identifier unhealthy",
            Reason::CandidateUnstable => "new gains unstable",
            Reason::FilterError => "identifier error",
            Reason::NotFinite => "estimate not finite",
            Reason::OffGrid => "estimate off the grid",
            Reason::Diverging => "filter diverging",
            Reason::LockedOut => "filter locked out",
            Reason::Unstable => "no stabilizing gains",
        }
    }
}

/// The depth law the CCS flies in depth-keeping mission flight. `S` is where the adaptive law
/// finds its gain table ([`ScheduleSource`]: a borrowed table, not a copy).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum DepthLaw<T, S = NoSchedule> {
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
    /// The self-tuning regulator: the identifier on line, the gains from the schedule at the
    /// estimate (or from the on-board DARE), the supervisor.
    Adaptive {
        /// The law.
        law: LqgLaw<T>,
        /// Identifier, supervisor, gain source.
        adapt: Adaptive<T>,
        /// The gain table (for [`GainSource::Table`]).
        schedule: S,
    },
}

/// The regulator's state.
#[derive(Clone, Debug, Default)]
pub struct StcState<T: Real> {
    /// The LQG law's estimate and integral.
    pub law: LawState<T>,
    /// The mode of the last cycle.
    pub mode: StcMode,
    /// The adaptive part (identifier, windows, gains in use, unsafe count).
    pub adapt: AdaptState<T>,
    /// The identifier's time update of the last cycle, made at the start of the next one so
    /// that it uses the elevator actually applied ([`DepthLaw::applied`]): (pitch, elevator),
    /// model units.
    pub pending: Option<(T, T)>,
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
    /// The adaptive part (default for the other laws).
    pub adapt: AdaptTelemetry<T>,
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

impl<T, S> DepthLaw<T, S> {
    /// The same law reading its table from `schedule` (the non-adaptive laws are unchanged).
    pub fn with_schedule<S2>(self, schedule: S2) -> DepthLaw<T, S2> {
        match self {
            DepthLaw::Classical => DepthLaw::Classical,
            DepthLaw::Lqg { law, design } => DepthLaw::Lqg { law, design },
            DepthLaw::Adaptive { law, adapt, .. } => DepthLaw::Adaptive {
                law,
                adapt,
                schedule,
            },
        }
    }
}

impl<T: Real, S: ScheduleSource<T>> DepthLaw<T, S> {
    /// The elevator of the cycle: the Phase I output `phase1` as it is, or with the elevator
    /// of the LQG law when depth-keeping (bumpless hand-over on engaging); the adaptive law
    /// runs its identifier and its supervisor every cycle of depth-keeping flight (paused,
    /// its estimate kept, outside it) and falls back to `phase1` in the same cycle.
    pub fn regulate(
        &self,
        st: &mut StcState<T>,
        s: &DepthSituation<T>,
        phase1: DepthOutput<T>,
    ) -> (DepthOutput<T>, StcTelemetry<T>) {
        match self {
            DepthLaw::Classical => (phase1, StcTelemetry::default()),
            DepthLaw::Lqg { law, design } => {
                let reason = engagement(law, st.mode.is_lqg(), s, &phase1);
                if reason != Reason::None {
                    return phase1_flies(st, phase1, reason, StcMode::Phase1, Default::default());
                }
                fly_lqg(
                    law,
                    design,
                    st,
                    s,
                    phase1,
                    StcMode::Lqg,
                    Reason::None,
                    Default::default(),
                )
            }
            DepthLaw::Adaptive {
                law,
                adapt,
                schedule,
            } => {
                if let Some((pitch, u)) = st.pending.take() {
                    adapt.advance(&mut st.adapt, pitch, u);
                }
                let reason = engagement(law, st.mode.is_lqg(), s, &phase1);
                // The identifier runs in depth-keeping flight (the linear model's regime:
                // level trim; a dive's or climb's steady pitch is not in the model).
                if reason != Reason::None {
                    adapt.pause(&mut st.adapt);
                    return phase1_flies(st, phase1, reason, StcMode::Phase1, Default::default());
                }
                let sig = law.signals();
                let z = sig.outputs(s.held, T::zero());
                let pitch = sig
                    .sensors()
                    .iter()
                    .position(|x| *x == crate::ccs::Sensor::Pitch)
                    .unwrap_or(0);
                let u_last = st.law_elevator_model(sig);
                let cycle = adapt.decide(&mut st.adapt, schedule, &z, pitch, u_last);
                let (out, tel) = match (cycle.design, reason) {
                    (Some(d), Reason::None) => {
                        let (mode, why) = match cycle.decision {
                            Decision::Adapt => (StcMode::Adapting, Reason::None),
                            Decision::Hold(r) => (StcMode::Held, r),
                            Decision::Fallback(r) => (StcMode::Fallback, r),
                        };
                        fly_lqg(law, &d, st, s, phase1, mode, why, cycle.tel)
                    }
                    (_, Reason::None) => {
                        let why = match cycle.decision {
                            Decision::Fallback(r) | Decision::Hold(r) => r,
                            Decision::Adapt => Reason::Unstable,
                        };
                        phase1_flies(st, phase1, why, StcMode::Fallback, cycle.tel)
                    }
                    (_, r) => phase1_flies(st, phase1, r, StcMode::Phase1, cycle.tel),
                };
                st.pending = Some((z[pitch], out.elevator * sig.input_scale()));
                st.law.last_elevator = out.elevator;
                (out, tel)
            }
        }
    }

    /// The elevator actually applied this cycle (rad), after the CCS added a probing signal
    /// and limited it to the fin limit ([`crate::probe::superpose`]): the LQG estimator's time
    /// update and the identifier's input are the plant's input, not the law's command. Without
    /// a probe it equals the regulated elevator and changes nothing; a caller that never calls
    /// it gets the regulated elevator.
    pub fn applied(&self, st: &mut StcState<T>, elevator: T) {
        let law = match self {
            DepthLaw::Classical => return,
            DepthLaw::Lqg { law, .. } | DepthLaw::Adaptive { law, .. } => law,
        };
        if st.mode.is_lqg() {
            law.applied(&mut st.law, elevator);
        } else {
            st.law.last_elevator = elevator;
        }
        if let Some((_, u)) = st.pending.as_mut() {
            *u = elevator * law.signals().input_scale();
        }
    }
}

impl<T: Real> StcState<T> {
    /// The elevator of the last cycle in model units.
    fn law_elevator_model(&self, sig: &Signals<T>) -> T {
        self.law.last_elevator * sig.input_scale()
    }
}

/// Why the LQG may not fly this cycle (`Reason::None`: it may).
fn engagement<T: Real>(
    law: &LqgLaw<T>,
    engaged: bool,
    s: &DepthSituation<T>,
    phase1: &DepthOutput<T>,
) -> Reason {
    if phase1.input_fault {
        Reason::InputFault
    } else if !s.mission || phase1.mode != crate::autopilot::DepthMode::Depth {
        Reason::NotDepthKeeping
    } else if !law.in_band(phase1.error, engaged) {
        Reason::OutsideBand
    } else {
        Reason::None
    }
}

/// Phase I keeps the elevator.
fn phase1_flies<T: Real>(
    st: &mut StcState<T>,
    phase1: DepthOutput<T>,
    reason: Reason,
    mode: StcMode,
    adapt: AdaptTelemetry<T>,
) -> (DepthOutput<T>, StcTelemetry<T>) {
    st.mode = mode;
    st.law.last_elevator = phase1.elevator;
    (
        phase1,
        StcTelemetry {
            mode,
            reason,
            adapt,
            ..StcTelemetry::default()
        },
    )
}

/// The LQG flies `design` (engaging bumplessly from `phase1` when it did not fly the last
/// cycle).
#[allow(clippy::too_many_arguments)]
fn fly_lqg<T: Real>(
    law: &LqgLaw<T>,
    design: &LoopDesign<T>,
    st: &mut StcState<T>,
    s: &DepthSituation<T>,
    phase1: DepthOutput<T>,
    mode: StcMode,
    reason: Reason,
    adapt: AdaptTelemetry<T>,
) -> (DepthOutput<T>, StcTelemetry<T>) {
    if !st.mode.is_lqg() {
        law.engage(&mut st.law, design, s.held, s.depth_c, phase1.elevator);
    }
    st.mode = mode;
    let out = law.step(&mut st.law, design, s.held, s.depth_c);
    st.law.last_elevator = out.elevator;
    let tel = StcTelemetry {
        mode,
        reason,
        k: design.gains.k[0],
        integral: st.law.xi,
        integral_held: out.integral_held,
        adapt,
    };
    let flown = DepthOutput {
        elevator: out.elevator,
        elevator_saturated: out.saturated,
        ..phase1
    };
    (flown, tel)
}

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
//!   completion and aborts stay on Phase I, and so do depth changes beyond the capture band
//!   unless the law has a reference ([`LqgLaw::with_reference`]: engaged within
//!   the band, it then flies them, its reference moving toward each new command).
//!
//! - [`HeadingLaw`]: the same for the heading loop (rudder): the same code at the heading
//!   model's sizes ([`Law`] is generic over the loop's states, outputs and parameters). The
//!   Phase I heading autopilot keeps large heading changes (turns); the LQG flies mission
//!   flight within the heading capture band, the heading error wrapped to +-180 deg, the
//!   identifier on the unwrapped compass heading and the yaw rate.
//!
//! Sizes: the UFSS depth/pitch model (docs/phase2.md): [`DN`] states, [`DZ`] outputs, [`DNP`]
//! parameters, one input; the heading model: [`HN`], [`HZ`], [`HNP`].

pub mod adapt;
pub mod law;
pub mod supervisor;

pub use adapt::{
    closed_loop_radius, stable, AdaptError, AdaptState, AdaptTelemetry, Adaptive, DepthIdentifier,
    DepthSchedule, GainSource, HeadingSchedule, HeadingSource, NoSchedule, ScheduleSource, DNI,
    HEADING_SCHEDULE_CAPACITY, SCHEDULE_CAPACITY, SCHEDULE_LEVELS,
};
pub use law::{LawError, LawOutput, LawState, LoopDesign, LqgLaw, Reference, Signals};
pub use supervisor::{Decision, Health, Supervisor};

use crate::autopilot::{DepthMode, DepthOutput, HeadingOutput};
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
/// Closed-loop states of the depth LQG on a plant (plant, estimate, integral).
pub const DNC: usize = DN + DN + 1;

/// Plant states of the heading model (sway velocity, yaw rate, heading).
pub const HN: usize = 3;
/// Augmented heading states (the integral of the heading error last).
pub const HNA: usize = HN + 1;
/// Heading measurements (heading, yaw rate).
pub const HZ: usize = 2;
/// Identified heading parameters (the heading schedule's axes: yaw damping, rudder
/// effectiveness).
pub const HNP: usize = 2;
/// The heading identifier's augmented size.
pub const HNI: usize = HN + HNP;
/// Closed-loop states of the heading LQG on a plant.
pub const HNC: usize = HN + HN + 1;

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
    /// Phase I flies: not depth-keeping (heading-keeping) mission flight (pre-dive, the
    /// initial dive's transition mode, a pop-up, completion, an abort).
    NotDepthKeeping,
    /// Phase I flies: the error is beyond the capture band (a depth change, a turn).
    OutsideBand,
    /// Phase I flies: an input of the Phase I autopilot was not finite.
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
            Reason::NotDepthKeeping => "not keeping (depth or heading)",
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

/// The law the CCS flies on one loop in its keeping phase of mission flight, generic over
/// the loop's sizes (`N` states, `NA = N + 1`, `Z` outputs, `P` identified parameters,
/// `NI = N + P`, `NC = 2 N + 1`; the depth loop's by default). `S` is where the adaptive law
/// finds its gain table ([`ScheduleSource`]: a borrowed table, not a copy). [`DepthLaw`] and
/// [`HeadingLaw`] are its two instances.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Law<
    T,
    S = NoSchedule,
    const N: usize = DN,
    const NA: usize = DNA,
    const Z: usize = DZ,
    const P: usize = DNP,
    const NI: usize = DNI,
    const NC: usize = DNC,
> {
    /// The paper's Phase I autopilot throughout (the flown system).
    #[default]
    Classical,
    /// The LQG law on one fixed design (from `lqg::design` or a schedule point).
    Lqg {
        /// The law.
        law: LqgLaw<T, Z>,
        /// Its loop and gains.
        design: LoopDesign<T, N, NA, Z>,
    },
    /// The self-tuning regulator: the identifier on line, the gains from the schedule at the
    /// estimate (or from the on-board DARE), the supervisor.
    Adaptive {
        /// The law.
        law: LqgLaw<T, Z>,
        /// Identifier, supervisor, gain source.
        adapt: Adaptive<T, N, NA, Z, P, NI, NC>,
        /// The gain table (for [`GainSource::Table`]).
        schedule: S,
    },
}

/// The depth law the CCS flies in depth-keeping mission flight (elevator).
pub type DepthLaw<T, S = NoSchedule> = Law<T, S>;
/// The heading law the CCS flies in heading-keeping mission flight (rudder).
pub type HeadingLaw<T, S = NoSchedule> = Law<T, S, HN, HNA, HZ, HNP, HNI, HNC>;

/// The regulator's state (one loop's).
#[derive(Clone, Debug)]
pub struct StcState<
    T: Real,
    const N: usize = DN,
    const NA: usize = DNA,
    const Z: usize = DZ,
    const P: usize = DNP,
    const NI: usize = DNI,
> {
    /// The LQG law's estimate and integral.
    pub law: LawState<T, N>,
    /// The mode of the last cycle.
    pub mode: StcMode,
    /// The adaptive part (identifier, windows, gains in use, unsafe count).
    pub adapt: AdaptState<T, N, NA, Z, P, NI>,
    /// The identifier's time update of the last cycle, made at the start of the next one so
    /// that it uses the fin actually applied ([`Law::applied`]).
    pub pending: Option<Pending<T>>,
    /// The unwrapped regulated reading the identifier saw last (SI; the heading's, which the
    /// identifier must see without 360 deg jumps; unused for the depth).
    pub unwrapped: T,
}

impl<T: Real, const N: usize, const NA: usize, const Z: usize, const P: usize, const NI: usize>
    Default for StcState<T, N, NA, Z, P, NI>
{
    fn default() -> Self {
        Self {
            law: LawState::default(),
            mode: StcMode::default(),
            adapt: AdaptState::default(),
            pending: None,
            unwrapped: T::zero(),
        }
    }
}

/// The heading regulator's state.
pub type HeadingStcState<T> = StcState<T, HN, HNA, HZ, HNP, HNI>;

/// The identifier's time update of a cycle, made at the start of the next one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pending<T> {
    /// The trimmed output (the pitch; model units, zero without one).
    pub trimmed: T,
    /// The fin applied (model units).
    pub fin: T,
    /// Level flight at the command: within the capture band and the reference at rest. The
    /// trim tracks only then, not through a depth change's pitch-over.
    pub level: bool,
}

/// What the regulator did this cycle (telemetry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StcTelemetry<T, const NA: usize = DNA, const P: usize = DNP> {
    /// Which law had the fin.
    pub mode: StcMode,
    /// Why.
    pub reason: Reason,
    /// The LQ gains in use (model units; zero while Phase I flies).
    pub k: [T; NA],
    /// The integral state (model units x s).
    pub integral: T,
    /// The reference the LQG regulated to (m, rad: the command, or where a moving reference
    /// has got to; meaningful while the LQG flies).
    pub reference: T,
    /// The integral was held by the anti-windup.
    pub integral_held: bool,
    /// The adaptive part (default for the other laws).
    pub adapt: AdaptTelemetry<T, P>,
}

impl<T: Default, const NA: usize, const P: usize> Default for StcTelemetry<T, NA, P> {
    fn default() -> Self {
        Self {
            mode: StcMode::default(),
            reason: Reason::default(),
            k: core::array::from_fn(|_| T::default()),
            integral: T::default(),
            reference: T::default(),
            integral_held: false,
            adapt: AdaptTelemetry::default(),
        }
    }
}

/// The heading regulator's telemetry.
pub type HeadingStcTelemetry<T> = StcTelemetry<T, HNA, HNP>;

/// What the cycle's situation is, for [`Law::regulate`].
#[derive(Clone, Copy, Debug)]
pub struct Situation<'a, T> {
    /// The CCS is in mission flight (not pre-dive, pop-up, complete or abort).
    pub mission: bool,
    /// The screened sensor values.
    pub held: &'a PerSensor<T>,
    /// The loop's command (depth m, heading rad).
    pub depth_c: T,
}

/// The depth loop's situation.
pub type DepthSituation<'a, T> = Situation<'a, T>;

/// What the law needs of the Phase I autopilot's output of its loop: its fin command (the
/// hand-over's starting point and the fallback), the loop's error, whether Phase I is in its
/// keeping mode, whether its input was faulty, and the output with the law's fin instead.
pub trait Phase1Output<T>: Copy {
    /// The fin command (rad).
    fn fin(&self) -> T;
    /// The error (m, rad; wrapped for the heading).
    fn error(&self) -> T;
    /// Phase I regulates (the depth autopilot in its depth mode; the heading autopilot always).
    fn keeping(&self) -> bool;
    /// An input of the autopilot was not finite.
    fn input_fault(&self) -> bool;
    /// This output with the fin `fin` (rad) and its limit flag.
    fn flown(self, fin: T, saturated: bool) -> Self;
}

impl<T: Real> Phase1Output<T> for DepthOutput<T> {
    fn fin(&self) -> T {
        self.elevator
    }
    fn error(&self) -> T {
        self.error
    }
    fn keeping(&self) -> bool {
        self.mode == DepthMode::Depth
    }
    fn input_fault(&self) -> bool {
        self.input_fault
    }
    fn flown(self, fin: T, saturated: bool) -> Self {
        DepthOutput {
            elevator: fin,
            elevator_saturated: saturated,
            ..self
        }
    }
}

impl<T: Real> Phase1Output<T> for HeadingOutput<T> {
    fn fin(&self) -> T {
        self.rudder
    }
    fn error(&self) -> T {
        self.error
    }
    fn keeping(&self) -> bool {
        true
    }
    fn input_fault(&self) -> bool {
        !(self.error.is_finite() && self.unlimited.is_finite())
    }
    fn flown(self, fin: T, saturated: bool) -> Self {
        HeadingOutput {
            rudder: fin,
            unlimited: fin,
            saturated,
            ..self
        }
    }
}

impl<
        T,
        S,
        const N: usize,
        const NA: usize,
        const Z: usize,
        const P: usize,
        const NI: usize,
        const NC: usize,
    > Law<T, S, N, NA, Z, P, NI, NC>
{
    /// The same law reading its table from `schedule` (the non-adaptive laws are unchanged).
    pub fn with_schedule<S2>(self, schedule: S2) -> Law<T, S2, N, NA, Z, P, NI, NC> {
        match self {
            Law::Classical => Law::Classical,
            Law::Lqg { law, design } => Law::Lqg { law, design },
            Law::Adaptive { law, adapt, .. } => Law::Adaptive {
                law,
                adapt,
                schedule,
            },
        }
    }
}

impl<
        T: Real,
        S: ScheduleSource<T, P, NA, N, Z>,
        const N: usize,
        const NA: usize,
        const Z: usize,
        const P: usize,
        const NI: usize,
        const NC: usize,
    > Law<T, S, N, NA, Z, P, NI, NC>
{
    /// The fin of the cycle: the Phase I output `phase1` as it is, or with the fin of the LQG
    /// law when keeping (bumpless hand-over on engaging); the adaptive law runs its
    /// identifier and its supervisor every cycle of keeping flight (paused, its estimate
    /// kept, outside it) and falls back to `phase1` in the same cycle.
    pub fn regulate<O: Phase1Output<T>>(
        &self,
        st: &mut StcState<T, N, NA, Z, P, NI>,
        s: &Situation<T>,
        phase1: O,
    ) -> (O, StcTelemetry<T, NA, P>) {
        match self {
            Law::Classical => (phase1, StcTelemetry::default()),
            Law::Lqg { law, design } => {
                let reason = engagement(law, &st.law, st.mode.is_lqg(), s, &phase1);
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
            Law::Adaptive {
                law,
                adapt,
                schedule,
            } => {
                if let Some(p) = st.pending.take() {
                    adapt.advance(&mut st.adapt, p.trimmed, p.fin, p.level);
                }
                let reason = engagement(law, &st.law, st.mode.is_lqg(), s, &phase1);
                // The identifier runs in keeping flight (the linear model's regime: level,
                // straight trim; a dive's, climb's or turn's steady state is not in the model).
                if reason != Reason::None {
                    adapt.pause(&mut st.adapt);
                    return phase1_flies(st, phase1, reason, StcMode::Phase1, Default::default());
                }
                let sig = law.signals();
                let z = sig.identifier_outputs(s.held, &mut st.unwrapped);
                let pitch = sig.trimmed_output();
                let u_last = st.law_elevator_model(sig);
                let level = law.in_band(phase1.error(), false)
                    && (!st.mode.is_lqg() || law.at_command(&st.law, s.depth_c));
                let cycle = adapt.decide(&mut st.adapt, schedule, &z, pitch, u_last, level);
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
                st.pending = Some(Pending {
                    trimmed: pitch.map_or(T::zero(), |i| z[i]),
                    fin: out.fin() * sig.input_scale(),
                    level,
                });
                st.law.last_elevator = out.fin();
                (out, tel)
            }
        }
    }

    /// The fin actually applied this cycle (rad), after the CCS added a probing signal and
    /// limited it to the fin limit ([`crate::probe::superpose`]): the LQG estimator's time
    /// update and the identifier's input are the plant's input, not the law's command.
    /// Without a probe it equals the regulated fin and changes nothing; a caller that never
    /// calls it gets the regulated fin.
    pub fn applied(&self, st: &mut StcState<T, N, NA, Z, P, NI>, elevator: T) {
        let law = match self {
            Law::Classical => return,
            Law::Lqg { law, .. } | Law::Adaptive { law, .. } => law,
        };
        if st.mode.is_lqg() {
            law.applied(&mut st.law, elevator);
        } else {
            st.law.last_elevator = elevator;
        }
        if let Some(p) = st.pending.as_mut() {
            p.fin = elevator * law.signals().input_scale();
        }
    }
}

impl<T: Real, const N: usize, const NA: usize, const Z: usize, const P: usize, const NI: usize>
    StcState<T, N, NA, Z, P, NI>
{
    /// The fin of the last cycle in model units.
    fn law_elevator_model(&self, sig: &Signals<T, Z>) -> T {
        self.law.last_elevator * sig.input_scale()
    }
}

/// Why the LQG may not fly this cycle (`Reason::None`: it may).
fn engagement<T: Real, O: Phase1Output<T>, const N: usize, const Z: usize>(
    law: &LqgLaw<T, Z>,
    law_state: &LawState<T, N>,
    engaged: bool,
    s: &Situation<T>,
    phase1: &O,
) -> Reason {
    if phase1.input_fault() {
        Reason::InputFault
    } else if !s.mission || !phase1.keeping() {
        Reason::NotDepthKeeping
    } else if !law.may_fly(law_state, s.held, phase1.error(), engaged) {
        Reason::OutsideBand
    } else {
        Reason::None
    }
}

/// Phase I keeps the fin.
fn phase1_flies<
    T: Real,
    O: Phase1Output<T>,
    const N: usize,
    const NA: usize,
    const Z: usize,
    const P: usize,
    const NI: usize,
>(
    st: &mut StcState<T, N, NA, Z, P, NI>,
    phase1: O,
    reason: Reason,
    mode: StcMode,
    adapt: AdaptTelemetry<T, P>,
) -> (O, StcTelemetry<T, NA, P>) {
    st.mode = mode;
    st.law.last_elevator = phase1.fin();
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
fn fly_lqg<
    T: Real,
    O: Phase1Output<T>,
    const N: usize,
    const NA: usize,
    const Z: usize,
    const P: usize,
    const NI: usize,
>(
    law: &LqgLaw<T, Z>,
    design: &LoopDesign<T, N, NA, Z>,
    st: &mut StcState<T, N, NA, Z, P, NI>,
    s: &Situation<T>,
    phase1: O,
    mode: StcMode,
    reason: Reason,
    adapt: AdaptTelemetry<T, P>,
) -> (O, StcTelemetry<T, NA, P>) {
    if !st.mode.is_lqg() {
        law.engage(&mut st.law, design, s.held, s.depth_c, phase1.fin());
    }
    st.mode = mode;
    let out = law.step(&mut st.law, design, s.held, s.depth_c);
    st.law.last_elevator = out.elevator;
    let tel = StcTelemetry {
        mode,
        reason,
        k: design.gains.k[0],
        integral: st.law.xi,
        reference: st.law.depth_c,
        integral_held: out.integral_held,
        adapt,
    };
    (phase1.flown(out.elevator, out.saturated), tel)
}

//! One cycle of the command-and-control system (seed paper, Fig. 2 and "UFSS Guidance and
//! Control"): sensor frame in, actuator command frame out, at the CCS rate (1 Hz in the paper,
//! configurable).
//!
//! [`Ccs`] is configured once (`&self`: gains, limits, the mission control table) and steps a
//! separate [`CcsState`] (`&mut`). Each cycle: the readings of the named sensor channels
//! ([`Sensor`]) are screened (an invalid or non-finite reading, or a wild point beyond the
//! `max_step` gate, is replaced by the last good one; a heading or depth sensor silent for too
//! long is a breach); a position fix, if the receiver has one, is applied to navigation; an
//! acoustic command word, if the decoder received one, is decoded and carried out
//! ([`crate::acoustic`]: abort, new depth or heading until the leg ends, skip a waypoint, or a
//! status ping answered in [`ActuatorFrame::transponder`]); the safety limits are checked;
//! guidance forms the heading, depth, speed, trim and ballast commands from the table; the heading, depth/pitch and roll autopilots (the heading and depth loops each with its Phase II law, [`crate::stc`]) and the fin mixer
//! form the actuator commands; navigation dead-reckons to the next cycle. Everything the cycle
//! decided is returned in [`CcsTelemetry`].

use crate::acoustic::{AcousticCommand, DecodeError, StatusReply};
use crate::autopilot::{
    BallastControl, BallastInput, BallastOutput, BallastState, DepthAutopilot, DepthInput,
    DepthMode, DepthOutput, DepthState, FinMixer, HeadingAutopilot, HeadingOutput, MixedFins,
    RollAutopilot, RollOutput,
};
use crate::guidance::{
    self, CommandSource, GuidanceInput, GuidanceOutput, GuidanceState, LegEvent,
};
use crate::mission::{inside_region, MissionError, MissionTable, SpeedCommand};
use crate::nav::{FixReport, LatLon, NavConfig, NavError, NavState, Navigator};
use crate::probe::{self, ActiveProbe, ProbeOutput};
use crate::stc::{
    DepthLaw, HeadingLaw, HeadingSource, HeadingStcState, HeadingStcTelemetry, NoSchedule,
    ScheduleSource, Situation, StcState, StcTelemetry,
};
use crate::Real;

mod sensors;
pub use sensors::{HeldSensors, PerSensor, PositionFix, Reading, Sensor, SensorFrame};

/// The actuator command frame written at the end of a cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorFrame<T> {
    /// Fin deflections (rad): upper rudder, lower rudder, port elevator, starboard elevator.
    pub fins: [T; 4],
    /// Propeller shaft speed (rpm).
    pub rpm: T,
    /// Ballast water in the tank (kg).
    pub ballast_kg: T,
    /// Trim-mass position (m).
    pub trim_m: T,
    /// The transponder's status reply to transmit, after a status ping
    /// ([`StatusReply::encode`]).
    pub transponder: Option<[u32; 4]>,
}

/// A breached safety limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Breach {
    /// Measured depth beyond the mission's maximum.
    MaxDepth,
    /// Mission time limit reached.
    TimeLimit,
    /// Estimated position outside the operating region.
    Region,
    /// Battery below the minimum.
    Battery,
    /// Heading or depth sensor without a valid reading for too long.
    SensorLoss,
    /// An acoustic abort command from the support ship.
    Commanded,
}

impl Breach {
    /// Telemetry code (1..=6).
    pub const fn code(self) -> u8 {
        match self {
            Breach::MaxDepth => 1,
            Breach::TimeLimit => 2,
            Breach::Region => 3,
            Breach::Battery => 4,
            Breach::SensorLoss => 5,
            Breach::Commanded => 6,
        }
    }
}

/// The CCS's top-level mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CcsMode {
    /// At the surface before the initial dive command.
    #[default]
    PreDive,
    /// Following the mission table.
    Mission,
    /// Popped up for a fix.
    Popup,
    /// The mission table is done: surfacing at the recovery point.
    Complete,
    /// A safety limit was breached: surfacing with positive buoyancy (latched).
    Abort(Breach),
}

impl CcsMode {
    /// Telemetry code: 0 pre-dive, 1 mission, 2 pop-up, 3 complete, 10 + breach code abort.
    pub const fn code(self) -> u8 {
        match self {
            CcsMode::PreDive => 0,
            CcsMode::Mission => 1,
            CcsMode::Popup => 2,
            CcsMode::Complete => 3,
            CcsMode::Abort(b) => 10 + b.code(),
        }
    }
}

/// Why a CCS could not be built or started.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CcsError {
    /// The mission table is invalid.
    Mission(MissionError),
    /// The navigation settings or launch point are invalid.
    Nav(NavError),
    /// A setting is out of range (`what` names it).
    Config(&'static str),
}

impl From<MissionError> for CcsError {
    fn from(e: MissionError) -> Self {
        CcsError::Mission(e)
    }
}
impl From<NavError> for CcsError {
    fn from(e: NavError) -> Self {
        CcsError::Nav(e)
    }
}

/// The CCS settings: rate, autopilots, navigation, speed map, sensor screening, the depth
/// and heading laws. `S` (`H`) is where an adaptive depth (heading) law finds its gain table
/// (a borrow: the table is not copied into the settings; [`crate::stc::ScheduleSource`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CcsConfig<T, S = NoSchedule, H = NoSchedule> {
    /// Cycle period (s); 1 s in the paper.
    pub dt_s: f64,
    /// Heading autopilot.
    pub heading: HeadingAutopilot<T>,
    /// Depth/pitch autopilot (its `dt` must equal `dt_s`).
    pub depth: DepthAutopilot<T>,
    /// Roll loop.
    pub roll: RollAutopilot<T>,
    /// Fin mixer.
    pub mixer: FinMixer<T>,
    /// Navigation filter (its `dt` must equal `dt_s`).
    pub nav: NavConfig<T>,
    /// Open-loop speed map for commands in knots (rpm per kn). The UFSS simulator trims at
    /// 161.1 rpm for 5 kn (docs/vehicle-ufss.md): 32.2 rpm/kn.
    pub rpm_per_knot: f64,
    /// Largest shaft speed commanded (rpm); the paper: 0 to 200 rpm.
    pub max_rpm: f64,
    /// A heading or depth sensor without a valid reading for more cycles than this is a
    /// breach.
    pub sensor_timeout_cycles: u32,
    /// Wild-point gate per sensor: a valid reading farther than `max_step[s] * (age + 1)`
    /// from the last good value (heading: the wrapped difference; `age` the cycles since that
    /// value) is rejected like an invalid one (held value, fault bit). The bound grows while a sensor is held, so a genuine
    /// change is accepted after a few cycles. Infinity disables the gate.
    pub max_step: PerSensor<f64>,
    /// Ballast control: open loop (the paper's flown system, nominal) or the closed loop the
    /// paper describes as designed but not implemented (`autopilot::BallastController`); the
    /// mission table's `ballast` may switch it and set its target and floor.
    pub ballast: BallastControl<T>,
    /// The depth law of depth-keeping mission flight: the Phase I autopilot (the paper's
    /// flown system, nominal) or the Phase II LQG ([`crate::stc`]).
    pub depth_law: DepthLaw<T, S>,
    /// The heading law of heading-keeping mission flight: the Phase I autopilot (nominal) or
    /// the Phase II LQG; Phase I keeps the turns (errors beyond the capture band).
    pub heading_law: HeadingLaw<T, H>,
}

impl<T: Real, S, H> CcsConfig<T, S, H> {
    /// The same settings with another depth law (and its table source).
    pub fn with_depth_law<S2>(self, depth_law: DepthLaw<T, S2>) -> CcsConfig<T, S2, H> {
        self.map_laws(|_| depth_law, |heading_law| heading_law)
    }

    /// The same settings with another heading law (and its table source).
    pub fn with_heading_law<H2>(self, heading_law: HeadingLaw<T, H2>) -> CcsConfig<T, S, H2> {
        self.map_laws(|depth_law| depth_law, |_| heading_law)
    }

    /// The same settings with the depth law `depth(depth_law)` and the heading law
    /// `heading(heading_law)` (each possibly of another table source).
    fn map_laws<S2, H2>(
        self,
        depth: impl FnOnce(DepthLaw<T, S>) -> DepthLaw<T, S2>,
        heading: impl FnOnce(HeadingLaw<T, H>) -> HeadingLaw<T, H2>,
    ) -> CcsConfig<T, S2, H2> {
        CcsConfig {
            dt_s: self.dt_s,
            heading: self.heading,
            depth: self.depth,
            roll: self.roll,
            mixer: self.mixer,
            nav: self.nav,
            rpm_per_knot: self.rpm_per_knot,
            max_rpm: self.max_rpm,
            sensor_timeout_cycles: self.sensor_timeout_cycles,
            max_step: self.max_step,
            ballast: self.ballast,
            depth_law: depth(self.depth_law),
            heading_law: heading(self.heading_law),
        }
    }
}

impl<T: Real> CcsConfig<T> {
    /// The paper's Phase I system at `dt_s` (1 s nominal).
    pub fn nominal(dt_s: f64) -> Self {
        Self {
            dt_s,
            heading: HeadingAutopilot::nominal(),
            depth: DepthAutopilot::nominal(dt_s),
            roll: RollAutopilot::nominal(),
            mixer: FinMixer {
                fin_limit: T::lit(25f64.to_radians()),
                roll_on_rudders: false,
            },
            nav: NavConfig::nominal(dt_s),
            rpm_per_knot: 161.1 / 5.0,
            max_rpm: 200.0,
            sensor_timeout_cycles: 30,
            // Depth: 3 m/s (the vehicle at 10 kn straight down is 5 m/s; at 5 kn and the
            // 30 deg pitch limit, 1.3 m/s); heading: 0.5 rad/s (the rate gyro's range is
            // 10 deg/s); the others are not gated.
            max_step: PerSensor::from_fn(|s| match s {
                Sensor::Heading => 0.5 * dt_s,
                Sensor::Depth => 3.0 * dt_s,
                _ => f64::INFINITY,
            }),
            ballast: BallastControl::open_loop(dt_s),
            depth_law: DepthLaw::Classical,
            heading_law: HeadingLaw::Classical,
        }
    }
}

/// The CCS state (everything that changes).
#[derive(Clone, Debug)]
pub struct CcsState<T: Real> {
    /// Cycles completed.
    pub cycle: u64,
    /// Top-level mode.
    pub mode: CcsMode,
    /// Navigation.
    pub nav: NavState<T>,
    /// Guidance.
    pub guidance: GuidanceState,
    /// Depth autopilot.
    pub depth: DepthState<T>,
    /// Sensor screening.
    pub sensors: HeldSensors<T>,
    /// Heading command held during an abort (rad).
    pub abort_heading: T,
    /// Ballast estimator and controller.
    pub ballast: BallastState<T>,
    /// The Phase II depth regulator (its law's estimate and integral, its mode).
    pub stc: StcState<T>,
    /// The Phase II heading regulator.
    pub stc_heading: HeadingStcState<T>,
}

/// Everything a cycle decided (for the telemetry recorder; SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CcsTelemetry<T> {
    /// Mission time at the start of the cycle (s).
    pub t_s: f64,
    /// Cycle number.
    pub cycle: u64,
    /// Top-level mode.
    pub mode: CcsMode,
    /// Guidance command source.
    pub source: CommandSource,
    /// Target waypoint index.
    pub leg: usize,
    /// Leg event this cycle.
    pub event: LegEvent,
    /// Heading command (rad).
    pub heading_c: T,
    /// Heading error wrap(psi - psi_c) (rad).
    pub heading_error: T,
    /// Depth command (m).
    pub depth_c: T,
    /// Height error depth_c - depth (m).
    pub depth_error: T,
    /// Pitch command (rad).
    pub pitch_c: T,
    /// Depth autopilot mode.
    pub depth_mode: DepthMode,
    /// Depth integrator output (rad).
    pub integrator: T,
    /// Integrator held at null.
    pub integrator_held: bool,
    /// Rudder command (rad): the heading autopilot's plus the probe's, limited.
    pub rudder: T,
    /// Elevator command (rad): the depth autopilot's plus the probe's, limited.
    pub elevator: T,
    /// What a probing signal added to the rudder command (rad; 0 without one).
    pub probe_rudder: T,
    /// What a probing signal added to the elevator command (rad; 0 without one).
    pub probe_elevator: T,
    /// Roll (differential) deflection applied (rad).
    pub roll_deflection: T,
    /// Rudder limit active.
    pub rudder_saturated: bool,
    /// Pitch command limit active.
    pub pitch_saturated: bool,
    /// Elevator limit active.
    pub elevator_saturated: bool,
    /// Roll deflection limited.
    pub roll_saturated: bool,
    /// Cross-track error on the leg (m, starboard positive).
    pub cross_track_m: f64,
    /// Distance to the target waypoint (m).
    pub distance_m: f64,
    /// Estimated position at the start of the cycle, before this cycle's fix.
    pub prior_position: LatLon,
    /// Estimated position (after this cycle's fix, before dead reckoning to the next cycle).
    pub position: LatLon,
    /// One-sigma position uncertainty north, east (m).
    pub position_sd: [T; 2],
    /// Estimated current north, east (m/s).
    pub current: [T; 2],
    /// The fix processed this cycle.
    pub fix: Option<FixReport<T>>,
    /// Bit [`Sensor::bit`] set for each sensor whose reading was replaced by its last good
    /// value this cycle (invalid, non-finite or wild).
    pub sensor_faults: u16,
    /// A pop-up is under way.
    pub popup_active: bool,
    /// A pop-up ended this cycle by its timeout, without an accepted fix.
    pub popup_timed_out: bool,
    /// Commanded rpm.
    pub rpm: T,
    /// Ballast tank command (kg).
    pub ballast_kg: T,
    /// Estimated net buoyancy from the steady-flight force balance (N; NaN until valid).
    pub net_buoyancy_est: T,
    /// The closed-loop ballast controller has taken over the tank.
    pub ballast_active: bool,
    /// The acoustic command word received this cycle and what became of it.
    pub acoustic: Option<AcousticReport>,
    /// The Phase II depth regulator: which law had the elevator, why, the gains in use.
    pub stc: StcTelemetry<T>,
    /// The Phase II heading regulator: which law had the rudder, why, the gains in use.
    pub stc_heading: HeadingStcTelemetry<T>,
}

/// What the CCS made of a received acoustic command word.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AcousticReport {
    /// The word as received.
    pub word: u32,
    /// The decoder's reading of it (a depth beyond the mission's maximum is refused as
    /// [`DecodeError::DepthOutOfRange`]).
    pub decoded: Result<AcousticCommand, DecodeError>,
    /// The command was carried out (false when refused, or when an abort is under way and
    /// the command is not a status ping).
    pub acted: bool,
}

/// The configured CCS: settings and table checked once by [`Ccs::new`] and read-only after
/// (the navigator and the ballast control are derived from them there).
#[derive(Clone, Copy, Debug)]
pub struct Ccs<T, S = NoSchedule, H = NoSchedule> {
    config: CcsConfig<T, S, H>,
    table: MissionTable,
    navigator: Navigator<T>,
    ballast: BallastControl<T>,
}

impl<T: Real, S, H> Ccs<T, S, H>
where
    S: ScheduleSource<T>,
    H: HeadingSource<T>,
{
    /// Builds a CCS, checking the settings and the table.
    pub fn new(config: CcsConfig<T, S, H>, table: MissionTable) -> Result<Self, CcsError> {
        if !(config.dt_s.is_finite() && config.dt_s > 0.0) {
            return Err(CcsError::Config("dt_s"));
        }
        if (config.depth.dt.wide() - config.dt_s).abs() > 1e-9 * config.dt_s {
            return Err(CcsError::Config("depth.dt"));
        }
        if (config.nav.dt.wide() - config.dt_s).abs() > 1e-9 * config.dt_s {
            return Err(CcsError::Config("nav.dt"));
        }
        if !(config.rpm_per_knot.is_finite() && config.rpm_per_knot > 0.0) {
            return Err(CcsError::Config("rpm_per_knot"));
        }
        if !(config.max_rpm.is_finite() && config.max_rpm >= 0.0) {
            return Err(CcsError::Config("max_rpm"));
        }
        if config.max_step.iter().any(|(_, g)| g.is_nan() || *g <= 0.0) {
            return Err(CcsError::Config("max_step"));
        }
        table.validate()?;
        let navigator = Navigator::new(config.nav)?;
        let ballast = (config.ballast)
            .for_mission(&table.ballast, config.dt_s)
            .map_err(|e| CcsError::Config(e.0))?;
        Ok(Self {
            config,
            table,
            navigator,
            ballast,
        })
    }

    /// The state at launch: navigation initialised at the launch point.
    pub fn init(&self) -> Result<CcsState<T>, CcsError> {
        Ok(CcsState {
            cycle: 0,
            mode: CcsMode::PreDive,
            nav: self.navigator.init(self.table.launch.position)?,
            guidance: GuidanceState::new(&self.table),
            depth: DepthState::default(),
            sensors: HeldSensors::default(),
            abort_heading: T::zero(),
            ballast: BallastState::default(),
            stc: StcState::default(),
            stc_heading: HeadingStcState::default(),
        })
    }

    /// The settings (as checked by [`Ccs::new`]).
    pub fn config(&self) -> &CcsConfig<T, S, H> {
        &self.config
    }

    /// The mission control table (as checked by [`Ccs::new`]).
    pub fn table(&self) -> &MissionTable {
        &self.table
    }

    /// Cycle period (s).
    pub fn dt_s(&self) -> f64 {
        self.config.dt_s
    }

    /// The shaft speed for a speed command, limited to `0..=max_rpm` (0 when not finite).
    fn rpm(&self, s: SpeedCommand) -> f64 {
        let v = match s {
            SpeedCommand::Rpm(r) => r,
            SpeedCommand::Knots(k) => k * self.config.rpm_per_knot,
        };
        if v.is_finite() {
            v.clamp(0.0, self.config.max_rpm)
        } else {
            0.0
        }
    }

    /// One CCS cycle: sensor frame in, actuator frame and telemetry out. Never panics; bad
    /// sensor data is screened, and a navigation refusal leaves the estimate where it was.
    ///
    /// Phases: screen the readings, apply the position fix, obey the acoustic command, check
    /// the safety limits, guide, fly (autopilots, ballast, mixer), dead-reckon to the next
    /// cycle.
    pub fn step(
        &self,
        st: &mut CcsState<T>,
        frame: &SensorFrame<T>,
    ) -> (ActuatorFrame<T>, CcsTelemetry<T>) {
        let t_s = st.cycle as f64 * self.config.dt_s;
        let (prior_position, popup_timeouts) = (st.nav.position, st.guidance.popup_timeouts);
        let sensor_faults = st.sensors.screen(&frame.analog, &self.config.max_step);
        let held = st.sensors.value;
        let fix = frame
            .fix
            .and_then(|f| self.apply_fix(st, &f, held[Sensor::Depth]));
        let (acoustic, transponder) = match frame.acoustic {
            Some(word) => {
                let (report, reply) = self.obey_acoustic(st, word, &held);
                (Some(report), reply)
            }
            None => (None, None),
        };
        self.check_safety(st, t_s, &held);
        let (guided, cmd) = self.guide(st, t_s, &held, fix.is_some_and(|r| r.accepted));
        let flown = self.fly(st, &held, &cmd);
        let (position, position_sd, current) =
            (st.nav.position, st.nav.position_sd(), st.nav.current());
        let _ = self.navigator.predict(
            &mut st.nav,
            held[Sensor::Speed],
            held[Sensor::Heading],
            held[Sensor::Depth],
        );
        st.cycle += 1;
        let act = ActuatorFrame {
            fins: flown.fins.fins,
            rpm: T::lit(cmd.rpm),
            ballast_kg: T::lit(flown.ballast_kg),
            trim_m: T::lit(cmd.trim_m),
            transponder,
        };
        let tel = CcsTelemetry {
            t_s,
            cycle: st.cycle - 1,
            mode: st.mode,
            source: guided.source,
            leg: guided.leg,
            event: guided.event,
            heading_c: cmd.heading_c,
            heading_error: flown.heading.error,
            depth_c: cmd.depth_c,
            depth_error: flown.depth.error,
            pitch_c: flown.depth.pitch_c,
            depth_mode: flown.depth.mode,
            integrator: flown.depth.integrator,
            integrator_held: flown.depth.integrator_held,
            rudder: flown.probed.rudder,
            elevator: flown.probed.elevator,
            probe_rudder: flown.probed.added_rudder,
            probe_elevator: flown.probed.added_elevator,
            roll_deflection: flown.fins.roll_applied,
            rudder_saturated: flown.heading.saturated,
            pitch_saturated: flown.depth.pitch_saturated,
            elevator_saturated: flown.depth.elevator_saturated,
            roll_saturated: flown.roll.saturated || flown.fins.roll_limited,
            cross_track_m: guided.geometry.cross_m,
            distance_m: guided.geometry.distance_m,
            prior_position,
            position,
            position_sd,
            current,
            fix,
            sensor_faults,
            popup_active: guided.popup_active,
            popup_timed_out: st.guidance.popup_timeouts > popup_timeouts,
            rpm: T::lit(cmd.rpm),
            ballast_kg: T::lit(flown.ballast_kg),
            net_buoyancy_est: flown.ballast.estimate_n,
            ballast_active: flown.ballast.active && !cmd.aborting,
            acoustic,
            stc: flown.stc,
            stc_heading: flown.stc_heading,
        };
        (act, tel)
    }

    /// Navigation: the receiver's fix at this cycle's time (a refused fix changes nothing).
    fn apply_fix(&self, st: &mut CcsState<T>, f: &PositionFix, depth: T) -> Option<FixReport<T>> {
        self.navigator
            .fix(&mut st.nav, &f.position, T::lit(f.sigma_m), depth)
            .ok()
    }

    /// The acoustic command decoder: decodes `word` (a depth beyond the mission's maximum is
    /// refused) and carries it out; a status ping is answered with the transponder's reply.
    fn obey_acoustic(
        &self,
        st: &mut CcsState<T>,
        word: u32,
        held: &PerSensor<T>,
    ) -> (AcousticReport, Option<[u32; 4]>) {
        let decoded = crate::acoustic::decode(word).and_then(|c| match c {
            AcousticCommand::NewDepth { depth_m } if depth_m > self.table.safety.max_depth_m => {
                Err(DecodeError::DepthOutOfRange)
            }
            c => Ok(c),
        });
        let aborting = matches!(st.mode, CcsMode::Abort(_));
        let mut transponder = None;
        let acted = match decoded {
            Ok(AcousticCommand::StatusPing) => {
                transponder = StatusReply {
                    depth_m: held[Sensor::Depth].wide(),
                    position: st.nav.position,
                    mode: st.mode.code(),
                    leg: st.guidance.leg.min(255) as u8,
                }
                .encode()
                .ok();
                transponder.is_some()
            }
            Ok(_) if aborting => false,
            Ok(AcousticCommand::AbortSurface) => {
                st.mode = CcsMode::Abort(Breach::Commanded);
                st.abort_heading = held[Sensor::Heading];
                true
            }
            Ok(AcousticCommand::NewDepth { depth_m }) => {
                st.guidance.override_depth(depth_m);
                true
            }
            Ok(AcousticCommand::NewHeading { heading_rad }) => {
                st.guidance.override_heading(heading_rad);
                true
            }
            Ok(AcousticCommand::SkipWaypoint) => {
                st.guidance.skip_waypoint();
                true
            }
            Err(_) => false,
        };
        let report = AcousticReport {
            word,
            decoded,
            acted,
        };
        (report, transponder)
    }

    /// The safety limits, in priority order; the first breached latches the abort and the
    /// heading it holds.
    fn check_safety(&self, st: &mut CcsState<T>, t_s: f64, held: &PerSensor<T>) {
        if matches!(st.mode, CcsMode::Abort(_)) {
            return;
        }
        let limits = &self.table.safety;
        let timeout = self.config.sensor_timeout_cycles;
        let age = &st.sensors.age;
        let breach = if age[Sensor::Heading] > timeout || age[Sensor::Depth] > timeout {
            Some(Breach::SensorLoss)
        } else if held[Sensor::Depth].wide() > limits.max_depth_m {
            Some(Breach::MaxDepth)
        } else if t_s >= limits.time_limit_s {
            Some(Breach::TimeLimit)
        } else if !inside_region(limits.region.as_slice(), &st.nav.position) {
            Some(Breach::Region)
        } else if st.sensors.seen[Sensor::Battery]
            && held[Sensor::Battery].wide() < limits.min_battery
        {
            Some(Breach::Battery)
        } else {
            None
        };
        if let Some(b) = breach {
            st.mode = CcsMode::Abort(b);
            st.abort_heading = held[Sensor::Heading];
        }
    }

    /// Guidance and the commands of the cycle; sets the mode from the command source. During
    /// an abort guidance is evaluated on a copy (the leg geometry stays in the telemetry) but
    /// does not advance: no captures, pop-ups or timed commands; the commands are the abort's.
    fn guide(
        &self,
        st: &mut CcsState<T>,
        t_s: f64,
        held: &PerSensor<T>,
        fix_accepted: bool,
    ) -> (GuidanceOutput, Commands<T>) {
        let aborting = matches!(st.mode, CcsMode::Abort(_));
        let current = st.nav.current();
        let input = GuidanceInput {
            t_s,
            dt_s: self.config.dt_s,
            position: st.nav.position,
            depth_m: held[Sensor::Depth].wide(),
            heading_rad: held[Sensor::Heading].wide(),
            speed_mps: held[Sensor::Speed].wide(),
            current: [current[0].wide(), current[1].wide()],
            fix_accepted,
        };
        if aborting {
            let mut copy = st.guidance;
            let mut guided = guidance::step(&self.table, &mut copy, &input);
            guided.event = LegEvent::None;
            guided.trim_m = st.guidance.trim_m;
            let cmd = Commands {
                aborting,
                heading_c: st.abort_heading,
                depth_c: T::zero(),
                dive: true,
                rpm: self.rpm(SpeedCommand::Rpm(self.table.safety.abort_rpm)),
                ballast_kg: 0.0,
                trim_m: guided.trim_m,
                probe: None,
            };
            return (guided, cmd);
        }
        let guided = guidance::step(&self.table, &mut st.guidance, &input);
        st.mode = match guided.source {
            CommandSource::Surface => CcsMode::PreDive,
            CommandSource::Complete => CcsMode::Complete,
            CommandSource::Popup => CcsMode::Popup,
            _ => CcsMode::Mission,
        };
        let cmd = Commands {
            aborting,
            heading_c: T::lit(guided.heading_rad),
            depth_c: T::lit(guided.depth_m),
            dive: guided.dive,
            rpm: self.rpm(guided.speed),
            ballast_kg: guided.ballast_kg,
            trim_m: guided.trim_m,
            probe: guided.probe,
        };
        (guided, cmd)
    }

    /// The autopilots (heading, depth/pitch, roll; the heading and depth loops each through its
    /// Phase II law, which keeps the Phase I command outside its keeping flight), the ballast
    /// (the table's command, or the closed loop once it has taken over; an abort empties the
    /// tank whatever the mode) and the fin mixer.
    fn fly(&self, st: &mut CcsState<T>, held: &PerSensor<T>, cmd: &Commands<T>) -> Flown<T> {
        let (speed, pitch, q, r, depth) = (
            held[Sensor::Speed],
            held[Sensor::Pitch],
            held[Sensor::PitchRate],
            held[Sensor::YawRate],
            held[Sensor::Depth],
        );
        let heading1 = self
            .config
            .heading
            .step(held[Sensor::Heading], cmd.heading_c, r);
        let heading_situation = Situation {
            mission: st.mode == CcsMode::Mission,
            held,
            depth_c: cmd.heading_c,
        };
        let (heading, stc_heading) =
            self.config
                .heading_law
                .regulate(&mut st.stc_heading, &heading_situation, heading1);
        let phase1 = self.config.depth.step(
            &mut st.depth,
            &DepthInput {
                depth,
                depth_c: cmd.depth_c,
                theta: pitch,
                q,
                dive: cmd.dive,
            },
        );
        let situation = Situation {
            mission: st.mode == CcsMode::Mission,
            held,
            depth_c: cmd.depth_c,
        };
        let (depth_out, stc) = self
            .config
            .depth_law
            .regulate(&mut st.stc, &situation, phase1);
        let steady_allowed = st.mode == CcsMode::Mission && depth_out.mode == DepthMode::Depth;
        let ballast = self.ballast.controller.step(
            &mut st.ballast,
            &BallastInput {
                open_loop_kg: T::lit(cmd.ballast_kg),
                closed_loop: self.ballast.closed_loop,
                steady_allowed,
                speed,
                pitch,
                elevator: depth_out.elevator,
                q,
                r,
                depth,
                depth_error: depth_out.error,
            },
        );
        let ballast_kg = if cmd.aborting {
            0.0
        } else {
            ballast.ballast_kg.wide()
        };
        let roll = self
            .config
            .roll
            .step(held[Sensor::Roll], T::zero(), held[Sensor::RollRate]);
        let probed = probe::superpose(
            cmd.probe,
            heading.rudder,
            depth_out.elevator,
            self.config.mixer.fin_limit,
        );
        // The Phase II law predicts and identifies with the elevator the plant receives.
        self.config.depth_law.applied(&mut st.stc, probed.elevator);
        self.config
            .heading_law
            .applied(&mut st.stc_heading, probed.rudder);
        let fins = self
            .config
            .mixer
            .mix(probed.rudder, probed.elevator, roll.roll);
        Flown {
            heading,
            depth: depth_out,
            probed,
            ballast,
            ballast_kg,
            roll,
            fins,
            stc,
            stc_heading,
        }
    }
}

/// The commands guidance (or the abort) gives the autopilots in one cycle.
struct Commands<T> {
    /// An abort is under way.
    aborting: bool,
    heading_c: T,
    depth_c: T,
    dive: bool,
    /// Shaft speed (rpm).
    rpm: f64,
    /// Open-loop ballast tank command (kg).
    ballast_kg: f64,
    trim_m: f64,
    /// The probing signal to superpose on the fins (none during an abort).
    probe: Option<ActiveProbe>,
}

/// What the autopilots, the ballast control and the mixer made of the commands.
struct Flown<T> {
    heading: HeadingOutput<T>,
    depth: DepthOutput<T>,
    ballast: BallastOutput<T>,
    /// Tank command sent (kg): the controller's, or 0 during an abort.
    ballast_kg: f64,
    roll: RollOutput<T>,
    /// The rudder and elevator commands with the probe added.
    probed: ProbeOutput<T>,
    fins: MixedFins<T>,
    stc: StcTelemetry<T>,
    stc_heading: HeadingStcTelemetry<T>,
}

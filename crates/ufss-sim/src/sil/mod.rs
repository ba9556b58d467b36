//! Software in the loop: the flight CCS (`ufss_flight::ccs`) flying the 6-DOF vehicle
//! (seed paper, Fig. 2: sensors -> A/D -> CCS at 1 Hz -> actuators, and "UFSS Guidance and
//! Control").
//!
//! Three parts. The world ([`world::World`]): the vehicle integrated at its own step (0.1 s,
//! docs/vehicle-ufss.md section 9), its sensor suite (12-bit A/D channels, OMEGA or GPS
//! receiver, one seeded generator; the battery monitor's A/D channel with one of its own),
//! whose readings, and only its readings, fill the CCS [`SensorFrame`](ufss_flight::ccs::SensorFrame),
//! and its actuators, on which the [`ActuatorFrame`](ufss_flight::ccs::ActuatorFrame) a cycle
//! returns is held (zero-order hold) until the next cycle. The flight computer it drives:
//! `ufss_flight::ccs::Ccs` and its state. The observers of each cycle's
//! [`telemetry::Snapshot`] (truth, the CCS's telemetry and commands, the link's doings): the
//! telemetry row ([`telemetry::CHANNELS`]: truth beside the CCS's estimates, commands, modes,
//! integrator and saturations at the same instant), the event log and the summary metrics.
//!
//! The acoustic link ([`acoustic`]) carries the scheduled commands of [`SilOptions::acoustic`]
//! from the ship to the CCS's decoder (`SensorFrame::acoustic`) and the transponder's replies
//! (`ActuatorFrame::transponder`) back, delayed by the slant range over the speed of sound;
//! replies still in the water when the run ends are not logged.
//!
//! Position: the simulator's local NED origin is the launch point; truth latitude and
//! longitude are `offset_position(launch, north, east, 0)` (the same mapping turns the
//! receiver's fixes into geodetic fixes).

pub mod acoustic;
pub mod controller;
mod observers;
pub mod telemetry;
pub mod world;

use crate::vehicle::actuators::FinFault;
use crate::vehicle::dynamics::idx;
use crate::vehicle::sensors::{FixSpec, SensorConfig};
use crate::vehicle::VehicleParams;
use acoustic::AcousticConfig;
use controller::ControllerChoice;
use observers::{EventLog, Metrics};
use telemetry::Snapshot;
use ufss_flight::ccs::{Breach, Ccs, CcsConfig, CcsError};
use ufss_flight::lqg::GainSchedule;
use ufss_flight::mission::MissionTable;
use ufss_flight::stc::{HeadingSource, ScheduleSource};
use ufss_flight::word::WordError;
use ufss_flight::Real;
use world::{VehicleChange, World};

/// Options of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SilOptions {
    /// Seed of the sensor noise and fix errors.
    pub seed: u64,
    /// Longest run (s of mission time); `None`: the mission's time limit plus 20 minutes (time
    /// for an abort at the limit to surface).
    pub duration_limit_s: Option<f64>,
    /// Vehicle integration step (s); 0.1 s (docs/vehicle-ufss.md section 9).
    pub step_s: f64,
    /// CCS cycle period (s); 1 s in the paper. A whole multiple of `step_s`.
    pub ccs_dt_s: f64,
    /// The vehicle's sensor suite; the paper's (A/D at 1 Hz, OMEGA) by default.
    pub sensors: SensorConfig,
    /// Uniform current north, east (m/s), added to the vehicle's default ocean.
    pub current_ne: [f64; 2],
    /// The acoustic command link (ship position, water, commands sent); none sent by
    /// default.
    pub acoustic: AcousticConfig,
    /// The depth law of depth-keeping flight: the Phase I autopilot (default) or the Phase II
    /// LQG ([`controller`]).
    pub controller: ControllerChoice,
    /// Jammed-fin faults (scenario `[[fault]] actuator = ...`); none by default.
    pub fin_faults: Vec<FinFault>,
    /// Changes of the vehicle in mid-mission (scenario `[[change]]`), in time order; none by
    /// default.
    pub changes: Vec<VehicleChange>,
    /// The flight computer's word (`ufss run --word`): f64 (default) or f32, a 32-bit
    /// flight computer flying the configuration validated in f64 ([`Word`]).
    pub word: Word,
}

/// The words `ufss run --word` takes, in order ([`Word::name`]).
pub const WORDS: &[&str] = &["f64", "f32"];

/// The word the CCS flies in. The world (vehicle, sensors, actuators, telemetry) stays f64;
/// the sensor frame is rounded to the word once at the CCS's input and the actuator frame
/// and the telemetry are widened (exactly) at its output. The configuration is built and
/// validated in f64 from the files, then cast to the word and validated again there
/// (`CcsConfig::to_word`, `GainSchedule::to_word_into`, [`ufss_flight::word`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Word {
    /// IEEE binary64 (the ground code's word; the default).
    #[default]
    F64,
    /// IEEE binary32 (a 32-bit flight computer's).
    F32,
}

impl Word {
    /// The name (`WORDS`; `Real::NAME` of the word).
    pub fn name(self) -> &'static str {
        match self {
            Word::F64 => <f64 as Real>::NAME,
            Word::F32 => <f32 as Real>::NAME,
        }
    }

    /// The word called `name`; the error names what is allowed.
    pub fn parse(name: &str) -> Result<Word, String> {
        match name {
            n if n == Word::F64.name() => Ok(Word::F64),
            n if n == Word::F32.name() => Ok(Word::F32),
            other => Err(format!(
                "word {other:?}: the SIL flies the CCS in {}",
                WORDS.join(" or ")
            )),
        }
    }
}

impl Default for SilOptions {
    fn default() -> Self {
        Self {
            seed: 0,
            duration_limit_s: None,
            step_s: 0.1,
            ccs_dt_s: 1.0,
            sensors: SensorConfig::ufss(),
            current_ne: [0.0, 0.0],
            acoustic: AcousticConfig::default(),
            controller: ControllerChoice::default(),
            fin_faults: Vec::new(),
            changes: Vec::new(),
            word: Word::F64,
        }
    }
}

impl SilOptions {
    /// The paper's suite with a GPS receiver instead of OMEGA.
    pub fn with_gps(mut self) -> Self {
        self.sensors.fixes = vec![FixSpec::gps()];
        self
    }
}

/// Why a run could not start.
#[derive(Debug, Clone, PartialEq)]
pub enum SilError {
    /// An option is out of range (`what` names it).
    Option(String),
    /// The vehicle model could not be built.
    Vehicle(String),
    /// The CCS refused the mission table or its settings.
    Ccs(CcsError),
    /// The configuration validated in f64 could not be cast to the flight computer's word
    /// (the error names the field).
    Word(Box<WordError>),
    /// The progress observer asked the run to stop.
    Cancelled {
        /// Mission time reached (s).
        t_s: f64,
    },
}

impl std::fmt::Display for SilError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SilError::Option(s) => write!(f, "{s}"),
            SilError::Vehicle(s) => write!(f, "vehicle: {s}"),
            SilError::Ccs(e) => write!(f, "CCS refused the mission: {e:?}"),
            SilError::Word(e) => write!(f, "CCS configuration: {e}"),
            SilError::Cancelled { t_s } => write!(f, "run cancelled at mission time {t_s:.0} s"),
        }
    }
}

impl std::error::Error for SilError {}

pub use telemetry::{COLUMNS, NCOL};

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A waypoint was captured (within its radius, on the CCS's estimate).
    WaypointCaptured,
    /// A waypoint was passed outside its radius.
    WaypointPassed,
    /// A position fix was accepted by navigation.
    FixAccepted,
    /// A position fix was rejected by the residual gate.
    FixRejected,
    /// The CCS changed mode.
    ModeChange,
    /// A safety limit was breached: abort.
    Abort,
    /// The vehicle reached the surface at the end (mission complete or aborted).
    Surfaced,
    /// The CCS's screening replaced one or more readings by their last good values this cycle
    /// (invalid, non-finite or beyond the wild-point gate); `index` is the
    /// `CcsTelemetry::sensor_faults` bit set, the detail names the sensors.
    SensorScreened,
    /// A pop-up ended by its timeout without an accepted fix; `index` is the waypoint
    /// being steered to.
    PopupTimeout,
    /// A waypoint was given up on an acoustic skip command.
    WaypointSkipped,
    /// The ship sent an acoustic command (`index` the opcode; the detail gives the range
    /// and when it will be heard, or that it was lost).
    AcousticSent,
    /// A word (command or status reply) was lost in the water.
    AcousticLost,
    /// The vehicle's decoder received a command and the CCS carried it out.
    AcousticReceived,
    /// The decoder refused a word (damaged, unknown, out of range) or the CCS did not act on
    /// it (an abort under way).
    AcousticRejected,
    /// The ship heard the transponder's status reply (depth and position estimate, and its
    /// error against truth at that time).
    AcousticReply,
    /// The Phase II regulator's mode changed (`index` the new `StcMode::code`; the detail
    /// names the mode and the reason).
    ControllerMode,
    /// A scenario fault began: a sensor's (`index` its `Sensor::bit`, -1 for the receivers)
    /// or a jammed fin's (`index` the bit set of the fins, `FIN_NAMES` order); the detail
    /// says what it is.
    FaultStarted,
    /// A scenario fault ended (`index` as for [`EventKind::FaultStarted`]).
    FaultEnded,
    /// The vehicle changed in mid-mission (scenario `[[change]]`, `index` its number from 1);
    /// the detail gives the terms in force, relative to the starting vehicle.
    VehicleChanged,
}

impl EventKind {
    /// Name used in event tables.
    pub const fn name(self) -> &'static str {
        match self {
            EventKind::WaypointCaptured => "waypoint_captured",
            EventKind::WaypointPassed => "waypoint_passed",
            EventKind::FixAccepted => "fix_accepted",
            EventKind::FixRejected => "fix_rejected",
            EventKind::ModeChange => "mode_change",
            EventKind::Abort => "abort",
            EventKind::Surfaced => "surfaced",
            EventKind::SensorScreened => "sensor_screened",
            EventKind::PopupTimeout => "popup_timeout",
            EventKind::WaypointSkipped => "waypoint_skipped",
            EventKind::AcousticSent => "acoustic_sent",
            EventKind::AcousticLost => "acoustic_lost",
            EventKind::AcousticReceived => "acoustic_received",
            EventKind::AcousticRejected => "acoustic_rejected",
            EventKind::AcousticReply => "acoustic_reply",
            EventKind::ControllerMode => "controller_mode",
            EventKind::FaultStarted => "fault_started",
            EventKind::FaultEnded => "fault_ended",
            EventKind::VehicleChanged => "vehicle_changed",
        }
    }
}

/// One event.
#[derive(Debug, Clone, PartialEq)]
pub struct SilEvent {
    /// Mission time (s).
    pub t_s: f64,
    /// Kind.
    pub kind: EventKind,
    /// Waypoint index, breach code or new mode code (-1 when none).
    pub index: i64,
    /// Human-readable detail.
    pub detail: String,
}

/// The numbers of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SilSummary {
    /// Waypoints in the table.
    pub waypoints_total: usize,
    /// Distinct waypoints captured.
    pub waypoints_captured: usize,
    /// Waypoints passed outside their radius.
    pub waypoints_passed: usize,
    /// Waypoints given up on acoustic skip commands.
    pub waypoints_skipped: usize,
    /// Acoustic commands sent by the ship.
    pub acoustic_sent: usize,
    /// Acoustic commands the CCS carried out.
    pub acoustic_acted: usize,
    /// Status replies heard (and decoded) at the ship.
    pub acoustic_replies: usize,
    /// The CCS reached `Complete`.
    pub completed: bool,
    /// The breach that aborted the mission, if any.
    pub abort: Option<Breach>,
    /// The vehicle was at the surface when the run ended.
    pub surfaced: bool,
    /// Mission time at the end of the run (s).
    pub mission_time_s: f64,
    /// Deepest true depth (m).
    pub max_depth_m: f64,
    /// Final estimated position minus truth (m).
    pub final_position_error_m: f64,
    /// Final true distance from the last waypoint (the recovery point) (m).
    pub final_distance_to_recovery_m: f64,
    /// True distance from the recovery point when the CCS declared the mission complete (m).
    pub completion_distance_to_recovery_m: Option<f64>,
    /// Fixes accepted and rejected.
    pub fixes_accepted: usize,
    /// Fixes rejected.
    pub fixes_rejected: usize,
    /// Dead-reckoning drift between accepted fixes: the change of the position error
    /// (estimate - truth) from just after one accepted fix (or launch) to just before the
    /// next, as a percentage of the distance run over the ground (intervals over 100 m): the
    /// largest.
    pub dr_error_percent_max: Option<f64>,
    /// ... and the mean over the fix intervals.
    pub dr_error_percent_mean: Option<f64>,
    /// Final estimated current north, east (m/s).
    pub current_estimate_ne: [f64; 2],
    /// True current north, east at the final depth (m/s).
    pub current_truth_ne: [f64; 2],
    /// Distance run over the ground (m).
    pub distance_run_m: f64,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct SilRun {
    /// One row of [`COLUMNS`] per CCS cycle.
    pub rows: Vec<[f64; NCOL]>,
    /// Events in time order.
    pub events: Vec<SilEvent>,
    /// Summary.
    pub summary: SilSummary,
    /// The run flew a Phase II controller: the Phase II columns ([`telemetry::Group::Stc`])
    /// belong to its telemetry.
    pub phase2: bool,
    /// The word the CCS flew in.
    pub word: Word,
}

impl SilRun {
    /// Whether column `i` of [`COLUMNS`] belongs to this run's telemetry (the Phase II
    /// columns only when a Phase II controller flew).
    pub fn includes(&self, i: usize) -> bool {
        telemetry::CHANNELS
            .get(i)
            .is_some_and(|c| self.phase2 || c.group == telemetry::Group::Base)
    }

    /// Column `name` of the telemetry.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = COLUMNS.iter().position(|(n, _)| *n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// Depth (m) below which the vehicle counts as at the surface at the end of a run.
const SURFACED_M: f64 = 1.0;

/// Flies `table` on the vehicle `vehicle` with the flight CCS (in the word
/// [`SilOptions::word`], the paper's Phase I autopilots and navigation, `CcsConfig::nominal`,
/// and the depth law of [`SilOptions::controller`]). The vehicle starts at rest floating at
/// the launch point, heading toward the first waypoint. The run ends when the CCS has
/// completed the mission (or aborted) and the vehicle is at the surface, or at the duration
/// limit.
pub fn run_mission(
    table: &MissionTable,
    vehicle: &VehicleParams,
    options: &SilOptions,
) -> Result<SilRun, SilError> {
    run_mission_observed(table, vehicle, options, &mut |_, _| true)
}

/// CCS cycles between calls of a progress observer (10 minutes of mission time at 1 Hz).
pub const PROGRESS_EVERY: usize = 600;

/// [`run_mission`] with a progress observer: `observer(t_s, limit_s)` is called at the first
/// cycle and every [`PROGRESS_EVERY`] cycles with the mission time reached and the run's
/// duration limit; returning false stops the run with [`SilError::Cancelled`].
pub fn run_mission_observed(
    table: &MissionTable,
    vehicle: &VehicleParams,
    options: &SilOptions,
    observer: &mut dyn FnMut(f64, f64) -> bool,
) -> Result<SilRun, SilError> {
    let (substeps, limit) = check_options(table, options)?;
    let base = CcsConfig::<f64>::nominal(options.ccs_dt_s);
    let prepared = options
        .controller
        .prepare(&base)
        .map_err(SilError::Option)?;
    let run = Flight {
        table,
        vehicle,
        options,
        substeps,
        limit,
    };
    // Each loop's law reads its table (if any) from the run's copy, lent for the run.
    let config = base
        .with_depth_law(prepared.law.with_schedule(prepared.table.as_deref()))
        .with_heading_law(
            prepared
                .heading
                .with_schedule(prepared.heading_table.as_deref()),
        );
    match options.word {
        Word::F64 => run.launch(config, observer),
        Word::F32 => {
            // The tables cast once, boxed (too large for a second copy on the stack), lent.
            let depth =
                table_to_word::<f32, _, _, _, _, _, _, _>(prepared.table.as_deref(), "depth_law")?;
            let heading = table_to_word::<f32, _, _, _, _, _, _, _>(
                prepared.heading_table.as_deref(),
                "heading_law",
            )?;
            let config = config
                .to_word(depth.as_deref(), heading.as_deref())
                .map_err(|e| SilError::Word(Box::new(e)))?;
            run.launch(config, observer)
        }
    }
}

/// A loop's gain table `t` (if any) in the word `U`, boxed ([`GainSchedule::to_word_into`];
/// an error names `law.schedule`).
#[allow(clippy::type_complexity)]
fn table_to_word<
    U: Real,
    const AX: usize,
    const P: usize,
    const CAP: usize,
    const M: usize,
    const NA: usize,
    const N: usize,
    const Z: usize,
>(
    t: Option<&GainSchedule<f64, AX, P, CAP, M, NA, N, Z>>,
    law: &'static str,
) -> Result<Option<Box<GainSchedule<U, AX, P, CAP, M, NA, N, Z>>>, SilError> {
    let Some(t) = t else {
        return Ok(None);
    };
    let mut cast = Box::new(GainSchedule::empty());
    t.to_word_into(&mut cast)
        .map_err(|e| SilError::Word(Box::new(e.within("schedule").within(law))))?;
    Ok(Some(cast))
}

/// One run's inputs, checked.
struct Flight<'a> {
    table: &'a MissionTable,
    vehicle: &'a VehicleParams,
    options: &'a SilOptions,
    substeps: usize,
    limit: f64,
}

impl Flight<'_> {
    /// Builds the CCS of `config` on the run's table and flies it.
    fn launch<T: Real, S: ScheduleSource<T>, H: HeadingSource<T>>(
        &self,
        config: CcsConfig<T, S, H>,
        observer: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<SilRun, SilError> {
        self.fly(
            Ccs::new(config, *self.table).map_err(SilError::Ccs)?,
            observer,
        )
    }

    /// The cycles of the run with the CCS `ccs` in the word `T` (its depth and heading laws'
    /// table sources `S`, `H`): the sensor frame enters the CCS in `T`, its commands and
    /// telemetry leave widened to f64 (exact), so that everything after the CCS is the same
    /// in every word.
    fn fly<T: Real, S: ScheduleSource<T>, H: HeadingSource<T>>(
        &self,
        ccs: Ccs<T, S, H>,
        observer: &mut dyn FnMut(f64, f64) -> bool,
    ) -> Result<SilRun, SilError> {
        let (table, options, limit) = (self.table, self.options, self.limit);
        let mut st = ccs.init().map_err(SilError::Ccs)?;
        let mut world = World::new(table, self.vehicle, options, self.substeps)?;
        let cycles = (limit / options.ccs_dt_s).floor() as usize;
        let mut rows = Vec::with_capacity(cycles + 1);
        let mut log = EventLog::default();
        let mut metrics = Metrics::new(table, &world.truth());
        let mut surfaced = false;
        for k in 0..=cycles {
            // The mission clock: exact multiples of the CCS period.
            let t_s = k as f64 * options.ccs_dt_s;
            if k % PROGRESS_EVERY == 0 && !observer(t_s, limit) {
                return Err(SilError::Cancelled { t_s });
            }
            let frame = world.sense(t_s);
            let truth = world.truth();
            let (act, tel) = ccs.step(&mut st, &frame.to_word::<T>());
            let (act, tel) = (act.to_word::<f64>(), tel.to_word::<f64>());
            let link = world.transmit(t_s, &act);
            log.world(world.take_events());
            let snap = Snapshot {
                t_s,
                truth: &truth,
                tel: &tel,
                act: &act,
                fix: frame.fix,
                link: &link,
            };
            log.observe(&snap);
            metrics.observe(table, &snap);
            rows.push(telemetry::row(&snap));
            if Metrics::mission_over(&snap) && truth.x[idx::DEPTH] < SURFACED_M {
                surfaced = true;
                log.surfaced(t_s, truth.x[idx::DEPTH]);
                break;
            }
            world.actuate(&act)?;
        }
        Ok(SilRun {
            rows,
            events: log.finish(),
            summary: metrics.summary(table, &world.truth(), surfaced),
            phase2: options.controller.phase2(),
            word: options.word,
        })
    }
}

/// Checks the options against each other; returns the integration steps per CCS cycle and
/// the run's duration limit (s).
fn check_options(table: &MissionTable, o: &SilOptions) -> Result<(usize, f64), SilError> {
    if !(o.step_s.is_finite() && o.step_s > 0.0) {
        return Err(SilError::Option(format!(
            "integration step must be positive; got {} s",
            o.step_s
        )));
    }
    if !(o.ccs_dt_s.is_finite() && o.ccs_dt_s >= o.step_s) {
        return Err(SilError::Option(format!(
            "CCS period must be at least the integration step; got {} s",
            o.ccs_dt_s
        )));
    }
    let ratio = o.ccs_dt_s / o.step_s;
    let substeps = ratio.round() as usize;
    if (ratio - substeps as f64).abs() > 1e-9 * ratio {
        return Err(SilError::Option(format!(
            "CCS period {} s is not a whole number of integration steps of {} s",
            o.ccs_dt_s, o.step_s
        )));
    }
    if o.current_ne.iter().any(|c| !c.is_finite()) {
        return Err(SilError::Option("current must be finite".into()));
    }
    let limit = o
        .duration_limit_s
        .unwrap_or(table.safety.time_limit_s + 1200.0);
    if !(limit.is_finite() && limit >= 0.0) {
        return Err(SilError::Option(format!(
            "duration limit must be non-negative and finite; got {limit} s"
        )));
    }
    o.acoustic.validate().map_err(SilError::Option)?;
    Ok((substeps, limit))
}

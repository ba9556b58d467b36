//! Guidance from the mission control table (seed paper, "Navigation and Guidance"): heading
//! and depth commands that take the vehicle between waypoints by comparing the estimated
//! position with the desired one, or time-scheduled heading and depth commands; pop-ups to
//! near the surface for position fixes; the open-loop speed, trim and ballast commands.
//!
//! Geometry is done in f64 in a tangent plane at the target waypoint ([`crate::nav::ned_offset`],
//! second-order accurate on the WGS-84 ellipsoid), so word length does not matter here; the
//! outputs are handed to the autopilots in their scalar.

use crate::autopilot::wrap_pi;
use crate::mission::{MissionTable, SpeedCommand, TrackMode};
use crate::nav::{ned_offset, LatLon};
use crate::probe::ActiveProbe;
use crate::units::FT;
use num_traits::Float;

/// Where the vehicle is relative to a leg from `from` to `to`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegGeometry {
    /// Direction of the track line from `from` to `to` (rad from north).
    pub track_rad: f64,
    /// Along-track distance from `from` (m).
    pub along_m: f64,
    /// Cross-track error (m), positive when the vehicle is to starboard of (right of) the
    /// track line looking along it (Fossen 2021, ch. 12: y_e).
    pub cross_m: f64,
    /// Length of the leg (m).
    pub length_m: f64,
    /// Distance from the vehicle to `to` (m).
    pub distance_m: f64,
    /// Bearing from the vehicle to `to` (rad from north).
    pub bearing_rad: f64,
}

/// The vehicle's position relative to the leg `from` -> `to`, in the tangent plane at `to`.
///
/// With `a` the offset of `from` and `p` that of the vehicle, the track direction is
/// `t = -a / |a|` at angle chi, the along-track distance `s = (p - a) . t` and the cross-track
/// error `e = (p - a) . (-sin chi, cos chi)` (Fossen 2021, ch. 12, path-tangential frame).
/// A leg shorter than 1 mm takes the bearing as its track and has no pass condition
/// (`along_m = -distance_m`).
pub fn leg_geometry(from: &LatLon, to: &LatLon, pos: &LatLon) -> LegGeometry {
    let (an, ae) = ned_offset(to, from, 0.0);
    let (pn, pe) = ned_offset(to, pos, 0.0);
    let distance_m = Float::hypot(pn, pe);
    let bearing_rad = wrap_2pi(libm_atan2(-pe, -pn));
    let length_m = Float::hypot(an, ae);
    if length_m < 1e-3 {
        return LegGeometry {
            track_rad: bearing_rad,
            along_m: -distance_m,
            cross_m: 0.0,
            length_m,
            distance_m,
            bearing_rad,
        };
    }
    let (tn, te) = (-an / length_m, -ae / length_m);
    let (rn, re) = (pn - an, pe - ae);
    LegGeometry {
        track_rad: wrap_2pi(libm_atan2(te, tn)),
        along_m: rn * tn + re * te,
        cross_m: -rn * te + re * tn,
        length_m,
        distance_m,
        bearing_rad,
    }
}

fn libm_atan2(y: f64, x: f64) -> f64 {
    num_traits::Float::atan2(y, x)
}

/// Wraps to [0, 2 pi).
pub fn wrap_2pi(a: f64) -> f64 {
    let w = wrap_pi(a);
    if w < 0.0 {
        w + core::f64::consts::TAU
    } else {
        w
    }
}

/// Heading that makes good the course `course` (rad) at through-water speed `speed` (m/s) in
/// the current `(c_n, c_e)` (m/s): `psi = chi - asin(c_perp / U)`, c_perp the current across
/// the course; the crab angle is limited to 60 deg when the current is too strong to stem.
pub fn crab_heading(course: f64, speed: f64, current: [f64; 2]) -> f64 {
    let c_perp = -current[0] * Float::sin(course) + current[1] * Float::cos(course);
    if speed.is_nan() || speed <= 0.1 || !c_perp.is_finite() {
        return course;
    }
    let lim = 60f64.to_radians();
    let crab = Float::asin((c_perp / speed).clamp(-1.0, 1.0)).clamp(-lim, lim);
    wrap_2pi(course - crab)
}

/// Depth (m) above which a completed mission stops the propeller: 10 ft, the paper's
/// surface band of the depth/pitch loop.
pub const COMPLETE_STOP_M: f64 = 10.0 * FT;

/// The pop-up phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PopupPhase {
    /// Not popping up.
    #[default]
    Idle,
    /// Rising to / holding the pop-up depth since `since_s`.
    Active {
        /// Mission time the pop-up began (s).
        since_s: f64,
    },
}

/// What produced the heading and depth commands this cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CommandSource {
    /// Before the initial dive (depth 0, heading toward the first waypoint).
    #[default]
    Surface,
    /// Waypoint guidance.
    Waypoint,
    /// A timed segment.
    Timed,
    /// A pop-up for a fix (depth), waypoint or timed heading.
    Popup,
    /// Mission complete: surfacing at the recovery point.
    Complete,
    /// An acoustic command from the support ship (new depth or heading) overrides the table
    /// until the leg ends.
    Acoustic,
}

impl CommandSource {
    /// Telemetry code.
    pub const fn code(self) -> u8 {
        match self {
            CommandSource::Surface => 0,
            CommandSource::Waypoint => 1,
            CommandSource::Timed => 2,
            CommandSource::Popup => 3,
            CommandSource::Complete => 4,
            CommandSource::Acoustic => 5,
        }
    }
}

/// A leg event.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegEvent {
    /// Nothing happened.
    #[default]
    None,
    /// Waypoint `index` captured (within its radius).
    Captured(usize),
    /// Waypoint `index` passed (its perpendicular crossed outside the radius).
    Passed(usize),
    /// Waypoint `index` given up on an acoustic skip command.
    Skipped(usize),
}

/// Guidance state (stepped by [`step`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuidanceState {
    /// Index of the waypoint being steered to (== number of waypoints when all are done).
    pub leg: usize,
    /// Integral-LOS state y_int (m).
    pub ilos_integral: f64,
    /// Pop-up phase.
    pub popup: PopupPhase,
    /// A waypoint asked for a pop-up.
    pub popup_pending: bool,
    /// End of the last pop-up, or the initial dive (s).
    pub last_popup_end_s: f64,
    /// Pop-ups begun.
    pub popups: u32,
    /// Pop-ups ended by the timeout without a fix.
    pub popup_timeouts: u32,
    /// Index of the next timed speed/trim/ballast command.
    pub next_setpoint: usize,
    /// Speed command in effect.
    pub speed: SpeedCommand,
    /// Trim command in effect (m).
    pub trim_m: f64,
    /// Ballast command in effect (kg).
    pub ballast_kg: f64,
    /// Last heading command (rad), held when nothing else commands one.
    pub heading_rad: f64,
    /// Last depth command (m).
    pub depth_m: f64,
    /// The mission is complete.
    pub complete: bool,
    /// The initial dive has been commanded.
    pub dived: bool,
    /// Depth commanded acoustically (m), held instead of the table's until the leg ends.
    pub depth_override_m: Option<f64>,
    /// Heading commanded acoustically (rad), held instead of the guidance's until the leg
    /// ends.
    pub heading_override_rad: Option<f64>,
    /// An acoustic skip to the next waypoint, taken at the next guidance step.
    pub skip_pending: bool,
    /// Mission time the leg being steered began (s): the initial dive for the first leg,
    /// else the previous waypoint's capture, pass or skip (a probe's time origin).
    pub leg_started_s: f64,
    initialized: bool,
}

impl GuidanceState {
    /// The state at launch for `table`.
    pub fn new(table: &MissionTable) -> Self {
        let mut s = Self {
            speed: table.launch.speed,
            trim_m: table.launch.trim_m,
            ballast_kg: table.launch.ballast_kg,
            ..Self::default()
        };
        if let Some(w) = table.waypoints.get(0) {
            if let Some(v) = w.speed {
                s.speed = v;
            }
        }
        s
    }

    /// An acoustic new-depth command: `depth_m` replaces the table's depth until the leg
    /// ends (a waypoint captured, passed or skipped). Pop-ups still take the vehicle up.
    pub fn override_depth(&mut self, depth_m: f64) {
        self.depth_override_m = Some(depth_m);
    }

    /// An acoustic new-heading command: `heading_rad` replaces the guidance's heading until
    /// the leg ends; capture and pass are still tested, and the integral-LOS state is frozen
    /// meanwhile.
    pub fn override_heading(&mut self, heading_rad: f64) {
        self.heading_override_rad = Some(wrap_2pi(heading_rad));
    }

    /// An acoustic skip: the next guidance step (in the CCS, the same cycle: the decoder runs
    /// first) gives up the waypoint being steered to (no pop-up even if the waypoint asked
    /// for one) and steers to the next.
    pub fn skip_waypoint(&mut self) {
        self.skip_pending = true;
    }
}

/// One guidance input (navigation estimate and status).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuidanceInput {
    /// Mission time (s).
    pub t_s: f64,
    /// Guidance step (s).
    pub dt_s: f64,
    /// Estimated position.
    pub position: LatLon,
    /// Measured depth (m).
    pub depth_m: f64,
    /// Measured heading (rad), held when nothing commands one.
    pub heading_rad: f64,
    /// Through-water speed (m/s), for the crab angle.
    pub speed_mps: f64,
    /// Estimated current (north, east; m/s).
    pub current: [f64; 2],
    /// A fix was accepted by navigation this cycle.
    pub fix_accepted: bool,
}

/// One guidance output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuidanceOutput {
    /// Heading command (rad, 0..2 pi).
    pub heading_rad: f64,
    /// Depth command (m).
    pub depth_m: f64,
    /// The initial dive has been commanded.
    pub dive: bool,
    /// Speed command.
    pub speed: SpeedCommand,
    /// Trim command (m).
    pub trim_m: f64,
    /// Ballast command (kg).
    pub ballast_kg: f64,
    /// What produced the commands.
    pub source: CommandSource,
    /// Target waypoint index.
    pub leg: usize,
    /// The leg geometry (zero when there is no leg).
    pub geometry: LegGeometry,
    /// Leg event this cycle.
    pub event: LegEvent,
    /// A pop-up is under way.
    pub popup_active: bool,
    /// The mission is complete.
    pub complete: bool,
    /// The probing signal in effect: the timed segment's while one commands, else the
    /// waypoint leg's; none before the dive, during pop-ups, acoustic overrides and after
    /// completion.
    pub probe: Option<ActiveProbe>,
}

/// One guidance cycle over `table`.
///
/// Order: timed speed/trim/ballast commands due by `t` are applied; the leg is advanced on
/// an acoustic skip, on capture (within the waypoint's radius) or on pass (along-track
/// distance beyond the leg length); the heading comes from an acoustic override, else the
/// active timed segment if it gives one, else the leg ([`TrackMode`]), else the last command
/// is held; the depth from a pop-up, else an acoustic override, else the timed segment, else
/// the leg's waypoint; before `launch.dive_at_s` the depth command is 0 and
/// `dive` is false. After the last waypoint (or, without waypoints, the last timed segment)
/// the mission is complete: depth 0, and the propeller stopped once at the pop-up depth.
pub fn step(table: &MissionTable, st: &mut GuidanceState, inp: &GuidanceInput) -> GuidanceOutput {
    let t = inp.t_s;
    initialize(st, inp);
    apply_due_setpoints(table, st, t);
    let dive = start_dive(table, st, t);
    let heading_overridden = heading_overridden(table, st, t);
    let leg = leg_guidance(table, st, inp, dive, heading_overridden);
    st.skip_pending = false;
    let mut cmd = timed_segment(table, st, t, &leg);
    apply_acoustic_overrides(st, dive, &mut cmd);
    let (popup_active, floating) = popup(table, st, inp, dive, &mut cmd);
    end_of_mission_and_surface(table, st, inp, dive, &mut cmd);
    let probe = active_probe(table, st, t, cmd.source);
    hold_and_output(st, dive, cmd, &leg, (popup_active, floating), probe)
}

/// The probe of the timed segment (time from its start) or of the waypoint leg (time from
/// the leg's start) producing this cycle's commands; none for any other command source.
fn active_probe(
    table: &MissionTable,
    st: &GuidanceState,
    t: f64,
    source: CommandSource,
) -> Option<ActiveProbe> {
    let (probe, since) = match source {
        CommandSource::Waypoint => (table.waypoints.get(st.leg)?.probe?, st.leg_started_s),
        CommandSource::Timed => {
            let seg = table
                .segments
                .as_slice()
                .iter()
                .find(|g| g.start_s <= t && t < g.end_s)?;
            (seg.probe?, seg.start_s)
        }
        _ => return None,
    };
    Some(ActiveProbe {
        probe,
        elapsed_s: t - since,
    })
}

/// The leg phase's result: the event, the geometry of the leg now steered, and the leg's
/// heading and depth commands (none when there is no leg).
struct LegResult {
    event: LegEvent,
    geometry: LegGeometry,
    heading: Option<f64>,
    depth: Option<f64>,
}

/// Heading and depth commands being composed this cycle, and their source.
struct Commands {
    heading: Option<f64>,
    depth: Option<f64>,
    source: CommandSource,
}

/// First cycle: the held heading starts as the measured one (0 if not finite).
fn initialize(st: &mut GuidanceState, inp: &GuidanceInput) {
    if !st.initialized {
        st.heading_rad = wrap_2pi(if inp.heading_rad.is_finite() {
            inp.heading_rad
        } else {
            0.0
        });
        st.initialized = true;
    }
}

/// Timed open-loop commands: every speed/trim/ballast command of the table due by `t` is
/// applied in order.
fn apply_due_setpoints(table: &MissionTable, st: &mut GuidanceState, t: f64) {
    let cmds = table.setpoints.as_slice();
    while st.next_setpoint < cmds.len() && cmds[st.next_setpoint].t_s <= t {
        let c = &cmds[st.next_setpoint];
        if let Some(v) = c.speed {
            st.speed = v;
        }
        if let Some(v) = c.trim_m {
            st.trim_m = v;
        }
        if let Some(v) = c.ballast_kg {
            st.ballast_kg = v;
        }
        st.next_setpoint += 1;
    }
}

/// Whether the initial dive (at `launch.dive_at_s`) has been commanded; its first cycle
/// starts the pop-up interval clock.
fn start_dive(table: &MissionTable, st: &mut GuidanceState, t: f64) -> bool {
    let dive = t >= table.launch.dive_at_s;
    if dive && !st.dived {
        st.dived = true;
        st.last_popup_end_s = t;
        st.leg_started_s = t;
    }
    dive
}

/// An acoustic heading, or a timed segment commanding the heading, overrides the leg: the
/// integral-LOS state is frozen meanwhile (it would wind up on a cross-track error it cannot
/// act on).
fn heading_overridden(table: &MissionTable, st: &GuidanceState, t: f64) -> bool {
    st.heading_override_rad.is_some()
        || table
            .segments
            .as_slice()
            .iter()
            .any(|g| g.start_s <= t && t < g.end_s && g.heading_rad.is_some())
}

/// Waypoint guidance: the leg is advanced ([`advance_leg`]), then the course to the
/// waypoint now steered to ([`leg_course`]) and its depth are commanded.
fn leg_guidance(
    table: &MissionTable,
    st: &mut GuidanceState,
    inp: &GuidanceInput,
    dive: bool,
    heading_overridden: bool,
) -> LegResult {
    let wps = table.waypoints.as_slice();
    let mut leg = LegResult {
        event: LegEvent::None,
        geometry: LegGeometry::default(),
        heading: None,
        depth: None,
    };
    if !st.complete && st.leg < wps.len() {
        (leg.event, leg.geometry) = advance_leg(table, st, inp);
        if !st.complete {
            let course = leg_course(table, st, inp, &leg.geometry, dive, heading_overridden);
            leg.heading = Some(if table.current_feedforward {
                crab_heading(course, inp.speed_mps, inp.current)
            } else {
                wrap_2pi(course)
            });
            leg.depth = Some(wps[st.leg].depth_m);
        }
    }
    leg
}

/// Leg advance: an acoustic skip, a capture (within the waypoint's radius) or a pass
/// (along-track distance beyond the leg length) ends the leg `st.leg` (a valid index): the
/// waypoint's pop-up request is noted (not on a skip), the integral-LOS state and the
/// acoustic overrides are cleared, and the next waypoint's speed is taken; after the last
/// waypoint the mission is complete. Returns the event and the geometry of the leg now
/// steered.
fn advance_leg(
    table: &MissionTable,
    st: &mut GuidanceState,
    inp: &GuidanceInput,
) -> (LegEvent, LegGeometry) {
    let wps = table.waypoints.as_slice();
    let from = if st.leg == 0 {
        table.launch.position
    } else {
        wps[st.leg - 1].position
    };
    let w = &wps[st.leg];
    let mut geometry = leg_geometry(&from, &w.position, &inp.position);
    let mut event = LegEvent::None;
    if st.skip_pending {
        event = LegEvent::Skipped(st.leg);
    } else if geometry.distance_m <= w.capture_radius_m {
        event = LegEvent::Captured(st.leg);
    } else if geometry.length_m >= 1e-3 && geometry.along_m >= geometry.length_m {
        event = LegEvent::Passed(st.leg);
    }
    if event != LegEvent::None {
        if w.popup && !st.skip_pending {
            st.popup_pending = true;
        }
        st.leg += 1;
        st.leg_started_s = inp.t_s;
        st.ilos_integral = 0.0;
        st.depth_override_m = None;
        st.heading_override_rad = None;
        if let Some(next) = wps.get(st.leg) {
            if let Some(v) = next.speed {
                st.speed = v;
            }
            let from = w.position;
            geometry = leg_geometry(&from, &next.position, &inp.position);
        } else {
            st.complete = true;
        }
    }
    (event, geometry)
}

/// The course along the leg per [`TrackMode`]: the bearing to the waypoint, LOS
/// `chi = chi_p - atan(y_e / Delta)`, or integral LOS `chi = chi_p - atan((y_e + sigma
/// y_int) / Delta)` with `y_int_dot = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)` (Fossen
/// 2021, ch. 12), integrated only after the dive and while no heading override holds.
fn leg_course(
    table: &MissionTable,
    st: &mut GuidanceState,
    inp: &GuidanceInput,
    geometry: &LegGeometry,
    dive: bool,
    heading_overridden: bool,
) -> f64 {
    match table.track {
        TrackMode::SteerToWaypoint => geometry.bearing_rad,
        TrackMode::Los { lookahead_m } => {
            geometry.track_rad - libm_atan2(geometry.cross_m, lookahead_m)
        }
        TrackMode::IntegralLos { lookahead_m, sigma } => {
            let e = geometry.cross_m + sigma * st.ilos_integral;
            let chi = geometry.track_rad - libm_atan2(e, lookahead_m);
            if dive && !heading_overridden && inp.dt_s.is_finite() && inp.dt_s > 0.0 {
                st.ilos_integral +=
                    inp.dt_s * lookahead_m * geometry.cross_m / (lookahead_m * lookahead_m + e * e);
            }
            chi
        }
    }
}

/// Timed segments: the segment active at `t` (if the mission is not complete) replaces the
/// leg's heading and/or depth; without waypoints the mission is complete after the last
/// segment.
fn timed_segment(
    table: &MissionTable,
    st: &mut GuidanceState,
    t: f64,
    leg: &LegResult,
) -> Commands {
    let segs = table.segments.as_slice();
    let seg = segs.iter().find(|g| g.start_s <= t && t < g.end_s);
    if table.waypoints.as_slice().is_empty() && !segs.is_empty() && t >= segs[segs.len() - 1].end_s
    {
        st.complete = true;
    }
    let mut cmd = Commands {
        heading: leg.heading,
        depth: leg.depth,
        source: CommandSource::Waypoint,
    };
    if let Some(g) = seg {
        if !st.complete {
            if g.heading_rad.is_some() {
                cmd.heading = g.heading_rad.map(wrap_2pi);
            }
            if g.depth_m.is_some() {
                cmd.depth = g.depth_m;
            }
            cmd.source = CommandSource::Timed;
        }
    }
    cmd
}

/// Acoustic overrides: after the dive an acoustic heading and/or depth replaces the
/// command; a complete mission clears them.
fn apply_acoustic_overrides(st: &mut GuidanceState, dive: bool, cmd: &mut Commands) {
    if st.complete {
        st.depth_override_m = None;
        st.heading_override_rad = None;
    } else if dive {
        if let Some(h) = st.heading_override_rad {
            cmd.heading = Some(h);
            cmd.source = CommandSource::Acoustic;
        }
        if let Some(d) = st.depth_override_m {
            cmd.depth = Some(d);
            cmd.source = CommandSource::Acoustic;
        }
    }
}

/// Pop-ups: an active pop-up ends on an accepted fix or its timeout; otherwise one begins
/// when a waypoint asked for it or the interval since the last has elapsed. While active
/// the depth command is the pop-up depth. Returns (pop-up active, floating for the fix with
/// the propeller stopped).
fn popup(
    table: &MissionTable,
    st: &mut GuidanceState,
    inp: &GuidanceInput,
    dive: bool,
    cmd: &mut Commands,
) -> (bool, bool) {
    let mut popup_active = false;
    let mut floating = false;
    if st.complete || !dive {
        st.popup = PopupPhase::Idle;
    } else {
        if let PopupPhase::Active { since_s } = st.popup {
            if inp.fix_accepted {
                st.popup = PopupPhase::Idle;
                st.last_popup_end_s = inp.t_s;
            } else if inp.t_s - since_s >= table.popup.timeout_s {
                st.popup = PopupPhase::Idle;
                st.last_popup_end_s = inp.t_s;
                st.popup_timeouts = st.popup_timeouts.saturating_add(1);
            }
        } else {
            let scheduled = table
                .popup
                .interval_s
                .is_some_and(|iv| inp.t_s - st.last_popup_end_s >= iv);
            if st.popup_pending || scheduled {
                st.popup = PopupPhase::Active { since_s: inp.t_s };
                st.popup_pending = false;
                st.popups = st.popups.saturating_add(1);
            }
        }
        if matches!(st.popup, PopupPhase::Active { .. }) {
            popup_active = true;
            cmd.depth = Some(table.popup.depth_m);
            cmd.source = CommandSource::Popup;
            floating = table.popup.float
                && inp.depth_m.is_finite()
                && inp.depth_m <= table.popup.depth_m.max(COMPLETE_STOP_M);
        }
    }
    (popup_active, floating)
}

/// Mission complete: depth 0, and the propeller stopped once inside the surface band.
/// Before the dive: depth 0 at the surface.
fn end_of_mission_and_surface(
    table: &MissionTable,
    st: &mut GuidanceState,
    inp: &GuidanceInput,
    dive: bool,
    cmd: &mut Commands,
) {
    if st.complete {
        cmd.source = CommandSource::Complete;
        cmd.depth = Some(0.0);
        // Propeller stopped inside the paper's 10 ft surface band ("UFSS Guidance and
        // Control": the depth integrator is held there, so the loop is type 0 and a vehicle
        // at speed settles a metre or so below a 0 ft command); the positive buoyancy
        // finishes the ascent. Found flying the 6-DOF vehicle in the loop (ufss_sim::sil).
        if inp.depth_m.is_finite() && inp.depth_m <= table.popup.depth_m.max(COMPLETE_STOP_M) {
            st.speed = SpeedCommand::Rpm(0.0);
        }
    } else if !dive {
        cmd.source = CommandSource::Surface;
        cmd.depth = Some(0.0);
    }
}

/// The last heading and depth commands are held when nothing commands one; the output with
/// the speed, trim and ballast in effect and the probe.
fn hold_and_output(
    st: &mut GuidanceState,
    dive: bool,
    cmd: Commands,
    leg: &LegResult,
    (popup_active, floating): (bool, bool),
    probe: Option<ActiveProbe>,
) -> GuidanceOutput {
    if let Some(h) = cmd.heading {
        st.heading_rad = h;
    }
    if let Some(d) = cmd.depth {
        st.depth_m = d;
    }
    GuidanceOutput {
        heading_rad: st.heading_rad,
        depth_m: st.depth_m,
        dive,
        // Floating for a fix: the propeller stopped, the table's speed kept for the dive.
        speed: if floating {
            SpeedCommand::Rpm(0.0)
        } else {
            st.speed
        },
        trim_m: st.trim_m,
        ballast_kg: st.ballast_kg,
        source: cmd.source,
        leg: st.leg,
        geometry: leg.geometry,
        event: leg.event,
        popup_active,
        complete: st.complete,
        probe,
    }
}

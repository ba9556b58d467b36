//! Observers of a software-in-the-loop run: the event log and the summary metrics, both made
//! from each cycle's [`Snapshot`] (truth, the CCS's telemetry and actuator frame, the acoustic
//! link's doings), never from the CCS's internal state.

use super::acoustic::LinkEvent;
use super::controller::LOOPS;
use super::telemetry::Snapshot;
use super::world::Truth;
use super::{EventKind, SilEvent, SilSummary};
use crate::vehicle::dynamics::idx;
use std::collections::VecDeque;
use ufss_flight::acoustic::AcousticCommand;
use ufss_flight::ccs::{Breach, CcsMode, Sensor};
use ufss_flight::guidance::{CommandSource, LegEvent};
use ufss_flight::mission::MissionTable;
use ufss_flight::nav::{ned_offset, LatLon};
use ufss_flight::stc::StcMode;
use ufss_flight::units::FT;

/// The event log.
#[derive(Default)]
pub struct EventLog {
    events: Vec<SilEvent>,
    prev_mode: Option<CcsMode>,
    /// The Phase II regulators' modes of the last cycle (Phase I before the first), per
    /// loop ([`LOOPS`] order: depth, heading).
    prev_stc: [StcMode; 2],
    /// True positions at the transmission of status replies still in the water.
    replies_truth: VecDeque<LatLon>,
}

impl EventLog {
    fn push(&mut self, t_s: f64, kind: EventKind, index: i64, detail: String) {
        self.events.push(SilEvent {
            t_s,
            kind,
            index,
            detail,
        });
    }

    /// The world's own events (scenario faults starting and ending, vehicle changes), as the
    /// world made them.
    pub fn world(&mut self, events: Vec<SilEvent>) {
        self.events.extend(events);
    }

    /// The events of one cycle, in the order they happened: the acoustic word the CCS
    /// handled, the link's doings, screened sensors, a pop-up timeout, an abort and a mode
    /// change, a leg event, a fix.
    pub fn observe(&mut self, s: &Snapshot) {
        let (t, tel, depth) = (s.t_s, s.tel, s.truth.x[idx::DEPTH]);
        self.acoustic(s);
        if tel.sensor_faults != 0 {
            let names: Vec<&str> = Sensor::ALL
                .iter()
                .filter(|c| tel.sensor_faults & c.bit() != 0)
                .map(|c| c.name())
                .collect();
            self.push(
                t,
                EventKind::SensorScreened,
                i64::from(tel.sensor_faults),
                format!("held last good {}", names.join(", ")),
            );
        }
        if tel.popup_timed_out {
            self.push(
                t,
                EventKind::PopupTimeout,
                tel.leg as i64,
                format!("pop-up timed out at depth {depth:.1} m without a fix"),
            );
        }
        if self.prev_mode != Some(tel.mode) {
            if let CcsMode::Abort(b) = tel.mode {
                self.push(
                    t,
                    EventKind::Abort,
                    i64::from(b.code()),
                    format!("{b:?} breach at depth {depth:.1} m"),
                );
            }
            self.push(
                t,
                EventKind::ModeChange,
                i64::from(tel.mode.code()),
                mode_name(tel.mode),
            );
            self.prev_mode = Some(tel.mode);
        }
        // One controller_mode event per loop's mode change, naming the loop.
        let heading_deg = tel.heading_error.to_degrees();
        let loops = [
            (tel.stc.mode, tel.stc.reason, format!("depth {depth:.1} m")),
            (
                tel.stc_heading.mode,
                tel.stc_heading.reason,
                format!("heading error {heading_deg:.1} deg"),
            ),
        ];
        for (l, (mode, reason, at)) in loops.into_iter().enumerate() {
            if mode != self.prev_stc[l] {
                self.push(
                    t,
                    EventKind::ControllerMode,
                    i64::from(mode.code()),
                    format!(
                        "{} loop: {} ({}) at {at}",
                        LOOPS[l],
                        mode.name(),
                        reason.name()
                    ),
                );
                self.prev_stc[l] = mode;
            }
        }
        let leg_event = match tel.event {
            LegEvent::Captured(i) => Some((i, EventKind::WaypointCaptured, "captured")),
            LegEvent::Passed(i) => {
                Some((i, EventKind::WaypointPassed, "passed outside its radius"))
            }
            LegEvent::Skipped(i) => {
                Some((i, EventKind::WaypointSkipped, "skipped on acoustic command"))
            }
            LegEvent::None => None,
        };
        if let Some((i, kind, what)) = leg_event {
            self.push(t, kind, i as i64, format!("waypoint {i} {what}"));
        }
        if let Some(r) = tel.fix {
            let kind = if r.accepted {
                EventKind::FixAccepted
            } else {
                EventKind::FixRejected
            };
            let mag = r.y[0].hypot(r.y[1]);
            self.push(
                t,
                kind,
                -1,
                format!(
                    "innovation {mag:.0} m, chi2 {:.2}{}",
                    r.chi2,
                    if r.reset {
                        ", navigator reset after consistent rejections"
                    } else {
                        ""
                    }
                ),
            );
        }
    }

    /// The acoustic word the CCS handled this cycle, then what the link did (a status reply's
    /// estimate is compared with the truth when it was transmitted).
    fn acoustic(&mut self, s: &Snapshot) {
        let (t, tel) = (s.t_s, s.tel);
        if let Some(r) = tel.acoustic {
            let (kind, detail) = match r.decoded {
                Ok(c) if r.acted => (EventKind::AcousticReceived, describe(&c)),
                Ok(c) => (
                    EventKind::AcousticRejected,
                    format!("{} not carried out: {}", describe(&c), mode_name(tel.mode)),
                ),
                Err(e) => (
                    EventKind::AcousticRejected,
                    format!("word {:#010x} refused by the decoder: {e:?}", r.word),
                ),
            };
            self.push(t, kind, i64::from(r.word >> 28), detail);
        }
        if s.act.transponder.is_some() {
            self.replies_truth.push_back(s.truth.position);
        }
        for e in s.link {
            let sent_truth = match e {
                LinkEvent::Sent { .. } => None,
                _ => self.replies_truth.pop_front(),
            };
            self.events
                .push(link_event(e, &sent_truth.unwrap_or(s.truth.position)));
        }
    }

    /// The end of the run at the surface.
    pub fn surfaced(&mut self, t_s: f64, depth_m: f64) {
        self.push(
            t_s,
            EventKind::Surfaced,
            -1,
            format!("at the surface, depth {depth_m:.2} m"),
        );
    }

    /// The log in time order: link events carry their own times (a command is sent, a reply
    /// heard, between cycles); same-time events stay in the order they happened.
    pub fn finish(mut self) -> Vec<SilEvent> {
        self.events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        self.events
    }
}

/// The summary figures, accumulated cycle by cycle from truth and telemetry.
pub struct Metrics {
    captured: Vec<bool>,
    passed: usize,
    skipped: usize,
    acoustic_sent: usize,
    acoustic_acted: usize,
    acoustic_replies: usize,
    completed: bool,
    at_completion: Option<f64>,
    abort: Option<Breach>,
    fixes_accepted: usize,
    fixes_rejected: usize,
    max_depth: f64,
    /// Distance run over the ground (m).
    distance: f64,
    last_ne: (f64, f64),
    /// Distance run and error (estimate - truth, north, east) just after the last accepted
    /// fix (or launch).
    dist_at_fix: f64,
    err_after_fix: (f64, f64),
    dr_pct: Vec<f64>,
    mission_time_s: f64,
    final_estimate: (LatLon, [f64; 2]),
}

impl Metrics {
    /// Before the first cycle, the vehicle at `start`.
    pub fn new(table: &MissionTable, start: &Truth) -> Self {
        Self {
            captured: vec![false; table.waypoints.len()],
            passed: 0,
            skipped: 0,
            acoustic_sent: 0,
            acoustic_acted: 0,
            acoustic_replies: 0,
            completed: false,
            at_completion: None,
            abort: None,
            fixes_accepted: 0,
            fixes_rejected: 0,
            max_depth: 0.0,
            distance: 0.0,
            last_ne: (start.x[idx::NORTH], start.x[idx::EAST]),
            dist_at_fix: 0.0,
            err_after_fix: (0.0, 0.0),
            dr_pct: Vec::new(),
            mission_time_s: 0.0,
            final_estimate: (table.launch.position, [0.0; 2]),
        }
    }

    /// One cycle's figures.
    pub fn observe(&mut self, table: &MissionTable, s: &Snapshot) {
        let (x, tel, truth) = (&s.truth.x, s.tel, &s.truth.position);
        self.distance += (x[idx::NORTH] - self.last_ne.0).hypot(x[idx::EAST] - self.last_ne.1);
        self.last_ne = (x[idx::NORTH], x[idx::EAST]);
        self.max_depth = self.max_depth.max(x[idx::DEPTH]);
        for e in s.link {
            self.acoustic_sent += usize::from(matches!(e, LinkEvent::Sent { .. }));
            self.acoustic_replies +=
                usize::from(matches!(e, LinkEvent::Reply { reply: Some(_), .. }));
        }
        self.acoustic_acted += usize::from(tel.acoustic.is_some_and(|r| r.acted));
        if let CcsMode::Abort(b) = tel.mode {
            self.abort = Some(b);
        }
        if tel.mode == CcsMode::Complete && !self.completed {
            self.completed = true;
            self.at_completion = table.waypoints.as_slice().last().map(|w| {
                let (dn, de) = ned_offset(&w.position, truth, 0.0);
                dn.hypot(de)
            });
        }
        match tel.event {
            LegEvent::Captured(i) => {
                if let Some(c) = self.captured.get_mut(i) {
                    *c = true;
                }
            }
            LegEvent::Passed(_) => self.passed += 1,
            LegEvent::Skipped(_) => self.skipped += 1,
            LegEvent::None => {}
        }
        match tel.fix {
            Some(r) if r.accepted => {
                self.fixes_accepted += 1;
                // Dead-reckoning drift since the previous accepted fix: the change of the
                // error vector (estimate - truth) from just after that fix to just before
                // this one, per metre run over the ground.
                let before = ned_offset(truth, &tel.prior_position, 0.0);
                let after = ned_offset(truth, &tel.position, 0.0);
                let run = self.distance - self.dist_at_fix;
                if run > 100.0 {
                    let g =
                        (before.0 - self.err_after_fix.0).hypot(before.1 - self.err_after_fix.1);
                    self.dr_pct.push(100.0 * g / run);
                }
                self.err_after_fix = after;
                self.dist_at_fix = self.distance;
            }
            Some(_) => self.fixes_rejected += 1,
            None => {}
        }
        self.mission_time_s = s.t_s;
        self.final_estimate = (tel.position, tel.current);
    }

    /// The summary, with the truth at the end of the run.
    pub fn summary(self, table: &MissionTable, end: &Truth, surfaced: bool) -> SilSummary {
        let (en, ee) = ned_offset(&end.position, &self.final_estimate.0, 0.0);
        let recovery = table.waypoints.as_slice().last().map_or(f64::NAN, |w| {
            let (dn, de) = ned_offset(&w.position, &end.position, 0.0);
            dn.hypot(de)
        });
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        SilSummary {
            waypoints_total: table.waypoints.len(),
            waypoints_captured: self.captured.iter().filter(|c| **c).count(),
            waypoints_passed: self.passed,
            waypoints_skipped: self.skipped,
            acoustic_sent: self.acoustic_sent,
            acoustic_acted: self.acoustic_acted,
            acoustic_replies: self.acoustic_replies,
            completed: self.completed,
            abort: self.abort,
            surfaced,
            mission_time_s: self.mission_time_s,
            max_depth_m: self.max_depth,
            final_position_error_m: en.hypot(ee),
            final_distance_to_recovery_m: recovery,
            completion_distance_to_recovery_m: self.at_completion,
            fixes_accepted: self.fixes_accepted,
            fixes_rejected: self.fixes_rejected,
            dr_error_percent_max: self.dr_pct.iter().cloned().reduce(f64::max),
            dr_error_percent_mean: mean(&self.dr_pct),
            current_estimate_ne: self.final_estimate.1,
            current_truth_ne: [end.current_ned[0], end.current_ned[1]],
            distance_run_m: self.distance,
        }
    }

    /// The run is over: the mission is complete or aborted (the vehicle then surfaces).
    pub fn mission_over(s: &Snapshot) -> bool {
        s.tel.source == CommandSource::Complete || matches!(s.tel.mode, CcsMode::Abort(_))
    }
}

fn mode_name(m: CcsMode) -> String {
    match m {
        CcsMode::PreDive => "pre-dive".into(),
        CcsMode::Mission => "mission".into(),
        CcsMode::Popup => "pop-up".into(),
        CcsMode::Complete => "complete".into(),
        CcsMode::Abort(b) => format!("abort ({b:?})"),
    }
}

/// The events-log entry of something the acoustic link did; `sent_truth` is the vehicle's
/// true position when a reply was transmitted (its estimate is compared with it).
fn link_event(e: &LinkEvent, sent_truth: &LatLon) -> SilEvent {
    let reply_op = i64::from(ufss_flight::acoustic::OP_STATUS_REPLY);
    match *e {
        LinkEvent::Sent {
            t_s,
            command,
            range_m,
            arrives_s,
            damaged,
        } => {
            let what = describe(&command);
            let (kind, detail) = match arrives_s {
                Some(a) => (
                    EventKind::AcousticSent,
                    format!(
                        "{what}: range {range_m:.0} m, heard at {a:.1} s{}",
                        if damaged { " (damaged on the way)" } else { "" }
                    ),
                ),
                None => (
                    EventKind::AcousticLost,
                    format!("{what}: lost on the way down (range {range_m:.0} m)"),
                ),
            };
            SilEvent {
                t_s,
                kind,
                index: i64::from(command.opcode()),
                detail,
            }
        }
        LinkEvent::Reply {
            t_s,
            reply: Some(r),
        } => {
            let (dn, de) = ned_offset(sent_truth, &r.position, 0.0);
            SilEvent {
                t_s,
                kind: EventKind::AcousticReply,
                index: reply_op,
                detail: format!(
                    "status: depth {:.1} ft, position {:.5}, {:.5} deg ({:.0} m from truth), \
                     mode {}, waypoint {}",
                    r.depth_m / FT,
                    r.position.lat_deg(),
                    r.position.lon_deg(),
                    dn.hypot(de),
                    r.mode,
                    r.leg
                ),
            }
        }
        LinkEvent::Reply { t_s, reply: None } => SilEvent {
            t_s,
            kind: EventKind::AcousticRejected,
            index: reply_op,
            detail: "status reply damaged: refused by its CRC".into(),
        },
        LinkEvent::ReplyLost { t_s } => SilEvent {
            t_s,
            kind: EventKind::AcousticLost,
            index: reply_op,
            detail: "status reply lost on the way up".into(),
        },
    }
}

fn describe(c: &AcousticCommand) -> String {
    match *c {
        AcousticCommand::NewDepth { depth_m } => format!("new depth {:.1} ft", depth_m / FT),
        AcousticCommand::NewHeading { heading_rad } => {
            format!("new heading {:.2} deg", heading_rad.to_degrees())
        }
        AcousticCommand::AbortSurface => "abort and surface".into(),
        AcousticCommand::SkipWaypoint => "skip to the next waypoint".into(),
        AcousticCommand::StatusPing => "status ping".into(),
    }
}

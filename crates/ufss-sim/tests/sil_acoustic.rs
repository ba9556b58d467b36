//! Software in the loop with the acoustic command link (issue 5, item 7): the shipped survey
//! (missions/survey.toml) on the 6-DOF vehicle, commands sent from a ship at the launch point
//! (`ufss_sim::sil::acoustic`), decoded and carried out by the flight CCS
//! (`ufss_flight::acoustic`).
use std::path::Path;
use ufss_flight::acoustic::AcousticCommand;
use ufss_flight::ccs::Breach;
use ufss_sim::mission::load_mission;
use ufss_sim::sil::acoustic::{AcousticConfig, ScheduledCommand};
use ufss_sim::sil::{run_mission, EventKind, SilOptions, SilRun};
use ufss_sim::vehicle::load_vehicle;

use ufss_flight::units::FT;

fn survey(acoustic: AcousticConfig) -> SilRun {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let m = load_mission(&root.join("missions/survey.toml")).unwrap();
    let v = load_vehicle("ufss").unwrap();
    let o = SilOptions {
        acoustic,
        ..SilOptions::default()
    };
    let r = run_mission(&m.table, &v, &o).unwrap();
    println!("{:?}", r.summary);
    for e in r.events.iter().filter(|e| {
        !matches!(
            e.kind,
            EventKind::FixAccepted | EventKind::SensorScreened | EventKind::ModeChange
        )
    }) {
        println!("{:8.1} {:?} {}", e.t_s, e.kind, e.detail);
    }
    r
}

fn send(t_s: f64, command: AcousticCommand) -> ScheduledCommand {
    ScheduledCommand { t_s, command }
}

fn link(commands: Vec<ScheduledCommand>) -> AcousticConfig {
    AcousticConfig {
        commands,
        ..AcousticConfig::default()
    }
}

fn at(r: &SilRun, name: &str, t: f64) -> f64 {
    let ts = r.column("t").unwrap();
    let i = ts.iter().position(|&x| x >= t).unwrap();
    r.column(name).unwrap()[i]
}

/// The telemetry bit for bit (NaN columns included).
fn bits(r: &SilRun) -> Vec<Vec<u64>> {
    r.rows
        .iter()
        .map(|row| row.iter().map(|v| v.to_bits()).collect())
        .collect()
}

fn count(r: &SilRun, kind: EventKind) -> usize {
    r.events.iter().filter(|e| e.kind == kind).count()
}

#[test]
fn ping_new_depth_and_skip_are_carried_out() {
    let r = survey(link(vec![
        send(500.0, AcousticCommand::StatusPing),
        send(
            1500.0,
            AcousticCommand::NewDepth {
                depth_m: 250.0 * FT,
            },
        ),
        send(2700.0, AcousticCommand::SkipWaypoint),
    ]));
    let s = &r.summary;
    assert_eq!(s.acoustic_sent, 3);
    assert_eq!(s.acoustic_acted, 3);
    assert_eq!(s.acoustic_replies, 1);
    // The ping is heard after the range delay and answered with the CCS's estimate.
    let sent = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::AcousticSent)
        .unwrap();
    assert_eq!(sent.t_s, 500.0);
    let rx = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::AcousticReceived)
        .unwrap();
    let range = at(&r, "north", 501.0).hypot(at(&r, "east", 501.0));
    assert!(range > 1000.0, "range {range}");
    // Heard at the first CCS cycle after 500 s + range / 1500 m/s.
    assert_eq!(rx.t_s, (500.0 + range / 1500.0).ceil(), "{}", rx.detail);
    let reply = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::AcousticReply)
        .unwrap();
    assert!(
        reply.t_s > rx.t_s && reply.t_s < rx.t_s + 4.0,
        "{}",
        reply.t_s
    );
    assert!(
        reply.detail.contains("depth 20") || reply.detail.contains("depth 19"),
        "{}",
        reply.detail
    );
    // New depth: the vehicle goes to 250 ft and holds it until the leg ends at waypoint 3
    // (1929 s in the baseline run), then returns to the table's 200 ft.
    let d = at(&r, "depth", 1850.0) / FT;
    assert!((d - 250.0).abs() < 8.0, "depth at 1850 s {d:.1} ft");
    assert_eq!(at(&r, "depth_cmd", 1600.0) / FT, 250.0);
    let cap3 = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::WaypointCaptured && e.index == 3)
        .unwrap()
        .t_s;
    // (Waypoint 3 asks for a pop-up; the table's depth is back once waypoint guidance is.)
    let (t, src, dc) = (
        r.column("t").unwrap(),
        r.column("source").unwrap(),
        r.column("depth_cmd").unwrap(),
    );
    let back = (0..t.len())
        .find(|&i| t[i] > cap3 && src[i] == 1.0)
        .unwrap();
    assert!((dc[back] / FT - 200.0).abs() < 1e-9, "{}", dc[back] / FT);
    // Skip: waypoint 5 is given up, the vehicle goes on to the recovery point.
    assert_eq!(s.waypoints_skipped, 1);
    assert_eq!(count(&r, EventKind::WaypointSkipped), 1);
    assert!(r
        .events
        .iter()
        .all(|e| !(e.kind == EventKind::WaypointCaptured && e.index == 5)));
    assert!(s.completed && s.surfaced, "{s:?}");
    // Every other waypoint reached (captured, or passed after a fix moved the estimate).
    assert_eq!(s.waypoints_captured + s.waypoints_passed, 6);
}

#[test]
fn abort_command_surfaces_the_vehicle() {
    let r = survey(link(vec![send(700.0, AcousticCommand::AbortSurface)]));
    let s = &r.summary;
    assert_eq!(s.abort, Some(Breach::Commanded));
    assert!(s.surfaced && !s.completed, "{s:?}");
    let ab = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::Abort)
        .unwrap();
    assert!(ab.t_s > 700.0 && ab.t_s < 705.0, "{}", ab.t_s);
    // Guidance does not advance during the abort: no captures after it.
    assert!(r
        .events
        .iter()
        .all(|e| !(e.kind == EventKind::WaypointCaptured && e.t_s >= ab.t_s)));
    // Commands during the abort are not carried out; a ping is still answered.
    let r2 = survey(link(vec![
        send(700.0, AcousticCommand::AbortSurface),
        send(720.0, AcousticCommand::NewDepth { depth_m: 60.0 }),
        send(740.0, AcousticCommand::StatusPing),
    ]));
    assert_eq!(r2.summary.acoustic_acted, 2);
    assert_eq!(count(&r2, EventKind::AcousticRejected), 1);
    assert_eq!(r2.summary.acoustic_replies, 1);
}

#[test]
fn lost_or_damaged_commands_change_nothing() {
    let base = survey(AcousticConfig::default());
    let cmds = vec![
        send(600.0, AcousticCommand::AbortSurface),
        send(900.0, AcousticCommand::NewHeading { heading_rad: 3.0 }),
    ];
    let lost = survey(AcousticConfig {
        loss_probability: 1.0,
        ..link(cmds.clone())
    });
    assert_eq!(count(&lost, EventKind::AcousticLost), 2);
    assert_eq!(lost.summary.acoustic_acted, 0);
    // The link has its own generator: the flight is the same as without it.
    assert!(bits(&lost) == bits(&base));
    let damaged = survey(AcousticConfig {
        bit_error_probability: 1.0,
        ..link(cmds)
    });
    assert_eq!(count(&damaged, EventKind::AcousticRejected), 2);
    assert!(damaged
        .events
        .iter()
        .filter(|e| e.kind == EventKind::AcousticRejected)
        .all(|e| e.detail.contains("Checksum")));
    assert!(bits(&damaged) == bits(&base));
}

#[test]
fn a_depth_beyond_the_mission_limit_is_refused() {
    // The survey's maximum is 500 ft; 600 ft is a valid word but not for this mission.
    let r = survey(link(vec![send(
        600.0,
        AcousticCommand::NewDepth {
            depth_m: 600.0 * FT,
        },
    )]));
    let e = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::AcousticRejected)
        .unwrap();
    assert!(e.detail.contains("DepthOutOfRange"), "{}", e.detail);
    assert!(r.summary.abort.is_none() && r.summary.completed);
}

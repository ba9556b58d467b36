//! Software in the loop with injected sensor faults (issue 5): the shipped survey
//! (missions/survey.toml) on the 6-DOF vehicle with the paper's sensors, plus deterministic
//! fault windows (`SensorConfig::faults`): a burst of depth wild points, a compass dropout,
//! and the receiver unavailable at a pop-up. The maximum-depth abort is in sil_survey.rs.
use std::path::Path;
use ufss_flight::ccs::Breach;
use ufss_sim::mission::load_mission;
use ufss_sim::sil::{run_mission, EventKind, SilOptions, SilRun};
use ufss_sim::vehicle::load_vehicle;
use ufss_sim::vehicle::sensors::{FaultKind, FaultTarget, FaultWindow, FixSpec, Sensor};

use ufss_flight::units::FT;

fn survey(faults: Vec<FaultWindow>) -> SilRun {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let m = load_mission(&root.join("missions/survey.toml")).unwrap();
    let v = load_vehicle("ufss").unwrap();
    let mut o = SilOptions::default();
    o.sensors.faults = faults;
    let r = run_mission(&m.table, &v, &o).unwrap();
    println!("{:?}", r.summary);
    for e in r.events.iter().filter(|e| e.kind != EventKind::FixAccepted) {
        println!("{:8.1} {:?} {}", e.t_s, e.kind, e.detail);
    }
    r
}

fn window(target: FaultTarget, start_s: f64, end_s: f64, kind: FaultKind) -> FaultWindow {
    FaultWindow {
        target,
        start_s,
        end_s,
        kind,
    }
}

/// Rows with `a <= t < b`: (t, column values).
fn during(r: &SilRun, name: &str, a: f64, b: f64) -> Vec<f64> {
    let t = r.column("t").unwrap();
    let c = r.column(name).unwrap();
    t.iter()
        .zip(c)
        .filter(|(t, _)| (a..b).contains(*t))
        .map(|(_, v)| v)
        .collect()
}

fn screened(r: &SilRun, bit: u16, a: f64, b: f64) -> usize {
    r.events
        .iter()
        .filter(|e| {
            e.kind == EventKind::SensorScreened
                && (a..b).contains(&e.t_s)
                && e.index & i64::from(bit) != 0
        })
        .count()
}

fn completed(r: &SilRun) {
    let s = &r.summary;
    assert_eq!((s.waypoints_captured, s.waypoints_total), (7, 7), "{s:?}");
    assert!(s.completed && s.surfaced && s.abort.is_none(), "{s:?}");
}

/// Ten seconds of depth readings 100 m (328 ft) too deep on the 200 ft survey line: each
/// would read past the 500 ft maximum depth and abort the mission; the CCS's wild-point gate
/// rejects all ten (held at the last good value, logged), the true depth stays on the line
/// and the survey completes.
#[test]
fn a_burst_of_depth_wild_points_is_rejected() {
    let (a, b) = (500.0, 510.0);
    let r = survey(vec![window(
        FaultTarget::Analog(Sensor::Depth),
        a,
        b,
        FaultKind::Offset(100.0),
    )]);
    completed(&r);
    assert_eq!(screened(&r, 1 << 2, a, b), 10);
    assert_eq!(
        screened(&r, 1 << 2, 0.0, f64::INFINITY),
        10,
        "no false rejection"
    );
    let dev = during(&r, "depth", a - 60.0, b + 120.0)
        .iter()
        .map(|d| (d - 200.0 * FT).abs())
        .fold(0.0, f64::max);
    println!("max depth deviation from 200 ft around the burst: {dev:.2} m");
    assert!(dev < 1.0, "{dev} m");
    // The depth error the autopilot saw stayed that of the held reading.
    let e = during(&r, "depth_error", a, b);
    assert!(e.iter().all(|e| e.abs() < 1.0), "{e:?}");
}

/// The compass silent for 20 s (inside the 30-cycle sensor timeout) on a survey line: the
/// heading is held, the rudder keeps the line, the mission completes. Silent for 40 s, the
/// CCS declares sensor loss and aborts.
#[test]
fn a_compass_dropout_is_held_and_a_long_one_aborts() {
    let (a, b) = (600.0, 620.0);
    let dropout = |b| {
        window(
            FaultTarget::Analog(Sensor::Heading),
            a,
            b,
            FaultKind::Dropout,
        )
    };
    let r = survey(vec![dropout(b)]);
    completed(&r);
    assert_eq!(screened(&r, 1 << 1, a, b), 20);
    let h = during(&r, "heading", a, b + 60.0);
    let c = during(&r, "heading_cmd", a, b + 60.0);
    let dev = h
        .iter()
        .zip(&c)
        .map(|(h, c)| {
            let d = (h - c).rem_euclid(std::f64::consts::TAU);
            d.min(std::f64::consts::TAU - d).to_degrees()
        })
        .fold(0.0, f64::max);
    println!("max heading deviation from the command during and after the dropout: {dev:.2} deg");
    assert!(dev < 5.0, "{dev} deg");
    let cross = during(&r, "cross_track", a, b + 60.0)
        .iter()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    println!("max cross-track during and after: {cross:.1} m");

    let r = survey(vec![dropout(a + 40.0)]);
    let s = &r.summary;
    assert_eq!(s.abort, Some(Breach::SensorLoss), "{s:?}");
    assert!(s.surfaced && !s.completed);
    let abort = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::Abort)
        .unwrap();
    assert_eq!(abort.t_s, a + 30.0, "the 31st silent cycle");
}

/// The receiver unavailable from before the first pop-up until after its 600 s timeout: the
/// pop-up times out (logged), the vehicle dives back and the survey completes on dead
/// reckoning, later pop-ups fixing again.
#[test]
fn a_missed_fix_times_the_popup_out_and_the_mission_continues() {
    let (a, b) = (900.0, 1700.0);
    let r = survey(vec![window(FaultTarget::Fixes, a, b, FaultKind::Dropout)]);
    completed(&r);
    let timeouts: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::PopupTimeout)
        .collect();
    assert_eq!(timeouts.len(), 1, "{timeouts:?}");
    let t = timeouts[0].t_s;
    assert!((a..b).contains(&t), "{t}");
    assert!(
        !r.events
            .iter()
            .any(|e| e.kind == EventKind::FixAccepted && (a..b).contains(&e.t_s)),
        "no fix while the receiver is out"
    );
    assert!(r.summary.fixes_accepted >= 1, "fixes after the window");
    // In the receiver's depth band during the pop-up (it would have fixed), back on the
    // 200 ft line afterwards.
    let d = during(&r, "depth", t - 300.0, t);
    assert!(d.iter().all(|d| *d < FixSpec::omega().max_depth_m), "{d:?}");
    let d = during(&r, "depth", t + 240.0, t + 300.0);
    assert!(
        d.iter().all(|d| (d - 200.0 * FT).abs() < 2.0),
        "{:?}",
        d.iter().map(|d| d / FT).collect::<Vec<_>>()
    );
}

/// The battery monitor feeds the CCS like the other channels: a scenario's dropout of the
/// `battery` sensor is held and logged by name, and the survey still completes.
#[test]
fn a_battery_monitor_dropout_is_screened_by_name() {
    let r = survey(vec![window(
        FaultTarget::Analog(Sensor::Battery),
        300.0,
        305.0,
        FaultKind::Dropout,
    )]);
    completed(&r);
    let held: Vec<&str> = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::SensorScreened && (300.0..305.0).contains(&e.t_s))
        .map(|e| e.detail.as_str())
        .collect();
    assert_eq!(held, vec!["held last good battery"; 5]);
    assert_eq!(screened(&r, Sensor::Battery.bit(), 0.0, 1e9), 5);
}

/// A battery monitor reading far low (a scenario's offset on `battery`) trips the battery
/// limit: the CCS acts on the monitor, not on truth (which stays near full).
#[test]
fn a_low_battery_reading_aborts_the_mission() {
    let r = survey(vec![window(
        FaultTarget::Analog(Sensor::Battery),
        400.0,
        1e6,
        FaultKind::Offset(-0.95),
    )]);
    assert_eq!(r.summary.abort, Some(Breach::Battery), "{:?}", r.summary);
    let soc = r.column("battery_soc").unwrap();
    assert!(soc.iter().all(|s| *s > 0.5), "truth stays high");
}

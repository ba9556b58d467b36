//! Software in the loop (issue 5): the flight CCS flying the 6-DOF UFSS vehicle through its
//! sensors and actuators (seed paper, Fig. 2; `ufss_sim::sil`).
use std::path::{Path, PathBuf};
use ufss_flight::ccs::Breach;
use ufss_sim::mission::load_mission;
use ufss_sim::sil::{run_mission, EventKind, SilOptions, SilRun};
use ufss_sim::vehicle::load_vehicle;
use ufss_sim::vehicle::sensors::FixSpec;

use ufss_flight::units::FT;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fly(mission: &Path, o: &SilOptions) -> SilRun {
    let m = load_mission(mission).unwrap();
    let v = load_vehicle("ufss").unwrap();
    run_mission(&m.table, &v, o).unwrap()
}

fn print(r: &SilRun) {
    println!("{:?}", r.summary);
    for e in r.events.iter().filter(|e| e.kind != EventKind::FixAccepted) {
        println!("{:8.1} {:?} {}", e.t_s, e.kind, e.detail);
    }
}

/// The shipped survey with the paper's sensors (12-bit A/D at 1 Hz, OMEGA, 1.5 nmi CEP):
/// every waypoint captured, the five-minute timed segment at 300 ft flown, pop-up fixes
/// accepted, no limit breached, the vehicle at the surface at the end.
#[test]
fn survey_flies_on_the_6dof_vehicle_with_omega() {
    let r = fly(&root().join("missions/survey.toml"), &SilOptions::default());
    print(&r);
    let s = &r.summary;
    assert_eq!((s.waypoints_captured, s.waypoints_total), (7, 7));
    assert_eq!(s.waypoints_passed, 0);
    assert!(s.completed && s.surfaced && s.abort.is_none(), "{s:?}");
    assert!(s.fixes_accepted >= 2, "{s:?}");
    // The timed segment commands 300 ft; the survey lines are at 200 ft.
    assert!(
        (295.0 * FT..315.0 * FT).contains(&s.max_depth_m),
        "max depth {} ft",
        s.max_depth_m / FT
    );
    let src = r.column("source").unwrap();
    assert_eq!(
        src.iter().filter(|c| **c == 2.0).count(),
        300,
        "timed cycles"
    );
    // Pop-ups and the end at the surface band of the receiver.
    let d = r.column("depth").unwrap();
    assert!(*d.last().unwrap() < 1.0);
    // Every cycle saw a fresh reading of every sensor.
    assert!(r.column("sensor_faults").unwrap().iter().all(|f| *f == 0.0));
    // One row per CCS cycle.
    let t = r.column("t").unwrap();
    assert!(t.windows(2).all(|w| (w[1] - w[0] - 1.0).abs() < 1e-6));
    assert_eq!(t.len(), r.rows.len());
}

/// A GPS receiver on the OMEGA antenna's depth band: the fixes pin the estimate, so the truth
/// ends at the recovery point and the final navigation error is tens of metres.
#[test]
fn survey_with_gps_ends_at_the_recovery_point() {
    let mut o = SilOptions::default();
    o.sensors.fixes = vec![FixSpec {
        max_depth_m: FixSpec::omega().max_depth_m,
        ..FixSpec::gps()
    }];
    o.current_ne = [0.06, 0.08];
    let r = fly(&root().join("missions/survey.toml"), &o);
    print(&r);
    let s = &r.summary;
    assert_eq!((s.waypoints_captured, s.waypoints_total), (7, 7));
    assert!(s.completed && s.surfaced && s.abort.is_none(), "{s:?}");
    // Completion inside the recovery point's 200 ft capture radius (truth), then the run on
    // at 4 kn while rising from 50 ft to the 10 ft band where the propeller stops.
    let c = s.completion_distance_to_recovery_m.unwrap();
    assert!(
        c < 200.0 * FT + 10.0,
        "completed {c:.0} m from the recovery point"
    );
    assert!(
        s.final_distance_to_recovery_m < 500.0,
        "ended {:.0} m from the recovery point",
        s.final_distance_to_recovery_m
    );
    assert!(s.final_position_error_m < 30.0, "{s:?}");
    // Dead-reckoning drift between fixes, with the current estimated: a few % of distance.
    let dr = s.dr_error_percent_max.unwrap();
    assert!(dr > 0.0 && dr < 10.0, "DR drift {dr} %");
    // The current estimate points the right way (0.1 m/s toward 053 deg).
    let [cn, ce] = s.current_estimate_ne;
    assert!(cn > 0.0 && ce > 0.0, "{cn} {ce}");
    assert_eq!(s.current_truth_ne, [0.06, 0.08]);
}

/// The heavy, slow vehicle sinks through max_depth: the CCS aborts (max-depth breach), and
/// the emptied tank and the elevators bring the vehicle to the surface.
#[test]
fn a_max_depth_breach_aborts_and_the_vehicle_surfaces() {
    let r = fly(
        &root().join("crates/ufss-sim/tests/data/sil_heavy_abort.toml"),
        &SilOptions::default(),
    );
    print(&r);
    let s = &r.summary;
    assert_eq!(s.abort, Some(Breach::MaxDepth));
    assert!(s.surfaced && !s.completed, "{s:?}");
    let abort = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::Abort)
        .unwrap();
    assert!(abort.t_s > 400.0);
    let t = r.column("t").unwrap();
    let d = r.column("depth").unwrap();
    let i = t.iter().position(|&x| x >= abort.t_s).unwrap();
    // The breach is on the measured depth (0.1 m noise): truth at the limit.
    assert!((d[i] - 250.0 * FT).abs() < 0.5, "{} m", d[i]);
    assert!(s.max_depth_m < 300.0 * FT, "{} ft", s.max_depth_m / FT);
    // After the breach: depth command 0, tank emptied, abort rpm.
    let dc = r.column("depth_cmd").unwrap();
    let bc = r.column("ballast_cmd").unwrap();
    let rpm = r.column("rpm_cmd").unwrap();
    assert!(dc[i..].iter().all(|v| *v == 0.0));
    assert!(bc[i..].iter().all(|v| *v == 0.0));
    assert!(rpm[i..].iter().all(|v| *v == 80.0));
    assert!(*d.last().unwrap() < 1.0);
}

#[test]
fn runs_repeat_with_the_seed_and_differ_across_seeds() {
    let p = root().join("crates/ufss-sim/tests/data/sil_heavy_abort.toml");
    let o = SilOptions {
        duration_limit_s: Some(300.0),
        ..SilOptions::default()
    };
    let a = fly(&p, &o);
    let b = fly(&p, &o);
    let c = fly(
        &p,
        &SilOptions {
            seed: 1,
            ..o.clone()
        },
    );
    let same = |x: &SilRun, y: &SilRun| {
        x.rows.len() == y.rows.len()
            && x.rows
                .iter()
                .zip(&y.rows)
                .all(|(p, q)| p.iter().zip(q).all(|(u, v)| u.to_bits() == v.to_bits()))
    };
    assert!(same(&a, &b));
    assert_eq!((&a.events, &a.summary), (&b.events, &b.summary));
    assert!(!same(&a, &c));
    assert_eq!(a.rows.len(), 301);
}

#[test]
fn bad_options_are_refused() {
    let m = load_mission(&root().join("missions/survey.toml")).unwrap();
    let v = load_vehicle("ufss").unwrap();
    for o in [
        SilOptions {
            ccs_dt_s: 0.25,
            step_s: 0.1,
            ..SilOptions::default()
        },
        SilOptions {
            step_s: 0.0,
            ..SilOptions::default()
        },
        SilOptions {
            duration_limit_s: Some(f64::NAN),
            ..SilOptions::default()
        },
    ] {
        assert!(run_mission(&m.table, &v, &o).is_err(), "{o:?}");
    }
}

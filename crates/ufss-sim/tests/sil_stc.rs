//! The Phase II regulator flying the shipped survey on the 6-DOF UFSS in the CCS (issue 10,
//! item 9; docs/phase2.md, "In the CCS", "The heading loop"): the LQG law on the
//! vehicle-derived depth model and on the heading model, both loops at once.
use std::path::{Path, PathBuf};
use ufss_sim::ident::ModelSpec;
use ufss_sim::mission::load_mission;
use ufss_sim::schedule::controller::Controller;
use ufss_sim::sil::controller::{ControllerChoice, Loops, StcFiles};
use ufss_sim::sil::{run_mission, EventKind, SilOptions, SilRun};
use ufss_sim::vehicle::load_vehicle;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn loop_files(model: &str, controller: &str) -> StcFiles {
    StcFiles {
        model: ModelSpec::from_file(&root().join(format!("models/{model}.toml"))).unwrap(),
        controller: Controller::from_file(&root().join(format!("controllers/{controller}.toml")))
            .unwrap(),
        design_model: None,
        schedule: None,
    }
}

/// Both loops on their shipped files.
fn files() -> Loops {
    Loops {
        depth: Some(loop_files("ufss_depth_vehicle", "ufss_depth_vehicle")),
        heading: Some(loop_files("ufss_heading", "ufss_heading")),
    }
}

/// Heading error statistics over the cycles where `modes` flew the heading loop (the
/// `stc_heading_mode` codes; 0 is Phase I): (cycles, RMS deg, rudder RMS deg).
fn heading_error(r: &SilRun, mode_col: &str, flown: &[f64]) -> (usize, f64, f64) {
    let mode = r.column(mode_col).unwrap();
    let err = r.column("heading_error").unwrap();
    let rud = r.column("rudder_cmd").unwrap();
    let sel: Vec<usize> = (0..mode.len())
        .filter(|&i| flown.contains(&mode[i]))
        .collect();
    let rms = |v: &[f64]| {
        (sel.iter().map(|&i| v[i] * v[i]).sum::<f64>() / sel.len().max(1) as f64)
            .sqrt()
            .to_degrees()
    };
    (sel.len(), rms(&err), rms(&rud))
}

fn survey(controller: ControllerChoice) -> SilRun {
    let m = load_mission(&root().join("missions/survey.toml")).unwrap();
    let v = load_vehicle("ufss").unwrap();
    let o = SilOptions {
        controller,
        ..SilOptions::default()
    };
    run_mission(&m.table, &v, &o).unwrap()
}

/// Depth error statistics in depth-keeping flight under the LQG (modes 1 to 3: fixed,
/// adapting, held; its reference at the command, not on its way through a depth change):
/// (cycles, RMS m).
fn lqg_depth_error(r: &SilRun) -> (usize, f64) {
    let mode = r.column("stc_mode").unwrap();
    let err = r.column("depth_error").unwrap();
    let reference = r.column("stc_reference").unwrap();
    let command = r.column("depth_cmd").unwrap();
    let e: Vec<f64> = (0..mode.len())
        .filter(|&i| (1.0..=3.0).contains(&mode[i]) && reference[i] == command[i])
        .map(|i| err[i])
        .collect();
    let rms = (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt();
    (e.len(), rms)
}

#[test]
fn lqg_flies_the_survey_to_completion() {
    let r = survey(ControllerChoice::Lqg(files()));
    println!("{:?}", r.summary);
    for e in r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::ControllerMode)
    {
        println!("{:8.0} {}", e.t_s, e.detail);
    }
    assert!(r.summary.completed, "{:?}", r.summary);
    assert!(r.summary.surfaced);
    assert_eq!(r.summary.abort, None);
    assert_eq!(r.summary.waypoints_captured, r.summary.waypoints_total);
    let (n, rms) = lqg_depth_error(&r);
    println!("LQG cycles {n}, depth error RMS {rms:.3} m");
    // Most of the survey is depth-keeping, flown by the LQG.
    assert!(
        n as f64 > 0.5 * r.rows.len() as f64,
        "{n} of {}",
        r.rows.len()
    );
    assert!(rms < 1.0, "depth error RMS {rms} m under the LQG");
    let (nh, hrms, rudder) = heading_error(&r, "stc_heading_mode", &[1.0]);
    println!(
        "heading LQG cycles {nh}, heading error RMS {hrms:.3} deg, rudder RMS {rudder:.3} deg"
    );
    // Most of the survey keeps a heading between turns, flown by the LQG.
    assert!(
        nh as f64 > 0.5 * r.rows.len() as f64,
        "{nh} of {}",
        r.rows.len()
    );
    assert!(hrms < 2.0, "heading error RMS {hrms} deg under the LQG");
    // Hand-overs are logged.
    assert!(r.events.iter().any(|e| e.kind == EventKind::ControllerMode));
    assert!(r.phase2);
}

#[test]
fn classical_runs_carry_no_phase2_columns_or_events() {
    let r = survey(ControllerChoice::Classical);
    assert!(!r.phase2);
    assert!(!r.events.iter().any(|e| e.kind == EventKind::ControllerMode));
    let i = ufss_sim::sil::COLUMNS
        .iter()
        .position(|c| c.0 == "stc_mode")
        .unwrap();
    assert!(!r.includes(i));
    assert!(r.includes(0));
}

fn report(r: &SilRun) {
    println!("{:?}", r.summary);
    let mode = r.column("stc_mode").unwrap();
    let reason = r.column("stc_reason").unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for (m, why) in mode.iter().zip(&reason) {
        *counts.entry((*m as i64, *why as i64)).or_insert(0) += 1;
    }
    println!("(mode, reason): cycles {counts:?}");
    let n = r.rows.len() - 1;
    for c in [
        "stc_est_0",
        "stc_est_1",
        "stc_est_2",
        "stc_sigma_0",
        "stc_sigma_1",
        "stc_sigma_2",
        "stc_nis",
        "stc_rejected",
        "stc_unsafe",
    ] {
        let v = r.column(c).unwrap();
        let last = v.iter().rev().find(|x| x.is_finite()).copied();
        println!("{c}: last finite {last:?} (row {n}: {})", v[n]);
    }
}

#[test]
fn adaptive_flies_the_survey_to_completion_with_no_unsafe_gains() {
    adaptive_run(ControllerChoice::Adaptive(files()));
}

#[test]
fn adaptive_online_flies_the_survey_to_completion_with_no_unsafe_gains() {
    adaptive_run(ControllerChoice::AdaptiveOnline(files()));
}

#[test]
fn a_loop_left_out_stays_on_phase1() {
    let depth_only = Loops {
        heading: None,
        ..files()
    };
    let r = survey(ControllerChoice::Lqg(depth_only));
    assert!(r.summary.completed);
    assert!(r
        .column("stc_heading_mode")
        .unwrap()
        .iter()
        .all(|m| *m == 0.0));
    assert!(r.column("stc_mode").unwrap().contains(&1.0));
    let heading_only = Loops {
        depth: None,
        ..files()
    };
    let r = survey(ControllerChoice::Lqg(heading_only));
    assert!(r.summary.completed);
    assert!(r.column("stc_mode").unwrap().iter().all(|m| *m == 0.0));
    assert!(r.column("stc_heading_mode").unwrap().contains(&1.0));
    // Each loop's mode changes are events naming the loop.
    let events: Vec<&str> = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::ControllerMode)
        .map(|e| e.detail.as_str())
        .collect();
    assert!(!events.is_empty() && events.iter().all(|d| d.starts_with("heading loop: ")));
}

fn adaptive_run(choice: ControllerChoice) {
    let r = survey(choice);
    report(&r);
    for e in r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::ControllerMode)
        .take(40)
    {
        println!("{:8.0} {}", e.t_s, e.detail);
    }
    assert!(r.summary.completed, "{:?}", r.summary);
    assert_eq!(r.summary.abort, None);
    assert_eq!(r.summary.waypoints_captured, r.summary.waypoints_total);
    for c in ["stc_unsafe", "stc_heading_unsafe"] {
        let unsafe_count = r.column(c).unwrap();
        assert_eq!(unsafe_count.iter().cloned().fold(0.0, f64::max), 0.0, "{c}");
    }
    let (nh, hrms, rudder) = heading_error(&r, "stc_heading_mode", &[1.0, 2.0, 3.0]);
    println!(
        "heading LQG cycles {nh}, heading error RMS {hrms:.3} deg, rudder RMS {rudder:.3} deg"
    );
    assert!(nh > 0);
    let (n, rms) = lqg_depth_error(&r);
    println!("LQG cycles {n}, depth error RMS {rms:.3} m");
    assert!(n > 0);
}

/// Prints the adaptive run's parameter history every 100 s (a diagnostic, `--ignored`).
#[test]
#[ignore]
fn adaptive_history() {
    let r = survey(ControllerChoice::Adaptive(files()));
    let cols = [
        "t",
        "stc_mode",
        "stc_reason",
        "stc_est_0",
        "stc_est_1",
        "stc_est_2",
        "stc_sigma_0",
        "stc_sigma_1",
        "stc_sigma_2",
        "stc_nis",
        "stc_rejected",
        "stc_excitation",
        "depth_error",
        "pitch",
        "elevator_cmd",
    ];
    let v: Vec<Vec<f64>> = cols.iter().map(|c| r.column(c).unwrap()).collect();
    println!("{cols:?}");
    for i in (0..r.rows.len()).step_by(50) {
        let row: Vec<String> = v.iter().map(|c| format!("{:.4}", c[i])).collect();
        println!("{}", row.join(" "));
    }
}

#[path = "../../ufss-flight/tests/common/heading_model.rs"]
mod heading_model;

/// The flight tests' copy of the heading model and grid is the shipped files'.
#[test]
fn the_flight_tests_heading_constants_are_the_files() {
    let m = ModelSpec::from_file(&root().join("models/ufss_heading.toml")).unwrap();
    for i in 0..3 {
        assert_eq!(m.a[i], heading_model::A[i].to_vec());
        assert_eq!(m.b[i][0], heading_model::B[i][0]);
    }
    for i in 0..2 {
        assert_eq!(m.h[i], heading_model::H[i].to_vec());
        assert_eq!(m.outputs[i], heading_model::OUTPUTS[i]);
        assert_eq!(m.output_units[i], heading_model::UNITS[i]);
        assert_eq!(m.measurement_sigma[i], heading_model::SIGMA_Z[i]);
        assert_eq!(m.process_noise[i], (i, heading_model::SIGMA_W[i]));
    }
    let c = Controller::from_file(&root().join("controllers/ufss_heading.toml")).unwrap();
    let r = c.resolve(&m).unwrap();
    for (axis, (name, lo, hi, n)) in r.axes.iter().zip(heading_model::SCHEDULE_AXES) {
        assert_eq!(axis.0, name);
        assert_eq!(axis.2.len(), n);
        assert!((axis.2[0] - lo).abs() < 1e-12 && (axis.2[n - 1] - hi).abs() < 1e-12);
    }
}

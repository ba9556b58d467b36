//! The Phase II regulator flying the shipped survey on the 6-DOF UFSS in the CCS (issue 10,
//! item 9; docs/phase2.md, "In the CCS", "The heading loop"): the LQG law on the
//! vehicle-derived depth model and on the heading model, both loops at once.
use std::path::{Path, PathBuf};
use ufss_flight::units;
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

/// The study mission (`missions/adapt_study.toml`: 100 ft, then 150 ft at 900 s, back to
/// 100 ft at 1200 s) flown by the depth LQG of `depth` with the shipped heading loop, up to
/// `until_s` (s of mission time).
fn study(depth: Controller, until_s: f64) -> SilRun {
    let m = load_mission(&root().join("missions/adapt_study.toml")).unwrap();
    let v = load_vehicle("ufss").unwrap();
    let mut loops = files();
    if let Some(d) = loops.depth.as_mut() {
        d.controller = depth;
    }
    let o = SilOptions {
        controller: ControllerChoice::Lqg(loops),
        duration_limit_s: Some(until_s),
        ..SilOptions::default()
    };
    run_mission(&m.table, &v, &o).unwrap()
}

/// The shipped depth controller's text, and that text without its `[reference]` table.
fn depth_controller_texts() -> (String, String) {
    let path = root().join("controllers/ufss_depth_vehicle.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let mut inside = false;
    let mut without = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with('[') {
            inside = line.trim() == "[reference]";
        }
        if !inside {
            without.push_str(line);
            without.push('\n');
        }
    }
    assert_ne!(text, without);
    (text, without)
}

/// Rows `[first, end)` of the first step from `from_ft` to `to_ft`: from the first row
/// commanding `to_ft` after one commanding `from_ft` to the first commanding another depth
/// (or the end of the run).
fn the_step(r: &SilRun, from_ft: f64, to_ft: f64) -> (usize, usize) {
    let command = r.column("depth_cmd").unwrap();
    let (from, to) = (from_ft * units::FT, to_ft * units::FT);
    let first = (1..command.len())
        .find(|&i| command[i] == to && command[i - 1] == from)
        .unwrap();
    let end = (first..command.len())
        .find(|&i| command[i] != to)
        .unwrap_or(command.len());
    (first, end)
}

/// What a depth step under the LQG's moving reference measured.
#[derive(Debug)]
struct StepFlown {
    /// From the step's first row until the true depth is within 1 ft of the command for the
    /// rest of the step (s).
    arrival_s: f64,
    /// The largest true depth beyond the command in the step's direction (m; 0 if none).
    overshoot_m: f64,
    /// The reference's largest move in one cycle, and that over the true speed times
    /// sin(10 deg) (the dive angle's depth rate) in that cycle.
    largest_move_m: f64,
    largest_move_ratio: f64,
    /// The largest distance of the true depth from the moving reference (m).
    largest_gap_m: f64,
    /// The cycles the reference moved.
    moving: usize,
}

/// The step from `from_ft` to `to_ft` of `r` (flown by the depth LQG with the shipped
/// `[reference]`: dive_angle_deg = 10): the LQG flies all of it; the reference moves
/// monotonically from the old command to the new one at no more than the dive angle's depth
/// rate at the speed the CCS reads (the true speed plus the speed log's noise, sigma 0.02 m/s:
/// 5 sigma allowed), then rests at the command; the integral is held, unchanged, every cycle
/// the reference moves.
fn step_flown_on_the_reference(r: &SilRun, from_ft: f64, to_ft: f64) -> StepFlown {
    let (first, end) = the_step(r, from_ft, to_ft);
    let (from, to) = (from_ft * units::FT, to_ft * units::FT);
    let sign = (to - from).signum();
    let col = |c: &str| r.column(c).unwrap();
    let (t, mode, reference, depth, speed) = (
        col("t"),
        col("stc_mode"),
        col("stc_reference"),
        col("depth"),
        col("speed"),
    );
    let (integral, held) = (col("stc_integral"), col("stc_integral_held"));
    let sine = 10f64.to_radians().sin();
    assert_eq!(
        reference[first - 1],
        from,
        "the reference rests at {from_ft} ft"
    );
    let mut flown = StepFlown {
        arrival_s: f64::NAN,
        overshoot_m: 0.0,
        largest_move_m: 0.0,
        largest_move_ratio: 0.0,
        largest_gap_m: 0.0,
        moving: 0,
    };
    for i in first..end {
        assert_eq!(mode[i], 1.0, "t = {} s: the LQG flies the step", t[i]);
        let step = (reference[i] - reference[i - 1]) * sign;
        let most = (speed[i] + 5.0 * 0.02) * sine * (t[i] - t[i - 1]);
        assert!(
            (0.0..=most).contains(&step),
            "t = {} s: the reference moved {step} m (at most {most} m, toward {to_ft} ft)",
            t[i]
        );
        if step > flown.largest_move_m {
            flown.largest_move_m = step;
            flown.largest_move_ratio = step / (speed[i] * sine * (t[i] - t[i - 1]));
        }
        if reference[i] != to {
            flown.moving += 1;
            assert_eq!(held[i], 1.0, "t = {} s: the integral is held", t[i]);
            assert_eq!(integral[i], integral[i - 1], "t = {} s", t[i]);
            flown.largest_gap_m = flown.largest_gap_m.max((reference[i] - depth[i]).abs());
        }
        flown.overshoot_m = flown.overshoot_m.max((depth[i] - to) * sign);
    }
    assert_eq!(reference[end - 1], to, "the reference reaches {to_ft} ft");
    let settled = (first..end)
        .rev()
        .find(|&i| (depth[i] - to).abs() > units::FT)
        .map_or(first, |i| i + 1);
    assert!(
        settled < end,
        "the vehicle is within 1 ft of {to_ft} ft at the step's end"
    );
    flown.arrival_s = t[settled] - t[first];
    flown
}

/// The LQG flies the study mission's 50 ft depth steps on its moving reference (the shipped
/// `[reference]`: dive angle 10 deg, acceleration time 20 s): it stays engaged through each
/// step, the reference moves monotonically at the dive's depth rate at the measured speed, the
/// integral is held meanwhile, the vehicle arrives within 1 ft with a small overshoot, and no
/// safety limit is breached (docs/phase2.md, "Depth changes under the LQG").
#[test]
fn the_lqg_flies_the_study_s_depth_steps_on_its_reference() {
    let (text, _) = depth_controller_texts();
    let c = Controller::from_str_named(&text, "ufss_depth_vehicle.toml").unwrap();
    let r = study(c, 1500.0);
    assert_eq!(r.summary.abort, None, "{:?}", r.summary);
    assert!(!r.events.iter().any(|e| e.kind == EventKind::Abort));
    for (from_ft, to_ft) in [(100.0, 150.0), (150.0, 100.0)] {
        let f = step_flown_on_the_reference(&r, from_ft, to_ft);
        println!("{from_ft} -> {to_ft} ft: {f:?}");
        // The reference runs at the dive's rate, not slower (the true speed, not the read one,
        // is the ratio's denominator: within the speed log's noise of 1).
        assert!(f.largest_move_ratio > 0.95, "{f:?}");
        // The profile's own time: 50 ft at the dive's rate at the slowest speed of the study
        // (2.4 m/s), plus the acceleration time (20 s) to reach and leave that rate; the
        // vehicle, lagging behind the reference by its tracking error, settles within one
        // more acceleration time.
        let profile_s = 50.0 * units::FT / (2.4 * 10f64.to_radians().sin()) + 20.0;
        assert!(
            f.arrival_s < profile_s + 20.0,
            "{f:?}: profile {profile_s} s"
        );
        // The vehicle stays within the capture band (12.5 ft) of the moving reference: the
        // deviation the gains see is never limited, the linear design flies the whole step.
        assert!(f.largest_gap_m < 12.5 * units::FT, "{f:?}");
        // Measured: 1.45 ft (2.9 %) diving, 2.97 ft (5.9 %) climbing, where the vehicle runs
        // ahead of the reference near its end. The bound, 4 ft (8 % of the step), is below
        // what the study's fixed LQG (up to 11 %) and the classical autopilot (up to 19 %)
        // overshot on the steps Phase I flew (docs/adapt-study.md).
        assert!(f.overshoot_m < 4.0 * units::FT, "{f:?}");
    }
}

/// Without `[reference]` the depth LQG flies only within the capture band: the 100 -> 150 ft
/// step goes to Phase I (stc_reason 2, outside the capture band; no reference logged) and the
/// LQG takes the loop back near the new depth, as before the reference existed.
#[test]
fn without_a_reference_the_step_is_phase1_s() {
    let (_, without) = depth_controller_texts();
    let c = Controller::from_str_named(&without, "no_reference.toml").unwrap();
    let r = study(c, 1200.0);
    assert_eq!(r.summary.abort, None, "{:?}", r.summary);
    let (first, end) = the_step(&r, 100.0, 150.0);
    let col = |c: &str| r.column(c).unwrap();
    let (t, mode, reason, reference, depth) = (
        col("t"),
        col("stc_mode"),
        col("stc_reason"),
        col("stc_reference"),
        col("depth"),
    );
    assert_eq!(mode[first - 1], 1.0, "the LQG keeps 100 ft");
    assert_eq!(
        (mode[first], reason[first]),
        (0.0, 2.0),
        "Phase I takes the step"
    );
    let back = (first..end).find(|&i| mode[i] == 1.0).unwrap();
    assert!((first..back).all(|i| mode[i] == 0.0 && reason[i] == 2.0 && reference[i].is_nan()));
    assert!((back..end).all(|i| mode[i] == 1.0 && reference[i] == 150.0 * units::FT));
    let to = 150.0 * units::FT;
    let settled = (first..end)
        .rev()
        .find(|&i| (depth[i] - to).abs() > units::FT)
        .map_or(first, |i| i + 1);
    let overshoot = (first..end).map(|i| depth[i] - to).fold(0.0, f64::max);
    println!(
        "Phase I until {} s after the step (at {:.2} m of {to:.2} m), within 1 ft after {} s, \
         overshoot {overshoot:.3} m",
        t[back] - t[first],
        depth[back],
        t[settled] - t[first]
    );
}

/// A `rate_ft_s` reference reaches the flight law in SI: with `rate_ft_s = 1.0` in place of
/// the dive angle the reference moves at most 1 ft (0.3048 m) a cycle, reaches exactly that
/// rate, and the LQG still flies the whole 100 -> 150 ft step.
#[test]
fn a_rate_reference_moves_at_its_rate_in_si() {
    let (text, _) = depth_controller_texts();
    let rated = text.replace("dive_angle_deg = 10.0", "rate_ft_s = 1.0");
    assert_ne!(rated, text);
    let c = Controller::from_str_named(&rated, "rated.toml").unwrap();
    let r = study(c, 1200.0);
    assert_eq!(r.summary.abort, None, "{:?}", r.summary);
    let (first, end) = the_step(&r, 100.0, 150.0);
    let (mode, reference) = (
        r.column("stc_mode").unwrap(),
        r.column("stc_reference").unwrap(),
    );
    assert!((first..end).all(|i| mode[i] == 1.0));
    let moves: Vec<f64> = (first..end)
        .map(|i| reference[i] - reference[i - 1])
        .collect();
    assert!(
        moves.iter().all(|m| (0.0..=units::FT + 1e-12).contains(m)),
        "{moves:?}"
    );
    let fastest = moves.iter().cloned().fold(0.0, f64::max);
    assert!((fastest - units::FT).abs() < 1e-9, "{fastest}");
    assert_eq!(reference[end - 1], 150.0 * units::FT);
}

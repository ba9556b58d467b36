//! The CCS flown in f32 through the SIL (issue 10, item 15; docs/phase2.md, "The f32 flight
//! computer"): the configuration validated in f64, cast to f32 and validated again, the
//! sensor frame rounded to f32 at the CCS's input, commands and telemetry widened at its
//! output. The shipped survey flies to completion in f32 with every depth law; the classical
//! f32 run stays within one A/D step of the f64 run (the tolerance's derivation is at
//! `f32_classical_stays_within_one_ad_step_of_f64`); a word the SIL does not fly is refused
//! by name.
use std::path::{Path, PathBuf};
use ufss_flight::ccs::Sensor;
use ufss_sim::ident::ModelSpec;
use ufss_sim::mission::load_mission;
use ufss_sim::schedule::controller::Controller;
use ufss_sim::sil::controller::{ControllerChoice, Loops, StcFiles};
use ufss_sim::sil::{run_mission, SilOptions, SilRun, Word};
use ufss_sim::vehicle::load_vehicle;
use ufss_sim::vehicle::sensors::SensorConfig;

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

/// Both loops (depth and heading) on their shipped files.
fn files() -> Loops {
    Loops {
        depth: Some(loop_files("ufss_depth_vehicle", "ufss_depth_vehicle")),
        heading: Some(loop_files("ufss_heading", "ufss_heading")),
    }
}

/// Each loop's Phase II law had its fin in some cycle, and no unsafe gain was applied.
fn both_loops_flew(r: &SilRun, adaptive: bool) {
    for (mode, unsafe_col) in [
        ("stc_mode", "stc_unsafe"),
        ("stc_heading_mode", "stc_heading_unsafe"),
    ] {
        let m = r.column(mode).unwrap();
        assert!(
            m.iter().any(|&v| v != 0.0),
            "{mode}: the Phase II law never flew"
        );
        if adaptive {
            assert_eq!(
                r.column(unsafe_col).unwrap().last(),
                Some(&0.0),
                "{unsafe_col}"
            );
        }
    }
}

fn survey(controller: ControllerChoice, word: Word) -> SilRun {
    let m = load_mission(&root().join("missions/survey.toml")).unwrap();
    let v = load_vehicle("ufss").unwrap();
    let o = SilOptions {
        controller,
        word,
        ..SilOptions::default()
    };
    run_mission(&m.table, &v, &o).unwrap()
}

fn flies_to_completion(controller: ControllerChoice) -> SilRun {
    let name = controller.name();
    let r = survey(controller, Word::F32);
    println!("{name}: {:?}", r.summary);
    assert_eq!(r.word, Word::F32);
    let s = &r.summary;
    assert!(
        s.completed && s.surfaced && s.abort.is_none(),
        "{name}: {s:?}"
    );
    assert_eq!(s.waypoints_captured, s.waypoints_total, "{name}");
    r
}

#[test]
fn classical_flies_the_survey_in_f32() {
    flies_to_completion(ControllerChoice::Classical);
}

#[test]
fn lqg_flies_the_survey_in_f32() {
    let r = flies_to_completion(ControllerChoice::Lqg(files()));
    let mode = r.column("stc_mode").unwrap();
    assert!(mode.contains(&1.0), "the LQG flew");
    both_loops_flew(&r, false);
}

#[test]
fn adaptive_flies_the_survey_in_f32() {
    let r = flies_to_completion(ControllerChoice::Adaptive(files()));
    both_loops_flew(&r, true);
}

#[test]
fn adaptive_online_flies_the_survey_in_f32() {
    let r = flies_to_completion(ControllerChoice::AdaptiveOnline(files()));
    both_loops_flew(&r, true);
}

/// One A/D step of the sensor measuring `quantity` in the paper's suite (SI).
fn ad_step(quantity: Sensor) -> f64 {
    let suite = SensorConfig::ufss();
    let a = suite
        .analog
        .iter()
        .find(|a| a.quantity == quantity)
        .unwrap();
    (a.range.1 - a.range.0) / ((1u64 << a.bits) - 1) as f64
}

/// The tolerance: one A/D step of the depth gauge (0.149 m) and of the compass (0.088 deg).
///
/// Derivation. The world is f64 in both runs and draws the same noise (same seed, same draws
/// per cycle), so the two runs differ only through the CCS. The f32 CCS rounds each reading
/// by at most half an f32 ulp (2^-24 relative: 4e-6 m at 90 m, 2e-7 rad at 3 rad) and each
/// command by a few ulp; the resulting truth differences are some 1e-6 of an A/D step, far
/// too small to grow by themselves in the stable closed loop (the depth loop has integral
/// action, the heading loop is proportional-derivative; both return a perturbed state). The
/// only way a larger difference enters is a reading that falls in the neighbouring A/D code
/// in one run and not the other (the truth within 1e-6 of a step from a code boundary): a
/// one-cycle measurement difference of one step. The loops respond to a one-cycle error of
/// one step by less than one step in true depth and heading (an error held for one 1 s cycle
/// moves the fins for that cycle only; the vehicle's depth and heading integrate that over
/// their time constants of tens of seconds), and such flips are of random sign, so they do
/// not accumulate. So the f32 run stays within one A/D step of the f64 run: what the flight
/// computer's own sensors cannot resolve. (Measured: 0.010 m and 0.016 deg.) The events are
/// the same kinds, indices and cycles: a difference below one step cannot move a waypoint
/// capture, a fix's acceptance or a mode change by a cycle unless it falls on a boundary,
/// which this mission does not (checked here).
#[test]
fn f32_classical_stays_within_one_ad_step_of_f64() {
    let a = survey(ControllerChoice::Classical, Word::F64);
    let b = survey(ControllerChoice::Classical, Word::F32);
    assert_eq!(a.rows.len(), b.rows.len());
    let (za, zb) = (a.column("depth").unwrap(), b.column("depth").unwrap());
    let (pa, pb) = (a.column("heading").unwrap(), b.column("heading").unwrap());
    let dz = za
        .iter()
        .zip(&zb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let wrap = |d: f64| {
        (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    let dpsi = pa
        .iter()
        .zip(&pb)
        .map(|(x, y)| wrap(x - y).abs())
        .fold(0.0, f64::max);
    println!(
        "max |depth f32 - f64| {dz:.3e} m (step {:.3} m), max |heading| {:.3e} deg (step {:.3} deg)",
        ad_step(Sensor::Depth),
        dpsi.to_degrees(),
        ad_step(Sensor::Heading).to_degrees()
    );
    assert!(dz > 0.0, "the f32 run is a different computation");
    assert!(dz < ad_step(Sensor::Depth), "{dz} m");
    assert!(dpsi < ad_step(Sensor::Heading), "{dpsi} rad");
    let key = |r: &SilRun| -> Vec<_> {
        r.events
            .iter()
            .map(|e| (e.kind, e.index, e.t_s.floor()))
            .collect()
    };
    assert_eq!(key(&a), key(&b));
}

#[test]
fn a_word_the_sil_does_not_fly_is_refused_by_name() {
    for w in ["f16", "bf16", "F32", "f128", ""] {
        let e = Word::parse(w).unwrap_err();
        assert_eq!(
            e,
            format!("word {w:?}: the SIL flies the CCS in f64 or f32")
        );
    }
    assert_eq!(Word::parse("f32"), Ok(Word::F32));
    assert_eq!(Word::parse("f64"), Ok(Word::F64));
}

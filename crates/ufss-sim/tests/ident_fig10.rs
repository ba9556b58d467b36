//! Fig. 10 of the seed paper and the identification claims of issue 3, on simulated data.

use ufss_sim::ident::scenarios::{consistency_study, wild_point_study, wordlength_study};
use ufss_sim::ident::{fig10, Fig10Options, ModelSpec};

fn depth_model() -> ModelSpec {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/ufss_depth.toml");
    ModelSpec::from_file(std::path::Path::new(path)).unwrap()
}

#[test]
fn fig10_two_parameters_converge_by_300_s() {
    let spec = depth_model();
    for seed in [10, 11, 12] {
        let r = fig10(
            &spec,
            &Fig10Options {
                seed,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.truth, vec![-8.043377, -0.319678]);
        let t = r.convergence_s.expect("converged");
        assert!(t <= 300.0, "seed {seed}: converged at {t} s");
        for (e, s) in r.final_relative_error.iter().zip(&r.final_error_sigmas) {
            assert!(e.abs() < 0.1 && s.abs() < 3.0, "seed {seed}: {e} {s}");
        }
        // history starts at zero-ish and sigma shrinks
        assert!(r.run.history.sigma[0][0] > 5.0 * r.run.sigma[0]);
    }
}

#[test]
fn fig10_three_parameters() {
    let spec = depth_model();
    let r = fig10(
        &spec,
        &Fig10Options {
            parameters: vec!["A12".into(), "A13".into(), "B11".into()],
            duration_s: 900.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.truth, vec![-8.043377, -0.319678, 2.534855]);
    for (e, s) in r.final_relative_error.iter().zip(&r.final_error_sigmas) {
        assert!(e.abs() < 0.1 && s.abs() < 3.0, "{e} {s}");
    }
}

#[test]
fn wild_points_are_rejected_by_the_batch_filter() {
    let spec = depth_model();
    let names = vec!["A12".to_string(), "A13".to_string()];
    let runs = wild_point_study(&spec, &names, 0..3, 600.0, 0.02, 20.0, "depth").unwrap();
    for (seed, n_wild, r) in runs {
        assert!(n_wild > 3, "seed {seed}: {n_wild} wild points");
        let batch = &r[0];
        assert!(
            batch.rejected as usize >= n_wild,
            "seed {seed}: rejected {}",
            batch.rejected
        );
        assert!(
            batch.relative_error.iter().all(|e| e.abs() < 0.1),
            "{:?}",
            batch
        );
    }
}

#[test]
fn short_wordlength_and_consistency_runs() {
    let spec = depth_model();
    let names = vec!["A12".to_string(), "A13".to_string()];
    let w = wordlength_study(&spec, &names, 900.0, 3, None).unwrap();
    let (f64r, f32r) = (&w[0], &w[1]);
    for i in 0..2 {
        let rel = (f32r.estimate[i] - f64r.estimate[i]).abs() / f64r.estimate[i].abs();
        assert!(rel < 0.01, "U-D f32 vs f64: {rel}");
    }
    let c = consistency_study(
        &spec,
        &names,
        0..12,
        600.0,
        false,
        Some(f64::INFINITY),
        Some(50),
    )
    .unwrap();
    let mean = c.nees.iter().sum::<f64>() / c.nees.len() as f64;
    // chi-square with 2 degrees of freedom, 12 runs: the mean is within (0.5, 4) with
    // probability > 0.999 for a consistent filter
    assert!(mean > 0.5 && mean < 4.0, "NEES mean {mean}");
}

#[test]
fn fig10_on_the_vehicle_derived_model() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/ufss_depth_vehicle.toml"
    );
    let spec = ModelSpec::from_file(std::path::Path::new(path)).unwrap();
    let r = fig10(
        &spec,
        &Fig10Options {
            amplitude: 0.5,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.truth, vec![-0.822072, -0.0326127]);
    assert!(r.convergence_s.expect("converged") <= 300.0);
    for e in &r.final_relative_error {
        assert!(e.abs() < 0.1);
    }
}

#[test]
fn fig10_too_short_is_an_error_not_a_panic() {
    let spec = depth_model();
    for duration_s in [0.0, 1e-3] {
        let e = fig10(
            &spec,
            &Fig10Options {
                duration_s,
                ..Default::default()
            },
        )
        .expect_err("no data");
        assert!(e.starts_with("duration_s"), "{e}");
    }
}

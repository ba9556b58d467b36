//! Identification from CSV logs: round trip, units, gaps, and refusal of bad input.

use std::path::PathBuf;
use ufss_sim::ident::scenarios::{scenario_model, sim_log};
use ufss_sim::ident::{
    identify, parse_csv, read_csv, simulate, write_csv, ModelSpec, RunOptions, SimOptions,
};

fn depth_model() -> ModelSpec {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/ufss_depth.toml");
    ModelSpec::from_file(std::path::Path::new(path)).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ufss-ident-csv-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn csv_round_trip_identifies_and_fits() {
    let spec = depth_model();
    let data = simulate(
        &spec,
        &SimOptions {
            duration_s: 900.0,
            seed: 4,
            ..Default::default()
        },
    )
    .unwrap();
    let path = tmp("log.csv");
    write_csv(&path, &spec, &data.t, &data.u, &data.z).unwrap();
    let head = std::fs::read_to_string(&path).unwrap();
    assert!(head.starts_with("t_s,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps\n"));
    let (model, truth) = scenario_model(&spec, &["A12".into(), "A13".into()]).unwrap();
    let log = read_csv(&path, &model).unwrap();
    assert_eq!(log.t.len(), 900);
    let r = identify(&model, &log, &RunOptions::for_model(&model)).unwrap();
    assert_eq!(r.rows_used, 720);
    assert_eq!(r.rows_holdout, 180);
    for (e, t) in r.estimate.iter().zip(&truth) {
        assert!((e - t).abs() < 0.1 * t.abs());
    }
    // The same numbers from the in-memory log (CSV text round trip is exact to print precision)
    let direct = identify(
        &model,
        &sim_log(&data, "<mem>"),
        &RunOptions::for_model(&model),
    )
    .unwrap();
    for (a, b) in r.estimate.iter().zip(&direct.estimate) {
        assert!((a - b).abs() < 1e-9);
    }
    // fit: the identified model predicts depth and pitch well 10 s ahead on the held-out tail
    for k in 0..3 {
        let f = r.fit.prediction_holdout[k].unwrap();
        assert!(f > 50.0 && f <= 100.0, "output {k}: fit {f}");
    }
    // a wrong model fits worse than the identified one
    let mut wrong = model.clone();
    wrong.parameters[0].sigma = 1e-6;
    wrong.parameters[1].sigma = 1e-6;
    let w = identify(&wrong, &log, &RunOptions::for_model(&wrong)).unwrap();
    assert!(w.fit.prediction_holdout[1].unwrap() < r.fit.prediction_holdout[1].unwrap());
}

#[test]
fn units_extra_columns_and_gaps() {
    let spec = depth_model();
    let data = simulate(
        &spec,
        &SimOptions {
            duration_s: 600.0,
            seed: 8,
            ..Default::default()
        },
    )
    .unwrap();
    let mut text =
        String::from("note,time_s,pitch_rate_rad_s,pitch_deg,depth_m,elevator_deg,extra\n");
    let mut kept = 0;
    for k in 0..data.t.len() {
        if (100..110).contains(&k) {
            continue; // a 10 s gap
        }
        let depth = if k % 7 == 0 {
            String::new()
        } else {
            format!("{}", data.z[0][k] * ufss_flight::units::FT)
        };
        text += &format!(
            "x,{},{},{},{},{},1\n",
            data.t[k],
            data.z[2][k].to_radians(),
            data.z[1][k],
            depth,
            data.u[0][k]
        );
        kept += 1;
    }
    let (model, truth) = scenario_model(&spec, &["A12".into(), "A13".into()]).unwrap();
    let log = parse_csv(&text, "g.csv", &model).unwrap();
    assert_eq!(log.t.len(), kept);
    assert!(
        (log.z[0][1] - data.z[0][1]).abs() < 1e-9,
        "m converted to ft"
    );
    assert!(
        (log.z[2][1] - data.z[2][1]).abs() < 1e-9,
        "rad/s converted to deg/s"
    );
    assert!(log.z[0][0].is_nan(), "empty cell is a missing measurement");
    let r = identify(&model, &log, &RunOptions::for_model(&model)).unwrap();
    for (e, t) in r.estimate.iter().zip(&truth) {
        assert!((e - t).abs() < 0.1 * t.abs());
    }
}

#[test]
fn bad_csv_is_refused_with_line_and_column() {
    let (model, _) = scenario_model(&depth_model(), &["A12".into(), "A13".into()]).unwrap();
    let head = "t_s,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps\n";
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "t_s,elevator_deg,depth_ft,pitch_deg\n0,1,2,3\n",
            "missing",
            &["line 1", "pitch_rate", "pitch_rate_dps"],
        ),
        (
            "0,1,2,3,4\n1,1,abc,3,4\n",
            "non-numeric",
            &["line 3", "column 3 (depth_ft)", "`abc`"],
        ),
        (
            "0,1,2,3,4\n1,1,NaN,3,4\n",
            "NaN",
            &["line 3", "column 3 (depth_ft)", "NaN"],
        ),
        (
            "0,1,2,3,4\n1,1,2,3,4\n1,1,2,3,4\n",
            "time",
            &["line 4", "column 1 (t_s)", "does not increase"],
        ),
        (
            "0,1,2,3,4\n1,,2,3,4\n",
            "empty input",
            &["line 3", "elevator_deg", "empty"],
        ),
        ("0,1,2,3,4\n1,1,2,3\n", "short row", &["line 3", "4 cells"]),
    ];
    for (body, what, needles) in cases {
        let text = if body.starts_with("t_s") {
            body.to_string()
        } else {
            format!("{head}{body}")
        };
        let e = parse_csv(&text, "bad.csv", &model).unwrap_err().to_string();
        assert!(e.starts_with("bad.csv: "), "{what}: {e}");
        for n in *needles {
            assert!(e.contains(n), "{what}: `{n}` not in: {e}");
        }
    }
    // off the fine grid
    let text = format!("{head}0,1,2,3,4\n1.5,1,2,3,4\n");
    let log = parse_csv(&text, "bad.csv", &model).unwrap();
    let e = identify(&model, &log, &RunOptions::for_model(&model))
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3") && e.contains("fine grid"), "{e}");
}

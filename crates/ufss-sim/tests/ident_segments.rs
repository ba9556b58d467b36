//! A log made of segments: state re-initialized at each start, parameters and their covariance
//! carried over; an output that is never measured; every output missing refused.

use ufss_sim::ident::scenarios::{scenario_model, sim_log};
use ufss_sim::ident::{identify, parse_csv, simulate, Log, ModelSpec, RunOptions, SimOptions};

fn model() -> ModelSpec {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/ufss_depth.toml");
    let spec = ModelSpec::from_file(std::path::Path::new(path)).unwrap();
    scenario_model(&spec, &["A12".into(), "A13".into()])
        .unwrap()
        .0
}

fn log(spec: &ModelSpec, seed: u64, duration_s: f64) -> Log {
    let data = simulate(
        spec,
        &SimOptions {
            duration_s,
            seed,
            ..Default::default()
        },
    )
    .unwrap();
    sim_log(&data, "<sim>")
}

/// Two logs one after the other as two segments; the second's time starts again at 0 and its
/// depth is shifted by 200 ft (a different trim the state re-initialization must absorb).
fn joined(a: &Log, b: &Log) -> Log {
    let mut j = a.clone();
    j.t.extend(&b.t);
    for (k, c) in j.u.iter_mut().enumerate() {
        c.extend(&b.u[k]);
    }
    for (k, c) in j.z.iter_mut().enumerate() {
        c.extend(b.z[k].iter().map(|v| if k == 0 { v + 200.0 } else { *v }));
    }
    j.lines.extend(b.lines.iter().map(|l| l + a.lines.len()));
    j.segment_starts = vec![0, a.t.len()];
    j
}

fn no_holdout(spec: &ModelSpec) -> RunOptions {
    let mut ro = RunOptions::for_model(spec);
    ro.holdout_fraction = 0.0;
    ro
}

#[test]
fn segments_carry_parameters_and_reinitialize_the_state() {
    let spec = model();
    let (a, b) = (log(&spec, 11, 600.0), log(&spec, 12, 600.0));
    let ro = no_holdout(&spec);
    let ra = identify(&spec, &a, &ro).unwrap();
    let rb = identify(&spec, &b, &ro).unwrap();
    let rj = identify(&spec, &joined(&a, &b), &ro).unwrap();
    // The first segment is exactly the first log alone.
    let n = a.t.len();
    for p in 0..spec.np() {
        assert_eq!(rj.history.estimate[p][n - 1], ra.estimate[p]);
        assert_eq!(rj.history.sigma[p][n - 1], ra.sigma[p]);
        // Carried information: the joint sigma is below either log's alone.
        assert!(
            rj.sigma[p] < ra.sigma[p] && rj.sigma[p] < rb.sigma[p],
            "{p}"
        );
    }
    // Re-initialized state: the 200 ft depth shift costs no rejections.
    assert_eq!(rj.rejected, ra.rejected + rb.rejected);
    // Without the segment boundary the jump in depth (and time) is an error or a lock-out.
    let mut flat = joined(&a, &b);
    flat.segment_starts = vec![0];
    assert!(
        identify(&spec, &flat, &ro).is_err(),
        "time restart inside a segment"
    );
}

#[test]
fn the_segment_column_starts_segments_and_allows_time_restarts() {
    let spec = model();
    let text = "t_s,segment,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps\n\
                0,1,1,0,0,0\n1,1,1,0.1,0,0\n2,1,1,0.2,0,0\n\
                0,2,1,5,0,0\n1,2,1,5.1,0,\n";
    let l = parse_csv(text, "seg.csv", &spec).unwrap();
    assert_eq!(l.segment_starts, vec![0, 3]);
    assert_eq!(l.segments(), vec![0..3, 3..5]);
    let bad = "t_s,segment,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps\n0,1.5,1,0,0,0\n";
    let e = parse_csv(bad, "seg.csv", &spec).unwrap_err().to_string();
    assert!(
        e.contains("line 2") && e.contains("segment") && e.contains("whole number"),
        "{e}"
    );
    let back =
        "t_s,segment,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps\n1,1,1,0,0,0\n0,1,1,0,0,0\n";
    let e = parse_csv(back, "seg.csv", &spec).unwrap_err().to_string();
    assert!(
        e.contains("line 3") && e.contains("does not increase"),
        "{e}"
    );
}

#[test]
fn an_output_never_measured_is_accepted_and_all_missing_refused() {
    let spec = model();
    let mut l = log(&spec, 5, 600.0);
    l.z[2].iter_mut().for_each(|v| *v = f64::NAN); // no pitch-rate channel
    let r = identify(&spec, &l, &RunOptions::for_model(&spec)).unwrap();
    assert!(r.fit.simulation_used[2].is_none());
    assert!(r.fit.simulation_used[0].is_some());
    for c in l.z.iter_mut() {
        c.iter_mut().for_each(|v| *v = f64::NAN);
    }
    let e = identify(&spec, &l, &RunOptions::for_model(&spec))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("every measurement is missing") && e.contains("depth (ft), pitch (deg)"),
        "{e}"
    );
}

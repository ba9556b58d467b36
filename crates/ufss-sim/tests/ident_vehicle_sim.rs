//! Identification from the 6-DOF vehicle simulator's own output (nonlinear rigid body,
//! actuator dynamics), with the vehicle-derived linear model as the filter model.

use ufss_sim::ident::scenarios::scenario_model;
use ufss_sim::ident::{identify, Log, ModelSpec, RunOptions};
use ufss_sim::vehicle::{load_vehicle, trim_level, Command, Dynamics, Ocean, Simulator};

use ufss_flight::units::FT;

/// 6-DOF run at 5 kn, 100 ft: elevator trim +- `amp_deg` square wave of 60 s period, shaft at
/// trim rpm; sampled at 1 Hz as (t, elevator perturbation deg, depth ft, pitch deg, q deg/s).
fn six_dof_log(duration_s: f64, amp_deg: f64) -> Log {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let tr = trim_level(&d, 5.0 * ufss_flight::units::KN, 100.0 * FT, 0.0).unwrap();
    let (z0, th0) = (tr.x[2], tr.x[4]);
    let e0 = tr.elevator;
    let rpm = tr.inputs.rpm;
    let mut sim = Simulator::from_trim(d, &tr, 0.05);
    let amp = amp_deg.to_radians();
    let mut log = Log {
        file: "<6dof>".into(),
        t: Vec::new(),
        u: vec![Vec::new()],
        z: vec![Vec::new(), Vec::new(), Vec::new()],
        lines: Vec::new(),
        segment_starts: vec![0],
    };
    let n = duration_s as usize;
    for k in 0..n {
        let de = if (k / 30) % 2 == 0 { amp } else { -amp };
        let x = *sim.state();
        log.t.push(k as f64);
        log.u[0].push(de.to_degrees());
        log.z[0].push((x[2] - z0) / FT);
        log.z[1].push((x[4] - th0).to_degrees());
        log.z[2].push(x[10].to_degrees());
        log.lines.push(k + 2);
        let cmd = Command::mixed(0.0, e0 + de, 0.0, rpm);
        for _ in 0..20 {
            sim.step(&cmd).unwrap();
        }
    }
    log
}

#[test]
fn identifies_the_six_dof_vehicle_near_its_linearization() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/ufss_depth_vehicle.toml"
    );
    let spec = ModelSpec::from_file(std::path::Path::new(path)).unwrap();
    let (model, truth) = scenario_model(&spec, &["A12".into(), "A13".into()]).unwrap();
    let log = six_dof_log(1200.0, 0.5);
    let mut ro = RunOptions::for_model(&model);
    ro.holdout_fraction = 0.25;
    let r = identify(&model, &log, &ro).unwrap();
    println!(
        "6-DOF: estimate {:?} sigma {:?} truth (linearization) {:?} rejected {} fit {:?}",
        r.estimate, r.sigma, truth, r.rejected, r.fit
    );
    for (e, t) in r.estimate.iter().zip(&truth) {
        assert!((e - t).abs() < 0.1 * t.abs(), "{e} vs {t}");
    }
    assert!(
        r.fit.prediction_holdout[1].unwrap() > 80.0,
        "pitch fit {:?}",
        r.fit
    );
}

//! Calibration check of the UFSS model against the paper: the Phase I classical heading and
//! depth/pitch laws with the paper's gains, run at 1 Hz (zero-order hold) on the 6-DOF model.
//! This harness is test code, not flight code.
//!
//! Sign conventions (checked against Fossen's frames): positive rudder gives a positive
//! (starboard) yaw moment, positive elevator ("up") a nose-up moment; the paper's `h` is
//! height (up positive, `h = -z`), `theta` nose up. Then the paper's negative gains are
//! stabilising: rudder = -0.3 (psi - psi_c) - 0.3 r; theta_c = K_D (h - h_c) + I with
//! K_D = -0.3 deg/ft, I += K_I K_D (h - h_c) dt (K_I = 0.01 1/s), held at zero beyond 25 ft
//! of error or above 10 ft; elevator = -(theta - theta_c) - q; limits 25 deg, theta_c 10 deg.
use ufss_sim::vehicle::*;

use ufss_flight::units::{FT, KN};

struct Step {
    overshoot: f64,
    settle95: f64,
}

fn measure(t: &[f64], resp: &[f64]) -> Step {
    let overshoot = resp.iter().cloned().fold(f64::MIN, f64::max) - 1.0;
    let mut settle95 = 0.0;
    for (i, v) in resp.iter().enumerate() {
        if (v - 1.0).abs() > 0.05 {
            settle95 = t[i];
        }
    }
    Step {
        overshoot,
        settle95,
    }
}

fn setup() -> (Dynamics, Trim) {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    (d, tr)
}

fn heading_step(step_deg: f64) -> Step {
    let (d, tr) = setup();
    let mut sim = Simulator::from_trim(d, &tr, 0.1);
    let psic = tr.x[5] + step_deg.to_radians();
    let mut cmd = Command::mixed(tr.rudder, tr.elevator, 0.0, tr.inputs.rpm);
    let rec = sim
        .run(200.0, 1, |t, s| {
            if (t - t.round()).abs() < 1e-6 {
                let e = (s.state()[5] - psic).to_degrees();
                let dr = (-0.3 * e - 0.3 * s.state()[11].to_degrees()).clamp(-25.0, 25.0);
                cmd = Command::mixed(tr.rudder + dr.to_radians(), tr.elevator, 0.0, tr.inputs.rpm);
            }
            cmd
        })
        .unwrap();
    let y = rec.signal("yaw").unwrap();
    let resp: Vec<f64> = y
        .iter()
        .map(|v| (v - tr.x[5]).to_degrees() / step_deg)
        .collect();
    measure(&rec.t, &resp)
}

fn depth_step(step_ft: f64) -> Step {
    let (d, tr) = setup();
    let mut sim = Simulator::from_trim(d, &tr, 0.1);
    let hc = -(tr.x[2] / FT + step_ft);
    let (kd, ki) = (-0.3, 0.01);
    // Integrator pre-set to its steady value (the vehicle starts trimmed in depth mode).
    let mut integ = tr.x[4].to_degrees() + tr.elevator.to_degrees();
    let mut cmd = Command::mixed(tr.rudder, tr.elevator, 0.0, tr.inputs.rpm);
    let rec = sim
        .run(900.0, 1, |t, s| {
            if (t - t.round()).abs() < 1e-6 {
                let e = -s.state()[2] / FT - hc;
                let thc = (kd * e + integ).clamp(-10.0, 10.0);
                if e.abs() <= 25.0 && s.state()[2] / FT >= 10.0 {
                    integ += ki * kd * e;
                }
                let de = (-(s.state()[4].to_degrees() - thc) - s.state()[10].to_degrees())
                    .clamp(-25.0, 25.0);
                let dr = (-0.3 * (s.state()[5] - tr.x[5]).to_degrees()
                    - 0.3 * s.state()[11].to_degrees())
                .clamp(-25.0, 25.0);
                cmd = Command::mixed(dr.to_radians(), de.to_radians(), 0.0, tr.inputs.rpm);
            }
            cmd
        })
        .unwrap();
    let z = rec.signal("depth").unwrap();
    let resp: Vec<f64> = z.iter().map(|v| (v - tr.x[2]) / FT / step_ft).collect();
    measure(&rec.t, &resp)
}

#[test]
fn heading_step_is_about_critically_damped_with_30_s_settling() {
    for step in [5.0, 10.0] {
        let s = heading_step(step);
        println!(
            "heading step {step} deg: overshoot {:.1} %, 95 % settling {:.1} s",
            100.0 * s.overshoot,
            s.settle95
        );
        assert!(s.overshoot < 0.02, "{step} deg: overshoot {}", s.overshoot);
        assert!(
            (24.0..=36.0).contains(&s.settle95),
            "{step} deg: 95% settling {} s",
            s.settle95
        );
    }
}

#[test]
fn depth_step_is_underdamped_and_settles_in_minutes() {
    let s = depth_step(10.0);
    println!(
        "depth step 10 ft: overshoot {:.1} %, 95 % settling {:.1} s",
        100.0 * s.overshoot,
        s.settle95
    );
    assert!(
        s.overshoot > 0.05 && s.overshoot < 0.4,
        "overshoot {}",
        s.overshoot
    );
    assert!(
        (150.0..=400.0).contains(&s.settle95),
        "95% settling {} s",
        s.settle95
    );
}

//! A 6-DOF closed-loop depth-control run of the UFSS for the identification benchmark
//! (`benches/identify_real.py`): the nonlinear vehicle with actuators at 5 kn, 100 ft trim, a
//! proportional depth/pitch autopilot at 10 Hz tracking random depth-setpoint steps. Writes the
//! truth at 20 Hz: time, elevator command (deg, about trim, held between autopilot updates),
//! depth (ft, about trim), pitch (deg, about trim), pitch rate (deg/s).
//!
//! The setpoint steps are uniform in +-STEP_FT (default 8 ft: pitch excursions to about +-15
//! deg, the elevator saturating); smaller steps give smaller, near-linear manoeuvres (the
//! amplitude sweep of `benches/identify_real.py --amplitudes`).
//!
//! `cargo run --release -p ufss-sim --example depth_control_log -- SECONDS SEED OUT.csv [STEP_FT]`

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use ufss_flight::units::{FT, KN};
use ufss_sim::vehicle::{load_vehicle, trim_level, Command, Dynamics, Ocean, Simulator};

/// Depth error to pitch command (rad per m), pitch error to elevator (rad per rad), limits.
const K_DEPTH: f64 = 0.08;
const K_PITCH: f64 = 1.5;
const PITCH_MAX: f64 = 0.35;
const ELEVATOR_MAX: f64 = 0.26;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 && args.len() != 5 {
        return Err("usage: depth_control_log SECONDS SEED OUT.csv [STEP_FT]".into());
    }
    let duration: f64 = args[1].parse()?;
    let seed: u64 = args[2].parse()?;
    let step_ft: f64 = match args.get(4) {
        Some(a) => a.parse()?,
        None => 8.0,
    };
    if !(step_ft.is_finite() && step_ft > 0.0) {
        return Err(format!("STEP_FT must be a positive number of feet, got {step_ft}").into());
    }
    let d = Dynamics::new(load_vehicle("ufss")?, Ocean::default())?;
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0)?;
    let (z0, th0, e0, rpm) = (tr.x[2], tr.x[4], tr.elevator, tr.inputs.rpm);
    let h = 0.05;
    let mut sim = Simulator::from_trim(d, &tr, h);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut w = std::io::BufWriter::new(std::fs::File::create(&args[3])?);
    writeln!(w, "t_s,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps")?;
    let (mut z_cmd, mut next_step, mut de) = (0.0, 0.0, 0.0);
    let n = (duration / h).round() as usize;
    for k in 0..=n {
        let t = k as f64 * h;
        if t >= next_step {
            z_cmd = rng.random_range(-step_ft..step_ft) * FT;
            next_step = t + rng.random_range(40.0..120.0);
        }
        let x = *sim.state();
        if k % 2 == 0 {
            // Proportional autopilot at 10 Hz: pitch up (positive) when too deep (z down).
            let theta_cmd = (K_DEPTH * (x[2] - z0 - z_cmd)).clamp(-PITCH_MAX, PITCH_MAX);
            de = (K_PITCH * (theta_cmd - (x[4] - th0))).clamp(-ELEVATOR_MAX, ELEVATOR_MAX);
        }
        writeln!(
            w,
            "{t:.2},{:.6},{:.6},{:.6},{:.6}",
            de.to_degrees(),
            (x[2] - z0) / FT,
            (x[4] - th0).to_degrees(),
            x[10].to_degrees()
        )?;
        sim.step(&Command::mixed(0.0, e0 + de, 0.0, rpm))?;
    }
    w.flush()?;
    Ok(())
}

//! One identification from the 6-DOF vehicle, end to end: the (perturbed) vehicle flown from
//! level trim through a square-wave elevator manoeuvre, sampled with sensor noise at the depth
//! model's rate, identified with the seed paper's depth/pitch model (eq. (1)), and compared
//! with the truth: the reduction ([`super::reduce::depth_plane_to_paper`]) of the linearization
//! of the vehicle that was flown, at the speed and depth flown. The run kind of identification
//! campaigns (`ufss identify-vehicle`, `python/ufss/campaign/identify_kind.py`).
//!
//! Deterministic in (vehicles, options): the only randomness is the sensor noise, from one
//! ChaCha8 generator seeded with `seed`.

use super::csvlog::Log;
use super::excitation::Excitation;
use super::model_file::ModelSpec;
use super::reduce::depth_plane_to_paper;
use super::runner::{identify, IdentifyResult, RunOptions};
use super::scenarios::{convergence_time, nees, scenario_model};
use crate::vehicle::{linearize, trim_level, Command, Dynamics, Ocean, Simulator, VehicleParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use ufss_flight::ident::{Entry, Scheme};
use ufss_flight::units::FT;

/// Where the identified parameters start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// Zero (seed paper, Fig. 10: "the initial parameter estimates are zero").
    Zero,
    /// The nominal (unperturbed) vehicle's value.
    Nominal,
}

/// Which vehicle gives the filter model's entries that are not identified.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prior {
    /// The vehicle flown (only the identified parameters are unknown).
    Truth,
    /// The nominal vehicle (the engineer's model: the fixed entries are off by the
    /// perturbation too).
    Nominal,
}

/// What to fly and identify.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleIdOptions {
    /// Trim speed through the water (m/s).
    pub speed_m_s: f64,
    /// Trim depth (m).
    pub depth_m: f64,
    /// Parameters identified (entries of A, B, 1-based: `A12`, `A13`, `B11`).
    pub parameters: Vec<String>,
    /// Start of the estimates.
    pub start: Start,
    /// Fixed entries of the filter model.
    pub prior: Prior,
    /// Length of the manoeuvre (s).
    pub duration_s: f64,
    /// Square-wave elevator amplitude about trim (deg).
    pub amplitude_deg: f64,
    /// Square-wave period (s).
    pub period_s: f64,
    /// Sensor-noise seed.
    pub seed: u64,
    /// Batch-sequential (the paper's) or per-measurement EKF.
    pub scheme: Scheme,
    /// Residual gate (sigmas); `None`: no gate.
    pub gate_sigma: Option<f64>,
    /// Integration step of the 6-DOF simulation (s); divides the model's sample interval.
    pub step_s: f64,
}

/// What one identification found.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleIdResult {
    /// Parameter names.
    pub parameters: Vec<String>,
    /// Final estimates.
    pub estimate: Vec<f64>,
    /// Final standard deviations.
    pub sigma: Vec<f64>,
    /// The truth: the flown vehicle's reduced linearization.
    pub truth: Vec<f64>,
    /// The nominal vehicle's values.
    pub nominal: Vec<f64>,
    /// (estimate - truth) / |truth|.
    pub relative_error: Vec<f64>,
    /// (estimate - truth) / sigma.
    pub error_sigmas: Vec<f64>,
    /// Final parameter NEES e' P^-1 e (`None`: P not positive definite).
    pub nees: Option<f64>,
    /// Every parameter within 10 % of truth at the end.
    pub converged_10pct: bool,
    /// Every parameter's truth inside +-3 sigma at the end.
    pub truth_inside_3sigma: bool,
    /// Earliest time from which both hold to the end (s).
    pub convergence_s: Option<f64>,
    /// Measurements rejected by the gate, over those used.
    pub rejected_fraction: f64,
    /// Output names, for the fits.
    pub outputs: Vec<String>,
    /// Fit % of the k-step prediction on the held-out tail, per output.
    pub fit_percent: Vec<Option<f64>>,
    /// Filter failure (time, message).
    pub failure: Option<(f64, String)>,
}

/// The vehicle's depth-plane model of seed paper eq. (1) at `speed`, `depth`: `spec` with A
/// and B replaced by the reduced linearization (ft, deg, s).
fn reduced_spec(
    spec: &ModelSpec,
    d: &Dynamics,
    speed: f64,
    depth: f64,
) -> Result<ModelSpec, String> {
    let tr = trim_level(d, speed, depth, 0.0).map_err(|e| e.to_string())?;
    let p = linearize(d, &tr.x, &tr.inputs).depth_plane();
    let (a, b) = depth_plane_to_paper(&p.a, &p.b);
    if spec.nx() != 5 || spec.nu() != 1 {
        return Err(format!(
            "{}: the vehicle identification needs the 5-state, 1-input depth/pitch model",
            spec.file
        ));
    }
    let mut m = spec.clone();
    m.a = a.iter().map(|r| r.to_vec()).collect();
    m.b = b.iter().map(|v| vec![*v]).collect();
    Ok(m)
}

/// The 6-DOF manoeuvre: from level trim, elevator trim + square wave, shaft at trim rpm;
/// one log row per model sample (t, elevator perturbation deg; depth ft, pitch deg, pitch
/// rate deg/s perturbations from trim, each with the model's sensor noise).
fn fly(spec: &ModelSpec, d: Dynamics, opt: &VehicleIdOptions) -> Result<Log, String> {
    let tr = trim_level(&d, opt.speed_m_s, opt.depth_m, 0.0).map_err(|e| e.to_string())?;
    let dt = spec.dt();
    let per = (dt / opt.step_s).round();
    if !(per >= 1.0 && (per * opt.step_s - dt).abs() <= 1e-9 * dt) {
        return Err(format!(
            "step {} s does not divide the model's sample interval {dt} s",
            opt.step_s
        ));
    }
    let n = (opt.duration_s / dt).round() as usize;
    let u = Excitation::Square {
        amplitude: opt.amplitude_deg,
        period_s: opt.period_s,
    };
    u.validate()?;
    let u = u.samples(n, dt);
    let outputs: Vec<usize> = spec
        .outputs
        .iter()
        .map(|o| match o.as_str() {
            "depth" => Ok(2),
            "pitch" => Ok(4),
            "pitch_rate" => Ok(10),
            other => Err(format!("{}: output `{other}` is not one the 6-DOF vehicle gives (depth, pitch, pitch_rate)", spec.file)),
        })
        .collect::<Result<_, _>>()?;
    let (x0, rpm, e0) = (tr.x, tr.inputs.rpm, tr.elevator);
    let scale = |i: usize, v: f64| if i == 2 { v / FT } else { v.to_degrees() };
    let mut sim = Simulator::from_trim(d, &tr, opt.step_s);
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    let mut log = Log {
        file: "<6-DOF vehicle>".into(),
        t: Vec::with_capacity(n),
        u: vec![Vec::with_capacity(n)],
        z: vec![Vec::with_capacity(n); outputs.len()],
        lines: Vec::with_capacity(n),
        segment_starts: vec![0],
    };
    for (k, &uk) in u.iter().enumerate() {
        if crate::cancel::requested() {
            return Err("interrupted".into());
        }
        let x = *sim.state();
        log.t.push(k as f64 * dt);
        log.u[0].push(uk);
        for (j, &i) in outputs.iter().enumerate() {
            let noise: f64 = StandardNormal.sample(&mut rng);
            log.z[j].push(scale(i, x[i] - x0[i]) + spec.measurement_sigma[j] * noise);
        }
        log.lines.push(k + 2);
        let cmd = Command::mixed(0.0, e0 + uk.to_radians(), 0.0, rpm);
        for _ in 0..per as usize {
            sim.step(&cmd).map_err(|e| e.to_string())?;
        }
    }
    Ok(log)
}

/// The figures of one run from the identifier's result and the truth.
fn figures(
    run: IdentifyResult,
    names: &[String],
    truth: Vec<f64>,
    nominal: Vec<f64>,
) -> VehicleIdResult {
    let e: Vec<f64> = run
        .estimate
        .iter()
        .zip(&truth)
        .map(|(a, b)| a - b)
        .collect();
    let relative_error: Vec<f64> = e.iter().zip(&truth).map(|(ei, t)| ei / t.abs()).collect();
    let error_sigmas: Vec<f64> = e.iter().zip(&run.sigma).map(|(ei, s)| ei / s).collect();
    let used = run.rows_used.max(1) * run.outputs.len().max(1);
    VehicleIdResult {
        parameters: names.to_vec(),
        nees: nees(&e, &run.covariance, e.len()),
        converged_10pct: relative_error.iter().all(|r| r.abs() <= 0.1),
        truth_inside_3sigma: error_sigmas.iter().all(|s| s.abs() <= 3.0),
        convergence_s: convergence_time(&run, &truth, 0.1, 3.0),
        rejected_fraction: run.rejected as f64 / used as f64,
        outputs: run.outputs.clone(),
        fit_percent: run.fit.prediction_holdout.clone(),
        failure: run.failure.clone(),
        estimate: run.estimate,
        sigma: run.sigma,
        relative_error,
        error_sigmas,
        truth,
        nominal,
    }
}

/// Flies `flown` (the true, possibly perturbed vehicle) through the identification manoeuvre
/// and identifies `opt.parameters` of the depth model `spec` (its noise, batch and priors; A
/// and B replaced by the reduced linearization of `nominal` or `flown` per `opt.prior`);
/// the truth is the reduced linearization of `flown` at the same trim.
pub fn identify_vehicle(
    spec: &ModelSpec,
    nominal: &VehicleParams,
    flown: &VehicleParams,
    opt: &VehicleIdOptions,
) -> Result<VehicleIdResult, String> {
    let dyn_of = |v: &VehicleParams| Dynamics::new(v.clone(), Ocean::default()).map_err(|e| e.0);
    let flown_dyn = dyn_of(flown)?;
    let truth_spec = reduced_spec(spec, &flown_dyn, opt.speed_m_s, opt.depth_m)?;
    let nominal_spec = reduced_spec(spec, &dyn_of(nominal)?, opt.speed_m_s, opt.depth_m)?;
    let base = match opt.prior {
        Prior::Truth => &truth_spec,
        Prior::Nominal => &nominal_spec,
    };
    let (mut model, _) = scenario_model(base, &opt.parameters)?;
    let entry = |n: &String| Entry::parse(n).map_err(|_| format!("parameter `{n}`"));
    let entries: Vec<Entry> = opt.parameters.iter().map(entry).collect::<Result<_, _>>()?;
    let truth: Vec<f64> = entries.iter().map(|e| truth_spec.entry_value(e)).collect();
    let nom: Vec<f64> = entries
        .iter()
        .map(|e| nominal_spec.entry_value(e))
        .collect();
    if opt.start == Start::Nominal {
        for (p, v) in model.parameters.iter_mut().zip(&nom) {
            p.initial = *v;
        }
    }
    let log = fly(spec, flown_dyn, opt)?;
    let mut ro = RunOptions::for_model(&model);
    ro.id.scheme = opt.scheme;
    ro.id.gate_sigma = opt.gate_sigma;
    let run = identify(&model, &log, &ro).map_err(|e| e.to_string())?;
    Ok(figures(run, &opt.parameters, truth, nom))
}

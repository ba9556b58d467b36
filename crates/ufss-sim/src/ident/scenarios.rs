//! The seed paper's Fig. 10 scenario and the studies of issue 3 (wild points, word length,
//! consistency), all reproducible from (model, options, seed).

use super::csvlog::Log;
use super::dynid::{Covariance, Scalar};
use super::excitation::Excitation;
use super::model_file::ModelSpec;
use super::runner::{identify, IdentifyResult, RunOptions};
use super::simulate::{simulate, ufss_quantization, SimData, SimOptions, WildPoints};
use ufss_flight::ident::{Entry, Scheme};

/// Options of the Fig. 10 scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Fig10Options {
    /// Parameters identified (the paper: A12, A13; its conclusion: up to three).
    pub parameters: Vec<String>,
    /// Length of simulated data (s).
    pub duration_s: f64,
    /// Run seed.
    pub seed: u64,
    /// Square-wave elevator amplitude (deg).
    pub amplitude: f64,
    /// Square-wave period (s).
    pub period_s: f64,
    /// 12-bit quantization of the sensors.
    pub quantize: bool,
}

impl Default for Fig10Options {
    fn default() -> Self {
        Self {
            parameters: vec!["A12".into(), "A13".into()],
            duration_s: 600.0,
            seed: 10,
            amplitude: 2.0,
            period_s: 60.0,
            quantize: true,
        }
    }
}

/// What the Fig. 10 scenario produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Fig10Result {
    /// True values (the model file's nominal A, B entries).
    pub truth: Vec<f64>,
    /// The identification run.
    pub run: IdentifyResult,
    /// Earliest time from which every estimate stays within 10 % of truth with truth inside
    /// +-3 sigma to the end of the run.
    pub convergence_s: Option<f64>,
    /// Final relative errors (estimate - truth) / |truth|.
    pub final_relative_error: Vec<f64>,
    /// Final errors in sigmas.
    pub final_error_sigmas: Vec<f64>,
}

/// A default a-priori sigma and tau for a parameter not in the model file: sigma = 2 |nominal|
/// (at least 0.01) and tau = 1e5 s.
fn default_prior(nominal: f64) -> (f64, f64) {
    ((2.0 * nominal.abs()).max(0.01), 1e5)
}

/// The identifier's model for a scenario: parameters `names` started at zero (Fig. 10: "the
/// initial parameter estimates are zero"), with the file's sigma and tau where it names them.
pub fn scenario_model(spec: &ModelSpec, names: &[String]) -> Result<(ModelSpec, Vec<f64>), String> {
    scenario_model_tau(spec, names, None)
}

/// [`scenario_model`] with every parameter's correlation time replaced by `tau_s` when given
/// (`f64::INFINITY`: random constants).
pub fn scenario_model_tau(
    spec: &ModelSpec,
    names: &[String],
    tau_s: Option<f64>,
) -> Result<(ModelSpec, Vec<f64>), String> {
    let mut list = Vec::new();
    let mut truth = Vec::new();
    for n in names {
        let e = Entry::parse(n).map_err(|_| {
            format!(
                "parameter `{n}` is not a name; allowed: {}",
                spec.allowed_entries()
            )
        })?;
        let ok = match e.matrix {
            ufss_flight::ident::Matrix::A => e.row < spec.nx() && e.col < spec.nx(),
            ufss_flight::ident::Matrix::B => e.row < spec.nx() && e.col < spec.nu(),
        };
        if !ok {
            return Err(format!(
                "parameter `{n}` is not an entry; allowed: {}",
                spec.allowed_entries()
            ));
        }
        let nominal = spec.entry_value(&e);
        let (sigma, tau) = spec
            .parameters
            .iter()
            .find(|p| p.entry == e)
            .map(|p| (p.sigma, p.tau_s))
            .unwrap_or_else(|| default_prior(nominal));
        truth.push(nominal);
        list.push((n.clone(), sigma, tau_s.unwrap_or(tau)));
    }
    let refs: Vec<(&str, f64, f64, f64)> = list
        .iter()
        .map(|(n, s, t)| (n.as_str(), 0.0, *s, *t))
        .collect();
    let m = spec.with_parameters(&refs).map_err(|e| e.to_string())?;
    Ok((m, truth))
}

/// A log from simulated data.
pub fn sim_log(data: &SimData, source: &str) -> Log {
    Log {
        file: source.to_string(),
        t: data.t.clone(),
        u: data.u.clone(),
        z: data.z.clone(),
        lines: (0..data.t.len()).map(|i| i + 2).collect(),
        segment_starts: vec![0],
    }
}

/// Earliest time from which all parameters stay within `rel` of truth and inside +-k sigma.
pub fn convergence_time(run: &IdentifyResult, truth: &[f64], rel: f64, k: f64) -> Option<f64> {
    let n = run.history.t.len();
    let mut last_bad: Option<usize> = None;
    for i in 0..n {
        let ok = truth.iter().enumerate().all(|(p, &tv)| {
            let e = run.history.estimate[p][i] - tv;
            e.abs() <= rel * tv.abs() && e.abs() <= k * run.history.sigma[p][i]
        });
        if !ok {
            last_bad = Some(i);
        }
    }
    match last_bad {
        None => run.history.t.first().copied(),
        Some(i) if i + 1 < n => Some(run.history.t[i + 1]),
        _ => None,
    }
}

/// The Fig. 10 scenario: simulated test data of the depth model (1 Hz, square-wave elevator,
/// sensor noise and 12-bit quantization), parameters identified from zero.
pub fn fig10(spec: &ModelSpec, opt: &Fig10Options) -> Result<Fig10Result, String> {
    let (model, truth) = scenario_model(spec, &opt.parameters)?;
    let sim = SimOptions {
        duration_s: opt.duration_s,
        excitation: vec![Excitation::Square {
            amplitude: opt.amplitude,
            period_s: opt.period_s,
        }],
        seed: opt.seed,
        quantization: if opt.quantize {
            ufss_quantization(spec)
        } else {
            Vec::new()
        },
        ..Default::default()
    };
    let data = simulate(spec, &sim)?;
    let mut ro = RunOptions::for_model(&model);
    ro.holdout_fraction = 0.0;
    let run = identify(&model, &sim_log(&data, "<fig10>"), &ro).map_err(|e| e.to_string())?;
    let convergence_s = convergence_time(&run, &truth, 0.1, 3.0);
    let final_relative_error = run
        .estimate
        .iter()
        .zip(&truth)
        .map(|(e, t)| (e - t) / t.abs())
        .collect();
    let final_error_sigmas = run
        .estimate
        .iter()
        .zip(&truth)
        .zip(&run.sigma)
        .map(|((e, t), s)| (e - t) / s)
        .collect();
    Ok(Fig10Result {
        truth,
        run,
        convergence_s,
        final_relative_error,
        final_error_sigmas,
    })
}

/// One filter's outcome in a study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyRun {
    /// Label.
    pub label: String,
    /// Final estimates.
    pub estimate: Vec<f64>,
    /// Final sigmas.
    pub sigma: Vec<f64>,
    /// Final relative errors.
    pub relative_error: Vec<f64>,
    /// Rejections.
    pub rejected: u64,
    /// Filter failure (time, message).
    pub failure: Option<(f64, String)>,
}

#[allow(clippy::too_many_arguments)]
fn run_one(
    label: &str,
    model: &ModelSpec,
    log: &Log,
    truth: &[f64],
    scheme: Scheme,
    covariance: Covariance,
    scalar: Scalar,
    gate: Option<f64>,
) -> Result<StudyRun, String> {
    let mut ro = RunOptions::for_model(model);
    ro.holdout_fraction = 0.0;
    ro.id.scheme = scheme;
    ro.id.covariance = covariance;
    ro.id.scalar = scalar;
    ro.id.gate_sigma = gate;
    let r = identify(model, log, &ro).map_err(|e| e.to_string())?;
    Ok(StudyRun {
        label: label.to_string(),
        relative_error: r
            .estimate
            .iter()
            .zip(truth)
            .map(|(e, t)| (e - t) / t.abs())
            .collect(),
        estimate: r.estimate,
        sigma: r.sigma,
        rejected: r.rejected,
        failure: r.failure,
    })
}

/// Wild-point study: `seeds` runs of `duration_s` with a fraction of `output` samples replaced by
/// +-k sigma outliers; the batch U-D filter and the per-measurement EKF, each with the model's
/// gate and without a gate. Returns per seed the four runs and the number of wild points.
pub fn wild_point_study(
    spec: &ModelSpec,
    names: &[String],
    seeds: std::ops::Range<u64>,
    duration_s: f64,
    fraction: f64,
    sigma_multiple: f64,
    output: &str,
) -> Result<Vec<(u64, usize, Vec<StudyRun>)>, String> {
    let (model, truth) = scenario_model(spec, names)?;
    let depth = spec
        .outputs
        .iter()
        .position(|o| o == output)
        .ok_or_else(|| format!("the model has no `{output}` output"))?;
    let mut out = Vec::new();
    for seed in seeds {
        let data = simulate(
            spec,
            &SimOptions {
                duration_s,
                seed,
                quantization: ufss_quantization(spec),
                wild: Some(WildPoints {
                    output: depth,
                    fraction,
                    sigma_multiple,
                }),
                ..Default::default()
            },
        )?;
        let n_wild = data.wild.iter().filter(|w| **w).count();
        let log = sim_log(&data, "<wild>");
        let g = spec.gate_sigma;
        let runs = vec![
            run_one(
                "batch U-D, gated",
                &model,
                &log,
                &truth,
                Scheme::BatchSequential,
                Covariance::Ud,
                Scalar::F64,
                g,
            )?,
            run_one(
                "per-measurement EKF, gated",
                &model,
                &log,
                &truth,
                Scheme::PerMeasurement,
                Covariance::Ud,
                Scalar::F64,
                g,
            )?,
            run_one(
                "batch U-D, no gate",
                &model,
                &log,
                &truth,
                Scheme::BatchSequential,
                Covariance::Ud,
                Scalar::F64,
                None,
            )?,
            run_one(
                "per-measurement EKF, no gate",
                &model,
                &log,
                &truth,
                Scheme::PerMeasurement,
                Covariance::Ud,
                Scalar::F64,
                None,
            )?,
        ];
        out.push((seed, n_wild, runs));
    }
    Ok(out)
}

/// Word-length study: one log of `duration_s`; U-D in f64 and f32, conventional covariance in
/// f64 and f32, Joseph in f32 (all batch-sequential, the model's gate); `tau_s` overrides the
/// parameters' correlation time.
pub fn wordlength_study(
    spec: &ModelSpec,
    names: &[String],
    duration_s: f64,
    seed: u64,
    tau_s: Option<f64>,
) -> Result<Vec<StudyRun>, String> {
    let (model, truth) = scenario_model_tau(spec, names, tau_s)?;
    let data = simulate(
        spec,
        &SimOptions {
            duration_s,
            seed,
            quantization: ufss_quantization(spec),
            ..Default::default()
        },
    )?;
    let log = sim_log(&data, "<wordlength>");
    let g = spec.gate_sigma;
    let b = Scheme::BatchSequential;
    Ok(vec![
        run_one(
            "U-D f64",
            &model,
            &log,
            &truth,
            b,
            Covariance::Ud,
            Scalar::F64,
            g,
        )?,
        run_one(
            "U-D f32",
            &model,
            &log,
            &truth,
            b,
            Covariance::Ud,
            Scalar::F32,
            g,
        )?,
        run_one(
            "conventional f64",
            &model,
            &log,
            &truth,
            b,
            Covariance::Conventional,
            Scalar::F64,
            g,
        )?,
        run_one(
            "conventional f32",
            &model,
            &log,
            &truth,
            b,
            Covariance::Conventional,
            Scalar::F32,
            g,
        )?,
        run_one(
            "Joseph f32",
            &model,
            &log,
            &truth,
            b,
            Covariance::Joseph,
            Scalar::F32,
            g,
        )?,
    ])
}

/// Consistency over seeds: final parameter NEES e' P^-1 e and whether each |e_i| <= 2 sigma_i.
#[derive(Clone, Debug, PartialEq)]
pub struct ConsistencyResult {
    /// NEES per seed.
    pub nees: Vec<f64>,
    /// Per seed, per parameter: truth inside +-2 sigma.
    pub inside_2sigma: Vec<Vec<bool>>,
    /// Final relative errors per seed.
    pub relative_error: Vec<Vec<f64>>,
}

/// Runs the batch U-D identifier on `seeds` independent simulations (exact model, no
/// quantization unless `quantize`, no wild points) and collects the final parameter NEES;
/// `tau_s` overrides the parameters' correlation time; `fine_steps` overrides the model's
/// fine steps per batch (truth simulated at that Dt, measurements kept at the model's 1 Hz).
pub fn consistency_study(
    spec: &ModelSpec,
    names: &[String],
    seeds: std::ops::Range<u64>,
    duration_s: f64,
    quantize: bool,
    tau_s: Option<f64>,
    fine_steps: Option<usize>,
) -> Result<ConsistencyResult, String> {
    let (mut model, truth) = scenario_model_tau(spec, names, tau_s)?;
    let meas_dt = spec.dt();
    if let Some(n) = fine_steps {
        if n == 0 {
            return Err("fine_steps must be >= 1".into());
        }
        model.fine_steps = n;
    }
    let dt = model.dt();
    let every = ((meas_dt / dt).round() as usize).max(1);
    let np = truth.len();
    let mut res = ConsistencyResult {
        nees: Vec::new(),
        inside_2sigma: Vec::new(),
        relative_error: Vec::new(),
    };
    for seed in seeds {
        let data = simulate(
            spec,
            &SimOptions {
                duration_s,
                dt_s: Some(dt),
                seed,
                quantization: if quantize {
                    ufss_quantization(spec)
                } else {
                    Vec::new()
                },
                ..Default::default()
            },
        )?;
        // Measurements at the model file's rate (1 Hz) whatever the fine step.
        let mut log = sim_log(&data, "<nees>");
        if every > 1 {
            log.t = decimate(&log.t, every);
            log.u = log.u.iter().map(|v| decimate(v, every)).collect();
            log.z = log.z.iter().map(|v| decimate(v, every)).collect();
            log.lines = (0..log.t.len()).map(|i| i + 2).collect();
        }
        let mut ro = RunOptions::for_model(&model);
        ro.holdout_fraction = 0.0;
        let r = identify(&model, &log, &ro).map_err(|e| e.to_string())?;
        let e: Vec<f64> = r.estimate.iter().zip(&truth).map(|(a, b)| a - b).collect();
        let nees = nees(&e, &r.covariance, np).ok_or("parameter covariance not invertible")?;
        res.nees.push(nees);
        res.inside_2sigma.push(
            e.iter()
                .zip(&r.sigma)
                .map(|(ei, s)| ei.abs() <= 2.0 * s)
                .collect(),
        );
        res.relative_error
            .push(e.iter().zip(&truth).map(|(ei, t)| ei / t.abs()).collect());
    }
    Ok(res)
}

/// Every `every`-th sample.
fn decimate(v: &[f64], every: usize) -> Vec<f64> {
    v.iter().step_by(every).copied().collect()
}

/// e' P^-1 e by Cholesky (None when P is not positive definite).
pub fn nees(e: &[f64], p: &[f64], n: usize) -> Option<f64> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = p[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if s <= 0.0 {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    // solve L y = e; NEES = y'y
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut s = e[i];
        for k in 0..i {
            s -= l[i * n + k] * y[k];
        }
        y[i] = s / l[i * n + i];
    }
    Some(y.iter().map(|v| v * v).sum())
}

//! Identification from logged data: a [`Log`] and a [`ModelSpec`] in, estimates, history and
//! fit metrics out.
//!
//! Rows must lie on the fine grid t0 + k Dt (Dt = `batch_s / fine_steps`, t0 the first time of
//! their segment); gaps (missing grid points) are propagated without measurements with the last
//! input held; rows off the grid are refused naming the line. The input of a row is held over
//! the step after it (eq. (3b)).
//!
//! A log made of segments ([`Log::segments`], several logs or pieces of one): at each segment
//! start the state is re-initialized exactly as at the first row (directly measured states from
//! that row's measurements, the others zero, variances from `initial_state_sigma`) while the
//! parameter estimate and its full covariance are carried over ([`build_with_prior`]); the
//! fit's predictions and simulations never cross a segment boundary.

use super::csvlog::{Log, LogError};
use super::dynid::{build, build_with_prior, Covariance, DynIdentifier, IdConfig, Prior, Scalar};
use super::model_file::ModelSpec;
use ufss_flight::ident::{delayed_input, Matrix, Scheme};

/// Removal of trim values before identification (the model is a perturbation model).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trim {
    /// Use the data as logged.
    None,
    /// Subtract the mean of each input and output over the identification part.
    Mean,
}

/// Options of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Scheme, covariance form, word length, gate.
    pub id: IdConfig,
    /// Fraction of rows at the end held out from identification for the fit test.
    pub holdout_fraction: f64,
    /// Prediction horizon (s) of the k-step-ahead fit.
    pub fit_horizon_s: f64,
    /// Trim removal.
    pub trim: Trim,
}

impl RunOptions {
    /// The paper's design with the model file's gate, a 20 % held-out tail and a 10 s horizon.
    pub fn for_model(spec: &ModelSpec) -> Self {
        Self {
            id: IdConfig {
                scheme: Scheme::BatchSequential,
                covariance: Covariance::Ud,
                scalar: Scalar::F64,
                gate_sigma: spec.gate_sigma,
                reinit_after: spec.reinit_after,
            },
            holdout_fraction: 0.2,
            fit_horizon_s: 10.0,
            trim: Trim::None,
        }
    }
}

/// Parameter history, one entry per log row (after its measurement update).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Times (s).
    pub t: Vec<f64>,
    /// Estimates, one vector per parameter.
    pub estimate: Vec<Vec<f64>>,
    /// Standard deviations, one vector per parameter.
    pub sigma: Vec<Vec<f64>>,
}

/// Fit % = 100 (1 - ||y - y_hat|| / ||y - mean(y)||) per output (MATLAB `compare`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fit {
    /// Prediction horizon (s) of the k-step-ahead fit.
    pub horizon_s: f64,
    /// k-step-ahead prediction fit on the identification part, per output.
    pub prediction_used: Vec<Option<f64>>,
    /// k-step-ahead prediction fit on the held-out tail.
    pub prediction_holdout: Vec<Option<f64>>,
    /// Open-loop simulation fit on the identification part (from the filtered initial state).
    pub simulation_used: Vec<Option<f64>>,
    /// Open-loop simulation fit on the held-out tail (from the filtered state at its start).
    pub simulation_holdout: Vec<Option<f64>>,
    /// The k-step-ahead predicted outputs, per output, one value per log row (NaN where no
    /// prediction lands on the row: the first `horizon` of the log, or gaps).
    pub prediction: Vec<Vec<f64>>,
    /// The open-loop simulated outputs, per output, one value per log row (restarted from the
    /// filtered state at the start of the hold-out).
    pub simulation: Vec<Vec<f64>>,
}

/// What a run produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IdentifyResult {
    /// Parameter names.
    pub names: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Final estimates.
    pub estimate: Vec<f64>,
    /// Final standard deviations.
    pub sigma: Vec<f64>,
    /// Final parameter covariance (np x np, row-major).
    pub covariance: Vec<f64>,
    /// History.
    pub history: History,
    /// Scalar measurements rejected by the residual test.
    pub rejected: u64,
    /// Rejections per output.
    pub rejected_by_output: Vec<u64>,
    /// Times of rejected measurements, per output.
    pub rejected_times: Vec<Vec<f64>>,
    /// Times of every log row (s).
    pub t: Vec<f64>,
    /// The outputs as identified (trim removed), per output, one value per log row.
    pub measured: Vec<Vec<f64>>,
    /// The inputs as identified (trim removed), per input, one value per log row.
    pub inputs: Vec<Vec<f64>>,
    /// Normalized innovations y / sqrt(S) of the identification run, per output, one value
    /// per used row (NaN when the output was missing); a rejected measurement keeps its value.
    pub innovations: Vec<Vec<f64>>,
    /// Times of lock-out re-initializations, per output (the flight identifier's
    /// `reinit_after`; such a measurement is accepted, not rejected).
    pub reinit_times: Vec<Vec<f64>>,
    /// Rows used for identification.
    pub rows_used: usize,
    /// Rows held out.
    pub rows_holdout: usize,
    /// Fit metrics.
    pub fit: Fit,
    /// When the filter refused to go on (e.g. a conventional covariance losing positive
    /// definiteness): time and message. The estimates are those before it.
    pub failure: Option<(f64, String)>,
}

/// Fine-step index of each row from the start of its segment, and each row's segment number.
fn grid(log: &Log, dt: f64) -> Result<(Vec<i64>, Vec<usize>), LogError> {
    let mut g = Vec::with_capacity(log.t.len());
    let mut seg = vec![0usize; log.t.len()];
    for (s, range) in log.segments().into_iter().enumerate() {
        seg[range.clone()].iter_mut().for_each(|v| *v = s);
        segment_grid(log, range, dt, &mut g)?;
    }
    Ok((g, seg))
}

fn segment_grid(
    log: &Log,
    range: std::ops::Range<usize>,
    dt: f64,
    g: &mut Vec<i64>,
) -> Result<(), LogError> {
    let t0 = log.t[range.start];
    let first = g.len();
    for i in range {
        let t = log.t[i];
        let k = ((t - t0) / dt).round();
        let tol = 1e-6 * dt + 1e-9 * t.abs();
        if (t - t0 - k * dt).abs() > tol {
            return Err(LogError {
                file: log.file.clone(),
                line: log.lines.get(i).copied(),
                column: Some((1, "t_s".into())),
                message: format!(
                    "time {t} s is not on the fine grid t0 + k Dt (t0 = {t0} s, Dt = {dt} s from \
                     [identifier] batch_s / fine_steps); resample the log or change fine_steps"
                ),
            });
        }
        let k = k as i64;
        if let Some(&prev) = g[first..].last() {
            if k <= prev {
                return Err(LogError {
                    file: log.file.clone(),
                    line: log.lines.get(i).copied(),
                    column: Some((1, "t_s".into())),
                    message: format!("time {t} s falls on the same fine step as the row before"),
                });
            }
        }
        g.push(k);
    }
    Ok(())
}

/// Initial state at row `i`: directly measured states from that row's measurements.
fn initial_state(spec: &ModelSpec, z: &[Vec<f64>], i: usize) -> Vec<f64> {
    let mut x0 = vec![0.0; spec.nx()];
    for k in 0..spec.nz() {
        let nonzero: Vec<usize> = (0..spec.nx()).filter(|&j| spec.h[k][j] != 0.0).collect();
        if nonzero.len() == 1 && !z[k][i].is_nan() {
            let j = nonzero[0];
            x0[j] = z[k][i] / spec.h[k][j];
        }
    }
    x0
}

/// A fresh identifier at row `i` of a new segment, carrying `id`'s parameters.
fn restart(
    spec: &ModelSpec,
    cfg: &IdConfig,
    id: &dyn DynIdentifier,
    z: &[Vec<f64>],
    i: usize,
) -> Result<Box<dyn DynIdentifier>, ufss_flight::ident::IdentError> {
    let np = spec.np();
    let mut est = vec![0.0; np];
    let mut cov = vec![0.0; np * np];
    id.estimate(&mut est);
    id.parameter_covariance(&mut cov);
    let prior = Prior {
        estimate: &est,
        covariance: &cov,
    };
    build_with_prior(spec, cfg, &initial_state(spec, z, i), Some(&prior))
}

/// Refuses a log in which every output sample is missing (nothing to identify or validate
/// from), naming the file and the output columns.
fn check_measured(spec: &ModelSpec, log: &Log) -> Result<(), LogError> {
    if log.z.iter().all(|c| c.iter().all(|v| v.is_nan())) {
        let cols: Vec<String> = spec
            .outputs
            .iter()
            .zip(&spec.output_units)
            .map(|(o, u)| format!("{o} ({u})"))
            .collect();
        return Err(LogError {
            file: log.file.clone(),
            line: None,
            column: None,
            message: format!(
                "every measurement is missing: the output columns {} are empty in all {} rows",
                cols.join(", "),
                log.t.len()
            ),
        });
    }
    Ok(())
}

fn fit_percent(y: &[f64], yhat: &[f64]) -> Option<f64> {
    let pairs: Vec<(f64, f64)> = y
        .iter()
        .zip(yhat)
        .filter(|(a, b)| !a.is_nan() && !b.is_nan())
        .map(|(a, b)| (*a, *b))
        .collect();
    if pairs.len() < 2 {
        return None;
    }
    let mean = pairs.iter().map(|p| p.0).sum::<f64>() / pairs.len() as f64;
    let num: f64 = pairs.iter().map(|(a, b)| (a - b) * (a - b)).sum();
    let den: f64 = pairs.iter().map(|(a, _)| (a - mean) * (a - mean)).sum();
    if den <= 0.0 {
        return None;
    }
    Some(100.0 * (1.0 - (num / den).sqrt()))
}

/// Runs the identifier over `log` with model `spec`; an error when the log is empty or a
/// [`crate::cancel::requested`] stops the run.
pub fn identify(spec: &ModelSpec, log: &Log, opt: &RunOptions) -> Result<IdentifyResult, LogError> {
    let bad = |m: String| LogError {
        file: log.file.clone(),
        line: None,
        column: None,
        message: m,
    };
    if !(0.0..0.95).contains(&opt.holdout_fraction) {
        return Err(bad("holdout must be in [0, 0.95)".into()));
    }
    if !(opt.fit_horizon_s.is_finite() && opt.fit_horizon_s > 0.0) {
        return Err(bad("fit horizon must be finite and > 0 (s)".into()));
    }
    if log.t.is_empty() {
        return Err(bad("the log has no rows".into()));
    }
    check_measured(spec, log)?;
    let dt = spec.dt();
    let (g, seg) = grid(log, dt)?;
    let n = log.t.len();
    let n_used = ((n as f64) * (1.0 - opt.holdout_fraction)).round().max(1.0) as usize;
    if log.z.iter().all(|c| c[..n_used].iter().all(|v| v.is_nan())) {
        return Err(bad(format!(
            "no measurement in the identification part (rows 1 to {n_used}): every output ({}) \
             is missing there; map at least one output to a column",
            spec.outputs.join(", ")
        )));
    }
    let (nu, nz, np) = (spec.nu(), spec.nz(), spec.np());
    // Trim removal.
    let mean = |v: &[f64]| {
        let (s, c) = v[..n_used]
            .iter()
            .filter(|x| !x.is_nan())
            .fold((0.0, 0usize), |(s, c), x| (s + x, c + 1));
        if c > 0 {
            s / c as f64
        } else {
            0.0
        }
    };
    let (u, z): (Vec<Vec<f64>>, Vec<Vec<f64>>) = match opt.trim {
        Trim::None => (log.u.clone(), log.z.clone()),
        Trim::Mean => (
            log.u
                .iter()
                .map(|c| {
                    let m = mean(c);
                    c.iter().map(|v| v - m).collect()
                })
                .collect(),
            log.z
                .iter()
                .map(|c| {
                    let m = mean(c);
                    c.iter().map(|v| v - m).collect()
                })
                .collect(),
        ),
    };
    // Initial state: directly measured states from the first row.
    let x0 = initial_state(spec, &z, 0);
    let ferr = |e: ufss_flight::ident::IdentError| bad(format!("identifier: {e}"));
    let mut id = build(spec, &opt.id, &x0).map_err(ferr)?;
    let mut res = IdentifyResult {
        names: spec.parameters.iter().map(|p| p.name.clone()).collect(),
        outputs: spec.outputs.clone(),
        rejected_by_output: vec![0; nz],
        rejected_times: vec![Vec::new(); nz],
        reinit_times: vec![Vec::new(); nz],
        innovations: vec![Vec::with_capacity(n_used); nz],
        rows_used: n_used,
        rows_holdout: n - n_used,
        history: History {
            t: Vec::with_capacity(n_used),
            estimate: vec![Vec::with_capacity(n_used); np],
            sigma: vec![Vec::with_capacity(n_used); np],
        },
        ..Default::default()
    };
    let mut zrow = vec![0.0; nz];
    let mut urow = vec![0.0; nu];
    let mut acc = vec![None; nz];
    let mut reinit = vec![false; nz];
    let (mut iy, mut is) = (vec![0.0; nz], vec![0.0; nz]);
    let mut est = vec![0.0; np];
    let mut sig = vec![0.0; np];
    let mut rejected_before = 0u64;
    'rows: for i in 0..n_used {
        if crate::cancel::requested() {
            return Err(bad("interrupted".into()));
        }
        if i > 0 && seg[i] != seg[i - 1] {
            rejected_before += id.rejected();
            id = match restart(spec, &opt.id, id.as_ref(), &z, i) {
                Ok(fresh) => fresh,
                Err(e) => {
                    res.failure = Some((log.t[i], format!("segment restart: {e}")));
                    break 'rows;
                }
            };
        } else if i > 0 {
            for (j, c) in u.iter().enumerate() {
                urow[j] = c[i - 1];
            }
            for _ in 0..(g[i] - g[i - 1]) {
                if let Err(e) = id.step(&urow) {
                    res.failure = Some((log.t[i], e.to_string()));
                    break 'rows;
                }
            }
        }
        for (j, c) in z.iter().enumerate() {
            zrow[j] = c[i];
        }
        if let Err(e) = id.measure(&zrow, &mut acc) {
            res.failure = Some((log.t[i], e.to_string()));
            break;
        }
        for (k, a) in acc.iter().enumerate() {
            if *a == Some(false) {
                res.rejected_by_output[k] += 1;
                res.rejected_times[k].push(log.t[i]);
            }
        }
        id.last_innovation(&mut iy, &mut is);
        for k in 0..nz {
            res.innovations[k].push(iy[k] / is[k].sqrt());
        }
        id.last_reinitialized(&mut reinit);
        for (k, r) in reinit.iter().enumerate() {
            if *r {
                res.reinit_times[k].push(log.t[i]);
            }
        }
        id.estimate(&mut est);
        id.sigma(&mut sig);
        res.history.t.push(log.t[i]);
        for k in 0..np {
            res.history.estimate[k].push(est[k]);
            res.history.sigma[k].push(sig[k]);
        }
    }
    id.estimate(&mut res.estimate);
    res.estimate.resize(np, 0.0);
    id.estimate(&mut res.estimate);
    res.sigma = vec![0.0; np];
    id.sigma(&mut res.sigma);
    res.covariance = vec![0.0; np * np];
    id.parameter_covariance(&mut res.covariance);
    res.rejected = rejected_before + id.rejected();
    if res.failure.is_none() {
        let grid = Grid { g: &g, seg: &seg };
        res.fit = fit(spec, log, &grid, &u, &z, &res.estimate, n_used, opt)?;
    }
    res.t = log.t.clone();
    res.measured = z;
    res.inputs = u;
    Ok(res)
}

/// Fine-step index of each row within its segment, and its segment number.
struct Grid<'a> {
    g: &'a [i64],
    seg: &'a [usize],
}

/// Fit metrics of the identified model (nominal A, B with the estimates inserted).
#[allow(clippy::too_many_arguments)]
fn fit(
    spec: &ModelSpec,
    log: &Log,
    grid: &Grid<'_>,
    u: &[Vec<f64>],
    z: &[Vec<f64>],
    estimate: &[f64],
    n_used: usize,
    opt: &RunOptions,
) -> Result<Fit, LogError> {
    let bad = |m: String| LogError {
        file: log.file.clone(),
        line: None,
        column: None,
        message: m,
    };
    let (nx, nu, nz) = (spec.nx(), spec.nu(), spec.nz());
    let n = log.t.len();
    let mut hat = spec.clone();
    for (p, v) in spec.parameters.iter().zip(estimate) {
        match p.entry.matrix {
            Matrix::A => hat.a[p.entry.row][p.entry.col] = *v,
            Matrix::B => hat.b[p.entry.row][p.entry.col] = *v,
        }
    }
    hat.parameters.clear();
    let cfg = IdConfig {
        scalar: Scalar::F64,
        covariance: Covariance::Ud,
        ..opt.id
    };
    let (g, seg) = (grid.g, grid.seg);
    let mut kf = build(&hat, &cfg, &initial_state(spec, z, 0))
        .map_err(|e| bad(format!("fit filter: {e}")))?;
    let mut phi = vec![0.0; nx * nx];
    let mut psi = vec![0.0; nx * nx];
    kf.transition(&mut phi, &mut psi);
    // Psi B by rows.
    let mut psib = vec![0.0; nx * nu];
    for i in 0..nx {
        for j in 0..nu {
            psib[i * nu + j] = (0..nx).map(|k| psi[i * nx + k] * hat.b[k][j]).sum();
        }
    }
    let propagate = |x: &mut Vec<f64>, uu: &[f64]| {
        let mut y = vec![0.0; nx];
        for i in 0..nx {
            let mut s = 0.0;
            for k in 0..nx {
                s += phi[i * nx + k] * x[k];
            }
            for j in 0..nu {
                s += psib[i * nu + j] * uu[j];
            }
            y[i] = s;
        }
        *x = y;
    };
    // Filtered states (posterior at each row), parameters frozen.
    let mut xs = vec![0.0; n * nx];
    let mut zrow = vec![0.0; nz];
    let mut urow = vec![0.0; nu];
    let mut acc = vec![None; nz];
    for i in 0..n {
        if i > 0 && seg[i] != seg[i - 1] {
            kf = build(&hat, &cfg, &initial_state(spec, z, i))
                .map_err(|e| bad(format!("fit filter: {e}")))?;
        } else if i > 0 {
            for (j, c) in u.iter().enumerate() {
                urow[j] = c[i - 1];
            }
            for _ in 0..(g[i] - g[i - 1]) {
                kf.step(&urow)
                    .map_err(|e| bad(format!("fit filter: {e}")))?;
            }
        }
        for (j, c) in z.iter().enumerate() {
            zrow[j] = c[i];
        }
        kf.measure(&zrow, &mut acc)
            .map_err(|e| bad(format!("fit filter: {e}")))?;
        kf.state(&mut xs[i * nx..(i + 1) * nx]);
    }
    let out = |x: &[f64], k: usize| -> f64 { (0..nx).map(|j| spec.h[k][j] * x[j]).sum() };
    // The input over the fine step that starts `step` steps after row r, as the identifier
    // takes it: the commands held (zero-order) and delayed by the model's input delay
    // (`ufss_flight::ident::delayed_input`), looking back through the rows of r's segment.
    let delay_steps = spec.input_delay_s / spec.dt();
    let held_input = |urow: &mut Vec<f64>, r: usize, step: i64| {
        let at = g[r] + step;
        for (q, c) in u.iter().enumerate() {
            urow[q] = delayed_input(
                |back| {
                    let want = at - back as i64;
                    let mut row = r;
                    while row > 0 && seg[row - 1] == seg[r] && g[row] > want {
                        row -= 1;
                    }
                    c[row]
                },
                delay_steps,
            );
        }
    };
    // k-step-ahead prediction.
    let h_steps = (opt.fit_horizon_s / spec.dt()).round().max(1.0) as i64;
    let mut pred = vec![vec![f64::NAN; n]; nz];
    let mut j = 0usize;
    for i in 0..n {
        let target = g[i] + h_steps;
        j = j.max(i);
        while j < n && seg[j] == seg[i] && g[j] < target {
            j += 1;
        }
        if j >= n {
            break;
        }
        if seg[j] != seg[i] || g[j] != target {
            continue;
        }
        let mut x = xs[i * nx..(i + 1) * nx].to_vec();
        for r in i..j {
            for step in 0..(g[r + 1] - g[r]) {
                held_input(&mut urow, r, step);
                propagate(&mut x, &urow);
            }
        }
        for (k, p) in pred.iter_mut().enumerate() {
            p[j] = out(&x, k);
        }
    }
    // Open-loop simulation over each part.
    let mut sim = vec![vec![f64::NAN; n]; nz];
    for (start, end) in [(0usize, n_used), (n_used, n)] {
        if start >= end {
            continue;
        }
        let mut x = xs[start * nx..(start + 1) * nx].to_vec();
        for r in start..end {
            if r > start && seg[r] != seg[r - 1] {
                // A new segment: the simulation restarts from the filtered state there.
                x = xs[r * nx..(r + 1) * nx].to_vec();
            } else if r > start {
                for step in 0..(g[r] - g[r - 1]) {
                    held_input(&mut urow, r - 1, step);
                    propagate(&mut x, &urow);
                }
            }
            for (k, s) in sim.iter_mut().enumerate() {
                s[r] = out(&x, k);
            }
        }
    }
    // The prediction of a held-out row starts from the filtered state `horizon` earlier, which
    // may lie in the identification part: it is still a prediction from past data only (as
    // MATLAB `compare`), so every held-out row is scored (scoring only rows whose window
    // starts in the hold-out left a few samples of a short tail, whose small spread about their
    // own mean made the fit meaningless: -356 % in issue #12).
    let first_holdout_pred = n_used;
    let mut f = Fit {
        horizon_s: h_steps as f64 * spec.dt(),
        ..Default::default()
    };
    for k in 0..nz {
        f.prediction_used
            .push(fit_percent(&z[k][..n_used], &pred[k][..n_used]));
        f.prediction_holdout.push(fit_percent(
            &z[k][first_holdout_pred..],
            &pred[k][first_holdout_pred..],
        ));
        f.simulation_used
            .push(fit_percent(&z[k][..n_used], &sim[k][..n_used]));
        f.simulation_holdout
            .push(fit_percent(&z[k][n_used..], &sim[k][n_used..]));
    }
    f.prediction = pred;
    f.simulation = sim;
    Ok(f)
}

/// Writes the parameter history as CSV: `t_s,<p>,<p>_sigma,...` (one row per log row).
pub fn write_history_csv(path: &std::path::Path, r: &IdentifyResult) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut head = vec!["t_s".to_string()];
    for n in &r.names {
        head.push(n.clone());
        head.push(format!("{n}_sigma"));
    }
    writeln!(w, "{}", head.join(","))?;
    for i in 0..r.history.t.len() {
        write!(w, "{}", r.history.t[i])?;
        for k in 0..r.names.len() {
            write!(
                w,
                ",{:e},{:e}",
                r.history.estimate[k][i], r.history.sigma[k][i]
            )?;
        }
        writeln!(w)?;
    }
    w.flush()
}

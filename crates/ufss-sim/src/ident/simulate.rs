//! A simulator of the identifier's linear model to make test data: process noise, sensor
//! noise, 12-bit quantization and wild points, from one seeded ChaCha generator per run.
//!
//! The truth is the model of seed paper eqs. (1)-(3) with u and w piecewise constant over the
//! step (eqs. (3b), (3d)), propagated exactly by Phi and Psi (eq. (4)). Row k holds t_k,
//! the input applied over [t_k, t_k + dt) and the measurement of x(t_k).

use super::dynid::transition;
use super::excitation::Excitation;
use super::model_file::ModelSpec;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use ufss_flight::ident::delayed_input;

/// Wild points: a fraction of one output's samples replaced by +-k sigma outliers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WildPoints {
    /// Output index.
    pub output: usize,
    /// Probability that a sample is wild.
    pub fraction: f64,
    /// Size of the outlier in sensor standard deviations (sign random).
    pub sigma_multiple: f64,
}

/// What to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Duration (s); rows at 0, dt, ..., < duration.
    pub duration_s: f64,
    /// Step (s); the model's Dt when `None`.
    pub dt_s: Option<f64>,
    /// Excitation per input (missing inputs are zero).
    pub excitation: Vec<Excitation>,
    /// Run seed.
    pub seed: u64,
    /// Process noise on (the model's).
    pub process_noise: bool,
    /// Sensor noise on.
    pub sensor_noise: bool,
    /// A/D quantization per output: full-scale range (lo, hi) over 2^bits codes; the sensor
    /// noise is then sqrt(sigma^2 - LSB^2 / 12) so that the total matches the model's sigma.
    pub quantization: Vec<Option<(f64, f64)>>,
    /// A/D word length (12 on the UFSS: "input-output data is 12 bits").
    pub bits: u32,
    /// Wild points.
    pub wild: Option<WildPoints>,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            duration_s: 600.0,
            dt_s: None,
            excitation: vec![Excitation::Square {
                amplitude: 2.0,
                period_s: 60.0,
            }],
            seed: 0,
            process_noise: true,
            sensor_noise: true,
            quantization: Vec::new(),
            bits: 12,
            wild: None,
        }
    }
}

/// Simulated data.
#[derive(Clone, Debug, PartialEq)]
pub struct SimData {
    /// Times (s).
    pub t: Vec<f64>,
    /// Inputs, one vector per input.
    pub u: Vec<Vec<f64>>,
    /// Measurements, one vector per output.
    pub z: Vec<Vec<f64>>,
    /// True states, one vector per state.
    pub x: Vec<Vec<f64>>,
    /// Whether each sample of the wild-point output was replaced.
    pub wild: Vec<bool>,
}

/// The full-scale ranges assumed for the UFSS sensors when quantizing the depth model's
/// outputs: depth a 1500 ft span (the operating depth range) centred on the trim depth (the
/// model's depth is a perturbation), pitch +-45 deg, pitch rate +-20 deg/s.
pub fn ufss_quantization(spec: &ModelSpec) -> Vec<Option<(f64, f64)>> {
    spec.outputs
        .iter()
        .map(|o| match o.as_str() {
            "depth" => Some((-750.0, 750.0)),
            "pitch" => Some((-45.0, 45.0)),
            "pitch_rate" => Some((-20.0, 20.0)),
            _ => None,
        })
        .collect()
}

/// Simulates `spec` (its nominal A, B are the truth); at least one row; an error when a
/// [`crate::cancel::requested`] stops it.
pub fn simulate(spec: &ModelSpec, opt: &SimOptions) -> Result<SimData, String> {
    let dt = opt.dt_s.unwrap_or(spec.dt());
    if !(dt.is_finite() && dt > 0.0) {
        return Err("dt_s must be finite and > 0".into());
    }
    if !(opt.duration_s.is_finite() && opt.duration_s >= 0.0) {
        return Err("duration_s must be finite and >= 0".into());
    }
    for (i, e) in opt.excitation.iter().enumerate() {
        e.validate().map_err(|m| format!("excitation {i}: {m}"))?;
    }
    if let Some(w) = &opt.wild {
        if w.output >= spec.nz() || !(0.0..=1.0).contains(&w.fraction) {
            return Err("wild points: output out of range or fraction outside [0, 1]".into());
        }
    }
    let n = (opt.duration_s / dt).round() as usize;
    if n == 0 {
        return Err(format!(
            "duration_s: {} s is less than one step of {dt} s; no data",
            opt.duration_s
        ));
    }
    let (nx, nu, nz) = (spec.nx(), spec.nu(), spec.nz());
    let (phi, psi) = transition(&spec.a, dt).map_err(|e| e.to_string())?;
    let u: Vec<Vec<f64>> = (0..nu)
        .map(|j| match opt.excitation.get(j) {
            Some(e) => e.samples(n, dt),
            None => vec![0.0; n],
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    let quant: Vec<Option<(f64, f64, f64)>> = (0..nz)
        .map(|i| {
            opt.quantization
                .get(i)
                .copied()
                .flatten()
                .map(|(lo, hi)| (lo, hi, (hi - lo) / (1u64 << opt.bits.min(52)) as f64))
        })
        .collect();
    let sensor_sigma: Vec<f64> = (0..nz)
        .map(|i| {
            let s = spec.measurement_sigma[i];
            match quant[i] {
                Some((_, _, lsb)) => (s * s - lsb * lsb / 12.0).max(0.0).sqrt(),
                None => s,
            }
        })
        .collect();
    let mut x = vec![0.0; nx];
    let mut data = SimData {
        t: Vec::with_capacity(n),
        u: u.clone(),
        z: vec![Vec::with_capacity(n); nz],
        x: vec![Vec::with_capacity(n); nx],
        wild: Vec::with_capacity(n),
    };
    for k in 0..n {
        if crate::cancel::requested() {
            return Err("interrupted".into());
        }
        data.t.push(k as f64 * dt);
        for i in 0..nx {
            data.x[i].push(x[i]);
        }
        let mut is_wild = false;
        for i in 0..nz {
            let truth: f64 = (0..nx).map(|j| spec.h[i][j] * x[j]).sum();
            let noise: f64 = if opt.sensor_noise {
                rng.sample::<f64, _>(StandardNormal)
            } else {
                0.0
            };
            let mut zi = truth + sensor_sigma[i] * noise;
            if let Some(w) = &opt.wild {
                if w.output == i && rng.random::<f64>() < w.fraction {
                    let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                    zi = truth + sign * w.sigma_multiple * spec.measurement_sigma[i];
                    is_wild = true;
                }
            }
            if let Some((lo, hi, lsb)) = quant[i] {
                zi = (lo + ((zi - lo) / lsb).round() * lsb).clamp(lo, hi);
            }
            data.z[i].push(zi);
        }
        data.wild.push(is_wild);
        // x(t_{k+1}) = Phi x + Psi (B u + Gamma w), u the held command delayed by the model's
        // input delay (ufss_flight::ident::delayed_input, as the identifier takes it).
        let mut f = vec![0.0; nx];
        let delivered: Vec<f64> = (0..nu)
            .map(|j| delayed_input(|back| u[j][k.saturating_sub(back)], spec.input_delay_s / dt))
            .collect();
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = (0..nu).map(|j| spec.b[i][j] * delivered[j]).sum();
        }
        if opt.process_noise {
            for &(state, sigma) in &spec.process_noise {
                f[state] += sigma * rng.sample::<f64, _>(StandardNormal);
            }
        }
        let next: Vec<f64> = (0..nx)
            .map(|i| (0..nx).map(|j| phi[i][j] * x[j] + psi[i][j] * f[j]).sum())
            .collect();
        x = next;
    }
    Ok(data)
}

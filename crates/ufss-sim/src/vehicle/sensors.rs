//! Sensors between the vehicle and the command-and-control computer: analog sensors through
//! a 12-bit A/D converter (noise, bias, rate, range, dropouts, wild points), an OMEGA
//! receiver that fixes only near the surface after a settling time with hours-correlated
//! 1-2 nmi error, and a GPS option, and the battery monitor's A/D channel. One seeded ChaCha
//! generator per run for the sensors of the paper's suite, and one of its own (derived from the
//! same seed) for the battery monitor, so adding or changing it leaves the other sensors'
//! noise as it was.
use super::dynamics::idx;
use super::sim::Simulator;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use ufss_flight::units::{FT, KN, NMI};

/// What an analog channel measures: the CCS's sensor channel it feeds.
pub use ufss_flight::ccs::Sensor;

/// One analog sensor and its A/D channel.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogSpec {
    /// Channel name.
    pub name: &'static str,
    /// Unit (SI).
    pub unit: &'static str,
    /// Measured quantity: the CCS channel it feeds.
    pub quantity: Sensor,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// White-noise standard deviation (SI).
    pub noise_sd: f64,
    /// Constant bias (SI).
    pub bias: f64,
    /// A/D input range [lo, hi] (SI); values outside clip.
    pub range: (f64, f64),
    /// A/D resolution (bits); 0 disables quantization.
    pub bits: u32,
    /// Probability that a sample is missing (reported as NaN).
    pub dropout_prob: f64,
    /// Probability that a sample is a wild point.
    pub wild_prob: f64,
    /// Wild-point size (SI, sign random).
    pub wild_size: f64,
}

/// Circular error probable per one-sigma error of a circular normal error (CEP = 1.1774 sigma).
pub const CEP_PER_SIGMA: f64 = 1.1774;

/// A position-fix receiver (OMEGA or GPS).
#[derive(Debug, Clone, PartialEq)]
pub struct FixSpec {
    /// Name.
    pub name: &'static str,
    /// Fixes only while the antenna (body origin) is shallower than this (m).
    pub max_depth_m: f64,
    /// ... continuously for this long first (s).
    pub settle_s: f64,
    /// One fix every (s).
    pub interval_s: f64,
    /// Error standard deviation per axis (m); CEP = 1.1774 sigma.
    pub sigma_m: f64,
    /// Error correlation time (s), first-order Gauss-Markov; 0 = white.
    pub correlation_s: f64,
}

impl FixSpec {
    /// OMEGA: fixes within 3 ft of the surface after 120 s, every 10 s, 1.5 nmi CEP,
    /// correlated over 6 h (diurnal propagation errors).
    pub fn omega() -> Self {
        Self {
            name: "omega",
            max_depth_m: 0.9144 + 0.61,
            settle_s: 120.0,
            interval_s: 10.0,
            sigma_m: 1.5 * NMI / CEP_PER_SIGMA,
            correlation_s: 6.0 * 3600.0,
        }
    }

    /// GPS: fixes at the surface after 30 s, every 1 s, about 3 m CEP, 60 s correlation.
    pub fn gps() -> Self {
        Self {
            name: "gps",
            max_depth_m: 0.61 + 0.3,
            settle_s: 30.0,
            interval_s: 1.0,
            sigma_m: 3.0 / CEP_PER_SIGMA,
            correlation_s: 60.0,
        }
    }
}

/// Which sensor a [`FaultWindow`] acts on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultTarget {
    /// Every analog channel measuring this quantity.
    Analog(Sensor),
    /// Every position-fix receiver.
    Fixes,
}

/// What a [`FaultWindow`] does to the samples in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// No sample (analog: NaN; receiver: no fix, and its settling time starts again when
    /// the window ends).
    Dropout,
    /// Wild points: this offset (SI) added to every analog sample before the A/D (then
    /// clipped to the A/D range like any other value). No effect on a receiver.
    Offset(f64),
    /// A broken converter: every analog sample is non-finite (NaN) yet arrives flagged valid
    /// (the CCS must screen it by value, not by flag; see [`SensorSuite::reads_valid_nan`]).
    /// A dropout window over the same time wins (the sample is then flagged missing).
    Nan,
    /// A burst of wild points: each analog sample is, with `probability`, moved by `size`
    /// (SI) of random sign before the A/D, drawn from the channel's seeded generator (so a
    /// run replays bit for bit; the draws are taken only inside the window).
    Wild {
        /// Probability per sample (0..1).
        probability: f64,
        /// Size (SI, sign random).
        size: f64,
    },
}

impl FaultKind {
    /// The kind's name in scenario files (`kind = "..."`).
    pub const fn name(&self) -> &'static str {
        match self {
            FaultKind::Dropout => "dropout",
            FaultKind::Offset(_) => "offset",
            FaultKind::Nan => "nan",
            FaultKind::Wild { .. } => "wild",
        }
    }
}

/// A fault injected over `start_s <= t < end_s` (mission time; `end_s` infinite: to the end
/// of the run), on top of the random dropouts and wild points of the specs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultWindow {
    /// The sensor.
    pub target: FaultTarget,
    /// Start (s).
    pub start_s: f64,
    /// End (s, exclusive).
    pub end_s: f64,
    /// The fault.
    pub kind: FaultKind,
}

impl FaultWindow {
    /// Whether the window holds at mission time `t` (s).
    pub fn active(&self, t: f64) -> bool {
        self.start_s <= t && t < self.end_s
    }
}

/// The sensor suite of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorConfig {
    /// Analog channels (the paper's suite; one generator).
    pub analog: Vec<AnalogSpec>,
    /// The battery monitor's channel (state of charge, [`Sensor::Battery`]), sampled with a
    /// generator of its own; `None`: no monitor (the CCS reads no battery).
    pub battery: Option<AnalogSpec>,
    /// Position-fix receivers.
    pub fixes: Vec<FixSpec>,
    /// Injected fault windows (empty: none).
    pub faults: Vec<FaultWindow>,
}

impl SensorConfig {
    /// The UFSS suite (paper, Fig. 2): speed log, compass, pressure depth, pitch and roll,
    /// three rate gyros, all through the 12-bit A/D at 1 Hz (the CCS rate), and OMEGA.
    pub fn ufss() -> Self {
        let d = std::f64::consts::PI / 180.0;
        let a = |name, unit, quantity, noise_sd, range: (f64, f64)| AnalogSpec {
            name,
            unit,
            quantity,
            rate_hz: 1.0,
            noise_sd,
            bias: 0.0,
            range,
            bits: 12,
            dropout_prob: 0.0,
            wild_prob: 0.0,
            wild_size: 0.0,
        };
        Self {
            analog: vec![
                a("speed_log", "m/s", Sensor::Speed, 0.02, (0.0, 10.0 * KN)),
                a(
                    "compass",
                    "rad",
                    Sensor::Heading,
                    0.5 * d,
                    (0.0, 2.0 * std::f64::consts::PI),
                ),
                a("depth_gauge", "m", Sensor::Depth, 0.1, (0.0, 2000.0 * FT)),
                a(
                    "pitch",
                    "rad",
                    Sensor::Pitch,
                    0.1 * d,
                    (-45.0 * d, 45.0 * d),
                ),
                a("roll", "rad", Sensor::Roll, 0.1 * d, (-45.0 * d, 45.0 * d)),
                a(
                    "roll_rate",
                    "rad/s",
                    Sensor::RollRate,
                    0.05 * d,
                    (-10.0 * d, 10.0 * d),
                ),
                a(
                    "pitch_rate",
                    "rad/s",
                    Sensor::PitchRate,
                    0.05 * d,
                    (-10.0 * d, 10.0 * d),
                ),
                a(
                    "yaw_rate",
                    "rad/s",
                    Sensor::YawRate,
                    0.05 * d,
                    (-10.0 * d, 10.0 * d),
                ),
            ],
            battery: Some(AnalogSpec::battery_monitor()),
            fixes: vec![FixSpec::omega()],
            faults: Vec::new(),
        }
    }
}

impl AnalogSpec {
    /// The battery monitor: state of charge through the 12-bit A/D over 0..1 at 1 Hz, with
    /// 0.5 % noise (a coulomb-counting monitor's reading, not truth).
    pub fn battery_monitor() -> Self {
        Self {
            name: "battery_monitor",
            unit: "1",
            quantity: Sensor::Battery,
            rate_hz: 1.0,
            noise_sd: 0.005,
            bias: 0.0,
            range: (0.0, 1.0),
            bits: 12,
            dropout_prob: 0.0,
            wild_prob: 0.0,
            wild_size: 0.0,
        }
    }
}

/// Quantize `v` through a `bits`-bit converter over `[lo, hi]` (clipping at the ends):
/// `code = round((v - lo) / (hi - lo) (2^bits - 1))`.
pub fn quantize(v: f64, lo: f64, hi: f64, bits: u32) -> f64 {
    let c = v.clamp(lo, hi);
    if bits == 0 {
        return c;
    }
    let levels = ((1u64 << bits) - 1) as f64;
    let code = ((c - lo) / (hi - lo) * levels).round();
    lo + code * (hi - lo) / levels
}

/// One channel's samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Channel {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Values (NaN: dropout).
    pub v: Vec<f64>,
}

/// A position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    /// Time (s).
    pub t: f64,
    /// Measured north, east (m, local NED origin).
    pub north: f64,
    /// East (m).
    pub east: f64,
}

/// Mixed into the run's seed for the battery monitor's generator.
const BATTERY_SEED_MIX: u64 = 0xBA77_E2F0_0D5E_ED01;

/// Running sensors: configuration and state (next sample times, fix error processes).
#[derive(Debug, Clone)]
pub struct SensorSuite {
    /// Configuration.
    pub config: SensorConfig,
    rng: ChaCha8Rng,
    battery_rng: ChaCha8Rng,
    next: Vec<f64>,
    battery_next: f64,
    fix_err: Vec<[f64; 2]>,
    fix_err_t: Vec<f64>,
    shallow_since: Vec<Option<f64>>,
    next_fix: Vec<f64>,
    /// Analog samples, one channel per sensor of `config.analog`.
    pub channels: Vec<Channel>,
    /// The battery monitor's samples (empty without one).
    pub battery: Channel,
    /// Fixes, per receiver.
    pub fixes: Vec<Vec<Fix>>,
}

fn channel_of(a: &AnalogSpec) -> Channel {
    Channel {
        name: a.name.into(),
        unit: a.unit.into(),
        ..Channel::default()
    }
}

/// One A/D sample of `a` at `t` from the true value: bias, noise and random wild points from
/// `rng`, the fault windows acting on the channel, a compass wrapped to one turn, the
/// converter, random dropouts (NaN).
fn sample_analog(
    a: &AnalogSpec,
    truth: f64,
    t: f64,
    faults: &[FaultWindow],
    rng: &mut ChaCha8Rng,
) -> f64 {
    let mut v = truth + a.bias;
    v += a.noise_sd * rng.sample::<f64, _>(StandardNormal);
    if a.wild_prob > 0.0 && rng.random::<f64>() < a.wild_prob {
        v += if rng.random::<bool>() {
            a.wild_size
        } else {
            -a.wild_size
        };
    }
    let (mut dropped, mut broken) = (false, false);
    for w in faults
        .iter()
        .filter(|w| w.target == FaultTarget::Analog(a.quantity) && w.active(t))
    {
        match w.kind {
            FaultKind::Offset(o) => v += o,
            FaultKind::Dropout => dropped = true,
            FaultKind::Nan => broken = true,
            FaultKind::Wild { probability, size } => {
                if rng.random::<f64>() < probability {
                    v += if rng.random::<bool>() { size } else { -size };
                }
            }
        }
    }
    if a.quantity.is_bearing() {
        v = v.rem_euclid(2.0 * std::f64::consts::PI);
    }
    let mut out = quantize(v, a.range.0, a.range.1, a.bits);
    if a.dropout_prob > 0.0 && rng.random::<f64>() < a.dropout_prob {
        out = f64::NAN;
    }
    if dropped || broken {
        out = f64::NAN;
    }
    out
}

impl SensorSuite {
    /// New suite; the same (config, seed) gives the same samples.
    pub fn new(config: SensorConfig, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let fix_err = config
            .fixes
            .iter()
            .map(|f| {
                [
                    f.sigma_m * rng.sample::<f64, _>(StandardNormal),
                    f.sigma_m * rng.sample::<f64, _>(StandardNormal),
                ]
            })
            .collect();
        let n = config.analog.len();
        let m = config.fixes.len();
        Self {
            channels: config.analog.iter().map(channel_of).collect(),
            battery: config.battery.as_ref().map(channel_of).unwrap_or_default(),
            fixes: vec![Vec::new(); m],
            next: vec![0.0; n],
            battery_next: 0.0,
            fix_err,
            fix_err_t: vec![0.0; m],
            shallow_since: vec![None; m],
            next_fix: vec![0.0; m],
            rng,
            battery_rng: ChaCha8Rng::seed_from_u64(seed ^ BATTERY_SEED_MIX),
            config,
        }
    }

    /// The true value of what `q` measures.
    fn truth(q: Sensor, s: &Simulator) -> f64 {
        let x = s.state();
        match q {
            Sensor::Speed => s.speed(),
            Sensor::Heading => x[idx::YAW].rem_euclid(2.0 * std::f64::consts::PI),
            Sensor::Depth => x[idx::DEPTH],
            Sensor::Pitch => x[idx::PITCH],
            Sensor::Roll => x[idx::ROLL],
            Sensor::RollRate => x[idx::P],
            Sensor::PitchRate => x[idx::Q],
            Sensor::YawRate => x[idx::R],
            Sensor::Battery => s.soc(),
        }
    }

    /// Whether the samples of the channels measuring `q` at mission time `t` arrive flagged
    /// valid though non-finite: a [`FaultKind::Nan`] window holds and no dropout window does
    /// (a random dropout inside the window is then reported as the broken converter's NaN).
    pub fn reads_valid_nan(&self, q: Sensor, t: f64) -> bool {
        let on = |k: FaultKind| {
            self.config
                .faults
                .iter()
                .any(|w| w.target == FaultTarget::Analog(q) && w.kind == k && w.active(t))
        };
        on(FaultKind::Nan) && !on(FaultKind::Dropout)
    }

    /// Take the samples due at the simulator's time.
    pub fn sample(&mut self, s: &Simulator) {
        let t = s.t();
        for (i, a) in self.config.analog.iter().enumerate() {
            if t + 1e-9 < self.next[i] || a.rate_hz <= 0.0 {
                continue;
            }
            self.next[i] += 1.0 / a.rate_hz;
            let v = sample_analog(
                a,
                Self::truth(a.quantity, s),
                t,
                &self.config.faults,
                &mut self.rng,
            );
            self.channels[i].t.push(t);
            self.channels[i].v.push(v);
        }
        if let Some(a) = &self.config.battery {
            if t + 1e-9 >= self.battery_next && a.rate_hz > 0.0 {
                self.battery_next += 1.0 / a.rate_hz;
                let v = sample_analog(
                    a,
                    Self::truth(a.quantity, s),
                    t,
                    &self.config.faults,
                    &mut self.battery_rng,
                );
                self.battery.t.push(t);
                self.battery.v.push(v);
            }
        }
        self.sample_fixes(s);
    }

    /// The receivers' fixes due at the simulator's time.
    fn sample_fixes(&mut self, s: &Simulator) {
        let t = s.t();
        let x = s.state();
        let fixes_out =
            self.config.faults.iter().any(|w| {
                w.target == FaultTarget::Fixes && w.kind == FaultKind::Dropout && w.active(t)
            });
        for (k, f) in self.config.fixes.iter().enumerate() {
            if x[idx::DEPTH] <= f.max_depth_m && !fixes_out {
                let since = *self.shallow_since[k].get_or_insert(t);
                if t - since >= f.settle_s && t + 1e-9 >= self.next_fix[k] {
                    self.next_fix[k] = t + f.interval_s;
                    // Advance the Gauss-Markov error to t (exact discretization).
                    let dt = t - self.fix_err_t[k];
                    let m = if f.correlation_s > 0.0 {
                        (-dt / f.correlation_s).exp()
                    } else {
                        0.0
                    };
                    let q = f.sigma_m * (1.0 - m * m).sqrt();
                    for e in self.fix_err[k].iter_mut() {
                        *e = m * *e + q * self.rng.sample::<f64, _>(StandardNormal);
                    }
                    self.fix_err_t[k] = t;
                    self.fixes[k].push(Fix {
                        t,
                        north: x[idx::NORTH] + self.fix_err[k][0],
                        east: x[idx::EAST] + self.fix_err[k][1],
                    });
                }
            } else {
                self.shallow_since[k] = None;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twelve_bit_quantization_has_4096_levels() {
        let (lo, hi) = (0.0, 4095.0);
        assert_eq!(quantize(1.4, lo, hi, 12), 1.0);
        assert_eq!(quantize(1.6, lo, hi, 12), 2.0);
        assert_eq!(quantize(5000.0, lo, hi, 12), 4095.0);
        assert_eq!(quantize(-3.0, lo, hi, 12), 0.0);
        let step = 100.0 / 4095.0;
        let q = quantize(37.0, 0.0, 100.0, 12);
        assert!((q - 37.0).abs() <= 0.5 * step + 1e-12);
    }
}

//! Excitation signals for identification experiments: the seed paper's square wave ("we admit
//! to using square wave control inputs to excite the vehicle dynamics"), a maximum-length PRBS
//! and a Schroeder-phased multisine.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An input signal u(t) for one input channel (units of that input).
#[derive(Clone, Debug, PartialEq)]
pub enum Excitation {
    /// +-amplitude square wave of the given period, starting high (seed paper, Fig. 10).
    Square {
        /// Amplitude.
        amplitude: f64,
        /// Period (s).
        period_s: f64,
    },
    /// Maximum-length pseudo-random binary sequence of +-amplitude from a Fibonacci LFSR of
    /// `order` bits (period 2^order - 1 bits), each bit held `bit_s` seconds; the power is flat
    /// to about 0.44 / bit_s Hz (Ljung 1999, sec. 13.3).
    Prbs {
        /// Amplitude.
        amplitude: f64,
        /// Bit duration (s): sets the band.
        bit_s: f64,
        /// Register length, 2..=16.
        order: u32,
        /// Initial register state (non-zero after masking).
        seed: u64,
    },
    /// Sum of `tones` cosines equally spaced in [f_min_hz, f_max_hz] with Schroeder phases
    /// (Schroeder 1970, low crest factor), scaled so that the peak is `amplitude`.
    Multisine {
        /// Peak amplitude.
        amplitude: f64,
        /// Lowest tone (Hz).
        f_min_hz: f64,
        /// Highest tone (Hz).
        f_max_hz: f64,
        /// Number of tones (>= 1).
        tones: usize,
    },
    /// Zero input.
    Zero,
}

/// Taps (1-based bit positions) of maximal-length Fibonacci LFSRs (Xilinx XAPP 052 table).
const TAPS: [(u32, &[u32]); 15] = [
    (2, &[2, 1]),
    (3, &[3, 2]),
    (4, &[4, 3]),
    (5, &[5, 3]),
    (6, &[6, 5]),
    (7, &[7, 6]),
    (8, &[8, 6, 5, 4]),
    (9, &[9, 5]),
    (10, &[10, 7]),
    (11, &[11, 9]),
    (12, &[12, 6, 4, 1]),
    (13, &[13, 4, 3, 1]),
    (14, &[14, 5, 3, 1]),
    (15, &[15, 14]),
    (16, &[16, 15, 13, 4]),
];

impl Excitation {
    /// Checks the settings; the message names the bad option.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |v: f64, n: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{n} must be finite and > 0"))
            }
        };
        match *self {
            Excitation::Square {
                amplitude,
                period_s,
            } => {
                pos(amplitude.abs().max(f64::MIN_POSITIVE), "amplitude")?;
                pos(period_s, "period_s")
            }
            Excitation::Prbs { bit_s, order, .. } => {
                pos(bit_s, "bit_s")?;
                if !(2..=16).contains(&order) {
                    return Err("order must be in 2..=16".into());
                }
                Ok(())
            }
            Excitation::Multisine {
                f_min_hz,
                f_max_hz,
                tones,
                ..
            } => {
                pos(f_min_hz, "f_min_hz")?;
                pos(f_max_hz, "f_max_hz")?;
                if f_max_hz < f_min_hz {
                    return Err("f_max_hz must be >= f_min_hz".into());
                }
                if tones == 0 {
                    return Err("tones must be >= 1".into());
                }
                Ok(())
            }
            Excitation::Zero => Ok(()),
        }
    }

    /// The signal sampled at t_k = k dt, k = 0..n (held over each step).
    pub fn samples(&self, n: usize, dt: f64) -> Vec<f64> {
        match *self {
            Excitation::Square {
                amplitude,
                period_s,
            } => (0..n)
                .map(|k| {
                    let phase = (k as f64 * dt / period_s).fract();
                    if phase < 0.5 {
                        amplitude
                    } else {
                        -amplitude
                    }
                })
                .collect(),
            Excitation::Prbs {
                amplitude,
                bit_s,
                order,
                seed,
            } => {
                let taps = TAPS
                    .iter()
                    .find(|t| t.0 == order)
                    .map(|t| t.1)
                    .unwrap_or(&[2, 1]);
                let mask = (1u32 << order) - 1;
                let mut reg = (seed as u32) & mask;
                if reg == 0 {
                    reg = 1;
                }
                let mut out = Vec::with_capacity(n);
                let mut bit_index = u64::MAX;
                let mut level = amplitude;
                for k in 0..n {
                    let b = (k as f64 * dt / bit_s).floor() as u64;
                    while bit_index == u64::MAX || bit_index < b {
                        let fb = taps.iter().fold(0u32, |a, &t| a ^ ((reg >> (t - 1)) & 1));
                        reg = ((reg << 1) | fb) & mask;
                        level = if reg & 1 == 1 { amplitude } else { -amplitude };
                        bit_index = if bit_index == u64::MAX {
                            0
                        } else {
                            bit_index + 1
                        };
                    }
                    out.push(level);
                }
                out
            }
            Excitation::Multisine {
                amplitude,
                f_min_hz,
                f_max_hz,
                tones,
            } => {
                let tones = tones.max(1);
                let freqs: Vec<f64> = (0..tones)
                    .map(|i| {
                        if tones == 1 {
                            f_min_hz
                        } else {
                            f_min_hz + (f_max_hz - f_min_hz) * i as f64 / (tones - 1) as f64
                        }
                    })
                    .collect();
                let nt = tones as f64;
                let mut out: Vec<f64> = (0..n)
                    .map(|k| {
                        let t = k as f64 * dt;
                        freqs
                            .iter()
                            .enumerate()
                            .map(|(i, f)| {
                                let i1 = (i + 1) as f64;
                                let phase = -std::f64::consts::PI * i1 * (i1 - 1.0) / nt;
                                (2.0 * std::f64::consts::PI * f * t + phase).cos()
                            })
                            .sum()
                    })
                    .collect();
                let peak = out.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if peak > 0.0 {
                    for v in out.iter_mut() {
                        *v *= amplitude / peak;
                    }
                }
                out
            }
            Excitation::Zero => vec![0.0; n],
        }
    }
}

/// A random PRBS seed from a run seed (so a campaign stays reproducible from its seed).
pub fn prbs_seed(run_seed: u64) -> u64 {
    ChaCha8Rng::seed_from_u64(run_seed ^ 0x5052_4253).random::<u64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_wave_levels_and_period() {
        let s = Excitation::Square {
            amplitude: 5.0,
            period_s: 60.0,
        }
        .samples(120, 1.0);
        assert!(s[..30].iter().all(|&v| v == 5.0));
        assert!(s[30..60].iter().all(|&v| v == -5.0));
        assert_eq!(s[60], 5.0);
    }

    #[test]
    fn prbs_is_maximal_length() {
        for order in 2..=10u32 {
            let n = (1usize << order) - 1;
            let s = Excitation::Prbs {
                amplitude: 1.0,
                bit_s: 1.0,
                order,
                seed: 1,
            }
            .samples(2 * n, 1.0);
            assert_eq!(&s[..n], &s[n..], "period of order {order}");
            let ones = s[..n].iter().filter(|&&v| v > 0.0).count();
            assert_eq!(ones, n.div_ceil(2), "an m-sequence has 2^(n-1) ones");
            for p in 1..n {
                assert_ne!(&s[..n], &s[p..p + n], "order {order} shorter period {p}");
            }
        }
    }

    #[test]
    fn multisine_peak_and_band() {
        let s = Excitation::Multisine {
            amplitude: 3.0,
            f_min_hz: 0.01,
            f_max_hz: 0.1,
            tones: 10,
        }
        .samples(1000, 1.0);
        let peak = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((peak - 3.0).abs() < 1e-12);
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        assert!(mean.abs() < 0.3);
    }
}

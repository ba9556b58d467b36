//! Designed probing signals for identification (issue #10 item 11): steady level flight
//! excites the depth/pitch and heading dynamics little, so a mission may superpose a small
//! square wave or pseudo-random binary sequence (PRBS) on the elevator or rudder command of
//! chosen legs. The signal is a pure function of the time since the leg (or timed segment)
//! began: no state, no allocation, the same value in f32 and f64 flight builds.
//!
//! - Square wave: `+a` over the first half of each period, `-a` over the second.
//! - PRBS: `+a` or `-a` held for one bit time, the bits those of a maximal-length linear
//!   feedback shift register of `n` bits (period `2^n - 1` bits). The register is the Galois
//!   form of a primitive polynomial `p(x)` of degree `n` ([`PRBS_POLYNOMIALS`], with its
//!   source; the tests check each one's period is `2^n - 1`). The state after `k`
//!   bits is `seed(x) x^k mod p(x)` over GF(2), found by square-and-multiply in `O(n log k)`
//!   operations, so the bit at any time is computed directly, whatever the leg's length.
//!
//! A PRBS of `n` bits and bit time `T_b` has a flat spectrum up to about `1 / (3 T_b)` and
//! repeats after `(2^n - 1) T_b`; choose `T_b` near the time constant to be identified (the
//! depth loop's is tens of seconds at 5 kn) and `n` so the period is longer than the leg
//! (Ljung 1999, section 13.3).

use crate::Real;
use num_traits::Float;

/// The fin channel a probe is added to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// The elevator command (depth/pitch loop).
    Elevator,
    /// The rudder command (heading loop).
    Rudder,
}

/// The waveform of a probe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Signal {
    /// A square wave of the given period (s).
    Square {
        /// Period (s), over 0.
        period_s: f64,
    },
    /// A maximal-length PRBS.
    Prbs {
        /// Bit time (s), over 0.
        bit_s: f64,
        /// Register length n, [`PRBS_MIN_BITS`] to [`PRBS_MAX_BITS`].
        register: u8,
        /// Initial register contents, 1 to `2^n - 1` (not 0: the all-zero state is fixed).
        seed: u32,
    },
}

/// A probing signal on one fin channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// The channel.
    pub channel: Channel,
    /// The waveform.
    pub signal: Signal,
    /// Amplitude (rad), over 0 and at most [`MAX_AMPLITUDE_RAD`].
    pub amplitude_rad: f64,
}

/// The largest probe amplitude a mission may ask for, in degrees (the fins' limit is 25 deg;
/// a probe is a small perturbation, not a manoeuvre).
pub const MAX_AMPLITUDE_DEG: f64 = 10.0;
/// [`MAX_AMPLITUDE_DEG`] in radians.
pub const MAX_AMPLITUDE_RAD: f64 = MAX_AMPLITUDE_DEG.to_radians();
/// The longest square-wave period or PRBS bit time, 1 h.
pub const MAX_TIME_S: f64 = 3600.0;
/// The shortest PRBS register.
pub const PRBS_MIN_BITS: u8 = 3;
/// The longest PRBS register.
pub const PRBS_MAX_BITS: u8 = 16;

/// Primitive polynomials over GF(2) for register lengths 3 to 16, as the bit masks of their
/// terms below `x^n` (e.g. n = 7: `x^7 + x^6 + 1`, mask `0x41`). Index `n - PRBS_MIN_BITS`.
/// Source: the table "example polynomials for maximal LFSRs" of the Wikipedia article
/// "Linear-feedback shift register" (n = 3 to 11, 15 and 16 are also the tap sets of Xilinx
/// XAPP052, Table 3); `tests::polynomials_are_maximal_length` checks every one.
pub const PRBS_POLYNOMIALS: [u32; (PRBS_MAX_BITS - PRBS_MIN_BITS + 1) as usize] = [
    0x5,    // 3: x^3 + x^2 + 1
    0x9,    // 4: x^4 + x^3 + 1
    0x9,    // 5: x^5 + x^3 + 1
    0x21,   // 6: x^6 + x^5 + 1
    0x41,   // 7: x^7 + x^6 + 1
    0x71,   // 8: x^8 + x^6 + x^5 + x^4 + 1
    0x21,   // 9: x^9 + x^5 + 1
    0x81,   // 10: x^10 + x^7 + 1
    0x201,  // 11: x^11 + x^9 + 1
    0xC11,  // 12: x^12 + x^11 + x^10 + x^4 + 1
    0x1901, // 13: x^13 + x^12 + x^11 + x^8 + 1
    0x3005, // 14: x^14 + x^13 + x^12 + x^2 + 1
    0x4001, // 15: x^15 + x^14 + 1
    0xA011, // 16: x^16 + x^15 + x^13 + x^4 + 1
];

/// What is wrong with a probe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProbeError {
    /// The amplitude is not over 0 and at most [`MAX_AMPLITUDE_RAD`].
    Amplitude,
    /// The period or bit time is not over 0 and at most [`MAX_TIME_S`].
    Time,
    /// The register length is outside [`PRBS_MIN_BITS`]..=[`PRBS_MAX_BITS`].
    Register,
    /// The seed is 0 or does not fit the register.
    Seed,
}

impl core::fmt::Display for ProbeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ProbeError::Amplitude => write!(f, "the amplitude must be over 0 and at most 10 deg"),
            ProbeError::Time => {
                write!(
                    f,
                    "the period or bit time must be over 0 and at most 3600 s"
                )
            }
            ProbeError::Register => write!(
                f,
                "the PRBS register must have {PRBS_MIN_BITS} to {PRBS_MAX_BITS} bits"
            ),
            ProbeError::Seed => write!(f, "the PRBS seed must be 1 to 2^register - 1"),
        }
    }
}

impl Probe {
    /// Checks the amplitude, the times, the register and the seed.
    pub fn validate(&self) -> Result<(), ProbeError> {
        let a = self.amplitude_rad;
        if !(a.is_finite() && a > 0.0 && a <= MAX_AMPLITUDE_RAD) {
            return Err(ProbeError::Amplitude);
        }
        let time_ok = |t: f64| t.is_finite() && t > 0.0 && t <= MAX_TIME_S;
        match self.signal {
            Signal::Square { period_s } if !time_ok(period_s) => Err(ProbeError::Time),
            Signal::Prbs { bit_s, .. } if !time_ok(bit_s) => Err(ProbeError::Time),
            Signal::Prbs { register, .. }
                if !(PRBS_MIN_BITS..=PRBS_MAX_BITS).contains(&register) =>
            {
                Err(ProbeError::Register)
            }
            Signal::Prbs { register, seed, .. } if seed == 0 || seed >> register != 0 => {
                Err(ProbeError::Seed)
            }
            _ => Ok(()),
        }
    }

    /// The probe's value (rad) `t` seconds after its leg began: `+-amplitude`; 0 for a
    /// negative or non-finite `t` and for an invalid probe.
    pub fn value<T: Real>(&self, t: T) -> T {
        let t = t.wide();
        if !(t.is_finite() && t >= 0.0) || self.validate().is_err() {
            return T::zero();
        }
        let high = match self.signal {
            Signal::Square { period_s } => {
                let phase = t / period_s - Float::floor(t / period_s);
                phase < 0.5
            }
            Signal::Prbs {
                bit_s,
                register,
                seed,
            } => prbs_bit(register, seed, bit_index(t, bit_s, register)),
        };
        let a = T::lit(self.amplitude_rad);
        if high {
            a
        } else {
            -a
        }
    }
}

/// The bit number at time `t` (>= 0), reduced modulo the register's period `2^n - 1`.
fn bit_index(t: f64, bit_s: f64, n: u8) -> u64 {
    let period = (1u64 << n) - 1;
    // Exact for any t the f64 can count in bits (the cast saturates beyond u64).
    let k = Float::floor(t / bit_s) as u64;
    k % period
}

/// The PRBS's bit `k`: the top bit of the Galois register `seed(x) x^k mod p(x)`.
pub fn prbs_bit(n: u8, seed: u32, k: u64) -> bool {
    let Some(&taps) = PRBS_POLYNOMIALS.get(usize::from(n.wrapping_sub(PRBS_MIN_BITS))) else {
        return false;
    };
    let state = mulmod(seed, powmod(k, n, taps), n, taps);
    (state >> (n - 1)) & 1 == 1
}

/// `x^k mod p(x)` by square-and-multiply.
fn powmod(mut k: u64, n: u8, taps: u32) -> u32 {
    let mut result = 1u32;
    let mut base = 2u32 % (1 << n); // x (n >= 3, so x is already reduced)
    while k > 0 {
        if k & 1 == 1 {
            result = mulmod(result, base, n, taps);
        }
        base = mulmod(base, base, n, taps);
        k >>= 1;
    }
    result
}

/// `a(x) b(x) mod p(x)` over GF(2), `p(x) = x^n + taps(x)`, for `a, b` of degree < n.
fn mulmod(a: u32, mut b: u32, n: u8, taps: u32) -> u32 {
    let top = 1u32 << (n - 1);
    let mask = (1u32 << n) - 1;
    let mut acc = 0u32;
    let mut a = a & mask;
    while b != 0 {
        if b & 1 == 1 {
            acc ^= a;
        }
        b >>= 1;
        // a <- a x mod p: one Galois step.
        let carry = a & top != 0;
        a = (a << 1) & mask;
        if carry {
            a ^= taps;
        }
    }
    acc
}

/// The probe in effect this cycle: what guidance hands the CCS (`None` during the pre-dive,
/// pop-ups, completion, and in the CCS during an abort).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveProbe {
    /// The probe.
    pub probe: Probe,
    /// Time since its leg or timed segment began (s).
    pub elapsed_s: f64,
}

/// What a probe added to the fin commands (rad), after the fin limit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProbeOutput<T> {
    /// The rudder command (autopilot plus probe, limited to the fin limit).
    pub rudder: T,
    /// The elevator command (autopilot plus probe, limited).
    pub elevator: T,
    /// What the probe added to the rudder (the limited sum minus the autopilot's command).
    pub added_rudder: T,
    /// What the probe added to the elevator.
    pub added_elevator: T,
}

/// Adds the active probe (if any) to the autopilots' rudder or elevator command, limited to
/// `+-fin_limit` (rad). Without a probe the commands pass unchanged (not limited again: the
/// autopilots limit their own).
pub fn superpose<T: Real>(
    active: Option<ActiveProbe>,
    rudder: T,
    elevator: T,
    fin_limit: T,
) -> ProbeOutput<T> {
    let mut out = ProbeOutput {
        rudder,
        elevator,
        added_rudder: T::zero(),
        added_elevator: T::zero(),
    };
    let Some(a) = active else { return out };
    let v: T = a.probe.value(T::lit(a.elapsed_s));
    let limit = |x: T| x.max(-fin_limit).min(fin_limit);
    match a.probe.channel {
        Channel::Elevator => {
            out.elevator = limit(elevator + v);
            out.added_elevator = out.elevator - elevator;
        }
        Channel::Rudder => {
            out.rudder = limit(rudder + v);
            out.added_rudder = out.rudder - rudder;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every polynomial of the table is primitive: the register returns to its seed after
    /// exactly `2^n - 1` Galois steps and not before.
    #[test]
    fn polynomials_are_maximal_length() {
        for n in PRBS_MIN_BITS..=PRBS_MAX_BITS {
            let taps = PRBS_POLYNOMIALS[usize::from(n - PRBS_MIN_BITS)];
            let mut s = 1u32;
            let mut period = 0u64;
            loop {
                s = mulmod(s, 2, n, taps);
                period += 1;
                if s == 1 || period > 1 << n {
                    break;
                }
            }
            assert_eq!(period, (1u64 << n) - 1, "n = {n}");
            // The jump-ahead agrees with stepping.
            assert_eq!(powmod(period, n, taps), 1, "n = {n}");
            let mut stepped = 1u32;
            for _ in 0..5 {
                stepped = mulmod(stepped, 2, n, taps);
            }
            assert_eq!(powmod(5, n, taps), stepped, "n = {n}");
        }
    }

    /// The jump-ahead bit equals the bit of a register stepped one bit at a time, and a
    /// maximal sequence has `2^(n-1)` ones per period (balance).
    #[test]
    fn prbs_bits_match_a_stepped_register() {
        let n = 7;
        let taps = PRBS_POLYNOMIALS[usize::from(n - PRBS_MIN_BITS)];
        let seed = 0x5A;
        let mut s = seed;
        let mut ones = 0;
        for k in 0..127u64 {
            let bit = (s >> (n - 1)) & 1 == 1;
            assert_eq!(prbs_bit(n, seed, k), bit, "bit {k}");
            ones += u32::from(bit);
            s = mulmod(s, 2, n, taps);
        }
        assert_eq!(ones, 64);
        assert_eq!(prbs_bit(n, seed, 127), prbs_bit(n, seed, 0));
    }

    #[test]
    fn values_and_limits() {
        let sq = Probe {
            channel: Channel::Elevator,
            signal: Signal::Square { period_s: 10.0 },
            amplitude_rad: 0.05,
        };
        assert_eq!(sq.value(0.0f64), 0.05);
        assert_eq!(sq.value(4.9f64), 0.05);
        assert_eq!(sq.value(5.0f64), -0.05);
        assert_eq!(sq.value(12.0f32), 0.05f32);
        assert_eq!(sq.value(-1.0f64), 0.0);
        assert_eq!(sq.value(f64::NAN), 0.0);
        let pr = Probe {
            channel: Channel::Rudder,
            signal: Signal::Prbs {
                bit_s: 5.0,
                register: 7,
                seed: 1,
            },
            amplitude_rad: 0.03,
        };
        // Constant over a bit, and the 127-bit period.
        assert_eq!(pr.value(10.0f64), pr.value(14.99f64));
        assert_eq!(pr.value(3.0f64), pr.value(3.0 + 127.0 * 5.0));
        let active = Some(ActiveProbe {
            probe: sq,
            elapsed_s: 1.0,
        });
        let out = superpose(active, 0.1, 0.42, 0.436);
        assert_eq!(out.rudder, 0.1);
        assert!((out.elevator - 0.436).abs() < 1e-15 && (out.added_elevator - 0.016).abs() < 1e-12);
        let none = superpose::<f64>(None, 0.1, 0.2, 0.436);
        assert_eq!(
            (none.rudder, none.elevator, none.added_elevator),
            (0.1, 0.2, 0.0)
        );
        let bad = |signal, amplitude_rad| Probe {
            channel: Channel::Rudder,
            signal,
            amplitude_rad,
        };
        let prbs = |register, seed| Signal::Prbs {
            bit_s: 1.0,
            register,
            seed,
        };
        assert_eq!(bad(prbs(7, 1), 0.0).validate(), Err(ProbeError::Amplitude));
        assert_eq!(bad(prbs(7, 1), 0.2).validate(), Err(ProbeError::Amplitude));
        assert_eq!(bad(prbs(2, 1), 0.01).validate(), Err(ProbeError::Register));
        assert_eq!(bad(prbs(17, 1), 0.01).validate(), Err(ProbeError::Register));
        assert_eq!(bad(prbs(7, 0), 0.01).validate(), Err(ProbeError::Seed));
        assert_eq!(bad(prbs(7, 128), 0.01).validate(), Err(ProbeError::Seed));
        let sq0 = Signal::Square { period_s: 0.0 };
        assert_eq!(bad(sq0, 0.01).validate(), Err(ProbeError::Time));
        assert_eq!(bad(sq0, 0.01).value(1.0f64), 0.0);
    }
}

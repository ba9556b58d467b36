//! The LQG law of the Phase II regulator (seed paper, Fig. 7; docs/phase2.md, "The loop"),
//! for the depth/pitch loop (elevator) and the heading loop (rudder) alike, generic over the
//! loop's sizes (`N` states, `NA = N + 1` with the integral, `Z` outputs): the steady-state
//! current estimator, the integral of the *measured* error of the regulated output,
//! `u = -K [xh; xi]`, the fin command limited to the fin limit with the integral held
//! while the limit is active and the integration would drive further into it (conditional
//! integration, Astrom & Hagglund 1995, section 3.5).
//!
//! The law runs in the model file's units (deg, ft, s for the UFSS models); [`Signals`]
//! converts the CCS's SI/rad sensor readings and the elevator once, from the model's declared
//! output and input units ([`crate::units::factor`]), and maps each model output to the CCS
//! sensor of the same name ([`Sensor::from_name`]): no position matching.
//!
//! The regulated output is the *deviation* from the command (`depth - depth_c`; for the
//! heading `wrap(psi - psi_c)` to +-180 deg, [`wrap_pi`]): a new command moves the estimate of
//! the regulated state by the same amount ([`LqgLaw::step`]), so a command step is seen as an
//! error, not as an estimator transient.

use super::{DN, DNA, DZ};
use crate::autopilot::wrap_pi;
use crate::ccs::{PerSensor, Sensor};
use crate::lqg::Gains;
use crate::riccati::dense::Rect;
use crate::units::factor;
use crate::Real;

/// The discrete loop the law runs on, in model units: `x[k+1] = Phi x[k] + Gamma u[k]`,
/// `y = H x`, and the gains (K on `[x; xi]`, L of the current estimator). The sizes default
/// to the depth loop's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopDesign<T, const N: usize = DN, const NA: usize = DNA, const Z: usize = DZ> {
    /// Phi (N x N).
    pub phi: Rect<T, N, N>,
    /// Gamma (N), one input (the elevator or the rudder).
    pub gamma: [T; N],
    /// H (Z x N).
    pub h: Rect<T, Z, N>,
    /// K (1 x NA, the integral gain last) and L (N x Z).
    pub gains: Gains<T, 1, NA, N, Z>,
    /// The period h (s): the integral accumulates `h x_i`.
    pub period: T,
    /// The integrated state i (the depth, the heading).
    pub integral_state: usize,
}

impl<T: Real, const N: usize, const NA: usize, const Z: usize> LoopDesign<T, N, NA, Z> {
    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.phi.iter().flatten().all(|v| v.is_finite())
            && self.gamma.iter().all(|v| v.is_finite())
            && self.h.iter().flatten().all(|v| v.is_finite())
            && self.gains.k.iter().flatten().all(|v| v.is_finite())
            && self.gains.l.iter().flatten().all(|v| v.is_finite())
    }
}

/// Why a law could not be configured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawError {
    /// A model output names no CCS sensor (`index` the output).
    UnknownOutput {
        /// The output's index.
        index: usize,
    },
    /// A model unit is unknown or of another dimension than the sensor's (`index` the
    /// output; `None`: the input).
    Unit {
        /// The output's index, or `None` for the elevator.
        index: Option<usize>,
    },
    /// No output measures the regulated quantity (the depth, the heading).
    NoDepth,
    /// The regulated output does not measure one state alone (H's row).
    DepthState,
    /// The period or the fin limit is not finite and positive, or the capture band is not.
    Setting(&'static str),
}

impl core::fmt::Display for LawError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LawError::UnknownOutput { index } => write!(
                f,
                "output {index} names no CCS sensor (allowed: depth, pitch, pitch_rate, ...)"
            ),
            LawError::Unit { index: Some(i) } => write!(
                f,
                "output {i}: its unit is unknown or not of the sensor's dimension"
            ),
            LawError::Unit { index: None } => {
                write!(f, "the input's unit is not an angle (deg or rad)")
            }
            LawError::NoDepth => write!(
                f,
                "no output measures the regulated quantity (depth for the depth loop, heading \
                 for the heading loop)"
            ),
            LawError::DepthState => {
                write!(
                    f,
                    "the regulated output must measure exactly one state (its H row)"
                )
            }
            LawError::Setting(w) => write!(f, "{w} must be finite and positive"),
        }
    }
}

/// The map from the CCS's screened sensors (SI, rad) to the model's outputs and from the
/// model's input to the fin command (rad), made once from the model's declared names and
/// units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals<T, const Z: usize = DZ> {
    sensors: [Sensor; Z],
    /// Model unit per SI unit, per output.
    output_scale: [T; Z],
    /// Model input unit per rad.
    input_scale: T,
    /// The regulated output (as its deviation from the command).
    depth_output: usize,
    /// The state it measures.
    depth_state: usize,
    /// The regulated output is the heading: its deviation wraps to +-pi.
    wraps: bool,
    /// The output the identifier refers to a tracked trim (the depth loop's pitch).
    trimmed: Option<usize>,
}

impl<T: Real, const Z: usize> Signals<T, Z> {
    /// The depth loop's map from the model's output names and units, its input unit and its H
    /// (to find the depth state): depth regulated, pitch referred to its trim by the
    /// identifier ([`Signals::for_loop`] with [`Sensor::Depth`] and [`Sensor::Pitch`]).
    pub fn new<const N: usize>(
        outputs: &[&str; Z],
        output_units: &[&str; Z],
        input_unit: &str,
        h: &Rect<T, Z, N>,
    ) -> Result<Self, LawError> {
        Self::for_loop(
            Sensor::Depth,
            Some(Sensor::Pitch),
            outputs,
            output_units,
            input_unit,
            h,
        )
    }

    /// The map of a loop regulating the sensor `regulated` (depth, or heading: its deviation
    /// then wraps to +-pi), with the identifier referring the output of sensor `trimmed` (if
    /// the model has it) to a tracked trim.
    pub fn for_loop<const N: usize>(
        regulated: Sensor,
        trimmed: Option<Sensor>,
        outputs: &[&str; Z],
        output_units: &[&str; Z],
        input_unit: &str,
        h: &Rect<T, Z, N>,
    ) -> Result<Self, LawError> {
        let mut sensors = [Sensor::Depth; Z];
        let mut output_scale = [T::one(); Z];
        for i in 0..Z {
            let s = Sensor::from_name(outputs[i]).ok_or(LawError::UnknownOutput { index: i })?;
            let k = factor(s.unit(), output_units[i]).ok_or(LawError::Unit { index: Some(i) })?;
            sensors[i] = s;
            output_scale[i] = T::lit(k);
        }
        let input_scale = T::lit(factor("rad", input_unit).ok_or(LawError::Unit { index: None })?);
        let depth_output = sensors
            .iter()
            .position(|s| *s == regulated)
            .ok_or(LawError::NoDepth)?;
        let row = &h[depth_output];
        let mut nonzero = row.iter().enumerate().filter(|(_, v)| **v != T::zero());
        let depth_state = match (nonzero.next(), nonzero.next()) {
            (Some((j, _)), None) => j,
            _ => return Err(LawError::DepthState),
        };
        let trimmed = trimmed.and_then(|t| sensors.iter().position(|s| *s == t));
        Ok(Self {
            sensors,
            output_scale,
            input_scale,
            depth_output,
            depth_state,
            wraps: regulated == Sensor::Heading,
            trimmed,
        })
    }

    /// The deviation of the regulated reading `v` from `reference` (SI): `v - reference`, for
    /// the heading wrapped to (-pi, pi].
    pub fn deviation(&self, v: T, reference: T) -> T {
        if self.wraps {
            wrap_pi(v - reference)
        } else {
            v - reference
        }
    }

    /// The model outputs from the held readings and the command (SI): the regulated output is
    /// the deviation `depth - depth_c` (`wrap(psi - psi_c)`).
    pub fn outputs(&self, held: &PerSensor<T>, depth_c: T) -> [T; Z] {
        core::array::from_fn(|i| {
            let mut v = held[self.sensors[i]];
            if i == self.depth_output {
                v = self.deviation(v, depth_c);
            }
            v * self.output_scale[i]
        })
    }

    /// The outputs the identifier sees: the regulated output absolute (the models' depth and
    /// heading are pure integrators, their level an initial condition); a heading is unwrapped
    /// against `last` (the unwrapped heading of the last call, SI, updated), so that it never
    /// jumps by 360 deg.
    pub fn identifier_outputs(&self, held: &PerSensor<T>, last: &mut T) -> [T; Z] {
        let mut z = self.outputs(held, T::zero());
        if self.wraps {
            let v = held[self.sensors[self.depth_output]];
            let u = if last.is_finite() {
                *last + wrap_pi(v - *last)
            } else {
                v
            };
            if u.is_finite() {
                *last = u;
            }
            z[self.depth_output] = u * self.output_scale[self.depth_output];
        }
        z
    }

    /// The output the identifier refers to a tracked trim (the depth loop's pitch; none for
    /// the heading loop, whose yaw rate is zero at trim).
    pub fn trimmed_output(&self) -> Option<usize> {
        self.trimmed
    }

    /// The CCS sensor of each output.
    pub fn sensors(&self) -> &[Sensor; Z] {
        &self.sensors
    }

    /// Model input units per rad.
    pub fn input_scale(&self) -> T {
        self.input_scale
    }

    /// The regulated output (depth, heading).
    pub fn depth_output(&self) -> usize {
        self.depth_output
    }

    /// The state the regulated output measures.
    pub fn depth_state(&self) -> usize {
        self.depth_state
    }

    /// Model units per SI of output `i`.
    pub fn output_scale(&self, i: usize) -> T {
        self.output_scale[i]
    }
}

/// The validated law: signal map, period, fin limit, capture band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqgLaw<T, const Z: usize = DZ> {
    signals: Signals<T, Z>,
    period: T,
    fin_limit: T,
    capture_m: T,
}

/// The law's state: the a-priori estimate, the integral and the command it refers to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawState<T, const N: usize = DN> {
    /// A-priori state estimate xb (model units).
    pub xb: [T; N],
    /// Integral of the measured deviation of the regulated output (model units x s).
    pub xi: T,
    /// The command the estimate's regulated state refers to (m, rad).
    pub depth_c: T,
    /// The fin (elevator, rudder) commanded in the last cycle, by either law (rad).
    pub last_elevator: T,
    /// Gamma of the design the last [`LqgLaw::step`] flew (its time update used the law's own
    /// command; [`LqgLaw::applied`] corrects xb when another one was applied).
    pub gamma: [T; N],
}

impl<T: Real, const N: usize> Default for LawState<T, N> {
    fn default() -> Self {
        Self {
            xb: [T::zero(); N],
            xi: T::zero(),
            depth_c: T::zero(),
            last_elevator: T::zero(),
            gamma: [T::zero(); N],
        }
    }
}

/// What one step of the law did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawOutput<T, const N: usize = DN, const Z: usize = DZ> {
    /// Fin command (elevator, rudder; rad), limited to the fin limit.
    pub elevator: T,
    /// The fin limit was active.
    pub saturated: bool,
    /// The integral was held (anti-windup) this step.
    pub integral_held: bool,
    /// The innovations y - H xb (model units).
    pub innovation: [T; Z],
    /// The a-posteriori estimate xh (model units).
    pub xh: [T; N],
}

impl<T: Real, const Z: usize> LqgLaw<T, Z> {
    /// A law on `signals` at `period` (s) with the fin limited to `fin_limit` (rad); it flies
    /// within `capture_m` of the command (m or rad; leaving beyond twice that).
    pub fn new(
        signals: Signals<T, Z>,
        period: T,
        fin_limit: T,
        capture_m: T,
    ) -> Result<Self, LawError> {
        let ok = |v: T| v.is_finite() && v > T::zero();
        if !ok(period) {
            return Err(LawError::Setting("period"));
        }
        if !ok(fin_limit) {
            return Err(LawError::Setting("fin limit"));
        }
        if !ok(capture_m) {
            return Err(LawError::Setting("capture band"));
        }
        Ok(Self {
            signals,
            period,
            fin_limit,
            capture_m,
        })
    }

    /// The signal map.
    pub fn signals(&self) -> &Signals<T, Z> {
        &self.signals
    }

    /// Whether the law may fly at depth error `error_m` (m): within the capture band to
    /// engage, within twice it to stay engaged.
    pub fn in_band(&self, error_m: T, engaged: bool) -> bool {
        let band = if engaged {
            self.capture_m + self.capture_m
        } else {
            self.capture_m
        };
        error_m.is_finite() && error_m.abs() <= band
    }

    /// The bumpless hand-over: the estimate from the measurements (each state measured alone
    /// by an output takes its value; the others start at zero) and the integral such that the
    /// law's first command equals `elevator` (rad, the Phase I command of this cycle).
    pub fn engage<const N: usize, const NA: usize>(
        &self,
        st: &mut LawState<T, N>,
        design: &LoopDesign<T, N, NA, Z>,
        held: &PerSensor<T>,
        depth_c: T,
        elevator: T,
    ) {
        let y = self.signals.outputs(held, depth_c);
        let mut xb = [T::zero(); N];
        for (i, row) in design.h.iter().enumerate() {
            let mut nz = row.iter().enumerate().filter(|(_, v)| **v != T::zero());
            if let (Some((j, &hij)), None) = (nz.next(), nz.next()) {
                xb[j] = y[i] / hij;
            }
        }
        let k = &design.gains.k[0];
        let mut kx = T::zero();
        for j in 0..N {
            kx = kx + k[j] * xb[j];
        }
        let u = elevator * self.signals.input_scale;
        let ki = k[N];
        let xi = if ki != T::zero() {
            -(u + kx) / ki
        } else {
            T::zero()
        };
        *st = LawState {
            xb,
            xi: if xi.is_finite() { xi } else { T::zero() },
            depth_c,
            last_elevator: elevator,
            gamma: design.gamma,
        };
    }

    /// One step: the depth-command shift of the estimate, the measurement update, the
    /// command, the limit, the integral (held while limited and driving into the limit) and
    /// the time update with the elevator actually commanded.
    pub fn step<const N: usize, const NA: usize>(
        &self,
        st: &mut LawState<T, N>,
        design: &LoopDesign<T, N, NA, Z>,
        held: &PerSensor<T>,
        depth_c: T,
    ) -> LawOutput<T, N, Z> {
        let ds = self.signals.depth_state;
        let shift = self.signals.deviation(depth_c, st.depth_c)
            * self.signals.output_scale[self.signals.depth_output];
        st.xb[ds] = st.xb[ds] - shift * design.h[self.signals.depth_output][ds].recip();
        st.depth_c = depth_c;
        let y = self.signals.outputs(held, depth_c);
        let mut innovation = [T::zero(); Z];
        for i in 0..Z {
            let mut hx = T::zero();
            for j in 0..N {
                hx = hx + design.h[i][j] * st.xb[j];
            }
            innovation[i] = y[i] - hx;
        }
        let mut xh = st.xb;
        for j in 0..N {
            for i in 0..Z {
                xh[j] = xh[j] + design.gains.l[j][i] * innovation[i];
            }
        }
        let k = &design.gains.k[0];
        let mut u = -k[N] * st.xi;
        for j in 0..N {
            u = u - k[j] * xh[j];
        }
        let limit = self.fin_limit * self.signals.input_scale;
        let saturated = u.is_nan() || u.abs() > limit;
        let applied = if u.is_nan() {
            T::zero()
        } else {
            u.max(-limit).min(limit)
        };
        // The integral's next contribution to u is -K_i h y: hold it when the limit is
        // active and that contribution has the sign of the excess.
        let dxi = self.period * y[self.signals.depth_output];
        let integral_held = saturated && (-k[N] * dxi) * u > T::zero();
        if !integral_held && dxi.is_finite() {
            st.xi = st.xi + dxi;
        }
        let mut xb = [T::zero(); N];
        for r in 0..N {
            let mut v = design.gamma[r] * applied;
            for c in 0..N {
                v = v + design.phi[r][c] * xh[c];
            }
            xb[r] = v;
        }
        st.xb = xb;
        st.gamma = design.gamma;
        LawOutput {
            elevator: applied / self.signals.input_scale,
            saturated,
            integral_held,
            innovation,
            xh,
        }
    }

    /// The elevator actually applied this cycle (rad: after a probing signal was added and
    /// the fin limit), when it differs from the law's own: the a-priori estimate's time update
    /// `xb = Phi xh + Gamma u` is corrected by `Gamma (u_applied - u_law)`, so the estimator
    /// always predicts with the input the plant received.
    pub fn applied<const N: usize>(&self, st: &mut LawState<T, N>, elevator: T) {
        let du = (elevator - st.last_elevator) * self.signals.input_scale;
        if du.is_finite() {
            for r in 0..N {
                st.xb[r] = st.xb[r] + st.gamma[r] * du;
            }
        }
        st.last_elevator = elevator;
    }
}

impl<T: Real, const Z: usize> Signals<T, Z> {
    /// The signal map in the word `U` (scales checked, [`crate::word`]).
    #[allow(clippy::result_large_err)] // crate::word::WordError, by value (no heap)
    pub fn to_word<U: Real>(&self) -> Result<Signals<U, Z>, crate::word::WordError> {
        use crate::word::{checked, checked_array};
        Ok(Signals {
            sensors: self.sensors,
            output_scale: checked_array(&self.output_scale)
                .map_err(|e| e.within("output_scale"))?,
            input_scale: checked(self.input_scale).map_err(|e| e.within("input_scale"))?,
            depth_output: self.depth_output,
            depth_state: self.depth_state,
            wraps: self.wraps,
            trimmed: self.trimmed,
        })
    }
}

impl<T: Real, const Z: usize> LqgLaw<T, Z> {
    /// The law in the word `U`: numbers checked and validated again by [`LqgLaw::new`]
    /// ([`crate::word`]).
    #[allow(clippy::result_large_err)] // crate::word::WordError, by value (no heap)
    pub fn to_word<U: Real>(&self) -> Result<LqgLaw<U, Z>, crate::word::WordError> {
        use crate::word::{checked, Refusal, WordError};
        let signals = self.signals.to_word().map_err(|e| e.within("signals"))?;
        let period = checked(self.period).map_err(|e| e.within("period"))?;
        let fin_limit = checked(self.fin_limit).map_err(|e| e.within("fin_limit"))?;
        let capture_m = checked(self.capture_m).map_err(|e| e.within("capture_m"))?;
        LqgLaw::new(signals, period, fin_limit, capture_m)
            .map_err(|e| WordError::refused::<U>(Refusal::Law(e)))
    }
}

//! The LQG depth/pitch law of the Phase II regulator (seed paper, Fig. 7; docs/phase2.md,
//! "The loop"): the steady-state current estimator, the integral of the *measured* depth
//! error, `u = -K [xh; xi]`, the elevator limited to the fin limit with the integral held
//! while the limit is active and the integration would drive further into it (conditional
//! integration, Astrom & Hagglund 1995, section 3.5).
//!
//! The law runs in the model file's units (deg, ft, s for the UFSS models); [`Signals`]
//! converts the CCS's SI/rad sensor readings and the elevator once, from the model's declared
//! output and input units ([`crate::units::factor`]), and maps each model output to the CCS
//! sensor of the same name ([`Sensor::from_name`]): no position matching.
//!
//! The regulated output is the depth *deviation* `depth - depth_c`: a new depth command moves
//! the estimate of the depth state by the same amount ([`LqgLaw::step`]), so a command step
//! is seen as an error, not as an estimator transient.

use super::{DN, DNA, DZ};
use crate::ccs::{PerSensor, Sensor};
use crate::lqg::Gains;
use crate::riccati::dense::Rect;
use crate::units::factor;
use crate::Real;

/// The discrete loop the law runs on, in model units: `x[k+1] = Phi x[k] + Gamma u[k]`,
/// `y = H x`, and the gains (K on `[x; xi]`, L of the current estimator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopDesign<T> {
    /// Phi (DN x DN).
    pub phi: Rect<T, DN, DN>,
    /// Gamma (DN), one input (the elevator).
    pub gamma: [T; DN],
    /// H (DZ x DN).
    pub h: Rect<T, DZ, DN>,
    /// K (1 x DNA, the integral gain last) and L (DN x DZ).
    pub gains: Gains<T, 1, DNA, DN, DZ>,
    /// The period h (s): the integral accumulates `h x_i`.
    pub period: T,
    /// The integrated state i (the depth).
    pub integral_state: usize,
}

impl<T: Real> LoopDesign<T> {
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
    /// No output measures depth: the law regulates depth.
    NoDepth,
    /// The depth output does not measure one state alone (H's row).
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
            LawError::NoDepth => write!(f, "no output measures depth; the law regulates depth"),
            LawError::DepthState => {
                write!(
                    f,
                    "the depth output must measure exactly one state (its H row)"
                )
            }
            LawError::Setting(w) => write!(f, "{w} must be finite and positive"),
        }
    }
}

/// The map from the CCS's screened sensors (SI, rad) to the model's outputs and from the
/// model's input to the elevator command (rad), made once from the model's declared names
/// and units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals<T> {
    sensors: [Sensor; DZ],
    /// Model unit per SI unit, per output.
    output_scale: [T; DZ],
    /// Model input unit per rad.
    input_scale: T,
    /// The output measuring depth (regulated as depth - depth_c).
    depth_output: usize,
    /// The state it measures.
    depth_state: usize,
}

impl<T: Real> Signals<T> {
    /// From the model's output names and units, its input unit and its H (to find the
    /// depth state).
    pub fn new(
        outputs: &[&str; DZ],
        output_units: &[&str; DZ],
        input_unit: &str,
        h: &Rect<T, DZ, DN>,
    ) -> Result<Self, LawError> {
        let mut sensors = [Sensor::Depth; DZ];
        let mut output_scale = [T::one(); DZ];
        for i in 0..DZ {
            let s = Sensor::from_name(outputs[i]).ok_or(LawError::UnknownOutput { index: i })?;
            let k = factor(s.unit(), output_units[i]).ok_or(LawError::Unit { index: Some(i) })?;
            sensors[i] = s;
            output_scale[i] = T::lit(k);
        }
        let input_scale = T::lit(factor("rad", input_unit).ok_or(LawError::Unit { index: None })?);
        let depth_output = sensors
            .iter()
            .position(|s| *s == Sensor::Depth)
            .ok_or(LawError::NoDepth)?;
        let row = &h[depth_output];
        let mut nonzero = row.iter().enumerate().filter(|(_, v)| **v != T::zero());
        let depth_state = match (nonzero.next(), nonzero.next()) {
            (Some((j, _)), None) => j,
            _ => return Err(LawError::DepthState),
        };
        Ok(Self {
            sensors,
            output_scale,
            input_scale,
            depth_output,
            depth_state,
        })
    }

    /// The model outputs from the held readings and the depth command (m): the depth output
    /// is the deviation `depth - depth_c`.
    pub fn outputs(&self, held: &PerSensor<T>, depth_c: T) -> [T; DZ] {
        core::array::from_fn(|i| {
            let mut v = held[self.sensors[i]];
            if i == self.depth_output {
                v = v - depth_c;
            }
            v * self.output_scale[i]
        })
    }

    /// The CCS sensor of each output.
    pub fn sensors(&self) -> &[Sensor; DZ] {
        &self.sensors
    }

    /// Model input units per rad.
    pub fn input_scale(&self) -> T {
        self.input_scale
    }

    /// The output measuring depth.
    pub fn depth_output(&self) -> usize {
        self.depth_output
    }

    /// The state the depth output measures.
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
pub struct LqgLaw<T> {
    signals: Signals<T>,
    period: T,
    fin_limit: T,
    capture_m: T,
}

/// The law's state: the a-priori estimate, the integral and the depth command it refers to.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawState<T> {
    /// A-priori state estimate xb (model units).
    pub xb: [T; DN],
    /// Integral of the measured depth deviation (model units x s).
    pub xi: T,
    /// The depth command the estimate's depth state refers to (m).
    pub depth_c: T,
    /// The elevator commanded in the last cycle, by either law (rad).
    pub last_elevator: T,
    /// Gamma of the design the last [`LqgLaw::step`] flew (its time update used the law's own
    /// elevator; [`LqgLaw::applied`] corrects xb when another elevator was applied).
    pub gamma: [T; DN],
}

/// What one step of the law did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawOutput<T> {
    /// Elevator command (rad), limited to the fin limit.
    pub elevator: T,
    /// The fin limit was active.
    pub saturated: bool,
    /// The integral was held (anti-windup) this step.
    pub integral_held: bool,
    /// The innovations y - H xb (model units).
    pub innovation: [T; DZ],
    /// The a-posteriori estimate xh (model units).
    pub xh: [T; DN],
}

impl<T: Real> LqgLaw<T> {
    /// A law on `signals` at `period` (s) with the elevator limited to `fin_limit` (rad); it
    /// flies depth-keeping within `capture_m` of the command (leaving beyond twice that).
    pub fn new(
        signals: Signals<T>,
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
    pub fn signals(&self) -> &Signals<T> {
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
    pub fn engage(
        &self,
        st: &mut LawState<T>,
        design: &LoopDesign<T>,
        held: &PerSensor<T>,
        depth_c: T,
        elevator: T,
    ) {
        let y = self.signals.outputs(held, depth_c);
        let mut xb = [T::zero(); DN];
        for (i, row) in design.h.iter().enumerate() {
            let mut nz = row.iter().enumerate().filter(|(_, v)| **v != T::zero());
            if let (Some((j, &hij)), None) = (nz.next(), nz.next()) {
                xb[j] = y[i] / hij;
            }
        }
        let k = &design.gains.k[0];
        let mut kx = T::zero();
        for j in 0..DN {
            kx = kx + k[j] * xb[j];
        }
        let u = elevator * self.signals.input_scale;
        let ki = k[DN];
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
    pub fn step(
        &self,
        st: &mut LawState<T>,
        design: &LoopDesign<T>,
        held: &PerSensor<T>,
        depth_c: T,
    ) -> LawOutput<T> {
        let ds = self.signals.depth_state;
        let shift = (depth_c - st.depth_c) * self.signals.output_scale[self.signals.depth_output];
        st.xb[ds] = st.xb[ds] - shift * design.h[self.signals.depth_output][ds].recip();
        st.depth_c = depth_c;
        let y = self.signals.outputs(held, depth_c);
        let mut innovation = [T::zero(); DZ];
        for i in 0..DZ {
            let mut hx = T::zero();
            for j in 0..DN {
                hx = hx + design.h[i][j] * st.xb[j];
            }
            innovation[i] = y[i] - hx;
        }
        let mut xh = st.xb;
        for j in 0..DN {
            for i in 0..DZ {
                xh[j] = xh[j] + design.gains.l[j][i] * innovation[i];
            }
        }
        let k = &design.gains.k[0];
        let mut u = -k[DN] * st.xi;
        for j in 0..DN {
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
        let integral_held = saturated && (-k[DN] * dxi) * u > T::zero();
        if !integral_held && dxi.is_finite() {
            st.xi = st.xi + dxi;
        }
        let mut xb = [T::zero(); DN];
        for r in 0..DN {
            let mut v = design.gamma[r] * applied;
            for c in 0..DN {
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
    pub fn applied(&self, st: &mut LawState<T>, elevator: T) {
        let du = (elevator - st.last_elevator) * self.signals.input_scale;
        if du.is_finite() {
            for r in 0..DN {
                st.xb[r] = st.xb[r] + st.gamma[r] * du;
            }
        }
        st.last_elevator = elevator;
    }
}

impl<T: Real> Signals<T> {
    /// The signal map in the word `U` (scales checked, [`crate::word`]).
    #[allow(clippy::result_large_err)] // crate::word::WordError, by value (no heap)
    pub fn to_word<U: Real>(&self) -> Result<Signals<U>, crate::word::WordError> {
        use crate::word::{checked, checked_array};
        Ok(Signals {
            sensors: self.sensors,
            output_scale: checked_array(&self.output_scale)
                .map_err(|e| e.within("output_scale"))?,
            input_scale: checked(self.input_scale).map_err(|e| e.within("input_scale"))?,
            depth_output: self.depth_output,
            depth_state: self.depth_state,
        })
    }
}

impl<T: Real> LqgLaw<T> {
    /// The law in the word `U`: numbers checked and validated again by [`LqgLaw::new`]
    /// ([`crate::word`]).
    #[allow(clippy::result_large_err)] // crate::word::WordError, by value (no heap)
    pub fn to_word<U: Real>(&self) -> Result<LqgLaw<U>, crate::word::WordError> {
        use crate::word::{checked, Refusal, WordError};
        let signals = self.signals.to_word().map_err(|e| e.within("signals"))?;
        let period = checked(self.period).map_err(|e| e.within("period"))?;
        let fin_limit = checked(self.fin_limit).map_err(|e| e.within("fin_limit"))?;
        let capture_m = checked(self.capture_m).map_err(|e| e.within("capture_m"))?;
        LqgLaw::new(signals, period, fin_limit, capture_m)
            .map_err(|e| WordError::refused::<U>(Refusal::Law(e)))
    }
}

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
//!
//! A law with a reference ([`LqgLaw::with_reference`]: a rate, or for the depth a dive angle
//! at the measured speed) flies the command changes too: its reference moves toward the
//! command on an acceleration-limited profile (the deviation seen by the gains never jumps),
//! with the reference input of Franklin, Powell & Workman (*Digital Control of Dynamic
//! Systems*, 3rd ed., 1998, section 8.4.2: the steady state `N_x v`, `N_u v` that moves the
//! regulated state at the reference's rate `v`, from the design's own Phi and Gamma), the
//! regulated deviation the gains see limited to the capture band and the integral held while
//! the reference moves or the deviation is limited; engaged, it stays engaged while the vehicle
//! follows its reference ([`LqgLaw::may_fly`]).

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

/// The validated law: signal map, period, fin limit, capture band, reference rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqgLaw<T, const Z: usize = DZ> {
    signals: Signals<T, Z>,
    period: T,
    fin_limit: T,
    capture_m: T,
    /// How the reference moves toward the command ([`Reference::None`]: the law flies only
    /// within the capture band).
    reference: Reference<T>,
    /// The time the reference takes to reach its largest rate, and to stop from it (s).
    accel_time: T,
}

/// How a law's reference moves toward a new command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Reference<T> {
    /// No reference: the law engages within the capture band and the Phase I autopilot
    /// keeps the command changes.
    #[default]
    None,
    /// At this rate (SI per s: m/s for the depth, rad/s for the heading).
    Rate(T),
    /// A depth reference at the dive (or climb) angle whose sine this is: the measured speed
    /// times it (m/s); it waits while the speed reading is not finite.
    DiveSine(T),
}

/// The law's state: the a-priori estimate, the integral and the command it refers to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawState<T, const N: usize = DN> {
    /// A-priori state estimate xb (model units).
    pub xb: [T; N],
    /// Integral of the measured deviation of the regulated output (model units x s).
    pub xi: T,
    /// The reference the estimate's regulated state refers to (m, rad): the command, or,
    /// with a reference rate, where the reference has got to on its way to the command.
    pub depth_c: T,
    /// The fin (elevator, rudder) commanded in the last cycle, by either law (rad).
    pub last_elevator: T,
    /// The rate the reference moves at (SI per s; zero at rest).
    pub reference_rate: T,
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
            reference_rate: T::zero(),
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
    /// The reference moved this step (it has not reached the command), or the regulated
    /// deviation the gains saw was limited to the capture band.
    pub governed: bool,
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
            reference: Reference::None,
            accel_time: T::one(),
        })
    }

    /// The same law flying the command changes too, its reference moving toward the command
    /// as `reference` says (a rate finite and over zero; a dive sine over 0 and at most 1, and
    /// only for a law regulating the depth), reaching its largest rate in `accel_time_s` (s,
    /// finite and over zero) and slowing down as fast to stop at the command.
    pub fn with_reference(
        self,
        reference: Reference<T>,
        accel_time_s: T,
    ) -> Result<Self, LawError> {
        if !(accel_time_s.is_finite() && accel_time_s > T::zero()) {
            return Err(LawError::Setting("reference acceleration time"));
        }
        let ok = match reference {
            Reference::None => true,
            Reference::Rate(r) => r.is_finite() && r > T::zero(),
            Reference::DiveSine(s) => {
                s.is_finite() && s > T::zero() && s <= T::one() && !self.signals.wraps
            }
        };
        if !ok {
            return Err(LawError::Setting("reference rate"));
        }
        Ok(Self {
            reference,
            accel_time: accel_time_s,
            ..self
        })
    }

    /// The time the reference takes to reach its largest rate (s).
    pub fn accel_time(&self) -> T {
        self.accel_time
    }

    /// The reference.
    pub fn reference(&self) -> Reference<T> {
        self.reference
    }

    /// Whether the law flies the command changes (it has a reference) rather than only
    /// within the capture band.
    pub fn flies_changes(&self) -> bool {
        self.reference != Reference::None
    }

    /// The reference's rate this cycle (SI per s) from the held readings (zero: it waits).
    fn reference_rate(&self, held: &PerSensor<T>) -> T {
        let rate = match self.reference {
            Reference::None => T::zero(),
            Reference::Rate(r) => r,
            Reference::DiveSine(s) => held[Sensor::Speed] * s,
        };
        if rate.is_finite() && rate > T::zero() {
            rate
        } else {
            T::zero()
        }
    }

    /// Whether the reference of `st` has reached `command` (SI), i.e. it does not move.
    pub fn at_command<const N: usize>(&self, st: &LawState<T, N>, command: T) -> bool {
        !self.flies_changes() || self.signals.deviation(command, st.depth_c) == T::zero()
    }

    /// The signal map.
    pub fn signals(&self) -> &Signals<T, Z> {
        &self.signals
    }

    /// Whether the law may fly at depth error `error_m` (m, to the command): within the
    /// capture band to engage, within twice it to stay engaged. A law with a reference,
    /// engaged, stays engaged through a change as long as the vehicle follows its reference
    /// (the regulated reading in `held` within twice the band of the reference in `st`); a
    /// vehicle that does not (a wrong model, a fault) is handed back to the Phase I autopilot.
    pub fn may_fly<const N: usize>(
        &self,
        st: &LawState<T, N>,
        held: &PerSensor<T>,
        error_m: T,
        engaged: bool,
    ) -> bool {
        if engaged && self.flies_changes() {
            let reading = held[self.signals.sensors[self.signals.depth_output]];
            self.in_band(self.signals.deviation(reading, st.depth_c), true)
        } else {
            self.in_band(error_m, engaged)
        }
    }

    /// Whether the depth error `error_m` (m) is within the capture band (twice it when
    /// `engaged`).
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
    /// law's first command equals `elevator` (rad, the Phase I command of this cycle); the
    /// reference starts at the command (the law engages within the capture band).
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
            reference_rate: T::zero(),
            gamma: design.gamma,
        };
    }

    /// One step: the reference's move toward `command` (the command itself without a
    /// reference rate) and the shift of the estimate by it, the measurement update, the
    /// command `u = u_ref - K [xh - x_ref; xi]` (the reference input, zero while the reference
    /// rests; the regulated deviation limited to the capture band with a reference), the
    /// limit, the integral (held while limited and driving into the limit, while the reference
    /// moves and while the deviation is limited) and the time update with the elevator
    /// actually commanded.
    pub fn step<const N: usize, const NA: usize>(
        &self,
        st: &mut LawState<T, N>,
        design: &LoopDesign<T, N, NA, Z>,
        held: &PerSensor<T>,
        command: T,
    ) -> LawOutput<T, N, Z> {
        let ds = self.signals.depth_state;
        let (depth_c, moved) =
            self.reference_step(st.depth_c, &mut st.reference_rate, command, held);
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
        let hd = design.h[self.signals.depth_output][ds];
        // The reference input moves with the reference; a command step without one is an
        // error to regulate, not a rate.
        let rate = if self.flies_changes() {
            shift / hd / self.period
        } else {
            T::zero()
        };
        let (x_ref, u_ref) = reference_input(design, rate, ds);
        let band = self.capture_m * self.signals.output_scale[self.signals.depth_output] / hd.abs();
        let mut clipped = false;
        let mut u = u_ref - k[N] * st.xi;
        for j in 0..N {
            let mut dx = xh[j] - x_ref[j];
            if j == ds && self.flies_changes() && dx.abs() > band {
                dx = if dx > T::zero() { band } else { -band };
                clipped = true;
            }
            u = u - k[j] * dx;
        }
        let limit = self.fin_limit * self.signals.input_scale;
        let saturated = u.is_nan() || u.abs() > limit;
        let applied = if u.is_nan() {
            T::zero()
        } else {
            u.max(-limit).min(limit)
        };
        // The integral's next contribution to u is -K_i h y: hold it when the limit is
        // active and that contribution has the sign of the excess, and while the reference
        // moves or the deviation is limited (the integral is for the steady offset, not for
        // the lag behind a moving reference).
        let dxi = self.period * y[self.signals.depth_output];
        let governed = moved || clipped;
        let integral_held = governed || (saturated && (-k[N] * dxi) * u > T::zero());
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
            governed,
            innovation,
            xh,
        }
    }

    /// The reference of this step, from `last` toward `command` (SI) by at most the reference
    /// rate times the period (the command itself without a rate), and whether it moved short
    /// of the command (it is still on its way).
    ///
    /// The reference's rate `v` (state, SI per s) changes by at most `a h` per step, `a` the
    /// largest rate over the acceleration time, toward `sign(e) min(v_max, v_stop)` (`e` the
    /// command less the reference, `v_stop` the rate from which it stops within `|e|` slowing
    /// by `a h` a step: it slows down in time to stop at the command); the step that would
    /// reach or pass the command ends at it, at rest. The reference waits, at rest, while the
    /// largest rate is zero (no speed reading).
    fn reference_step(
        &self,
        last: T,
        velocity: &mut T,
        command: T,
        held: &PerSensor<T>,
    ) -> (T, bool) {
        if !self.flies_changes() || !last.is_finite() {
            *velocity = T::zero();
            return (command, false);
        }
        let h = self.period;
        let dev = self.signals.deviation(command, last);
        let vmax = self.reference_rate(held);
        if vmax == T::zero() {
            *velocity = T::zero();
            return (last, dev != T::zero());
        }
        let a = vmax / self.accel_time;
        // The rate from which steps slowing by a h each stop within |e|:
        // v^2 / (2 a) + v h / 2 = |e|.
        let half = T::lit(0.5) * h;
        let stop = a * ((half * half + T::lit(2.0) * dev.abs() / a).sqrt() - half);
        let target = if stop < vmax { stop } else { vmax };
        let target = if dev < T::zero() { -target } else { target };
        let v = if velocity.is_finite() {
            *velocity
        } else {
            T::zero()
        };
        let dv = (target - v).max(-a * h).min(a * h);
        let v = v + dv;
        let step = v * h;
        if dev.abs() <= step.abs() || dev.abs() <= a * h * h {
            *velocity = T::zero();
            return (command, false);
        }
        *velocity = v;
        let to = last + step;
        let to = if self.signals.wraps { wrap_pi(to) } else { to };
        (to, true)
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

/// The reference input (Franklin, Powell & Workman 1998, section 8.4.2) for a reference
/// moving at `rate` (model units per s) in the regulated state `ds`: the state `x_ref` and
/// input `u_ref` with `Phi x_ref + Gamma u_ref = x_ref + h rate e_ds` and `x_ref[ds] = 0`,
/// i.e. the steady flight that keeps the regulated state on the moving reference (a dive at
/// the steady pitch and elevator of that depth rate). The regulated state is a pure integrator
/// of the model (its Phi column is `e_ds`), so the system is square and regular for a
/// controllable loop; zero at rest, or when it is singular or not finite. Operation count: one
/// LU of order N + 1, about (N + 1)^3 / 3 multiplications, only while the reference moves.
pub fn reference_input<T: Real, const N: usize, const NA: usize, const Z: usize>(
    design: &LoopDesign<T, N, NA, Z>,
    rate: T,
    ds: usize,
) -> ([T; N], T) {
    let none = ([T::zero(); N], T::zero());
    if rate == T::zero() || !rate.is_finite() || NA != N + 1 || ds >= N {
        return none;
    }
    // Unknowns [x; u] (NA = N + 1): the N rows of (Phi - I) x + Gamma u = h rate e_ds, and
    // x_ds = 0 as row N.
    let mut a: Rect<T, NA, NA> = [[T::zero(); NA]; NA];
    let mut b: Rect<T, NA, 1> = [[T::zero(); 1]; NA];
    for r in 0..N {
        for c in 0..N {
            a[r][c] = design.phi[r][c] - if r == c { T::one() } else { T::zero() };
        }
        a[r][N] = design.gamma[r];
    }
    b[ds][0] = design.period * rate;
    a[N][ds] = T::one();
    let Some(lu) = crate::riccati::dense::Lu::new(&a) else {
        return none;
    };
    let x = lu.solve(&b);
    if x.iter().any(|v| !v[0].is_finite()) {
        return none;
    }
    (core::array::from_fn(|i| x[i][0]), x[N][0])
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
        let reference = match self.reference {
            Reference::None => Reference::None,
            Reference::Rate(r) => Reference::Rate(checked(r).map_err(|e| e.within("reference"))?),
            Reference::DiveSine(v) => {
                Reference::DiveSine(checked(v).map_err(|e| e.within("reference"))?)
            }
        };
        let accel = checked(self.accel_time).map_err(|e| e.within("accel_time"))?;
        LqgLaw::new(signals, period, fin_limit, capture_m)
            .and_then(|l| l.with_reference(reference, accel))
            .map_err(|e| WordError::refused::<U>(Refusal::Law(e)))
    }
}

//! Depth/pitch autopilot (seed paper, "Depth/Pitch Control", Figs. 5 and 6).

use super::{clamp_sym, deg, FT};
use crate::Real;

/// Which branch of the gain schedule of Fig. 6 is active.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DepthMode {
    /// Before the initial dive command: elevators held 15 deg up, open loop ("in order to
    /// maintain a tail down configuration for maximum surface speed").
    #[default]
    Surface,
    /// Transition: large depth gain (-1.5 deg/ft), pitch command limited to +-25 deg, while
    /// the vehicle is not yet deeper than 10 ft and is commanded deeper.
    Transition,
    /// Depth (normal) mode: -0.3 deg/ft, pitch command limited to +-10 deg.
    Depth,
}

impl DepthMode {
    /// Telemetry code: 0 surface, 1 transition, 2 depth.
    pub const fn code(self) -> u8 {
        match self {
            DepthMode::Surface => 0,
            DepthMode::Transition => 1,
            DepthMode::Depth => 2,
        }
    }
}

/// The depth/pitch law with its gain schedule and integral logic (all SI: rad, m, s).
///
/// With the height error `e_h = h - h_c = depth_c - depth` (the paper's loop is on height, so
/// its negative depth gain is stabilising with pitch positive nose up):
///
/// - pitch command `theta_c = limit(K_D e_h + I, +-theta_max)` — outer depth-to-elevator loop
///   with integral compensation `K_D (1 + K_I / s)` in the forward path (Fig. 5);
/// - integrator `I_{k+1} = I_k + K_I K_D e_h,k dt` (rectangular integration, "Depth/Pitch
///   Control", last paragraph), held at null while `|e_h| > 25 ft` or `depth < 10 ft`
///   (Fig. 6, "integral control logic"); additionally kept within `+-integrator_limit`
///   (an assumption, see `docs/ccs.md`: by default the depth-mode pitch limit, so the
///   integrator alone can never ask for more than the pitch command limit);
/// - elevator `delta_e = limit(K_theta (theta - theta_c) + K_q q, +-elevator_limit)` — inner
///   pitch and pitch-rate loops (K_theta = -1 deg/deg, K_q = -1 deg/deg/s, both modes);
/// - schedule: `Surface` (elevator 15 deg up, open loop) until the initial dive command;
///   `Transition` (K_D = -1.5 deg/ft, +-25 deg) while not deeper than 10 ft and commanded
///   deeper than 10 ft; `Depth` (K_D = -0.3 deg/ft, +-10 deg) otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthAutopilot<T> {
    /// Depth gain in transition mode (rad of pitch command per m of height error).
    pub k_d_transition: T,
    /// Depth gain in depth mode (rad/m).
    pub k_d_depth: T,
    /// Pitch command limit in transition mode (rad).
    pub pitch_limit_transition: T,
    /// Pitch command limit in depth mode (rad).
    pub pitch_limit_depth: T,
    /// Pitch gain (rad/rad).
    pub k_theta: T,
    /// Pitch-rate gain (rad per rad/s = s).
    pub k_q: T,
    /// Integral compensator gain (1/s).
    pub k_i: T,
    /// The integrator is held at null while |depth error| exceeds this (m).
    pub integrator_error_limit: T,
    /// ... or while the depth is less than this (m).
    pub integrator_min_depth: T,
    /// Transition mode ends when the vehicle is deeper than this (m).
    pub transition_depth: T,
    /// Limit on the integrator output (rad).
    pub integrator_limit: T,
    /// Elevator command limit (rad).
    pub elevator_limit: T,
    /// Open-loop elevator before the initial dive (rad, positive = up).
    pub surface_elevator: T,
    /// Sample interval (s): the CCS period.
    pub dt: T,
}

/// The depth autopilot's state: the schedule mode and the single digital integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DepthState<T> {
    /// Current mode.
    pub mode: DepthMode,
    /// Integrator output I (rad of pitch command).
    pub integrator: T,
    /// Set once the initial dive command has been given.
    pub dived: bool,
}

/// One sample of the depth autopilot's inputs (SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DepthInput<T> {
    /// Measured depth (m, positive down).
    pub depth: T,
    /// Commanded depth (m).
    pub depth_c: T,
    /// Pitch (rad, positive nose up).
    pub theta: T,
    /// Pitch rate (rad/s).
    pub q: T,
    /// The initial dive command has been given (latched in the state).
    pub dive: bool,
}

/// One depth-autopilot output with its internals for telemetry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DepthOutput<T> {
    /// Elevator command after the limit (rad).
    pub elevator: T,
    /// Pitch command after the limit (rad; zero in surface mode).
    pub pitch_c: T,
    /// Height error depth_c - depth (m).
    pub error: T,
    /// Integrator output used in this sample (rad).
    pub integrator: T,
    /// The mode used in this sample.
    pub mode: DepthMode,
    /// Integrator held at null by the integral control logic.
    pub integrator_held: bool,
    /// Pitch command limit active.
    pub pitch_saturated: bool,
    /// Elevator limit active.
    pub elevator_saturated: bool,
    /// An input was not finite: elevator zero, state untouched.
    pub input_fault: bool,
}

impl<T: Real> DepthAutopilot<T> {
    /// The paper's nominal design at sample interval `dt_s` (1 s in the paper).
    ///
    /// K_D = -1.5 deg/ft (transition) and -0.3 deg/ft (depth); pitch limits 25 and 10 deg;
    /// K_theta = -1 deg/deg; K_q = -1 deg/deg/s; K_I = 0.01 1/s; integrator held beyond 25 ft
    /// of error or above 10 ft; transition until deeper than 10 ft; surface elevator 15 deg up.
    /// The elevator limit is not given in the paper; 25 deg, the rudder's, is assumed.
    pub fn nominal(dt_s: f64) -> Self {
        Self::from_paper(&DepthGainsPaper::nominal(), dt_s)
    }

    /// From gains in the paper's units.
    pub fn from_paper(g: &DepthGainsPaper, dt_s: f64) -> Self {
        let per_ft = |k: f64| T::lit(k.to_radians() / FT);
        Self {
            k_d_transition: per_ft(g.k_d_transition_deg_per_ft),
            k_d_depth: per_ft(g.k_d_depth_deg_per_ft),
            pitch_limit_transition: deg(g.pitch_limit_transition_deg),
            pitch_limit_depth: deg(g.pitch_limit_depth_deg),
            k_theta: T::lit(g.k_theta_deg_per_deg),
            k_q: T::lit(g.k_q_deg_per_deg_s),
            k_i: T::lit(g.k_i_per_s),
            integrator_error_limit: T::lit(g.integrator_error_limit_ft * FT),
            integrator_min_depth: T::lit(g.integrator_min_depth_ft * FT),
            transition_depth: T::lit(g.transition_depth_ft * FT),
            integrator_limit: deg(g.integrator_limit_deg),
            elevator_limit: deg(g.elevator_limit_deg),
            surface_elevator: deg(g.surface_elevator_deg),
            dt: T::lit(dt_s),
        }
    }

    /// One CCS sample. Returns the elevator command and internals; advances `state`.
    pub fn step(&self, state: &mut DepthState<T>, input: &DepthInput<T>) -> DepthOutput<T> {
        if input.dive {
            state.dived = true;
        }
        if !state.dived {
            state.mode = DepthMode::Surface;
            state.integrator = T::zero();
            let (elevator, sat) = clamp_sym(self.surface_elevator, self.elevator_limit);
            return DepthOutput {
                elevator,
                mode: DepthMode::Surface,
                integrator_held: true,
                elevator_saturated: sat,
                ..DepthOutput::default()
            };
        }
        let finite = input.depth.is_finite()
            && input.depth_c.is_finite()
            && input.theta.is_finite()
            && input.q.is_finite();
        if !finite {
            return DepthOutput {
                mode: state.mode,
                integrator: state.integrator,
                elevator_saturated: true,
                input_fault: true,
                ..DepthOutput::default()
            };
        }
        let mode = if input.depth <= self.transition_depth && input.depth_c > self.transition_depth
        {
            DepthMode::Transition
        } else {
            DepthMode::Depth
        };
        let (k_d, pitch_limit) = match mode {
            DepthMode::Transition => (self.k_d_transition, self.pitch_limit_transition),
            _ => (self.k_d_depth, self.pitch_limit_depth),
        };
        let error = input.depth_c - input.depth;
        let held =
            error.abs() > self.integrator_error_limit || input.depth < self.integrator_min_depth;
        if held {
            state.integrator = T::zero();
        }
        let i_k = state.integrator;
        let (pitch_c, pitch_saturated) = clamp_sym(k_d * error + i_k, pitch_limit);
        let (elevator, elevator_saturated) = clamp_sym(
            self.k_theta * (input.theta - pitch_c) + self.k_q * input.q,
            self.elevator_limit,
        );
        if !held {
            // Rectangular (forward Euler) integration of the forward-path compensator.
            let next = i_k + self.k_i * k_d * error * self.dt;
            state.integrator = clamp_sym(next, self.integrator_limit).0;
        }
        state.mode = mode;
        DepthOutput {
            elevator,
            pitch_c,
            error,
            integrator: i_k,
            mode,
            integrator_held: held,
            pitch_saturated,
            elevator_saturated,
            input_fault: false,
        }
    }
}

/// The depth/pitch gains in the paper's units (explicit unit suffixes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthGainsPaper {
    /// K_D in transition mode (deg/ft), paper: -1.5.
    pub k_d_transition_deg_per_ft: f64,
    /// K_D in depth mode (deg/ft), paper: -0.3.
    pub k_d_depth_deg_per_ft: f64,
    /// Pitch command limit, transition (deg), paper: 25.
    pub pitch_limit_transition_deg: f64,
    /// Pitch command limit, depth (deg), paper: 10.
    pub pitch_limit_depth_deg: f64,
    /// K_theta (deg/deg), paper: -1.
    pub k_theta_deg_per_deg: f64,
    /// K_q (deg/deg/s), paper: -1.
    pub k_q_deg_per_deg_s: f64,
    /// K_I (1/s), paper: 0.01.
    pub k_i_per_s: f64,
    /// Integrator held beyond this depth error (ft), paper: 25.
    pub integrator_error_limit_ft: f64,
    /// Integrator held shallower than this (ft), paper: 10.
    pub integrator_min_depth_ft: f64,
    /// Transition ends deeper than this (ft), paper: 10.
    pub transition_depth_ft: f64,
    /// Integrator output limit (deg); assumption: the depth-mode pitch limit, 10.
    pub integrator_limit_deg: f64,
    /// Elevator limit (deg); assumption: 25, as the rudder.
    pub elevator_limit_deg: f64,
    /// Elevator before the initial dive (deg, up positive), paper: 15.
    pub surface_elevator_deg: f64,
}

impl DepthGainsPaper {
    /// The paper's nominal values (and the two stated assumptions).
    pub const fn nominal() -> Self {
        Self {
            k_d_transition_deg_per_ft: -1.5,
            k_d_depth_deg_per_ft: -0.3,
            pitch_limit_transition_deg: 25.0,
            pitch_limit_depth_deg: 10.0,
            k_theta_deg_per_deg: -1.0,
            k_q_deg_per_deg_s: -1.0,
            k_i_per_s: 0.01,
            integrator_error_limit_ft: 25.0,
            integrator_min_depth_ft: 10.0,
            transition_depth_ft: 10.0,
            integrator_limit_deg: 10.0,
            elevator_limit_deg: 25.0,
            surface_elevator_deg: 15.0,
        }
    }
}

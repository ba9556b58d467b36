//! Closed-loop ballast control: hold a small net positive buoyancy as depth, water density and
//! hull compression change.
//!
//! The seed paper, "Speed, Ballast and Trim Control": "A closed loop ballast control system,
//! which maintains a minimal positive buoyancy for safety has been designed and simulated, but
//! has not yet been implemented in the software." The paper gives no design; this one is ours
//! (docs/ccs.md, "Closed-loop ballast control").
//!
//! # Why the buoyancy drifts
//!
//! The UFSS hull is more compressible than sea water (effective 1.0e-9 against 4.4e-10 1/Pa,
//! docs/vehicle-ufss.md section 2) and the water gets colder and denser with depth, so a
//! vehicle ballasted at the surface is about 10 lb heavier at 1300 ft and 14 lb heavier at
//! 1500 ft; a fresher or saltier water mass moves it either way. With the open-loop tank of the
//! flown system the depth autopilot's integrator carries the difference on the pitch attitude
//! and the elevators, and a vehicle ballasted for little margin near the surface goes negative
//! deep.
//!
//! # The estimator: the heave force balance in steady flight
//!
//! The vehicle cannot weigh itself. In steady, straight flight (no vertical acceleration, no
//! pitch rate) the body-z force balance (Fossen 2021, eq. (8.1), heave row, with the restoring
//! force of eq. (4.5)) is
//!
//! ```text
//!     (B - W) cos(theta) = Z_h = (u / u_ref)^2 (Z_alpha alpha + Z_de delta_e)
//! ```
//!
//! where `B - W` is the net buoyancy (positive up), `Z_h` the hydrodynamic heave force (body
//! z, positive down) of the hull and fins, linear in the angle of attack `alpha` and the
//! elevator `delta_e` and scaling with the dynamic pressure, i.e. `u^2`; the propeller thrust
//! is along body x and does not enter. The flight path angle is `-zdot / u` (`zdot` the depth
//! rate), so `alpha = theta + zdot / u`; in level flight `alpha = theta`. Hence
//!
//! ```text
//!     B_hat = (u / u_ref)^2 (Z_alpha (theta + zdot / u) + Z_de delta_e) / cos(theta)
//! ```
//!
//! from the measured pitch, the commanded elevator (the fins follow it in 0.2 s), the measured
//! speed and the depth rate (the derivative of the measured depth low-passed with a 30 s time
//! constant, so that the gauge's 0.15 m quantization steps do not reach the estimate as
//! spikes). A positive buoyancy needs a
//! nose-down attitude (`Z_alpha < 0`, `alpha < 0`) and trailing-edge-up elevator
//! (`Z_de > 0`), which is what the depth integrator settles to. The sample is folded into a
//! fading-memory average: the running mean for the first `tau_s` seconds, then a first-order
//! low pass with time constant `tau_s` (gain `max(1/n, dt/tau)`). The force balance, unlike a
//! fit along a trim line, does not depend on the pitch-moment balance, so it holds whatever the
//! trim mass, CG or speed.
//!
//! The UFSS values ([`BallastController::ufss`]) are the model's own derivatives at 5 kn, 100
//! ft, taken from the 6-DOF hull and fin forces by central differences about the level trim
//! (`crates/ufss-sim/tests/sil_ballast.rs`, `coefficients_match_the_vehicle_model`):
//! `Z_alpha = -12170 N/rad`, `Z_de = 1165 N/rad` at `u_ref = 2.572 m/s`. The sensitivity
//! to the pitch sensor is large: 0.1 deg of pitch is 21 N (4.8 lb) at 5 kn, so the estimate is
//! only as good as the pitch zero, and noise is averaged down by the slow filter (0.1 deg
//! per sample averages to 2 N over 120 s). `Z_alpha` has a small part linear in `u` (the
//! linear heave damping), so the `u^2` scaling overstates it by 4 % at 3 kn.
//!
//! The estimator is updated only in steady flight: the caller allows it (the CCS: following
//! the mission in depth mode, not in the pre-dive, transition, pop-up, complete or abort
//! states), `|depth error|`, `|q|`, `|r|` below their gates, speed and depth above their
//! minimum (the free surface changes the buoyancy in the top few feet), for `settle_s`
//! seconds in a row. After a spell of unsteady flight longer than `settle_s` (a dive to a new
//! depth, a pop-up) the average is restarted, so a stale estimate is never acted on.
//!
//! # The controller: integral, slow, rate limited, with a dead band and a floor
//!
//! With `e = B_hat - B_target` (positive: too buoyant, take on water), the tank command `m`
//! (kg of water) is integrated (rectangular integration, as the depth integrator)
//!
//! ```text
//!     m_{k+1} = clamp(m_k + clamp(k_i e / g, +-pump_rate) dt, 0, capacity)
//! ```
//!
//! only while pumping: pumping starts when `|e|` exceeds `dead_band_n` and stops when `|e|`
//! falls below `release_n` (hysteresis), so the pump does not hunt on the estimate's noise. A
//! safety floor overrides the law: while `B_hat < min_n` the tank is pumped out at the full
//! pump rate; the target itself may not be below the floor. Outside steady flight, or before
//! the estimate has `tau_s` seconds of data, the feedback holds the command. The mission
//! table's launch and timed ballast commands set the tank until the take-over (the first
//! valid estimate in steady flight); a table command that changes the tank after it (the
//! survey's "lighten for the recovery leg") is an explicit order and gives the tank back to
//! the table for the rest of the mission.
//!
//! A dive to a new depth is unsteady flight, so the feedback is blind just when the hull
//! compresses most. A one-sided feed-forward covers it: once the controller has taken over,
//! each metre of depth gained beyond the last steady depth pumps out `compression_n_per_m / g`
//! kg (within the pump rate; what the pump cannot follow is carried over). The UFSS value,
//! 0.20 N/m, is the pressure part alone, `(kappa_hull - kappa_water) rho g B`, with
//! `kappa_hull = 1.0e-9`, `kappa_water = 1/2.3 GPa`, `B = rho V g = 35.6 kN`: the hull
//! properties are known, the water column's temperature is not (in the simulator's
//! thermocline the colder deep water gives back a third of it, 0.13 N/m net between 200 and
//! 1300 ft), so the feed-forward errs buoyant going down, and the feedback trims the rest at
//! the new depth. Going up it does nothing: a rising vehicle gains buoyancy, the safe side.
//!
//! Gains, and why they are slow. The tank-to-estimate path has two lags: the depth loop
//! re-trims the vehicle to a buoyancy change through its integrator with the ~200 s settling
//! of the depth step (docs/ccs.md, "Flight autopilots on the 6-DOF vehicle"), and the
//! estimator's `tau_s = 120 s`. The ballast loop is an integrator `k_i / s` around them, so its
//! crossover is `k_i`; with `k_i = 1/600 1/s` (a 600 s time constant, three times the depth
//! loop's settling and five times the estimator's) the phase margin is
//! `90 - atan(200 k_i) - atan(120 k_i) = 60` deg, and the depth loop sees the pumping as a
//! slow ramp it follows with a depth error of centimetres. A 10 lb (44 N) error asks for
//! 0.0076 kg/s, a seventh of the 0.05 kg/s pump. (Flown in the loop at `k_i` = 1/1000 and
//! 1/500 as well: no overshoot at either, 20 lb trimmed in 2500 s and 1500 s; 1/600 is the
//! compromise kept.) Dead band 2 lb (8.9 N),
//! release 0.5 lb (2.2 N), target 8 lb (35.6 N), floor 3 lb (13.3 N): the target leaves
//! margin above the floor for the pitch-zero error above.
//!
//! Everything is `no_std`, allocation-free and panic-free; a non-finite input makes the cycle
//! unsteady (no update) and the command is held, so no NaN reaches the pump.

use super::{clamp_sym, deg, FT};
use crate::mission::{BallastMode, BallastPlan};
use crate::Real;

/// One pound-force in newtons (defined in [`crate::units`]).
pub use crate::units::LBF;
use crate::units::{G, KN};

/// The ballast estimator and controller settings (SI: N, kg, m, s, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallastController<T> {
    /// Net buoyancy to hold (N, positive up).
    pub target_n: T,
    /// Safety floor (N): below it the tank is pumped out at the full rate.
    pub min_n: T,
    /// Heave force per rad of angle of attack at `u_ref` (N/rad, body z down; negative).
    pub z_alpha_n_per_rad: T,
    /// Heave force per rad of elevator at `u_ref` (N/rad; positive: trailing edge up pushes
    /// the tail down).
    pub z_elevator_n_per_rad: T,
    /// Reference speed of the two coefficients (m/s).
    pub u_ref: T,
    /// Estimator time constant (s), and the data needed before the estimate is used.
    pub tau_s: T,
    /// Time constant of the depth low pass whose derivative is the depth rate (s).
    pub depth_rate_tau_s: T,
    /// Integral gain (1/s): tank rate `k_i e / g` (kg/s) for a buoyancy error `e` (N).
    pub k_i: T,
    /// Pumping starts when the error exceeds this (N).
    pub dead_band_n: T,
    /// ... and stops when it is back below this (N).
    pub release_n: T,
    /// Largest tank rate commanded (kg/s): the pump's.
    pub pump_rate_kg_s: T,
    /// Tank capacity (kg); commands are kept in `0..=capacity`.
    pub capacity_kg: T,
    /// Buoyancy lost per metre of depth gained by hull compression against the water's
    /// (N/m, >= 0; 0 disables): the one-sided feed-forward while the flight is not steady.
    pub compression_n_per_m: T,
    /// Steady flight: |depth error| below this (m).
    pub steady_depth_error_m: T,
    /// ... |pitch rate| below this (rad/s).
    pub steady_pitch_rate: T,
    /// ... |yaw rate| below this (rad/s).
    pub steady_yaw_rate: T,
    /// ... speed at least this (m/s).
    pub min_speed: T,
    /// ... depth at least this (m).
    pub min_depth_m: T,
    /// ... for this long in a row (s); an unsteady spell longer than this restarts the average.
    pub settle_s: T,
    /// Sample interval (s): the CCS period.
    pub dt: T,
}

/// Why a [`BallastController`] was refused (`what` names the setting).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BallastConfigError(pub &'static str);

impl<T: Real> BallastController<T> {
    /// The UFSS settings at sample interval `dt_s`: coefficients from the vehicle model at 5 kn
    /// (`Z_alpha = -12170 N/rad`, `Z_de = 1165 N/rad`, `u_ref = 2.572 m/s`), the tank of
    /// `vehicles/ufss.toml` (40 kg, 0.05 kg/s), target 8 lb, floor 3 lb, dead band 2 lb with
    /// release at 0.5 lb, `tau = 120 s`, `k_i = 1/600 1/s`, compression feed-forward
    /// 0.20 N/m; steady flight: depth error
    /// within 5 ft, pitch rate within 0.3 deg/s, yaw rate within 0.5 deg/s, at least 1 m/s and
    /// 25 ft (the paper's shallowest operating depth), for 60 s. See the module docs.
    pub fn ufss(dt_s: f64) -> Self {
        Self {
            target_n: T::lit(8.0 * LBF),
            min_n: T::lit(3.0 * LBF),
            z_alpha_n_per_rad: T::lit(-12170.0),
            z_elevator_n_per_rad: T::lit(1165.0),
            u_ref: T::lit(5.0 * KN),
            tau_s: T::lit(120.0),
            depth_rate_tau_s: T::lit(30.0),
            k_i: T::lit(1.0 / 600.0),
            dead_band_n: T::lit(2.0 * LBF),
            release_n: T::lit(0.5 * LBF),
            pump_rate_kg_s: T::lit(0.05),
            capacity_kg: T::lit(40.0),
            compression_n_per_m: T::lit(0.20),
            steady_depth_error_m: T::lit(5.0 * FT),
            steady_pitch_rate: deg(0.3),
            steady_yaw_rate: deg(0.5),
            min_speed: T::lit(1.0),
            min_depth_m: T::lit(25.0 * FT),
            settle_s: T::lit(60.0),
            dt: T::lit(dt_s),
        }
    }

    /// Checks the settings: everything finite; `0 <= min <= target`; gains, rates, times,
    /// capacity and `u_ref` > 0; `0 <= release <= dead band`; gates > 0 (depth, speed >= 0).
    pub fn validate(&self) -> Result<(), BallastConfigError> {
        let z = T::zero();
        let pos = |v: T, what| {
            if v.is_finite() && v > z {
                Ok(())
            } else {
                Err(BallastConfigError(what))
            }
        };
        let nonneg = |v: T, what| {
            if v.is_finite() && v >= z {
                Ok(())
            } else {
                Err(BallastConfigError(what))
            }
        };
        nonneg(self.min_n, "ballast.min_n")?;
        nonneg(self.target_n, "ballast.target_n")?;
        if self.target_n < self.min_n {
            return Err(BallastConfigError("ballast.target_n below ballast.min_n"));
        }
        if !(self.z_alpha_n_per_rad.is_finite() && self.z_elevator_n_per_rad.is_finite()) {
            return Err(BallastConfigError("ballast.z coefficients"));
        }
        pos(self.u_ref, "ballast.u_ref")?;
        pos(self.tau_s, "ballast.tau_s")?;
        pos(self.depth_rate_tau_s, "ballast.depth_rate_tau_s")?;
        pos(self.k_i, "ballast.k_i")?;
        nonneg(self.release_n, "ballast.release_n")?;
        nonneg(self.dead_band_n, "ballast.dead_band_n")?;
        if self.release_n > self.dead_band_n {
            return Err(BallastConfigError(
                "ballast.release_n above ballast.dead_band_n",
            ));
        }
        pos(self.pump_rate_kg_s, "ballast.pump_rate_kg_s")?;
        pos(self.capacity_kg, "ballast.capacity_kg")?;
        nonneg(self.compression_n_per_m, "ballast.compression_n_per_m")?;
        pos(self.steady_depth_error_m, "ballast.steady_depth_error_m")?;
        pos(self.steady_pitch_rate, "ballast.steady_pitch_rate")?;
        pos(self.steady_yaw_rate, "ballast.steady_yaw_rate")?;
        nonneg(self.min_speed, "ballast.min_speed")?;
        nonneg(self.min_depth_m, "ballast.min_depth_m")?;
        nonneg(self.settle_s, "ballast.settle_s")?;
        pos(self.dt, "ballast.dt")?;
        Ok(())
    }

    /// The instantaneous net-buoyancy estimate (N) of the steady-flight force balance (module
    /// docs): `(u/u_ref)^2 (Z_alpha (theta + zdot/u) + Z_de delta_e) / cos(theta)`. NaN when an
    /// input is not finite or `speed <= 0`.
    pub fn net_buoyancy(&self, speed: T, pitch: T, elevator: T, depth_rate: T) -> T {
        if !(speed.is_finite() && speed > T::zero()) {
            return T::nan();
        }
        let k = speed / self.u_ref;
        let alpha = pitch + depth_rate / speed;
        k * k * (self.z_alpha_n_per_rad * alpha + self.z_elevator_n_per_rad * elevator)
            / pitch.cos()
    }

    /// One CCS sample: updates the estimate in steady flight and forms the tank command.
    pub fn step(&self, st: &mut BallastState<T>, inp: &BallastInput<T>) -> BallastOutput<T> {
        let z = T::zero();
        let dt = self.dt;
        let finite = inp.speed.is_finite()
            && inp.pitch.is_finite()
            && inp.elevator.is_finite()
            && inp.q.is_finite()
            && inp.r.is_finite()
            && inp.depth.is_finite()
            && inp.depth_error.is_finite();
        let steady_now = finite
            && inp.steady_allowed
            && inp.depth_error.abs() < self.steady_depth_error_m
            && inp.q.abs() < self.steady_pitch_rate
            && inp.r.abs() < self.steady_yaw_rate
            && inp.speed >= self.min_speed
            && inp.speed > z
            && inp.depth >= self.min_depth_m;
        // The depth rate: the derivative of the low-passed screened depth (a sample-to-sample
        // difference would put the depth gauge's quantization steps, 0.15 m, into the
        // estimate as 1 lb spikes). The low pass runs through steady flight only, restarted
        // at the depth of its first sample, so the lag it built up in a dive never reads as
        // a descent afterwards.
        let mut depth_rate = z;
        if steady_now && st.has_depth {
            let lp = st.depth_lp
                + (dt / self.depth_rate_tau_s).min(T::one()) * (inp.depth - st.depth_lp);
            depth_rate = (lp - st.depth_lp) / dt;
            st.depth_lp = lp;
        } else if steady_now {
            st.depth_lp = inp.depth;
            st.has_depth = true;
        } else {
            st.has_depth = false;
        }
        if steady_now {
            st.steady_s = (st.steady_s + dt).min(self.settle_s + dt);
            st.unsteady_s = z;
        } else {
            st.steady_s = z;
            st.unsteady_s = (st.unsteady_s + dt).min(self.settle_s + dt);
            if st.unsteady_s > self.settle_s {
                // A long unsteady spell: the old average belongs to another depth or speed.
                st.samples = 0;
            }
        }
        let steady = steady_now && st.steady_s >= self.settle_s;
        if steady {
            let b = self.net_buoyancy(inp.speed, inp.pitch, inp.elevator, depth_rate);
            if b.is_finite() {
                st.samples = st.samples.saturating_add(1);
                let n = T::lit(f64::from(st.samples));
                let gain = (T::one() / n).max(dt / self.tau_s);
                st.estimate_n = if st.samples == 1 {
                    b
                } else {
                    st.estimate_n + gain * (b - st.estimate_n)
                };
            }
        }
        let valid = T::lit(f64::from(st.samples)) * dt >= self.tau_s && st.estimate_n.is_finite();

        let mut out = BallastOutput {
            estimate_n: if valid { st.estimate_n } else { T::nan() },
            estimate_valid: valid,
            steady,
            ..BallastOutput::default()
        };
        // A new table command after the take-over (e.g. "lighten for the recovery leg")
        // hands the tank back to the table for the rest of the mission.
        let open = inp.open_loop_kg;
        let changed = st.seen_open && open.is_finite() && open != st.last_open_kg;
        if open.is_finite() {
            st.last_open_kg = open;
            st.seen_open = true;
        }
        if st.active && changed {
            st.active = false;
            st.pumping = false;
            st.released = true;
        }
        if !st.active {
            // The table's (open-loop) command, as it is (the vehicle's tank limits it), until
            // the controller takes over.
            if open.is_finite() {
                st.command_kg = open;
            }
            if inp.closed_loop && valid && steady && !st.released {
                st.active = true;
            }
        }
        if st.active && steady {
            st.ff_depth = inp.depth;
        } else if st.active && inp.depth.is_finite() && inp.depth > st.ff_depth {
            // Feed-forward while diving (the estimator is blind): pump out what the hull
            // loses by compression, within the pump rate; what the pump cannot follow is
            // carried to the next cycle. Never water in on the way up (that errs buoyant).
            let want = self.compression_n_per_m * (inp.depth - st.ff_depth) / T::lit(G);
            let dm = want.min(self.pump_rate_kg_s * dt);
            out.limited |= want > dm;
            if self.compression_n_per_m > z {
                st.ff_depth = st.ff_depth + dm * T::lit(G) / self.compression_n_per_m;
                out.feed_forward = dm > z;
            } else {
                st.ff_depth = inp.depth;
            }
            let (c, lim) = self.clamp_tank(st.command_kg - dm);
            st.command_kg = c;
            out.limited |= lim;
        }
        if st.active && valid && steady {
            let e = st.estimate_n - self.target_n;
            let rate = if st.estimate_n < self.min_n {
                out.floor = true;
                st.pumping = true;
                -self.pump_rate_kg_s
            } else {
                if e.abs() > self.dead_band_n {
                    st.pumping = true;
                } else if e.abs() <= self.release_n {
                    st.pumping = false;
                }
                if st.pumping {
                    let (r, lim) = clamp_sym(self.k_i * e / T::lit(G), self.pump_rate_kg_s);
                    out.limited |= lim;
                    r
                } else {
                    z
                }
            };
            let (c, lim) = self.clamp_tank(st.command_kg + rate * dt);
            st.command_kg = c;
            out.limited |= lim;
        }
        out.ballast_kg = st.command_kg;
        out.active = st.active;
        out.pumping = st.active && st.pumping;
        out
    }

    fn clamp_tank(&self, m: T) -> (T, bool) {
        if m < T::zero() {
            (T::zero(), true)
        } else if m > self.capacity_kg {
            (self.capacity_kg, true)
        } else {
            (m, false)
        }
    }
}

/// The estimator's and controller's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BallastState<T> {
    /// Fading-memory average of the net-buoyancy samples (N).
    pub estimate_n: T,
    /// Samples in the average since its last restart.
    pub samples: u32,
    /// Steady flight so far (s, capped).
    pub steady_s: T,
    /// Unsteady flight so far (s, capped).
    pub unsteady_s: T,
    /// Tank command (kg).
    pub command_kg: T,
    /// The controller has taken over from the table's commands.
    pub active: bool,
    /// A table command after the take-over gave the tank back to the table (latched).
    pub released: bool,
    /// The last table command seen (kg), and whether there is one.
    pub last_open_kg: T,
    /// A table command has been seen.
    pub seen_open: bool,
    /// Outside the dead band: pumping until the error is below the release level.
    pub pumping: bool,
    /// Depth (m) up to which the feed-forward has compensated (the last steady depth, or
    /// deeper).
    pub ff_depth: T,
    /// Low-passed screened depth (m).
    pub depth_lp: T,
    /// The depth low pass is running (steady flight since its start).
    pub has_depth: bool,
}

/// One sample of the ballast controller's inputs (SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BallastInput<T> {
    /// The table's open-loop tank command (kg): used until the controller takes over, and
    /// again for the rest of the mission once it changes after the take-over.
    pub open_loop_kg: T,
    /// Closed loop wanted (false: the estimator runs, the table's command is passed on).
    pub closed_loop: bool,
    /// The caller allows steady-flight updates (the CCS: mission mode, depth mode).
    pub steady_allowed: bool,
    /// Measured through-water speed (m/s).
    pub speed: T,
    /// Measured pitch (rad, nose up).
    pub pitch: T,
    /// Elevator command of this cycle (rad, trailing edge up).
    pub elevator: T,
    /// Measured pitch rate (rad/s).
    pub q: T,
    /// Measured yaw rate (rad/s).
    pub r: T,
    /// Measured depth (m).
    pub depth: T,
    /// Depth autopilot's error depth_c - depth (m).
    pub depth_error: T,
}

/// One ballast-controller output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BallastOutput<T> {
    /// Tank command (kg), always finite; within the tank once the controller has taken over
    /// (before, the table's command as it is).
    pub ballast_kg: T,
    /// Net-buoyancy estimate (N); NaN until there is enough steady data.
    pub estimate_n: T,
    /// The estimate has `tau_s` of steady data.
    pub estimate_valid: bool,
    /// This sample counted as steady flight.
    pub steady: bool,
    /// The controller commands the tank (closed loop, taken over).
    pub active: bool,
    /// Outside the dead band, pumping.
    pub pumping: bool,
    /// The safety floor is pumping out at the full rate.
    pub floor: bool,
    /// The compression feed-forward pumped out this sample.
    pub feed_forward: bool,
    /// The pump-rate or tank limit was active.
    pub limited: bool,
}

/// Ballast control in the CCS: open loop (the paper's flown system: the mission table's
/// commands) or closed loop (the controller above, once in steady flight at depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallastControl<T> {
    /// Closed loop: hold `controller.target_n` once in steady flight. Open loop: the table's
    /// commands, with the estimator running for telemetry.
    pub closed_loop: bool,
    /// Estimator and controller settings.
    pub controller: BallastController<T>,
}

impl<T: Real> BallastControl<T> {
    /// The flown system (open loop) with the UFSS estimator settings at `dt_s`.
    pub fn open_loop(dt_s: f64) -> Self {
        Self {
            closed_loop: false,
            controller: BallastController::ufss(dt_s),
        }
    }
    /// Closed loop with the UFSS settings at `dt_s`.
    pub fn closed_loop(dt_s: f64) -> Self {
        Self {
            closed_loop: true,
            controller: BallastController::ufss(dt_s),
        }
    }

    /// The control a mission flies: the mission table's `ballast` switches open or closed
    /// loop (`FromConfig` keeps this setting) and replaces the target and floor it gives.
    /// Checks the result and that the controller's `dt` is the CCS period `dt_s`.
    pub fn for_mission(&self, plan: &BallastPlan, dt_s: f64) -> Result<Self, BallastConfigError> {
        let mut c = *self;
        match plan.control {
            BallastMode::FromConfig => {}
            BallastMode::Open => c.closed_loop = false,
            BallastMode::Closed => c.closed_loop = true,
        }
        if let Some(t) = plan.net_buoyancy_n {
            c.controller.target_n = T::lit(t);
        }
        if let Some(m) = plan.min_net_buoyancy_n {
            c.controller.min_n = T::lit(m);
        }
        c.controller.validate()?;
        if (c.controller.dt.wide() - dt_s).abs() > 1e-9 * dt_s.abs() {
            return Err(BallastConfigError("ballast.dt"));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctl() -> BallastController<f64> {
        BallastController::ufss(1.0)
    }

    /// A steady sample whose force balance gives `b` N at 5 kn, level, elevator 0.3 deg.
    fn steady(c: &BallastController<f64>, b: f64, open: f64, closed: bool) -> BallastInput<f64> {
        let elevator = 0.3f64.to_radians();
        // Solve B = Z_a theta + Z_de de for theta (cos theta ~ 1, iterate once).
        let mut pitch = (b - c.z_elevator_n_per_rad * elevator) / c.z_alpha_n_per_rad;
        pitch = (b * pitch.cos() - c.z_elevator_n_per_rad * elevator) / c.z_alpha_n_per_rad;
        BallastInput {
            open_loop_kg: open,
            closed_loop: closed,
            steady_allowed: true,
            speed: c.u_ref,
            pitch,
            elevator,
            q: 0.0,
            r: 0.0,
            depth: 100.0,
            depth_error: 0.1,
        }
    }

    #[test]
    fn the_force_balance_inverts_and_scales_with_speed_squared() {
        let c = ctl();
        // The UFSS trim at 5 kn, 100 ft, nominal ballast: theta = alpha = -0.5261 deg,
        // elevator 0.8761 deg, net buoyancy 128.5 N (docs/vehicle-ufss.md, section 8).
        let b = c.net_buoyancy(
            c.u_ref,
            (-0.5261f64).to_radians(),
            0.8761f64.to_radians(),
            0.0,
        );
        assert!((b - 128.5).abs() < 2.0, "{b}");
        // Half the speed, the same attitude: a quarter of the force.
        let h = c.net_buoyancy(
            0.5 * c.u_ref,
            (-0.5261f64).to_radians(),
            0.8761f64.to_radians(),
            0.0,
        );
        assert!((h - b / 4.0).abs() < 1e-9, "{h}");
        // Descending at 0.05 m/s, level: alpha = zdot / u > 0 gives lift up, a heavy reading.
        let d = c.net_buoyancy(c.u_ref, 0.0, 0.0, 0.05);
        assert!((d - c.z_alpha_n_per_rad * 0.05 / c.u_ref).abs() < 1e-9 && d < 0.0);
        let s = steady(&c, 50.0, 20.0, false);
        let e = c.net_buoyancy(s.speed, s.pitch, s.elevator, 0.0);
        assert!((e - 50.0).abs() < 1e-6, "{e}");
        assert!(c.net_buoyancy(0.0, 0.0, 0.0, 0.0).is_nan());
        assert!(c.net_buoyancy(f64::NAN, 0.0, 0.0, 0.0).is_nan());
    }

    #[test]
    fn the_estimate_is_the_mean_then_a_low_pass_and_needs_tau_of_steady_flight() {
        let c = ctl();
        let mut st = BallastState::default();
        // 60 s settling (the 60th steady sample is the first used), then 120 samples before
        // the estimate is valid.
        for k in 0..(59 + 119) {
            let b = 40.0 + if k % 2 == 0 { 5.0 } else { -5.0 };
            let out = c.step(&mut st, &steady(&c, b, 20.0, true));
            assert!(!out.estimate_valid && out.estimate_n.is_nan(), "{k}");
            assert!(!out.active);
            assert_eq!(out.ballast_kg, 20.0);
        }
        let mut out = c.step(&mut st, &steady(&c, 45.0, 20.0, true));
        assert!(out.estimate_valid && out.active);
        assert!((out.estimate_n - 40.0).abs() < 0.1, "{}", out.estimate_n);
        // After that a first-order low pass: a step of 100 N moves it 1 - e^-1 in tau.
        for _ in 0..120 {
            out = c.step(&mut st, &steady(&c, 140.0, 20.0, true));
        }
        let frac = (out.estimate_n - 40.0) / 100.0;
        assert!((frac - (1.0 - (-1.0f64).exp())).abs() < 0.01, "{frac}");
    }

    #[test]
    fn unsteady_flight_holds_and_a_long_spell_restarts_the_average() {
        let c = ctl();
        let mut st = BallastState::default();
        for _ in 0..300 {
            c.step(&mut st, &steady(&c, 60.0, 20.0, true));
        }
        assert!(st.active && st.samples > 200);
        let cmd = st.command_kg;
        let mut bad = steady(&c, 60.0, 20.0, true);
        bad.depth_error = 3.0;
        // 30 s unsteady: held, the average kept.
        for _ in 0..30 {
            let o = c.step(&mut st, &bad);
            assert!(!o.steady && o.active);
            assert_eq!(o.ballast_kg, cmd);
        }
        assert!(st.samples > 200);
        // A long spell restarts it.
        for _ in 0..40 {
            c.step(&mut st, &bad);
        }
        assert_eq!(st.samples, 0);
        let o = c.step(&mut st, &steady(&c, 60.0, 20.0, true));
        assert!(!o.estimate_valid && o.estimate_n.is_nan() && o.ballast_kg == cmd);
        // Each gate on its own makes the flight unsteady.
        let mut gates = [steady(&c, 60.0, 20.0, true); 6];
        gates[0].q = 0.5f64.to_radians();
        gates[1].r = 1.0f64.to_radians();
        gates[2].speed = 0.5;
        gates[3].depth = 5.0;
        gates[4].steady_allowed = false;
        gates[5].depth_error = -2.0;
        for g in gates {
            let mut s = BallastState::default();
            for _ in 0..100 {
                assert!(!c.step(&mut s, &g).steady);
            }
        }
    }

    #[test]
    fn dead_band_with_release_and_the_integral_law() {
        let c = ctl();
        let mut st = BallastState::default();
        // 1.5 lb above the target: inside the 2 lb dead band, the pump never runs.
        let b = c.target_n + 1.5 * LBF;
        for _ in 0..2000 {
            let o = c.step(&mut st, &steady(&c, b, 20.0, true));
            assert_eq!(o.ballast_kg, 20.0);
            assert!(!o.pumping);
        }
        // 10 lb above: water in at k_i e / g.
        let b = c.target_n + 10.0 * LBF;
        let mut st = BallastState::default();
        let mut o = BallastOutput::default();
        for _ in 0..181 {
            o = c.step(&mut st, &steady(&c, b, 20.0, true));
        }
        assert!(o.active);
        let before = o.ballast_kg;
        // The estimate still converging toward b: one more sample at b.
        o = c.step(&mut st, &steady(&c, b, 20.0, true));
        let rate = o.ballast_kg - before;
        let want = c.k_i * (st.estimate_n - c.target_n) / G;
        assert!(
            o.pumping && (rate - want).abs() < 1e-9 && rate > 0.0,
            "{rate} {want}"
        );
        // The estimate inside the dead band but above release: still pumping (hysteresis).
        st.estimate_n = c.target_n + 1.0 * LBF;
        st.samples = 10_000;
        let mid = steady(&c, c.target_n + 1.0 * LBF, 20.0, true);
        let o = c.step(&mut st, &mid);
        assert!(o.pumping);
        // Below release: stops, and stays stopped inside the band.
        let low = steady(&c, c.target_n + 0.2 * LBF, 20.0, true);
        for _ in 0..400 {
            c.step(&mut st, &low);
        }
        let held = c.step(&mut st, &low).ballast_kg;
        assert!(!st.pumping);
        st.estimate_n = c.target_n + 1.0 * LBF;
        for _ in 0..100 {
            let o = c.step(&mut st, &mid);
            assert!(!o.pumping && o.ballast_kg == held);
        }
    }

    #[test]
    fn rate_limit_tank_limits_and_the_floor() {
        let c = ctl();
        // 500 N too buoyant: k_i e / g = 0.051 kg/s, cut to the 0.05 kg/s pump.
        let mut st = BallastState::default();
        let mut prev = 20.0;
        let mut limited = false;
        for _ in 0..2000 {
            let o = c.step(&mut st, &steady(&c, c.target_n + 500.0, 20.0, true));
            assert!(o.ballast_kg - prev <= c.pump_rate_kg_s + 1e-12);
            assert!(o.ballast_kg <= c.capacity_kg);
            limited |= o.limited;
            prev = o.ballast_kg;
        }
        assert!(limited);
        assert_eq!(prev, c.capacity_kg, "full tank");
        // Below the floor: out at the full pump rate, down to an empty tank.
        let mut st = BallastState::default();
        let mut o = BallastOutput::default();
        for _ in 0..181 {
            o = c.step(&mut st, &steady(&c, c.min_n - 5.0, 2.0, true));
        }
        assert!(o.active);
        let a = o.ballast_kg;
        let o = c.step(&mut st, &steady(&c, c.min_n - 5.0, 2.0, true));
        assert!(o.floor && (a - o.ballast_kg - c.pump_rate_kg_s).abs() < 1e-12);
        for _ in 0..100 {
            let o = c.step(&mut st, &steady(&c, c.min_n - 5.0, 2.0, true));
            assert!(o.ballast_kg >= 0.0);
        }
        assert_eq!(st.command_kg, 0.0);
        // The table's command is passed on as it is: the vehicle's tank limits it (the open
        // loop is the flown system, for any tank).
        let mut st = BallastState::default();
        let o = c.step(&mut st, &steady(&c, 40.0, 55.0, false));
        assert!(o.ballast_kg == 55.0 && !o.limited);
        // After a take-over the controller keeps its command within the tank.
        let mut st = BallastState::default();
        let mut clamped = false;
        for _ in 0..200 {
            let o = c.step(&mut st, &steady(&c, c.target_n, 55.0, true));
            clamped |= o.active && o.limited && o.ballast_kg == 40.0;
        }
        assert!(clamped);
        let o = c.step(&mut st, &steady(&c, c.target_n + 500.0, 55.0, true));
        assert!(o.active && o.ballast_kg == 40.0);
    }

    #[test]
    fn the_feed_forward_pumps_out_on_the_way_down_only() {
        let c = ctl();
        let mut st = BallastState::default();
        for _ in 0..200 {
            c.step(&mut st, &steady(&c, c.target_n, 20.0, true));
        }
        assert!(st.active);
        let m0 = st.command_kg;
        // A dive of 100 m at 0.5 m/s: unsteady (depth error), 100 m * 0.2 N/m / g out.
        let mut i = steady(&c, c.target_n, 20.0, true);
        i.depth_error = 20.0;
        let mut any = false;
        for k in 1..=200 {
            i.depth = 100.0 + 0.5 * f64::from(k);
            let o = c.step(&mut st, &i);
            assert!(!o.steady);
            any |= o.feed_forward;
        }
        assert!(any);
        let out = m0 - st.command_kg;
        assert!(
            (out - 100.0 * c.compression_n_per_m / G).abs() < 1e-9,
            "{out}"
        );
        // Back up 100 m: nothing.
        let m1 = st.command_kg;
        for k in 1..=200 {
            i.depth = 200.0 - 0.5 * f64::from(k);
            assert!(!c.step(&mut st, &i).feed_forward);
        }
        assert_eq!(st.command_kg, m1);
        // Faster than the pump: 98 N/m asks for 10 kg for 1 m; the pump gives 0.05 kg/s, the
        // rest is carried over and pumped while the vehicle holds the new depth.
        let mut f = c;
        f.compression_n_per_m = 10.0 * G;
        let mut st = BallastState::default();
        for _ in 0..200 {
            f.step(&mut st, &steady(&f, f.target_n, 30.0, true));
        }
        let m0 = st.command_kg;
        i.depth = 101.0;
        i.open_loop_kg = 30.0;
        let o = f.step(&mut st, &i);
        assert!(o.limited && (m0 - o.ballast_kg - f.pump_rate_kg_s).abs() < 1e-12);
        for _ in 0..299 {
            f.step(&mut st, &i);
        }
        assert!(
            (m0 - st.command_kg - 10.0).abs() < 1e-9,
            "{}",
            st.command_kg
        );
    }

    #[test]
    fn a_table_command_after_the_take_over_hands_the_tank_back() {
        let c = ctl();
        let mut st = BallastState::default();
        // A timed command before the take-over only moves the seed.
        for k in 0..400 {
            let open = if k < 100 { 20.0 } else { 22.0 };
            c.step(&mut st, &steady(&c, c.target_n + 40.0, open, true));
        }
        assert!(st.active && st.command_kg > 22.0);
        let o = c.step(&mut st, &steady(&c, c.target_n + 40.0, 17.7, true));
        assert!(!o.active && o.ballast_kg == 17.7 && st.released);
        for _ in 0..1000 {
            let o = c.step(&mut st, &steady(&c, c.target_n + 40.0, 17.7, true));
            assert!(!o.active && o.ballast_kg == 17.7);
        }
    }

    #[test]
    fn open_loop_passes_the_table_command_and_still_estimates() {
        let c = ctl();
        let mut st = BallastState::default();
        let mut o = BallastOutput::default();
        for k in 0..1000 {
            let open = if k < 500 { 20.0 } else { 25.0 };
            o = c.step(&mut st, &steady(&c, c.target_n + 40.0, open, false));
            assert_eq!(o.ballast_kg, open);
            assert!(!o.active && !o.pumping);
        }
        assert!(o.estimate_valid && (o.estimate_n - c.target_n - 40.0).abs() < 1e-6);
    }

    #[test]
    fn bad_input_never_gives_nan() {
        let c = ctl();
        let mut st = BallastState::default();
        for _ in 0..300 {
            c.step(&mut st, &steady(&c, 80.0, 20.0, true));
        }
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for field in 0..8 {
                let mut i = steady(&c, 80.0, 20.0, true);
                match field {
                    0 => i.speed = v,
                    1 => i.pitch = v,
                    2 => i.elevator = v,
                    3 => i.q = v,
                    4 => i.r = v,
                    5 => i.depth = v,
                    6 => i.depth_error = v,
                    _ => i.open_loop_kg = v,
                }
                let o = c.step(&mut st, &i);
                assert!(o.ballast_kg.is_finite() && (0.0..=40.0).contains(&o.ballast_kg));
                assert!(st.estimate_n.is_finite());
            }
        }
        // Before take-over a NaN table command keeps the last good one.
        let mut st = BallastState::default();
        c.step(&mut st, &steady(&c, 80.0, 12.0, false));
        let o = c.step(&mut st, &steady(&c, 80.0, f64::NAN, false));
        assert_eq!(o.ballast_kg, 12.0);
    }

    #[test]
    fn the_mission_switches_and_sets_the_target() {
        let open = BallastControl::<f64>::open_loop(1.0);
        let plan = BallastPlan {
            control: BallastMode::Closed,
            net_buoyancy_n: Some(50.0),
            min_net_buoyancy_n: None,
        };
        let c = open.for_mission(&plan, 1.0).unwrap();
        assert!(c.closed_loop && c.controller.target_n == 50.0);
        assert_eq!(c.controller.min_n, 3.0 * LBF);
        let c = open.for_mission(&BallastPlan::default(), 1.0).unwrap();
        assert_eq!(c, open);
        let closed = BallastControl::<f64>::closed_loop(1.0);
        let plan = BallastPlan {
            control: BallastMode::Open,
            ..BallastPlan::default()
        };
        assert!(!closed.for_mission(&plan, 1.0).unwrap().closed_loop);
        // A target below the CCS's floor, or a period other than the CCS's, is refused.
        let plan = BallastPlan {
            net_buoyancy_n: Some(1.0),
            ..BallastPlan::default()
        };
        assert!(open.for_mission(&plan, 1.0).is_err());
        assert_eq!(
            open.for_mission(&BallastPlan::default(), 0.5),
            Err(BallastConfigError("ballast.dt"))
        );
    }

    /// In the CCS: the table's launch tank before the dive, the closed loop in charge once in
    /// steady flight at depth (the synthetic vehicle reads 100 N too buoyant, so the tank
    /// fills), the estimate and the flag in the telemetry, and an abort empties the tank.
    /// The nominal (open-loop) CCS on the same frames leaves the tank at the table's value.
    #[test]
    fn in_the_ccs_the_closed_loop_takes_over_and_an_abort_empties_the_tank() {
        use crate::ccs::{Ccs, CcsConfig, CcsMode, PerSensor, Reading, Sensor, SensorFrame};
        use crate::mission::{MissionTable, SpeedCommand, TimedSegment};
        use crate::nav::LatLon;
        let mut t = MissionTable::default();
        t.launch.position = LatLon::from_deg(36.6, -121.9);
        t.launch.dive_at_s = 30.0;
        t.launch.speed = SpeedCommand::Rpm(161.0);
        t.launch.ballast_kg = 12.0;
        t.safety.max_depth_m = 300.0;
        t.safety.time_limit_s = 1500.0;
        t.popup.depth_m = 1.0;
        t.popup.timeout_s = 600.0;
        t.segments
            .push(TimedSegment {
                start_s: 0.0,
                end_s: 3000.0,
                heading_rad: Some(0.0),
                depth_m: Some(100.0),
                probe: None,
            })
            .unwrap();
        let c = BallastController::<f64>::ufss(1.0);
        // Level at the commanded depth with the integrator at zero: elevator = -pitch, so the
        // force balance reads (Z_alpha - Z_de) pitch.
        let pitch = 100.0 / (c.z_alpha_n_per_rad - c.z_elevator_n_per_rad);
        let frame = SensorFrame {
            analog: PerSensor::from_fn(|s| {
                Reading::ok(match s {
                    Sensor::Speed => c.u_ref,
                    Sensor::Depth => 100.0,
                    Sensor::Pitch => pitch,
                    Sensor::Battery => 1.0,
                    _ => 0.0,
                })
            }),
            ..SensorFrame::default()
        };
        let fly = |closed: bool| {
            let mut table = t;
            table.ballast.control = if closed {
                BallastMode::Closed
            } else {
                BallastMode::FromConfig
            };
            let ccs = Ccs::new(CcsConfig::<f64>::nominal(1.0), table).unwrap();
            let mut st = ccs.init().unwrap();
            let mut log = [(0.0, 0.0, false, 0u8); 1600];
            for row in log.iter_mut() {
                let (a, tel) = ccs.step(&mut st, &frame);
                assert_eq!(a.ballast_kg, tel.ballast_kg);
                *row = (
                    a.ballast_kg,
                    tel.net_buoyancy_est,
                    tel.ballast_active,
                    tel.mode.code(),
                );
            }
            log
        };
        let closed = fly(true);
        assert_eq!(closed[10].0, 12.0);
        assert!(closed[10].1.is_nan() && !closed[10].2);
        let k = closed.iter().position(|r| r.2).expect("took over");
        assert!((200..400).contains(&k), "take-over at {k}");
        assert!((closed[k].1 - 100.0).abs() < 1.0, "{}", closed[k].1);
        assert!(closed[1400].0 > 13.0, "water taken in: {}", closed[1400].0);
        let abort = CcsMode::Abort(crate::ccs::Breach::TimeLimit).code();
        assert_eq!(closed[1550].3, abort);
        assert_eq!(closed[1550].0, 0.0);
        assert!(!closed[1550].2);
        let open = fly(false);
        assert!(open[..1500].iter().all(|r| r.0 == 12.0 && !r.2));
        assert!((open[1400].1 - 100.0).abs() < 1.0);
        assert_eq!(open[1550].0, 0.0);
    }

    #[test]
    fn settings_are_checked() {
        let c = ctl();
        assert!(c.validate().is_ok());
        let mut b = c;
        b.target_n = b.min_n - 1.0;
        assert!(b.validate().is_err());
        let mut b = c;
        b.release_n = b.dead_band_n + 1.0;
        assert!(b.validate().is_err());
        let mut b = c;
        b.k_i = f64::NAN;
        assert!(b.validate().is_err());
        let mut b = c;
        b.pump_rate_kg_s = 0.0;
        assert!(b.validate().is_err());
    }

    #[test]
    fn f32_runs_the_same_law() {
        let c64 = ctl();
        let c32 = BallastController::<f32>::ufss(1.0);
        assert!(c32.validate().is_ok());
        let (mut s64, mut s32) = (BallastState::default(), BallastState::<f32>::default());
        let (mut o64, mut o32) = (BallastOutput::default(), BallastOutput::<f32>::default());
        for _ in 0..1500 {
            let i = steady(&c64, c64.target_n + 30.0, 20.0, true);
            let j = BallastInput::<f32> {
                open_loop_kg: i.open_loop_kg as f32,
                closed_loop: true,
                steady_allowed: true,
                speed: i.speed as f32,
                pitch: i.pitch as f32,
                elevator: i.elevator as f32,
                q: 0.0,
                r: 0.0,
                depth: i.depth as f32,
                depth_error: i.depth_error as f32,
            };
            o64 = c64.step(&mut s64, &i);
            o32 = c32.step(&mut s32, &j);
        }
        assert!(o32.active && o32.pumping);
        assert!((f64::from(o32.ballast_kg) - o64.ballast_kg).abs() < 1e-3);
        assert!((f64::from(o32.estimate_n) - o64.estimate_n).abs() < 0.05);
    }
}

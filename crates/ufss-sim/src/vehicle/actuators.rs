//! Actuators between the command-and-control computer and the hydrodynamics: fin servos
//! (first-order lag, rate and position limits), shaft speed (lag, acceleration limit,
//! rpm and shaft-power limits), ballast pump (rate, tank capacity) and trim-mass drive
//! (rate, travel). Every saturation is reported.
use super::params::VehicleParams;

/// Commands from the CCS. Angles in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Fin deflection commands: upper rudder, lower rudder, port elevator, starboard elevator.
    pub fins: [f64; 4],
    /// Shaft speed command (rpm).
    pub rpm: f64,
    /// Ballast water target (kg); `None` holds the tank.
    pub ballast_kg: Option<f64>,
    /// Trim-mass target offset (m, forward positive); `None` holds it.
    pub trim_m: Option<f64>,
}

impl Command {
    /// Rudder, elevator and roll commands mixed onto the four fins (see
    /// [`super::Inputs::mix`]).
    pub fn mixed(rudder: f64, elevator: f64, roll: f64, rpm: f64) -> Self {
        Self {
            fins: super::Inputs::mix(rudder, elevator, roll),
            rpm,
            ballast_kg: None,
            trim_m: None,
        }
    }
}

/// Actuator positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorState {
    /// Fin deflections (rad).
    pub fins: [f64; 4],
    /// Shaft speed (rpm).
    pub rpm: f64,
    /// Ballast water (kg).
    pub ballast_kg: f64,
    /// Trim-mass offset (m).
    pub trim_m: f64,
}

/// Which limits were active during a step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Saturation {
    /// Fin command beyond the position limit, per fin.
    pub fin_position: [bool; 4],
    /// Fin moving at its rate limit, per fin.
    pub fin_rate: [bool; 4],
    /// Shaft speed command beyond the rpm limit.
    pub rpm_limit: bool,
    /// Shaft speed limited by the motor power.
    pub power_limit: bool,
    /// Shaft at its acceleration limit.
    pub rpm_rate: bool,
    /// Ballast target outside 0..capacity (tank empty or full).
    pub ballast_limit: bool,
    /// Trim target outside the travel.
    pub trim_limit: bool,
}

impl Saturation {
    /// Number of active limits.
    pub fn count(&self) -> usize {
        self.fin_position.iter().filter(|b| **b).count()
            + self.fin_rate.iter().filter(|b| **b).count()
            + [
                self.rpm_limit,
                self.power_limit,
                self.rpm_rate,
                self.ballast_limit,
                self.trim_limit,
            ]
            .iter()
            .filter(|b| **b)
            .count()
    }
}

/// Where a jammed fin stays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StuckAt {
    /// At this deflection (rad), from the moment it jams.
    Angle(f64),
    /// Where it was when it jammed.
    Current,
}

/// A jammed-fin fault: the fins named (in [`super::params::FIN_NAMES`] order) stop following
/// their commands over `start_s <= t < end_s` (mission time; infinite `end_s`: to the end of
/// the run) and hold their jam angle; the commands are still given (the CCS does not know).
#[derive(Debug, Clone, PartialEq)]
pub struct FinFault {
    /// Which fins jam, in [`super::params::FIN_NAMES`] order.
    pub fins: [bool; 4],
    /// Start (s).
    pub start_s: f64,
    /// End (s, exclusive; infinite: never freed).
    pub end_s: f64,
    /// Where they stay.
    pub at: StuckAt,
    /// Where the fault was given (`file:line: key`), for messages about it.
    pub origin: String,
}

impl FinFault {
    /// The names of its fins, joined by `+`.
    pub fn fin_names(&self) -> String {
        super::params::FIN_NAMES
            .iter()
            .zip(self.fins)
            .filter(|(_, on)| *on)
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join("+")
    }
}

/// Holds the jammed fins (`stuck[i]`: the angle fin `i` is jammed at, rad) after an actuator
/// step: their position is the jam angle whatever was commanded, and no limit of theirs is
/// reported active.
pub fn hold_stuck(st: &mut ActuatorState, sat: &mut Saturation, stuck: &[Option<f64>; 4]) {
    for (i, s) in stuck.iter().enumerate() {
        if let Some(a) = s {
            st.fins[i] = *a;
            sat.fin_position[i] = false;
            sat.fin_rate[i] = false;
        }
    }
}

/// Shaft power (W) at `rpm` and advance speed `va` (m/s) for the vehicle's propeller in
/// water of density `rho`: `P = 2 pi n Q`, `Q = rho D^5 KQ(J) n^2`.
pub fn shaft_power(p: &VehicleParams, rpm: f64, va: f64, rho: f64) -> f64 {
    let pr = &p.file.propeller;
    let n = rpm.abs() / 60.0;
    let d = pr.diameter_m;
    let q = if rpm > 0.0 {
        rho * d.powi(5) * (pr.kq0 * n * n + pr.kq_slope * (va / d) * n)
    } else {
        rho * d.powi(5) * pr.kq0 * n * n
    };
    2.0 * std::f64::consts::PI * n * q.max(0.0)
}

/// Highest rpm the motor can hold at advance speed `va` within its power limit (bisection).
pub fn power_limited_rpm(p: &VehicleParams, va: f64, rho: f64) -> f64 {
    let pr = &p.file.propeller;
    if shaft_power(p, pr.max_rpm, va, rho) <= pr.max_power_w {
        return pr.max_rpm;
    }
    let (mut lo, mut hi) = (0.0, pr.max_rpm);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if shaft_power(p, mid, va, rho) > pr.max_power_w {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// Advance the actuators by `h` seconds toward `cmd` (zero-order hold). `va` is the
/// propeller advance speed and `rho` the water density, for the power limit.
pub fn step_actuators(
    p: &VehicleParams,
    st: &mut ActuatorState,
    cmd: &Command,
    h: f64,
    va: f64,
    rho: f64,
) -> Saturation {
    let mut sat = Saturation::default();
    for (i, f) in p.fins.iter().enumerate() {
        let c = cmd.fins[i];
        let target = c.clamp(-f.max_deflection, f.max_deflection);
        sat.fin_position[i] = c.abs() > f.max_deflection;
        let want = if f.time_constant > 0.0 {
            target + (st.fins[i] - target) * (-h / f.time_constant).exp()
        } else {
            target
        };
        let dmax = f.max_rate * h;
        let dd = want - st.fins[i];
        if dd.abs() > dmax {
            sat.fin_rate[i] = true;
            st.fins[i] += dmax.copysign(dd);
        } else {
            st.fins[i] = want;
        }
    }
    let pr = &p.file.propeller;
    let mut target = cmd.rpm.clamp(-pr.max_rpm, pr.max_rpm);
    sat.rpm_limit = cmd.rpm.abs() > pr.max_rpm;
    let pl = power_limited_rpm(p, va, rho);
    if target > pl {
        target = pl;
        sat.power_limit = true;
    } else if target < -pl {
        target = -pl;
        sat.power_limit = true;
    }
    let want = if pr.time_constant_s > 0.0 {
        target + (st.rpm - target) * (-h / pr.time_constant_s).exp()
    } else {
        target
    };
    let dmax = pr.max_rate_rpm_s * h;
    let dd = want - st.rpm;
    if dd.abs() > dmax {
        sat.rpm_rate = true;
        st.rpm += dmax.copysign(dd);
    } else {
        st.rpm = want;
    }
    if let (Some(b), Some(tgt)) = (&p.file.ballast, cmd.ballast_kg) {
        let t = tgt.clamp(0.0, b.capacity_kg);
        sat.ballast_limit = tgt < 0.0 || tgt > b.capacity_kg;
        let d = t - st.ballast_kg;
        let dmax = b.pump_rate_kg_s * h;
        st.ballast_kg += d.clamp(-dmax, dmax);
    }
    if let (Some(tm), Some(tgt)) = (&p.file.trim_mass, cmd.trim_m) {
        let t = tgt.clamp(tm.travel_m[0], tm.travel_m[1]);
        sat.trim_limit = tgt < tm.travel_m[0] || tgt > tm.travel_m[1];
        let d = t - st.trim_m;
        let dmax = tm.rate_m_s * h;
        st.trim_m += d.clamp(-dmax, dmax);
    }
    sat
}

//! Standard open-loop manoeuvres (ITTC 2002, "Full scale measurements: manoeuvrability",
//! 7.5-04-02-01; Fossen 2021, Section 7.6) from a trim: turning circle, zigzag, pitch step
//! and speed run, with their key numbers.
use super::actuators::Command;
use super::dynamics::{idx, Dynamics};
use super::sim::{Record, Simulator};
use super::trim::{trim_level, Trim};
use std::str::FromStr;

/// Which manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Rudder step held: steady turning circle.
    TurningCircle,
    /// Rudder +-amplitude switched at +-amplitude heading change (e.g. 20/20).
    Zigzag,
    /// Elevator step held.
    PitchStep,
    /// Shaft-speed step to `rpm`: steady speed.
    SpeedRun,
}

impl FromStr for Kind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "turning-circle" => Ok(Self::TurningCircle),
            "zigzag" => Ok(Self::Zigzag),
            "pitch-step" => Ok(Self::PitchStep),
            "speed-run" => Ok(Self::SpeedRun),
            _ => Err(format!(
                "manoeuvre {s:?} is not one of turning-circle, zigzag, pitch-step, speed-run"
            )),
        }
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Manoeuvre.
    pub kind: Kind,
    /// Trim speed (m/s).
    pub speed: f64,
    /// Trim depth (m).
    pub depth: f64,
    /// Fin amplitude (rad) for turning circle, zigzag and pitch step.
    pub amplitude: f64,
    /// Shaft speed (rpm): the speed-run target, or a fixed rpm for the others (default: trim).
    pub rpm: Option<f64>,
    /// Duration (s); default per manoeuvre.
    pub duration: Option<f64>,
    /// Integration step (s).
    pub step: f64,
    /// Hold depth with the paper's Phase I depth/pitch law during turning circle, zigzag and
    /// speed run (the speed run also holds heading); `false`: elevator fixed at trim.
    pub depth_hold: bool,
}

/// The paper's Phase I depth/pitch and heading laws, used here only to hold depth and heading
/// during manoeuvres (seed paper, "Heading Control" and "Depth/Pitch Control", Figs. 4-6):
/// 1 Hz, rectangular integration, gains K_D = -0.3 deg/ft, K_I = 0.01 1/s, K_theta = -1,
/// K_q = -1, K_psi = -0.3, K_r = -0.3 s, pitch command +-10 deg, fins +-25 deg. Height
/// `h = -z`; positive elevator pitches nose up, positive rudder yaws to starboard.
#[derive(Debug, Clone)]
pub struct PhaseOneHold {
    depth_cmd: f64,
    heading_cmd: f64,
    integ_deg: f64,
    last: Option<f64>,
    out: (f64, f64),
}

impl PhaseOneHold {
    /// Hold `depth` (m) and `heading` (rad), integrator pre-set to the trim `pitch + elevator`
    /// (rad) so that a trimmed start stays trimmed.
    pub fn new(depth: f64, heading: f64, trim_pitch: f64, trim_elevator: f64) -> Self {
        Self {
            depth_cmd: depth,
            heading_cmd: heading,
            integ_deg: (trim_pitch + trim_elevator).to_degrees(),
            last: None,
            out: (0.0, trim_elevator),
        }
    }

    /// (rudder, elevator) in rad for the state `x` at time `t` (updated once a second).
    pub fn update(&mut self, t: f64, x: &super::dynamics::State) -> (f64, f64) {
        use ufss_flight::units::FT;
        if self.last.is_some_and(|l| t - l < 1.0 - 1e-9) {
            return self.out;
        }
        self.last = Some(t);
        let e = (self.depth_cmd - x[idx::DEPTH]) / FT; // h - h_c in ft, h = -z
        let thc = (-0.3 * e + self.integ_deg).clamp(-10.0, 10.0);
        if e.abs() <= 25.0 && x[idx::DEPTH] / FT >= 10.0 {
            self.integ_deg += 0.01 * -0.3 * e;
        }
        let de = (-(x[idx::PITCH].to_degrees() - thc) - x[idx::Q].to_degrees()).clamp(-25.0, 25.0);
        let mut epsi = (x[idx::YAW] - self.heading_cmd).to_degrees();
        epsi = (epsi + 180.0).rem_euclid(360.0) - 180.0;
        let dr = (-0.3 * epsi - 0.3 * x[idx::R].to_degrees()).clamp(-25.0, 25.0);
        self.out = (dr.to_radians(), de.to_radians());
        self.out
    }
}

/// Result: key numbers `(name, value, unit)` and the record.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Key numbers.
    pub numbers: Vec<(&'static str, f64, &'static str)>,
    /// Time series.
    pub record: Record,
}

fn unwrap_angles(y: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(y.len());
    let mut off = 0.0;
    for (i, &v) in y.iter().enumerate() {
        if i > 0 {
            let d = v - y[i - 1];
            if d > std::f64::consts::PI {
                off -= 2.0 * std::f64::consts::PI;
            } else if d < -std::f64::consts::PI {
                off += 2.0 * std::f64::consts::PI;
            }
        }
        out.push(v + off);
    }
    out
}

/// Steady level-flight speed (m/s) at shaft speed `rpm` and `depth` (m), with the rpm the
/// motor can hold there (power limit): bisection on the trim speed. Returns
/// `(speed, rpm_used)`; `None` if no trim is found.
pub fn steady_speed_at_rpm(d: &Dynamics, rpm: f64, depth: f64, guess: f64) -> Option<(f64, f64)> {
    let p = d.params();
    let rho = d.ocean().water(depth).density;
    let wake = 1.0 - p.file.propeller.wake_fraction;
    // rpm available at speed u (command clamped by the rpm and power limits); a speed where
    // no trim exists counts as "too fast" above the guess and "too slow" below it.
    let avail = |u: f64| {
        rpm.min(p.file.propeller.max_rpm)
            .min(super::actuators::power_limited_rpm(p, wake * u, rho))
    };
    let faster = |u: f64| match trim_level(d, u, depth, 0.0) {
        Ok(t) => Some(t.inputs.rpm < avail(u)),
        Err(_) => None,
    };
    let (mut lo, mut hi);
    match faster(guess)? {
        true => {
            lo = guess;
            hi = guess * 1.25;
            while faster(hi).unwrap_or(false) {
                lo = hi;
                hi *= 1.25;
                if hi > 100.0 {
                    return None;
                }
            }
        }
        false => {
            hi = guess;
            lo = guess * 0.8;
            while !faster(lo)? {
                hi = lo;
                lo *= 0.8;
            }
        }
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if faster(mid).unwrap_or(false) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let u = 0.5 * (lo + hi);
    Some((u, avail(u)))
}

/// Time of the fin step of turning circle, zigzag and pitch step (s).
pub const STEP_TIME_S: f64 = 10.0;

/// Checks a [`Spec`] against the vehicle: finite numbers, a positive step, a fin amplitude
/// within the fins' deflection limit, a shaft speed within 0 to the motor's maximum, and a
/// duration that reaches past the fin step ([`STEP_TIME_S`]; any positive length for the
/// speed run). The message names the argument, what it was and what is allowed.
pub fn validate(d: &Dynamics, spec: &Spec) -> Result<(), String> {
    let p = d.params();
    if !(spec.step.is_finite() && spec.step > 0.0 && spec.step <= 1.0) {
        return Err(format!("step: {} s; allowed over 0 up to 1 s", spec.step));
    }
    if !(spec.speed.is_finite() && spec.speed > 0.0) {
        return Err(format!("speed: {} m/s; allowed over 0", spec.speed));
    }
    if !(spec.depth.is_finite() && spec.depth >= 0.0) {
        return Err(format!("depth: {} m; allowed 0 or more", spec.depth));
    }
    let limit = p
        .fins
        .iter()
        .map(|f| f.max_deflection)
        .fold(f64::INFINITY, f64::min);
    if !(spec.amplitude.is_finite() && spec.amplitude.abs() <= limit) {
        return Err(format!(
            "amplitude: {:.6} deg is beyond the fins' deflection limit of {:.6} deg",
            spec.amplitude.to_degrees(),
            limit.to_degrees()
        ));
    }
    if let Some(rpm) = spec.rpm {
        let max = p.file.propeller.max_rpm;
        if !(rpm.is_finite() && (0.0..=max).contains(&rpm)) {
            return Err(format!("rpm: {rpm}; the motor runs 0 to {max} rpm"));
        }
    }
    if let Some(dur) = spec.duration {
        let min = if spec.kind == Kind::SpeedRun {
            0.0
        } else {
            STEP_TIME_S
        };
        if !(dur.is_finite() && dur > min + spec.step) {
            return Err(format!(
                "duration: {dur} s; the manoeuvre needs more than {} s",
                min + spec.step
            ));
        }
    }
    Ok(())
}

/// Run a manoeuvre (the trim at `speed`, `depth` is the initial condition; fins other than
/// the manoeuvring pair stay at trim).
pub fn run(d: Dynamics, spec: &Spec) -> Result<Outcome, String> {
    validate(&d, spec)?;
    let setup = set_up(d, spec)?;
    match spec.kind {
        Kind::TurningCircle => turning_circle(setup, spec),
        Kind::Zigzag => zigzag(setup, spec),
        Kind::PitchStep => pitch_step(setup, spec),
        Kind::SpeedRun => speed_run(setup, spec),
    }
}

/// Key numbers of a manoeuvre: (name, value, unit).
type Numbers = Vec<(&'static str, f64, &'static str)>;

/// What every manoeuvre starts from: the level trim at the spec's speed and depth, the
/// simulator started there, the shaft speed to run at and the recording interval (steps).
struct Setup {
    tr: Trim,
    rpm: f64,
    sim: Simulator,
    every: usize,
}

/// The shared set-up: trim at `spec.speed`, `spec.depth`; the rpm is the spec's or the
/// trim's; a record every half second (at least every step).
fn set_up(d: Dynamics, spec: &Spec) -> Result<Setup, String> {
    let tr = trim_level(&d, spec.speed, spec.depth, 0.0).map_err(|e| e.to_string())?;
    let rpm = spec.rpm.unwrap_or(tr.inputs.rpm);
    let sim = Simulator::from_trim(d, &tr, spec.step);
    let every = ((1.0 / spec.step).round() as usize).max(1) / 2;
    let every = every.max(1);
    Ok(Setup {
        tr,
        rpm,
        sim,
        every,
    })
}

/// The depth hold of turning circle, zigzag and speed run, from the trim.
fn depth_hold(spec: &Spec, tr: &Trim) -> PhaseOneHold {
    PhaseOneHold::new(spec.depth, 0.0, tr.x[idx::PITCH], tr.elevator)
}

/// Last recorded row (zeros if none).
fn last_row(rec: &Record) -> [f64; super::sim::NSIG] {
    rec.rows.last().copied().unwrap_or([0.0; super::sim::NSIG])
}

/// Turning circle: rudder trim + amplitude (and the run rpm) from [`STEP_TIME_S`], held.
fn turning_circle(s: Setup, spec: &Spec) -> Result<Outcome, String> {
    let Setup {
        tr,
        rpm,
        mut sim,
        every,
    } = s;
    let (a, t0) = (spec.amplitude, STEP_TIME_S);
    let dur = spec.duration.unwrap_or(600.0);
    let mut hold = depth_hold(spec, &tr);
    let rec = sim
        .run(dur, every, |t, s| {
            let dr = if t >= t0 { tr.rudder + a } else { tr.rudder };
            let de = if spec.depth_hold {
                hold.update(t, s.state()).1
            } else {
                tr.elevator
            };
            Command::mixed(dr, de, 0.0, if t >= t0 { rpm } else { tr.inputs.rpm })
        })
        .map_err(|e| e.to_string())?;
    Ok(Outcome {
        numbers: turning_circle_numbers(&rec, spec),
        record: rec,
    })
}

/// Turning-circle numbers (ITTC 7.5-04-02-01): advance and transfer at 90 deg, tactical
/// diameter at 180 deg, the steady circle's diameter over the last full turn, and the
/// steady speed, speed loss, yaw rate, roll, drift angle and depth change at the end.
fn turning_circle_numbers(rec: &Record, spec: &Spec) -> Numbers {
    let t0 = STEP_TIME_S;
    let mut numbers = Vec::new();
    let psi = unwrap_angles(&rec.signal("yaw").unwrap_or_default());
    let n = rec.signal("north").unwrap_or_default();
    let e = rec.signal("east").unwrap_or_default();
    let i0 = rec.t.partition_point(|&t| t < t0);
    let dpsi: Vec<f64> = psi.iter().map(|p| (p - psi[i0]).abs()).collect();
    let at = |deg: f64| dpsi.iter().position(|v| *v >= deg.to_radians());
    if let Some(i) = at(90.0) {
        numbers.push(("advance", n[i] - n[i0], "m"));
        numbers.push(("transfer", (e[i] - e[i0]).abs(), "m"));
    }
    if let Some(i) = at(180.0) {
        numbers.push(("tactical_diameter", (e[i] - e[i0]).abs(), "m"));
    }
    // Steady circle: extents of the track over the last full turn.
    if let (Some(_), Some(last)) = (at(360.0), dpsi.last()) {
        let target = last - 2.0 * std::f64::consts::PI;
        let j = dpsi.iter().position(|v| *v >= target).unwrap_or(i0);
        let (nmin, nmax) = n[j..]
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        let (emin, emax) = e[j..]
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        numbers.push((
            "turning_diameter",
            0.5 * ((nmax - nmin) + (emax - emin)),
            "m",
        ));
    }
    let last = last_row(rec);
    let u = last[12];
    let r = last[11];
    numbers.push(("steady_speed", u, "m/s"));
    numbers.push(("speed_loss", 1.0 - u / spec.speed, "1"));
    numbers.push(("steady_yaw_rate", r.to_degrees(), "deg/s"));
    if r.abs() > 1e-9 {
        numbers.push(("diameter_from_rate", 2.0 * u / r.abs(), "m"));
    }
    numbers.push(("steady_roll", last[3].to_degrees(), "deg"));
    numbers.push(("drift_angle", (last[7]).atan2(last[6]).to_degrees(), "deg"));
    numbers.push(("depth_change", last[2] - spec.depth, "m"));
    numbers
}

/// Zigzag: from [`STEP_TIME_S`] the rudder at trim +-amplitude, switched when the heading
/// change reaches +-amplitude.
fn zigzag(s: Setup, spec: &Spec) -> Result<Outcome, String> {
    let Setup {
        tr,
        rpm,
        mut sim,
        every,
    } = s;
    let (a, t0) = (spec.amplitude, STEP_TIME_S);
    let dur = spec.duration.unwrap_or(300.0);
    let mut sign = 1.0;
    let psi0 = tr.x[idx::YAW];
    let mut hold = depth_hold(spec, &tr);
    let rec = sim
        .run(dur, every, |t, s| {
            let de = if spec.depth_hold {
                hold.update(t, s.state()).1
            } else {
                tr.elevator
            };
            if t < t0 {
                return Command::mixed(tr.rudder, de, 0.0, tr.inputs.rpm);
            }
            let dpsi = s.state()[5] - psi0;
            if sign > 0.0 && dpsi >= a {
                sign = -1.0;
            } else if sign < 0.0 && dpsi <= -a {
                sign = 1.0;
            }
            Command::mixed(tr.rudder + sign * a, de, 0.0, rpm)
        })
        .map_err(|e| e.to_string())?;
    Ok(Outcome {
        numbers: zigzag_numbers(&rec, spec, psi0),
        record: rec,
    })
}

/// Zigzag numbers: the first and second overshoots (extreme heading beyond +-amplitude after
/// each switch), the time to the first switch and the minimum speed.
fn zigzag_numbers(rec: &Record, spec: &Spec, psi0: f64) -> Numbers {
    let (a, t0) = (spec.amplitude, STEP_TIME_S);
    let mut numbers = Vec::new();
    let psi = unwrap_angles(&rec.signal("yaw").unwrap_or_default());
    let dpsi: Vec<f64> = psi.iter().map(|p| p - psi0).collect();
    // Overshoots: extreme heading beyond +-a after each switch.
    let mut over = Vec::new();
    let mut dir = 1.0;
    let mut extreme = 0.0_f64;
    let mut active = false;
    for v in &dpsi {
        if !active && dir * v >= a {
            active = true;
            extreme = dir * v;
        } else if active {
            extreme = extreme.max(dir * v);
            if dir * v < a {
                over.push(extreme - a);
                active = false;
                dir = -dir;
            }
        }
    }
    if let Some(o) = over.first() {
        numbers.push(("first_overshoot", o.to_degrees(), "deg"));
    }
    if let Some(o) = over.get(1) {
        numbers.push(("second_overshoot", o.to_degrees(), "deg"));
    }
    if let Some(i) = dpsi.iter().position(|v| *v >= a) {
        numbers.push(("time_to_first_switch", rec.t[i] - t0, "s"));
    }
    let sp = rec.signal("speed").unwrap_or_default();
    numbers.push((
        "min_speed",
        sp.iter().cloned().fold(f64::MAX, f64::min),
        "m/s",
    ));
    numbers
}

/// Pitch step: elevator trim + amplitude from [`STEP_TIME_S`], held (no depth hold).
fn pitch_step(s: Setup, spec: &Spec) -> Result<Outcome, String> {
    let Setup {
        tr,
        rpm,
        mut sim,
        every,
    } = s;
    let (a, t0) = (spec.amplitude, STEP_TIME_S);
    let dur = spec.duration.unwrap_or(60.0);
    let rec = sim
        .run(dur, every, |t, _| {
            let de = if t >= t0 {
                tr.elevator + a
            } else {
                tr.elevator
            };
            Command::mixed(tr.rudder, de, 0.0, rpm)
        })
        .map_err(|e| e.to_string())?;
    Ok(Outcome {
        numbers: pitch_step_numbers(&rec, spec),
        record: rec,
    })
}

/// Pitch-step numbers: pitch change 10 s after the step, peak pitch rate, final pitch and
/// depth change.
fn pitch_step_numbers(rec: &Record, spec: &Spec) -> Numbers {
    let t0 = STEP_TIME_S;
    let mut numbers = Vec::new();
    let th = rec.signal("pitch").unwrap_or_default();
    let q = rec.signal("q").unwrap_or_default();
    let z = rec.signal("depth").unwrap_or_default();
    let i0 = rec.t.partition_point(|&t| t < t0);
    let i10 = rec.t.partition_point(|&t| t < t0 + 10.0).min(th.len() - 1);
    numbers.push(("pitch_change_10s", (th[i10] - th[i0]).to_degrees(), "deg"));
    numbers.push((
        "peak_pitch_rate",
        q.iter().map(|v| v.abs()).fold(0.0, f64::max).to_degrees(),
        "deg/s",
    ));
    numbers.push((
        "final_pitch",
        th.last().copied().unwrap_or(0.0).to_degrees(),
        "deg",
    ));
    numbers.push((
        "depth_change",
        z.last().copied().unwrap_or(0.0) - spec.depth,
        "m",
    ));
    numbers
}

/// Speed run: the shaft speed stepped to `spec.rpm` at once (heading and depth held with the
/// Phase I laws, or the fins at trim).
fn speed_run(s: Setup, spec: &Spec) -> Result<Outcome, String> {
    let Some(target) = spec.rpm else {
        return Err("speed-run needs rpm".into());
    };
    let Setup {
        tr,
        rpm: _,
        mut sim,
        every,
    } = s;
    let dur = spec.duration.unwrap_or(600.0);
    let mut hold = depth_hold(spec, &tr);
    let rec = sim
        .run(dur, every, |t, s| {
            if spec.depth_hold {
                let (dr, de) = hold.update(t, s.state());
                Command::mixed(dr, de, 0.0, target)
            } else {
                Command::mixed(tr.rudder, tr.elevator, 0.0, target)
            }
        })
        .map_err(|e| e.to_string())?;
    Ok(Outcome {
        numbers: speed_run_numbers(&rec, spec, sim.dynamics(), target),
        record: rec,
    })
}

/// Speed-run numbers: final speed, the level-flight speed at the rpm
/// ([`steady_speed_at_rpm`]), the spread over the last 10 %, the time to 95 % of the
/// change, and the rpm, shaft power, power limit flag and depth change at the end.
fn speed_run_numbers(rec: &Record, spec: &Spec, d: &Dynamics, target: f64) -> Numbers {
    let mut numbers = Vec::new();
    let sp = rec.signal("speed").unwrap_or_default();
    let fin = *sp.last().unwrap_or(&0.0);
    let tail = &sp[sp.len() * 9 / 10..];
    let spread = tail.iter().cloned().fold(f64::MIN, f64::max)
        - tail.iter().cloned().fold(f64::MAX, f64::min);
    numbers.push(("final_speed", fin, "m/s"));
    numbers.push(("final_speed_kn", fin / ufss_flight::units::KN, "kn"));
    if let Some((u, n)) = steady_speed_at_rpm(d, target, spec.depth, spec.speed) {
        numbers.push(("level_flight_speed", u, "m/s"));
        numbers.push(("level_flight_speed_kn", u / ufss_flight::units::KN, "kn"));
        numbers.push(("level_flight_rpm", n, "rpm"));
    }
    numbers.push(("speed_spread_last_10pct", spread, "m/s"));
    let s0 = sp[0];
    if (fin - s0).abs() > 1e-6 {
        if let Some(i) = sp.iter().position(|v| ((v - s0) / (fin - s0)) >= 0.95) {
            numbers.push(("time_to_95pct", rec.t[i], "s"));
        }
    }
    let last = last_row(rec);
    numbers.push(("rpm_reached", last[17], "rpm"));
    numbers.push(("shaft_power", last[26], "W"));
    numbers.push(("power_limited", last[31], "flag"));
    numbers.push(("depth_change", last[2] - spec.depth, "m"));
    numbers
}

//! Fixed-step simulation of the vehicle with its actuators and battery, and a recorder of
//! named signals with units.
use super::actuators::{
    hold_stuck, shaft_power, step_actuators, ActuatorState, Command, Saturation,
};
use super::dynamics::{idx, Dynamics, Inputs, MassProps, ModelError, State, Wrenches, NX};
use super::trim::Trim;

/// Recorded signals: name and unit, in record order.
pub const SIGNALS: [(&str, &str); 33] = [
    ("north", "m"),
    ("east", "m"),
    ("depth", "m"),
    ("roll", "rad"),
    ("pitch", "rad"),
    ("yaw", "rad"),
    ("u", "m/s"),
    ("v", "m/s"),
    ("w", "m/s"),
    ("p", "rad/s"),
    ("q", "rad/s"),
    ("r", "rad/s"),
    ("speed", "m/s"),
    ("upper_rudder", "rad"),
    ("lower_rudder", "rad"),
    ("port_elevator", "rad"),
    ("starboard_elevator", "rad"),
    ("rpm", "rpm"),
    ("ballast", "kg"),
    ("trim", "m"),
    ("net_buoyancy", "N"),
    ("submerged_fraction", "1"),
    ("density", "kg/m^3"),
    ("current_north", "m/s"),
    ("current_east", "m/s"),
    ("thrust", "N"),
    ("shaft_power", "W"),
    ("battery_soc", "1"),
    ("sat_fin_position", "count"),
    ("sat_fin_rate", "count"),
    ("sat_rpm", "flag"),
    ("sat_power", "flag"),
    ("sat_ballast_trim", "flag"),
];
/// Number of recorded signals.
pub const NSIG: usize = SIGNALS.len();

// The record starts with the state, named as in `STATE_NAMES`.
const _: () = {
    let mut i = 0;
    while i < NX {
        let (a, b) = (
            SIGNALS[i].0.as_bytes(),
            super::dynamics::STATE_NAMES[i].as_bytes(),
        );
        assert!(a.len() == b.len());
        let mut k = 0;
        while k < a.len() {
            assert!(a[k] == b[k]);
            k += 1;
        }
        i += 1;
    }
};

/// Battery state: energy drawn (Wh, Peukert-weighted).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BatteryState {
    /// Effective energy drawn (Wh).
    pub drawn_wh: f64,
}

/// A running simulation. Time is kept as the number of steps taken, so it does not drift:
/// see [`Simulator::t`].
#[derive(Debug, Clone)]
pub struct Simulator {
    dynamics: Dynamics,
    x: State,
    act: ActuatorState,
    battery: BatteryState,
    steps: u64,
    h: f64,
    last_saturation: Saturation,
    last_power: f64,
    /// Mass properties at the actuators' ballast and trim (recomputed when they move).
    mass: MassProps,
    /// Jammed fins: the angle each is held at (rad), `None`: free.
    stuck: [Option<f64>; 4],
}

impl Simulator {
    /// A simulator at state `x0` with actuators at `act0` (the mass properties from their
    /// ballast and trim-mass position), step `h` (s). Refused when `h` is not a positive,
    /// finite step or `x0` is not finite.
    pub fn new(
        dynamics: Dynamics,
        x0: State,
        act0: ActuatorState,
        h: f64,
    ) -> Result<Self, ModelError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(ModelError(format!(
                "integration step {h} s: a step is a positive, finite number of seconds"
            )));
        }
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(ModelError(format!(
                "initial state {x0:?}: every element must be finite"
            )));
        }
        Ok(Self::assemble(dynamics, x0, act0, h))
    }

    fn assemble(dynamics: Dynamics, x: State, act: ActuatorState, h: f64) -> Self {
        let mass = dynamics.mass_props(act.ballast_kg, act.trim_m);
        Self {
            dynamics,
            x,
            act,
            battery: BatteryState::default(),
            steps: 0,
            h,
            last_saturation: Saturation::default(),
            last_power: 0.0,
            mass,
            stuck: [None; 4],
        }
    }

    /// Jams fin `fin` ([`super::params::FIN_NAMES`] order) at `angle` (rad), or frees it
    /// (`None`): a jammed fin holds the angle whatever is commanded
    /// ([`super::actuators::hold_stuck`]). Refused for a fin index beyond 3 or an angle that is
    /// not finite or beyond the fin's deflection limit.
    pub fn set_stuck(&mut self, fin: usize, angle: Option<f64>) -> Result<(), ModelError> {
        let Some(f) = self.dynamics.params().fins.get(fin) else {
            return Err(ModelError(format!("fin {fin}: the fins are numbered 0..3")));
        };
        if let Some(a) = angle {
            if !(a.is_finite() && a.abs() <= f.max_deflection + 1e-12) {
                return Err(ModelError(format!(
                    "{}: a jam angle of {} deg is beyond its deflection limit {} deg",
                    f.name,
                    a.to_degrees(),
                    f.max_deflection.to_degrees()
                )));
            }
            self.act.fins[fin] = a;
        }
        self.stuck[fin] = angle;
        Ok(())
    }

    /// The jammed fins' angles (rad; `None`: free), in [`super::params::FIN_NAMES`] order.
    pub fn stuck(&self) -> &[Option<f64>; 4] {
        &self.stuck
    }

    /// Replaces the model with `dynamics` (the same vehicle with changed parameters, e.g.
    /// [`super::Perturbation::apply`] then [`Dynamics::new`]) mid-run: the state, actuators,
    /// battery, clock and jammed fins are kept; the mass properties are recomputed at the
    /// actuators' ballast and trim.
    pub fn set_dynamics(&mut self, dynamics: Dynamics) {
        self.mass = dynamics.mass_props(self.act.ballast_kg, self.act.trim_m);
        self.dynamics = dynamics;
    }

    /// The model.
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    /// Vehicle state (12 elements, `dynamics` module docs).
    pub fn state(&self) -> &State {
        &self.x
    }

    /// Actuator positions.
    pub fn actuators(&self) -> &ActuatorState {
        &self.act
    }

    /// Battery.
    pub fn battery(&self) -> &BatteryState {
        &self.battery
    }

    /// Integration step (s).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Saturations of the last step.
    pub fn last_saturation(&self) -> &Saturation {
        &self.last_saturation
    }

    /// Time (s): steps taken times the step, computed as `steps / (1 / h)` when `1 / h` is a
    /// whole number (0.1 s, 0.05 s: the time is then exact at whole seconds, so a sampler
    /// due at 1 Hz meets it exactly), else `steps * h`.
    pub fn t(&self) -> f64 {
        let n = self.steps as f64;
        let rate = 1.0 / self.h;
        if rate.fract() == 0.0 {
            n / rate
        } else {
            n * self.h
        }
    }

    /// Mass properties in use (at the actuators' ballast and trim-mass position).
    pub fn mass(&self) -> &MassProps {
        &self.mass
    }

    /// Start from a trim (actuators at the trim values, nominal ballast and trim mass).
    pub fn from_trim(dynamics: Dynamics, trim: &Trim, h: f64) -> Self {
        let (b, tm) = dynamics.nominal_mass_state();
        let act = ActuatorState {
            fins: trim.inputs.fins,
            rpm: trim.inputs.rpm,
            ballast_kg: b,
            trim_m: tm,
        };
        Self::assemble(dynamics, trim.x, act, h)
    }

    /// Start at rest floating at the surface (level, at the depth where buoyancy equals
    /// weight), heading `psi`, actuators neutral.
    pub fn at_surface(dynamics: Dynamics, psi: f64, h: f64) -> Self {
        let (b, tm) = dynamics.nominal_mass_state();
        let mut x = [0.0; NX];
        x[idx::YAW] = psi;
        x[idx::DEPTH] = floating_depth(&dynamics);
        let act = ActuatorState {
            fins: [0.0; 4],
            rpm: 0.0,
            ballast_kg: b,
            trim_m: tm,
        };
        Self::assemble(dynamics, x, act, h)
    }

    /// Through-water speed (m/s).
    pub fn speed(&self) -> f64 {
        let vc = self.dynamics.current_body(self.t(), &self.x);
        let v = super::dynamics::linear_velocity(&self.x);
        ((v[0] - vc[0]).powi(2) + (v[1] - vc[1]).powi(2) + (v[2] - vc[2]).powi(2)).sqrt()
    }

    /// Advance one step: actuators toward `cmd`, then one RK4 step of the rigid body with the
    /// actuator positions held, then the battery. Refused when the integrated state is not
    /// finite; the simulator is then left as it was.
    pub fn step(&mut self, cmd: &Command) -> Result<(), ModelError> {
        let p = self.dynamics.params();
        let rho = self.dynamics.ocean().water(self.x[idx::DEPTH]).density;
        let va = (1.0 - p.file.propeller.wake_fraction) * self.speed();
        let mut act = self.act;
        let mut saturation = step_actuators(p, &mut act, cmd, self.h, va, rho);
        hold_stuck(&mut act, &mut saturation, &self.stuck);
        let power = shaft_power(p, act.rpm, va, rho);
        let mut battery = self.battery;
        if let Some(bt) = &p.file.battery {
            let elec = power / bt.motor_efficiency + bt.hotel_power_w;
            let peukert = (elec / bt.rated_power_w).powf(bt.peukert_exponent - 1.0);
            battery.drawn_wh += elec * peukert * self.h / 3600.0;
        }
        // Mass properties change only while the pump or trim drive runs.
        let moved = act.ballast_kg != self.act.ballast_kg || act.trim_m != self.act.trim_m;
        let new_mass = moved.then(|| self.dynamics.mass_props(act.ballast_kg, act.trim_m));
        let mass = new_mass.as_ref().unwrap_or(&self.mass);
        let inp = Inputs {
            fins: act.fins,
            rpm: act.rpm,
        };
        let x = self
            .dynamics
            .rk4_step_in(mass, self.t(), &self.x, &inp, self.h);
        if !x.iter().all(|v| v.is_finite()) {
            return Err(ModelError(format!(
                "the vehicle state is not finite after the step at t = {} s",
                self.t()
            )));
        }
        self.x = x;
        self.act = act;
        if let Some(m) = new_mass {
            self.mass = m;
        }
        self.battery = battery;
        self.last_saturation = saturation;
        self.last_power = power;
        self.steps += 1;
        Ok(())
    }

    /// Battery state of charge (1 = full); 1 when the vehicle has no battery.
    pub fn soc(&self) -> f64 {
        self.dynamics
            .params()
            .file
            .battery
            .as_ref()
            .map_or(1.0, |b| {
                (1.0 - self.battery.drawn_wh / b.capacity_wh).max(0.0)
            })
    }

    /// The current values of [`SIGNALS`].
    pub fn record(&self) -> [f64; NSIG] {
        let mut w = Wrenches::default();
        let inp = Inputs {
            fins: self.act.fins,
            rpm: self.act.rpm,
        };
        let _ = self
            .dynamics
            .derivative_in(&self.mass, self.t(), &self.x, &inp, Some(&mut w));
        let cur = self
            .dynamics
            .ocean()
            .current_ned(self.x[idx::DEPTH], self.t());
        let water = self.dynamics.ocean().water(self.x[idx::DEPTH]);
        let s = &self.last_saturation;
        let derived = [
            self.speed(),
            self.act.fins[0],
            self.act.fins[1],
            self.act.fins[2],
            self.act.fins[3],
            self.act.rpm,
            self.act.ballast_kg,
            self.act.trim_m,
            w.buoyancy.0 - self.mass.m * super::params::G,
            w.buoyancy.1,
            water.density,
            cur[0],
            cur[1],
            w.propeller[0],
            self.last_power,
            self.soc(),
            s.fin_position.iter().filter(|b| **b).count() as f64,
            s.fin_rate.iter().filter(|b| **b).count() as f64,
            f64::from(u8::from(s.rpm_limit || s.rpm_rate)),
            f64::from(u8::from(s.power_limit)),
            f64::from(u8::from(s.ballast_limit || s.trim_limit)),
        ];
        // The state first, in `idx` order (the first NX entries of SIGNALS), then the rest.
        let mut row = [0.0; NSIG];
        row[..NX].copy_from_slice(&self.x);
        row[NX..].copy_from_slice(&derived);
        row
    }

    /// Run for `duration` seconds with commands from `control(t, sim)`, recording every
    /// `record_every` steps (the first record is the initial state). Stops at the first step
    /// refused ([`Simulator::step`]).
    pub fn run<F>(
        &mut self,
        duration: f64,
        record_every: usize,
        mut control: F,
    ) -> Result<Record, ModelError>
    where
        F: FnMut(f64, &Simulator) -> Command,
    {
        let n = (duration / self.h).round() as usize;
        let every = record_every.max(1);
        let mut rec = Record::default();
        rec.push(self.t(), self.record());
        for k in 0..n {
            let cmd = control(self.t(), self);
            self.step(&cmd)?;
            if (k + 1) % every == 0 {
                rec.push(self.t(), self.record());
            }
        }
        Ok(rec)
    }
}

/// Depth of the body origin (m) at which the level vehicle at rest floats: restoring heave
/// force zero (bisection over the hull's radius band). Returns a depth below the surface
/// band when the vehicle is heavy (it then sinks).
pub fn floating_depth(d: &Dynamics) -> f64 {
    let r = 0.5 * d.params().file.hull.max_diameter_m;
    let inp = Inputs {
        fins: [0.0; 4],
        rpm: 0.0,
    };
    let heave = |z: f64| {
        let mut w = Wrenches::default();
        let mut x = [0.0; NX];
        x[idx::DEPTH] = z;
        let _ = d.derivative_with(0.0, &x, &inp, Some(&mut w));
        w.restoring[2]
    };
    let (mut lo, mut hi) = (-1.01 * r, 1.01 * r);
    if heave(hi) > 0.0 {
        return hi;
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if heave(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Recorded time series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Record {
    /// Times (s).
    pub t: Vec<f64>,
    /// Rows of [`SIGNALS`].
    pub rows: Vec<[f64; NSIG]>,
}

impl Record {
    fn push(&mut self, t: f64, row: [f64; NSIG]) {
        self.t.push(t);
        self.rows.push(row);
    }

    /// Column of signal `name`.
    pub fn signal(&self, name: &str) -> Option<Vec<f64>> {
        let i = SIGNALS.iter().position(|(n, _)| *n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// Zero-order-hold command schedule from rows `(t_i, command_i)` (ascending times).
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Times (s).
    pub t: Vec<f64>,
    /// Commands.
    pub cmd: Vec<Command>,
}

impl Schedule {
    /// The command in force at `t` (the last row with `t_i <= t`; the first before it).
    pub fn at(&self, t: f64) -> Command {
        let i = self.t.partition_point(|&ti| ti <= t + 1e-12);
        self.cmd[i.saturating_sub(1).min(self.cmd.len() - 1)]
    }
}

/// Initial condition of an open-loop run.
#[derive(Debug, Clone, PartialEq)]
pub enum Initial {
    /// Trimmed level flight at through-water `speed` (m/s), `depth` (m), `heading` (rad).
    Trim {
        /// Speed (m/s).
        speed: f64,
        /// Depth (m).
        depth: f64,
        /// Heading (rad).
        heading: f64,
    },
    /// At rest, floating at the surface.
    Surface {
        /// Heading (rad).
        heading: f64,
    },
    /// An explicit state with actuators at `fins` (rad) and `rpm`.
    State {
        /// 12-state vector.
        x: State,
        /// Fin positions (rad).
        fins: [f64; 4],
        /// Shaft speed (rpm).
        rpm: f64,
    },
}

/// Open-loop run: `rows` of commands `[upper, lower, port, starboard (rad), rpm, ballast (kg),
/// trim (m)]` held from `times` (zero-order hold); a NaN entry holds the initial value (the
/// trim or initial actuator position; for ballast and trim, no command). Records every
/// `record_every` steps of `h` seconds. Returns the record and the trim used, if any.
pub fn simulate_open_loop(
    dynamics: Dynamics,
    init: &Initial,
    times: &[f64],
    rows: &[[f64; 7]],
    duration: f64,
    h: f64,
    record_every: usize,
) -> Result<(Record, Option<Trim>), String> {
    simulate_open_loop_sensed(dynamics, init, times, rows, duration, h, record_every, None)
        .map(|(r, t, _)| (r, t))
}

/// As [`simulate_open_loop`], sampling the sensor suite `sensors` (configuration, seed)
/// before every step; returns the suite with its samples and fixes.
#[allow(clippy::too_many_arguments)]
pub fn simulate_open_loop_sensed(
    dynamics: Dynamics,
    init: &Initial,
    times: &[f64],
    rows: &[[f64; 7]],
    duration: f64,
    h: f64,
    record_every: usize,
    sensors: Option<(super::sensors::SensorConfig, u64)>,
) -> Result<(Record, Option<Trim>, Option<super::sensors::SensorSuite>), String> {
    if h.is_nan() || h <= 0.0 || h.is_infinite() {
        return Err(format!("step must be positive; got {h} s"));
    }
    if duration.is_nan() || duration < 0.0 || duration.is_infinite() {
        return Err(format!("duration must be non-negative; got {duration} s"));
    }
    if times.len() != rows.len() {
        return Err(format!(
            "{} command times but {} command rows",
            times.len(),
            rows.len()
        ));
    }
    if times.windows(2).any(|w| w[1] < w[0]) {
        return Err("command times must be non-decreasing".into());
    }
    let (mut sim, trim) = match init {
        Initial::Trim {
            speed,
            depth,
            heading,
        } => {
            let tr = super::trim::trim_level(&dynamics, *speed, *depth, *heading)
                .map_err(|e| e.to_string())?;
            (Simulator::from_trim(dynamics, &tr, h), Some(tr))
        }
        Initial::Surface { heading } => (Simulator::at_surface(dynamics, *heading, h), None),
        Initial::State { x, fins, rpm } => {
            let (b, tm) = dynamics.nominal_mass_state();
            let act = ActuatorState {
                fins: *fins,
                rpm: *rpm,
                ballast_kg: b,
                trim_m: tm,
            };
            (
                Simulator::new(dynamics, *x, act, h).map_err(|e| e.to_string())?,
                None,
            )
        }
    };
    let base = *sim.actuators();
    let cmds: Vec<Command> = rows
        .iter()
        .map(|r| {
            let pick = |v: f64, d: f64| if v.is_nan() { d } else { v };
            Command {
                fins: [
                    pick(r[0], base.fins[0]),
                    pick(r[1], base.fins[1]),
                    pick(r[2], base.fins[2]),
                    pick(r[3], base.fins[3]),
                ],
                rpm: pick(r[4], base.rpm),
                ballast_kg: if r[5].is_nan() { None } else { Some(r[5]) },
                trim_m: if r[6].is_nan() { None } else { Some(r[6]) },
            }
        })
        .collect();
    let hold = Command {
        fins: base.fins,
        rpm: base.rpm,
        ballast_kg: None,
        trim_m: None,
    };
    let sched = Schedule {
        t: times.to_vec(),
        cmd: cmds,
    };
    let mut suite = sensors.map(|(c, seed)| super::sensors::SensorSuite::new(c, seed));
    let rec = sim
        .run(duration, record_every, |t, s| {
            if let Some(su) = suite.as_mut() {
                su.sample(s);
            }
            if sched.cmd.is_empty() {
                hold
            } else {
                sched.at(t)
            }
        })
        .map_err(|e| e.to_string())?;
    Ok((rec, trim, suite))
}

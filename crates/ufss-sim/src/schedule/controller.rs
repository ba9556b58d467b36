//! Controller files (`controllers/*.toml`): which loop, the CCS period, integral action,
//! Bryson's-rule limits with their units in the key names, the estimator's noise settings, the
//! moving reference of the command changes (`[reference]`) and the schedule grid. Every key is checked (unknown keys are refused); errors name the file,
//! the key and what is allowed (`docs/phase2.md`, "Controller files").
//!
//! A controller file is read on its own ([`Controller::from_file`]: syntax, types, ranges)
//! and then resolved against a model file ([`Controller::resolve`]: the limit keys name the
//! model's states and inputs, the axes its A and B entries).

use crate::files::{key_line, FileError, Problem};
use crate::ident::model_file::ModelSpec;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use ufss_flight::ident::{Entry, Matrix};
use ufss_flight::lqg::MAX_AXES;
use ufss_flight::units;

/// Most levels on one schedule axis.
pub const MAX_LEVELS: usize = 16;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    name: Option<String>,
    description: Option<String>,
    #[serde(rename = "loop")]
    loop_: String,
    period_s: f64,
    integral_state: Option<String>,
    integral_time_s: Option<f64>,
    limits: BTreeMap<String, f64>,
    #[serde(default)]
    estimator: RawEstimator,
    #[serde(default)]
    reference: BTreeMap<String, f64>,
    schedule: Option<RawSchedule>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawEstimator {
    process_noise_scale: Option<f64>,
    measurement_noise_scale: Option<f64>,
    input_delay_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSchedule {
    axis: Vec<RawAxis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    name: String,
    from: Option<f64>,
    to: Option<f64>,
    points: Option<i64>,
    levels: Option<Vec<f64>>,
}

/// Which autopilot loop a controller is for (its model's input must be the named fin).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Loop {
    /// Depth/pitch, input `elevator`.
    Depth,
    /// Heading, input `rudder`.
    Heading,
}

impl Loop {
    /// The loop's name in files.
    pub fn name(self) -> &'static str {
        match self {
            Loop::Depth => "depth",
            Loop::Heading => "heading",
        }
    }
    /// The model input this loop drives.
    pub fn input(self) -> &'static str {
        match self {
            Loop::Depth => "elevator",
            Loop::Heading => "rudder",
        }
    }
}

/// One schedule axis as written: a model entry name and its increasing levels.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisSpec {
    name: String,
    levels: Vec<f64>,
}

impl AxisSpec {
    /// The entry's name (`A12`).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The levels, strictly increasing.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }
}

/// A checked controller file (not yet tied to a model).
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    file: String,
    text: String,
    name: String,
    description: String,
    loop_: Loop,
    period_s: f64,
    integral_state: Option<String>,
    integral_time_s: Option<f64>,
    limits: Vec<(String, f64)>,
    process_noise_scale: f64,
    measurement_noise_scale: f64,
    input_delay_s: Option<f64>,
    /// `[reference] rate_<unit>` (or `dive_angle_<unit>`) as written: (key, value).
    reference_rate: Option<(String, f64)>,
    /// `[reference] accel_time_s`.
    reference_accel_s: f64,
    axes: Vec<AxisSpec>,
}

/// A limit key resolved: what it weights and its value in the model's unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Limit {
    /// The key as written (`pitch_max_deg`).
    pub key: String,
    /// State index (`Some`) or input index (`None`, with `input`).
    pub state: Option<usize>,
    /// Input index when the key names an input.
    pub input: Option<usize>,
    /// The limit in the model's unit of that state or input.
    pub value: f64,
}

/// A controller resolved against a model: the numbers the design takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    /// Bryson limit per state (model units; `inf`: not weighted).
    pub state_max: Vec<f64>,
    /// Bryson limit of the integral (state unit x s; `inf` when no integral).
    pub integral_max: f64,
    /// Bryson limit per input (model units).
    pub input_max: Vec<f64>,
    /// The integrated state, and the output that measures it.
    pub integral: Option<(usize, usize)>,
    /// Process-noise variance per state (the model's, scaled).
    pub process_var: Vec<f64>,
    /// Measurement-noise variance per output (the model's, scaled).
    pub measurement_var: Vec<f64>,
    /// The schedule axes as model entries with their levels.
    pub axes: Vec<(String, Entry, Vec<f64>)>,
    /// How the reference of the regulated (integrated) state moves toward a new command
    /// (`[reference]`), and the time it takes to reach that rate (`accel_time_s`, s); `None`:
    /// no reference, the LQG flies only within the capture band.
    pub reference: Option<(ReferenceSpec, f64)>,
}

/// A controller file's `[reference]`, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReferenceSpec {
    /// `rate_<unit>`: at this rate, in the model's unit of the regulated state per second.
    Rate(f64),
    /// `dive_angle_<unit>` (a depth loop's): at the measured speed times the sine of this
    /// angle (rad).
    DiveAngle(f64),
}

impl Controller {
    /// Reads and checks a controller file.
    pub fn from_file(path: &Path) -> Result<Self, FileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FileError::unreadable(path, "controller", &e))?;
        Self::from_str_named(&text, &path.display().to_string())
    }

    /// Parses and checks controller text; `file` names it in messages.
    pub fn from_str_named(text: &str, file: &str) -> Result<Self, FileError> {
        let raw: RawController =
            toml::from_str(text).map_err(|e| FileError::toml(file, text, &e))?;
        let mut problems = Vec::new();
        let c = check(raw, file, text, &mut problems);
        if problems.is_empty() {
            Ok(c)
        } else {
            Err(lined(file, text, problems))
        }
    }

    /// The on-line identifier's input delay (`[estimator] input_delay_s`, s): how late the
    /// plant receives the CCS's held command (the fin servos' lag), which the identifier
    /// running in the CCS takes ([`ufss_flight::ident::Settings::input_delay_s`]); `None`:
    /// the model file's. A log's own sampling is the identify command's business, not this.
    pub fn input_delay_s(&self) -> Option<f64> {
        self.input_delay_s
    }

    /// The file it was read from.
    pub fn file(&self) -> &str {
        &self.file
    }
    /// Its name (the file stem when not given).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Its description.
    pub fn description(&self) -> &str {
        &self.description
    }
    /// The loop.
    pub fn loop_kind(&self) -> Loop {
        self.loop_
    }
    /// The CCS period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }
    /// The schedule axes (empty: no `[schedule]`).
    pub fn axes(&self) -> &[AxisSpec] {
        &self.axes
    }

    fn problem(&self, key: &str, message: String) -> FileError {
        lined(
            &self.file,
            &self.text,
            vec![Problem {
                line: None,
                key: key.into(),
                message,
            }],
        )
    }

    /// Ties the limits, integral state and axes to `model`'s states, inputs, outputs and
    /// entries; every problem found is reported, naming this file's key.
    pub fn resolve(&self, model: &ModelSpec) -> Result<Resolved, FileError> {
        let mut problems: Vec<FileError> = Vec::new();
        if model.nu() != 1 || model.inputs[0] != self.loop_.input() {
            problems.push(self.problem(
                "loop",
                format!(
                    "the {} loop drives the input {:?}; model {} has inputs [{}] (a design is \
                     single-input)",
                    self.loop_.name(),
                    self.loop_.input(),
                    model.file,
                    model.inputs.join(", ")
                ),
            ));
        }
        let nx = model.nx();
        let mut state_max = vec![f64::INFINITY; nx];
        let mut input_max = vec![f64::NAN; model.nu()];
        for (key, value) in &self.limits {
            match limit_target(model, key) {
                Ok((state, input, factor)) => {
                    if let Some(i) = state {
                        state_max[i] = value * factor;
                    }
                    if let Some(j) = input {
                        input_max[j] = value * factor;
                    }
                }
                Err(m) => problems.push(self.problem(&format!("limits.{key}"), m)),
            }
        }
        for (j, v) in input_max.iter().enumerate() {
            if v.is_nan() {
                let unit = &model.input_units[j];
                problems.push(self.problem(
                    "limits",
                    format!(
                        "no limit for the input {0} (R must be positive definite); add \
                         {0}_max_{1}",
                        model.inputs[j],
                        suffix(unit)
                    ),
                ));
            }
        }
        let mut integral = None;
        let mut integral_max = f64::INFINITY;
        if let Some(s) = &self.integral_state {
            match model.states.iter().position(|x| x == s) {
                None => problems.push(self.problem(
                    "integral_state",
                    format!(
                        "not a state of {}; allowed: {}",
                        model.file,
                        model.states.join(", ")
                    ),
                )),
                Some(i) => {
                    let measured = model.h.iter().position(|row| {
                        row.iter()
                            .enumerate()
                            .all(|(j, &v)| v == if j == i { 1.0 } else { 0.0 })
                    });
                    match measured {
                        None => problems.push(self.problem(
                            "integral_state",
                            format!(
                                "the integral accumulates the measured {s}, but no output of {} \
                                 is that state alone",
                                model.file
                            ),
                        )),
                        Some(o) => integral = Some((i, o)),
                    }
                    if state_max[i].is_finite() {
                        integral_max = state_max[i] * self.integral_time_s.unwrap_or(f64::NAN);
                    } else {
                        problems.push(self.problem(
                            "integral_state",
                            format!(
                                "the integral's Bryson limit is {s}'s limit times integral_time_s: \
                                 add {s}_max_{} to [limits]",
                                suffix(&model.state_units[i])
                            ),
                        ));
                    }
                }
            }
        }
        // Without the integrated state (not named, or refused above) there is nothing for a
        // reference to move, and that is already reported.
        let reference = match (&self.reference_rate, integral) {
            (Some((key, v)), Some((i, _))) => match reference_target(model, i, key, *v) {
                Ok(r) => Some((r, self.reference_accel_s)),
                Err(m) => {
                    problems.push(self.problem(&format!("reference.{key}"), m));
                    None
                }
            },
            _ => None,
        };
        let scale_p = self.process_noise_scale * self.process_noise_scale;
        let scale_m = self.measurement_noise_scale * self.measurement_noise_scale;
        let mut process_var = vec![0.0; nx];
        for &(i, s) in &model.process_noise {
            process_var[i] = s * s * scale_p;
        }
        let measurement_var = model
            .measurement_sigma
            .iter()
            .map(|s| s * s * scale_m)
            .collect();
        let mut axes = Vec::new();
        for (k, a) in self.axes.iter().enumerate() {
            let key = format!("schedule.axis[{}].name", k + 1);
            match Entry::parse(&a.name) {
                Ok(e) if in_model(model, &e) => axes.push((a.name.clone(), e, a.levels.clone())),
                _ => problems.push(self.problem(
                    &key,
                    format!(
                        "{:?} is not an entry of {}; allowed: {}",
                        a.name,
                        model.file,
                        model.allowed_entries()
                    ),
                )),
            }
        }
        if problems.is_empty() {
            Ok(Resolved {
                state_max,
                integral_max,
                input_max,
                integral,
                process_var,
                measurement_var,
                axes,
                reference,
            })
        } else {
            let mut all = problems.remove(0);
            for p in problems {
                all.problems.extend(p.problems);
            }
            Err(all.in_file_order())
        }
    }
}

fn in_model(model: &ModelSpec, e: &Entry) -> bool {
    match e.matrix {
        Matrix::A => e.row < model.nx() && e.col < model.nx(),
        Matrix::B => e.row < model.nx() && e.col < model.nu(),
    }
}

fn suffix(unit: &str) -> String {
    let mut buf = [0u8; 16];
    units::key_suffix(unit, &mut buf).to_string()
}

/// What a limit key names: (state, input, factor from the key's unit to the model's unit).
fn limit_target(
    model: &ModelSpec,
    key: &str,
) -> Result<(Option<usize>, Option<usize>, f64), String> {
    let names = model
        .states
        .iter()
        .zip(&model.state_units)
        .enumerate()
        .map(|(i, (n, u))| (Some(i), None, n, u))
        .chain(
            model
                .inputs
                .iter()
                .zip(&model.input_units)
                .enumerate()
                .map(|(j, (n, u))| (None, Some(j), n, u)),
        );
    let mut allowed = Vec::new();
    for (state, input, name, unit) in names {
        allowed.push(format!("{name}_max_{}", suffix(unit)));
        let Some(rest) = key.strip_prefix(&format!("{name}_max_")) else {
            continue;
        };
        let dim = units::unit(unit).map(|u| u.dimension);
        for u in units::UNITS.iter().filter(|u| Some(u.dimension) == dim) {
            if suffix(u.name) == rest {
                let f = units::factor(u.name, unit).unwrap_or(f64::NAN);
                return Ok((state, input, f));
            }
        }
        let same: Vec<String> = units::UNITS
            .iter()
            .filter(|u| Some(u.dimension) == dim)
            .map(|u| suffix(u.name))
            .collect();
        return Err(format!(
            "unit {rest:?} is not a unit of {name} ({}); allowed suffixes: {}",
            dim.unwrap_or("?"),
            same.join(", ")
        ));
    }
    Err(format!(
        "not a state or input of {}; allowed: {}",
        model.file,
        allowed.join(", ")
    ))
}

/// A `[reference]` key and its value resolved against the model's integrated state `i`:
/// `rate_<unit>` (a rate of the state's dimension, to the model's unit of it per second) or,
/// for a length (depth) state, `dive_angle_<unit>` (an angle, to rad, at most 90 deg).
fn reference_target(
    model: &ModelSpec,
    i: usize,
    key: &str,
    value: f64,
) -> Result<ReferenceSpec, String> {
    let state = &model.states[i];
    let state_unit = &model.state_units[i];
    let per_s = format!("{state_unit}/s");
    let dim = |u: &str| units::unit(u).map(|u| u.dimension);
    let of_dim = |d: Option<&str>| -> Vec<&units::Unit> {
        units::UNITS
            .iter()
            .filter(|u| d.is_some() && Some(u.dimension) == d)
            .collect()
    };
    let rates = of_dim(dim(&per_s));
    let is_length = dim(state_unit) == Some("length");
    let angles = if is_length {
        of_dim(Some("angle"))
    } else {
        Vec::new()
    };
    let allowed = rates
        .iter()
        .map(|u| format!("rate_{}", suffix(u.name)))
        .chain(
            angles
                .iter()
                .map(|u| format!("dive_angle_{}", suffix(u.name))),
        )
        .collect::<Vec<_>>()
        .join(", ");
    let refused = |why: String| Err(format!("{why}; allowed: {allowed}"));
    // check_reference let only these kinds through.
    let Some((kind, unit)) = ReferenceKey::of(key) else {
        return refused("not a [reference] key".into());
    };
    if unit.is_empty() {
        return refused(format!(
            "the unit goes in the key ({key}_<unit>, a unit of {})",
            match kind {
                ReferenceKey::Rate => format!("{state}'s rate, {per_s}"),
                ReferenceKey::DiveAngle => "angle".into(),
            }
        ));
    }
    match kind {
        ReferenceKey::Rate => match rates.iter().find(|u| suffix(u.name) == unit) {
            Some(u) => Ok(ReferenceSpec::Rate(
                value * units::factor(u.name, &per_s).unwrap_or(f64::NAN),
            )),
            None => refused(format!(
                "{unit:?} is not a unit of {state}'s rate ({per_s}, {})",
                dim(&per_s).unwrap_or("a unit this build does not know")
            )),
        },
        ReferenceKey::DiveAngle if !is_length => refused(format!(
            "a dive angle moves a depth (a length state); {state} is in {state_unit}"
        )),
        ReferenceKey::DiveAngle => match angles.iter().find(|u| suffix(u.name) == unit) {
            Some(u) => {
                let rad = value * units::factor(u.name, "rad").unwrap_or(f64::NAN);
                if rad > core::f64::consts::FRAC_PI_2 {
                    let in_deg = if u.name == "deg" {
                        String::new()
                    } else {
                        format!(" ({:.1} deg)", rad.to_degrees())
                    };
                    Err(format!(
                        "{value} {}{in_deg}; a dive angle is at most 90 deg",
                        u.name
                    ))
                } else {
                    Ok(ReferenceSpec::DiveAngle(rad))
                }
            }
            None => refused(format!("{unit:?} is not an angle unit")),
        },
    }
}

fn lined(file: &str, text: &str, mut problems: Vec<Problem>) -> FileError {
    for p in &mut problems {
        p.line = p.line.or_else(|| key_line(text, &p.key));
    }
    FileError {
        file: file.into(),
        problems,
    }
    .in_file_order()
}

/// The longest `[reference] accel_time_s` (s).
pub const MAX_ACCEL_TIME_S: f64 = 3600.0;

/// The kinds of `[reference]` key that say how the reference moves (the unit follows in the
/// key: `rate_ft_s`, `dive_angle_deg`).
#[derive(Clone, Copy, PartialEq, Eq)]
enum ReferenceKey {
    /// `rate_<unit>`: a rate of the integrated state.
    Rate,
    /// `dive_angle_<unit>`: a dive angle at the measured speed.
    DiveAngle,
}

impl ReferenceKey {
    /// The kind of `key` with the unit it names (`""`: none given), if it is one.
    fn of(key: &str) -> Option<(Self, &str)> {
        [(Self::Rate, "rate"), (Self::DiveAngle, "dive_angle")]
            .into_iter()
            .find_map(|(kind, stem)| match key.strip_prefix(stem)? {
                "" => Some((kind, "")),
                rest => rest.strip_prefix('_').map(|unit| (kind, unit)),
            })
    }
}

/// `[reference]` read on its own: at most one `rate_<unit>` or `dive_angle_<unit>` (finite,
/// over 0; the unit is checked against the model in [`Controller::resolve`]), with the
/// required `accel_time_s` (over 0, at most [`MAX_ACCEL_TIME_S`]) and an `integral_state`
/// (the state whose command the reference moves). Returns the (key, value) and the
/// acceleration time (NaN when not given).
fn check_reference(
    mut raw: BTreeMap<String, f64>,
    has_integral_state: bool,
    add: &mut dyn FnMut(&str, String),
) -> (Option<(String, f64)>, f64) {
    let accel = raw.remove("accel_time_s");
    let mut reference: Option<(String, f64)> = None;
    for (k, &v) in &raw {
        let key = format!("reference.{k}");
        let Some((kind, _)) = ReferenceKey::of(k) else {
            add(
                &key,
                "not a [reference] key; allowed: one of rate_<unit> or dive_angle_<unit> (the \
                 unit in the key: rate_ft_s, dive_angle_deg) and accel_time_s"
                    .into(),
            );
            continue;
        };
        if !(v.is_finite() && v > 0.0) {
            let what = match kind {
                ReferenceKey::Rate => "a reference rate",
                ReferenceKey::DiveAngle => "a dive angle",
            };
            add(
                &key,
                format!("{v}; {what} must be finite and over 0 (leave out [reference] for none)"),
            );
        }
        if let Some((first, _)) = &reference {
            add(
                &key,
                format!(
                    "a second reference besides {first}; give one of rate_<unit> or \
                     dive_angle_<unit>"
                ),
            );
            continue;
        }
        if !has_integral_state {
            add(
                &key,
                "a reference moves the command of the integrated state, and there is none: \
                 name it in integral_state (with integral_time_s)"
                    .into(),
            );
        }
        reference = Some((k.clone(), v));
    }
    match (&reference, accel) {
        (Some((k, _)), None) => add(
            "reference.accel_time_s",
            format!(
                "required with {k}: the time the reference takes to reach its rate and to stop \
                 from it (over 0, at most {MAX_ACCEL_TIME_S} s)"
            ),
        ),
        (None, Some(_)) => add(
            "reference.accel_time_s",
            "given without a reference; add one of rate_<unit> or dive_angle_<unit>, or leave \
             out [reference]"
                .into(),
        ),
        (_, Some(t)) if !(t.is_finite() && t > 0.0 && t <= MAX_ACCEL_TIME_S) => add(
            "reference.accel_time_s",
            format!("{t}; must be finite, over 0 and at most {MAX_ACCEL_TIME_S} s"),
        ),
        _ => {}
    }
    (reference, accel.unwrap_or(f64::NAN))
}

fn check(raw: RawController, file: &str, text: &str, problems: &mut Vec<Problem>) -> Controller {
    let mut add = |key: &str, message: String| {
        problems.push(Problem {
            line: None,
            key: key.into(),
            message,
        })
    };
    let loop_ = match raw.loop_.as_str() {
        "depth" => Loop::Depth,
        "heading" => Loop::Heading,
        other => {
            add("loop", format!("{other:?}; allowed: depth, heading"));
            Loop::Depth
        }
    };
    if !(raw.period_s.is_finite() && raw.period_s > 0.0 && raw.period_s <= 60.0) {
        add(
            "period_s",
            format!("{}; must be over 0 and at most 60 s", raw.period_s),
        );
    }
    match (&raw.integral_state, raw.integral_time_s) {
        (Some(_), None) => add(
            "integral_time_s",
            "required with integral_state (the integral's Bryson limit is the state's limit \
             times this time)"
                .into(),
        ),
        (None, Some(_)) => add(
            "integral_time_s",
            "given without integral_state; name the integrated state or drop this key".into(),
        ),
        (_, Some(t)) if !(t.is_finite() && t > 0.0) => add(
            "integral_time_s",
            format!("{t}; must be a finite time over 0 s"),
        ),
        _ => {}
    }
    for (k, &v) in &raw.limits {
        if !(v.is_finite() && v > 0.0) {
            add(
                &format!("limits.{k}"),
                format!(
                    "{v}; a Bryson limit must be finite and over 0 (omit the key for no weight)"
                ),
            );
        }
    }
    let mut scale = |key: &str, v: Option<f64>| {
        let v = v.unwrap_or(1.0);
        if !(v.is_finite() && v > 0.0) {
            add(
                &format!("estimator.{key}"),
                format!("{v}; must be finite and over 0"),
            );
        }
        v
    };
    let process_noise_scale = scale("process_noise_scale", raw.estimator.process_noise_scale);
    let measurement_noise_scale = scale(
        "measurement_noise_scale",
        raw.estimator.measurement_noise_scale,
    );
    let input_delay_s = raw.estimator.input_delay_s;
    if let Some(d) = input_delay_s {
        let most = ufss_flight::ident::MAX_INPUT_DELAY_STEPS as f64 * raw.period_s;
        if !(d.is_finite() && d >= 0.0 && d <= most) {
            add(
                "estimator.input_delay_s",
                format!("{d}; must be finite, from 0 s to 16 periods ({most} s)"),
            );
        }
    }
    let (reference_rate, accel) =
        check_reference(raw.reference, raw.integral_state.is_some(), &mut add);
    let mut axes = Vec::new();
    if let Some(s) = raw.schedule {
        if s.axis.is_empty() || s.axis.len() > MAX_AXES {
            add(
                "schedule.axis",
                format!("{} axes given; allowed 1 to {MAX_AXES}", s.axis.len()),
            );
        }
        for (k, a) in s.axis.into_iter().enumerate() {
            let key = |leaf: &str| format!("schedule.axis[{}].{leaf}", k + 1);
            if axes.iter().any(|b: &AxisSpec| b.name == a.name) {
                add(&key("name"), format!("{:?} is already an axis", a.name));
            }
            let levels = match (a.levels, a.from, a.to, a.points) {
                (Some(l), None, None, None) => {
                    if let Some(i) = l.iter().position(|v| !v.is_finite()) {
                        add(&key("levels"), format!("level {} is not finite", i + 1));
                    } else if let Some(i) = (1..l.len()).find(|&i| l[i] <= l[i - 1]) {
                        add(
                            &key("levels"),
                            format!(
                                "levels must be strictly increasing: level {} ({}) is not above \
                                 level {} ({})",
                                i + 1,
                                l[i],
                                i,
                                l[i - 1]
                            ),
                        );
                    }
                    l
                }
                (None, Some(from), Some(to), Some(points)) => {
                    if !(from.is_finite() && to.is_finite() && from < to) {
                        add(
                            &key("to"),
                            format!("from = {from}, to = {to}: both finite, to above from"),
                        );
                    }
                    if !(2..=MAX_LEVELS as i64).contains(&points) {
                        add(
                            &key("points"),
                            format!("{points}; allowed 2 to {MAX_LEVELS}"),
                        );
                    }
                    let n = points.clamp(2, MAX_LEVELS as i64) as usize;
                    (0..n)
                        .map(|i| from + (to - from) * i as f64 / (n - 1) as f64)
                        .collect()
                }
                _ => {
                    add(
                        &key("levels"),
                        "give either levels = [...] or from, to and points".into(),
                    );
                    Vec::new()
                }
            };
            if !(2..=MAX_LEVELS).contains(&levels.len()) && !levels.is_empty() {
                add(
                    &key("levels"),
                    format!("{} levels; allowed 2 to {MAX_LEVELS}", levels.len()),
                );
            }
            axes.push(AxisSpec {
                name: a.name,
                levels,
            });
        }
    }
    let stem = Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Controller {
        file: file.into(),
        text: text.into(),
        name: raw.name.unwrap_or(stem),
        description: raw.description.unwrap_or_default(),
        loop_,
        period_s: raw.period_s,
        integral_state: raw.integral_state,
        integral_time_s: raw.integral_time_s,
        limits: raw.limits.into_iter().collect(),
        process_noise_scale,
        measurement_noise_scale,
        input_delay_s,
        reference_rate,
        reference_accel_s: accel,
        axes,
    }
}

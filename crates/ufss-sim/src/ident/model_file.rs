//! Model files for the identifier (`models/*.toml`): the linear model of seed paper eqs. (1)-(3),
//! the parameters to identify and the identifier settings.
//!
//! Every key is checked (unknown keys are refused); errors name the file, the key and what is
//! allowed. The accepted keys are documented in `docs/identifier.md` and shown by
//! `models/ufss_depth.toml`.

use crate::files::{key_line, FileError, Problem};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use ufss_flight::ident::{Entry, Matrix};
use ufss_flight::units;

/// Largest sizes the ground-side runner dispatches to (states, inputs, outputs, parameters).
pub const MAX_STATES: usize = 12;
/// Largest number of inputs.
pub const MAX_INPUTS: usize = 4;
/// Largest number of outputs.
pub const MAX_OUTPUTS: usize = 8;
/// Largest number of identified parameters.
pub const MAX_PARAMETERS: usize = 6;

/// A model file that could not be used: every problem found, one line each
/// ([`crate::files::FileError`]: `file:line: key: what; what is allowed`).
pub type ModelError = FileError;

/// One problem at `key` (dotted path, e.g. `parameters.A99`) of model file `file`.
fn problem(file: &str, key: &str, message: String) -> ModelError {
    FileError::one(file, None, key, message)
}

/// Every problem of one model file, gathered while the checks run on.
struct Collect<'a> {
    file: &'a str,
    problems: Vec<Problem>,
}

impl Collect<'_> {
    fn add(&mut self, key: &str, message: String) {
        self.problems
            .extend(problem(self.file, key, message).problems);
    }
    /// The value of a check, or `None` with its problems recorded.
    fn take<T>(&mut self, r: Result<T, ModelError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.problems.extend(e.problems);
                None
            }
        }
    }
    fn finish(self) -> Result<(), ModelError> {
        if self.problems.is_empty() {
            Ok(())
        } else {
            Err(FileError {
                file: self.file.into(),
                problems: self.problems,
            })
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: Option<String>,
    description: Option<String>,
    states: Vec<String>,
    state_units: Option<Vec<String>>,
    inputs: Vec<String>,
    input_units: Option<Vec<String>>,
    outputs: Vec<String>,
    output_units: Option<Vec<String>>,
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    b: Vec<Vec<f64>>,
    #[serde(rename = "H")]
    h: Vec<Vec<f64>>,
    process_noise: BTreeMap<String, f64>,
    measurement_noise: BTreeMap<String, f64>,
    #[serde(default)]
    parameters: BTreeMap<String, RawParameter>,
    identifier: RawIdentifier,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    initial: f64,
    sigma: f64,
    tau_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIdentifier {
    batch_s: f64,
    fine_steps: i64,
    gate_sigma: Option<f64>,
    reinit_after: Option<i64>,
    input_delay_s: Option<f64>,
    initial_state_sigma: Option<BTreeMap<String, f64>>,
}

/// A parameter to identify (seed paper, "Parameter Model").
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterEntry {
    /// The paper's 1-based name, e.g. `A12`.
    pub name: String,
    /// The entry of A or B.
    pub entry: Entry,
    /// Initial nominal value p-bar(t0).
    pub initial: f64,
    /// A-priori standard deviation.
    pub sigma: f64,
    /// Markov correlation time (s), `inf` for a random constant.
    pub tau_s: f64,
}

/// A validated model file.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSpec {
    /// Where it was read from (for messages).
    pub file: String,
    /// Model name.
    pub name: String,
    /// Description.
    pub description: String,
    /// State names.
    pub states: Vec<String>,
    /// State units.
    pub state_units: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Input units.
    pub input_units: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Output units.
    pub output_units: Vec<String>,
    /// A (nx x nx), nominal values.
    pub a: Vec<Vec<f64>>,
    /// B (nx x nu).
    pub b: Vec<Vec<f64>>,
    /// H (nz x nx).
    pub h: Vec<Vec<f64>>,
    /// Process-noise inputs: (state index driven, standard deviation of the piecewise-constant
    /// noise, eq. (3d)). Gamma's columns are the unit vectors of these states (eq. (3c)).
    pub process_noise: Vec<(usize, f64)>,
    /// Measurement-noise standard deviation per output (eq. (2)).
    pub measurement_sigma: Vec<f64>,
    /// Parameters to identify, in key order.
    pub parameters: Vec<ParameterEntry>,
    /// Batch interval Delta t (s).
    pub batch_s: f64,
    /// Fine steps per batch (Dt = batch_s / fine_steps).
    pub fine_steps: usize,
    /// Residual gate (standard deviations).
    pub gate_sigma: Option<f64>,
    /// Lock-out recovery: consecutive rejections of one output before the measured states are
    /// re-initialized from it (0: never; default
    /// [`ufss_flight::ident::Settings::DEFAULT_REINIT_AFTER`]).
    pub reinit_after: u32,
    /// Input delay (s, 0 to the fine step Dt; default 0, the paper's zero-order hold):
    /// [`ufss_flight::ident::Settings::input_delay_s`].
    pub input_delay_s: f64,
    /// Initial state standard deviations.
    pub initial_state_sigma: Vec<f64>,
}

/// Units a model may state (their dimensions and sizes are in [`ufss_flight::units::UNITS`]).
pub const UNITS: &[&str] = &[
    "deg", "rad", "deg/s", "rad/s", "deg/s^2", "rad/s^2", "ft", "m", "ft/s", "m/s", "ft/s^2",
    "m/s^2", "s", "1",
];

/// The paper's unit of each dimension (deg, ft, s): what model values are expressed in.
const PAPER_UNITS: &[&str] = &["deg", "deg/s", "deg/s^2", "ft", "ft/s", "ft/s^2", "s", "1"];

/// Dimension of a model unit string and its factor to the paper's unit of that dimension.
pub fn unit_info(u: &str) -> Option<(&'static str, f64)> {
    if !UNITS.contains(&u) {
        return None;
    }
    let unit = units::unit(u)?;
    let base = PAPER_UNITS
        .iter()
        .filter_map(|b| units::unit(b))
        .find(|b| b.dimension == unit.dimension)?;
    Some((unit.dimension, unit.si / base.si))
}

impl ModelSpec {
    /// Reads and validates a model file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        let file = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| FileError::unreadable(path, "model", &e))?;
        Self::from_str_named(&text, &file)
    }

    /// Parses and validates model text; `file` names it in messages.
    pub fn from_str_named(text: &str, file: &str) -> Result<Self, ModelError> {
        let raw: RawModel = toml::from_str(text).map_err(|e| FileError::toml(file, text, &e))?;
        validate(raw, file).map_err(|mut e| {
            // Checks run on the parsed model: find each key's line in the text.
            for p in &mut e.problems {
                p.line = p.line.or_else(|| key_line(text, &p.key));
            }
            e.in_file_order()
        })
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.states.len()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.inputs.len()
    }
    /// Number of outputs.
    pub fn nz(&self) -> usize {
        self.outputs.len()
    }
    /// Number of parameters.
    pub fn np(&self) -> usize {
        self.parameters.len()
    }
    /// Fine step Dt (s).
    pub fn dt(&self) -> f64 {
        self.batch_s / self.fine_steps as f64
    }

    /// The value of an entry in the nominal A or B.
    pub fn entry_value(&self, e: &Entry) -> f64 {
        match e.matrix {
            Matrix::A => self.a[e.row][e.col],
            Matrix::B => self.b[e.row][e.col],
        }
    }

    /// A copy with the named entries set (e.g. to make truth for a simulation).
    pub fn with_entry(&self, e: &Entry, v: f64) -> Self {
        let mut m = self.clone();
        match e.matrix {
            Matrix::A => m.a[e.row][e.col] = v,
            Matrix::B => m.b[e.row][e.col] = v,
        }
        m
    }

    /// The model with every parameter fixed at its initial value (written into A or B) and
    /// none left to identify: what `ufss validate` / `identify --fixed` evaluate.
    pub fn fixed(&self) -> Self {
        let mut m = self.clone();
        for p in &self.parameters {
            m = m.with_entry(&p.entry, p.initial);
        }
        m.parameters.clear();
        m
    }

    /// A copy identifying `names` instead of the file's parameters (each with the given
    /// initial value, sigma and tau); errors as for the file.
    pub fn with_parameters(&self, params: &[(&str, f64, f64, f64)]) -> Result<Self, ModelError> {
        let mut m = self.clone();
        m.parameters.clear();
        for &(name, initial, sigma, tau_s) in params {
            let key = format!("parameters.{name}");
            let p = check_parameter(&m, &key, name, initial, sigma, tau_s)?;
            if m.parameters.iter().any(|q| q.entry == p.entry) {
                return Err(m.err(&key, "names the same entry twice".into()));
            }
            m.parameters.push(p);
        }
        if m.parameters.is_empty() || m.parameters.len() > MAX_PARAMETERS {
            return Err(m.err(
                "parameters",
                format!("between 1 and {MAX_PARAMETERS} parameters required"),
            ));
        }
        Ok(m)
    }

    fn err(&self, key: &str, message: String) -> ModelError {
        problem(&self.file, key, message)
    }

    /// Allowed parameter names, for messages (`A11..A55, B11..B51`).
    pub fn allowed_entries(&self) -> String {
        format!(
            "entries of A ({nx} x {nx}) or B ({nx} x {nu}), 1-based: A11..{a}, B11..{b}",
            nx = self.nx(),
            nu = self.nu(),
            a = name_of(Matrix::A, self.nx(), self.nx()),
            b = name_of(Matrix::B, self.nx(), self.nu()),
        )
    }
}

fn name_of(m: Matrix, r: usize, c: usize) -> String {
    let mut buf = [0u8; 12];
    Entry::new(m, r.saturating_sub(1), c.saturating_sub(1))
        .name(&mut buf)
        .to_string()
}

fn check_parameter(
    m: &ModelSpec,
    key: &str,
    name: &str,
    initial: f64,
    sigma: f64,
    tau_s: f64,
) -> Result<ParameterEntry, ModelError> {
    let entry = Entry::parse(name).map_err(|_| {
        m.err(
            key,
            format!(
                "`{name}` is not a parameter name; allowed: {}",
                m.allowed_entries()
            ),
        )
    })?;
    let inside = match entry.matrix {
        Matrix::A => entry.row < m.nx() && entry.col < m.nx(),
        Matrix::B => entry.row < m.nx() && entry.col < m.nu(),
    };
    if !inside {
        return Err(m.err(
            key,
            format!(
                "`{name}` is not an entry of A or B; allowed: {}",
                m.allowed_entries()
            ),
        ));
    }
    if !initial.is_finite() {
        return Err(m.err(&format!("{key}.initial"), "must be a finite number".into()));
    }
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(m.err(&format!("{key}.sigma"), "must be finite and > 0".into()));
    }
    if tau_s.is_nan() || tau_s < 0.0 {
        return Err(m.err(
            &format!("{key}.tau_s"),
            "must be >= 0 (s), or inf for a random constant".into(),
        ));
    }
    Ok(ParameterEntry {
        name: name.to_string(),
        entry,
        initial,
        sigma,
        tau_s,
    })
}

fn units_or_default(
    file: &str,
    key: &str,
    given: Option<Vec<String>>,
    n: usize,
) -> Result<Vec<String>, ModelError> {
    let e = |message: String| problem(file, key, message);
    let u = given.unwrap_or_else(|| vec!["1".to_string(); n]);
    if u.len() != n {
        return Err(e(format!(
            "has {} entries, one per name ({n}) required",
            u.len()
        )));
    }
    for s in &u {
        if unit_info(s).is_none() {
            let allowed: Vec<&str> = UNITS.to_vec();
            return Err(e(format!(
                "unknown unit `{s}`; allowed: {}",
                allowed.join(", ")
            )));
        }
    }
    Ok(u)
}

fn check_names(file: &str, key: &str, names: &[String], max: usize) -> Result<(), ModelError> {
    let e = |message: String| problem(file, key, message);
    if names.is_empty() || names.len() > max {
        return Err(e(format!(
            "between 1 and {max} names required, {} given",
            names.len()
        )));
    }
    for (i, n) in names.iter().enumerate() {
        let ok = !n.is_empty()
            && n.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
            && !n.as_bytes()[0].is_ascii_digit();
        if !ok {
            return Err(e(format!("`{n}`: names are letters, digits and _")));
        }
        if names[..i].contains(n) {
            return Err(e(format!("`{n}` appears twice")));
        }
    }
    Ok(())
}

fn check_matrix(
    file: &str,
    key: &str,
    m: &[Vec<f64>],
    rows: usize,
    cols: usize,
    what: &str,
) -> Result<(), ModelError> {
    let e = |message: String| problem(file, key, message);
    if m.len() != rows || m.iter().any(|r| r.len() != cols) {
        let shape: Vec<String> = m.iter().map(|r| r.len().to_string()).collect();
        return Err(e(format!(
            "must be {rows} x {cols} ({what}); found {} rows of lengths [{}]",
            m.len(),
            shape.join(", ")
        )));
    }
    for (i, r) in m.iter().enumerate() {
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            return Err(e(format!(
                "row {}, column {}: must be finite",
                i + 1,
                j + 1
            )));
        }
    }
    Ok(())
}

fn validate(raw: RawModel, file: &str) -> Result<ModelSpec, ModelError> {
    let mut c = Collect {
        file,
        problems: Vec::new(),
    };
    // Names, units and matrix shapes.
    c.take(check_names(file, "states", &raw.states, MAX_STATES));
    c.take(check_names(file, "inputs", &raw.inputs, MAX_INPUTS));
    c.take(check_names(file, "outputs", &raw.outputs, MAX_OUTPUTS));
    let (nx, nu, nz) = (raw.states.len(), raw.inputs.len(), raw.outputs.len());
    let mut units = |key: &str, given, n| {
        c.take(units_or_default(file, key, given, n))
            .unwrap_or_default()
    };
    let state_units = units("state_units", raw.state_units, nx);
    let input_units = units("input_units", raw.input_units, nu);
    let output_units = units("output_units", raw.output_units, nz);
    c.take(check_matrix(file, "A", &raw.a, nx, nx, "states x states"));
    c.take(check_matrix(file, "B", &raw.b, nx, nu, "states x inputs"));
    c.take(check_matrix(file, "H", &raw.h, nz, nx, "outputs x states"));
    // Noise.
    let mut process_noise = Vec::new();
    for (k, &v) in &raw.process_noise {
        let key = format!("process_noise.{k}");
        let Some(i) = raw.states.iter().position(|s| s == k) else {
            c.add(
                &key,
                format!("not a state; allowed: {}", raw.states.join(", ")),
            );
            continue;
        };
        if !(v.is_finite() && v >= 0.0) {
            c.add(&key, "must be a finite standard deviation >= 0".into());
        }
        process_noise.push((i, v));
    }
    process_noise.sort_by_key(|p| p.0);
    let mut measurement_sigma = vec![f64::NAN; nz];
    for (k, &v) in &raw.measurement_noise {
        let key = format!("measurement_noise.{k}");
        let Some(i) = raw.outputs.iter().position(|s| s == k) else {
            c.add(
                &key,
                format!("not an output; allowed: {}", raw.outputs.join(", ")),
            );
            continue;
        };
        if !(v.is_finite() && v > 0.0) {
            c.add(&key, "must be a finite standard deviation > 0".into());
        }
        measurement_sigma[i] = v;
    }
    for (i, v) in measurement_sigma.iter().enumerate() {
        if v.is_nan() {
            c.add(
                "measurement_noise",
                format!(
                    "missing output `{}`; every output needs a sigma",
                    raw.outputs[i]
                ),
            );
        }
    }
    // Identifier settings.
    let id = &raw.identifier;
    if !(id.batch_s.is_finite() && id.batch_s > 0.0) {
        c.add("identifier.batch_s", "must be finite and > 0 (s)".into());
    }
    if !(1..=1000).contains(&id.fine_steps) {
        c.add(
            "identifier.fine_steps",
            "must be an integer in 1..=1000".into(),
        );
    }
    if let Some(g) = id.gate_sigma {
        if !(g.is_finite() && g > 0.0) {
            c.add("identifier.gate_sigma", "must be finite and > 0".into());
        }
    }
    let reinit_after = id
        .reinit_after
        .unwrap_or(ufss_flight::ident::Settings::DEFAULT_REINIT_AFTER as i64);
    if !(0..=1_000_000).contains(&reinit_after) {
        c.add(
            "identifier.reinit_after",
            "must be an integer in 0..=1000000 (0: never re-initialize)".into(),
        );
    }
    let input_delay_s = id.input_delay_s.unwrap_or(0.0);
    let fine_dt = id.batch_s / id.fine_steps.max(1) as f64;
    let max_delay = ufss_flight::ident::MAX_INPUT_DELAY_STEPS as f64 * fine_dt;
    // Checked against Dt only when Dt itself is valid (reported above otherwise).
    if fine_dt > 0.0
        && !(input_delay_s.is_finite() && input_delay_s >= 0.0 && input_delay_s <= max_delay)
    {
        c.add(
            "identifier.input_delay_s",
            format!(
                "must be finite, from 0 s to {} fine steps Dt = batch_s / fine_steps \
                 ({max_delay} s); got {input_delay_s}",
                ufss_flight::ident::MAX_INPUT_DELAY_STEPS
            ),
        );
    }
    let mut initial_state_sigma = vec![1.0; nx];
    for (k, &v) in id.initial_state_sigma.iter().flatten() {
        let key = format!("identifier.initial_state_sigma.{k}");
        let Some(i) = raw.states.iter().position(|s| s == k) else {
            c.add(
                &key,
                format!("not a state; allowed: {}", raw.states.join(", ")),
            );
            continue;
        };
        if !(v.is_finite() && v > 0.0) {
            c.add(&key, "must be finite and > 0".into());
        }
        initial_state_sigma[i] = v;
    }
    let mut spec = ModelSpec {
        file: file.to_string(),
        name: raw.name.unwrap_or_default(),
        description: raw.description.unwrap_or_default(),
        states: raw.states,
        state_units,
        inputs: raw.inputs,
        input_units,
        outputs: raw.outputs,
        output_units,
        a: raw.a,
        b: raw.b,
        h: raw.h,
        process_noise,
        measurement_sigma,
        parameters: Vec::new(),
        batch_s: id.batch_s,
        fine_steps: id.fine_steps as usize,
        gate_sigma: id.gate_sigma,
        reinit_after: reinit_after.clamp(0, 1_000_000) as u32,
        input_delay_s,
        initial_state_sigma,
    };
    // Parameters to identify.
    // A parameter with sigma = 0 is fixed: its initial value is written into A or B and it is
    // not identified; a model with no free parameter is evaluated as given (`ufss validate`).
    let free = raw.parameters.values().filter(|p| p.sigma != 0.0).count();
    if free > MAX_PARAMETERS {
        c.add(
            "parameters",
            format!(
                "at most {MAX_PARAMETERS} [parameters.<name>] tables with sigma > 0 allowed, \
                 {free} given"
            ),
        );
    }
    for (name, p) in &raw.parameters {
        let key = format!("parameters.{name}");
        let sigma = if p.sigma == 0.0 { 1.0 } else { p.sigma };
        let Some(pe) = c.take(check_parameter(
            &spec, &key, name, p.initial, sigma, p.tau_s,
        )) else {
            continue;
        };
        if p.sigma == 0.0 {
            spec = spec.with_entry(&pe.entry, pe.initial);
            continue;
        }
        if spec.parameters.iter().any(|q| q.entry == pe.entry) {
            c.add(&key, "names an entry already named".into());
        }
        spec.parameters.push(pe);
    }
    c.finish()?;
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEPTH: &str = include_str!("../../../../python/ufss/data/models/ufss_depth.toml");

    #[test]
    fn shipped_model_parses() {
        let m = ModelSpec::from_str_named(DEPTH, "ufss_depth.toml").unwrap();
        assert_eq!((m.nx(), m.nu(), m.nz(), m.np()), (5, 1, 3, 2));
        assert_eq!(m.process_noise, vec![(0, 0.02), (3, 0.02)]);
        assert_eq!(m.parameters[0].name, "A12");
        assert_eq!(m.dt(), 1.0);
    }

    #[test]
    fn unknown_key_is_named_with_line() {
        let text = DEPTH.replace("batch_s = 5.0", "batch_s = 5.0\nbatch_size = 3");
        let e = ModelSpec::from_str_named(&text, "m.toml").unwrap_err();
        let s = e.to_string();
        let line = text
            .lines()
            .position(|l| l.starts_with("batch_size"))
            .unwrap()
            + 1;
        assert!(
            s.starts_with(&format!(
                "m.toml:{line}: identifier.batch_size: unknown field"
            )),
            "{s}"
        );
        assert_eq!(s.lines().count(), 1, "one line: {s}");
        assert!(s.contains("fine_steps"), "lists what is allowed: {s}");
    }

    #[test]
    fn input_delay_is_checked_by_name() {
        let ok = DEPTH.replace("batch_s = 5.0", "batch_s = 5.0\ninput_delay_s = 2.5");
        let spec = ModelSpec::from_str_named(&ok, "m.toml").unwrap();
        assert_eq!(spec.input_delay_s, 2.5);
        let plain = ModelSpec::from_str_named(DEPTH, "m.toml").unwrap();
        assert_eq!(plain.input_delay_s, 0.0);
        for bad in [
            "input_delay_s = 17.0",
            "input_delay_s = -0.1",
            "input_delay_s = nan",
        ] {
            let text = DEPTH.replace("batch_s = 5.0", &format!("batch_s = 5.0\n{bad}"));
            let s = ModelSpec::from_str_named(&text, "m.toml")
                .unwrap_err()
                .to_string();
            assert!(s.contains("identifier.input_delay_s"), "{bad}: {s}");
        }
    }

    #[test]
    fn every_problem_is_reported_one_line_each() {
        let text = DEPTH
            .replace("batch_s = 5.0", "batch_s = -5.0")
            .replace("[parameters.A13]", "[parameters.B12]");
        let e = ModelSpec::from_str_named(&text, "m.toml").unwrap_err();
        let s = e.to_string();
        let line_of = |pat: &str| text.lines().position(|l| l.starts_with(pat)).unwrap() + 1;
        assert_eq!(s.lines().count(), 2, "{s}");
        for (pat, key) in [
            ("batch_s = -5.0", "identifier.batch_s"),
            ("[parameters.B12]", "parameters.B12"),
        ] {
            let prefix = format!("m.toml:{}: {key}: ", line_of(pat));
            assert!(
                s.lines().any(|l| l.starts_with(&prefix)),
                "{prefix:?} in {s}"
            );
        }
    }

    #[test]
    fn parameter_not_an_entry() {
        let text = DEPTH.replace("[parameters.A13]", "[parameters.B12]");
        let e = ModelSpec::from_str_named(&text, "m.toml").unwrap_err();
        let p = &e.problems[0];
        assert_eq!(p.key, "parameters.B12");
        assert!(p.message.contains("B11..B51"), "{}", p.message);
    }

    #[test]
    fn inconsistent_sizes() {
        let text = DEPTH.replace(
            "B = [[2.534855], [0.0], [0.0], [0.0], [0.0]]",
            "B = [[2.534855], [0.0]]",
        );
        let e = ModelSpec::from_str_named(&text, "m.toml").unwrap_err();
        assert_eq!(e.problems[0].key, "B");
        assert!(e.problems[0].message.contains("5 x 1"), "{e}");
        let text = DEPTH.replace("pitch_rate = 0.05 }", "pitch_rat = 0.05 }");
        let e = ModelSpec::from_str_named(&text, "m.toml").unwrap_err();
        assert_eq!(e.problems[0].key, "measurement_noise.pitch_rat");
        let text = DEPTH.replace(
            "\"ft\", \"deg\", \"deg/s\"]",
            "\"ft\", \"deg\", \"furlong\"]",
        );
        let e = ModelSpec::from_str_named(&text, "m.toml").unwrap_err();
        assert_eq!(e.problems[0].key, "output_units");
    }
}

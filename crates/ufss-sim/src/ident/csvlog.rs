//! Logged data for identification: a CSV file whose header names each column by signal and
//! unit, e.g. `t_s,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps`.
//!
//! - Time: `t_s` or `time_s` (seconds), strictly increasing.
//! - One column per model input and output, named `<signal>_<unit>` with the signal name from
//!   the model file (`inputs`, `outputs`) and a unit suffix from [`SUFFIXES`] of the same
//!   dimension as the model's unit (converted on reading: `depth_m` is accepted for a model in
//!   ft). A dimensionless signal (unit `1`) is named without suffix.
//! - Optional `segment`: a whole number per row; where it changes a new segment starts (the
//!   runner re-initializes the state there and carries the parameters; time restarts are
//!   allowed at a segment start, times increase within one). Without it the log is one segment.
//! - Extra columns are ignored. An empty output cell is a missing measurement (not processed);
//!   an empty time or input cell, a non-numeric cell, NaN or an infinity is an error. An output
//!   whose every cell is empty is simply not measured; every output empty everywhere is an
//!   error (the runner says so).
//!
//! Errors name the file, the line (1-based, the header is line 1), the column (1-based and by
//! name) and what is allowed.

use super::model_file::{unit_info, ModelSpec};
use std::fmt;
use std::path::Path;

/// Unit suffixes accepted in column names and the unit each stands for.
pub const SUFFIXES: &[(&str, &str)] = &[
    ("deg", "deg"),
    ("rad", "rad"),
    ("dps", "deg/s"),
    ("deg_s", "deg/s"),
    ("rad_s", "rad/s"),
    ("rps", "rad/s"),
    ("deg_s2", "deg/s^2"),
    ("rad_s2", "rad/s^2"),
    ("ft", "ft"),
    ("m", "m"),
    ("ft_s", "ft/s"),
    ("fps", "ft/s"),
    ("m_s", "m/s"),
    ("mps", "m/s"),
    ("ft_s2", "ft/s^2"),
    ("m_s2", "m/s^2"),
    ("s", "s"),
];

/// A log that could not be used.
#[derive(Clone, Debug, PartialEq)]
pub struct LogError {
    /// File (or `<data>`).
    pub file: String,
    /// 1-based line, when one is at fault.
    pub line: Option<usize>,
    /// 1-based column and its name, when one is at fault.
    pub column: Option<(usize, String)>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ": line {l}")?;
        }
        if let Some((c, n)) = &self.column {
            write!(f, ", column {c} ({n})")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for LogError {}

/// Data in model units, rows in time order.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    /// Source (for messages).
    pub file: String,
    /// Times (s).
    pub t: Vec<f64>,
    /// Inputs, one vector per model input (model units).
    pub u: Vec<Vec<f64>>,
    /// Outputs, one vector per model output (model units; NaN = missing).
    pub z: Vec<Vec<f64>>,
    /// Source line of each row (1-based; for data frames the row index + 2).
    pub lines: Vec<usize>,
    /// First row of each segment, increasing, starting with 0 (empty: one segment).
    pub segment_starts: Vec<usize>,
}

impl Log {
    /// Row ranges of the segments (one covering every row when `segment_starts` is empty).
    pub fn segments(&self) -> Vec<std::ops::Range<usize>> {
        let n = self.t.len();
        let mut starts: Vec<usize> = self.segment_starts.clone();
        if starts.first() != Some(&0) {
            starts.insert(0, 0);
        }
        starts.retain(|&s| s < n);
        starts.dedup();
        let mut out = Vec::with_capacity(starts.len());
        for (k, &s) in starts.iter().enumerate() {
            let e = starts.get(k + 1).copied().unwrap_or(n);
            if s < e {
                out.push(s..e);
            }
        }
        out
    }
}

/// Name of the optional segment-number column.
pub const SEGMENT_COLUMN: &str = "segment";

fn check_segment_id(v: f64) -> Result<(), String> {
    if v.is_finite() && v.fract() == 0.0 {
        Ok(())
    } else {
        Err(format!("segment `{v}`: a whole number is required"))
    }
}

/// Where each needed signal is found: (column index, factor to model units).
struct Layout {
    time: usize,
    segment: Option<usize>,
    inputs: Vec<(usize, f64)>,
    outputs: Vec<(usize, f64)>,
}

fn accepted_names(spec: &ModelSpec, signal: &str, unit: &str) -> String {
    let Some((dim, _)) = unit_info(unit) else {
        return signal.to_string();
    };
    if dim == "dimensionless" {
        return signal.to_string();
    }
    let names: Vec<String> = SUFFIXES
        .iter()
        .filter(|(_, u)| unit_info(u).map(|d| d.0) == Some(dim))
        .map(|(s, _)| format!("{signal}_{s}"))
        .collect();
    let _ = spec;
    names.join(" or ")
}

fn find_signal(
    header: &[&str],
    signal: &str,
    unit: &str,
    file: &str,
) -> Result<Option<(usize, f64)>, LogError> {
    let (dim, model_factor) = unit_info(unit).unwrap_or(("dimensionless", 1.0));
    let mut found: Option<(usize, f64)> = None;
    for (c, h) in header.iter().enumerate() {
        let factor = if dim == "dimensionless" {
            (*h == signal).then_some(1.0)
        } else {
            h.strip_prefix(signal)
                .and_then(|r| r.strip_prefix('_'))
                .and_then(|suffix| SUFFIXES.iter().find(|(s, _)| *s == suffix))
                .and_then(|(_, u)| unit_info(u))
                .filter(|(d, _)| *d == dim)
                .map(|(_, f)| f / model_factor)
        };
        if let Some(f) = factor {
            if let Some((c0, _)) = found {
                return Err(LogError {
                    file: file.to_string(),
                    line: Some(1),
                    column: Some((c + 1, h.to_string())),
                    message: format!("second column for `{signal}` (first is column {})", c0 + 1),
                });
            }
            found = Some((c, f));
        }
    }
    Ok(found)
}

fn layout(header: &[&str], spec: &ModelSpec, file: &str) -> Result<Layout, LogError> {
    let missing = |what: String| LogError {
        file: file.to_string(),
        line: Some(1),
        column: None,
        message: what,
    };
    let time = header
        .iter()
        .position(|h| *h == "t_s" || *h == "time_s")
        .ok_or_else(|| missing("missing time column: name it t_s or time_s (seconds)".into()))?;
    let mut inputs = Vec::new();
    for (s, u) in spec.inputs.iter().zip(spec.input_units.iter()) {
        match find_signal(header, s, u, file)? {
            Some(v) => inputs.push(v),
            None => {
                return Err(missing(format!(
                    "missing input column for `{s}` (model unit {u}): name it {}",
                    accepted_names(spec, s, u)
                )))
            }
        }
    }
    let mut outputs = Vec::new();
    for (s, u) in spec.outputs.iter().zip(spec.output_units.iter()) {
        match find_signal(header, s, u, file)? {
            Some(v) => outputs.push(v),
            None => {
                return Err(missing(format!(
                    "missing output column for `{s}` (model unit {u}): name it {}",
                    accepted_names(spec, s, u)
                )))
            }
        }
    }
    let segment = header.iter().position(|h| *h == SEGMENT_COLUMN);
    Ok(Layout {
        time,
        segment,
        inputs,
        outputs,
    })
}

/// Reads a CSV log for `spec`.
pub fn read_csv(path: &Path, spec: &ModelSpec) -> Result<Log, LogError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| LogError {
        file: file.clone(),
        line: None,
        column: None,
        message: format!("cannot read: {e}"),
    })?;
    parse_csv(&text, &file, spec)
}

/// Parses CSV text for `spec`; `file` names it in messages.
pub fn parse_csv(text: &str, file: &str, spec: &ModelSpec) -> Result<Log, LogError> {
    let mut lines = text.lines().enumerate();
    let header_line = loop {
        match lines.next() {
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((_, l)) => break l,
            None => {
                return Err(LogError {
                    file: file.to_string(),
                    line: None,
                    column: None,
                    message: "empty file: a header line of column names is required".into(),
                })
            }
        }
    };
    let header: Vec<&str> = header_line.split(',').map(|h| h.trim()).collect();
    let lay = layout(&header, spec, file)?;
    let ncol = header.len();
    let mut log = Log {
        file: file.to_string(),
        t: Vec::new(),
        u: vec![Vec::new(); spec.nu()],
        z: vec![Vec::new(); spec.nz()],
        lines: Vec::new(),
        segment_starts: vec![0],
    };
    // Which role each column plays: 0 ignored, 1 time, 2 input k, 3 output k, 4 segment.
    let mut role = vec![(0u8, 0usize, 1.0f64); ncol];
    role[lay.time] = (1, 0, 1.0);
    if let Some(c) = lay.segment {
        role[c] = (4, 0, 1.0);
    }
    let mut prev_seg: Option<f64> = None;
    for (k, &(c, f)) in lay.inputs.iter().enumerate() {
        role[c] = (2, k, f);
    }
    for (k, &(c, f)) in lay.outputs.iter().enumerate() {
        role[c] = (3, k, f);
    }
    let mut prev_t = f64::NEG_INFINITY;
    for (idx, raw) in lines {
        let line_no = idx + 1;
        let line = raw.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let err = |c: usize, message: String| LogError {
            file: file.to_string(),
            line: Some(line_no),
            column: Some((c + 1, header.get(c).unwrap_or(&"?").to_string())),
            message,
        };
        let mut n = 0usize;
        let mut t = f64::NAN;
        let mut seg = 0.0;
        for (c, cell) in line.split(',').enumerate() {
            n += 1;
            if c >= ncol {
                continue;
            }
            let (r, k, f) = role[c];
            if r == 0 {
                continue;
            }
            let cell = cell.trim();
            if cell.is_empty() {
                if r == 3 {
                    log.z[k].push(f64::NAN);
                    continue;
                }
                return Err(err(
                    c,
                    "empty cell: time and inputs must be present on every row".into(),
                ));
            }
            let v: f64 = cell.parse().map_err(|_| {
                err(
                    c,
                    format!("`{cell}` is not a number (a decimal number is required)"),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    c,
                    format!(
                        "`{cell}`: NaN and infinities are not allowed (leave an output cell \
                         empty for a missing measurement)"
                    ),
                ));
            }
            match r {
                1 => t = v,
                2 => log.u[k].push(v * f),
                3 => log.z[k].push(v * f),
                _ => {
                    check_segment_id(v).map_err(|m| err(c, m))?;
                    seg = v;
                }
            }
        }
        if n != ncol {
            return Err(LogError {
                file: file.to_string(),
                line: Some(line_no),
                column: None,
                message: format!("{n} cells, the header has {ncol}"),
            });
        }
        let new_segment = prev_seg.is_some_and(|p| p != seg);
        if new_segment {
            log.segment_starts.push(log.t.len());
        }
        prev_seg = Some(seg);
        if t <= prev_t && !new_segment {
            return Err(err(
                lay.time,
                format!("time {t} s does not increase (previous row {prev_t} s)"),
            ));
        }
        prev_t = t;
        log.t.push(t);
        log.lines.push(line_no);
    }
    if log.t.is_empty() {
        return Err(LogError {
            file: file.to_string(),
            line: None,
            column: None,
            message: "no data rows after the header".into(),
        });
    }
    Ok(log)
}

/// Builds a log from named columns (e.g. a pandas DataFrame): the same naming rules as the CSV
/// header. NaN in an output column is a missing measurement; NaN in time or inputs is an error.
pub fn from_columns(
    names: &[String],
    columns: &[Vec<f64>],
    spec: &ModelSpec,
    source: &str,
) -> Result<Log, LogError> {
    let header: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let lay = layout(&header, spec, source)?;
    let n = columns.first().map_or(0, |c| c.len());
    if let Some(c) = columns.iter().position(|c| c.len() != n) {
        return Err(LogError {
            file: source.to_string(),
            line: None,
            column: Some((c + 1, names[c].clone())),
            message: "columns have different lengths".into(),
        });
    }
    let err = |row: usize, c: usize, message: String| LogError {
        file: source.to_string(),
        line: Some(row + 2),
        column: Some((c + 1, names[c].clone())),
        message,
    };
    let tcol = &columns[lay.time];
    let mut segment_starts = vec![0];
    for i in 0..n {
        if !tcol[i].is_finite() {
            return Err(err(i, lay.time, "time must be finite".into()));
        }
        let mut new_segment = false;
        if let Some(c) = lay.segment {
            check_segment_id(columns[c][i]).map_err(|m| err(i, c, m))?;
            new_segment = i > 0 && columns[c][i] != columns[c][i - 1];
            if new_segment {
                segment_starts.push(i);
            }
        }
        if i > 0 && !new_segment && tcol[i] <= tcol[i - 1] {
            return Err(err(
                i,
                lay.time,
                format!("time {} s does not increase", tcol[i]),
            ));
        }
        for &(c, _) in &lay.inputs {
            if !columns[c][i].is_finite() {
                return Err(err(i, c, "inputs must be finite on every row".into()));
            }
        }
        for &(c, _) in &lay.outputs {
            if columns[c][i].is_infinite() {
                return Err(err(
                    i,
                    c,
                    "infinite value (NaN marks a missing measurement)".into(),
                ));
            }
        }
    }
    if n == 0 {
        return Err(LogError {
            file: source.to_string(),
            line: None,
            column: None,
            message: "no data rows".into(),
        });
    }
    Ok(Log {
        file: source.to_string(),
        t: tcol.clone(),
        u: lay
            .inputs
            .iter()
            .map(|&(c, f)| columns[c].iter().map(|v| v * f).collect())
            .collect(),
        z: lay
            .outputs
            .iter()
            .map(|&(c, f)| columns[c].iter().map(|v| v * f).collect())
            .collect(),
        lines: (0..n).map(|i| i + 2).collect(),
        segment_starts,
    })
}

/// Writes simulated or other data as a CSV log with the model's signal names and units
/// (suffix from [`SUFFIXES`]); empty cells for NaN outputs.
pub fn write_csv(
    path: &Path,
    spec: &ModelSpec,
    t: &[f64],
    u: &[Vec<f64>],
    z: &[Vec<f64>],
) -> std::io::Result<()> {
    use std::io::Write;
    let suffix = |unit: &str| -> String {
        SUFFIXES
            .iter()
            .find(|(_, u)| *u == unit)
            .map(|(s, _)| format!("_{s}"))
            .unwrap_or_default()
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut head = vec!["t_s".to_string()];
    for (s, un) in spec.inputs.iter().zip(&spec.input_units) {
        head.push(format!("{s}{}", suffix(un)));
    }
    for (s, un) in spec.outputs.iter().zip(&spec.output_units) {
        head.push(format!("{s}{}", suffix(un)));
    }
    writeln!(w, "{}", head.join(","))?;
    for k in 0..t.len() {
        write!(w, "{}", t[k])?;
        for col in u {
            write!(w, ",{}", col[k])?;
        }
        for col in z {
            if col[k].is_nan() {
                write!(w, ",")?;
            } else {
                write!(w, ",{}", col[k])?;
            }
        }
        writeln!(w)?;
    }
    w.flush()
}

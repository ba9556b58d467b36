//! The versioned schedule file (`schedule.ufss`): what the flight computer's loader reads into
//! its [`ufss_flight::lqg::GainSchedule`]. Little-endian throughout:
//!
//! ```text
//! magic        8 bytes  "UFSSGAIN"
//! version      u32      1
//! loop         u32      0 depth, 1 heading
//! n            u32      plant states (K has n + 1 entries: the integral slot last)
//! z            u32      measurements (L is n x z, row-major)
//! integral     u32      the integrated state's index, or 0xFFFFFFFF for none
//! integral_out u32      the output measuring it, or 0xFFFFFFFF
//! period_s     f64      the CCS period
//! model        u32 length + UTF-8 bytes (at most 64)
//! controller   u32 length + UTF-8 bytes (at most 64)
//! axes         u32      1 to 3
//! per axis:    8 bytes name (ASCII, NUL-padded), u32 count (2 to 16), count x f64 levels
//! per grid point (row-major, the last axis fastest): (n + 1) x f64 K, then n x z f64 L
//! checksum     u64      FNV-1a (64-bit) of every byte before it
//! ```
//!
//! [`decode`] checks every field (and the grid through the flight validation) and names the
//! file and the field in its error; it never panics on any input.

use super::controller::{Loop, MAX_LEVELS};
use super::{Schedule, MAX_OUTPUTS, MAX_STATES};
use crate::files::FileError;
use ufss_flight::lqg::MAX_AXES;

/// The file's first bytes.
pub const MAGIC: &[u8; 8] = b"UFSSGAIN";
/// The format version this build writes and reads.
pub const VERSION: u32 = 1;
const NONE: u32 = u32::MAX;
const MAX_NAME: usize = 64;

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100000001b3)
    })
}

/// The file's bytes.
pub fn encode(s: &Schedule) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    let u32s = [
        VERSION,
        match s.loop_kind {
            Loop::Depth => 0,
            Loop::Heading => 1,
        },
        s.n as u32,
        s.z as u32,
        s.integral.map_or(NONE, |i| i.0 as u32),
        s.integral.map_or(NONE, |i| i.1 as u32),
    ];
    for v in u32s {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&s.period_s.to_le_bytes());
    for name in [&s.model, &s.controller] {
        let b = &name.as_bytes()[..name.len().min(MAX_NAME)];
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b);
    }
    out.extend_from_slice(&(s.axes.len() as u32).to_le_bytes());
    for (name, levels) in &s.axes {
        let mut n = [0u8; 8];
        let b = name.as_bytes();
        n[..b.len().min(8)].copy_from_slice(&b[..b.len().min(8)]);
        out.extend_from_slice(&n);
        out.extend_from_slice(&(levels.len() as u32).to_le_bytes());
        for v in levels {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let (nk, nl) = (s.n + 1, s.n * s.z);
    for p in 0..s.points() {
        for v in &s.k[p * nk..(p + 1) * nk] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in &s.l[p * nl..(p + 1) * nl] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let h = fnv1a(&out);
    out.extend_from_slice(&h.to_le_bytes());
    out
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    file: &'a str,
}

impl Reader<'_> {
    fn err(&self, field: &str, message: String) -> FileError {
        FileError::one(self.file, None, field, message)
    }
    fn take(&mut self, n: usize, field: &str) -> Result<&[u8], FileError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end {
            Some(e) => {
                let s = &self.bytes[self.at..e];
                self.at = e;
                Ok(s)
            }
            None => Err(self.err(
                field,
                format!(
                    "the file ends at byte {} ({n} more bytes needed): truncated or not a \
                     schedule file",
                    self.bytes.len()
                ),
            )),
        }
    }
    fn u32(&mut self, field: &str) -> Result<u32, FileError> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn f64(&mut self, field: &str) -> Result<f64, FileError> {
        let b = self.take(8, field)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }
    fn finite(&mut self, field: &str) -> Result<f64, FileError> {
        let v = self.f64(field)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("{v} is not finite")))
        }
    }
    fn count(&mut self, field: &str, low: u32, high: u32) -> Result<usize, FileError> {
        let v = self.u32(field)?;
        if (low..=high).contains(&v) {
            Ok(v as usize)
        } else {
            Err(self.err(field, format!("{v}; allowed {low} to {high}")))
        }
    }
    fn text(&mut self, field: &str) -> Result<String, FileError> {
        let n = self.count(field, 0, MAX_NAME as u32)?;
        let b = self.take(n, field)?;
        String::from_utf8(b.to_vec()).map_err(|_| self.err(field, "not UTF-8".into()))
    }
}

/// Reads and checks a schedule file's bytes; `file` names it in messages.
pub fn decode(bytes: &[u8], file: &str) -> Result<Schedule, FileError> {
    let mut r = Reader { bytes, at: 0, file };
    if r.take(8, "magic")? != MAGIC {
        return Err(r.err(
            "magic",
            "not a UFSS schedule file (it must start with UFSSGAIN)".into(),
        ));
    }
    let version = r.u32("version")?;
    if version != VERSION {
        return Err(r.err(
            "version",
            format!("{version}; this build reads version {VERSION}"),
        ));
    }
    let loop_kind = match r.u32("loop")? {
        0 => Loop::Depth,
        1 => Loop::Heading,
        v => return Err(r.err("loop", format!("{v}; allowed 0 (depth), 1 (heading)"))),
    };
    let n = r.count("n", 1, MAX_STATES as u32)?;
    let z = r.count("z", 1, MAX_OUTPUTS as u32)?;
    let integral = match (r.u32("integral")?, r.u32("integral_output")?) {
        (NONE, NONE) => None,
        (i, o) if (i as usize) < n && (o as usize) < z => Some((i as usize, o as usize)),
        (i, o) => {
            return Err(r.err(
                "integral",
                format!("state {i}, output {o}: out of range for {n} states, {z} outputs"),
            ))
        }
    };
    let period_s = r.finite("period_s")?;
    if period_s <= 0.0 {
        return Err(r.err("period_s", format!("{period_s}; must be over 0")));
    }
    let model = r.text("model")?;
    let controller = r.text("controller")?;
    let naxes = r.count("axes", 1, MAX_AXES as u32)?;
    let mut axes = Vec::new();
    for a in 0..naxes {
        let field = format!("axis[{}]", a + 1);
        let raw = r.take(8, &format!("{field}.name"))?.to_vec();
        let len = raw.iter().position(|&b| b == 0).unwrap_or(8);
        let name = std::str::from_utf8(&raw[..len])
            .ok()
            .filter(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_'))
            .ok_or_else(|| r.err(&format!("{field}.name"), "not an ASCII entry name".into()))?
            .to_string();
        let count = r.count(&format!("{field}.count"), 2, MAX_LEVELS as u32)?;
        let mut levels = Vec::with_capacity(count);
        for i in 0..count {
            levels.push(r.finite(&format!("{field}.levels[{}]", i + 1))?);
        }
        if let Some(i) = (1..count).find(|&i| levels[i] <= levels[i - 1]) {
            return Err(r.err(
                &format!("{field}.levels"),
                format!("not strictly increasing at level {}", i + 1),
            ));
        }
        axes.push((name, levels));
    }
    let points: usize = axes.iter().map(|a| a.1.len()).product();
    let mut k = Vec::with_capacity(points * (n + 1));
    let mut l = Vec::with_capacity(points * n * z);
    for p in 0..points {
        for _ in 0..=n {
            k.push(r.finite(&format!("gains[{p}].K"))?);
        }
        for _ in 0..n * z {
            l.push(r.finite(&format!("gains[{p}].L"))?);
        }
    }
    let body = r.at;
    let stored = {
        let b = r.take(8, "checksum")?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        u64::from_le_bytes(a)
    };
    if r.at != bytes.len() {
        return Err(r.err(
            "checksum",
            format!("{} bytes after the checksum", bytes.len() - r.at),
        ));
    }
    if fnv1a(&bytes[..body]) != stored {
        return Err(r.err(
            "checksum",
            "does not match the contents (corrupted file)".into(),
        ));
    }
    Ok(Schedule {
        model,
        controller,
        loop_kind,
        period_s,
        n,
        z,
        integral,
        axes,
        k,
        l,
    })
}

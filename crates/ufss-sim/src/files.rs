//! Problems in input files, one formatter for all of them: mission, scenario, vehicle and
//! model files report every problem found, one line each,
//! `file:line: key: what is wrong; what is allowed` (the line when known, the key as a dotted
//! path such as `waypoint[2].lat_deg` or `hull.length_m`).
use std::fmt;
use std::path::PathBuf;

/// One problem in a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// The key (dotted path, e.g. `waypoint[2].lat_deg`), empty for the file as a whole.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// A refused file: every problem found.
#[derive(Debug, Clone, PartialEq)]
pub struct FileError {
    /// The file (or `<string>`).
    pub file: PathBuf,
    /// The problems, in file order.
    pub problems: Vec<Problem>,
}

impl FileError {
    /// A refusal with one problem.
    pub fn one(
        file: impl Into<PathBuf>,
        line: Option<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            file: file.into(),
            problems: vec![Problem {
                line,
                key: key.into(),
                message: message.into(),
            }],
        }
    }

    /// A refusal of a file that could not be read.
    pub fn unreadable(file: impl Into<PathBuf>, what: &str, e: &std::io::Error) -> Self {
        Self::one(file, None, "", format!("cannot read the {what} file: {e}"))
    }

    /// A refusal for a TOML syntax or type error in `text` (see [`toml_problem`]).
    pub fn toml(file: impl Into<PathBuf>, text: &str, e: &toml::de::Error) -> Self {
        Self {
            file: file.into(),
            problems: vec![toml_problem(text, e)],
        }
    }

    /// The problems sorted into file order (stable: problems without a line last, in the order
    /// found).
    pub fn in_file_order(mut self) -> Self {
        self.problems.sort_by_key(|p| p.line.unwrap_or(usize::MAX));
        self
    }
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.problems.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}", self.file.display())?;
            if let Some(l) = p.line {
                write!(f, ":{l}")?;
            }
            if p.key.is_empty() {
                write!(f, ": {}", p.message)?;
            } else {
                write!(f, ": {}: {}", p.key, p.message)?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for FileError {}

/// 1-based line of byte `offset` in `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A TOML or type error as a [`Problem`]: the line from the span, the key from the message or
/// the line's `key =`, prefixed by its table (`waypoint[2].`), Rust type names in words; the
/// message on one line (no caret block).
pub fn toml_problem(text: &str, e: &toml::de::Error) -> Problem {
    let msg = e
        .message()
        .trim()
        .replace("expected f64", "expected a number")
        .replace('\n', "; ");
    let line = e.span().map(|s| line_of(text, s.start));
    let quoted = msg.find('`').and_then(|a| {
        msg[a + 1..]
            .find('`')
            .map(|len| msg[a + 1..a + 1 + len].to_string())
    });
    let named = msg.starts_with("unknown field") || msg.starts_with("missing field");
    let lines: Vec<&str> = text.lines().collect();
    let mut key = match (named, quoted) {
        (true, Some(k)) => k,
        _ => line
            .and_then(|l| lines.get(l - 1))
            .and_then(|t| t.split_once('='))
            .map(|(k, _)| k.trim().to_string())
            .unwrap_or_default(),
    };
    if let Some(prefix) = line.and_then(|l| table_of_line(&lines, l)) {
        if !prefix.is_empty() && !key.is_empty() && !key.starts_with('[') {
            key = format!("{prefix}.{key}");
        }
    }
    let mut message = msg.clone();
    if msg.starts_with("unknown field") {
        message.push_str("; remove it or check its spelling and unit suffix");
    }
    Problem { line, key, message }
}

/// The dotted name of the table line `l` (1-based) belongs to: `hull`, or `waypoint[2]` for
/// the second `[[waypoint]]` (1-based, as the files count them).
fn table_of_line(lines: &[&str], l: usize) -> Option<String> {
    let header = lines
        .iter()
        .take(l)
        .rev()
        .map(|t| t.trim())
        .find(|t| t.starts_with('['))?;
    if let Some(name) = header.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
        let name = name.trim();
        let h = format!("[[{name}]]");
        let n = lines
            .iter()
            .take(l)
            .filter(|x| x.trim().starts_with(&h))
            .count();
        Some(format!("{name}[{n}]"))
    } else {
        Some(
            header
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string(),
        )
    }
}

/// The 1-based line of dotted `key` in TOML `text`, for problems found after parsing (when
/// the parser's spans are gone): `hull.length_m`, `mass.inertia_kg_m2[0]` (the line of
/// `inertia_kg_m2`), `fin[name="upper_rudder"].area_m2` (in the `[[fin]]` table with that
/// name), `fin[2].area_m2` (the second `[[fin]]`), `noise.q` (the line of `noise = { q = .. }`).
/// Falls back to the table's header line; `None` when neither is in the text.
pub fn key_line(text: &str, key: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let (table, leaf) = match key.rsplit_once('.') {
        Some((t, l)) => (t, l),
        None => ("", key),
    };
    let leaf = leaf.split('[').next().unwrap_or(leaf);
    if let Some((start, end, header)) = block(&lines, table) {
        let found = (start..end).find(|&i| {
            lines[i]
                .split_once('=')
                .is_some_and(|(k, _)| k.trim() == leaf)
        });
        if let Some(i) = found {
            return Some(i + 1);
        }
        if header.is_some() {
            return header;
        }
    }
    // A key naming a table itself (`fin`, `fin[2]`), or inside an inline table (the line
    // of the table's own key).
    block(&lines, key).and_then(|b| b.2).or_else(|| {
        key.rsplit_once('.')
            .and_then(|(head, _)| key_line(text, head))
    })
}

/// Lines `[start, end)` (0-based) of the table named `table` and its header's 1-based line.
/// `""` is the top level; `name[k]` the k-th (1-based) `[[name]]`; `name[key="v"]` the
/// `[[name]]` whose `key = "v"`.
fn block(lines: &[&str], table: &str) -> Option<(usize, usize, Option<usize>)> {
    // The line without its comment.
    let code = |t: &str| t.split('#').next().unwrap_or("").trim().to_string();
    let is_header = |t: &str| t.trim_start().starts_with('[');
    let end_from = |s: usize| {
        (s..lines.len())
            .find(|&i| is_header(lines[i]))
            .unwrap_or(lines.len())
    };
    if table.is_empty() {
        return Some((0, end_from(0), None));
    }
    let (name, selector) = match table.split_once('[') {
        Some((n, rest)) => (n, Some(rest.trim_end_matches(']'))),
        None => (table, None),
    };
    let headers: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let t = code(lines[i]);
            t == format!("[{name}]") || t == format!("[[{name}]]")
        })
        .collect();
    let pick = match selector {
        None => headers.first().copied(),
        Some(sel) => match sel.split_once('=') {
            Some((k, v)) => {
                let (k, v) = (k.trim(), v.trim());
                headers.iter().copied().find(|&h| {
                    (h + 1..end_from(h + 1)).any(|i| {
                        code(lines[i])
                            .split_once('=')
                            .is_some_and(|(a, b)| a.trim() == k && b.trim() == v)
                    })
                })
            }
            None => sel
                .parse::<usize>()
                .ok()
                .and_then(|n| n.checked_sub(1))
                .and_then(|n| headers.get(n).copied()),
        },
    }?;
    Some((pick + 1, end_from(pick + 1), Some(pick + 1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n[hull]  # comment\nlength_m = 6.0\ninertia = [1, 2]\n\n[[fin]]\nname = \"a\"\narea_m2 = 1\n[[fin]]\nname = \"b\"\narea_m2 = 2\n";

    #[test]
    fn keys_are_found_on_their_lines() {
        assert_eq!(key_line(TEXT, "name"), Some(1));
        assert_eq!(key_line(TEXT, "hull.length_m"), Some(3));
        assert_eq!(key_line(TEXT, "hull.inertia[1]"), Some(4));
        assert_eq!(key_line(TEXT, "fin[name=\"b\"].area_m2"), Some(11));
        assert_eq!(key_line(TEXT, "fin[1].area_m2"), Some(8));
        assert_eq!(key_line(TEXT, "hull.missing"), Some(2));
        assert_eq!(key_line(TEXT, "fin"), Some(6));
        assert_eq!(key_line(TEXT, "ballast.capacity_kg"), None);
    }

    #[test]
    fn one_line_per_problem() {
        let e = FileError {
            file: "f.toml".into(),
            problems: vec![
                Problem {
                    line: Some(3),
                    key: "hull.length_m".into(),
                    message: "bad".into(),
                },
                Problem {
                    line: None,
                    key: String::new(),
                    message: "worse".into(),
                },
            ],
        };
        assert_eq!(e.to_string(), "f.toml:3: hull.length_m: bad\nf.toml: worse");
    }
}

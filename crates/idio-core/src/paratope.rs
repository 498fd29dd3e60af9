//! The paratope matrix P (N x L): each antibody's RL-learnt match to each antigen.

use alloc::{format, string::String, vec::Vec};

use crate::antibody::N;
use crate::antigen::L;
use crate::error::Error;

/// The built-in initial paratopes D1, D2, D3 (uniform in [0.50, 0.75], generated once by
/// `scripts/generate_paratopes.py` and kept as data).
pub const BUILTIN_PARATOPES: [(&str, &str); 3] = [
    ("D1", include_str!("../data/paratopes/D1.txt")),
    ("D2", include_str!("../data/paratopes/D2.txt")),
    ("D3", include_str!("../data/paratopes/D3.txt")),
];

/// A paratope file larger than this is not a paratope (it would take 16 x 8 numbers).
#[cfg(feature = "std")]
const MAX_FILE_BYTES: u64 = 1 << 20;

/// The fields of `content`, the non-blank text of `line` before any `#` (so it starts where
/// `line`'s leading blanks end), each with its 1-based character column in `line`.
fn fields<'a>(line: &str, content: &'a str) -> Vec<(usize, &'a str)> {
    let offset = line.len() - line.trim_start().len();
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in content.char_indices().chain(core::iter::once((content.len(), ' '))) {
        let separator = c == ',' || c.is_whitespace();
        match (start, separator) {
            (None, false) => start = Some(i),
            (Some(s), true) => {
                out.push((line[..offset + s].chars().count() + 1, &content[s..i]));
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// `P[antibody][antigen]`; entries are finite and non-negative.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Paratope {
    values: [[f64; L]; N],
    name: String,
}

impl Paratope {
    /// A paratope from rows; `name` names it in error messages and records.
    pub fn new(name: impl Into<String>, values: [[f64; L]; N]) -> Result<Self, Error> {
        let p = Paratope { values, name: name.into() };
        p.validate(false)?;
        Ok(p)
    }

    /// A paratope from a flat row-major slice of `rows * cols` values.
    pub fn from_slice(name: impl Into<String>, data: &[f64], rows: usize, cols: usize) -> Result<Self, Error> {
        let name = name.into();
        if rows != N || cols != L || data.len() != N * L {
            return Err(Error::Shape {
                source_name: name,
                expected: format!("{N} x {L} (antibodies x antigens)"),
                found: format!("{rows} x {cols} with {} values", data.len()),
            });
        }
        let mut values = [[0.0; L]; N];
        for (i, row) in values.iter_mut().enumerate() {
            row.copy_from_slice(&data[i * L..(i + 1) * L]);
        }
        Paratope::new(name, values)
    }

    /// A built-in paratope by name (D1, D2, D3; case-insensitive).
    pub fn builtin(name: &str) -> Result<Self, Error> {
        let (key, text) = BUILTIN_PARATOPES
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .ok_or_else(|| Error::UnknownParatope { name: name.into() })?;
        Paratope::parse(key, text)
    }

    /// A built-in name (D1-D3) or a path to a text file (std only).
    #[cfg(feature = "std")]
    pub fn from_name_or_path(name_or_path: &str) -> Result<Self, Error> {
        if BUILTIN_PARATOPES.iter().any(|(k, _)| k.eq_ignore_ascii_case(name_or_path)) {
            return Paratope::builtin(name_or_path);
        }
        let path = std::path::Path::new(name_or_path);
        // Anything that exists is read as a file (a FIFO, a device or a directory is refused
        // as such there); a missing path is an unknown paratope.
        if std::fs::symlink_metadata(path).is_err() {
            return Err(Error::UnknownParatope { name: name_or_path.into() });
        }
        Paratope::load(path)
    }

    /// Reads a paratope text file (see [`Paratope::parse`]): a regular file (not a FIFO,
    /// device or directory) of at most 1 MiB of UTF-8 text (std only).
    #[cfg(feature = "std")]
    pub fn load(path: &std::path::Path) -> Result<Self, Error> {
        let shown = path.display().to_string();
        let io = |e: std::io::Error| Error::Io { path: shown.clone(), message: e.to_string() };
        // Checked before opening: opening a FIFO would wait for a writer.
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            let kind = if meta.is_dir() { "a directory" } else { "not a regular file" };
            return Err(Error::Io { path: shown, message: format!("{kind}; a paratope is a text file") });
        }
        let file = std::fs::File::open(path).map_err(io)?;
        let too_large = |len: u64| Error::Io {
            path: shown.clone(),
            message: format!("{len} bytes or more, too large for a 16 x 8 paratope (at most {MAX_FILE_BYTES})"),
        };
        let len = file.metadata().map_err(io)?.len();
        if len > MAX_FILE_BYTES {
            return Err(too_large(len));
        }
        // At most one byte past the limit, whatever the metadata said.
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut std::io::Read::take(file, MAX_FILE_BYTES + 1), &mut bytes).map_err(io)?;
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(too_large(bytes.len() as u64));
        }
        let text = String::from_utf8(bytes).map_err(|e| Error::Io {
            path: shown.clone(),
            message: format!("not UTF-8 text (invalid byte at offset {})", e.utf8_error().valid_up_to()),
        })?;
        Paratope::parse(&shown, &text)
    }

    /// Parses 16 lines of 8 numbers separated by whitespace or commas; `#` starts a comment
    /// and blank lines are skipped. Errors name the line and the column (in characters, from
    /// 1) but never repeat the text, which may come from a file that is not a paratope.
    pub fn parse(source_name: &str, text: &str) -> Result<Self, Error> {
        let mut values = [[0.0; L]; N];
        let mut rows = 0;
        for (line_no, line) in text.lines().enumerate() {
            let content = line.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let perr = |message: String| Error::Parse { source_name: source_name.into(), line: line_no + 1, message };
            if rows == N {
                return Err(perr(format!("more than {N} rows (one per antibody)")));
            }
            let mut cols = 0;
            for (column, field) in fields(line, content) {
                if cols == L {
                    return Err(perr(format!(
                        "more than {L} values (one per antigen; value {} at column {column})",
                        L + 1
                    )));
                }
                values[rows][cols] = field
                    .parse::<f64>()
                    .map_err(|_| perr(format!("value {} (column {column}) is not a number", cols + 1)))?;
                cols += 1;
            }
            if cols != L {
                return Err(perr(format!("{cols} values, expected {L} (one per antigen)")));
            }
            rows += 1;
        }
        if rows != N {
            return Err(Error::Shape {
                source_name: source_name.into(),
                expected: format!("{N} rows (antibodies) of {L} values (antigens)"),
                found: format!("{rows} rows"),
            });
        }
        Paratope::new(source_name, values)
    }

    /// Checks entries are finite and non-negative, and at most 1 when `unit_interval`.
    pub fn validate(&self, unit_interval: bool) -> Result<(), Error> {
        for (i, row) in self.values.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                let reason = if !v.is_finite() {
                    "must be finite"
                } else if v < 0.0 {
                    "must not be negative"
                } else if unit_interval && v > 1.0 {
                    "must be at most 1 under the bounded RL score"
                } else {
                    continue;
                };
                return Err(Error::ParatopeValue {
                    source_name: self.name.clone(),
                    antibody: i,
                    antigen: j,
                    value: v,
                    reason,
                });
            }
        }
        Ok(())
    }

    /// Its name: D1-D3, or the file or source it was read from.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// P[antibody, antigen], or `None` outside 16 x 8.
    #[inline]
    pub fn get(&self, antibody: usize, antigen: usize) -> Option<f64> {
        self.values.get(antibody)?.get(antigen).copied()
    }

    /// P[antibody, antigen] for indices the crate produced itself (always in range).
    #[inline]
    pub(crate) fn at(&self, antibody: usize, antigen: usize) -> f64 {
        self.values[antibody][antigen]
    }

    /// The matrix, one row per antibody, one column per antigen.
    pub fn rows(&self) -> &[[f64; L]; N] {
        &self.values
    }

    /// Sets one entry; the RL update keeps entries non-negative by Eq. (14)'s max.
    #[inline]
    pub(crate) fn set(&mut self, antibody: usize, antigen: usize, value: f64) {
        self.values[antibody][antigen] = value;
    }

    /// The entries row-major, for export.
    pub fn to_vec(&self) -> Vec<f64> {
        self.values.iter().flatten().copied().collect()
    }

    /// The paratope as text [`Paratope::parse`] reads back.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for row in &self.values {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:.6}")).collect();
            s.push_str(&cells.join(" "));
            s.push('\n');
        }
        s
    }
}

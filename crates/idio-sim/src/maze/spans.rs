//! Where a field of a maze file sits in its text: toml's spanned document tree, used to put
//! a line number on every error, including the ones found after deserialising.

use std::fmt;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One step of a field path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    Key(&'static str),
    Index(usize),
}

/// A field path such as `doors[1].marker.size`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FieldPath(pub Vec<Seg>);

impl FieldPath {
    /// The empty path: the document itself.
    pub fn root() -> Self {
        FieldPath(Vec::new())
    }

    /// This path followed by the table key `k`.
    pub fn key(&self, k: &'static str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(k));
        p
    }

    /// This path followed by the array index `i`.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for seg in &self.0 {
            match seg {
                Seg::Key(k) => {
                    if !first {
                        f.write_str(".")?;
                    }
                    f.write_str(k)?;
                }
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
            first = false;
        }
        if first {
            f.write_str("(document)")?;
        }
        Ok(())
    }
}

/// The spanned tree of one document (absent when the text is not valid TOML).
pub struct SpanIndex<'a> {
    text: &'a str,
    root: Option<Spanned<DeTable<'a>>>,
}

impl<'a> SpanIndex<'a> {
    pub fn new(text: &'a str) -> Self {
        SpanIndex { text, root: DeTable::parse(text).ok() }
    }

    /// The 1-based line of a byte offset.
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        1 + self.text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count()
    }

    /// The 1-based column (in characters) of a byte offset.
    pub fn column_of(&self, offset: usize) -> usize {
        let bytes = self.text.as_bytes();
        let end = offset.min(bytes.len());
        let start = bytes[..end].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        String::from_utf8_lossy(&bytes[start..end]).chars().count() + 1
    }

    /// The line of a field, or of its closest existing ancestor (a missing field is
    /// reported at the table that lacks it).
    pub fn line_of_path(&self, path: &FieldPath) -> Option<usize> {
        let root = self.root.as_ref()?;
        let mut span = root.span();
        let mut value: Option<&DeValue<'a>> = None;
        let mut table: Option<&DeTable<'a>> = Some(root.get_ref());
        for seg in &path.0 {
            let next: Option<&Spanned<DeValue<'a>>> = match (seg, table, value) {
                (Seg::Key(k), Some(t), _) => t.iter().find(|(key, _)| key.get_ref().as_ref() == *k).map(|(_, v)| v),
                (Seg::Index(i), _, Some(DeValue::Array(a))) => a.get(*i),
                _ => None,
            };
            let Some(next) = next else { break };
            span = next.span();
            value = Some(next.get_ref());
            table = match next.get_ref() {
                DeValue::Table(t) => Some(t),
                _ => None,
            };
        }
        Some(self.line_of(span.start))
    }

    /// The deepest field whose value or key holds `span` (toml reports deserialisation
    /// errors with a span only).
    pub fn path_at(&self, span: &Range<usize>) -> String {
        self.root.as_ref().and_then(|root| descend_table(root.get_ref(), span.start)).unwrap_or_default()
    }
}

/// The dotted path, below `t`, of the deepest field whose key or value holds offset `at`.
/// Searches every entry, not only those whose span holds the offset: the span toml gives
/// an array of tables does not cover its tables' bodies.
fn descend_table(t: &DeTable<'_>, at: usize) -> Option<String> {
    for (k, v) in t.iter() {
        let ks = k.span();
        let in_key = ks.start <= at && at < ks.end.max(ks.start + 1);
        let below = if in_key { None } else { descend_value(v.get_ref(), at) };
        let vs = v.span();
        let in_value = vs.start <= at && at < vs.end;
        if in_key || below.is_some() || (in_value && !matches!(v.get_ref(), DeValue::Table(_) | DeValue::Array(_))) {
            let mut path = k.get_ref().to_string();
            if let Some(sub) = below.filter(|sub| !sub.is_empty()) {
                if !sub.starts_with('[') {
                    path.push('.');
                }
                path.push_str(&sub);
            }
            return Some(path);
        }
    }
    None
}

fn descend_value(v: &DeValue<'_>, at: usize) -> Option<String> {
    match v {
        DeValue::Table(t) => descend_table(t, at),
        DeValue::Array(a) => a.iter().enumerate().find_map(|(i, item)| {
            let below = descend_value(item.get_ref(), at);
            let s = item.span();
            let inside = s.start <= at && at < s.end;
            (below.is_some() || inside).then(|| match below {
                Some(sub) if !sub.is_empty() => format!("[{i}].{sub}"),
                _ => format!("[{i}]"),
            })
        }),
        _ => None,
    }
}

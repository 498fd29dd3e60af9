//! Stage's world-file syntax: tokens, `include`, `define` macros and the entity tree.
//!
//! The grammar is Stage's (`libstage/worldfile.cc`, the same in 2.x and 3-4): `#` comments
//! to the end of the line, words (a letter, then letters, digits and `.-_[]`, so
//! `point[0]` and `polygon[0].point[1]` are property names), numbers (`+-.0123456789`),
//! strings in double quotes on one line, entities `NAME ( ... )`, tuples `[ ... ]` on one
//! line, `include "FILE"` and `define NAME PARENT ( ... )`. A macro instance is its parent's
//! entity with the macro's properties, then the instance's (a later property of the same
//! name wins). Every error names the file and the line; nothing here panics or recurses
//! without a bound.

use std::path::{Path, PathBuf};

use crate::error::{MazeError, MazeErrorKind};
use crate::maze::limits::MAX_MAZE_BYTES;

/// Deepest `include` nesting.
pub const MAX_INCLUDE_DEPTH: usize = 32;
/// Deepest nesting of entities and macro parents (a macro cycle ends here).
pub const MAX_NESTING: usize = 64;
/// The most entities a world may expand to (a macro instantiated in a macro... grows fast).
pub const MAX_ENTITIES: usize = 100_000;
/// The most tokens the parser may visit, macro bodies counted at every instance: a large
/// macro instantiated many times is refused rather than parsed for minutes.
pub const MAX_PARSE_STEPS: usize = 20_000_000;

/// Model types the importer knows are devices (sensors, actuators), not obstacles or robots.
pub const DEVICES: [&str; 16] = [
    "ranger",
    "sensor",
    "laser",
    "sonar",
    "camera",
    "blobfinder",
    "fiducial",
    "fiducialfinder",
    "gripper",
    "actuator",
    "blinkenlight",
    "lightindicator",
    "ptz",
    "wifi",
    "speech",
    "bumper",
];

/// The model types of Stage 2.x and 3-4 besides the devices (and the GUI's `window`).
const OTHER_TYPES: [&str; 6] = ["model", "position", "power", "block", "window", "gui"];

/// Whether `name` is one of Stage's model types (the names an entity may have besides a
/// macro's).
pub fn is_known_type(name: &str) -> bool {
    DEVICES.contains(&name) || OTHER_TYPES.contains(&name)
}

/// Where something is: an index into [`Doc::files`] and a 1-based line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Loc {
    pub file: usize,
    pub line: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Val {
    Num(f64),
    Str(String),
}

/// A property: one value, or a tuple's values.
#[derive(Debug, Clone, PartialEq)]
pub struct Prop {
    pub name: String,
    pub values: Vec<Val>,
    pub tuple: bool,
    pub loc: Loc,
}

/// An entity: a model (or a block, a sensor, the GUI window) with its properties.
#[derive(Debug, Clone, PartialEq)]
pub struct Entity {
    /// The Stage type at the root of its macro chain (`model`, `position`, ...).
    pub kind: String,
    /// The macros it was made through, the instance's first (`floorplan`, then its parents).
    pub macros: Vec<String>,
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    pub props: Vec<Prop>,
    pub loc: Loc,
}

impl Entity {
    /// The last value given to `name` (Stage's rule: a later property wins).
    pub fn prop(&self, name: &str) -> Option<&Prop> {
        self.props.iter().rev().find(|p| p.name == name)
    }

    /// How it was written: the macro it was instantiated through, else its type.
    pub fn written_as(&self) -> &str {
        self.macros.first().map(String::as_str).unwrap_or(&self.kind)
    }
}

/// A parsed world: its files (the main file first, then includes in reading order) and its
/// entities (0 is the world itself, holding the top-level properties).
#[derive(Debug, Clone)]
pub struct Doc {
    pub files: Vec<String>,
    pub entities: Vec<Entity>,
}

impl Doc {
    pub fn err(&self, kind: MazeErrorKind, loc: Loc, message: String) -> MazeError {
        let file = self.files.get(loc.file).map(String::as_str).unwrap_or("?");
        MazeError::new(kind, file, Some(loc.line), None, message)
    }

    pub fn file_of(&self, loc: Loc) -> &str {
        self.files.get(loc.file).map(String::as_str).unwrap_or("?")
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tk {
    Word(String),
    Num(String),
    Str(String),
    Open,
    Close,
    TupleOpen,
    TupleClose,
    Eol,
}

#[derive(Debug, Clone)]
struct Tok {
    tk: Tk,
    loc: Loc,
}

fn describe(tk: &Tk) -> String {
    match tk {
        Tk::Word(w) => format!("`{w}`"),
        Tk::Num(n) => format!("the number `{n}`"),
        Tk::Str(s) => format!("the string \"{s}\""),
        Tk::Open => "`(`".into(),
        Tk::Close => "`)`".into(),
        Tk::TupleOpen => "`[`".into(),
        Tk::TupleClose => "`]`".into(),
        Tk::Eol => "the end of the line".into(),
    }
}

/// Reads a file for the world reader: a regular file of at most `budget` bytes, no NUL.
pub fn read_text(path: &Path, shown: &str, budget: u64) -> Result<Vec<u8>, MazeError> {
    use std::io::Read;
    let io = |e: std::io::Error| MazeError::new(MazeErrorKind::Io, shown, None, None, format!("cannot read: {e}"));
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(MazeError::new(MazeErrorKind::Io, shown, None, None, "is not a regular file".into()));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(budget + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > budget {
        return Err(MazeError::new(
            MazeErrorKind::TooLarge,
            shown,
            None,
            None,
            format!("a world and its includes are at most {MAX_MAZE_BYTES} bytes together"),
        ));
    }
    if let Some(pos) = bytes.iter().position(|&b| b == 0) {
        return Err(MazeError::new(
            MazeErrorKind::NotText,
            shown,
            None,
            None,
            format!("binary data (a NUL byte at offset {pos}); a Stage world is a text file"),
        ));
    }
    Ok(bytes)
}

/// Where `include` finds files: the disk, or (in tests) a map of names to texts.
pub trait Source {
    /// The bytes of `path` (as the including file names it, joined to its directory).
    fn read(&mut self, path: &Path, shown: &str, budget: u64) -> Result<Vec<u8>, MazeError>;
    /// A stable identity for the include-cycle check.
    fn identity(&self, path: &Path) -> PathBuf;
}

/// Files on disk.
#[derive(Debug, Default)]
pub struct Disk;

impl Source for Disk {
    fn read(&mut self, path: &Path, shown: &str, budget: u64) -> Result<Vec<u8>, MazeError> {
        read_text(path, shown, budget)
    }
    fn identity(&self, path: &Path) -> PathBuf {
        std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
    }
}

struct Lexer<'s, S: Source> {
    source: &'s mut S,
    files: Vec<String>,
    toks: Vec<Tok>,
    /// Identities of the files being read, outermost first (the include-cycle check).
    stack: Vec<PathBuf>,
    budget: u64,
}

impl<S: Source> Lexer<'_, S> {
    fn err(&self, kind: MazeErrorKind, loc: Loc, message: String) -> MazeError {
        let file = self.files.get(loc.file).map(String::as_str).unwrap_or("?");
        MazeError::new(kind, file, Some(loc.line), None, message)
    }

    fn file(&mut self, path: &Path, bytes: &[u8]) -> Result<(), MazeError> {
        let file = self.files.len();
        self.files.push(path.display().to_string());
        let mut line = 1usize;
        let mut i = 0usize;
        let at = |line| Loc { file, line };
        while let Some(&c) = bytes.get(i) {
            let loc = at(line);
            match c {
                b'#' => {
                    while bytes.get(i).is_some_and(|&b| b != b'\n' && b != b'\r') {
                        i += 1;
                    }
                }
                b' ' | b'\t' => i += 1,
                b'\r' | b'\n' => {
                    // CR LF and LF CR count as one line break, as in Stage.
                    let other = if c == b'\r' { b'\n' } else { b'\r' };
                    i += if bytes.get(i + 1) == Some(&other) { 2 } else { 1 };
                    self.toks.push(Tok { tk: Tk::Eol, loc });
                    line += 1;
                }
                b'(' | b')' | b'[' | b']' => {
                    let tk = match c {
                        b'(' => Tk::Open,
                        b')' => Tk::Close,
                        b'[' => Tk::TupleOpen,
                        _ => Tk::TupleClose,
                    };
                    self.toks.push(Tok { tk, loc });
                    i += 1;
                }
                b'"' => {
                    let start = i + 1;
                    let mut j = start;
                    loop {
                        match bytes.get(j) {
                            None | Some(b'\n') | Some(b'\r') => {
                                return Err(self.err(
                                    MazeErrorKind::Syntax,
                                    loc,
                                    "unterminated string: a `\"` without its closing `\"` on the same line".into(),
                                ));
                            }
                            Some(b'"') => break,
                            Some(_) => j += 1,
                        }
                    }
                    let s = String::from_utf8_lossy(bytes.get(start..j).unwrap_or_default()).into_owned();
                    self.toks.push(Tok { tk: Tk::Str(s), loc });
                    i = j + 1;
                }
                c if c.is_ascii_alphabetic() => {
                    let start = i;
                    while bytes.get(i).is_some_and(|&b| b.is_ascii_alphanumeric() || b".-_[]".contains(&b)) {
                        i += 1;
                    }
                    let w = String::from_utf8_lossy(bytes.get(start..i).unwrap_or_default()).into_owned();
                    if w == "include" {
                        i = self.include(bytes, i, loc, path)?;
                    } else {
                        self.toks.push(Tok { tk: Tk::Word(w), loc });
                    }
                }
                c if b"+-.0123456789".contains(&c) => {
                    let start = i;
                    while bytes.get(i).is_some_and(|b| b"+-.0123456789".contains(b)) {
                        i += 1;
                    }
                    let n = String::from_utf8_lossy(bytes.get(start..i).unwrap_or_default()).into_owned();
                    self.toks.push(Tok { tk: Tk::Num(n), loc });
                }
                other => {
                    let shown = if other.is_ascii_graphic() {
                        format!("`{}`", other as char)
                    } else {
                        format!("the byte 0x{other:02x}")
                    };
                    return Err(self.err(
                        MazeErrorKind::Syntax,
                        loc,
                        format!("syntax error: unexpected {shown} (a Stage world has words, numbers, \"strings\", ( ) and [ ])"),
                    ));
                }
            }
        }
        // A file ends a line: a tuple or include may not run on into the next file.
        self.toks.push(Tok { tk: Tk::Eol, loc: at(line) });
        Ok(())
    }

    /// `include "FILE"`: the file's tokens go in place, read relative to the including
    /// file's directory; the rest of the line is skipped, as Stage does. Returns the offset
    /// after the line.
    fn include(&mut self, bytes: &[u8], mut i: usize, loc: Loc, from: &Path) -> Result<usize, MazeError> {
        while bytes.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
            i += 1;
        }
        if bytes.get(i) != Some(&b'"') {
            return Err(self.err(MazeErrorKind::Syntax, loc, "`include` must be followed by a \"file name\"".into()));
        }
        let start = i + 1;
        let mut j = start;
        while bytes.get(j).is_some_and(|&b| b != b'"' && b != b'\n' && b != b'\r') {
            j += 1;
        }
        if bytes.get(j) != Some(&b'"') {
            return Err(self.err(MazeErrorKind::Syntax, loc, "unterminated string in `include`".into()));
        }
        let name = String::from_utf8_lossy(bytes.get(start..j).unwrap_or_default()).into_owned();
        let mut k = j + 1;
        while bytes.get(k).is_some_and(|&b| b != b'\n' && b != b'\r') {
            k += 1;
        }
        let target = from.parent().map(|d| d.join(&name)).unwrap_or_else(|| PathBuf::from(&name));
        let shown = target.display().to_string();
        if self.stack.len() >= MAX_INCLUDE_DEPTH {
            return Err(self.err(
                MazeErrorKind::IncludeCycle,
                loc,
                format!("`include \"{name}\"` nests more than {MAX_INCLUDE_DEPTH} files deep"),
            ));
        }
        let id = self.source.identity(&target);
        if self.stack.contains(&id) {
            return Err(self.err(
                MazeErrorKind::IncludeCycle,
                loc,
                format!("include cycle: `include \"{name}\"` includes a file that is already being read ({shown})"),
            ));
        }
        let text = self.source.read(&target, &shown, self.budget).map_err(|e| {
            self.err(
                e.kind,
                loc,
                format!("`include \"{name}\"`: {}", e.to_string().trim_start_matches(&format!("{shown}: "))),
            )
        })?;
        self.budget = self.budget.saturating_sub(text.len() as u64);
        self.stack.push(id);
        self.file(&target, &text)?;
        self.stack.pop();
        Ok(k)
    }
}

struct Macro {
    parent: String,
    /// The token after the definition's `(`.
    body: usize,
    loc: Loc,
}

struct Parser {
    toks: Vec<Tok>,
    doc: Doc,
    macros: Vec<(String, Macro)>,
    steps: usize,
}

impl Parser {
    fn tok(&self, i: usize) -> Option<&Tok> {
        self.toks.get(i)
    }

    fn err(&self, kind: MazeErrorKind, loc: Loc, message: String) -> MazeError {
        self.doc.err(kind, loc, message)
    }

    fn syntax(&self, loc: Loc, message: String) -> MazeError {
        self.err(MazeErrorKind::Syntax, loc, message)
    }

    fn skip_eol(&self, mut i: usize) -> usize {
        while matches!(self.tok(i), Some(Tok { tk: Tk::Eol, .. })) {
            i += 1;
        }
        i
    }

    /// The properties and children of `ent` from token `i` up to its `)` (or the end of the
    /// tokens for the world itself). Returns the index after the `)`.
    fn body(&mut self, ent: usize, mut i: usize, opened: Option<Loc>, depth: usize) -> Result<usize, MazeError> {
        loop {
            i = self.skip_eol(i);
            self.steps += 1;
            if self.steps > MAX_PARSE_STEPS {
                let loc = self.tok(i).map_or(Loc { file: 0, line: 1 }, |t| t.loc);
                return Err(self.err(
                    MazeErrorKind::TooComplex,
                    loc,
                    format!("the world's macros expand to more than {MAX_PARSE_STEPS} tokens"),
                ));
            }
            let Some(tok) = self.tok(i).cloned() else {
                return match opened {
                    None => Ok(i),
                    Some(loc) => Err(self.syntax(
                        loc,
                        format!("missing `)`: the `(` on line {} is never closed (unbalanced brackets)", loc.line),
                    )),
                };
            };
            match tok.tk {
                Tk::Close if opened.is_some() => return Ok(i + 1),
                Tk::Word(w) if w == "define" => {
                    if opened.is_some() {
                        return Err(self
                            .syntax(tok.loc, "`define` inside an entity; macros are defined at the top level".into()));
                    }
                    i = self.define(i + 1, tok.loc)?;
                }
                Tk::Word(name) => {
                    let j = self.skip_eol(i + 1);
                    match self.tok(j).map(|t| t.tk.clone()) {
                        Some(Tk::Open) => {
                            if depth >= MAX_NESTING {
                                return Err(self.syntax(tok.loc, format!("entities nest more than {MAX_NESTING} deep")));
                            }
                            let child = self.instantiate(&name, ent, tok.loc, depth + 1)?;
                            i = self.body(child, j + 1, Some(tok.loc), depth + 1)?;
                        }
                        Some(Tk::Num(n)) => {
                            let v = self.number(&n, tok.loc)?;
                            self.add_prop(ent, name, vec![v], false, tok.loc);
                            i = j + 1;
                        }
                        Some(Tk::Str(s)) => {
                            self.add_prop(ent, name, vec![Val::Str(s)], false, tok.loc);
                            i = j + 1;
                        }
                        Some(Tk::TupleOpen) => {
                            let (values, next) = self.tuple(j + 1, &name, tok.loc)?;
                            self.add_prop(ent, name, values, true, tok.loc);
                            i = next;
                        }
                        other => {
                            let found = other.map(|t| describe(&t)).unwrap_or_else(|| "the end of the file".into());
                            return Err(self.syntax(
                                tok.loc,
                                format!("syntax error: `{name}` must be followed by a value, a [tuple] or `(`, found {found}"),
                            ));
                        }
                    }
                }
                Tk::Close => {
                    return Err(self.syntax(tok.loc, "unbalanced brackets: a `)` without its `(`".into()));
                }
                other => {
                    return Err(self.syntax(tok.loc, format!("syntax error: unexpected {}", describe(&other))));
                }
            }
        }
    }

    fn number(&self, text: &str, loc: Loc) -> Result<Val, MazeError> {
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Val::Num(v)),
            _ => Err(self.err(MazeErrorKind::WrongType, loc, format!("`{text}` is not a number"))),
        }
    }

    /// A tuple's values from after its `[` to its `]`, on one line as Stage requires.
    fn tuple(&self, mut i: usize, name: &str, loc: Loc) -> Result<(Vec<Val>, usize), MazeError> {
        let mut values = Vec::new();
        loop {
            let Some(tok) = self.tok(i) else {
                return Err(self.syntax(loc, format!("bad tuple `{name}`: `[` without its `]`")));
            };
            match &tok.tk {
                Tk::Num(n) => values.push(self.number(n, tok.loc)?),
                Tk::Str(s) => values.push(Val::Str(s.clone())),
                Tk::TupleClose => return Ok((values, i + 1)),
                Tk::Eol => {
                    return Err(self.syntax(loc, format!("bad tuple `{name}`: `[` without its `]` on the same line")));
                }
                other => {
                    return Err(self.syntax(
                        tok.loc,
                        format!("bad tuple `{name}`: expected numbers or strings, found {}", describe(other)),
                    ));
                }
            }
            i += 1;
        }
    }

    fn add_prop(&mut self, ent: usize, name: String, values: Vec<Val>, tuple: bool, loc: Loc) {
        if let Some(e) = self.doc.entities.get_mut(ent) {
            e.props.push(Prop { name, values, tuple, loc });
        }
    }

    /// `define NAME PARENT ( ... )` from after `define`: records the macro, checks that its
    /// brackets balance, returns the index after its `)`.
    fn define(&mut self, i: usize, loc: Loc) -> Result<usize, MazeError> {
        let mut words = Vec::new();
        let mut j = i;
        loop {
            j = self.skip_eol(j);
            match self.tok(j).map(|t| &t.tk) {
                Some(Tk::Word(w)) if words.len() < 2 => words.push(w.clone()),
                Some(Tk::Open) => break,
                Some(other) => {
                    let message = if words.len() < 2 {
                        format!(
                            "`define` needs a macro name and a parent: `define NAME PARENT ( ... )`, found {}",
                            describe(other)
                        )
                    } else {
                        format!("extra tokens in macro definition: {}", describe(other))
                    };
                    return Err(self.syntax(loc, message));
                }
                None => {
                    return Err(self.syntax(loc, "incomplete macro definition: `define NAME PARENT ( ... )`".into()));
                }
            }
            j += 1;
        }
        let [name, parent] = <[String; 2]>::try_from(words)
            .map_err(|_| self.syntax(loc, "missing name in macro definition: `define NAME PARENT ( ... )`".into()))?;
        let body = j + 1;
        let mut depth = 1usize;
        let mut k = body;
        while depth > 0 {
            match self.tok(k).map(|t| &t.tk) {
                Some(Tk::Open) => depth += 1,
                Some(Tk::Close) => depth -= 1,
                Some(_) => {}
                None => {
                    return Err(self.syntax(
                        loc,
                        format!(
                            "missing `)`: `define {name}` opened on line {} is never closed (unbalanced brackets)",
                            loc.line
                        ),
                    ));
                }
            }
            k += 1;
        }
        // Stage keeps the first definition of a name.
        if !self.macros.iter().any(|(n, _)| *n == name) {
            self.macros.push((name, Macro { parent, body, loc }));
        }
        Ok(k)
    }

    /// A new entity written as `name`, child of `parent`: a macro's parent entity with the
    /// macro's body applied, or an entity of a Stage type.
    fn instantiate(&mut self, name: &str, parent: usize, loc: Loc, depth: usize) -> Result<usize, MazeError> {
        if depth > MAX_NESTING {
            return Err(
                self.syntax(loc, format!("macro `{name}`: macros nest more than {MAX_NESTING} deep (a macro cycle?)"))
            );
        }
        if self.doc.entities.len() >= MAX_ENTITIES {
            return Err(self.err(
                MazeErrorKind::TooComplex,
                loc,
                format!("the world expands to more than {MAX_ENTITIES} entities"),
            ));
        }
        if let Some((_, m)) = self.macros.iter().find(|(n, _)| n == name) {
            let (base, body, mloc) = (m.parent.clone(), m.body, m.loc);
            let ent = self.instantiate(&base, parent, loc, depth + 1).map_err(|e| {
                if e.kind == MazeErrorKind::UnknownModel && !e.message.starts_with("unknown parent") {
                    let file = self.doc.file_of(mloc).to_string();
                    MazeError::new(
                        e.kind,
                        &file,
                        Some(mloc.line),
                        None,
                        format!("unknown parent `{base}` of macro `{name}`: not a Stage model type nor a macro defined before it is used"),
                    )
                } else {
                    e
                }
            })?;
            self.body(ent, body, Some(mloc), depth + 1)?;
            if let Some(e) = self.doc.entities.get_mut(ent) {
                e.macros.insert(0, name.to_string());
                e.loc = loc;
            }
            return Ok(ent);
        }
        if !is_known_type(name) {
            return Err(self.err(
                MazeErrorKind::UnknownModel,
                loc,
                format!("unknown model type or macro `{name}` (define it, or include the file that does)"),
            ));
        }
        let id = self.doc.entities.len();
        self.doc.entities.push(Entity {
            kind: name.to_string(),
            macros: Vec::new(),
            parent: Some(parent),
            children: Vec::new(),
            props: Vec::new(),
            loc,
        });
        if let Some(p) = self.doc.entities.get_mut(parent) {
            p.children.push(id);
        }
        Ok(id)
    }
}

/// Parses a world file and its includes from `source`; `main` is the world's path.
pub fn parse<S: Source>(source: &mut S, main: &Path, bytes: &[u8]) -> Result<Doc, MazeError> {
    let mut lexer = Lexer {
        source,
        files: Vec::new(),
        toks: Vec::new(),
        stack: Vec::new(),
        budget: MAX_MAZE_BYTES.saturating_sub(bytes.len() as u64),
    };
    let id = lexer.source.identity(main);
    lexer.stack.push(id);
    lexer.file(main, bytes)?;
    let files = lexer.files;
    let mut p = Parser {
        toks: lexer.toks,
        doc: Doc {
            files,
            entities: vec![Entity {
                kind: "world".into(),
                macros: Vec::new(),
                parent: None,
                children: Vec::new(),
                props: Vec::new(),
                loc: Loc { file: 0, line: 1 },
            }],
        },
        macros: Vec::new(),
        steps: 0,
    };
    p.body(0, 0, None, 0)?;
    Ok(p.doc)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::collections::HashMap;

    /// Files in memory.
    struct Mem(HashMap<PathBuf, String>);

    impl Source for Mem {
        fn read(&mut self, path: &Path, shown: &str, _budget: u64) -> Result<Vec<u8>, MazeError> {
            self.0
                .get(path)
                .map(|s| s.as_bytes().to_vec())
                .ok_or_else(|| MazeError::new(MazeErrorKind::Io, shown, None, None, "cannot read: no such file".into()))
        }
        fn identity(&self, path: &Path) -> PathBuf {
            path.to_path_buf()
        }
    }

    fn parse_str(text: &str, files: &[(&str, &str)]) -> Result<Doc, MazeError> {
        let mut mem = Mem(files.iter().map(|(p, t)| (PathBuf::from(p), t.to_string())).collect());
        parse(&mut mem, Path::new("w/main.world"), text.as_bytes())
    }

    #[test]
    fn macros_inherit_and_instances_override() {
        let doc = parse_str(
            "# a comment\nunit_angle \"radians\"\ndefine base model ( size [1 2] color \"red\" )\n\
             define derived base ( size [3 4 5] )\nderived ( name \"x\" pose [1 2 0 0.5] model ( ) )\n",
            &[],
        )
        .unwrap();
        assert_eq!(doc.entities.len(), 3);
        let e = &doc.entities[1];
        assert_eq!(e.kind, "model");
        assert_eq!(e.macros, ["derived", "base"]);
        assert_eq!(e.prop("size").unwrap().values, [Val::Num(3.0), Val::Num(4.0), Val::Num(5.0)]);
        assert_eq!(e.prop("color").unwrap().values, [Val::Str("red".into())]);
        assert_eq!(e.loc.line, 5);
        assert_eq!(e.children, [2]);
        assert_eq!(doc.entities[0].prop("unit_angle").unwrap().values, [Val::Str("radians".into())]);
    }

    #[test]
    fn stage_2_property_names_and_includes() {
        let doc = parse_str(
            "include \"inc/a.inc\"  # trailing\nm ( polygons 1 polygon[0].points 3 polygon[0].point[0] [0 0] )\n",
            &[("w/inc/a.inc", "define m model\n(\n  boundary 1\n)\n")],
        )
        .unwrap();
        assert_eq!(doc.files, ["w/main.world", "w/inc/a.inc"]);
        let e = &doc.entities[1];
        assert!(e.prop("polygon[0].point[0]").is_some());
        assert_eq!(e.prop("boundary").unwrap().loc, Loc { file: 1, line: 3 });
        assert_eq!(e.loc, Loc { file: 0, line: 2 });
    }

    fn err(text: &str, files: &[(&str, &str)]) -> MazeError {
        parse_str(text, files).err().unwrap()
    }

    #[test]
    fn errors_name_file_and_line() {
        let e = err("model (\n pose [1 2 3 4]\n", &[]);
        assert_eq!((e.kind, e.line), (MazeErrorKind::Syntax, Some(1)));
        assert!(e.to_string().starts_with("w/main.world:1: missing `)`"), "{e}");
        let e = err("model ( )\n)\n", &[]);
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("unbalanced"), "{e}");
        let e = err("\nfoo ( )\n", &[]);
        assert_eq!((e.kind, e.line), (MazeErrorKind::UnknownModel, Some(2)));
        let e = err("define a nothing ( )\n\na ( )\n", &[]);
        assert_eq!((e.kind, e.line), (MazeErrorKind::UnknownModel, Some(1)));
        assert!(e.message.contains("unknown parent `nothing` of macro `a`"), "{e}");
        let e = err("name \"cave\n", &[]);
        assert!(e.message.contains("unterminated string"), "{e}");
        let e = err("model ( pose [1 2 (3) ] )\n", &[]);
        assert!(e.message.contains("bad tuple `pose`"), "{e}");
        let e = err("model ( pose [1 2\n 3] )\n", &[]);
        assert!(e.message.contains("on the same line"), "{e}");
        let e = err("model ( pose [1 2.3.4 0 0] )\n", &[]);
        assert_eq!(e.kind, MazeErrorKind::WrongType);
        let e = err("define a b ( )\ndefine b a ( )\na ( )\n", &[]);
        assert!(e.message.contains("nest more than"), "{e}");
        let e = err("model ( pose [1, 2] )\n", &[]);
        assert!(e.message.contains("unexpected `,`"), "{e}");
        let e = err("include \"a.inc\"\n", &[("w/a.inc", "include \"main.world\"\n")]);
        assert_eq!(e.kind, MazeErrorKind::IncludeCycle);
        assert_eq!((e.file.as_str(), e.line), ("w/a.inc", Some(1)));
        let e = err("\ninclude \"missing.inc\"\n", &[]);
        assert_eq!((e.kind, e.line), (MazeErrorKind::Io, Some(2)));
        let e = err("define x model ( size [1 1]\n", &[]);
        assert!(e.message.contains("never closed"), "{e}");
        let deep = "model ( ".repeat(100);
        assert!(err(&deep, &[]).message.contains("nest more than"));
    }

    #[test]
    fn a_macro_bomb_is_refused() {
        let mut text = String::from("define m0 model ( )\n");
        for k in 1..20 {
            let p = k - 1;
            text.push_str(&format!("define m{k} model ( m{p}() m{p}() )\n"));
        }
        text.push_str("m19 ( )\n");
        assert_eq!(err(&text, &[]).kind, MazeErrorKind::TooComplex);
    }
}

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
//!
//! What reading costs is what the text costs: a body (a macro's, or an entity's inside one)
//! is read into properties once and its properties are shared by every instance
//! ([`Props`]); every instance still pays, in [`MAX_PARSE_STEPS`], for each property, entity
//! and tuple value it holds.
//!
//! An `include` stays inside the main world's folder: an absolute path, a `..` that climbs
//! out of it or a symbolic link that leads out of it is refused by name
//! ([`MazeErrorKind::OutsideFolder`]) unless the reader allows it ([`parse_with`]).
//!
//! An error quotes the text of a file only when that file is the one the user named (the
//! main world) and the text helps fix it: a name, a value, one unexpected character. A
//! syntax error never quotes the token it found (the file may be no world at all), and text
//! from an included file is never quoted: the error gives the file, the line, the column and
//! what was expected. Stage's own words (its model types, `include`, `define`, the
//! properties the importer reads) may be quoted from any file.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use crate::error::{MazeError, MazeErrorKind};
use crate::maze::limits::MAX_MAZE_BYTES;

/// Deepest `include` nesting.
pub const MAX_INCLUDE_DEPTH: usize = 32;
/// Deepest nesting of entities and macro parents (a macro cycle ends here).
pub const MAX_NESTING: usize = 64;
/// The most entities a world may expand to (a macro instantiated in a macro... grows fast).
pub const MAX_ENTITIES: usize = 100_000;
/// The most steps the parser may take: one for each property, entity and line break it
/// reads and one for each value of a tuple, a macro's body counted at every instance. A
/// large macro instantiated many times is refused rather than read for minutes; a world
/// without macros costs at most about one step per two bytes (a world and its includes are at
/// most [`MAX_MAZE_BYTES`]).
pub const MAX_PARSE_STEPS: usize = 20_000_000;

/// Model types the importer knows are devices (sensors, actuators, power), not obstacles or
/// robots: every built-in type of Stage 2.0.3 (`src/typetable.c`, with its `energy` model)
/// and of Stage 3 and 4 (`libstage/typetable.cc`) without geometry of its own, and the
/// sensor macros its worlds use (`sonar`, `sensor`).
pub const DEVICES: [&str; 17] = [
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
    "energy",
];

/// The model types of Stage 2.x and 3-4 besides the devices (and the GUI's `window`).
const OTHER_TYPES: [&str; 6] = ["model", "position", "power", "block", "window", "gui"];

/// The properties the importer reads (besides `point[K]`, `polygon[L].points` and
/// `polygon[L].point[K]`).
const READ_PROPERTIES: [&str; 13] = [
    "name",
    "pose",
    "size",
    "origin",
    "bitmap",
    "boundary",
    "noblocks",
    "ranger_return",
    "laser_return",
    "polygons",
    "points",
    "unit_length",
    "unit_angle",
];

/// Whether `name` is one of Stage's model types (the names an entity may have besides a
/// macro's).
pub fn is_known_type(name: &str) -> bool {
    DEVICES.contains(&name) || OTHER_TYPES.contains(&name)
}

/// Whether `word` is one of Stage's own words (a model type, `include`, `define`, a property
/// the importer reads): an error may quote it from any file.
pub fn is_vocabulary(word: &str) -> bool {
    fn index(s: &str) -> Option<&str> {
        let (digits, rest) = s.split_at(s.find(']')?);
        (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())).then(|| &rest[1..])
    }
    let point = |s: &str| s.strip_prefix("point[").and_then(index) == Some("");
    let polygon = |s: &str| match s.strip_prefix("polygon[").and_then(index) {
        Some(".points") => true,
        Some(rest) => rest.strip_prefix('.').is_some_and(point),
        None => false,
    };
    is_known_type(word)
        || READ_PROPERTIES.contains(&word)
        || ["include", "define"].contains(&word)
        || point(word)
        || polygon(word)
}

/// Where something is: an index into [`Doc::files`] and a 1-based line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Loc {
    /// The file's index in [`Doc::files`].
    pub file: usize,
    /// The 1-based line.
    pub line: usize,
}

impl Loc {
    /// Whether an error may quote text found here: only from the main world, the file the
    /// user named.
    pub fn quotable(self) -> bool {
        self.file == 0
    }
}

/// One value of a property.
#[derive(Debug, Clone, PartialEq)]
pub enum Val {
    /// A number.
    Num(f64),
    /// A string (quoted or a bare word).
    Str(String),
}

/// A property: one value, or a tuple's values.
#[derive(Debug, Clone, PartialEq)]
pub struct Prop {
    /// The property's name.
    pub name: String,
    /// Its values, in order.
    pub values: Vec<Val>,
    /// Whether it was written as a tuple (`[...]`).
    pub tuple: bool,
    /// Where it was written.
    pub loc: Loc,
}

/// An entity's properties: one layer per body it was made from (its macros' bodies,
/// outermost parent first, then its own), each in the order written. A macro's layer is
/// shared by all its instances. A later property of a name wins.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Props(Vec<Arc<[Prop]>>);

impl Props {
    /// Every property, in order.
    pub fn iter(&self) -> impl Iterator<Item = &Prop> {
        self.0.iter().flat_map(|layer| layer.iter())
    }

    /// The last property called `name`.
    pub fn get(&self, name: &str) -> Option<&Prop> {
        self.0.iter().rev().find_map(|layer| layer.iter().rev().find(|p| p.name == name))
    }

    /// The last property of each name, for reading many (a block's points) at one pass.
    pub fn latest(&self) -> HashMap<&str, &Prop> {
        self.iter().map(|p| (p.name.as_str(), p)).collect()
    }
}

/// The macros an entity was made through, the instance's first; shared by the instances
/// of a macro.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Names(Arc<[String]>);

impl std::ops::Deref for Names {
    type Target = [String];
    fn deref(&self) -> &[String] {
        &self.0
    }
}

impl<const N: usize> PartialEq<[&str; N]> for Names {
    fn eq(&self, other: &[&str; N]) -> bool {
        self.0.len() == N && self.0.iter().zip(other).all(|(a, b)| a == b)
    }
}

/// An entity: a model (or a block, a sensor, the GUI window) with its properties.
#[derive(Debug, Clone, PartialEq)]
pub struct Entity {
    /// The Stage type at the root of its macro chain (`model`, `position`, ...).
    pub kind: String,
    /// The macros it was made through, the instance's first (`floorplan`, then its parents).
    pub macros: Names,
    /// The index in [`Doc::entities`] of the entity it is nested in (`None` for the world).
    pub parent: Option<usize>,
    /// The indices in [`Doc::entities`] of the entities nested in it, in order.
    pub children: Vec<usize>,
    /// Its properties.
    pub props: Props,
    /// Where it was written.
    pub loc: Loc,
}

impl Entity {
    /// The last value given to `name` (Stage's rule: a later property wins).
    pub fn prop(&self, name: &str) -> Option<&Prop> {
        self.props.get(name)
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
    /// The files read, as named: the main file first, then includes in reading order.
    pub files: Vec<String>,
    /// The entities, the world first.
    pub entities: Vec<Entity>,
    /// Every distinct layer of properties read (each once, however many entities share it).
    pub layers: Vec<Arc<[Prop]>>,
}

impl Doc {
    /// A maze error of `kind` at `loc`, naming its file and line.
    pub fn err(&self, kind: MazeErrorKind, loc: Loc, message: String) -> MazeError {
        let file = self.files.get(loc.file).map(String::as_str).unwrap_or("?");
        MazeError::new(kind, file, Some(loc.line), None, message)
    }

    /// The name of `loc`'s file (`?` for an index out of range).
    pub fn file_of(&self, loc: Loc) -> &str {
        self.files.get(loc.file).map(String::as_str).unwrap_or("?")
    }

    /// Every property read, each once (a macro's once however many instances share it).
    pub fn properties(&self) -> impl Iterator<Item = &Prop> {
        self.layers.iter().flat_map(|layer| layer.iter())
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
    /// 1-based byte column in its line.
    col: usize,
}

/// What a token is, without its text (a syntax error never quotes what it found).
fn describe(tk: &Tk) -> &'static str {
    match tk {
        Tk::Word(_) => "a word",
        Tk::Num(_) => "a number",
        Tk::Str(_) => "a string",
        Tk::Open => "`(`",
        Tk::Close => "`)`",
        Tk::TupleOpen => "`[`",
        Tk::TupleClose => "`]`",
        Tk::Eol => "the end of the line",
    }
}

/// ` `word`` when `word` is one of Stage's own words, else nothing (for syntax errors).
fn vocab(word: &str) -> String {
    if is_vocabulary(word) { format!(" `{word}`") } else { String::new() }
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
    /// Where `path` really is, every `..` and symbolic link resolved (`None` when it does not
    /// exist), for the check that an include stays inside the world's folder. By default the
    /// path with its `.` and `..` resolved by name (files in memory have no links).
    fn canonical(&self, path: &Path) -> Option<PathBuf> {
        Some(lexical(path))
    }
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
    fn canonical(&self, path: &Path) -> Option<PathBuf> {
        std::fs::canonicalize(path).ok()
    }
}

/// `path` with `.` dropped and each `..` cancelling the name before it (by name only).
pub fn lexical(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Why a file named in a world lies outside the world's folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outside {
    /// An absolute path.
    Absolute,
    /// A `..` that climbs out of the folder.
    Climbs,
    /// A symbolic link that leads out of it.
    Link,
}

impl Outside {
    /// What is wrong, after the name.
    pub fn says(self) -> &'static str {
        match self {
            Outside::Absolute => "is an absolute path",
            Outside::Climbs => "climbs out of the world's folder",
            Outside::Link => "leads out of the world's folder through a symbolic link",
        }
    }
}

/// The depth below the world's folder of the directory of a file named `name` by a file
/// whose directory is `depth` levels below it, by name (its `..` counted against the names
/// before them); an absolute `name`, or one whose `..` climb out, is refused.
pub fn confined_depth(name: &Path, depth: usize) -> Result<usize, Outside> {
    let mut d = depth;
    let mut last_is_name = false;
    for c in name.components() {
        last_is_name = false;
        match c {
            Component::Prefix(_) | Component::RootDir => return Err(Outside::Absolute),
            Component::CurDir => {}
            Component::ParentDir => d = d.checked_sub(1).ok_or(Outside::Climbs)?,
            Component::Normal(_) => {
                d += 1;
                last_is_name = true;
            }
        }
    }
    Ok(if last_is_name { d - 1 } else { d })
}

/// The error for a file outside the folder `root`; `named` is the quoted `include "x"` or
/// `bitmap "x"` (the main file's), or what it is ("an `include` (column 3)").
pub fn outside_error(named: &str, why: Outside, root: &Path) -> String {
    format!(
        "{named} {}: a world's includes and bitmaps stay inside its folder ({}); allow files outside it \
         with --allow-outside (Python: allow_outside=True) if you trust the world",
        why.says(),
        root.display()
    )
}

/// The folder a world's files must stay in: `main`'s directory, resolved by `source`.
pub fn world_root<S: Source + ?Sized>(source: &S, main: &Path) -> PathBuf {
    let dir = match main.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    source.canonical(&dir).unwrap_or(dir)
}

struct Lexer<'s, S: Source> {
    source: &'s mut S,
    files: Vec<String>,
    toks: Vec<Tok>,
    /// Identities of the files being read, outermost first (the include-cycle check), each
    /// with its directory's depth below the world's folder.
    stack: Vec<(PathBuf, usize)>,
    /// The world's folder, outside which no include may lie (`None`: allowed).
    root: Option<PathBuf>,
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
        let mut line_start = 0usize;
        let mut i = 0usize;
        let at = |line| Loc { file, line };
        while let Some(&c) = bytes.get(i) {
            let loc = at(line);
            let col = i - line_start + 1;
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
                    self.toks.push(Tok { tk: Tk::Eol, loc, col });
                    line += 1;
                    line_start = i;
                }
                b'(' | b')' | b'[' | b']' => {
                    let tk = match c {
                        b'(' => Tk::Open,
                        b')' => Tk::Close,
                        b'[' => Tk::TupleOpen,
                        _ => Tk::TupleClose,
                    };
                    self.toks.push(Tok { tk, loc, col });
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
                                    format!(
                                        "unterminated string: a `\"` (column {col}) without its closing `\"` on the same line"
                                    ),
                                ));
                            }
                            Some(b'"') => break,
                            Some(_) => j += 1,
                        }
                    }
                    let s = String::from_utf8_lossy(bytes.get(start..j).unwrap_or_default()).into_owned();
                    self.toks.push(Tok { tk: Tk::Str(s), loc, col });
                    i = j + 1;
                }
                c if c.is_ascii_alphabetic() => {
                    let start = i;
                    while bytes.get(i).is_some_and(|&b| b.is_ascii_alphanumeric() || b".-_[]".contains(&b)) {
                        i += 1;
                    }
                    let w = String::from_utf8_lossy(bytes.get(start..i).unwrap_or_default()).into_owned();
                    if w == "include" {
                        i = self.include(bytes, i, loc, col, path)?;
                    } else {
                        self.toks.push(Tok { tk: Tk::Word(w), loc, col });
                    }
                }
                c if b"+-.0123456789".contains(&c) => {
                    let start = i;
                    while bytes.get(i).is_some_and(|b| b"+-.0123456789".contains(b)) {
                        i += 1;
                    }
                    let n = String::from_utf8_lossy(bytes.get(start..i).unwrap_or_default()).into_owned();
                    self.toks.push(Tok { tk: Tk::Num(n), loc, col });
                }
                other => {
                    let shown = if !loc.quotable() {
                        "character".to_string()
                    } else if other.is_ascii_graphic() {
                        format!("`{}`", other as char)
                    } else {
                        format!("byte 0x{other:02x}")
                    };
                    return Err(self.err(
                        MazeErrorKind::Syntax,
                        loc,
                        format!(
                            "syntax error: unexpected {shown} at column {col} (a Stage world has words, numbers, \
                             \"strings\", ( ) and [ ])"
                        ),
                    ));
                }
            }
        }
        // A file ends a line: a tuple or include may not run on into the next file.
        self.toks.push(Tok { tk: Tk::Eol, loc: at(line), col: i - line_start + 1 });
        Ok(())
    }

    /// `include "FILE"`: the file's tokens go in place, read relative to the including
    /// file's directory; the rest of the line is skipped, as Stage does. Returns the offset
    /// after the line.
    fn include(&mut self, bytes: &[u8], mut i: usize, loc: Loc, col: usize, from: &Path) -> Result<usize, MazeError> {
        while bytes.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
            i += 1;
        }
        if bytes.get(i) != Some(&b'"') {
            return Err(self.err(
                MazeErrorKind::Syntax,
                loc,
                format!("`include` (column {col}) must be followed by a \"file name\""),
            ));
        }
        let start = i + 1;
        let mut j = start;
        while bytes.get(j).is_some_and(|&b| b != b'"' && b != b'\n' && b != b'\r') {
            j += 1;
        }
        if bytes.get(j) != Some(&b'"') {
            return Err(self.err(
                MazeErrorKind::Syntax,
                loc,
                format!("unterminated string in `include` (column {col})"),
            ));
        }
        let name = String::from_utf8_lossy(bytes.get(start..j).unwrap_or_default()).into_owned();
        let mut k = j + 1;
        while bytes.get(k).is_some_and(|&b| b != b'\n' && b != b'\r') {
            k += 1;
        }
        // The main file's own text may be quoted; an included file's never is.
        let named =
            if loc.quotable() { format!("`include \"{name}\"`") } else { format!("the `include` at column {col}") };
        let target = from.parent().map(|d| d.join(&name)).unwrap_or_else(|| PathBuf::from(&name));
        let shown = target.display().to_string();
        if self.stack.len() >= MAX_INCLUDE_DEPTH {
            return Err(self.err(
                MazeErrorKind::IncludeCycle,
                loc,
                format!("{named} nests more than {MAX_INCLUDE_DEPTH} files deep"),
            ));
        }
        let outer = self.stack.last().map_or(0, |(_, d)| *d);
        let mut depth = outer;
        let mut real = None;
        if let Some(root) = &self.root {
            let refuse = |why| self.err(MazeErrorKind::OutsideFolder, loc, outside_error(&named, why, root));
            depth = confined_depth(Path::new(&name), outer).map_err(refuse)?;
            real = self.source.canonical(&target);
            if real.as_ref().is_some_and(|r| !r.starts_with(root)) {
                return Err(refuse(Outside::Link));
            }
        }
        let id = self.source.identity(&target);
        if self.stack.iter().any(|(s, _)| *s == id) {
            let what = if loc.quotable() { format!(" ({shown})") } else { String::new() };
            return Err(self.err(
                MazeErrorKind::IncludeCycle,
                loc,
                format!("include cycle: {named} includes a file that is already being read{what}"),
            ));
        }
        // What was checked is what is read.
        let text = self.source.read(real.as_deref().unwrap_or(&target), &shown, self.budget).map_err(|e| {
            self.err(e.kind, loc, format!("{named}: {}", e.to_string().trim_start_matches(&format!("{shown}: "))))
        })?;
        self.budget = self.budget.saturating_sub(text.len() as u64);
        self.stack.push((id, depth));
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
    col: usize,
    /// The macros its instances are made through, once known.
    chain: Option<Names>,
}

struct Parser {
    toks: Vec<Tok>,
    doc: Doc,
    macros: HashMap<String, Macro>,
    steps: usize,
    /// The properties of each body read so far, by its first token: a body inside a macro is
    /// read once and its layer shared by every instance.
    read: HashMap<usize, Arc<[Prop]>>,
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

    /// Counts `n` steps against [`MAX_PARSE_STEPS`]; `i` is the token being read.
    fn charge(&mut self, n: usize, i: usize) -> Result<(), MazeError> {
        self.steps = self.steps.saturating_add(n);
        if self.steps <= MAX_PARSE_STEPS {
            return Ok(());
        }
        let loc = self.tok(i).map_or(Loc { file: 0, line: 1 }, |t| t.loc);
        Err(self.err(
            MazeErrorKind::TooComplex,
            loc,
            format!(
                "the world's macros expand to more than {MAX_PARSE_STEPS} steps of reading (a property, an entity or a \
                 tuple value each, a macro's body counted at every instance)"
            ),
        ))
    }

    /// The first token at or after `i` that is not a line break, each one skipped charged.
    fn skip_eol(&mut self, mut i: usize) -> Result<usize, MazeError> {
        let from = i;
        while matches!(self.tok(i), Some(Tok { tk: Tk::Eol, .. })) {
            i += 1;
        }
        self.charge(i - from, i)?;
        Ok(i)
    }

    /// The properties and children of `ent` from token `i` up to its `)` (or the end of the
    /// tokens for the world itself; `opened` is where its `(` is). Returns the index after
    /// the `)`. A body read before (a macro's, at an earlier instance) keeps its properties:
    /// they are skipped, and charged, and its layer is shared.
    fn body(
        &mut self,
        ent: usize,
        mut i: usize,
        opened: Option<(Loc, usize)>,
        depth: usize,
    ) -> Result<usize, MazeError> {
        let start = i;
        let known = self.read.get(&start).cloned();
        let mut own: Vec<Prop> = Vec::new();
        let end = loop {
            i = self.skip_eol(i)?;
            self.charge(1, i)?;
            let Some(tok) = self.tok(i).cloned() else {
                match opened {
                    None => break i,
                    Some((loc, col)) => {
                        return Err(self.syntax(
                            loc,
                            format!(
                                "missing `)`: the `(` on line {} (column {col}) is never closed (unbalanced brackets)",
                                loc.line
                            ),
                        ));
                    }
                }
            };
            match tok.tk {
                Tk::Close if opened.is_some() => break i + 1,
                Tk::Word(w) if w == "define" => {
                    if opened.is_some() {
                        return Err(self.syntax(
                            tok.loc,
                            format!(
                                "`define` (column {}) inside an entity; macros are defined at the top level",
                                tok.col
                            ),
                        ));
                    }
                    i = self.define(i + 1, tok.loc, tok.col)?;
                }
                Tk::Word(name) => {
                    let j = self.skip_eol(i + 1)?;
                    let next = self.tok(j).cloned();
                    match next.as_ref().map(|t| &t.tk) {
                        Some(Tk::Open) => {
                            if depth >= MAX_NESTING {
                                return Err(self.syntax(
                                    tok.loc,
                                    format!("entities nest more than {MAX_NESTING} deep (column {})", tok.col),
                                ));
                            }
                            let open = next.as_ref().map_or((tok.loc, tok.col), |t| (t.loc, t.col));
                            let child = self.instantiate(&name, ent, tok.loc, tok.col, depth + 1)?;
                            i = self.body(child, j + 1, Some(open), depth + 1)?;
                        }
                        Some(Tk::Num(n)) => {
                            if known.is_none() {
                                let v = self.number(n, tok.loc, next.as_ref().map_or(tok.col, |t| t.col))?;
                                own.push(Prop { name, values: vec![v], tuple: false, loc: tok.loc });
                            }
                            i = j + 1;
                        }
                        Some(Tk::Str(s)) => {
                            if known.is_none() {
                                own.push(Prop { name, values: vec![Val::Str(s.clone())], tuple: false, loc: tok.loc });
                            }
                            i = j + 1;
                        }
                        Some(Tk::TupleOpen) => {
                            let (values, after) = self.tuple(j + 1, &name, tok.loc, known.is_none())?;
                            if known.is_none() {
                                own.push(Prop { name, values, tuple: true, loc: tok.loc });
                            }
                            i = after;
                        }
                        other => {
                            let found = match other {
                                Some(t) => format!("{} at column {}", describe(t), next.as_ref().map_or(0, |n| n.col)),
                                None => "the end of the file".into(),
                            };
                            return Err(self.syntax(
                                tok.loc,
                                format!(
                                    "syntax error: the name{} at column {} must be followed by a value, a [tuple] or \
                                     `(`, found {found}",
                                    vocab(&name),
                                    tok.col
                                ),
                            ));
                        }
                    }
                }
                Tk::Close => {
                    return Err(self
                        .syntax(tok.loc, format!("unbalanced brackets: a `)` (column {}) without its `(`", tok.col)));
                }
                other => {
                    return Err(self.syntax(
                        tok.loc,
                        format!("syntax error: unexpected {} at column {}", describe(&other), tok.col),
                    ));
                }
            }
        };
        let layer = match known {
            Some(layer) => layer,
            None => {
                let layer: Arc<[Prop]> = own.into();
                self.read.insert(start, layer.clone());
                if !layer.is_empty() {
                    self.doc.layers.push(layer.clone());
                }
                layer
            }
        };
        if !layer.is_empty()
            && let Some(e) = self.doc.entities.get_mut(ent)
        {
            e.props.0.push(layer);
        }
        Ok(end)
    }

    fn number(&self, text: &str, loc: Loc, col: usize) -> Result<Val, MazeError> {
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Val::Num(v)),
            _ => {
                let what = if loc.quotable() { format!("`{text}`") } else { "the value".into() };
                Err(self.err(MazeErrorKind::WrongType, loc, format!("{what} at column {col} is not a number")))
            }
        }
    }

    /// A tuple's values from after its `[` to its `]`, on one line as Stage requires, each
    /// charged; the values are kept when `keep`. Returns them and the index after the `]`.
    fn tuple(&mut self, mut i: usize, name: &str, loc: Loc, keep: bool) -> Result<(Vec<Val>, usize), MazeError> {
        let mut values = Vec::new();
        let opened = self.tok(i.saturating_sub(1)).map_or(0, |t| t.col);
        let bad = |rest: String| format!("bad tuple{}: {rest}", vocab(name));
        loop {
            let Some(tok) = self.tok(i).cloned() else {
                return Err(self.syntax(loc, bad(format!("`[` (column {opened}) without its `]`"))));
            };
            self.charge(1, i)?;
            match &tok.tk {
                Tk::Num(n) if keep => values.push(self.number(n, tok.loc, tok.col)?),
                Tk::Str(s) if keep => values.push(Val::Str(s.clone())),
                Tk::Num(_) | Tk::Str(_) => {}
                Tk::TupleClose => return Ok((values, i + 1)),
                Tk::Eol => {
                    return Err(
                        self.syntax(loc, bad(format!("`[` (column {opened}) without its `]` on the same line")))
                    );
                }
                other => {
                    return Err(self.syntax(
                        tok.loc,
                        bad(format!("expected numbers or strings, found {} at column {}", describe(other), tok.col)),
                    ));
                }
            }
            i += 1;
        }
    }

    /// `define NAME PARENT ( ... )` from after `define`: records the macro, checks that its
    /// brackets balance, returns the index after its `)`.
    fn define(&mut self, i: usize, loc: Loc, col: usize) -> Result<usize, MazeError> {
        let mut words = Vec::new();
        let mut j = i;
        loop {
            j = self.skip_eol(j)?;
            match self.tok(j).map(|t| (&t.tk, t.col)) {
                Some((Tk::Word(w), _)) if words.len() < 2 => words.push(w.clone()),
                Some((Tk::Open, _)) => break,
                Some((other, at)) => {
                    let message = if words.len() < 2 {
                        format!(
                            "`define` (column {col}) needs a macro name and a parent: `define NAME PARENT ( ... )`, \
                             found {} at column {at}",
                            describe(other)
                        )
                    } else {
                        format!("extra tokens in macro definition: {} at column {at}", describe(other))
                    };
                    return Err(self.syntax(loc, message));
                }
                None => {
                    return Err(self.syntax(
                        loc,
                        format!("incomplete macro definition (column {col}): `define NAME PARENT ( ... )`"),
                    ));
                }
            }
            j += 1;
        }
        let [name, parent] = <[String; 2]>::try_from(words).map_err(|_| {
            self.syntax(loc, format!("missing name in macro definition (column {col}): `define NAME PARENT ( ... )`"))
        })?;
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
                            "missing `)`: the `define` opened on line {} (column {col}) is never closed (unbalanced \
                             brackets)",
                            loc.line
                        ),
                    ));
                }
            }
            k += 1;
        }
        // Stage keeps the first definition of a name.
        self.macros.entry(name).or_insert(Macro { parent, body, loc, col, chain: None });
        Ok(k)
    }

    /// A new entity written as `name`, child of `parent`: a macro's parent entity with the
    /// macro's body applied, or an entity of a Stage type.
    fn instantiate(
        &mut self,
        name: &str,
        parent: usize,
        loc: Loc,
        col: usize,
        depth: usize,
    ) -> Result<usize, MazeError> {
        let named = |what: &str| if loc.quotable() { format!("{what} `{name}`") } else { format!("a {what}") };
        if depth > MAX_NESTING {
            return Err(self.syntax(
                loc,
                format!("{} (column {col}): macros nest more than {MAX_NESTING} deep (a macro cycle?)", named("macro")),
            ));
        }
        if self.doc.entities.len() >= MAX_ENTITIES {
            return Err(self.err(
                MazeErrorKind::TooComplex,
                loc,
                format!("the world expands to more than {MAX_ENTITIES} entities"),
            ));
        }
        if let Some(m) = self.macros.get(name) {
            let (base, body, mloc, mcol) = (m.parent.clone(), m.body, m.loc, m.col);
            let ent = self.instantiate(&base, parent, loc, col, depth + 1).map_err(|e| {
                if e.kind == MazeErrorKind::UnknownModel && !e.message.starts_with("unknown parent") {
                    let file = self.doc.file_of(mloc).to_string();
                    let which = if mloc.quotable() {
                        format!("unknown parent `{base}` of macro `{name}`")
                    } else {
                        format!("unknown parent of the macro defined at column {mcol}")
                    };
                    MazeError::new(
                        e.kind,
                        &file,
                        Some(mloc.line),
                        None,
                        format!("{which}: not a Stage model type nor a macro defined before it is used"),
                    )
                } else {
                    e
                }
            })?;
            self.body(ent, body, Some((mloc, mcol)), depth + 1)?;
            let known = self.macros.get(name).and_then(|m| m.chain.clone());
            let chain = match known {
                Some(chain) => chain,
                None => {
                    let outer = self.doc.entities.get(ent).map(|e| e.macros.clone()).unwrap_or_default();
                    let chain = Names(std::iter::once(name.to_string()).chain(outer.iter().cloned()).collect());
                    if let Some(m) = self.macros.get_mut(name) {
                        m.chain = Some(chain.clone());
                    }
                    chain
                }
            };
            if let Some(e) = self.doc.entities.get_mut(ent) {
                e.macros = chain;
                e.loc = loc;
            }
            return Ok(ent);
        }
        if !is_known_type(name) {
            return Err(self.err(
                MazeErrorKind::UnknownModel,
                loc,
                format!(
                    "unknown model type or macro{} at column {col} (define it, or include the file that does)",
                    if loc.quotable() { format!(" `{name}`") } else { String::new() }
                ),
            ));
        }
        let id = self.doc.entities.len();
        self.doc.entities.push(Entity {
            kind: name.to_string(),
            macros: Names::default(),
            parent: Some(parent),
            children: Vec::new(),
            props: Props::default(),
            loc,
        });
        if let Some(p) = self.doc.entities.get_mut(parent) {
            p.children.push(id);
        }
        Ok(id)
    }
}

/// Parses a world file and its includes from `source`; `main` is the world's path. An include
/// outside the world's folder is refused.
pub fn parse<S: Source>(source: &mut S, main: &Path, bytes: &[u8]) -> Result<Doc, MazeError> {
    parse_with(source, main, bytes, false)
}

/// [`parse`], reading includes outside the world's folder too when `allow_outside`.
pub fn parse_with<S: Source>(source: &mut S, main: &Path, bytes: &[u8], allow_outside: bool) -> Result<Doc, MazeError> {
    let root = (!allow_outside).then(|| world_root(source, main));
    let mut lexer = Lexer {
        source,
        files: Vec::new(),
        toks: Vec::new(),
        stack: Vec::new(),
        root,
        budget: MAX_MAZE_BYTES.saturating_sub(bytes.len() as u64),
    };
    let id = lexer.source.identity(main);
    lexer.stack.push((id, 0));
    lexer.file(main, bytes)?;
    let files = lexer.files;
    let mut p = Parser {
        toks: lexer.toks,
        doc: Doc {
            files,
            entities: vec![Entity {
                kind: "world".into(),
                macros: Names::default(),
                parent: None,
                children: Vec::new(),
                props: Props::default(),
                loc: Loc { file: 0, line: 1 },
            }],
            layers: Vec::new(),
        },
        macros: HashMap::new(),
        steps: 0,
        read: HashMap::new(),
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

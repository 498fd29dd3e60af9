//! Stage worlds and bitmap floorplans in: a `.world` file (Stage 2.x or 3-4) or a PNG becomes
//! the project's own maze ([`MazeFile`]), which validates as any maze file does and writes
//! out as one ([`Imported::to_toml`]).
//!
//! What is mapped (`docs/stage.md`):
//! - every model the range sensors see (a `model`, and macros of it such as `floorplan` and
//!   `map`): its blocks (`block` entities, Stage 2.x `polygons`), its `bitmap`, or else its
//!   default body (a box of its `size`), scaled as Stage scales them (the bounding box of all
//!   the model's blocks fills its `size`), moved by its `origin` and its pose (children
//!   relative to their parent), plus `boundary 1`'s strips. Bitmap pixels become boxes, one
//!   per merged rectangle of wall pixels, with exact pixel edges;
//! - the first robot (`position` model): its pose is the start, unless its footprint is on
//!   the geometry or outside it: then the world has no start pose ([`Imported::no_start`], a
//!   warning) and needs one given ([`Imported::set_start`]);
//! - nothing else: other robots, sensors outside a robot, lights, models transparent to
//!   range sensors are listed in [`Imported::warnings`].
//!
//! The world frame is Stage's (origin where Stage has it, usually the map centre).
//!
//! The files a world reads stay inside its folder: an `include` (relative to the including
//! file, as in Stage) and a `bitmap` (relative to the main world file, as in Stage) that is
//! absolute, climbs out with `..` or leads out through a symbolic link is refused by name
//! unless [`ImportOptions::allow_outside`]. Errors quote only the main file's text
//! ([`syntax`]'s rule): a name or value from an included file is pointed at, never shown.
//!
//! What an import costs follows what its text costs: macros are shared and charged at every
//! instance ([`syntax::MAX_PARSE_STEPS`]), each bitmap file is read and decoded once however
//! many models use it (all of them together within [`bitmap::MAX_BITMAP_PIXELS`] and
//! [`MAX_BITMAP_BYTES`]), cutting concave polygons within [`MAX_POLYGON_WORK`], and the
//! solids within [`MAX_IMPORTED_SOLIDS`], checked before each model's are made.

pub mod bitmap;
pub mod polygon;
pub mod syntax;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use bitmap::{Bitmap, MAX_BITMAP_BYTES, MAX_BITMAP_PIXELS, PixelRect};
use syntax::{DEVICES, Disk, Doc, Entity, Loc, Outside, Prop, Source, Val};

use idio_core::error::Shown;

use super::format::{BoundsSpec, BoxSpec, FORMAT_NAME, FORMAT_VERSION, MazeFile, PolygonSpec, StartSpec};
use super::limits::{MAX_COORDINATE, MAX_MAZE_BYTES, MAX_SOLIDS, MIN_SIZE};
use super::parts::Maze;
use crate::error::{MazeError, MazeErrorKind};
use crate::geom::{SolidShape, normalize_angle};
use crate::world::World;

/// The most solids an import may produce (boxes and polygon pieces): a maze's limit.
pub const MAX_IMPORTED_SOLIDS: usize = MAX_SOLIDS;
/// The most point tests cutting an import's concave polygons may take (a polygon of `n`
/// points takes about `n^2`, at worst `n^3`): a second or so.
pub const MAX_POLYGON_WORK: u64 = 200_000_000;

/// How an import may read files.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ImportOptions {
    /// Read includes and bitmaps outside the world's folder too (absolute paths, `..` out of
    /// it, symbolic links out of it). Off by default: a world is read from its folder only.
    pub allow_outside: bool,
}

/// Thickness of the strips `boundary 1` adds, metres (Stage's `epsilon`).
pub const BOUNDARY_STRIP: f64 = 0.01;
/// A model's size when it gives none: Stage 3-4's default, metres.
pub const DEFAULT_SIZE_STAGE4: f64 = 0.4;
/// A model's size when it gives none: Stage 2.x's default, metres.
pub const DEFAULT_SIZE_STAGE2: f64 = 1.0;

/// Which Stage a world is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// `pose [x y a]`, `size [x y]`, `polygons`: the paper's Stage 2.0.
    Stage2,
    /// `pose [x y z a]`, `size [x y z]`, `floorplan`, `block`.
    Stage34,
}

impl Dialect {
    /// The dialect's name for people: `Stage 2.x` or `Stage 3-4`.
    pub fn label(self) -> &'static str {
        match self {
            Dialect::Stage2 => "Stage 2.x",
            Dialect::Stage34 => "Stage 3-4",
        }
    }
}

/// Where a range of a table's entries came from, for errors found when the maze validates.
#[derive(Debug, Clone)]
struct Origin {
    table: &'static str,
    range: std::ops::Range<usize>,
    file: String,
    line: usize,
    what: String,
}

/// An imported world: the maze file it is, and what could not be mapped.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The maze file the world maps to.
    pub file: MazeFile,
    /// One line per model that was not imported (or a start placed by the importer).
    pub warnings: Vec<String>,
    /// The world (or PNG) it came from, as given.
    pub source: String,
    /// The Stage dialect the world was read as (`None` for a PNG floorplan).
    pub dialect: Option<Dialect>,
    origins: Vec<Origin>,
    /// Why the world has no start pose (its robot's pose overlaps the geometry or lies
    /// outside it): the maze then needs a start given ([`Imported::to_maze_with`]).
    pub no_start: Option<NoStart>,
    /// The start is one given ([`Imported::set_start`]), not the robot's.
    start_given: bool,
}

/// A world without a start pose: where its robot is and why its pose is not one.
#[derive(Debug, Clone)]
pub struct NoStart {
    /// The world file that places the robot (the world or one of its includes).
    pub file: String,
    /// The line of the robot's model in that file.
    pub line: usize,
    /// What the pose overlaps, or where it lies outside, in the warning's words.
    pub why: String,
    /// `StartOverlaps` or `StartOutside`, as the validation would say of the pose.
    pub kind: MazeErrorKind,
}

impl NoStart {
    fn error(&self) -> MazeError {
        MazeError::new(
            self.kind,
            &self.file,
            Some(self.line),
            Some("start".into()),
            format!(
                "the world has no start pose ({}): pass --start X Y HEADING (Python: start=(x, y, heading))",
                self.why
            ),
        )
    }
}

impl Imported {
    /// Validates the maze, as [`Maze::load`] would a maze file; an error names the world's
    /// file and the line of the model it comes from.
    pub fn to_maze(&self) -> Result<Maze, MazeError> {
        self.to_maze_with(None)
    }

    /// [`Imported::to_maze`] started at `start` (x, y, heading in radians) when given,
    /// validated as a maze file's start is; a world without a start pose of its own
    /// ([`Imported::no_start`]) needs one.
    pub fn to_maze_with(&self, start: Option<[f64; 3]>) -> Result<Maze, MazeError> {
        if let Some(start) = start {
            let mut started = self.clone();
            started.set_start(start);
            return started.to_maze();
        }
        self.reach().map_err(|e| self.remap(e, false))?;
        if let Some(no_start) = &self.no_start {
            return Err(no_start.error());
        }
        Maze::from_spec(self.file.clone(), &self.source).map_err(|e| self.remap(e, self.start_given))
    }

    /// Makes `start` (x, y, heading in radians) the start pose instead of the robot's (or of
    /// none), for [`Imported::to_maze`] to validate and [`Imported::to_toml`] to write.
    pub fn set_start(&mut self, start: [f64; 3]) {
        self.file.start = StartSpec { x: start[0], y: start[1], heading: start[2] };
        self.no_start = None;
        self.start_given = true;
        self.origins.retain(|o| o.table != "start");
    }

    /// Every solid within the f32 range ([`MAX_COORDINATE`]), checked before the bounds the
    /// validation looks at first: a model moved far from the origin is named as such (its
    /// bounds, made of solids whose sizes vanish next to their coordinates, may have none).
    fn reach(&self) -> Result<(), MazeError> {
        let spec = &self.file;
        for (i, shape) in shapes(&spec.boxes, &spec.polygons).enumerate() {
            // The validation's own test: the shape's bounding box within the range.
            let (lo, hi) = shape.bounding_box();
            if [lo[0], lo[1], hi[0], hi[1]].iter().all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE) {
                continue;
            }
            let nb = spec.boxes.len();
            let field = if i < nb { format!("boxes[{i}]") } else { format!("polygons[{}]", i - nb) };
            let at = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
            return Err(MazeError::new(
                MazeErrorKind::OutOfRange,
                &self.source,
                None,
                Some(field),
                super::validate::out_of_range(&format!("a solid at ({}, {})", Shown(at[0]), Shown(at[1]))),
            ));
        }
        Ok(())
    }

    /// The error of the imported maze at the world's line it comes from; `given_start`: the
    /// start is the one given, not the robot's.
    fn remap(&self, mut e: MazeError, given_start: bool) -> MazeError {
        e.line = None;
        let field = e.field.clone().unwrap_or_default();
        if given_start && (field == "start" || field.starts_with("start.")) {
            e.file = self.source.clone();
            e.message = format!("{} (the start given)", e.message);
            return e;
        }
        let found = self.origins.iter().find(|o| {
            o.range.clone().any(|i| {
                let prefix = if o.table == "start" { "start".to_string() } else { format!("{}[{i}]", o.table) };
                field == prefix || field.starts_with(&format!("{prefix}.")) || field.starts_with(&format!("{prefix}["))
            })
        });
        if let Some(o) = found {
            e.file = o.file.clone();
            e.line = Some(o.line);
            e.message = format!("{} (in the imported maze; from {})", e.message, o.what);
        } else {
            e.file = self.source.clone();
            e.message = format!("{} (in the imported maze)", e.message);
        }
        e
    }

    /// The maze as a maze file of the project's format (it reloads to the same maze): a
    /// comment naming the source and the warnings, then the TOML.
    pub fn to_toml(&self) -> String {
        let mut text = format!("# Imported from {} by idiorust", comment(&self.source));
        if let Some(d) = self.dialect {
            text.push_str(&format!(" ({} world)", d.label()));
        }
        text.push_str(
            ".\n# The world frame is the source's. To run a course, add doors as [[doors]] tables\n\
             # (a gap in the walls, its marker, in course order): see docs/stage.md.\n",
        );
        for w in &self.warnings {
            text.push_str(&format!("# warning: {}\n", comment(w)));
        }
        if self.start_given {
            text.push_str("# The start is the one given on import, not the world's robot's.\n");
        }
        if self.no_start.is_some() {
            text.push_str(
                "# The world has no start pose: the [start] below is its robot's, which cannot be used;\n\
                 # set it (or pass --start X Y HEADING) before running.\n",
            );
        }
        // `toml::to_string` of the format's own structs cannot fail (no maps with non-string
        // keys, no unsupported values); an empty body would fail to load and be reported.
        text.push_str(&toml::to_string(&self.file).unwrap_or_default());
        text
    }
}

/// Text for one line of a TOML comment: as it is when it has no control character (a line
/// break in a file's name would end the comment and write the rest as TOML), else quoted and
/// escaped as a one-line TOML string.
fn comment(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Imports a Stage world file (and its includes, and its bitmaps, all inside its folder).
pub fn import_world(path: impl AsRef<Path>) -> Result<Imported, MazeError> {
    import_world_with(path, ImportOptions::default())
}

/// [`import_world`] with `options` (files outside the world's folder).
pub fn import_world_with(path: impl AsRef<Path>, options: ImportOptions) -> Result<Imported, MazeError> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let bytes = syntax::read_text(path, &shown, MAX_MAZE_BYTES)?;
    import_world_from_with(&mut Disk, path, &bytes, options)
}

/// Imports a world whose text is `bytes`, reading includes from `source` and bitmaps from
/// the disk, all inside the world's folder.
pub fn import_world_from<S: Source>(source: &mut S, path: &Path, bytes: &[u8]) -> Result<Imported, MazeError> {
    import_world_from_with(source, path, bytes, ImportOptions::default())
}

/// [`import_world_from`] with `options`.
pub fn import_world_from_with<S: Source>(
    source: &mut S,
    path: &Path,
    bytes: &[u8],
    options: ImportOptions,
) -> Result<Imported, MazeError> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(MazeError::new(
            MazeErrorKind::Empty,
            &path.display().to_string(),
            None,
            None,
            "empty file, not a Stage world".into(),
        ));
    }
    let doc = syntax::parse_with(source, path, bytes, options.allow_outside)?;
    let root = (!options.allow_outside).then(|| syntax::world_root(&Disk, path));
    let mut b = Builder::new(&doc, path, root)?;
    b.walk(0, Pose::ZERO)?;
    b.finish(&doc, path)
}

/// Imports a PNG floorplan directly: `scale` metres per pixel, `origin` the world position of
/// the image's bottom-left corner. Walls by Stage's pixel rule, the image's edge closed by
/// `boundary 1` strips, the start at the free point farthest from any wall.
pub fn import_png(path: impl AsRef<Path>, scale: f64, origin: [f64; 2]) -> Result<Imported, MazeError> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let bad = |m: String| MazeError::new(MazeErrorKind::WrongType, &shown, None, None, m);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(bad(format!("the scale must be a positive number of metres per pixel, found {scale}")));
    }
    if !origin.iter().all(|v| v.is_finite()) {
        return Err(bad(format!("the origin must be finite, found {origin:?}")));
    }
    // The f32 rule of the maze format: a pixel must be a size the physics resolves, and the
    // image must lie where it resolves one (else its walls would round away to nothing).
    if scale < MIN_SIZE {
        return Err(MazeError::new(
            MazeErrorKind::NonPositive,
            &shown,
            None,
            None,
            format!("a scale of {} m a pixel is below {MIN_SIZE} m, the resolution of the f32 physics", Shown(scale)),
        ));
    }
    let far = |v: f64| v.abs() > MAX_COORDINATE;
    if far(origin[0]) || far(origin[1]) {
        return Err(MazeError::new(
            MazeErrorKind::OutOfRange,
            &shown,
            None,
            None,
            super::validate::out_of_range(&format!("the origin ({}, {})", Shown(origin[0]), Shown(origin[1]))),
        ));
    }
    let bytes =
        read_bitmap_file(path, &shown).map_err(|m| MazeError::new(MazeErrorKind::BadBitmap, &shown, None, None, m))?;
    let bm = Bitmap::from_png(&bytes).map_err(|m| bitmap_error(&shown, None, &m))?;
    let (w, h) = (bm.width as f64 * scale, bm.height as f64 * scale);
    let corner = [origin[0] + w, origin[1] + h];
    if far(corner[0]) || far(corner[1]) {
        return Err(MazeError::new(
            MazeErrorKind::OutOfRange,
            &shown,
            None,
            None,
            super::validate::out_of_range(&format!(
                "the image's far corner ({}, {}) ({} x {} px at {} m from ({}, {}))",
                Shown(corner[0]),
                Shown(corner[1]),
                bm.width,
                bm.height,
                Shown(scale),
                Shown(origin[0]),
                Shown(origin[1])
            )),
        ));
    }
    let rects = bm.rects();
    check_count(rects.len(), &shown, None)?;
    let mut boxes: Vec<BoxSpec> = rects
        .iter()
        .map(|r| {
            let x0 = origin[0] + r.x0 as f64 * scale;
            let x1 = origin[0] + r.x1 as f64 * scale;
            let y0 = origin[1] + (bm.height - r.y1) as f64 * scale;
            let y1 = origin[1] + (bm.height - r.y0) as f64 * scale;
            BoxSpec { centre: [(x0 + x1) / 2.0, (y0 + y1) / 2.0], size: [x1 - x0, y1 - y0], heading: 0.0 }
        })
        .collect();
    let centre = [origin[0] + w / 2.0, origin[1] + h / 2.0];
    for [x0, y0, x1, y1] in boundary_strips(w, h, true) {
        boxes.push(BoxSpec {
            centre: [centre[0] + (x0 + x1) / 2.0, centre[1] + (y0 + y1) / 2.0],
            size: [x1 - x0, y1 - y0],
            heading: 0.0,
        });
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut file = maze_file(
        name,
        format!("imported from the PNG floorplan {shown} ({} x {} px at {scale} m a pixel)", bm.width, bm.height),
        boxes,
        Vec::new(),
    )?;
    let origins = vec![Origin {
        table: "boxes",
        range: 0..file.boxes.len(),
        file: shown.clone(),
        line: 1,
        what: format!("the bitmap {shown}"),
    }];
    let mut warnings = Vec::new();
    auto_start(&mut file, &mut warnings, "a PNG floorplan has no robot");
    Ok(Imported { file, warnings, source: shown, dialect: None, origins, no_start: None, start_given: false })
}

fn read_bitmap_file(path: &Path, shown: &str) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read the bitmap {shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("the bitmap {shown} is not a regular file"));
    }
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read the bitmap {shown}: {e}"))?;
    let mut bytes = Vec::new();
    file.take(MAX_BITMAP_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read the bitmap {shown}: {e}"))?;
    if bytes.len() as u64 > MAX_BITMAP_BYTES {
        return Err(format!("the bitmap {shown} is larger than {MAX_BITMAP_BYTES} bytes"));
    }
    Ok(bytes)
}

fn bitmap_error(file: &str, line: Option<usize>, message: &str) -> MazeError {
    let kind = if message.contains("more than the") { MazeErrorKind::TooLarge } else { MazeErrorKind::BadBitmap };
    MazeError::new(kind, file, line, None, message.to_string())
}

fn check_count(n: usize, file: &str, line: Option<usize>) -> Result<(), MazeError> {
    if n > MAX_IMPORTED_SOLIDS {
        return Err(MazeError::new(
            MazeErrorKind::TooComplex,
            file,
            line,
            None,
            format!("the world makes {n} solids, more than the {MAX_IMPORTED_SOLIDS} an import may have"),
        ));
    }
    Ok(())
}

/// The four `boundary 1` strips of a `w` x `h` model centred on its origin, as
/// `[x0, y0, x1, y1]`: Stage 3-4 puts them just inside the model's edge, Stage 2.x draws the
/// edge itself, so there they lie just outside it (the inner faces on the edge).
fn boundary_strips(w: f64, h: f64, inside: bool) -> [[f64; 4]; 4] {
    let (hx, hy, e) = (w / 2.0, h / 2.0, BOUNDARY_STRIP);
    if inside {
        [[-hx, -hy, -hx + e, hy], [-hx, -hy, hx, -hy + e], [-hx, hy - e, hx, hy], [hx - e, -hy, hx, hy]]
    } else {
        [
            [-hx - e, -hy - e, -hx, hy + e],
            [-hx - e, -hy - e, hx + e, -hy],
            [-hx - e, hy, hx + e, hy + e],
            [hx, -hy - e, hx + e, hy + e],
        ]
    }
}

fn maze_file(
    name: String,
    description: String,
    boxes: Vec<BoxSpec>,
    polygons: Vec<PolygonSpec>,
) -> Result<MazeFile, MazeError> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for s in shapes(&boxes, &polygons) {
        let (a, b) = s.bounding_box();
        lo = [lo[0].min(a[0]), lo[1].min(a[1])];
        hi = [hi[0].max(b[0]), hi[1].max(b[1])];
    }
    // Solids whose bounds have no area (moved so far that their sizes round away) are left to
    // the f32 check of `Imported::to_maze`, which names them.
    if boxes.is_empty() && polygons.is_empty() {
        return Err(MazeError::new(
            MazeErrorKind::MissingField,
            &name,
            None,
            None,
            "the world has no walls or obstacles to import".into(),
        ));
    }
    Ok(MazeFile {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        name: Some(name),
        description: Some(description),
        bounds: BoundsSpec { min: lo, max: hi },
        start: StartSpec { x: (lo[0] + hi[0]) / 2.0, y: (lo[1] + hi[1]) / 2.0, heading: 0.0 },
        walls: Vec::new(),
        boxes,
        polygons,
        discs: Vec::new(),
        doors: Vec::new(),
    })
}

fn shapes<'a>(boxes: &'a [BoxSpec], polygons: &'a [PolygonSpec]) -> impl Iterator<Item = SolidShape> + 'a {
    boxes
        .iter()
        .map(|b| SolidShape::Rect { centre: b.centre, half: [b.size[0] / 2.0, b.size[1] / 2.0], heading: b.heading })
        .chain(polygons.iter().map(|p| SolidShape::Polygon { points: p.points.clone() }))
}

/// Whether the file's solids are numbers the f32 physics holds (the validation that follows
/// refuses the others by name; nothing of that kind may reach a world built before it).
fn sane(file: &MazeFile) -> bool {
    let fits = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE;
    file.boxes.iter().all(|b| b.centre.iter().chain(&b.size).all(|&v| fits(v)) && fits(b.heading))
        && file.polygons.iter().all(|p| p.points.iter().flatten().all(|&v| fits(v)))
        && file.bounds.min.iter().chain(&file.bounds.max).all(|&v| fits(v))
}

/// Why the robot's pose cannot be the start, by the validation's own rules: outside the
/// bounds of the imported solids, or its footprint within 1 mm of one (named with the
/// model it comes from). `None` when it can (or when the solids, or a pose that is not
/// finite, are left to the validation's range checks, which name them).
fn start_problem(file: &MazeFile, origins: &[Origin]) -> Option<(MazeErrorKind, String)> {
    let (s, lo, hi) = (&file.start, file.bounds.min, file.bounds.max);
    if !sane(file) || ![s.x, s.y, s.heading].iter().all(|v| v.is_finite()) {
        return None;
    }
    if !(s.x > lo[0] && s.x < hi[0] && s.y > lo[1] && s.y < hi[1]) {
        return Some((MazeErrorKind::StartOutside, "lies outside the imported geometry's bounds".into()));
    }
    let solids: Vec<SolidShape> = shapes(&file.boxes, &file.polygons).collect();
    let world = World::build(&solids, &[])?;
    let pose = crate::geom::RobotPose::new(s.x, s.y, s.heading);
    if world.footprint_clear(&pose) {
        return None;
    }
    let named = world.nearest_solid([s.x, s.y], crate::robot::CIRCUMSCRIBED_RADIUS + 0.01).map(|(i, _)| {
        let nb = file.boxes.len();
        let (table, k) = if i < nb { ("boxes", i) } else { ("polygons", i - nb) };
        let from = origins
            .iter()
            .find(|o| o.table == table && o.range.contains(&k))
            .map(|o| format!(", from {}", o.what))
            .unwrap_or_default();
        format!(" ({table}[{k}]{from})")
    });
    Some((
        MazeErrorKind::StartOverlaps,
        format!("puts the robot's footprint on the geometry{}", named.unwrap_or_default()),
    ))
}

/// Puts the start at the free point farthest from any solid (on a grid of at most about
/// 250,000 points over the bounds), heading 0, and says so.
fn auto_start(file: &mut MazeFile, warnings: &mut Vec<String>, why: &str) {
    if !sane(file) {
        return;
    }
    let solids: Vec<SolidShape> = shapes(&file.boxes, &file.polygons).collect();
    let Some(world) = World::build(&solids, &[]) else { return };
    let (lo, hi) = (file.bounds.min, file.bounds.max);
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    let cell = (area / 250_000.0).sqrt().max(0.05);
    let (nx, ny) = (((hi[0] - lo[0]) / cell) as usize, ((hi[1] - lo[1]) / cell) as usize);
    let mut best: Option<([f64; 2], f64)> = None;
    for j in 0..ny {
        for i in 0..nx {
            let p = [lo[0] + (i as f64 + 0.5) * cell, lo[1] + (j as f64 + 0.5) * cell];
            let d = world.distance_to_solids(p, 5.0).unwrap_or(5.0);
            if best.is_none_or(|(_, b)| d > b) {
                best = Some((p, d));
            }
        }
    }
    if let Some((p, d)) = best {
        file.start = StartSpec { x: round_mm(p[0]), y: round_mm(p[1]), heading: 0.0 };
        warnings.push(format!(
            "{why}: the start is placed at ({:.3}, {:.3}), heading 0, the free point farthest from any wall \
             ({d:.2} m); edit [start] in the exported maze to move it",
            file.start.x, file.start.y
        ));
    }
}

fn round_mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// A 2D pose: x, y, heading (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    x: f64,
    y: f64,
    a: f64,
}

impl Pose {
    const ZERO: Pose = Pose { x: 0.0, y: 0.0, a: 0.0 };

    /// `local` expressed in this pose's frame, in the outer frame (Stage's `pose + local`).
    fn then(self, local: Pose) -> Pose {
        Pose {
            x: self.x + self.a.cos() * local.x - self.a.sin() * local.y,
            y: self.y + self.a.sin() * local.x + self.a.cos() * local.y,
            a: self.a + local.a,
        }
    }

    fn apply(self, p: [f64; 2]) -> [f64; 2] {
        if self.a == 0.0 {
            return [self.x + p[0], self.y + p[1]];
        }
        let (s, c) = self.a.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }
}

/// One shape of a model before Stage's scaling, in its block coordinates.
enum Raw {
    Rect([f64; 4]),
    Poly(Vec<[f64; 2]>),
}

/// A bitmap file as the import uses it: its wall rectangles.
struct Decoded {
    rects: Vec<PixelRect>,
}

struct Builder<'d> {
    doc: &'d Doc,
    unit_length: f64,
    unit_angle: f64,
    dialect: Dialect,
    boxes: Vec<BoxSpec>,
    polygons: Vec<PolygonSpec>,
    origins: Vec<Origin>,
    start: Option<(Pose, Loc, String)>,
    warnings: Vec<String>,
    /// The folder bitmaps must lie in (`None`: anywhere).
    root: Option<PathBuf>,
    /// Each bitmap file read, by where it really is: read and decoded once.
    bitmaps: HashMap<PathBuf, Rc<Decoded>>,
    /// Pixels and bytes of the bitmaps read so far.
    bitmap_pixels: u64,
    bitmap_bytes: u64,
    /// Point tests spent cutting concave polygons.
    polygon_work: u64,
}

impl<'d> Builder<'d> {
    fn new(doc: &'d Doc, path: &Path, root: Option<PathBuf>) -> Result<Builder<'d>, MazeError> {
        let world = doc.entities.first();
        let unit = |name: &str, choices: &[(&str, f64)], default: f64| -> Result<f64, MazeError> {
            let Some(p) = world.and_then(|w| w.prop(name)) else { return Ok(default) };
            let text = match p.values.as_slice() {
                [Val::Str(s)] => s.as_str(),
                _ => "",
            };
            choices.iter().find(|(n, _)| *n == text).map(|(_, v)| *v).ok_or_else(|| {
                let names: Vec<String> = choices.iter().map(|(n, _)| format!("\"{n}\"")).collect();
                doc.err(MazeErrorKind::WrongType, p.loc, format!("`{name}` must be one of {}", names.join(", ")))
            })
        };
        let unit_length = unit("unit_length", &[("m", 1.0), ("cm", 0.01), ("mm", 0.001)], 1.0)?;
        let unit_angle = unit(
            "unit_angle",
            &[("degrees", std::f64::consts::PI / 180.0), ("radians", 1.0)],
            std::f64::consts::PI / 180.0,
        )?;
        // Each property once, however many entities share it.
        let stage2 = doc.properties().any(|p| (p.name == "pose" && p.values.len() == 3) || p.name == "polygons");
        let _ = path;
        Ok(Builder {
            doc,
            unit_length,
            unit_angle,
            dialect: if stage2 { Dialect::Stage2 } else { Dialect::Stage34 },
            boxes: Vec::new(),
            polygons: Vec::new(),
            origins: Vec::new(),
            start: None,
            warnings: Vec::new(),
            root,
            bitmaps: HashMap::new(),
            bitmap_pixels: 0,
            bitmap_bytes: 0,
            polygon_work: 0,
        })
    }

    fn entity(&self, i: usize) -> Option<&'d Entity> {
        self.doc.entities.get(i)
    }

    fn where_(&self, e: &Entity) -> String {
        format!("{}:{}", self.doc.file_of(e.loc), e.loc.line)
    }

    /// How a model is named in warnings and errors: its macro, its type and its `name`, each
    /// only when written in the main file (Stage's types are shown from any file).
    fn label(&self, e: &Entity) -> String {
        let name = match e.prop("name").filter(|p| p.loc.quotable()).map(|p| p.values.as_slice()) {
            Some([Val::Str(s)]) => format!(" \"{s}\""),
            _ => String::new(),
        };
        if e.written_as() == e.kind || !e.loc.quotable() {
            format!("{}{name}", e.kind)
        } else {
            format!("{} ({}){name}", e.written_as(), e.kind)
        }
    }

    fn warn(&mut self, e: &Entity, why: &str) {
        let w = format!("{}: {} not imported: {why}", self.where_(e), self.label(e));
        self.warnings.push(w);
    }

    fn numbers(&self, e: &Entity, name: &str, counts: &[usize], form: &str) -> Result<Option<Vec<f64>>, MazeError> {
        self.numbers_of(e.prop(name), name, counts, form)
    }

    /// The numbers of the property `p` called `name`, of one of the lengths `counts`.
    fn numbers_of(
        &self,
        p: Option<&Prop>,
        name: &str,
        counts: &[usize],
        form: &str,
    ) -> Result<Option<Vec<f64>>, MazeError> {
        let Some(p) = p else { return Ok(None) };
        let nums: Option<Vec<f64>> =
            p.values.iter().map(|v| if let Val::Num(n) = v { Some(*n) } else { None }).collect();
        match nums {
            Some(v) if counts.contains(&v.len()) => Ok(Some(v)),
            _ => Err(self.doc.err(MazeErrorKind::WrongType, p.loc, format!("bad tuple `{name}`: expected {form}"))),
        }
    }

    /// `pose` or `origin`: [x y z a] (Stage 3-4), [x y a] (Stage 2.x), or fewer values.
    fn pose(&self, e: &Entity, name: &str) -> Result<Pose, MazeError> {
        let Some(v) = self.numbers(e, name, &[1, 2, 3, 4], "[x y z a] (Stage 3-4) or [x y a] (Stage 2.x)")? else {
            return Ok(Pose::ZERO);
        };
        let get = |i: usize| v.get(i).copied().unwrap_or(0.0);
        let a = match v.len() {
            4 => get(3),
            3 => get(2),
            _ => 0.0,
        };
        Ok(Pose { x: get(0) * self.unit_length, y: get(1) * self.unit_length, a: a * self.unit_angle })
    }

    fn size(&self, e: &Entity) -> Result<[f64; 2], MazeError> {
        let default = match self.dialect {
            Dialect::Stage2 => DEFAULT_SIZE_STAGE2,
            Dialect::Stage34 => DEFAULT_SIZE_STAGE4,
        };
        let Some(v) = self.numbers(e, "size", &[2, 3], "[x y z] (Stage 3-4) or [x y] (Stage 2.x)")? else {
            return Ok([default, default]);
        };
        let s =
            [v.first().copied().unwrap_or(0.0) * self.unit_length, v.get(1).copied().unwrap_or(0.0) * self.unit_length];
        if !(s[0] > 0.0 && s[1] > 0.0) {
            let loc = e.prop("size").map_or(e.loc, |p| p.loc);
            let found = if loc.quotable() { format!(", found [{} {}]", s[0], s[1]) } else { String::new() };
            return Err(self.doc.err(MazeErrorKind::NonPositive, loc, format!("`size` must be positive{found}")));
        }
        Ok(s)
    }

    fn int(&self, e: &Entity, name: &str) -> Result<Option<f64>, MazeError> {
        Ok(self.numbers(e, name, &[1], "a number")?.and_then(|v| v.first().copied()))
    }

    /// Walks the children of entity `i`, whose global pose is `at`.
    fn walk(&mut self, i: usize, at: Pose) -> Result<(), MazeError> {
        let Some(parent) = self.entity(i) else { return Ok(()) };
        for &c in &parent.children {
            let Some(e) = self.entity(c) else { continue };
            match e.kind.as_str() {
                "window" | "gui" | "block" => {}
                "position" => {
                    let pose = at.then(self.pose(e, "pose")?);
                    if self.start.is_none() {
                        self.start = Some((pose, e.loc, self.label(e)));
                    } else {
                        self.warn(e, "a second robot; idiorust runs one robot (the first in the file)");
                    }
                }
                "model" => {
                    let pose = at.then(self.pose(e, "pose")?);
                    let ranger = self.int(e, "ranger_return")?;
                    let laser = self.int(e, "laser_return")?;
                    if ranger.is_some_and(|r| r < 0.0) || laser.is_some_and(|l| l == 0.0) {
                        self.warn(e, "transparent to range sensors (ranger_return < 0 or laser_return 0)");
                    } else {
                        self.model(e, pose)?;
                    }
                    self.walk(c, pose)?;
                }
                kind if DEVICES.contains(&kind) => {
                    self.warn(e, "a device outside a robot; idiorust maps walls, obstacles and the robot's start")
                }
                _ => self.warn(e, "not a model idiorust maps"),
            }
        }
        Ok(())
    }

    /// One model's solids.
    fn model(&mut self, e: &Entity, pose: Pose) -> Result<(), MazeError> {
        let size = self.size(e)?;
        let origin = self.pose(e, "origin")?;
        let mut raw: Vec<Raw> = Vec::new();
        if let Some(p) = e.prop("bitmap") {
            let Some(Val::Str(name)) = p.values.first() else {
                return Err(self.doc.err(MazeErrorKind::WrongType, p.loc, "`bitmap` must be a \"file name\"".into()));
            };
            let decoded = self.bitmap(p, name)?;
            let rects = &decoded.rects;
            check_count(
                rects.len() + self.boxes.len() + self.polygons.len(),
                self.doc.file_of(p.loc),
                Some(p.loc.line),
            )?;
            raw.extend(rects.iter().map(|&PixelRect { x0, y0, x1, y1 }| {
                // Row 0 is the top: y grows downwards in the image.
                Raw::Rect([x0 as f64, -(y1 as f64), x1 as f64, -(y0 as f64)])
            }));
            if rects.is_empty() {
                let named = if p.loc.quotable() { format!(" \"{name}\"") } else { String::new() };
                let w = format!(
                    "{}: {}: its bitmap{named} has no wall pixels (every first sample above 127)",
                    self.where_(e),
                    self.label(e)
                );
                self.warnings.push(w);
            }
        }
        for &c in &e.children {
            let Some(b) = self.entity(c) else { continue };
            if b.kind == "block" {
                raw.push(Raw::Poly(self.points(b, &b.props.latest(), "points", |k| format!("point[{k}]"))?));
            }
        }
        if let Some(n) = self.int(e, "polygons")? {
            let n = self.count(e, "polygons", n)?;
            let props = e.props.latest();
            for l in 0..n {
                raw.push(Raw::Poly(
                    self.points(e, &props, &format!("polygon[{l}].points"), |k| format!("polygon[{l}].point[{k}]"))?,
                ));
            }
        }
        // A bitmap, blocks or Stage 3-4's `noblocks 1` replace the default body.
        let has_bitmap = e.prop("bitmap").is_some();
        let noblocks = self.int(e, "noblocks")?.is_some_and(|n| n != 0.0);
        if raw.is_empty() && !has_bitmap && !noblocks {
            raw.push(Raw::Rect([-0.5, -0.5, 0.5, 0.5]));
        }
        let boundary = self.int(e, "boundary")?.is_some_and(|b| b != 0.0);
        if raw.is_empty() && !boundary {
            return Ok(());
        }
        // Stage's CalcSize: the bounding box of every block fills the model's size.
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for r in &raw {
            let pts: Vec<[f64; 2]> = match r {
                Raw::Rect([x0, y0, x1, y1]) => vec![[*x0, *y0], [*x1, *y1]],
                Raw::Poly(p) => p.clone(),
            };
            for p in pts {
                lo = [lo[0].min(p[0]), lo[1].min(p[1])];
                hi = [hi[0].max(p[0]), hi[1].max(p[1])];
            }
        }
        let frame = pose.then(origin);
        let heading = normalize_angle(frame.a);
        let what = format!("{} at {}", self.label(e), self.where_(e));
        let first_box = self.boxes.len();
        let first_poly = self.polygons.len();
        if !raw.is_empty() {
            if !(hi[0] > lo[0] && hi[1] > lo[1]) {
                return Err(self.doc.err(
                    MazeErrorKind::NonPositive,
                    e.loc,
                    format!("the blocks of {} have no area", self.label(e)),
                ));
            }
            let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
            let (sx, sy) = (size[0] / (hi[0] - lo[0]), size[1] / (hi[1] - lo[1]));
            let map = |p: [f64; 2]| [(p[0] - cx) * sx, (p[1] - cy) * sy];
            for r in &raw {
                match r {
                    Raw::Rect([x0, y0, x1, y1]) => {
                        let (a, b) = (map([*x0, *y0]), map([*x1, *y1]));
                        self.add_box(frame, heading, a, b);
                    }
                    Raw::Poly(points) => {
                        let mapped: Vec<[f64; 2]> = points.iter().map(|&p| frame.apply(map(p))).collect();
                        let cut = polygon::convex_pieces_within(&mapped, &mut self.polygon_work, MAX_POLYGON_WORK)
                            .map_err(|_| {
                                self.doc.err(
                                    MazeErrorKind::TooComplex,
                                    e.loc,
                                    format!(
                                        "cutting the world's concave polygons into triangles takes more than \
                                         {MAX_POLYGON_WORK} point tests (at {}); simplify its blocks or polygons",
                                        self.label(e)
                                    ),
                                )
                            })?;
                        let Some(pieces) = cut else {
                            return Err(self.doc.err(
                                MazeErrorKind::BadPolygon,
                                e.loc,
                                format!("a polygon of {} has no area or crosses itself", self.label(e)),
                            ));
                        };
                        check_count(
                            pieces.len() + self.boxes.len() + self.polygons.len(),
                            self.doc.file_of(e.loc),
                            Some(e.loc.line),
                        )?;
                        self.polygons.extend(pieces.into_iter().map(|points| PolygonSpec { points }));
                    }
                }
            }
        }
        if boundary {
            for [x0, y0, x1, y1] in boundary_strips(size[0], size[1], self.dialect == Dialect::Stage34) {
                self.add_box(frame, heading, [x0, y0], [x1, y1]);
            }
        }
        check_count(self.boxes.len() + self.polygons.len(), self.doc.file_of(e.loc), Some(e.loc.line))?;
        let (file, line) = (self.doc.file_of(e.loc).to_string(), e.loc.line);
        self.origins.push(Origin {
            table: "boxes",
            range: first_box..self.boxes.len(),
            file: file.clone(),
            line,
            what: what.clone(),
        });
        self.origins.push(Origin { table: "polygons", range: first_poly..self.polygons.len(), file, line, what });
        Ok(())
    }

    /// The bitmap `name` of the property `p`, relative to the main world file's folder
    /// (Stage's rule, also for a bitmap named in an include), inside the world's folder
    /// unless allowed; each file read and decoded once, all of them within one bitmap's
    /// limits together.
    fn bitmap(&mut self, p: &Prop, name: &str) -> Result<Rc<Decoded>, MazeError> {
        let main = self.doc.files.first().map(String::as_str).unwrap_or("");
        let path = Path::new(main).parent().map(|d| d.join(name)).unwrap_or_else(|| name.into());
        let file = self.doc.file_of(p.loc).to_string();
        let err = |kind, m: String| MazeError::new(kind, &file, Some(p.loc.line), None, m);
        let quotable = p.loc.quotable();
        let real = std::fs::canonicalize(&path).ok();
        if let Some(root) = &self.root {
            let named = if quotable { format!("`bitmap \"{name}\"`") } else { "the `bitmap` on this line".into() };
            let outside = |why| err(MazeErrorKind::OutsideFolder, syntax::outside_error(&named, why, root));
            syntax::confined_depth(Path::new(name), 0).map_err(outside)?;
            if real.as_ref().is_some_and(|r| !r.starts_with(root)) {
                return Err(outside(Outside::Link));
            }
        }
        let key = real.clone().unwrap_or_else(|| path.clone());
        if let Some(decoded) = self.bitmaps.get(&key) {
            return Ok(decoded.clone());
        }
        let shown = if quotable { path.display().to_string() } else { "named on this line".into() };
        let bytes = read_bitmap_file(&key, &shown).map_err(|m| err(MazeErrorKind::BadBitmap, m))?;
        self.bitmap_bytes += bytes.len() as u64;
        if self.bitmap_bytes > MAX_BITMAP_BYTES {
            return Err(err(
                MazeErrorKind::TooLarge,
                format!("the world's bitmaps are larger than {MAX_BITMAP_BYTES} bytes together"),
            ));
        }
        let bm = Bitmap::from_png_within(&bytes, MAX_BITMAP_PIXELS - self.bitmap_pixels).map_err(|m| {
            let which = if quotable { format!("\"{name}\" ({})", path.display()) } else { shown.clone() };
            bitmap_error(&file, Some(p.loc.line), &format!("the bitmap {which}: {m}"))
        })?;
        self.bitmap_pixels += (bm.width * bm.height) as u64;
        let decoded = Rc::new(Decoded { rects: bm.rects() });
        self.bitmaps.insert(key, decoded.clone());
        Ok(decoded)
    }

    fn add_box(&mut self, frame: Pose, heading: f64, a: [f64; 2], b: [f64; 2]) {
        let centre = frame.apply([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]);
        self.boxes.push(BoxSpec { centre, size: [(b[0] - a[0]).abs(), (b[1] - a[1]).abs()], heading });
    }

    fn count(&self, e: &Entity, name: &str, n: f64) -> Result<usize, MazeError> {
        if n >= 0.0 && n.fract() == 0.0 && n <= polygon::MAX_POLYGON_POINTS as f64 {
            Ok(n as usize)
        } else {
            let loc = e.prop(name).map_or(e.loc, |p| p.loc);
            let found = if loc.quotable() { format!(", found {n}") } else { String::new() };
            Err(self.doc.err(
                MazeErrorKind::WrongType,
                loc,
                format!("`{name}` must be a whole number from 0 to {}{found}", polygon::MAX_POLYGON_POINTS),
            ))
        }
    }

    /// A polygon's points: the count in `count`, each in `point(k)` as [x y], looked up in
    /// `props` (the entity's latest property of each name).
    fn points(
        &self,
        e: &Entity,
        props: &HashMap<&str, &Prop>,
        count: &str,
        point: impl Fn(usize) -> String,
    ) -> Result<Vec<[f64; 2]>, MazeError> {
        let n = self.numbers_of(props.get(count).copied(), count, &[1], "a number")?.and_then(|v| v.first().copied());
        let n = n.ok_or_else(|| {
            self.doc.err(MazeErrorKind::MissingField, e.loc, format!("{} has no `{count}`", self.label(e)))
        })?;
        let n = self.count(e, count, n)?;
        (0..n)
            .map(|k| {
                let key = point(k);
                let v = self.numbers_of(props.get(key.as_str()).copied(), &key, &[2], "[x y]")?.ok_or_else(|| {
                    self.doc.err(MazeErrorKind::MissingField, e.loc, format!("{} has no `{key}`", self.label(e)))
                })?;
                Ok([
                    v.first().copied().unwrap_or(0.0) * self.unit_length,
                    v.get(1).copied().unwrap_or(0.0) * self.unit_length,
                ])
            })
            .collect()
    }

    fn finish(self, doc: &Doc, path: &Path) -> Result<Imported, MazeError> {
        let shown = path.display().to_string();
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let (nb, np) = (self.boxes.len(), self.polygons.len());
        let description =
            format!("imported from the {} world {shown}: {nb} boxes, {np} polygons", self.dialect.label());
        let mut file = maze_file(name, description, self.boxes, self.polygons).map_err(|mut e| {
            e.file = shown.clone();
            e
        })?;
        let mut warnings = self.warnings;
        let mut origins = self.origins;
        origins.retain(|o| !o.range.is_empty());
        let mut no_start = None;
        match self.start {
            Some((pose, loc, label)) => {
                file.start = StartSpec { x: pose.x, y: pose.y, heading: normalize_angle(pose.a) };
                let (robot_file, line) = (doc.file_of(loc).to_string(), loc.line);
                match start_problem(&file, &origins) {
                    None => origins.push(Origin {
                        table: "start",
                        range: 0..1,
                        file: robot_file,
                        line,
                        what: format!("the pose of {label}"),
                    }),
                    Some((kind, why)) => {
                        let s = &file.start;
                        let why = format!("the pose ({}, {}, heading {:.4}) of {label} {why}", s.x, s.y, s.heading);
                        warnings.push(format!(
                            "{robot_file}:{line}: {why}: the world has no start pose; pass --start X Y HEADING \
                             to use it (Python: start=(x, y, heading))"
                        ));
                        no_start = Some(NoStart { file: robot_file, line, why, kind });
                    }
                }
            }
            None => auto_start(&mut file, &mut warnings, "the world has no robot (position model)"),
        }
        Ok(Imported {
            file,
            warnings,
            source: shown,
            dialect: Some(self.dialect),
            origins,
            no_start,
            start_given: false,
        })
    }
}

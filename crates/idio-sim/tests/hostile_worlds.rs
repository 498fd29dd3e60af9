//! Hostile worlds: files outside the world's folder, text that must not be echoed, inputs that
//! would cost far more than their size (macro copies, a bitmap decoded per instance, piles of
//! coincident solids), a file name that would break the exported TOML, a PNG placed where the
//! f32 physics cannot resolve it. Each ends in a one-line error naming what and where, or in
//! the right result, quickly.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use idio_sim::maze::stage::syntax::{self, Disk, MAX_PARSE_STEPS};
use idio_sim::maze::stage::{self, ImportOptions, MAX_IMPORTED_SOLIDS};
use idio_sim::maze::{BoundsSpec, BoxSpec, MAX_SOLIDS, MazeFile, StartSpec, WallSpec};
use idio_sim::{Maze, MazeError, MazeErrorKind};

/// Text that must never appear in an error.
const SECRET: &str = "SECRETTOKEN12345";

/// A fresh directory for one test's files, removed when the test ends.
fn dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("idiorust-hostile-{name}-")).tempdir().unwrap()
}

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// An 8-bit grey PNG, `wall(x, y)` black, else white.
fn png(path: &Path, w: u32, h: u32, wall: impl Fn(u32, u32) -> bool) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().unwrap();
    let data: Vec<u8> =
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| if wall(x, y) { 0 } else { 255 }).collect();
    writer.write_image_data(&data).unwrap();
}

/// A closed 4 m x 4 m room around the origin with the robot in it (Stage 3-4).
const ROOM: &str = "model ( size [4 4 1] noblocks 1 boundary 1 )\nposition ( pose [-1 -1 0 0] )\n";

fn outside(e: &MazeError, why: &str) {
    assert_eq!(e.kind, MazeErrorKind::OutsideFolder, "{e}");
    assert!(e.message.contains(why) && e.message.contains("--allow-outside"), "{e}");
    assert!(!e.to_string().contains(SECRET), "{e}");
}

#[test]
fn includes_outside_the_folder_are_refused_by_name() {
    let tmp = dir("includes");
    let d = tmp.path();
    let secret = write(d, "secret.txt", &format!("api_key = \"{SECRET}\"\n"));
    let w = d.join("world");
    std::fs::create_dir_all(w.join("sub")).unwrap();
    // An absolute path, named in the main file: quoted, so the user sees what to fix.
    let abs = write(&w, "abs.world", &format!("{ROOM}include \"{}\"\n", secret.display()));
    let e = stage::import_world(&abs).unwrap_err();
    outside(&e, "is an absolute path");
    assert_eq!((e.file.as_str(), e.line), (abs.display().to_string().as_str(), Some(3)), "{e}");
    assert!(e.message.contains(&format!("`include \"{}\"`", secret.display())), "{e}");
    // `..` out of the folder, directly or after going down into it.
    let up = write(&w, "up.world", "include \"../secret.txt\"\n");
    outside(&stage::import_world(&up).unwrap_err(), "climbs out of the world's folder");
    let zigzag = write(&w, "zigzag.world", "include \"sub/../../secret.txt\"\n");
    outside(&stage::import_world(&zigzag).unwrap_err(), "climbs out of the world's folder");
    // From an included file: pointed at by file, line and column, its text not quoted.
    write(&w, "sub/a.inc", "# nested\n  include \"../../secret.txt\"\n");
    let nested = write(&w, "nested.world", "include \"sub/a.inc\"\n");
    let e = stage::import_world(&nested).unwrap_err();
    outside(&e, "climbs out of the world's folder");
    assert_eq!((e.file.as_str(), e.line), (w.join("sub/a.inc").display().to_string().as_str(), Some(2)), "{e}");
    assert!(e.message.contains("the `include` at column 3") && !e.message.contains("secret.txt"), "{e}");
    // A symbolic link inside the folder that leads out of it.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&secret, w.join("link.inc")).unwrap();
        let link = write(&w, "link.world", "include \"link.inc\"\n");
        outside(&stage::import_world(&link).unwrap_err(), "through a symbolic link");
        outside(&Maze::load(&link).unwrap_err(), "through a symbolic link");
    }
    // Maze::load (a `.world` given as a maze, as `run --maze` does) refuses the same.
    outside(&Maze::load(&abs).unwrap_err(), "is an absolute path");
    outside(&idio_sim::builtin::load(&up).unwrap_err(), "climbs out");
    // Allowed, the file is read; it is no world, and nothing of it is shown: its file, line,
    // column and what was expected.
    let allow = ImportOptions { allow_outside: true };
    for e in [stage::import_world_with(&abs, allow).unwrap_err(), Maze::load_with(&up, allow).unwrap_err()] {
        assert_eq!((e.kind, e.line), (MazeErrorKind::Syntax, Some(1)), "{e}");
        assert!(e.file.ends_with("secret.txt"), "{e}");
        assert!(e.message.contains("unexpected character at column 9"), "{e}");
        assert!(!e.to_string().contains(SECRET) && !e.to_string().contains("api_key"), "{e}");
    }
}

#[test]
fn includes_inside_the_folder_still_work() {
    let tmp = dir("inside");
    let d = tmp.path();
    std::fs::create_dir_all(d.join("sub")).unwrap();
    write(d, "common.inc", "define wall model ( color \"black\" )\n");
    // Down into a subfolder and back up to the world's folder, `.`, and a symbolic link to a
    // file in the folder.
    write(d, "sub/a.inc", "include \"../common.inc\"\n");
    #[cfg(unix)]
    std::os::unix::fs::symlink(d.join("common.inc"), d.join("link.inc")).unwrap();
    #[cfg(unix)]
    let link = "include \"link.inc\"\n";
    #[cfg(not(unix))]
    let link = "";
    let world = write(
        d,
        "w.world",
        &format!("include \"./sub/a.inc\"\n{link}{ROOM}wall ( pose [1 1 0 0] size [0.5 0.5 1] )\n"),
    );
    let imported = stage::import_world(&world).unwrap();
    assert_eq!(imported.file.boxes.len(), 5, "the wall and the four strips");
    imported.to_maze().unwrap();
}

#[test]
fn bitmaps_outside_the_folder_are_refused_by_name() {
    let tmp = dir("bitmaps");
    let d = tmp.path();
    let w = d.join("world");
    std::fs::create_dir_all(&w).unwrap();
    let far = d.join("far.png");
    png(&far, 8, 8, |x, _| x == 0);
    let world = |name: &str, bitmap: &str| {
        write(&w, name, &format!("{ROOM}model ( size [2 2 1] pose [1 1 0 0] bitmap \"{bitmap}\" )\n"))
    };
    let abs = world("abs.world", &far.display().to_string());
    let e = stage::import_world(&abs).unwrap_err();
    outside(&e, "is an absolute path");
    assert_eq!(e.line, Some(3), "{e}");
    assert!(e.message.contains(&format!("`bitmap \"{}\"`", far.display())), "{e}");
    outside(&stage::import_world(world("up.world", "../far.png")).unwrap_err(), "climbs out");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&far, w.join("near.png")).unwrap();
        outside(&stage::import_world(world("link.world", "near.png")).unwrap_err(), "through a symbolic link");
    }
    // Allowed: read as Stage would.
    let imported = stage::import_world_with(&abs, ImportOptions { allow_outside: true }).unwrap();
    assert_eq!(imported.file.boxes.len(), 5, "the bitmap's wall column and the room's strips");
    // A bitmap named in an include is pointed at, not quoted.
    write(&w, "map.inc", "define map model ( bitmap \"../far.png\" )\n");
    let e = stage::import_world(write(&w, "inc.world", "include \"map.inc\"\nmap ( size [2 2 1] )\n")).unwrap_err();
    outside(&e, "climbs out");
    assert!(e.file.ends_with("map.inc") && e.message.contains("the `bitmap` on this line"), "{e}");
    assert!(!e.message.contains("far.png"), "{e}");
}

#[test]
fn errors_quote_only_the_named_file_and_never_what_a_syntax_error_found() {
    let tmp = dir("quotes");
    let d = tmp.path();
    // An included world file: its names and values are pointed at, not shown.
    write(d, "names.inc", &format!("\n  {SECRET} ( )\n"));
    let e = stage::import_world(write(d, "a.world", "include \"names.inc\"\n")).unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::UnknownModel, Some(2)), "{e}");
    assert!(e.file.ends_with("names.inc") && e.message.contains("at column 3"), "{e}");
    write(d, "values.inc", &format!("define box model ( size [1 0 1] name \"{SECRET}\" )\n"));
    let e = stage::import_world(write(d, "b.world", &format!("include \"values.inc\"\n{ROOM}box ( )\n"))).unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::NonPositive, Some(1)), "{e}");
    assert!(e.message == "`size` must be positive", "{e}");
    write(d, "number.inc", "define box model ( ranger_return 1.2.3 )\n");
    let e = stage::import_world(write(d, "c.world", "include \"number.inc\"\nbox ( )\n")).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::WrongType);
    assert!(e.message.contains("the value at column 34 is not a number") && !e.message.contains("1.2.3"), "{e}");
    write(d, "parent.inc", &format!("define box {SECRET} ( )\n"));
    let e = stage::import_world(write(d, "d.world", "include \"parent.inc\"\nbox ( )\n")).unwrap_err();
    assert!(e.file.ends_with("parent.inc") && e.message.contains("unknown parent of the macro"), "{e}");
    // A model named in an include is not named in its warning either.
    write(d, "cam.inc", &format!("define eye camera ( name \"{SECRET}\" )\neye ( )\n"));
    let imported = stage::import_world(write(d, "e.world", &format!("{ROOM}include \"cam.inc\"\n"))).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("cam.inc:2: camera not imported")), "{:?}", imported.warnings);
    assert!(!imported.to_toml().contains(SECRET));
    // The file the user named may be quoted where that helps...
    let e = stage::import_world(write(d, "f.world", "\nflorplan ( )\n")).unwrap_err();
    assert!(e.message.contains("unknown model type or macro `florplan` at column 1"), "{e}");
    // ...but not in a syntax error, where it may be no world at all: line, column, what was
    // expected and what kind of token was found.
    let e = stage::import_world(write(d, "g.world", &format!("api_key {SECRET}\n"))).unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::Syntax, Some(1)), "{e}");
    assert_eq!(
        e.message,
        "syntax error: the name at column 1 must be followed by a value, a [tuple] or `(`, found a word at column 9"
    );
    let e = stage::import_world(write(d, "h.world", &format!("model ( pose [1 2 {SECRET}] )\n"))).unwrap_err();
    assert!(e.message.contains("bad tuple `pose`: expected numbers or strings, found a word at column 19"), "{e}");
    // The maze format: a TOML file of some other kind shows none of its values.
    let e = Maze::from_toml_str(&format!("format = \"{SECRET}\"\n"), "other.toml").unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::NotAMaze);
    assert!(e.message.contains("found another string") && !e.message.contains(SECRET), "{e}");
    let e = Maze::from_toml_str(&format!("api_key: {SECRET}\n"), "other.toml").unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::Syntax, Some(1)));
    assert!(e.message.starts_with("not a TOML maze file at column ") && !e.message.contains(SECRET), "{e}");
}

/// `define m model ( big [1 1 ... 1] )` of `values` values, then `instances` instances.
fn amplifier(values: usize, instances: usize) -> String {
    format!("define m model ( big [{}] )\n{}", "1 ".repeat(values), "m ( )\n".repeat(instances))
}

#[test]
fn macro_copies_are_shared_and_counted() {
    let tmp = dir("macros");
    let d = tmp.path();
    // 5,000 values, 5,000 instances: 25,000,000 values to instantiate from 40 KB of text (600
    // MB when each instance had its own copy, and one step each for the budget), past the
    // budget: refused, at once.
    let text = amplifier(5000, 5000);
    assert!(5000 * 5000 > MAX_PARSE_STEPS && text.len() < 50_000);
    let t = Instant::now();
    let e = stage::import_world(write(d, "bomb.world", &text)).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::TooComplex, "{e}");
    assert!(e.message.contains(&format!("more than {MAX_PARSE_STEPS} steps")), "{e}");
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    // The world that peaked at 2.6 GB (227 KB, a macro instantiated 1,000 times): refused
    // within the budget too.
    let text = amplifier(110_000, 1000);
    assert!((220_000..240_000).contains(&text.len()));
    let t = Instant::now();
    assert_eq!(stage::import_world(write(d, "reported.world", &text)).unwrap_err().kind, MazeErrorKind::TooComplex);
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    // Within the budget, every instance holds the macro's one copy of its properties.
    let path = write(d, "shared.world", &amplifier(4000, 1000));
    let doc = syntax::parse(&mut Disk, &path, &std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(doc.entities.len(), 1001);
    assert_eq!(doc.layers.len(), 1, "one layer of properties read, the macro's");
    let first = doc.entities[1].prop("big").unwrap();
    assert_eq!(first.values.len(), 4000);
    assert!(doc.entities[2..].iter().all(|e| std::ptr::eq(e.prop("big").unwrap(), first)));
}

#[test]
fn a_bitmap_is_decoded_once_however_many_models_use_it() {
    let tmp = dir("decode");
    let d = tmp.path();
    // 2048 x 2048 pixels (16 KB of PNG): decoding it for each of 300 models took most of a
    // minute, and the fifth decode passes the pixels all of a world's bitmaps may have
    // together (16,777,216).
    png(&d.join("b.png"), 2048, 2048, |x, y| x < 8 && y < 8);
    let mut text = format!("{ROOM}define m model ( bitmap \"b.png\" size [0.05 0.05 1] )\n");
    for i in 0..300 {
        text.push_str(&format!("m ( pose [{} {} 0 0] )\n", 0.1 * (i % 15) as f64, 0.1 * (i / 15) as f64 - 1.0));
    }
    let t = Instant::now();
    let imported = stage::import_world(write(d, "many.world", &text)).unwrap();
    assert_eq!(imported.file.boxes.len(), 304, "one box per model and the four strips");
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    // Two different files of 9 Mpx each: past the 16 Mpx of one world's bitmaps.
    png(&d.join("c.png"), 3000, 3000, |x, y| x < 8 && y < 8);
    let text =
        format!("{ROOM}model ( bitmap \"b.png\" size [0.1 0.1 1] )\nmodel ( bitmap \"c.png\" size [0.1 0.1 1] )\n");
    png(&d.join("b.png"), 3000, 3000, |x, y| x < 8 && y < 8);
    let e = stage::import_world(write(d, "two.world", &text)).unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::TooLarge, Some(4)), "{e}");
    assert!(e.message.contains("the bitmaps of one world may have together"), "{e}");
}

/// A closed 10 m room with `boxes` coincident 0.5 m boxes in a corner.
fn pile(boxes: usize) -> MazeFile {
    let w = |a: [f64; 2], b: [f64; 2]| WallSpec { from: a, to: b, thickness: 0.1 };
    MazeFile {
        format: "idiorust-maze".into(),
        version: 1,
        name: None,
        description: None,
        bounds: BoundsSpec { min: [0.0, 0.0], max: [10.0, 10.0] },
        start: StartSpec { x: 5.0, y: 5.0, heading: 0.0 },
        walls: vec![
            w([0.0, 0.0], [10.0, 0.0]),
            w([10.0, 0.0], [10.0, 10.0]),
            w([10.0, 10.0], [0.0, 10.0]),
            w([0.0, 10.0], [0.0, 0.0]),
        ],
        boxes: vec![BoxSpec { centre: [2.0, 2.0], size: [0.5, 0.5], heading: 0.0 }; boxes],
        polygons: Vec::new(),
        discs: Vec::new(),
        doors: Vec::new(),
    }
}

#[test]
fn coincident_solids_up_to_the_limit_validate_quickly_and_one_more_is_refused() {
    // As many solids as a maze may have, all but the walls on top of each other (55,000 of
    // them overflowed the stack in parry's refit; 52,000 took 48 s): on a 2 MiB stack, the
    // size of a pool thread's, in seconds.
    let t = Instant::now();
    let at_limit = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(|| Maze::from_spec(pile(MAX_SOLIDS - 4), "pile.toml").map(|m| m.solids.len()))
        .unwrap()
        .join()
        .unwrap();
    assert_eq!(at_limit.unwrap(), MAX_SOLIDS);
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    // One more: refused before anything is built, naming the solid past the limit.
    let e = Maze::from_spec(pile(MAX_SOLIDS - 3), "pile.toml").unwrap_err();
    assert_eq!(
        (e.kind, e.field.as_deref()),
        (MazeErrorKind::TooComplex, Some(format!("boxes[{}]", MAX_SOLIDS - 4).as_str()))
    );
    assert!(e.message.contains(&format!("a maze has at most {MAX_SOLIDS}")), "{e}");
    // The same as TOML text: the line of that box.
    let text = toml::to_string(&pile(MAX_SOLIDS - 3)).unwrap();
    let e = Maze::from_toml_str(&text, "pile.toml").unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::TooComplex);
    assert!(e.line.unwrap() > 4 * MAX_SOLIDS, "{e}");
}

#[test]
fn imports_count_their_solids_before_making_them() {
    let tmp = dir("count");
    let d = tmp.path();
    assert_eq!(MAX_IMPORTED_SOLIDS, MAX_SOLIDS);
    // A checkerboard of 320 x 320 pixels: 51,200 boxes, one per wall pixel.
    png(&d.join("checks.png"), 320, 320, |x, y| (x + y) % 2 == 0);
    let e = stage::import_png(d.join("checks.png"), 0.01, [0.0, 0.0]).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::TooComplex, "{e}");
    let world = write(d, "checks.world", &format!("{ROOM}model ( size [3 3 1] bitmap \"checks.png\" )\n"));
    let e = stage::import_world(&world).unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::TooComplex, Some(3)), "{e}");
    assert!(e.message.contains(&format!("more than the {MAX_IMPORTED_SOLIDS} an import may have")), "{e}");
}

#[test]
fn a_line_break_in_a_file_name_stays_inside_toml_strings() {
    let tmp = dir("newline");
    let d = tmp.path();
    let name = "two\nlines";
    // A camera: a warning naming the world's file, line break and all.
    let text = format!("{ROOM}model ( pose [1 1 0 0] size [0.5 0.5 1] )\ncamera ( )\n");
    let world = write(d, &format!("{name}.world"), &text);
    let imported = stage::import_world(&world).unwrap();
    assert_eq!(imported.warnings.len(), 1, "{:?}", imported.warnings);
    let text = imported.to_toml();
    let again = Maze::from_toml_str(&text, "exported.toml").unwrap();
    assert_eq!(again.spec, imported.to_maze().unwrap().spec);
    assert_eq!(again.name, name);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("# Imported from \"") && lines[0].contains("two\\nlines.world\""), "{text}");
    assert!(
        lines.iter().any(|l| l.starts_with("# warning: \"") && l.contains("two\\nlines.world:4: camera")),
        "{text}"
    );
}

#[test]
fn worlds_far_from_the_origin_are_refused_by_the_f32_rule() {
    let tmp = dir("far");
    let d = tmp.path();
    let p = d.join("room.png");
    png(&p, 40, 40, |x, y| x == 0 || y == 0 || x == 39 || y == 39);
    for (origin, shown) in [([1e17, 0.0], "(1e17, 0)"), ([0.0, -2e3], "(0, -2000)")] {
        let e = stage::import_png(&p, 0.05, origin).unwrap_err();
        assert_eq!(e.kind, MazeErrorKind::OutOfRange, "{e}");
        assert!(e.message.starts_with(&format!("the origin {shown} is beyond 1000 m from the origin")), "{e}");
    }
    let e = stage::import_png(&p, 0.5, [990.0, 0.0]).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::OutOfRange, "{e}");
    assert!(e.message.contains("the image's far corner (1010, 20)"), "{e}");
    let e = stage::import_png(&p, 1e-6, [0.0, 0.0]).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::NonPositive, "{e}");
    assert!(e.message.contains("below 0.0001 m"), "{e}");
    stage::import_png(&p, 0.05, [-1.0, -1.0]).unwrap().to_maze().unwrap();
    // A model moved far away: named, not lost as "no walls".
    // (Stage's numbers have no exponent.)
    let world = write(d, "far.world", "model ( pose [100000000000000000 0 0 0] size [1 1 1] )\n");
    let e = stage::import_world(&world).unwrap().to_maze().unwrap_err();
    assert_eq!((e.kind, e.line), (MazeErrorKind::OutOfRange, Some(1)), "{e}");
    assert!(e.message.contains("beyond 1000 m") && e.message.contains("from model at"), "{e}");
    // A room whose east wall reaches 999.5 m is within the rule (the check is the validation's
    // own, on each solid's bounding box).
    let text = "model ( size [4 4 1] pose [997.5 0 0 0] noblocks 1 boundary 1 )\nposition ( pose [997.5 0 0 0] )\n";
    stage::import_world(write(d, "edge.world", text)).unwrap().to_maze().unwrap();
}

#[test]
fn cutting_polygons_stays_within_its_budget() {
    let tmp = dir("polygons");
    let d = tmp.path();
    // A triangle drawn with 1,000 points, 997 of them on its base: simplifying it costs about
    // half a million point tests, at every one of 500 instances (250 million).
    let points: String = (0..999)
        .map(|k| format!("point[{k}] [{} 0] ", k as f64 / 998.0))
        .chain(std::iter::once("point[999] [0.5 1] ".to_string()))
        .collect();
    let mut text = format!("{ROOM}define tri model ( size [0.05 0.05 1] block ( points 1000 {points}) )\n");
    for i in 0..500 {
        text.push_str(&format!("tri ( pose [{} {} 0 0] )\n", 0.07 * (i % 25) as f64, 0.07 * (i / 25) as f64 - 0.5));
    }
    let t = Instant::now();
    let e = stage::import_world(write(d, "tri.world", &text)).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::TooComplex, "{e}");
    assert!(e.message.contains(&format!("more than {} point tests", stage::MAX_POLYGON_WORK)), "{e}");
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    // A tenth of them is within it.
    let few: String = text.lines().take(3 + 50).map(|l| format!("{l}\n")).collect();
    let imported = stage::import_world(write(d, "few.world", &few)).unwrap();
    assert_eq!(imported.file.polygons.len(), 50);
}

//! The maze format: every validation error names the file, the line and the field; files
//! that are not mazes at all are rejected cleanly.

#![allow(clippy::unwrap_used)]

mod common;

use idio_sim::{Maze, MazeError, MazeErrorKind};

/// A valid two-room maze; the tests below break one thing at a time.
const BASE: &str = r#"format = "idiorust-maze"
version = 1
name = "base"

[bounds]
min = [0.0, 0.0]
max = [8.0, 4.0]

[start]
x = 1.0
y = 2.0
heading = 0.0

[[walls]]
from = [0.0, 0.0]
to = [8.0, 0.0]
thickness = 0.1

[[walls]]
from = [8.0, 0.0]
to = [8.0, 4.0]
thickness = 0.1

[[walls]]
from = [8.0, 4.0]
to = [0.0, 4.0]
thickness = 0.1

[[walls]]
from = [0.0, 4.0]
to = [0.0, 0.0]
thickness = 0.1

[[walls]]
from = [4.0, 0.0]
to = [4.0, 1.45]
thickness = 0.1

[[walls]]
from = [4.0, 2.55]
to = [4.0, 4.0]
thickness = 0.1

[[boxes]]
centre = [2.5, 3.0]
size = [1.0, 0.5]
heading = 0.3

[[polygons]]
points = [[6.0, 1.0], [7.0, 1.0], [6.5, 1.8]]

[[discs]]
centre = [6.5, 3.0]
radius = 0.3

[[doors]]
opening = [[4.0, 1.5], [4.0, 2.5]]
marker = { centre = [4.0, 2.0], size = 0.3 }
"#;

fn parse(text: &str) -> Result<Maze, MazeError> {
    Maze::from_toml_str(text, "bad.toml")
}

fn expect(text: &str, kind: MazeErrorKind, line: Option<usize>, field: Option<&str>) -> MazeError {
    let e = parse(text).err().unwrap_or_else(|| panic!("accepted:\n{text}"));
    assert_eq!(e.kind, kind, "{e}");
    assert_eq!(e.file, "bad.toml");
    if let Some(line) = line {
        assert_eq!(e.line, Some(line), "{e}");
        assert!(e.to_string().starts_with(&format!("bad.toml:{line}: ")), "{e}");
    }
    if let Some(field) = field {
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
        assert!(e.to_string().contains(&format!("field `{field}`")), "{e}");
    }
    e
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn replace(old: &str, new: &str) -> String {
    assert!(BASE.contains(old), "{old}");
    BASE.replacen(old, new, 1)
}

#[test]
fn the_base_maze_is_valid() {
    let m = parse(BASE).unwrap();
    assert_eq!(m.name, "base");
    assert_eq!(m.solids.len(), 9);
    assert_eq!(m.doors.len(), 1);
    assert_eq!(m.doors[0].far_sign, -1.0, "the far side is east, right of jamb 0 -> jamb 1");
    // Integers are fine where numbers are expected.
    parse(&replace("x = 1.0", "x = 1")).unwrap();
}

#[test]
fn unknown_and_missing_fields() {
    let text = replace("heading = 0.3\n", "heading = 0.3\ncolour = \"red\"\n");
    let e = expect(&text, MazeErrorKind::UnknownField, Some(line_of(&text, "colour")), Some("boxes[0].colour"));
    assert!(e.message.contains("colour"), "{e}");
    let text = replace("[start]\n", "[start]\nspeed = 3\n");
    expect(&text, MazeErrorKind::UnknownField, Some(line_of(&text, "speed")), Some("start.speed"));
    let text = replace("name = \"base\"\n", "name = \"base\"\nauthor = \"me\"\n");
    expect(&text, MazeErrorKind::UnknownField, Some(line_of(&text, "author")), Some("author"));
    // A box without its size: reported at the box.
    let text = replace("size = [1.0, 0.5]\n", "");
    let e = expect(&text, MazeErrorKind::MissingField, None, None);
    assert!(e.message.contains("size"), "{e}");
    assert!(e.line.is_some(), "{e}");
    let text = replace("[bounds]\nmin = [0.0, 0.0]\nmax = [8.0, 4.0]\n", "");
    let e = expect(&text, MazeErrorKind::MissingField, None, None);
    assert!(e.message.contains("bounds"), "{e}");
    let text = replace("version = 1\n", "");
    expect(&text, MazeErrorKind::MissingField, Some(1), Some("version"));
}

#[test]
fn wrong_types() {
    let text = replace("radius = 0.3", "radius = \"big\"");
    expect(&text, MazeErrorKind::WrongType, Some(line_of(&text, "radius")), Some("discs[0].radius"));
    let text = replace("centre = [2.5, 3.0]", "centre = [2.5, 3.0, 1.0]");
    expect(&text, MazeErrorKind::WrongType, Some(line_of(&text, "centre = [2.5")), None);
}

#[test]
fn non_finite_and_non_positive_sizes() {
    let cases: [(&str, &str, &str, MazeErrorKind); 10] = [
        ("radius = 0.3", "radius = nan", "discs[0].radius", MazeErrorKind::NonFinite),
        ("radius = 0.3", "radius = -0.3", "discs[0].radius", MazeErrorKind::NonPositive),
        ("size = [1.0, 0.5]", "size = [1.0, inf]", "boxes[0].size[1]", MazeErrorKind::NonFinite),
        ("size = [1.0, 0.5]", "size = [0.0, 0.5]", "boxes[0].size[0]", MazeErrorKind::NonPositive),
        ("heading = 0.3", "heading = -inf", "boxes[0].heading", MazeErrorKind::NonFinite),
        ("thickness = 0.1", "thickness = 0.0", "walls[0].thickness", MazeErrorKind::NonPositive),
        ("x = 1.0", "x = nan", "start.x", MazeErrorKind::NonFinite),
        ("size = 0.3 }", "size = -1.0 }", "doors[0].marker.size", MazeErrorKind::NonPositive),
        ("max = [8.0, 4.0]", "max = [8.0, -4.0]", "bounds.max", MazeErrorKind::NonPositive),
        ("to = [8.0, 0.0]\n", "to = [0.0, 0.0]\n", "walls[0].to", MazeErrorKind::NonPositive),
    ];
    for (old, new, field, kind) in cases {
        let text = replace(old, new);
        let line = line_of(&text, new.trim_end());
        expect(&text, kind, Some(line), Some(field));
    }
}

#[test]
fn bad_polygons() {
    let text = replace("points = [[6.0, 1.0], [7.0, 1.0], [6.5, 1.8]]", "points = [[6.0, 1.0], [7.0, 1.0]]");
    expect(&text, MazeErrorKind::BadPolygon, Some(line_of(&text, "points")), Some("polygons[0].points"));
    let text = replace(
        "points = [[6.0, 1.0], [7.0, 1.0], [6.5, 1.8]]",
        "points = [[6.0, 1.0], [7.0, 1.0], [6.5, 1.2], [7.0, 1.8], [6.0, 1.8]]",
    );
    expect(&text, MazeErrorKind::BadPolygon, Some(line_of(&text, "points")), Some("polygons[0].points"));
}

#[test]
fn start_pose_problems() {
    let text = replace("x = 1.0\ny = 2.0", "x = 2.5\ny = 3.0");
    expect(&text, MazeErrorKind::StartOverlaps, Some(line_of(&text, "[start]")), Some("start"));
    let text = replace("x = 1.0\ny = 2.0", "x = 0.1\ny = 2.0");
    expect(&text, MazeErrorKind::StartOverlaps, Some(line_of(&text, "[start]")), Some("start"));
    let text = replace("x = 1.0\ny = 2.0", "x = 9.0\ny = 2.0");
    expect(&text, MazeErrorKind::StartOutside, Some(line_of(&text, "[start]")), Some("start"));
}

#[test]
fn a_world_the_robot_could_leave() {
    // Drop the east wall.
    let text = replace("[[walls]]\nfrom = [8.0, 0.0]\nto = [8.0, 4.0]\nthickness = 0.1\n", "");
    let e = expect(&text, MazeErrorKind::OpenBoundary, None, Some("walls"));
    assert!(e.message.contains("could leave"), "{e}");
    // A 0.5 m gap in the west wall is a way out too.
    let text = replace(
        "[[walls]]\nfrom = [0.0, 4.0]\nto = [0.0, 0.0]\nthickness = 0.1\n",
        "[[walls]]\nfrom = [0.0, 4.0]\nto = [0.0, 2.3]\nthickness = 0.1\n[[walls]]\nfrom = [0.0, 1.7]\nto = [0.0, 0.0]\nthickness = 0.1\n",
    );
    expect(&text, MazeErrorKind::OpenBoundary, None, None);
    // A 0.2 m slit is not (the robot is 0.33 m wide).
    let text = replace(
        "[[walls]]\nfrom = [0.0, 4.0]\nto = [0.0, 0.0]\nthickness = 0.1\n",
        "[[walls]]\nfrom = [0.0, 4.0]\nto = [0.0, 2.15]\nthickness = 0.1\n[[walls]]\nfrom = [0.0, 1.85]\nto = [0.0, 0.0]\nthickness = 0.1\n",
    );
    parse(&text).unwrap();
}

#[test]
fn doors_must_lie_in_a_wall_gap() {
    // Jambs in the middle of a room.
    let text = replace("opening = [[4.0, 1.5], [4.0, 2.5]]", "opening = [[2.0, 1.0], [2.0, 2.0]]")
        .replace("centre = [4.0, 2.0], size", "centre = [2.0, 1.5], size");
    expect(&text, MazeErrorKind::DoorNotInGap, Some(line_of(&text, "opening")), Some("doors[0].opening"));
    // An opening drawn across the wall itself (blocked).
    let text = replace("opening = [[4.0, 1.5], [4.0, 2.5]]", "opening = [[4.0, 0.5], [4.0, 1.5]]")
        .replace("centre = [4.0, 2.0], size", "centre = [4.0, 1.0], size");
    expect(&text, MazeErrorKind::DoorNotInGap, Some(line_of(&text, "opening")), Some("doors[0].opening"));
    // The marker elsewhere.
    let text = replace("centre = [4.0, 2.0], size", "centre = [6.0, 2.0], size");
    expect(&text, MazeErrorKind::MarkerNotInDoor, Some(line_of(&text, "marker")), Some("doors[0].marker.centre"));
    // The start on the line of the first door: its sides cannot be told apart.
    let text = replace("x = 1.0\ny = 2.0\nheading = 0.0", "x = 1.0\ny = 2.0\nheading = 0.0")
        .replace("opening = [[4.0, 1.5], [4.0, 2.5]]", "opening = [[4.0, 2.0], [4.05, 2.0]]");
    let e = parse(&text).unwrap_err();
    assert!(matches!(e.kind, MazeErrorKind::DoorOrder | MazeErrorKind::DoorNotInGap), "{e}");
}

#[test]
fn a_start_on_the_line_of_the_first_door_is_a_door_order_error() {
    // The start stands in the first doorway itself (clear of both jambs): from which side
    // it comes cannot be told, and nothing else is wrong with the maze.
    let text = replace("x = 1.0\ny = 2.0\nheading = 0.0", "x = 4.0\ny = 2.0\nheading = 0.0");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::DoorOrder, "{e}");
    assert!(e.to_string().contains("start pose") && e.to_string().contains("doors[0].opening"), "{e}");
}

#[test]
fn files_that_are_not_mazes() {
    expect("", MazeErrorKind::Empty, None, None);
    expect("  \n\t\n", MazeErrorKind::Empty, None, None);
    let e = Maze::from_bytes(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR", "bad.toml").unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::NotText, "{e}");
    let e = Maze::from_bytes(b"format = \"idiorust-maze\"\nname = \"\xff\xfe\"\n", "bad.toml").unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::NotText, "{e}");
    let e = expect("this is [[not toml", MazeErrorKind::Syntax, Some(1), None);
    assert!(e.to_string().contains("not a TOML maze file"), "{e}");
    expect("{\"format\": \"idiorust-maze\"}", MazeErrorKind::Syntax, Some(1), None);
    // Valid TOML, but some other file.
    let cargo = "[package]\nname = \"x\"\nversion = \"0.1.0\"\n";
    let e = expect(cargo, MazeErrorKind::NotAMaze, None, Some("format"));
    assert!(e.message.contains("not a maze"), "{e}");
    let text = replace("format = \"idiorust-maze\"", "format = \"stage-world\"");
    expect(&text, MazeErrorKind::NotAMaze, Some(1), Some("format"));
    let text = replace("version = 1", "version = 2");
    expect(&text, MazeErrorKind::UnsupportedVersion, Some(2), Some("version"));
    let text = replace("version = 1", "version = \"1\"");
    expect(&text, MazeErrorKind::UnsupportedVersion, Some(2), Some("version"));
}

#[test]
fn huge_missing_and_odd_files() {
    let dir = std::env::temp_dir().join(format!("idio-sim-maze-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A sparse 16 GB file: rejected from its size, nothing is read.
    let huge = dir.join("huge.toml");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(16 << 30).unwrap();
    drop(f);
    let e = Maze::load(&huge).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::TooLarge, "{e}");
    assert!(e.to_string().starts_with(&huge.display().to_string()));
    std::fs::remove_file(&huge).unwrap();
    // Just over the limit in memory.
    let big = vec![b' '; idio_sim::maze::MAX_MAZE_BYTES as usize + 1];
    assert_eq!(Maze::from_bytes(&big, "big.toml").unwrap_err().kind, MazeErrorKind::TooLarge);
    // Missing files and directories.
    let e = Maze::load(dir.join("nope.toml")).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::Io, "{e}");
    assert!(e.to_string().contains("nope.toml"));
    let e = Maze::load(&dir).unwrap_err();
    assert_eq!(e.kind, MazeErrorKind::Io, "{e}");
    // A file that is a good maze loads, with its file name in `file`.
    let good = dir.join("good.toml");
    std::fs::write(&good, BASE).unwrap();
    assert_eq!(Maze::load(&good).unwrap().file, good.display().to_string());
    std::fs::remove_dir_all(&dir).unwrap();
    // /dev/zero reports a length of 0 and never ends: a device is refused before it is read.
    #[cfg(unix)]
    {
        let e = Maze::load("/dev/zero").unwrap_err();
        assert_eq!(e.kind, MazeErrorKind::Io, "{e}");
        assert!(e.message.contains("not a regular file"), "{e}");
    }
}

#[test]
fn the_shipped_mazes_round_trip_through_serde() {
    for name in ["m1.toml", "m2.toml", "bench-open20.toml", "bench-open240.toml"] {
        let m = common::load(name);
        let text = toml::to_string(&m.spec).unwrap();
        let again = Maze::from_toml_str(&text, name).unwrap();
        assert_eq!(again.spec, m.spec);
        assert_eq!(again.solids, m.solids);
    }
}

#[test]
fn a_file_of_another_kind_shows_none_of_its_text() {
    // Another TOML file: its `format` is not shown; not TOML at all: line and column.
    let e = expect("format = \"SECRETTOKEN12345\"\n", MazeErrorKind::NotAMaze, Some(1), Some("format"));
    assert!(e.message.contains("found another string") && !e.message.contains("SECRET"), "{e}");
    let e = expect("format = 7\n", MazeErrorKind::NotAMaze, Some(1), Some("format"));
    assert!(e.message.contains("found an integer: not a maze file"), "{e}");
    let e = expect("api_key = SECRETTOKEN12345\n", MazeErrorKind::Syntax, Some(1), None);
    assert!(e.message.starts_with("not a TOML maze file at column 11: ") && !e.message.contains("SECRET"), "{e}");
}

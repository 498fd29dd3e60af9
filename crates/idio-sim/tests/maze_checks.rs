//! The maze checker, hardened: coordinates beyond the f32 range of the physics, worlds too
//! large for the grid checks, the course check (doors reachable and passable in order),
//! start poses (the file's, jittered ones and given ones) and files that are not regular.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use common::{kilometre_room, largest_room, maze, mazes_dir, ring, room};
use idio_sim::builtin::{self, BUILTIN_MAZES};
use idio_sim::maze::solvability::MAX_COURSE_VISITS;
use idio_sim::maze::{MAX_COORDINATE, MAX_GRID_CELLS};
use idio_sim::robot::{self, CIRCUMSCRIBED_RADIUS};
use idio_sim::{Maze, MazeError, MazeErrorKind, RobotPose, SimError, SimParams, Simulation};

fn m1_text() -> String {
    std::fs::read_to_string(mazes_dir().join("m1.toml")).unwrap()
}

fn parse(text: &str) -> Result<Maze, MazeError> {
    Maze::from_toml_str(text, "bad.toml")
}

fn refused(text: &str, kind: MazeErrorKind) -> MazeError {
    let e = parse(text).err().unwrap_or_else(|| panic!("accepted:\n{text}"));
    assert_eq!(e.kind, kind, "{e}");
    e
}

/// The course check's error for a maze that loads.
fn course_refused(text: &str) -> MazeError {
    let m = parse(text).unwrap_or_else(|e| panic!("{e}"));
    let e = m.check_course().err().unwrap_or_else(|| panic!("course accepted:\n{text}"));
    assert_eq!(e.kind, MazeErrorKind::CourseBlocked, "{e}");
    e
}

/// Every number of a TOML text shifted by `dx` in the coordinate keys of M1.
fn shift_m1(dx: f64) -> String {
    let mut out = String::new();
    for line in m1_text().lines() {
        let shifted = if let Some(v) = line.strip_prefix("x = ") {
            format!("x = {}", v.parse::<f64>().unwrap() + dx)
        } else {
            shift_points(line, dx)
        };
        out.push_str(&shifted);
        out.push('\n');
    }
    out
}

/// Adds `dx` to the first number of every `[x, y]` pair on a line.
fn shift_points(line: &str, dx: f64) -> String {
    if line.starts_with("size") || line.starts_with("heading") || line.starts_with("thickness") {
        return line.to_string();
    }
    let mut out = String::new();
    let mut rest = line;
    while let Some(i) = rest.find('[') {
        out.push_str(&rest[..=i]);
        rest = &rest[i + 1..];
        let end = rest.find(',').unwrap_or(0);
        match rest[..end].trim().parse::<f64>() {
            Ok(x) if end > 0 => {
                out.push_str(&format!("{}", x + dx));
                rest = &rest[end..];
            }
            _ => {}
        }
    }
    out.push_str(rest);
    out
}

// ---- f32 range ---------------------------------------------------------------------------

#[test]
fn a_world_far_from_the_origin_is_refused_by_name() {
    // Shifted by 1 km it still loads (f32 resolves 0.06 mm there); by 1e6 m it is refused.
    assert!(parse(&shift_m1(900.0 - 14.0)).is_ok());
    let e = refused(&shift_m1(1e6), MazeErrorKind::OutOfRange);
    assert_eq!(e.field.as_deref(), Some("bounds.min[0]"), "{e}");
    assert_eq!(e.line, Some(22), "{e}");
    assert!(e.message.contains("f32") && e.message.contains(&format!("{MAX_COORDINATE}")), "{e}");
}

#[test]
fn huge_coordinates_and_sizes_are_refused_before_the_physics_sees_them() {
    let base = room(6.0, (1.0, 1.0, 0.0), "");
    let cases = [
        ("[[boxes]]\ncentre = [1e39, 3.0]\nsize = [1.0, 1.0]\n", "boxes[0].centre[0]"),
        ("[[discs]]\ncentre = [3.0, 1e39]\nradius = 0.5\n", "discs[0].centre[1]"),
        ("[[discs]]\ncentre = [3.0, 3.0]\nradius = 1e39\n", "discs[0].radius"),
        ("[[boxes]]\ncentre = [3.0, 3.0]\nsize = [1e39, 1.0]\n", "boxes[0].size[0]"),
        ("[[walls]]\nfrom = [3.0, 3.0]\nto = [4.0, 3.0]\nthickness = 3e38\n", "walls[4].thickness"),
        ("[[polygons]]\npoints = [[3.0, 3.0], [4.0, 3.0], [3.5, 1e39]]\n", "polygons[0].points[2][1]"),
        // Within range on each number, but reaching beyond it.
        ("[[boxes]]\ncentre = [990.0, 3.0]\nsize = [100.0, 1.0]\n", "boxes[0]"),
    ];
    for (extra, field) in cases {
        let e = refused(&format!("{base}{extra}"), MazeErrorKind::OutOfRange);
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
    }
    // A heading far out of range is wrapped, not fed to f32 as is.
    let far_heading = format!("{base}[[boxes]]\ncentre = [3.0, 3.0]\nsize = [1.0, 0.5]\nheading = 1e300\n");
    let m = parse(&far_heading).unwrap();
    let idio_sim::maze::SolidShape::Rect { heading, .. } = m.solids.last().unwrap().shape else { panic!() };
    assert!(heading.abs() <= std::f64::consts::PI);
    // Below the physics' resolution.
    let tiny = format!("{base}[[discs]]\ncentre = [3.0, 3.0]\nradius = 1e-30\n");
    assert_eq!(refused(&tiny, MazeErrorKind::NonPositive).field.as_deref(), Some("discs[0].radius"));
}

// ---- the grid work -----------------------------------------------------------------------

#[test]
fn worlds_beyond_the_f32_range_are_refused() {
    for max in ["[1e6, 1e6]", "[14000.0, 10000.0]"] {
        let text = m1_text().replace("max = [14.0, 10.0]", &format!("max = {max}"));
        let e = refused(&text, MazeErrorKind::OutOfRange);
        assert_eq!(e.field.as_deref(), Some("bounds.max[0]"), "{e}");
    }
}

#[test]
fn a_kilometre_world_is_checked_at_the_cost_of_its_walls() {
    // A few walls and a box inside: the closed-world check costs what they cost.
    let text = kilometre_room(common::KILOMETRE_WALLS);
    let m = parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.bounds.max, [500.0, 350.0]);
    // An open world: its free area is measured on a coarser grid.
    let course = m.check_course().unwrap();
    assert!(course.open_world() && course.free_area_fraction > 0.9, "{}", course.free_area_fraction);
    // A 0.5 m gap in the far east wall is still a way out.
    let east = "[[walls]]\nfrom = [500.05, -350.05]\nto = [500.05, 350.05]\nthickness = 0.1\n";
    assert!(text.contains(east));
    let gap = "[[walls]]\nfrom = [500.05, -350.05]\nto = [500.05, 100.0]\nthickness = 0.1\n\
               [[walls]]\nfrom = [500.05, 100.5]\nto = [500.05, 350.05]\nthickness = 0.1\n";
    let e = refused(&text.replace(east, gap), MazeErrorKind::OpenBoundary);
    assert!(e.message.contains("could leave"), "{e}");
    // A 0.2 m slit is not (the robot is 0.33 m wide).
    let slit = gap.replace("100.5", "100.2");
    parse(&text.replace(east, &slit)).unwrap_or_else(|e| panic!("{e}"));
    // With doors, the course check's grid still caps the bounds.
    let door = "[[walls]]\nfrom = [20.0, -350.0]\nto = [20.0, 10.0]\nthickness = 0.1\n\
                [[walls]]\nfrom = [20.0, 11.1]\nto = [20.0, 350.0]\nthickness = 0.1\n\
                [[doors]]\nopening = [[20.0, 10.05], [20.0, 11.05]]\nmarker = { centre = [20.0, 10.55], size = 0.3 }\n";
    let e = refused(&kilometre_room(door), MazeErrorKind::TooComplex);
    assert_eq!(e.field.as_deref(), Some("bounds"), "{e}");
    assert!(e.message.contains(&MAX_GRID_CELLS.to_string()), "{e}");
}

#[test]
fn a_closed_world_check_with_too_much_edge_stops_with_one_line() {
    // A 1900 m hall combed by 950 walls 1 m apart, each 1800 m long: about 680 km of edge
    // for the flood, far past the cap, refused in a few seconds.
    let mut walls = String::new();
    for k in 0..950 {
        let x = -950.0 + 2.0 * k as f64;
        walls.push_str(&format!("[[walls]]\nfrom = [{x}, -900.0]\nto = [{x}, 900.0]\nthickness = 0.1\n"));
    }
    let text = format!(
        "format = \"idiorust-maze\"\nversion = 1\n[bounds]\nmin = [-951.0, -951.0]\nmax = [951.0, 951.0]\n\
         [start]\nx = -949.0\ny = 0.0\nheading = 0.0\n\
         [[boxes]]\ncentre = [0.0, -951.0]\nsize = [1902.0, 0.1]\n[[boxes]]\ncentre = [0.0, 951.0]\nsize = [1902.0, 0.1]\n\
         [[boxes]]\ncentre = [-951.0, 0.0]\nsize = [0.1, 1902.0]\n[[boxes]]\ncentre = [951.0, 0.0]\nsize = [0.1, 1902.0]\n{walls}"
    );
    let e = refused(&text, MazeErrorKind::TooComplex);
    assert_eq!(e.field.as_deref(), Some("bounds"), "{e}");
    assert!(e.message.contains(&idio_sim::maze::MAX_CLOSURE_QUERIES.to_string()), "{e}");
    assert!(!e.to_string().contains('\n'));
}

#[test]
fn bench_open240_validates_as_an_open_world() {
    // Its load and course-check times are measured by `cargo bench -p idio-sim --bench maze`.
    let text = std::fs::read_to_string(mazes_dir().join("bench-open240.toml")).unwrap();
    let m = parse(&text).unwrap();
    assert!(m.check_course().unwrap().open_world());
}

#[test]
fn the_largest_accepted_world_is_checked() {
    let text = largest_room();
    let m = parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.check_course().unwrap().doors, 1);
}

// ---- the course --------------------------------------------------------------------------

#[test]
fn a_course_that_crosses_big_rooms_door_after_door_is_bounded() {
    // Two laps of four 10 m quadrants: well inside the search's budget, completable.
    let small = parse(&ring(20.0, 2)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(small.check_course().unwrap_or_else(|e| panic!("{e}")).doors, 8);
    // 32 laps of four 50 m quadrants: each door's stage floods a quarter of a 4-million-cell
    // grid again; the search stops at its budget and says so, naming the door it stopped at.
    let big = parse(&ring(100.0, 32)).unwrap_or_else(|e| panic!("{e}"));
    let e = big.check_course().expect_err("the search is cut at its budget");
    assert_eq!(e.kind, MazeErrorKind::TooComplex, "{e}");
    assert!(e.message.contains(&MAX_COURSE_VISITS.to_string()) && e.message.contains("--no-course-check"), "{e}");
    let door: usize =
        e.field.as_deref().and_then(|f| f.strip_prefix("doors[")?.strip_suffix(']')?.parse().ok()).unwrap();
    assert!((1..big.doors.len()).contains(&door), "{e}");
}

#[test]
fn the_shipped_mazes_pass_the_course_check() {
    for (name, _) in BUILTIN_MAZES {
        let m = builtin::builtin(name).unwrap().unwrap();
        let c = m.check_course().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(c.doors, m.doors.len());
        assert_eq!(c.open_world(), name.starts_with("bench"), "{name}");
        let line = c.describe();
        if c.open_world() {
            assert!(line.contains("open world") && line.contains("t_max"), "{line}");
        } else {
            assert!(line.contains(&format!("{} doors", c.doors)), "{line}");
        }
    }
}

#[test]
fn overlapping_doors_are_refused() {
    let same = format!(
        "{}\n[[doors]]\nopening = [[7.0, 8.0], [7.0, 9.0]]\nmarker = {{ centre = [7.0, 8.5], size = 0.3 }}\n",
        m1_text()
    );
    let e = refused(&same, MazeErrorKind::DoorOverlap);
    assert_eq!(e.field.as_deref(), Some("doors[3].opening"), "{e}");
    assert!(e.message.contains("door 3 (doors[2])"), "{e}");
    // Part of the same doorway.
    let part = format!(
        "{}\n[[doors]]\nopening = [[7.0, 3.2], [7.0, 4.0]]\nmarker = {{ centre = [7.0, 3.5], size = 0.3 }}\n",
        m1_text()
    );
    assert!(refused(&part, MazeErrorKind::DoorOverlap).message.contains("doors[0]"));
}

#[test]
fn a_box_filling_the_last_room_is_named() {
    let text = format!(
        "{}\n[[boxes]]\ncentre = [3.5, 7.5]\nsize = [6.8, 4.8]\n",
        m1_text().replace("[[boxes]]   # room D\ncentre = [3.5, 7.5]\nsize = [1.0, 0.6]\nheading = 0.3\n", "",)
    );
    let e = course_refused(&text);
    assert_eq!(e.field.as_deref(), Some("doors[2]"), "{e}");
    assert!(e.message.contains("door 3 of 3 cannot be passed"), "{e}");
    assert!(e.message.contains("boxes[5] is in the way"), "{e}");
}

#[test]
fn a_box_in_front_of_a_door_is_named() {
    // Across the approach to door 1, in room A, clear of the opening itself.
    let text = format!("{}\n[[boxes]]\ncentre = [6.4, 3.5]\nsize = [0.3, 1.6]\n", m1_text());
    let e = course_refused(&text);
    assert_eq!(e.field.as_deref(), Some("doors[0]"), "{e}");
    assert!(e.message.contains("door 1 of 3 cannot be reached from the start"), "{e}");
    assert!(e.message.contains("boxes[6] is in the way"), "{e}");
    // In the doorway itself: the door is not in a gap, and the box is named.
    let text = format!("{}\n[[boxes]]\ncentre = [7.0, 3.5]\nsize = [0.3, 0.3]\n", m1_text());
    let e = refused(&text, MazeErrorKind::DoorNotInGap);
    assert!(e.message.contains("blocked by boxes[6]"), "{e}");
}

#[test]
fn a_start_behind_door_1_is_found() {
    // The start in room B: door 1's far side is then room A, from which door 2 (B -> C)
    // cannot be reached.
    let text = m1_text().replace("x = 1.5\ny = 1.2", "x = 10.0\ny = 3.0");
    let e = course_refused(&text);
    assert_eq!(e.field.as_deref(), Some("doors[1]"), "{e}");
    assert!(e.message.contains("door 2 of 3 cannot be reached from door 1 (doors[0])"), "{e}");
}

#[test]
fn a_closing_wall_away_from_its_door_is_refused() {
    let text = m1_text().replace(
        "opening = [[7.0, 3.0], [7.0, 4.0]]\nmarker = { centre = [7.0, 3.5], size = 0.3 }",
        "opening = [[7.0, 3.0], [7.0, 4.0]]\nmarker = { centre = [7.0, 3.5], size = 0.3 }\nclosing = { from = [2.0, 2.0], to = [2.0, 3.0], thickness = 0.1 }",
    );
    let e = refused(&text, MazeErrorKind::ClosingNotAtDoor);
    assert_eq!(e.field.as_deref(), Some("doors[0].closing"), "{e}");
    // Half across the doorway is not across it either.
    let text = m1_text().replace(
        "opening = [[7.0, 3.0], [7.0, 4.0]]\nmarker = { centre = [7.0, 3.5], size = 0.3 }",
        "opening = [[7.0, 3.0], [7.0, 4.0]]\nmarker = { centre = [7.0, 3.5], size = 0.3 }\nclosing = { from = [7.0, 2.95], to = [7.0, 3.5], thickness = 0.1 }",
    );
    refused(&text, MazeErrorKind::ClosingNotAtDoor);
}

#[test]
fn a_start_inside_a_wall_is_reported_as_such() {
    // On the line of door 1's opening and inside the wall below it: the start is the fault,
    // not the door's sides.
    let text = m1_text().replace("x = 1.5\ny = 1.2", "x = 7.0\ny = 1.2");
    let e = refused(&text, MazeErrorKind::StartOverlaps);
    assert_eq!(e.field.as_deref(), Some("start"), "{e}");
    assert!(e.message.contains("inside walls[4]"), "{e}");
}

// ---- start poses -------------------------------------------------------------------------

#[test]
fn a_given_pose_outside_the_bounds_is_refused() {
    let m = builtin::builtin("m1").unwrap().map(Arc::new).unwrap();
    let mut sim = Simulation::new(Arc::clone(&m), SimParams::exact(), 0).unwrap();
    let e = sim.reset(0, Some(RobotPose::new(100.0, 100.0, 0.0))).err().unwrap();
    assert!(matches!(e, SimError::PoseOutside { .. }), "{e}");
    assert!(e.to_string().contains("outside the maze's bounds [0, 14] x [0, 10]"), "{e}");
    // Straddling the bounds' edge.
    assert!(matches!(sim.reset(0, Some(RobotPose::new(1.0, 0.1, 0.0))), Err(SimError::PoseOutside { .. })));
    assert!(matches!(sim.reset(0, Some(RobotPose::new(7.0, 1.0, 0.0))), Err(SimError::PoseBlocked { .. })));
    assert!(matches!(sim.place(RobotPose::new(-5.0, 2.0, 0.0)), Err(SimError::PoseOutside { .. })));
    sim.reset(0, Some(RobotPose::new(2.0, 2.0, 0.0))).unwrap();
}

#[test]
fn a_large_jitter_keeps_the_start_in_its_room() {
    let m = builtin::builtin("m1").unwrap().map(Arc::new).unwrap();
    let params = SimParams { pose_jitter_xy: 5.0, ..SimParams::default() };
    let mut moved = 0;
    for seed in 0..300 {
        let sim = Simulation::new(Arc::clone(&m), params, seed).unwrap();
        let p = sim.pose();
        for c in robot::footprint_corners(&p) {
            assert!(c[0] > 0.05 && c[0] < 6.95 && c[1] > 0.05 && c[1] < 4.95, "seed {seed}: {p:?} leaves room A");
        }
        assert!(sim.world().footprint_clear(&p), "seed {seed}: {p:?}");
        moved += usize::from((p.x - m.start.x).abs() > 0.5);
    }
    assert!(moved > 100, "the jitter was applied ({moved} of 300 moved by more than 0.5 m)");
    // A jitter larger than the room: no draw goes through door 1 into room B.
    let params = SimParams { pose_jitter_xy: 50.0, ..SimParams::default() };
    let door = &m.doors[0];
    let start_side = door.far_distance([m.start.x, m.start.y]) > 0.0;
    for seed in 0..2000 {
        let p = Simulation::new(Arc::clone(&m), params, seed).unwrap().pose();
        assert_eq!(door.far_distance([p.x, p.y]) > 0.0, start_side, "seed {seed}: {p:?} is past door 1");
        for c in robot::footprint_corners(&p) {
            assert!(c[0] > 0.05 && c[0] < 6.95 && c[1] > 0.05 && c[1] < 4.95, "seed {seed}: {p:?} leaves room A");
        }
    }
}

#[test]
fn the_default_jitter_never_comes_near_a_wall_in_the_shipped_mazes() {
    // The premise of "the jitter rule changes no run of the shipped mazes": every pose within
    // the default jitter of the start, and every pose on the way there, keeps the whole
    // footprint inside the bounds and farther than the sweep's contact distance from every
    // solid.
    let d = SimParams::default();
    let reach = CIRCUMSCRIBED_RADIUS + d.pose_jitter_xy * std::f64::consts::SQRT_2 + 0.01;
    for (name, _) in BUILTIN_MAZES {
        let m = builtin::builtin(name).unwrap().unwrap();
        let s = m.start;
        assert!(m.world().distance_to_solids([s.x, s.y], reach).is_none(), "{name}");
        let b = m.bounds;
        assert!(s.x - reach > b.min[0] && s.x + reach < b.max[0], "{name}");
        assert!(s.y - reach > b.min[1] && s.y + reach < b.max[1], "{name}");
    }
}

// ---- files -------------------------------------------------------------------------------

#[test]
fn an_unknown_name_lists_the_builtin_mazes() {
    let e = builtin::load("m9").err().unwrap();
    assert_eq!(e.kind, MazeErrorKind::Io);
    assert!(e.message.contains("not a built-in maze (m1, m2, bench-open20, bench-open240)"), "{e}");
    assert!(e.to_string().starts_with("m9: "), "{e}");
}

#[cfg(unix)]
#[test]
fn a_fifo_or_a_device_is_refused_without_blocking() {
    let dir = std::env::temp_dir().join(format!("idio-sim-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("maze.toml");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let e = Maze::load(&fifo).err().unwrap();
    assert!(e.message.contains("not a regular file"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let e = Maze::load("/dev/null").err().unwrap();
    assert!(e.message.contains("not a regular file"), "{e}");
    let e = Maze::load(mazes_dir()).err().unwrap();
    assert!(e.message.contains("a directory"), "{e}");
}

#[test]
fn the_wall_outline_is_the_collider() {
    // The corners the drawings get are where the simulator's wall is: a ray along a wall's
    // centre line ends exactly thickness/2 past its end point.
    let m = maze(&room(6.0, (1.0, 1.0, 0.0), "[[walls]]\nfrom = [2.0, 3.0]\nto = [4.0, 3.0]\nthickness = 0.2\n"));
    let wall = &m.solids[4].shape;
    let corners = wall.rect_corners().unwrap();
    let xs: Vec<f64> = corners.iter().map(|c| c[0]).collect();
    assert!((xs.iter().cloned().fold(f64::MAX, f64::min) - 1.9).abs() < 1e-12, "{corners:?}");
    let q = m.world().query();
    let hit = m.world().cast_ray(&q, [1.0, 3.0], [1.0, 0.0], 5.0).unwrap();
    assert!((1.0 + hit - 1.9).abs() < 1e-5, "{hit}");
    let hit = m.world().cast_ray(&q, [3.0, 4.0], [0.0, -1.0], 5.0).unwrap();
    assert!((4.0 - hit - 3.1).abs() < 1e-5, "{hit}");
}

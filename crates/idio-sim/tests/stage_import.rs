//! The Stage world importer on small worlds: both dialects, units, macros, blocks and
//! polygons, child poses, Stage's pixel rule, the warnings, and the round trip through the
//! maze format.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use idio_sim::geom::polygon_area;
use idio_sim::maze::stage::{self, Dialect};
use idio_sim::maze::{BoxSpec, SolidShape};
use idio_sim::{Maze, MazeErrorKind};

/// A fresh directory for one test's files, removed when the test ends.
fn dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("idiorust-stage-{name}-")).tempdir().unwrap()
}

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Reloading the exported file gives the same maze.
fn round_trip(imported: &stage::Imported) -> Maze {
    let maze = imported.to_maze().unwrap();
    let again = Maze::from_toml_str(&imported.to_toml(), "exported.toml").unwrap();
    assert_eq!(again.spec, maze.spec);
    assert_eq!(again.solids, maze.solids);
    maze
}

const ROOM2: &str = "\
# Stage 2.x: [x y a] poses, [x y] sizes, polygons, boundary on the model's edge
define map model ( color \"black\" boundary 1 )
map ( size [10 6] pose [5 3 0] bitmap \"white.png\" )
model (
  pose [3 3 90]
  size [1 2]
  polygons 1
  polygon[0].points 4
  polygon[0].point[0] [0 0]
  polygon[0].point[1] [4 0]
  polygon[0].point[2] [4 1]
  polygon[0].point[3] [0 1]
)
model ( pose [7 3 0] )
position ( pose [1.5 1.5 45] )
";

#[test]
fn stage_2_worlds_use_their_poses_sizes_and_polygons() {
    let tmp = dir("s2");
    let d = tmp.path();
    // An all-white bitmap: no wall pixels, so the map is its boundary alone.
    rgb_png(&d.join("white.png"), 10, 6, |_, _| [255, 255, 255]);
    let imported = stage::import_world(write(d, "room.world", ROOM2)).unwrap();
    assert_eq!(imported.dialect, Some(Dialect::Stage2));
    assert_eq!(imported.warnings.len(), 1);
    assert!(imported.warnings[0].contains(":3: map (model): its bitmap \"white.png\" has no wall pixels"));
    let f = &imported.file;
    // Stage 2.x draws the boundary on the edge: the strips lie outside the 10 x 6 m box.
    assert_eq!(f.boxes.len(), 5);
    assert!(close(f.bounds.min[0], -0.01) && close(f.bounds.max[0], 10.01) && close(f.bounds.max[1], 6.01));
    let left = f.boxes[0];
    assert!(close(left.centre[0], -0.005) && close(left.size[0], 0.01));
    // The polygon is scaled to the 1 x 2 m size and turned by 90 degrees: a box standing
    // 2 m along x and 1 m along y about (3, 3).
    assert_eq!(f.polygons.len(), 1);
    let p = &f.polygons[0].points;
    let (xs, ys): (Vec<f64>, Vec<f64>) = p.iter().map(|q| (q[0], q[1])).unzip();
    let span = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
    assert!(close(span(&xs), 2.0) && close(span(&ys), 1.0), "{p:?}");
    // A model without polygons is its default body: a 1 m box (Stage 2.x's default size).
    let default = f.boxes[4];
    assert_eq!(default.centre, [7.0, 3.0]);
    assert_eq!(default.size, [1.0, 1.0]);
    assert!(close(f.start.heading, std::f64::consts::FRAC_PI_4));
    round_trip(&imported);
}

#[test]
fn units_macros_blocks_and_child_poses() {
    let tmp = dir("s4");
    let d = tmp.path();
    let text = "\
unit_length \"cm\"
unit_angle \"radians\"
define floor model ( boundary 1 noblocks 1 )
define wallbox model ( size [100 50 10] )
floor ( size [800 600 50] pose [400 300 0 0] )
model (
  pose [200 300 0 1.5707963267948966]
  size [50 50 10]
  # an L-shaped block, concave: cut into triangles of the same area
  block ( points 6 point[0] [0 0] point[1] [2 0] point[2] [2 1] point[3] [1 1] point[4] [1 2] point[5] [0 2] z [0 1] )
  wallbox ( pose [100 0 0 0] )
)
position ( pose [600 300 0 3] ranger ( ) )
model ( pose [700 500 0 0] size [20 20 10] ranger_return -1 )
camera ( pose [700 100 0 0] )
";
    let imported = stage::import_world(write(d, "units.world", text)).unwrap();
    assert_eq!(imported.dialect, Some(Dialect::Stage34));
    let f = &imported.file;
    // The floor: 8 x 6 m with Stage 3-4's strips just inside its edge.
    assert!(close(f.bounds.min[0], 0.0) && close(f.bounds.max[0], 8.0) && close(f.bounds.max[1], 6.0));
    let inside: Vec<&BoxSpec> = f.boxes.iter().filter(|b| close(b.size[0], 0.01) || close(b.size[1], 0.01)).collect();
    assert_eq!(inside.len(), 4);
    assert!(inside.iter().any(|b| close(b.centre[0], 0.005)));
    // The L block: 0.5 x 0.5 m, three quarters filled.
    let area: f64 = f.polygons.iter().map(|p| polygon_area(&p.points).abs()).sum();
    assert!(close(area, 0.75 * 0.25), "{area}");
    // The child wallbox sits 1 m along its parent's x axis, which points up (+y): at (2, 4).
    let child = f.boxes.iter().find(|b| close(b.size[0], 1.0) && close(b.size[1], 0.5)).unwrap();
    assert!(close(child.centre[0], 2.0) && close(child.centre[1], 4.0), "{child:?}");
    assert!(close(child.heading, std::f64::consts::FRAC_PI_2));
    assert!(close(f.start.x, 6.0) && close(f.start.heading, 3.0));
    // The zone and the camera are listed; the robot's own ranger is part of the robot.
    assert_eq!(imported.warnings.len(), 2, "{:?}", imported.warnings);
    assert!(
        imported.warnings[0].contains(":14: model not imported: transparent to range sensors"),
        "{:?}",
        imported.warnings
    );
    assert!(imported.warnings[1].contains(":15: camera not imported: a device outside a robot"));
    round_trip(&imported);
}

#[test]
fn a_world_without_a_robot_gets_a_start_and_says_so() {
    let tmp = dir("norobot");
    let d = tmp.path();
    let imported =
        stage::import_world(write(d, "empty.world", "model ( size [4 4 1] boundary 1 bitmap \"none.png\" )\n"));
    let e = imported.err().unwrap();
    assert_eq!((e.kind, e.line), (MazeErrorKind::BadBitmap, Some(1)));
    let world = write(
        d,
        "box.world",
        "define floorplan model ( boundary 1 )\nfloorplan ( size [4 4 1] noblocks 1 )\nmodel ( pose [1 0 0 0] size [0.5 0.5 1] )\n",
    );
    let imported = stage::import_world(world).unwrap();
    assert!(imported.warnings[0].starts_with("the world has no robot (position model): the start is placed at"));
    let maze = round_trip(&imported);
    assert!(maze.start.x < 0.0, "the start keeps away from the box: {:?}", maze.start);
}

/// An 8-bit RGB PNG from a closure of (x, y) -> [r, g, b].
fn rgb_png(path: &Path, w: u32, h: u32, px: impl Fn(u32, u32) -> [u8; 3]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().unwrap();
    let mut data = Vec::new();
    for y in 0..h {
        for x in 0..w {
            data.extend_from_slice(&px(x, y));
        }
    }
    writer.write_image_data(&data).unwrap();
}

#[test]
fn the_pixel_rule_is_stages_first_sample_and_the_bitmap_box_fills_the_size() {
    let tmp = dir("rgb");
    let d = tmp.path();
    // A 40 x 40 image: a red pixel (first sample 255: free for Stage though dark in grey), a
    // 127-grey pixel (a wall), a blue pixel (first sample 0: a wall), white elsewhere.
    rgb_png(&d.join("rgb.png"), 40, 40, |x, y| match (x, y) {
        (2, 2) => [255, 0, 0],
        (3, 7) => [127, 127, 127],
        (6, 4) => [0, 0, 255],
        _ => [255, 255, 255],
    });
    let world = write(
        d,
        "rgb.world",
        "model ( pose [0 0 0 0] size [4 3 1] bitmap \"rgb.png\" boundary 1 )\nposition ( pose [0 0.2 0 0] )\n",
    );
    let imported = stage::import_world(&world).unwrap();
    let f = &imported.file;
    assert_eq!(f.boxes.len(), 6, "two wall pixels and four boundary strips");
    // The wall pixels' bounding box (columns 3-6, rows 4-7) is what fills the 4 x 3 m size.
    let (a, b) = (f.boxes[0], f.boxes[1]);
    assert!(close(a.size[0], 1.0) && close(a.size[1], 0.75), "{a:?}");
    assert!(close(a.centre[0], 1.5) && close(a.centre[1], 1.125), "{a:?}"); // row 4, column 6
    assert!(close(b.centre[0], -1.5) && close(b.centre[1], -1.125), "{b:?}"); // row 7, column 3
    // The same image imported directly: the whole image at 0.1 m a pixel from (1, 2).
    let direct = stage::import_png(d.join("rgb.png"), 0.1, [1.0, 2.0]).unwrap();
    let walls: Vec<BoxSpec> = direct.file.boxes.iter().copied().filter(|b| close(b.size[0], 0.1)).collect();
    assert_eq!(walls.len(), 2);
    assert!(close(walls[0].centre[0], 1.65) && close(walls[0].centre[1], 5.55), "{:?}", walls[0]);
    assert!(close(walls[1].centre[0], 1.35) && close(walls[1].centre[1], 5.25), "{:?}", walls[1]);
    assert!(close(direct.file.bounds.min[0], 1.0) && close(direct.file.bounds.min[1], 2.0));
    assert!(close(direct.file.bounds.max[0], 5.0) && close(direct.file.bounds.max[1], 6.0));
    let maze = round_trip(&direct);
    assert!(maze.solids.iter().all(|s| matches!(s.shape, SolidShape::Rect { .. })));
    assert!(stage::import_png(d.join("rgb.png"), 0.0, [0.0, 0.0]).is_err());
}

#[test]
fn validation_errors_point_at_the_stage_model() {
    let tmp = dir("place");
    let d = tmp.path();
    let world = write(d, "tight.world", "model ( size [10 10 1] boundary 1 )\n\nposition ( pose [0 0 0 0] )\n");
    // The robot stands inside the 10 m default body of the first model: the world imports
    // with a warning and no start pose, and needs one given.
    let imported = stage::import_world(&world).unwrap();
    let shown = world.display().to_string();
    assert!(imported.no_start.is_some());
    let warning = imported.warnings.iter().find(|w| w.contains("no start pose")).unwrap();
    assert!(warning.starts_with(&format!("{shown}:3: the pose (0, 0, heading 0.0000) of position ")), "{warning}");
    assert!(warning.contains("on the geometry (boxes[0], from model at ") && warning.contains("--start"), "{warning}");
    let e = imported.to_maze().err().unwrap();
    assert_eq!(e.kind, MazeErrorKind::StartOverlaps);
    assert_eq!((e.file.as_str(), e.line, e.field.as_deref()), (shown.as_str(), Some(3), Some("start")), "{e}");
    assert!(e.message.contains("the world has no start pose") && e.message.contains("pass --start X Y HEADING"), "{e}");
    assert!(!e.to_string().contains('\n'));
    // The exported file says so.
    assert!(imported.to_toml().contains("# The world has no start pose"));
    let world = write(d, "open.world", "model ( pose [0 0 0 0] size [1 1 1] )\nposition ( pose [3 0 0 0] )\n");
    let e = Maze::load(&world).err().unwrap();
    assert_eq!(e.kind, MazeErrorKind::StartOutside, "{e}");
    assert!(e.message.contains("outside the imported geometry's bounds") && e.message.contains("--start"), "{e}");
}

#[test]
fn a_given_start_is_validated_and_used() {
    let tmp = dir("given_start");
    let d = tmp.path();
    let world =
        write(d, "tight.world", "model ( size [10 10 1] boundary 1 noblocks 1 )\n\nposition ( pose [9 0 0 0] )\n");
    let shown = world.display().to_string();
    // The robot is outside the 10 m room; a start inside it is used instead.
    assert!(Maze::load(&world).is_err());
    let options = stage::ImportOptions::default();
    let maze = Maze::load_with_start(&world, options, Some([1.0, -2.0, 0.5])).unwrap();
    assert_eq!((maze.start.x, maze.start.y, maze.start.theta), (1.0, -2.0, 0.5));
    let mut imported = stage::import_world(&world).unwrap();
    imported.set_start([1.0, -2.0, 0.5]);
    let reloaded = Maze::from_toml_str(&imported.to_toml(), "again.toml").unwrap();
    assert_eq!((reloaded.start.x, reloaded.start.y), (1.0, -2.0));
    // Bad starts: one line each, naming the world and the start given.
    for (start, kind, what) in [
        ([f64::NAN, 0.0, 0.0], MazeErrorKind::NonFinite, "start.x"),
        ([0.0, 0.0, f64::INFINITY], MazeErrorKind::NonFinite, "start.heading"),
        ([7.0, 0.0, 0.0], MazeErrorKind::StartOutside, "start"),
        ([4.9, 0.0, 0.0], MazeErrorKind::StartOverlaps, "start"),
    ] {
        let e = Maze::load_with_start(&world, options, Some(start)).err().unwrap();
        assert_eq!((e.kind, e.field.as_deref(), e.file.as_str()), (kind, Some(what), shown.as_str()), "{e}");
        assert!(e.message.ends_with("(the start given)") && !e.to_string().contains('\n'), "{e}");
    }
    // A maze file's start is replaced the same way.
    let m1 = idio_sim::builtin::load_with_start("m1", options, Some([1.5, 1.5, 0.0])).unwrap();
    assert_eq!((m1.start.x, m1.start.y), (1.5, 1.5));
    let e = idio_sim::builtin::load_with_start("m1", options, Some([-5.0, 1.5, 0.0])).err().unwrap();
    assert_eq!(e.kind, MazeErrorKind::StartOutside, "{e}");
}

#[test]
fn devices_without_geometry_are_skipped_with_a_warning() {
    let tmp = dir("devices");
    let d = tmp.path();
    let text = "model ( size [10 10 1] boundary 1 noblocks 1 )\n\
                energy ( pose [1 1 0 0] )\n\
                blobfinder ( )\n\
                fiducial ( )\n\
                position ( pose [0 0 0 0] )\n";
    let world = write(d, "devices.world", text);
    let shown = world.display().to_string();
    let imported = stage::import_world(&world).unwrap();
    for (line, kind) in [(2, "energy"), (3, "blobfinder"), (4, "fiducial")] {
        let prefix = format!("{shown}:{line}: {kind} not imported: ");
        assert!(imported.warnings.iter().any(|w| w.starts_with(&prefix)), "{prefix} in {:?}", imported.warnings);
    }
    assert_eq!(imported.file.boxes.len(), 4);
    imported.to_maze().unwrap();
    // A word that is no Stage type is still an error.
    let world = write(d, "puck.world", "model ( size [10 10 1] boundary 1 noblocks 1 )\npuck ( )\n");
    let e = stage::import_world(&world).err().unwrap();
    assert_eq!((e.kind, e.line), (MazeErrorKind::UnknownModel, Some(2)), "{e}");
    assert!(e.message.contains("unknown model type or macro `puck`"), "{e}");
}

#[test]
fn a_kilometre_floorplan_imports() {
    let tmp = dir("kilometre");
    let d = tmp.path();
    // 1000 m x 700 m with a few walls inside (blocks), as Stage's SFU.world and large.world.
    let text = "model ( size [1000 700 1] boundary 1 noblocks 1 )\n\
                model ( pose [-200 0 0 0] size [0.2 300 1] )\n\
                model ( pose [100 100 0 30] size [400 0.5 1] )\n\
                model ( pose [300 -200 0 0] size [50 50 1] )\n\
                position ( pose [-450 -300 0 0] )\n";
    let world = write(d, "large.world", text);
    let maze = Maze::load(&world).unwrap();
    assert_eq!(maze.bounds.max, [500.0, 350.0]);
    assert_eq!(maze.solids.len(), 7);
    // Without its east strip, the robot could leave.
    let open = text.replace("boundary 1 noblocks 1", "noblocks 1");
    let open = format!(
        "{open}model ( pose [0 349.9 0 0] size [1000 0.1 1] )\nmodel ( pose [0 -349.9 0 0] size [1000 0.1 1] )\nmodel ( pose [-499.9 0 0 0] size [0.1 700 1] )\n"
    );
    let world = write(d, "open.world", &open);
    let e = Maze::load(&world).err().unwrap();
    assert_eq!(e.kind, MazeErrorKind::OpenBoundary, "{e}");
    assert!(e.message.contains("could leave"), "{e}");
}

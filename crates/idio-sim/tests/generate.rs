//! The maze generator: every output loads, reloads to the identical maze and passes the
//! course check; the same spec gives the same bytes; the counts asked for hold; bad specs are
//! refused naming the field.

use idio_sim::generate::{GeneratorSpec, Layout, Obstacles, generate};
use idio_sim::maze::SolidKind;
use idio_sim::{Maze, MazeErrorKind};

fn spec(layout: Layout, rooms: usize, seed: u64) -> GeneratorSpec {
    GeneratorSpec {
        name: format!("gen-{}-{rooms}-s{seed}", layout.name()),
        layout,
        rooms,
        obstacles: Obstacles::Count(2 * rooms),
        seed,
        ..GeneratorSpec::default()
    }
}

fn layouts() -> [(Layout, usize); 4] {
    [(Layout::Chain, 4), (Layout::Ring, 6), (Layout::Ring, 8), (Layout::Grid, 6)]
}

#[test]
fn every_output_loads_reloads_and_passes_the_course_check() {
    for (layout, rooms) in layouts() {
        for seed in 0..50 {
            let s = spec(layout, rooms, seed);
            let (text, maze) = generate(&s).unwrap_or_else(|e| panic!("{layout:?} seed {seed}: {e}"));
            let again = Maze::from_toml_str(&text, "again").unwrap_or_else(|e| panic!("{layout:?} {seed}: {e}"));
            assert_eq!(again.spec, maze.spec, "{layout:?} seed {seed}: reloads to another maze");
            let course = again.check_course().unwrap_or_else(|e| panic!("{layout:?} seed {seed}: {e}"));
            assert_eq!(course.doors, rooms - 1, "{layout:?} seed {seed}");
            assert_eq!(maze.obstacle_count(), 2 * rooms, "{layout:?} seed {seed}");
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_seeds_differ() {
    for (layout, rooms) in layouts() {
        let (a, _) = generate(&spec(layout, rooms, 7)).unwrap();
        let (b, _) = generate(&spec(layout, rooms, 7)).unwrap();
        assert_eq!(a, b, "{layout:?}");
        let mut other = spec(layout, rooms, 8);
        other.name = spec(layout, rooms, 7).name;
        let (c, _) = generate(&other).unwrap();
        assert_ne!(a, c, "{layout:?}: seeds 7 and 8 gave the same maze");
    }
}

#[test]
fn rooms_doors_and_kinds_hold() {
    // A 3 x 4 grid: 12 rooms, 11 doors, walls on 5 vertical and 4 horizontal lines.
    let s = GeneratorSpec { layout: Layout::Grid, rooms: 12, rows: Some(3), ..spec(Layout::Grid, 12, 1) };
    let (_, maze) = generate(&s).unwrap();
    assert_eq!(maze.doors.len(), 11);
    let b = maze.bounds;
    assert!(b.max[0] - b.min[0] >= 4.0 * 4.0 - 1e-9 && b.max[0] - b.min[0] <= 4.0 * 6.0 + 1e-9);
    assert!(b.max[1] - b.min[1] >= 3.0 * 4.0 - 1e-9 && b.max[1] - b.min[1] <= 3.0 * 6.0 + 1e-9);
    // Only discs when only discs are asked for; every kind with the default mix.
    let discs = GeneratorSpec { kinds: [0.0, 1.0, 0.0], ..spec(Layout::Chain, 3, 2) };
    let (_, maze) = generate(&discs).unwrap();
    assert!(maze.solids.iter().filter(|s| s.kind != SolidKind::Wall).all(|s| s.kind == SolidKind::Disc));
    assert_eq!(maze.obstacle_count(), 6);
    let mixed = GeneratorSpec { obstacles: Obstacles::Count(30), ..spec(Layout::Grid, 6, 3) };
    let (_, maze) = generate(&mixed).unwrap();
    for kind in [SolidKind::Box, SolidKind::Disc, SolidKind::Polygon] {
        assert!(maze.solids.iter().any(|s| s.kind == kind), "no {kind:?} among 30 obstacles");
    }
    // Each doorway has its marker at the opening's midpoint, 0.3 m, and the given width.
    let wide = GeneratorSpec { door_width: 1.4, ..spec(Layout::Ring, 4, 4) };
    let (_, maze) = generate(&wide).unwrap();
    for d in &maze.spec.doors {
        let [p, q] = d.opening;
        assert!(((p[0] - q[0]).hypot(p[1] - q[1]) - 1.4).abs() < 1e-6);
        assert!((d.marker.centre[0] - (p[0] + q[0]) / 2.0).abs() < 1e-3);
        assert!((d.marker.centre[1] - (p[1] + q[1]) / 2.0).abs() < 1e-3);
        assert_eq!(d.marker.size, 0.3);
    }
}

#[test]
fn the_free_fraction_falls_with_the_obstacle_count_and_meets_a_target() {
    let fraction = |n: usize| {
        let s = GeneratorSpec { obstacles: Obstacles::Count(n), ..spec(Layout::Chain, 3, 5) };
        generate(&s).unwrap().1.check_course().unwrap().free_area_fraction
    };
    let fs: Vec<f64> = [0, 6, 12, 24].into_iter().map(fraction).collect();
    assert!(fs.windows(2).all(|w| w[1] < w[0]), "{fs:?}");
    for target in [0.6, 0.5] {
        let s = GeneratorSpec { obstacles: Obstacles::FreeFraction(target), ..spec(Layout::Grid, 4, 6) };
        let f = generate(&s).unwrap().1.check_course().unwrap().free_area_fraction;
        assert!((f - target).abs() <= 0.03, "target {target}, got {f}");
    }
}

#[test]
fn bad_specs_name_the_field() {
    let base = spec(Layout::Chain, 4, 0);
    let cases: Vec<(GeneratorSpec, &str)> = vec![
        (GeneratorSpec { rooms: 1, ..base.clone() }, "rooms"),
        (GeneratorSpec { layout: Layout::Ring, rooms: 5, ..base.clone() }, "rooms"),
        (GeneratorSpec { rooms: 65, ..base.clone() }, "rooms"),
        (GeneratorSpec { layout: Layout::Grid, rooms: 6, rows: Some(4), ..base.clone() }, "rows"),
        (GeneratorSpec { rows: Some(2), ..base.clone() }, "rows"),
        (GeneratorSpec { room_size: [2.0, 5.0], ..base.clone() }, "room_size"),
        (GeneratorSpec { room_size: [6.0, 5.0], ..base.clone() }, "room_size"),
        (GeneratorSpec { room_size: [f64::NAN, 5.0], ..base.clone() }, "room_size"),
        (GeneratorSpec { rooms: 64, room_size: [20.0, 20.0], ..base.clone() }, "room_size"),
        (GeneratorSpec { door_width: 0.5, ..base.clone() }, "door_width"),
        (GeneratorSpec { door_width: 3.0, ..base.clone() }, "door_width"),
        (GeneratorSpec { obstacles: Obstacles::Count(100_000), ..base.clone() }, "obstacles"),
        (GeneratorSpec { obstacles: Obstacles::FreeFraction(1.5), ..base.clone() }, "free_fraction"),
        (GeneratorSpec { obstacles: Obstacles::FreeFraction(0.99), ..base.clone() }, "free_fraction"),
        (GeneratorSpec { kinds: [0.0, 0.0, 0.0], ..base.clone() }, "kinds"),
        (GeneratorSpec { kinds: [1.0, -1.0, 0.0], ..base.clone() }, "kinds"),
        (GeneratorSpec { name: " ".into(), ..base.clone() }, "name"),
        (GeneratorSpec { seed: u64::MAX, ..base.clone() }, "seed"),
        (GeneratorSpec { rooms: 2, obstacles: Obstacles::Count(2000), ..base.clone() }, "obstacles"),
    ];
    for (s, field) in cases {
        let e = generate(&s).expect_err(field);
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
        assert!(e.to_string().contains(&format!("field `{field}`")), "{e}");
    }
}

#[test]
fn an_impossible_course_is_an_error_not_a_hang() {
    // Rooms too small to hold many obstacles: every draw fails the same way, bounded.
    let s = GeneratorSpec { room_size: [3.0, 3.0], door_width: 0.75, ..spec(Layout::Chain, 2, 0) };
    let s = GeneratorSpec { obstacles: Obstacles::Count(40), ..s };
    let e = generate(&s).unwrap_err();
    assert!(matches!(e.kind, MazeErrorKind::OutOfRange | MazeErrorKind::CourseBlocked), "{e}");
}

#[test]
fn dense_specs_pass_the_course_check_or_fail_in_bounded_draws() {
    // Small rooms crowded with obstacles: many draws are refused by the course check and
    // redrawn; whatever comes out passes it, and what does not is an error naming the amount.
    let (mut ok, mut refused) = (0, 0);
    for seed in 0..20 {
        let s = GeneratorSpec {
            room_size: [4.0, 4.5],
            obstacles: Obstacles::Count(18),
            kinds: [1.0, 0.0, 1.0],
            ..spec(Layout::Chain, 4, seed)
        };
        match generate(&s) {
            Ok((text, _)) => {
                Maze::from_toml_str(&text, "dense").unwrap().check_course().unwrap();
                ok += 1;
            }
            Err(e) => {
                assert_eq!(e.field.as_deref(), Some("obstacles"), "{e}");
                refused += 1;
            }
        }
    }
    assert!(ok > 0, "no dense maze came out ({refused} refused)");
}

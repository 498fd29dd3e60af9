//! Every maze in `mazes/` loads, is closed and is solvable by the robot's footprint; M2 is
//! harder than M1 by construction (more rooms, more obstacles, less free space).

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use idio_sim::Maze;
use idio_sim::maze::solvability;

fn mazes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mazes")
}

fn load(name: &str) -> Maze {
    Maze::load(mazes_dir().join(name)).unwrap()
}

#[test]
fn every_maze_is_solvable() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(mazes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 4, "{names:?}");
    for path in names {
        let maze = Maze::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let s = solvability::check(&maze).expect("the search fits its budget");
        println!("{}: doors {}, stages {:?}, free {:.3}", maze.name, maze.doors.len(), s.reached, s.free_area_fraction);
        assert!(s.solvable(), "{}: blocked at door {:?}", path.display(), s.blocked_at);
        assert_eq!(s.reached.len(), maze.doors.len() + 1, "{}", path.display());
        assert!(s.reached.iter().all(|&n| n > 0));
    }
}

#[test]
fn m2_is_harder_than_m1() {
    let (m1, m2) = (load("m1.toml"), load("m2.toml"));
    let rooms = |m: &Maze| m.doors.len() + 1;
    assert!(rooms(&m2) > rooms(&m1));
    assert!(m2.obstacle_count() > m1.obstacle_count());
    let fraction = |m: &Maze| solvability::check(m).expect("the search fits its budget").free_area_fraction;
    let (f1, f2) = (fraction(&m1), fraction(&m2));
    println!("free-area fraction: M1 {f1:.3}, M2 {f2:.3}");
    assert!(f2 < f1);
}

#[test]
fn a_blocked_door_is_found() {
    // Put a box in M1's first doorway's approach: the search must fail at door 0.
    let text = std::fs::read_to_string(mazes_dir().join("m1.toml")).unwrap();
    let text = format!("{text}\n[[boxes]]\ncentre = [6.4, 3.5]\nsize = [0.3, 1.6]\n");
    let maze = Maze::from_toml_str(&text, "blocked.toml").unwrap();
    let s = solvability::check(&maze).expect("the search fits its budget");
    assert_eq!(s.blocked_at, Some(0));
}

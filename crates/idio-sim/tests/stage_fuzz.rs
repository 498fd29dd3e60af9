//! Random byte mutations of Stage worlds (Stage's own `cave.world`, which pulls in its
//! includes and its bitmap, and a Stage 2.x world with polygons) must each import or be
//! refused with a `MazeError`, never panic; an import that succeeds must validate or be
//! refused the same way. proptest shrinks and prints a failing case.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use idio_sim::maze::stage::{self, syntax::Disk};
use proptest::prelude::*;

fn cave() -> (PathBuf, Vec<u8>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/stage_cave/cave.world");
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

const STAGE2: &str = "\
define map model ( boundary 1 )
map ( size [12 8] pose [0 0 0] polygons 2
  polygon[0].points 3 polygon[0].point[0] [0 0] polygon[0].point[1] [1 0] polygon[0].point[2] [0 1]
  polygon[1].points 4 polygon[1].point[0] [2 2] polygon[1].point[1] [3 2] polygon[1].point[2] [3 3] polygon[1].point[3] [2.5 2.2]
)
model ( pose [3 2 30] size [0.5 0.5] )
position ( pose [-4 -2 0] laser ( ) )
";

/// Bytes that matter to the grammar, and a few that do not belong in a world.
const ALPHABET: &[u8] = b"()[]\"#\n\r -+.0123456789eEmodelsizeposebitmapincludedefine\0\xff,{";

#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let byte = prop_oneof![prop::sample::select(ALPHABET), any::<u8>()];
    prop_oneof![
        (any::<usize>(), byte.clone()).prop_map(|(i, b)| Edit::Replace(i, b)),
        (any::<usize>(), byte).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let n = bytes.len().max(1);
        match *e {
            Edit::Replace(i, b) if !bytes.is_empty() => bytes[i % n] = b,
            Edit::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), b),
            Edit::Delete(i) if !bytes.is_empty() => {
                bytes.remove(i % n);
            }
            Edit::Truncate(i) => bytes.truncate(i % n),
            _ => {}
        }
    }
    bytes
}

fn check(path: &std::path::Path, bytes: &[u8]) {
    if let Ok(imported) = stage::import_world_from(&mut Disk, path, bytes) {
        let _ = imported.to_toml();
        if let Err(e) = imported.to_maze() {
            assert!(!e.file.is_empty(), "{e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, ..ProptestConfig::default() })]

    #[test]
    fn mutated_cave_worlds_never_panic(edits in prop::collection::vec(edit(), 1..8)) {
        let (path, bytes) = cave();
        check(&path, &apply(bytes, &edits));
    }

    #[test]
    fn mutated_stage_2_worlds_never_panic(edits in prop::collection::vec(edit(), 1..8)) {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/stage_cave/stage2.world");
        check(&path, &apply(STAGE2.as_bytes().to_vec(), &edits));
    }
}

#[test]
fn huge_tiny_and_degenerate_numbers_are_refused_not_panicked_on() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/stage_cave/odd.world");
    let huge = "1".repeat(60);
    let worlds = [
        format!("model ( size [{huge} 1 1] boundary 1 )\n"),
        format!("model ( pose [{huge} 0 0 0] size [1 1 1] )\nmodel ( pose [-{huge} 0 0 0] )\n"),
        "model ( size [0.00000000001 0.00000000001 1] boundary 1 )\n".into(),
        "model ( size [4 4 1] block ( points 3 point[0] [0 0] point[1] [0 0] point[2] [0 0] ) )\n".into(),
        "model ( size [4 4 1] block ( points 2 point[0] [0 0] point[1] [1 1] ) )\n".into(),
        format!("model ( size [4 4 1] polygons {huge} )\n"),
        "model ( size [4 4 1] block ( points 3 point[0] [0 0] ) )\nposition ( )\n".into(),
    ];
    for text in &worlds {
        let result = stage::import_world_from(&mut Disk, &path, text.as_bytes()).and_then(|i| i.to_maze());
        assert!(result.is_err(), "{text}");
    }
}

#[test]
fn the_unmutated_worlds_import() {
    let (path, bytes) = cave();
    assert!(stage::import_world_from(&mut Disk, &path, &bytes).unwrap().to_maze().is_ok());
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/stage_cave/stage2.world");
    let imported = stage::import_world_from(&mut Disk, &path, STAGE2.as_bytes()).unwrap();
    assert_eq!(imported.file.polygons.len(), 3, "a triangle and a concave quadrilateral in two triangles");
    assert!(imported.to_maze().is_ok());
}

//! The mazes shipped with idiorust, compiled in so they are there wherever the library is
//! (a wheel, a binary), by name.

use std::path::Path;

use crate::error::{MazeError, MazeErrorKind};
use crate::maze::Maze;
use crate::maze::stage::ImportOptions;

/// (name, TOML text) of every built-in maze.
pub const BUILTIN_MAZES: [(&str, &str); 4] = [
    ("m1", include_str!("../../../mazes/m1.toml")),
    ("m2", include_str!("../../../mazes/m2.toml")),
    ("bench-open20", include_str!("../../../mazes/bench-open20.toml")),
    ("bench-open240", include_str!("../../../mazes/bench-open240.toml")),
];

/// The built-in names.
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    BUILTIN_MAZES.iter().map(|(name, _)| *name)
}

/// A built-in maze by name (`m1`, `m2`, `bench-open20`, `bench-open240`), if there is one.
pub fn builtin(name: &str) -> Option<Result<Maze, MazeError>> {
    BUILTIN_MAZES.iter().find(|(n, _)| *n == name).map(|(n, text)| Maze::from_toml_str(text, &format!("{n}.toml")))
}

/// A built-in maze by name, or else a maze file at that path. A name that is neither is
/// refused with the list of built-in names.
pub fn load(name_or_path: impl AsRef<Path>) -> Result<Maze, MazeError> {
    load_with(name_or_path, ImportOptions::default())
}

/// [`load`], a Stage world read with `options` (files outside its folder).
pub fn load_with(name_or_path: impl AsRef<Path>, options: ImportOptions) -> Result<Maze, MazeError> {
    load_with_start(name_or_path, options, None)
}

/// [`load_with`] with the start pose `start` (x, y, heading in radians) instead of the
/// maze's ([`Maze::load_with_start`]).
pub fn load_with_start(
    name_or_path: impl AsRef<Path>,
    options: ImportOptions,
    start: Option<[f64; 3]>,
) -> Result<Maze, MazeError> {
    let path = name_or_path.as_ref();
    if let Some(maze) = path.to_str().and_then(builtin) {
        return match start {
            Some(start) => maze?.with_start(start),
            None => maze,
        };
    }
    if std::fs::symlink_metadata(path).is_err() {
        let names: Vec<&str> = builtin_names().collect();
        return Err(MazeError::new(
            MazeErrorKind::Io,
            &path.display().to_string(),
            None,
            None,
            format!("no such maze: not a built-in maze ({}) and no file of that name", names.join(", ")),
        ));
    }
    Maze::load_with_start(path, options, start)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_builtin_is_the_file_in_mazes() {
        for (name, text) in BUILTIN_MAZES {
            let path = format!("{}/../../mazes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
            assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{name}");
            assert!(builtin(name).unwrap().is_ok(), "{name}");
        }
        assert!(builtin("m3").is_none());
        let e = load("m3").err().unwrap();
        assert!(e.message.contains("m1, m2, bench-open20, bench-open240"), "{e}");
    }
}

#![allow(clippy::unwrap_used)]
//! Paratope files that are not paratopes: errors name the file, line and column, never
//! repeat the file's text, and refuse what is not a regular file or is too large.

use idio_core::Paratope;

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("idio-core-paratope-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_foreign_text_file_is_not_echoed() {
    let secret = "root:x:0:0:root:/root:/bin/bash";
    let text = format!("# a comment\n\n  {secret}\n");
    let e = Paratope::parse("passwd", &text).unwrap_err().to_string();
    assert_eq!(e, "passwd, line 3: value 1 (column 3) is not a number");
    let e = Paratope::parse("f", "0.5,0.5\u{3000}zz").unwrap_err().to_string();
    assert_eq!(e, "f, line 1: value 3 (column 9) is not a number");
    let e = Paratope::parse("f", &format!("{} 0.5", ["0.5"; 8].join(" "))).unwrap_err().to_string();
    assert_eq!(e, "f, line 1: more than 8 values (one per antigen; value 9 at column 33)");
}

#[test]
fn files_that_are_not_regular_are_refused() {
    let dir = temp_dir("dir");
    let e = Paratope::load(&dir).unwrap_err().to_string();
    assert!(e.contains(&dir.display().to_string()) && e.contains("a directory"), "{e}");
    #[cfg(unix)]
    {
        // /dev/zero would be read forever without the check.
        let e = Paratope::load(std::path::Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("not a regular file"), "{e}");
        let fifo = dir.join("fifo");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().map(|s| s.success());
        if made.unwrap_or(false) {
            let e = Paratope::load(&fifo).unwrap_err().to_string(); // must not block
            assert!(e.contains("not a regular file"), "{e}");
            // Named as a string (the CLI's and plans' way), it is refused as what it is.
            let e = Paratope::from_name_or_path(fifo.to_str().unwrap()).unwrap_err().to_string();
            assert!(e.contains("not a regular file") && !e.contains("unknown paratope"), "{e}");
        }
        let e = Paratope::from_name_or_path("/dev/zero").unwrap_err().to_string();
        assert!(e.contains("not a regular file") && !e.contains("unknown paratope"), "{e}");
    }
    let e = Paratope::from_name_or_path(dir.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("a directory") && !e.contains("unknown paratope"), "{e}");
    // A missing file or an unknown name: the names it could have been.
    let e = Paratope::from_name_or_path(dir.join("missing.txt").to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("unknown paratope") && e.contains("D1, D2, D3"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn large_files_are_refused() {
    let dir = temp_dir("large");
    let path = dir.join("big.txt");
    std::fs::write(&path, vec![b' '; (1 << 20) + 1]).unwrap();
    let e = Paratope::load(&path).unwrap_err().to_string();
    assert!(e.contains("big.txt") && e.contains("too large") && !e.contains("line 0"), "{e}");
    std::fs::write(&path, [0xff, 0xfe, 0x00]).unwrap();
    let e = Paratope::load(&path).unwrap_err().to_string();
    assert!(e.contains("not UTF-8") && !e.contains("line 0"), "{e}");
    std::fs::write(&path, Paratope::builtin("D2").unwrap().to_text()).unwrap();
    assert_eq!(Paratope::load(&path).unwrap().rows(), Paratope::builtin("D2").unwrap().rows());
    std::fs::remove_dir_all(&dir).unwrap();
}

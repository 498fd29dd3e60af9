//! A bounded fuzz of the maze loader: thousands of mutations of the shipped maze files (byte
//! flips, numbers replaced by huge, tiny, negative or non-finite values, truncations, deleted
//! lines) must each load or be refused with a `MazeError` naming the file — never panic,
//! abort or hang. Seeded, so a failure is reproducible from the printed case.

#![allow(clippy::unwrap_used)]

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use idio_sim::builtin::BUILTIN_MAZES;
use idio_sim::{Maze, MazeErrorKind};

/// xorshift64*: a small seeded generator, enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const ODD_NUMBERS: [&str; 16] = [
    "1e39", "-1e39", "3.4e38", "1e308", "-1e308", "nan", "inf", "-inf", "0", "-0.0", "-1", "1e-300", "1e6", "-1e6",
    "999.99", "1e-5",
];

/// Byte ranges of the numbers in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let j =
                i + 1 + b[i + 1..].iter().take_while(|c| c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'-')).count();
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(text: &str, nums: &[(usize, usize)], rng: &mut Rng) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    match rng.below(6) {
        // A few bytes flipped.
        0 => {
            for _ in 0..1 + rng.below(3) {
                let i = rng.below(bytes.len());
                bytes[i] ^= 1 << rng.below(8);
            }
        }
        // Truncated.
        1 => bytes.truncate(rng.below(bytes.len())),
        // A line deleted (a key, or a table header).
        2 => {
            let lines: Vec<&str> = text.lines().collect();
            let k = rng.below(lines.len());
            let kept: Vec<&str> = lines.iter().enumerate().filter(|&(i, _)| i != k).map(|(_, l)| *l).collect();
            bytes = kept.join("\n").into_bytes();
        }
        // One to three numbers replaced by odd values.
        _ => {
            let mut picks: Vec<usize> = (0..1 + rng.below(3)).map(|_| rng.below(nums.len())).collect();
            picks.sort_unstable();
            picks.dedup();
            for &k in picks.iter().rev() {
                let (a, b) = nums[k];
                let v = ODD_NUMBERS[rng.below(ODD_NUMBERS.len())];
                bytes.splice(a..b, v.bytes());
            }
        }
    }
    bytes
}

/// Loads `cases` mutations of the built-in maze `name`; returns (accepted, refused).
fn fuzz(name: &str, cases: usize, seed: u64) {
    let start = Instant::now();
    let text = BUILTIN_MAZES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).unwrap();
    let mut rng = Rng(seed);
    let (mut accepted, mut refused, mut courses) = (0usize, 0usize, 0usize);
    let nums = numbers(text);
    assert!(nums.len() > 20, "{name}");
    for case in 0..cases {
        let bytes = mutate(text, &nums, &mut rng);
        let file = format!("{name}-{case}.toml");
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let r = Maze::from_bytes(&bytes, &file);
            // The course check too, on some of the mazes that load.
            let course = match &r {
                Ok(m) if case % 8 == 0 => Some(m.check_course().map(|_| ())),
                _ => None,
            };
            (r.map(|_| ()), course)
        }));
        let Ok((r, course)) = outcome else {
            panic!("{file} panicked; its text:\n{}", String::from_utf8_lossy(&bytes));
        };
        match r {
            Ok(()) => accepted += 1,
            Err(e) => {
                refused += 1;
                assert_eq!(e.file, file);
                assert!(!e.message.is_empty() && !e.message.contains('\n'), "{e}");
                assert!(e.to_string().starts_with(&file), "{e}");
            }
        }
        if let Some(c) = course {
            courses += 1;
            if let Err(e) = c {
                assert_eq!(e.kind, MazeErrorKind::CourseBlocked, "{e}");
                assert!(e.field.as_deref().is_some_and(|f| f.starts_with("doors[")), "{e}");
            }
        }
    }
    let elapsed = start.elapsed();
    println!("{name}: {accepted} accepted, {refused} refused, {courses} course checks, in {elapsed:?}");
    assert!(accepted > cases / 20 && refused > cases / 2, "the mutations exercise both outcomes");
}

#[test]
fn mutated_m1_never_panics() {
    fuzz("m1", 1000, 0x1d10_7a5e);
}

#[test]
fn mutated_m2_never_panics() {
    fuzz("m2", 1000, 0x2d10_7a5e);
}

#[test]
fn mutated_bench_open20_never_panics() {
    fuzz("bench-open20", 400, 0x3d10_7a5e);
}

#[test]
fn mutated_bench_open240_never_panics() {
    fuzz("bench-open240", 200, 0x4d10_7a5e);
}

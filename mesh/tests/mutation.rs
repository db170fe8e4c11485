//! Mutation test of every reader: thousands of corrupted variants of the committed fixtures.
//!
//! Each fixture under `fixtures/` is mutated many times with a fixed seed (byte flips,
//! truncations, insertions, huge numbers, dropped and repeated lines). Every mutant is read
//! with the reader its extension names, and whatever comes back is converted to
//! tetrahedra and validated. The test fails if any of that panics. A capped global allocator
//! turns an unbounded allocation into an abort, and a watchdog aborts a mutant that runs
//! for more than a minute (a hang), printing the fixture and the seed to reproduce it.
//!
//! `TETVIS_MUTANTS` sets the mutants per fixture (default 300).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cap::Cap;
use tetvis_mesh::io::{self, Format};
use tetvis_mesh::TetMesh;

/// No single reader run may need more than this much live heap.
const HEAP_LIMIT: usize = 3 << 30;

#[global_allocator]
static ALLOCATOR: Cap<std::alloc::System> = Cap::new(std::alloc::System, HEAP_LIMIT);

/// A small deterministic generator (xorshift64*), so that every run tries the same mutants.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const HUGE: [&[u8]; 6] = [
    b"1000000000000",
    b"-1",
    b"4294967295",
    b"18446744073709551615",
    b"nan",
    b"1e308",
];

fn mutate(src: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = src.to_vec();
    let rounds = 1 + rng.below(3);
    for _ in 0..rounds {
        let n = b.len();
        match rng.below(8) {
            0 if n > 0 => {
                let i = rng.below(n);
                b[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => {
                let i = rng.below(n);
                b[i] = rng.next() as u8;
            }
            2 => b.truncate(rng.below(n + 1)),
            3 => {
                let i = rng.below(n + 1);
                let k = 1 + rng.below(16);
                let ins: Vec<u8> = (0..k).map(|_| rng.next() as u8).collect();
                b.splice(i..i, ins);
            }
            4 => {
                // Replace a run of digits with a huge or negative number.
                let digits: Vec<usize> = (0..n).filter(|&i| b[i].is_ascii_digit()).collect();
                if !digits.is_empty() {
                    let s = digits[rng.below(digits.len())];
                    let mut e = s;
                    while e < n && (b[e].is_ascii_digit() || b[e] == b'.') {
                        e += 1;
                    }
                    let h = HUGE[rng.below(HUGE.len())];
                    b.splice(s..e, h.iter().copied());
                }
            }
            5 => {
                // Drop a line.
                let lines: Vec<usize> = (0..n).filter(|&i| b[i] == b'\n').collect();
                if lines.len() >= 2 {
                    let j = rng.below(lines.len() - 1);
                    b.drain(lines[j] + 1..=lines[j + 1]);
                }
            }
            6 if n > 0 => {
                // Repeat a chunk.
                let s = rng.below(n);
                let e = (s + 1 + rng.below(64)).min(n);
                let chunk = b[s..e].to_vec();
                b.splice(s..s, chunk);
            }
            _ if n > 0 => {
                // Overwrite a 4- or 8-byte word with an extreme integer (binary headers).
                let w = if rng.below(2) == 0 { 4 } else { 8 };
                if n >= w {
                    let i = rng.below(n - w + 1);
                    let v: u64 =
                        [u64::MAX, 1 << 40, u64::from(u32::MAX), 0x7fff_ffff][rng.below(4)];
                    b[i..i + w].copy_from_slice(&v.to_le_bytes()[..w]);
                }
            }
            _ => {}
        }
    }
    b
}

fn fixtures() -> Vec<(PathBuf, Format)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Some(f) = Format::from_path(&p) {
                out.push((p, f));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn exercise(format: Format, path: &Path, bytes: &[u8]) {
    if let Ok(data) = io::read_bytes(format, path, bytes) {
        if let Ok((mesh, _)) = TetMesh::from_dataset(data) {
            let _ = mesh.validate();
            let _ = mesh.bounds();
        }
    }
}

#[test]
fn mutated_fixtures_never_panic_hang_or_exhaust_memory() {
    let files = fixtures();
    assert!(!files.is_empty(), "no fixtures found");
    let per_file: u64 = std::env::var("TETVIS_MUTANTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);

    // Watchdog: abort the whole run if one mutant takes more than a minute.
    let current = Arc::new(Mutex::new(String::new()));
    let started = Arc::new(AtomicU64::new(0));
    let epoch = Instant::now();
    {
        let current = Arc::clone(&current);
        let started = Arc::clone(&started);
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_secs(1));
            let s = started.load(Ordering::Relaxed);
            if s > 0 && epoch.elapsed().as_secs() > s + 60 {
                let what = current.lock().map(|g| g.clone()).unwrap_or_default();
                eprintln!("mutant hangs (over 60 s): {what}");
                std::process::abort();
            }
        });
    }

    std::panic::set_hook(Box::new(|_| {}));
    let mut failures = Vec::new();
    let mut total = 0u64;
    for (path, format) in &files {
        let Ok(src) = std::fs::read(path) else {
            continue;
        };
        for k in 0..per_file {
            let seed = 0x9E37_79B9_7F4A_7C15u64 ^ (k + 1).wrapping_mul(0x1000_0000_01B3);
            let mut rng = Rng(seed | 1);
            let bytes = mutate(&src, &mut rng);
            if let Ok(mut g) = current.lock() {
                *g = format!("{} mutant {k}", path.display());
            }
            started.store(epoch.elapsed().as_secs().max(1), Ordering::Relaxed);
            let r = std::panic::catch_unwind(|| exercise(*format, path, &bytes));
            started.store(0, Ordering::Relaxed);
            if r.is_err() {
                failures.push(format!("{} mutant {k}", path.display()));
            }
            total += 1;
        }
        // The unmutated file must read cleanly, too.
        if std::panic::catch_unwind(|| exercise(*format, path, &src)).is_err() {
            failures.push(format!("{} (unmutated)", path.display()));
        }
    }
    let _ = std::panic::take_hook();
    println!("{total} mutants of {} fixtures", files.len());
    assert!(
        failures.is_empty(),
        "readers panicked on {} inputs:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

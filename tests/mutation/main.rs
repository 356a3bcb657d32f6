//! Robustness: truncations at every section boundary, about 10,000 seeded
//! byte flips and corrupted length fields across the corpus files. Every
//! case must return Ok or Err, never panic, within a time bound, and never
//! allocate more than a small multiple of the file's size (a counting
//! allocator measures it). What reads is also written back, which must not
//! panic either.
//!
//! A test binary of its own: its counting allocator is the process's, so
//! beside other tests it counted their allocations too. The cases run on
//! a worker thread under a watchdog: a case that hangs fails the test,
//! naming itself, instead of hanging the suite.

#[path = "../integration/common.rs"]
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::{corpus_dir, entries};
use poulaine::c3d::{self, Storage};

struct Counting;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// A small deterministic generator (xorshift64*), so the cases are the same
/// on every machine.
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

/// Byte offsets of the parameter records of an Intel/DEC file (walking the
/// offsets as stored), for targeted corruption.
fn record_starts(b: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    if b.len() < 512 || b[0] == 0 {
        return out;
    }
    let mut pos = (usize::from(b[0]) - 1) * 512 + 4;
    while pos + 4 <= b.len() && out.len() < 2000 {
        let nlen = usize::from((b[pos] as i8).unsigned_abs());
        if nlen == 0 || pos + 2 + nlen + 2 > b.len() {
            break;
        }
        out.push(pos);
        let o = pos + 2 + nlen;
        let off = usize::from(u16::from_le_bytes([b[o], b[o + 1]]));
        if off == 0 {
            break;
        }
        pos = o + off;
    }
    out
}

/// Runs one case; returns a failure message if it panicked, took too long
/// or allocated too much.
fn run(name: &str, bytes: &[u8], write_back: bool) -> Option<String> {
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let t = Instant::now();
    let r = catch_unwind(AssertUnwindSafe(|| {
        let res = c3d::read_bytes(bytes);
        if let Ok(c) = &res {
            let _ = poulaine::inspect::summarise(c);
            if write_back {
                let _ = c3d::write_bytes(c, Storage::Float);
                let _ = c3d::write_bytes(c, Storage::Int);
            }
        }
        res.is_ok()
    }));
    let elapsed = t.elapsed();
    let peak = PEAK.load(Ordering::Relaxed).saturating_sub(base);
    match r {
        Err(_) => Some(format!("{name}: panicked")),
        Ok(_) if elapsed > Duration::from_secs(5) => Some(format!("{name}: took {elapsed:?}")),
        // Decoded points take at most 2× their int16 bytes plus masks; the
        // writer's output and parameters add a few more copies.
        Ok(_) if peak > 24 * bytes.len() + (8 << 20) => Some(format!(
            "{name}: allocated {peak} bytes for a {}-byte file",
            bytes.len()
        )),
        Ok(_) => None,
    }
}

/// How long one case may run before the watchdog calls it a hang: far
/// above the 5 s a case may take, so only a true hang trips it.
const HANG: Duration = Duration::from_secs(60);

/// The case running now, for the watchdog's message.
static NOW: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());
/// Cases finished so far: the watchdog's sign of progress.
static DONE: AtomicUsize = AtomicUsize::new(0);

/// [`run`], recorded for the watchdog.
fn watched(name: String, bytes: &[u8], write_back: bool) -> Option<String> {
    *NOW.lock().unwrap() = name.clone();
    let r = run(&name, bytes, write_back);
    DONE.fetch_add(1, Ordering::Relaxed);
    r
}

#[test]
fn mutated_files_never_panic_hang_or_overallocate() {
    let worker = std::thread::spawn(cases);
    let (mut seen, mut since) = (0, Instant::now());
    while !worker.is_finished() {
        std::thread::sleep(Duration::from_millis(200));
        let done = DONE.load(Ordering::Relaxed);
        if done != seen {
            (seen, since) = (done, Instant::now());
        } else if since.elapsed() > HANG {
            panic!(
                "hang: case {} ({}) ran for over {HANG:?}",
                seen + 1,
                NOW.lock().unwrap()
            );
        }
    }
    let (cases, ok, failures) = worker.join().unwrap();
    assert!(cases > 10_000, "{cases} cases");
    eprintln!("{cases} mutation cases, {ok} clean");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Every case: (cases, clean ones, failures).
fn cases() -> (usize, usize, Vec<String>) {
    let dir = corpus_dir();
    let files: Vec<(String, Vec<u8>)> = entries()
        .iter()
        .map(|e| {
            let p = e["path"].as_str().unwrap().to_string();
            let b = std::fs::read(dir.join(&p)).unwrap();
            (p, b)
        })
        .filter(|(_, b)| !b.is_empty())
        .collect();
    let mut failures = Vec::new();
    let mut cases = 0usize;
    let mut ok = 0usize;
    let mut record = |f: Option<String>, failures: &mut Vec<String>| {
        cases += 1;
        match f {
            Some(m) => failures.push(m),
            None => ok += 1,
        }
    };

    // Truncation at every section boundary and inside each section.
    for (name, b) in &files {
        let mut cuts = vec![0, 1, 2, 255, 511, 512, 513, b.len() / 2, b.len() - 1];
        if b[0] > 0 {
            let ps = (usize::from(b[0]) - 1) * 512;
            cuts.extend([ps, ps + 2, ps + 3, ps + 4, ps + 5]);
        }
        cuts.extend(record_starts(b).into_iter().flat_map(|r| [r, r + 1, r + 3]));
        let db = usize::from(u16::from_le_bytes([b[16], b[17]]));
        if db > 0 {
            let ds = (db - 1) * 512;
            cuts.extend([ds.saturating_sub(1), ds, ds + 1, ds + 7, ds + 16, ds + 511]);
        }
        for c in cuts.into_iter().filter(|&c| c < b.len()) {
            record(
                watched(format!("{name} truncated at {c}"), &b[..c], c % 7 == 0),
                &mut failures,
            );
        }
    }

    // Seeded byte flips: half in the header and parameter section.
    let mut rng = Rng(0x9df7_f539_07bc_0f28);
    for i in 0..8000 {
        let (name, b) = &files[rng.below(files.len())];
        let mut m = b.clone();
        let param_end = (usize::from(u16::from_le_bytes([b[16], b[17]])).max(2) - 1) * 512;
        let flips = 1 + rng.below(4);
        for _ in 0..flips {
            let pos = if rng.below(2) == 0 {
                rng.below(param_end.min(b.len()))
            } else {
                rng.below(b.len())
            };
            m[pos] = (rng.next() & 0xff) as u8;
        }
        record(
            watched(format!("{name} flip case {i}"), &m, i % 10 == 0),
            &mut failures,
        );
    }

    // Corrupted length and pointer fields.
    let extremes: [u16; 8] = [0, 1, 2, 0x7f, 0x7fff, 0x8000, 0xfffe, 0xffff];
    for i in 0..2000 {
        let (name, b) = &files[rng.below(files.len())];
        let mut m = b.clone();
        let v = if rng.below(2) == 0 {
            extremes[rng.below(extremes.len())]
        } else {
            rng.next() as u16
        };
        let what = rng.below(4);
        match what {
            // Header words: point count, analog words, first/last frame,
            // data block, analog per frame, event count.
            0 => {
                let word = [2usize, 3, 4, 5, 9, 10, 151][rng.below(7)];
                m[2 * (word - 1)..2 * word].copy_from_slice(&v.to_le_bytes());
            }
            // Parameter block pointer or block count.
            1 => {
                m[0] = v as u8;
                if m[0] > 0 && (usize::from(m[0]) - 1) * 512 + 3 < m.len() {
                    let ps = (usize::from(m[0]) - 1) * 512;
                    m[ps + 2] = (v >> 8) as u8;
                }
            }
            // A record's name length, offset or dimensions.
            _ => {
                let recs = record_starts(b);
                if recs.is_empty() {
                    continue;
                }
                let r = recs[rng.below(recs.len())];
                let nlen = usize::from((b[r] as i8).unsigned_abs());
                match rng.below(3) {
                    0 => m[r] = v as u8,
                    1 => m[r + 2 + nlen..r + 4 + nlen].copy_from_slice(&v.to_le_bytes()),
                    _ => {
                        // Dimension count and first dimension of a parameter.
                        if r + 8 + nlen < m.len() {
                            m[r + 5 + nlen] = v as u8;
                            m[r + 6 + nlen] = (v >> 8) as u8;
                        }
                    }
                }
            }
        }
        record(
            watched(
                format!("{name} length case {i} (kind {what}, value {v})"),
                &m,
                i % 10 == 0,
            ),
            &mut failures,
        );
    }
    (cases, ok, failures)
}

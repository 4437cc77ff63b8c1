//! The fuzz targets (`solver::fuzz`) on stable, as seeded property tests: each
//! target gets its corpus (`fuzz/corpus/TARGET/`) and then 20 000 inputs made by a
//! deterministic mutator from it, in process. For every input: no panic, an
//! error that names where it came from or a valid model, at most 256 MiB of
//! allocation on top of what was there, and no hang (a watchdog stops the test
//! with the input after 60 s). The same targets run under libFuzzer with
//! cargo-fuzz (`fuzz/`, nightly).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// Counts live bytes and their peak, to bound each input's memory.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const INPUTS_PER_TARGET: usize = 20_000;
const MAX_BYTES_PER_INPUT: usize = 256 << 20;
const HANG_SECONDS: u64 = 60;

/// A small, seeded xorshift generator: the same inputs on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that have broken parsers and checks before.
const INTERESTING: &[&str] = &[
    "0",
    "-1",
    "1",
    "-0",
    "1e308",
    "-1e308",
    "1e-308",
    "1e-15",
    "nan",
    "inf",
    "-inf",
    "4294967296",
    "18446744073709551616",
    "9223372036854775807",
    "2000",
    "0.5",
    "\"\"",
    "[]",
    "[0, 0, 0]",
    "[2000, 2000, 2000]",
    "true",
    "\"x\"",
    "1e9",
];

/// One mutation of `data`: byte edits, line edits, number swaps, splices.
fn mutate(rng: &mut Rng, data: &mut Vec<u8>, corpus: &[Vec<u8>]) {
    let len = data.len();
    match rng.below(9) {
        0 if len > 0 => {
            let i = rng.below(len);
            data[i] = rng.next() as u8;
        }
        1 if len > 0 => {
            let i = rng.below(len);
            let n = 1 + rng.below(16.min(len - i));
            data.drain(i..i + n);
        }
        2 => {
            let i = rng.below(len + 1);
            let bytes: Vec<u8> = (0..1 + rng.below(8)).map(|_| b"0123456789.,-=e[]\"\n *#"[rng.below(22)]).collect();
            data.splice(i..i, bytes);
        }
        3 | 4 => {
            // Replace a number (a run of digits, dots, signs and exponents).
            let starts: Vec<usize> = (0..len)
                .filter(|&i| data[i].is_ascii_digit() && (i == 0 || !data[i - 1].is_ascii_alphanumeric()))
                .collect();
            if let Some(&s) = starts.get(rng.below(starts.len())) {
                let mut e = s;
                while e < len && (data[e].is_ascii_digit() || b".eE+-".contains(&data[e])) {
                    e += 1;
                }
                let v = INTERESTING[rng.below(INTERESTING.len())];
                data.splice(s..e, v.bytes());
            }
        }
        5 | 6 => {
            // Duplicate, drop or swap lines.
            let text = String::from_utf8_lossy(data).into_owned();
            let mut lines: Vec<&str> = text.lines().collect();
            if !lines.is_empty() {
                let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
                match rng.below(3) {
                    0 => lines.insert(b, lines[a]),
                    1 => {
                        lines.remove(a);
                    }
                    _ => lines.swap(a, b),
                }
                *data = (lines.join("\n") + "\n").into_bytes();
            }
        }
        7 => {
            // Splice in a line of another corpus entry.
            let other = String::from_utf8_lossy(&corpus[rng.below(corpus.len())]).into_owned();
            let lines: Vec<&str> = other.lines().collect();
            if let Some(line) = lines.get(rng.below(lines.len())) {
                let at = rng.below(len + 1);
                let at = data[..at].iter().rposition(|&c| c == b'\n').map_or(0, |p| p + 1);
                data.splice(at..at, format!("{line}\n").into_bytes());
            }
        }
        _ => {
            // Truncate.
            let keep = rng.below(len + 1);
            data.truncate(keep);
        }
    }
}

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    files.into_iter().map(|p| (p.clone(), std::fs::read(&p).expect("corpus file"))).collect()
}

/// What one target did with its inputs.
#[derive(Default)]
struct Tally {
    inputs: usize,
    accepted: usize,
    seeds_accepted: usize,
    most_bytes: usize,
    seconds: f64,
    slowest: f64,
}

static STARTED_MS: AtomicU64 = AtomicU64::new(0);

/// The input being run, with its target's name: the watchdog saves it on a hang.
static CURRENT: std::sync::Mutex<(String, Vec<u8>)> = std::sync::Mutex::new((String::new(), Vec::new()));

/// Writes a failing input where the message says it is.
fn save(name: &str, data: &[u8]) -> PathBuf {
    let path = std::env::temp_dir().join(format!("spgcrack-fuzz-{name}.input"));
    let _ = std::fs::write(&path, data);
    path
}

/// A fuzz target: a model's description, or the refusal.
type Target = fn(&[u8]) -> Result<String, String>;

fn run_target(name: &str, target: Target, origins: &[&str], seed: u64) -> Tally {
    let seeds = corpus(name);
    assert!(seeds.len() >= 3, "{name}: a corpus of at least three seeds");
    let bodies: Vec<Vec<u8>> = seeds.iter().map(|(_, b)| b.clone()).collect();
    let mut rng = Rng(seed);
    let mut tally = Tally::default();
    let clock = Instant::now();
    for i in 0..seeds.len() + INPUTS_PER_TARGET {
        let data = if i < seeds.len() {
            bodies[i].clone()
        } else {
            let mut d = bodies[rng.below(bodies.len())].clone();
            for _ in 0..1 + rng.below(3) {
                mutate(&mut rng, &mut d, &bodies);
            }
            d
        };
        if let Ok(mut c) = CURRENT.lock() {
            c.0.clear();
            c.0.push_str(name);
            c.1.clear();
            c.1.extend_from_slice(&data);
        }
        let base = LIVE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let t0 = Instant::now();
        STARTED_MS.store(clock.elapsed().as_millis() as u64 + 1, Ordering::Relaxed);
        let result = std::panic::catch_unwind(|| target(&data));
        STARTED_MS.store(0, Ordering::Relaxed);
        let dt = t0.elapsed().as_secs_f64();
        let bytes = PEAK.load(Ordering::Relaxed).saturating_sub(base);
        let shown = String::from_utf8_lossy(&data[..data.len().min(400)]).into_owned();
        let result = result.unwrap_or_else(|_| {
            panic!("{name}: input {i} panicked (saved in {}):\n{shown}", save(name, &data).display())
        });
        assert!(
            bytes <= MAX_BYTES_PER_INPUT,
            "{name}: input {i} allocated {bytes} bytes (saved in {}):\n{shown}",
            save(name, &data).display()
        );
        match &result {
            Ok(model) => {
                assert!(!model.is_empty());
                tally.accepted += 1;
                if i < seeds.len() {
                    tally.seeds_accepted += 1;
                }
            }
            Err(e) => {
                let first = e.lines().next().unwrap_or("");
                assert!(
                    origins.iter().any(|o| first.starts_with(o)),
                    "{name}: input {i}: the error's first line should name its origin ({origins:?}): {e}\n{shown}"
                );
                assert!(
                    first.len() > first.find(':').unwrap_or(0) + 2,
                    "{name}: input {i}: an error that says what: {e}"
                );
            }
        }
        tally.inputs += 1;
        tally.most_bytes = tally.most_bytes.max(bytes);
        tally.slowest = tally.slowest.max(dt);
    }
    tally.seconds = clock.elapsed().as_secs_f64();
    eprintln!(
        "{name}: {} inputs in {:.2} s ({:.0}/s), {} valid ({} of {} seeds), slowest {:.1} ms, at most {:.1} MiB",
        tally.inputs,
        tally.seconds,
        tally.inputs as f64 / tally.seconds,
        tally.accepted,
        tally.seeds_accepted,
        seeds.len(),
        tally.slowest * 1e3,
        tally.most_bytes as f64 / (1 << 20) as f64
    );
    tally
}

/// All targets in one test: the allocation count is per process, so the
/// targets run one after another.
#[test]
fn every_parser_refuses_or_accepts_mutated_input_without_panic_hang_or_unbounded_memory() {
    let clock = Instant::now();
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(std::time::Duration::from_secs(1));
            let started = STARTED_MS.load(Ordering::Relaxed);
            if started > 0 && clock.elapsed().as_millis() as u64 > started + HANG_SECONDS * 1000 {
                eprintln!(
                    "a fuzz input ran for more than {HANG_SECONDS} s: see spgcrack-fuzz-*.input in the temp folder"
                );
                std::process::exit(101);
            }
        }
    });
    let targets: [(&str, Target, &[&str]); 4] = [
        ("scenario_toml", solver::fuzz::scenario_toml, &["fuzz.toml"]),
        ("inp", solver::fuzz::inp, &["fuzz.inp", "Tension bar"]),
        ("kfile", solver::fuzz::kfile, &["fuzz.k", "Tension bar"]),
        ("nodes_csv", solver::fuzz::nodes_csv, &["fuzz.csv", "GMF", "shape functions"]),
    ];
    for (i, (name, target, origins)) in targets.into_iter().enumerate() {
        let t = run_target(name, target, origins, 0x9e37_79b9_7f4a_7c15 ^ i as u64);
        assert!(t.inputs >= INPUTS_PER_TARGET);
        assert!(t.seeds_accepted >= 1, "{name}: a good seed builds a valid model");
        // The mutator keeps enough inputs valid to reach past the parser.
        assert!(t.accepted * 50 >= t.inputs, "{name}: only {} of {} inputs valid", t.accepted, t.inputs);
    }
}

//! The fuzz loop: pick a corpus input, mutate it, load it, keep what is new, record what crashes.

use std::collections::{HashMap, HashSet};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use serde::Serialize;

use super::mutate::Mutator;
use super::targets::TargetContext;
use super::{FuzzInput, Target};

/// One input running longer than this is a hang.
pub const HANG_AFTER: Duration = Duration::from_secs(10);
/// The exit code of a run stopped by a hang (a panic found gives 1, an abort the signal's).
pub const HANG_EXIT: i32 = 3;
/// The file, in the work folder, that holds the input being run, for a run that aborts.
pub const CURRENT_INPUT: &str = "current.kfz";
/// The corpus stops growing here; new inputs then replace grown ones at random.
const MAX_CORPUS: usize = 4096;

pub struct FuzzConfig {
    pub target: Target,
    pub seed: u64,
    pub duration: Duration,
    pub max_execs: Option<u64>,
    /// Where the target writes its files; it is emptied of them as inputs change.
    pub work_dir: PathBuf,
    /// Where crashing inputs are written, as `<kind>-<id>.kfz`.
    pub crash_dir: PathBuf,
    pub corpus: Vec<FuzzInput>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Finding {
    /// `file:line:column` of the panic.
    pub location: String,
    pub message: String,
    /// The first input that hit it.
    pub input: PathBuf,
    pub hits: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FuzzReport {
    pub target: String,
    pub seed: u64,
    pub execs: u64,
    pub seconds: f64,
    pub execs_per_second: f64,
    /// Inputs the loader refused with a message, and inputs it loaded.
    pub rejected: u64,
    pub loaded: u64,
    pub corpus_start: usize,
    pub corpus_end: usize,
    /// Distinct shapes of the loaders' messages seen.
    pub message_shapes: usize,
    pub findings: Vec<Finding>,
}

thread_local! {
    static LAST_PANIC: std::cell::RefCell<Option<(String, String)>> = const { std::cell::RefCell::new(None) };
}

/// Replaces the panic hook with one that records the panic for the driver instead of printing.
pub fn install_quiet_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".into());
        let location = info.location().map(|l| l.to_string()).unwrap_or_else(|| "unknown".into());
        LAST_PANIC.with(|p| *p.borrow_mut() = Some((location, message)));
    }));
}

/// The outcome of one input.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Loaded,
    Rejected(String),
    /// `(location, message)`.
    Panicked(String, String),
}

/// Runs `input` once, catching a panic.
pub fn run_once(
    target: Target,
    input: &FuzzInput,
    dir: &Path,
    ctx: &TargetContext,
    written: &mut Vec<String>,
) -> Outcome {
    if let Err(e) = input.write_into(dir, written) {
        return Outcome::Rejected(format!("cannot write the input: {e}"));
    }
    super::alloc::begin_input();
    LAST_PANIC.with(|p| p.borrow_mut().take());
    match catch_unwind(AssertUnwindSafe(|| target.run(input, dir, ctx))) {
        Ok(Ok(())) => Outcome::Loaded,
        Ok(Err(message)) => Outcome::Rejected(message),
        Err(_) => {
            let (location, message) =
                LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| ("unknown".into(), "(no message)".into()));
            Outcome::Panicked(location, message)
        }
    }
}

/// A loader message with what varies from input to input taken out: the work folder, quoted
/// text, and every word that is not plain letters (numbers, hex, bytes of the input); only the
/// first line and its first 12 words count. Two messages of one shape come from one check.
pub fn message_shape(message: &str, dir: &Path) -> String {
    let first = message.lines().next().unwrap_or("").replace(&*dir.to_string_lossy(), "");
    let mut unquoted = String::new();
    let mut quote: Option<char> = None;
    for c in first.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if matches!(c, '`' | '"' | '\'') => quote = Some(c),
            None => unquoted.push(c),
        }
    }
    let plain = |w: &&str| {
        let w = w.trim_end_matches([':', ',', '.', ';']);
        !w.is_empty() && w.chars().all(|c| c.is_ascii_alphabetic() || c == '-' || c == '_')
    };
    unquoted.split_whitespace().filter(plain).take(12).collect::<Vec<_>>().join(" ")
}

/// Fuzzes `config.target` until the time or the execution count runs out.
pub fn fuzz(config: FuzzConfig, ctx: &TargetContext) -> FuzzReport {
    let FuzzConfig { target, seed, duration, max_execs, work_dir, crash_dir, mut corpus } = config;
    if corpus.is_empty() {
        corpus.push(FuzzInput::single(target.default_main(), Vec::new()));
    }
    let seeds = corpus.len();
    let mut mutator = Mutator::new(seed, target.dictionary());
    let mut shapes: HashSet<String> = HashSet::new();
    let mut findings: HashMap<String, Finding> = HashMap::new();
    let (mut execs, mut rejected, mut loaded) = (0u64, 0u64, 0u64);
    let mut written = Vec::new();
    let _ = std::fs::create_dir_all(&work_dir);
    let _ = std::fs::create_dir_all(&crash_dir);

    // The watchdog: an input running past HANG_AFTER ends the run, with the input kept.
    let started_ms = Arc::new(AtomicU64::new(0));
    let epoch = Instant::now();
    {
        let started_ms = started_ms.clone();
        let (current, crash_dir) = (work_dir.join(CURRENT_INPUT), crash_dir.clone());
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(200));
                let s = started_ms.load(Ordering::Relaxed);
                if s != 0 && epoch.elapsed().as_millis() as u64 > s + HANG_AFTER.as_millis() as u64 {
                    let kept = crash_dir.join(format!("hang-{}.kfz", std::process::id()));
                    let _ = std::fs::copy(&current, &kept);
                    eprintln!("kiln-fuzz: one input ran past {} s: kept as {}", HANG_AFTER.as_secs(), kept.display());
                    std::process::exit(HANG_EXIT);
                }
            }
        });
    }

    let start = Instant::now();
    while start.elapsed() < duration && max_execs.is_none_or(|m| execs < m) {
        let mut input = corpus[mutator.below(corpus.len())].clone();
        // The seeds themselves run first, unmutated.
        if execs as usize >= seeds {
            mutator.mutate(&mut input, &corpus);
        } else {
            input = corpus[execs as usize].clone();
        }
        // Scratch, rewritten per input: a plain write (no fsync) keeps the loop fast.
        let _ = std::fs::write(work_dir.join(CURRENT_INPUT), input.encode());
        started_ms.store(epoch.elapsed().as_millis().max(1) as u64, Ordering::Relaxed);
        let outcome = run_once(target, &input, &work_dir, ctx, &mut written);
        started_ms.store(0, Ordering::Relaxed);
        execs += 1;
        let shape = match &outcome {
            Outcome::Loaded => {
                loaded += 1;
                // Loaded inputs are kept now and then: they reach the checks after loading.
                if mutator.below(64) == 0 { Some("loaded".to_string()) } else { None }
            }
            Outcome::Rejected(m) => {
                rejected += 1;
                let shape = message_shape(m, &work_dir);
                if std::env::var_os("KILN_FUZZ_SHAPES").is_some() && !shapes.contains(&shape) {
                    eprintln!("SHAPE {shape}");
                }
                Some(shape)
            }
            Outcome::Panicked(location, message) => {
                let f = findings.entry(location.clone()).or_insert_with(|| {
                    let path = crash_dir.join(format!("panic-{}.kfz", input.id()));
                    let _ = crate::atomic_file::write(&path, input.encode());
                    Finding { location: location.clone(), message: message.clone(), input: path, hits: 0 }
                });
                f.hits += 1;
                None
            }
        };
        if let Some(shape) = shape
            && (shape == "loaded" || shapes.insert(shape))
        {
            if corpus.len() < MAX_CORPUS {
                corpus.push(input);
            } else {
                let i = seeds + mutator.below(corpus.len() - seeds);
                corpus[i] = input;
            }
        }
    }
    for name in written {
        let _ = std::fs::remove_file(work_dir.join(name));
    }
    let seconds = start.elapsed().as_secs_f64();
    let mut findings: Vec<Finding> = findings.into_values().collect();
    findings.sort_by(|a, b| a.location.cmp(&b.location));
    FuzzReport {
        target: target.name().into(),
        seed,
        execs,
        seconds,
        execs_per_second: execs as f64 / seconds.max(1e-9),
        rejected,
        loaded,
        corpus_start: seeds,
        corpus_end: corpus.len(),
        message_shapes: shapes.len(),
        findings,
    }
}

/// Shrinks `input` while it still panics at `location`: whole files, then ever smaller byte
/// ranges of each file are removed (delta debugging).
pub fn minimise(target: Target, input: &FuzzInput, location: &str, dir: &Path, ctx: &TargetContext) -> FuzzInput {
    let mut written = Vec::new();
    let still = |candidate: &FuzzInput, written: &mut Vec<String>| matches!(run_once(target, candidate, dir, ctx, written), Outcome::Panicked(l, _) if l == location);
    let mut best = input.clone();
    let mut i = 1;
    while i < best.files.len() {
        let mut candidate = best.clone();
        candidate.files.remove(i);
        if still(&candidate, &mut written) {
            best = candidate;
        } else {
            i += 1;
        }
    }
    for file in 0..best.files.len() {
        let mut chunk = best.files[file].1.len().div_ceil(2).max(1);
        while chunk >= 1 {
            let mut at = 0;
            while at < best.files[file].1.len() {
                let mut candidate = best.clone();
                let bytes = &mut candidate.files[file].1;
                let end = (at + chunk).min(bytes.len());
                bytes.drain(at..end);
                if still(&candidate, &mut written) {
                    best = candidate;
                } else {
                    at += chunk;
                }
            }
            if chunk == 1 {
                break;
            }
            chunk /= 2;
        }
    }
    for name in written {
        let _ = std::fs::remove_file(dir.join(name));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_shapes_ignore_numbers_paths_and_quoted_text() {
        let dir = Path::new("/tmp/work");
        let a = message_shape("/tmp/work/scene.toml:3: unknown field `rougness`, expected one of `a`\n  | x = 1", dir);
        let b = message_shape("/tmp/work/scene.toml:17: unknown field `x`, expected one of `b`", dir);
        assert_eq!(a, b);
        assert_ne!(a, message_shape("/tmp/work/scene.toml:3: invalid type: string, expected f32", dir));
    }
}

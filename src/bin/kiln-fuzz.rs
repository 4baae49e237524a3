//! `kiln-fuzz`: Kiln's loaders under mutated inputs (see `kiln::fuzz` for how and why).
//!
//! ```text
//! kiln-fuzz gltf --minutes 30                  # fuzz one target
//! kiln-fuzz all --seconds 20 --seed 1          # each target in turn
//! kiln-fuzz scene --replay tests/fuzz/regressions/scene
//! kiln-fuzz image --minimise crash.kfz --out small.kfz
//! ```
//! Exit status: 0 when nothing was found, 1 when an input panicked, 3 on a hang; an input that
//! allocates past `--memory-limit` aborts the process (the input is in the work folder's
//! `current.kfz`, which `scripts/fuzz.sh` and `tests/fuzz.rs` keep).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use kiln::fuzz::driver::{self, FuzzConfig, Outcome};
use kiln::fuzz::targets::TargetContext;
use kiln::fuzz::{FuzzInput, Target};

#[global_allocator]
static ALLOCATOR: kiln::fuzz::alloc::LimitedAllocator = kiln::fuzz::alloc::LimitedAllocator;

#[derive(Parser)]
#[command(name = "kiln-fuzz", about = "Fuzz Kiln's file loaders")]
struct Args {
    /// The target, or `all` for each in turn.
    target: String,
    /// How long to fuzz each target.
    #[arg(long, conflicts_with = "minutes")]
    seconds: Option<f64>,
    #[arg(long)]
    minutes: Option<f64>,
    /// Stop each target after this many inputs.
    #[arg(long)]
    execs: Option<u64>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The per-input memory limit: loaders refuse files above it, and an allocation past it aborts.
    #[arg(long, default_value = "1GiB")]
    memory_limit: String,
    /// The repository, for the seeds (default: the working folder).
    #[arg(long, default_value = ".")]
    repo: PathBuf,
    /// Real glTF files to seed from (default: the repository's tests/data/gltf).
    #[arg(long)]
    gltf_samples: Option<PathBuf>,
    /// Where crashing inputs go.
    #[arg(long, default_value = "target/fuzz/crashes")]
    crash_dir: PathBuf,
    /// Where the targets write their files.
    #[arg(long, default_value = "target/fuzz/work")]
    work_dir: PathBuf,
    /// Run these stored inputs (files or folders) once each instead of fuzzing.
    #[arg(long, num_args = 1..)]
    replay: Vec<PathBuf>,
    /// Shrink this panicking input.
    #[arg(long)]
    minimise: Option<PathBuf>,
    #[arg(long, requires = "minimise")]
    out: Option<PathBuf>,
    /// Print the reports as JSON.
    #[arg(long)]
    json: bool,
}

fn targets(name: &str) -> Result<Vec<Target>, String> {
    if name == "all" {
        return Ok(Target::ALL.to_vec());
    }
    Target::ALL.into_iter().find(|t| t.name() == name).map(|t| vec![t]).ok_or_else(|| {
        let names: Vec<&str> = Target::ALL.iter().map(|t| t.name()).collect();
        format!("unknown target `{name}`; the targets are {} and all", names.join(", "))
    })
}

fn stored_inputs(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p).into_iter().flatten().flatten().map(|e| e.path()).collect();
            v.sort();
            out.extend(v.into_iter().filter(|p| p.is_file()));
        } else {
            out.push(p.clone());
        }
    }
    out
}

fn main() -> ExitCode {
    let args = Args::parse();
    let targets = match targets(&args.target) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("kiln-fuzz: {e}");
            return ExitCode::from(2);
        }
    };
    let limit = match kiln::limits::parse_size(&args.memory_limit) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("kiln-fuzz: --memory-limit: {e}");
            return ExitCode::from(2);
        }
    };
    kiln::limits::set_memory_limit(limit);
    kiln::fuzz::alloc::set_limit(limit);
    driver::install_quiet_panic_hook();
    let ctx = TargetContext::default();

    if !args.replay.is_empty() || args.minimise.is_some() {
        let [target] = targets[..] else {
            eprintln!("kiln-fuzz: --replay and --minimise take one target");
            return ExitCode::from(2);
        };
        let dir = args.work_dir.join(target.name());
        let _ = std::fs::create_dir_all(&dir);
        return match &args.minimise {
            Some(path) => minimise(target, path, args.out.clone(), &dir, &ctx),
            None => replay(target, &args.replay, &dir, &ctx),
        };
    }
    fuzz(&args, targets, &ctx)
}

/// `--minimise PATH`: shrinks the panicking input at `path` to one that panics at the same
/// place, written to `out` (default: beside it, as `.min.kfz`).
fn minimise(target: Target, path: &Path, out: Option<PathBuf>, dir: &Path, ctx: &TargetContext) -> ExitCode {
    let Ok(bytes) = std::fs::read(path) else {
        eprintln!("kiln-fuzz: {}: cannot read", path.display());
        return ExitCode::from(2);
    };
    let input = FuzzInput::decode(&bytes, &target.plain_name_for(path));
    // The files this check writes go before the minimiser runs: a smaller input must
    // panic on its own files, never on ones left from a larger one.
    let mut written = Vec::new();
    let outcome = driver::run_once(target, &input, dir, ctx, &mut written);
    for name in written {
        let _ = std::fs::remove_file(dir.join(name));
    }
    let Outcome::Panicked(location, message) = outcome else {
        eprintln!("kiln-fuzz: {}: does not panic", path.display());
        return ExitCode::from(2);
    };
    let small = driver::minimise(target, &input, &location, dir, ctx);
    let out = out.unwrap_or_else(|| path.with_extension("min.kfz"));
    if let Err(e) = kiln::atomic_file::write(&out, small.encode()) {
        eprintln!("kiln-fuzz: {e}");
        return ExitCode::from(2);
    }
    println!("{location}: {message}\n{} → {} bytes: {}", input.len(), small.len(), out.display());
    ExitCode::SUCCESS
}

/// `--replay PATHS`: runs each stored input once and says what it did.
fn replay(target: Target, paths: &[PathBuf], dir: &Path, ctx: &TargetContext) -> ExitCode {
    let mut panicked = 0;
    // One list of written files for the run: each input's files replace the last one's.
    let mut written = Vec::new();
    for path in stored_inputs(paths) {
        let Ok(bytes) = std::fs::read(&path) else {
            eprintln!("kiln-fuzz: {}: cannot read", path.display());
            return ExitCode::from(2);
        };
        let input = FuzzInput::decode(&bytes, &target.plain_name_for(&path));
        match driver::run_once(target, &input, dir, ctx, &mut written) {
            Outcome::Loaded => println!("{}: loads", path.display()),
            Outcome::Rejected(m) => println!("{}: refused: {}", path.display(), m.lines().next().unwrap_or("")),
            Outcome::Panicked(l, m) => {
                panicked += 1;
                println!("{}: PANICS at {l}: {m}", path.display());
            }
        }
    }
    if panicked == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) }
}

/// Fuzzes each target in turn for the time or number of inputs asked, and reports what it found.
fn fuzz(args: &Args, targets: Vec<Target>, ctx: &TargetContext) -> ExitCode {
    let duration = match (args.seconds, args.minutes) {
        (Some(s), _) => Duration::from_secs_f64(s.max(0.0)),
        (_, Some(m)) => Duration::from_secs_f64(m.max(0.0) * 60.0),
        (None, None) if args.execs.is_some() => Duration::MAX,
        (None, None) => Duration::from_secs(60),
    };
    let samples = args.gltf_samples.clone().or_else(|| {
        let p = args.repo.join("tests/data/gltf");
        p.is_dir().then_some(p)
    });
    let mut found = false;
    let mut reports = Vec::new();
    for target in targets {
        let corpus = target.seeds(&args.repo, samples.as_deref());
        let config = FuzzConfig {
            target,
            seed: args.seed,
            duration,
            max_execs: args.execs,
            work_dir: args.work_dir.join(target.name()),
            crash_dir: args.crash_dir.join(target.name()),
            corpus,
        };
        let report = driver::fuzz(config, ctx);
        if !args.json {
            print_report(&report);
        }
        found |= !report.findings.is_empty();
        reports.push(report);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports).expect("reports serialise"));
    }
    if found { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

/// One target's run as text: its counts, then each finding with where its input was kept.
fn print_report(report: &driver::FuzzReport) {
    println!(
        "{}: {} inputs in {:.1} s ({:.0}/s), {} loaded, {} refused, corpus {} → {}, {} message shapes, {} findings",
        report.target,
        report.execs,
        report.seconds,
        report.execs_per_second,
        report.loaded,
        report.rejected,
        report.corpus_start,
        report.corpus_end,
        report.message_shapes,
        report.findings.len()
    );
    for f in &report.findings {
        println!(
            "  PANIC at {} ({} inputs): {}\n    kept as {}",
            f.location,
            f.hits,
            first_line(&f.message),
            f.input.display()
        );
    }
}

fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or("")
}

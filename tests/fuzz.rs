//! The fuzz harness as part of the suite: a bounded slice of every target, every input that ever
//! crashed a loader replayed as a regression test, and the memory limit shown to stop a run.
//!
//! A slice is the first `execs` inputs of one seed's sequence, stopped early at 50 s so CI's 60 s
//! bound holds on a slow machine. A count, not a time, so that every run tries the same inputs
//! (or fewer): a faster machine does not wander into inputs no run has tried. A failure here
//! reproduces with `target/debug/kiln-fuzz TARGET --execs N --seed 2026`; the long runs
//! (`scripts/fuzz.sh`) explore further.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SLICE_SECONDS: &str = "50";
const SLICE_SEED: &str = "2026";

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn kiln_fuzz(args: &[&str], work: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kiln-fuzz"))
        .args(args)
        .arg("--repo")
        .arg(repo())
        .arg("--work-dir")
        .arg(work.join("work"))
        .arg("--crash-dir")
        .arg(work.join("crashes"))
        .output()
        .expect("kiln-fuzz runs")
}

/// What a failed slice left, with every kept input in hex so that a CI log holds it.
fn explain(out: &Output, work: &Path) -> String {
    let mut text = format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let mut kept: Vec<PathBuf> = walk(&work.join("crashes"));
    kept.extend(walk(&work.join("work")).into_iter().filter(|p| p.ends_with("current.kfz")));
    for p in kept {
        let bytes = std::fs::read(&p).unwrap_or_default();
        let hex: String = bytes.iter().take(8192).map(|b| format!("{b:02x}")).collect();
        text.push_str(&format!("\n{} ({} bytes):\n{hex}\n", p.display(), bytes.len()));
    }
    text
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() { out.extend(walk(&p)) } else { out.push(p) }
    }
    out
}

fn slice(target: &str, execs: u64) {
    let work = tempfile::tempdir().unwrap();
    let execs = execs.to_string();
    let out = kiln_fuzz(
        &[target, "--execs", &execs, "--seconds", SLICE_SECONDS, "--seed", SLICE_SEED, "--json"],
        work.path(),
    );
    assert!(out.status.success(), "the {target} fuzz slice found a failure:\n{}", explain(&out, work.path()));
    let reports: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the report is JSON");
    let report = &reports[0];
    let execs = report["execs"].as_u64().unwrap();
    // A slice that ran nothing, or only refused, would prove nothing about the loader.
    assert!(execs > 100, "{report}");
    assert!(report["loaded"].as_u64().unwrap() > 0, "no input loaded: the seeds are missing? {report}");
    assert!(report["rejected"].as_u64().unwrap() > 0, "no input was refused: nothing was mutated? {report}");
    eprintln!("{target}: {execs} inputs in {:.1} s ({:.0}/s)", report["seconds"], report["execs_per_second"]);
}

#[test]
fn scene_files_with_overrides_survive_a_fuzz_slice() {
    slice("scene", 20000);
}

#[test]
fn material_files_survive_a_fuzz_slice() {
    slice("material", 20000);
}

#[test]
fn gltf_and_glb_files_survive_a_fuzz_slice() {
    slice("gltf", 15000);
}

#[test]
fn image_maps_survive_a_fuzz_slice() {
    slice("image", 15000);
}

#[test]
fn the_wgsl_preprocessor_survives_a_fuzz_slice() {
    slice("wgsl", 5000);
}

#[test]
fn user_shader_annotations_survive_a_fuzz_slice() {
    slice("user_shader", 15000);
}

#[test]
fn every_input_that_once_crashed_a_loader_is_now_refused_cleanly() {
    let root = repo().join("tests/fuzz/regressions");
    let mut replayed = 0;
    for dir in walk(&root)
        .into_iter()
        .filter_map(|p| p.parent().map(Path::to_path_buf))
        .collect::<std::collections::BTreeSet<_>>()
    {
        let target = dir.file_name().unwrap().to_string_lossy().into_owned();
        let work = tempfile::tempdir().unwrap();
        let out = kiln_fuzz(&[&target, "--replay", &dir.to_string_lossy()], work.path());
        assert!(out.status.success(), "{}", explain(&out, work.path()));
        replayed += String::from_utf8_lossy(&out.stdout).lines().count();
    }
    assert!(replayed >= 1, "no regression inputs under {}", root.display());
}

#[test]
fn an_input_that_allocates_past_the_memory_limit_stops_the_run() {
    // At 64 KiB even the harness's own copy of a seed passes the limit: the run must abort and
    // say why, not carry on.
    let work = tempfile::tempdir().unwrap();
    let out = kiln_fuzz(&["gltf", "--execs", "50", "--memory-limit", "64KiB"], work.path());
    assert!(!out.status.success(), "{}", explain(&out, work.path()));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("past the fuzz memory limit"), "{stderr}");
    assert!(work.path().join("work/gltf/current.kfz").is_file(), "the input that tripped it is kept");
}

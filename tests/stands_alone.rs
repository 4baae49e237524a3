//! A clone of the repository on its own builds and passes its tests: nothing in the code, the
//! tests, the scripts or the README reads a path outside the repository.
//!
//! Checked in every text file of `src/`, `tests/`, `scripts/` and `.ci/`, and in `build.rs`,
//! `Cargo.toml` and `README.md`:
//! - `include_bytes!`/`include_str!` paths, resolved against their own file;
//! - paths joined onto the repository root (`repo().join("…")`, `CARGO_MANIFEST_DIR` and `"…"`),
//!   resolved against the root;
//! - every other string literal that starts with `../`, resolved against the root in Rust (the
//!   working folder of the tests and tools) and against its own file in a TOML scene;
//! - any mention of the design folder beside the checkout (`shared/…`).

use std::path::{Component, Path, PathBuf};
mod support;

/// Lines that only look like a path out of the repository: test data, each with why.
const ALLOWED: &[(&str, &str, &str)] = &[
    ("src/fuzz/input.rs", "\"../../etc/passwd\"", "a hostile file name the fuzz input sanitises; never opened"),
    ("src/assets.rs", "\"../../b/c.png\"", "the expected output of a relative-path computation; never opened"),
    (
        "src/assets.rs",
        "\"../../materials/gold.toml\"",
        "joined onto a built-in folder, where `..` cannot leave the built-in tree",
    ),
    (
        "tests/model_materials.rs",
        "\"../../materials/gold.toml\"",
        "typed into the workbench, relative to the scene's folder two levels down",
    ),
];

/// Folders of data rather than code: inputs a test hands to a loader as bytes.
const DATA: &[&str] = &["tests/data/", "tests/fuzz/", "tests/golden/"];

/// Whether `rel`, taken from folder `from` (both relative to the repository root), leaves it:
/// some prefix of the joined path has more `..` than folders.
fn leaves_root(from: &Path, rel: &str) -> bool {
    if Path::new(rel).is_absolute() {
        return true;
    }
    let mut depth = 0i32;
    for c in from.join(rel).components() {
        match c {
            Component::ParentDir => depth -= 1,
            Component::Normal(_) => depth += 1,
            _ => {}
        }
        if depth < 0 {
            return true;
        }
    }
    false
}

/// The string literal that starts right after `at` in `line` (which must be at a `"`).
fn literal_at(line: &str, at: usize) -> Option<&str> {
    let rest = line.get(at..)?.strip_prefix('"')?;
    rest.find('"').map(|end| &rest[..end])
}

/// Every escape in `text`, the file at `file` (relative to the root), as (line, what).
fn escapes(file: &Path, text: &str) -> Vec<(usize, String)> {
    let dir = file.parent().unwrap_or(Path::new(""));
    let rust = file.extension().is_some_and(|e| e == "rs");
    let toml = file.extension().is_some_and(|e| e == "toml") && file != Path::new("Cargo.toml");
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let shared = ["shared", "/gltf-samples"].concat();
        if line.contains(&shared) || line.contains(&["..", "/shared/"].concat()) {
            out.push((n, format!("names the design folder beside the checkout: {}", line.trim())));
        }
        for anchor in ["include_bytes!(", "include_str!("] {
            for (at, _) in line.match_indices(anchor) {
                if let Some(p) = literal_at(line, at + anchor.len())
                    && leaves_root(dir, p)
                {
                    out.push((n, format!("{anchor}\"{p}\") resolves outside the repository")));
                }
            }
        }
        for anchor in ["repo().join(", "CARGO_MANIFEST_DIR\"), "] {
            for (at, _) in line.match_indices(anchor) {
                if let Some(p) = literal_at(line, at + anchor.len())
                    && leaves_root(Path::new(""), p.trim_start_matches('/'))
                {
                    out.push((n, format!("`{p}` joined onto the repository root leaves it")));
                }
            }
        }
        if rust || toml {
            for (at, _) in line.match_indices("\"../") {
                // An include's or a join's path is checked above; `\"../` is inside a string.
                let before = &line[..at];
                if ["include_bytes!(", "include_str!(", "repo().join(", "\\"].iter().any(|a| before.ends_with(a)) {
                    continue;
                }
                let Some(p) = literal_at(line, at) else { continue };
                let from = if toml { dir } else { Path::new("") };
                let allowed = ALLOWED.iter().any(|(f, lit, _)| Path::new(f) == file && line.contains(lit));
                if leaves_root(from, p) && !allowed {
                    out.push((n, format!("\"{p}\" resolves outside the repository")));
                }
            }
        }
    }
    out
}

/// The files the check reads, relative to the root.
fn checked_files(root: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = ["build.rs", "Cargo.toml", "README.md"].iter().map(PathBuf::from).collect();
    let mut stack: Vec<PathBuf> = ["src", "tests", "scripts", ".ci"].iter().map(PathBuf::from).collect();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(root.join(&dir)) else { continue };
        for e in entries.flatten() {
            let rel = dir.join(e.file_name());
            let shown = rel.to_string_lossy().replace('\\', "/");
            if DATA.iter().any(|d| format!("{shown}/").starts_with(d)) {
                continue;
            }
            if e.path().is_dir() {
                stack.push(rel);
            } else {
                out.push(rel);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn nothing_in_the_repository_reads_a_path_outside_it() {
    let root = support::repo();
    let mut found = Vec::new();
    let mut read = 0;
    for file in checked_files(&root) {
        // Images and other binary files hold no paths.
        let Ok(text) = std::fs::read_to_string(root.join(&file)) else { continue };
        read += 1;
        for (line, what) in escapes(&file, &text) {
            found.push(format!("{}:{line}: {what}", file.display()));
        }
    }
    assert!(read > 100, "only {read} files were read: the walk is broken");
    assert!(found.is_empty(), "paths outside the repository:\n{}", found.join("\n"));
}

#[test]
fn every_kind_of_escape_is_caught_when_planted() {
    let planted = [
        ("src/x.rs", "const A: &[u8] = include_bytes!(\"../../outside.bin\");"),
        ("src/deep/x.rs", "const A: &str = include_str!(\"../../../x.txt\");"),
        ("tests/x.rs", "let p = support::repo().join(\"../elsewhere/model.gltf\");"),
        ("tests/x.rs", "let p = concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/../x\");"),
        ("tests/x.rs", "let p = PathBuf::from(\"../sibling/file.png\");"),
        ("tests/scenes/x.toml", "mesh = \"../../../model.glb\""),
        ("README.md", &["read from ../", "shared/design"].concat()),
        ("scripts/x.sh", &["cp -r ", "shared", "/gltf-samples/cube ."].concat()),
    ];
    for (file, line) in planted {
        assert_eq!(escapes(Path::new(file), line).len(), 1, "{file}: `{line}` was not caught");
    }
    // What stays inside is not flagged.
    for (file, line) in [
        ("src/assets.rs", "(\"x\", include_bytes!(\"../assets/models/bunny.glb\")),"),
        ("tests/scenes/x.toml", "mesh = \"../../assets/models/two_nodes.gltf\""),
        ("tests/x.rs", "let p = support::repo().join(\"tests/data/gltf/cube/cube.gltf\");"),
    ] {
        assert!(escapes(Path::new(file), line).is_empty(), "{file}: `{line}` was flagged");
    }
    // An allowed line is allowed only in its own file.
    let line = "FuzzInput::single(\"../../etc/passwd\", vec![])";
    assert!(escapes(Path::new("src/fuzz/input.rs"), line).is_empty());
    assert_eq!(escapes(Path::new("src/fuzz/other.rs"), line).len(), 1);
}

//! A real watcher on a temporary folder (no mocks): every way editors save is one change, a
//! save without a change is none, and a burst of saves settles to the last one.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use kiln::shaders::watcher::FileWatcher;

fn watcher(dir: &Path) -> FileWatcher {
    FileWatcher::new(&[dir.to_path_buf()], Duration::from_millis(30), || {}).expect("watch the folder")
}

/// Every change reported within `window`, polling as an app would each frame.
fn collect(w: &mut FileWatcher, window: Duration) -> Vec<Vec<PathBuf>> {
    let start = Instant::now();
    let mut batches = Vec::new();
    while start.elapsed() < window {
        let b = w.poll();
        if !b.is_empty() {
            batches.push(b);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    batches
}

fn setup() -> (tempfile::TempDir, PathBuf, FileWatcher) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("brdf.wgsl");
    std::fs::write(&file, "fn f() -> f32 { return 1.0; }\n").unwrap();
    let w = watcher(dir.path());
    (dir, file, w)
}

const WINDOW: Duration = Duration::from_millis(600);

#[test]
fn write_in_place_is_one_change() {
    let (_d, file, mut w) = setup();
    std::fs::write(&file, "fn f() -> f32 { return 2.0; }\n").unwrap();
    assert_eq!(collect(&mut w, WINDOW), vec![vec![file]]);
}

#[test]
fn rename_over_is_one_change() {
    let (d, file, mut w) = setup();
    let tmp = d.path().join(".brdf.wgsl.tmp");
    std::fs::write(&tmp, "fn f() -> f32 { return 3.0; }\n").unwrap();
    std::fs::rename(&tmp, &file).unwrap();
    assert_eq!(collect(&mut w, WINDOW), vec![vec![file.clone()]]);
    // The watch survives the replaced inode: the next save is seen too.
    std::fs::write(&file, "fn f() -> f32 { return 4.0; }\n").unwrap();
    assert_eq!(collect(&mut w, WINDOW), vec![vec![file]]);
}

#[test]
fn delete_then_create_is_one_change() {
    let (_d, file, mut w) = setup();
    std::fs::remove_file(&file).unwrap();
    std::fs::write(&file, "fn f() -> f32 { return 5.0; }\n").unwrap();
    assert_eq!(collect(&mut w, WINDOW), vec![vec![file]]);
}

#[test]
fn truncate_then_write_reports_the_written_file_once() {
    let (_d, file, mut w) = setup();
    std::fs::write(&file, "").unwrap();
    // The editor's second step lands after the debounce: the empty file must be held, not reported.
    std::thread::sleep(Duration::from_millis(80));
    assert!(w.poll().is_empty(), "an empty file was reported");
    std::fs::write(&file, "fn f() -> f32 { return 6.0; }\n").unwrap();
    let batches = collect(&mut w, WINDOW);
    assert_eq!(batches, vec![vec![file.clone()]]);
    assert!(std::fs::read_to_string(&file).unwrap().contains("6.0"));
}

#[test]
fn save_without_change_is_no_change() {
    let (_d, file, mut w) = setup();
    std::fs::write(&file, "fn f() -> f32 { return 1.0; }\n").unwrap();
    assert!(collect(&mut w, WINDOW).is_empty());
}

#[test]
fn a_burst_of_saves_settles_to_few_changes_and_the_last_content() {
    let (_d, file, mut w) = setup();
    let start = Instant::now();
    let mut batches = 0;
    for i in 0..100 {
        std::fs::write(&file, format!("fn f() -> f32 {{ return {i}.5; }}\n")).unwrap();
        if !w.poll().is_empty() {
            batches += 1;
        }
    }
    batches += collect(&mut w, WINDOW).len();
    eprintln!("100 saves in {:?} gave {batches} change batches", start.elapsed());
    assert!((1..=5).contains(&batches), "{batches} batches");
    assert!(std::fs::read_to_string(&file).unwrap().contains("99.5"));
}

#[test]
fn other_files_and_editor_temporaries_are_ignored() {
    let (d, _file, mut w) = setup();
    std::fs::write(d.path().join("notes.txt"), "x").unwrap();
    std::fs::write(d.path().join(".brdf.wgsl.swp"), "x").unwrap();
    std::fs::write(d.path().join("brdf.wgsl~"), "x").unwrap();
    assert!(collect(&mut w, WINDOW).is_empty());
}

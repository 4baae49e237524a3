//! Dependencies point one way. Every module of `src/` sits in a tier; a module may use modules
//! of lower tiers, and modules of its own tier only where no cycle forms. The checker reads the
//! `crate::…` paths of every file (in `use` lines and inline), so an edge cannot hide in a long
//! path. The planted-edge tests show that it fails when it should.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// From the bottom up.
const TIERS: &[&[&str]] = &[
    &["toml_doc", "assets", "mesh", "shaders", "settings", "image_f32", "atomic_file", "limits", "map_image"],
    &["material", "gltf_import", "environment"],
    &["scene"],
    &["render", "reference"],
    &["bench", "export", "compare", "batch", "fuzz"],
    &["app", "cli"],
];

/// Crates that belong to one part of Kiln only.
const CONFINED: &[(&str, &[&str])] = &[
    // The UI toolkit lives in the workbench.
    ("egui", &["app"]),
    ("eframe", &["app"]),
    // The plain-data modules know nothing of the GPU.
    ("wgpu", &["render", "bench", "export", "app", "cli"]),
];

fn tier_of(module: &str) -> Option<usize> {
    TIERS.iter().position(|t| t.contains(&module))
}

/// `crate::<name>` occurrences in `text`: the modules it reaches.
fn crate_paths(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].chars().last();
            rest = &rest[i + "crate::".len()..];
            // `kiln_crate::x` or `some_crate::x` are other crates.
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !name.is_empty() {
                out.insert(name);
            } else if rest.starts_with('{') {
                // `use crate::{a, b::c}`: the first segment of each item.
                let inner = rest[1..].split('}').next().unwrap_or("");
                for item in inner.split(',') {
                    let head: String = item.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                    if !head.is_empty() {
                        out.insert(head);
                    }
                }
            }
        }
    }
    out
}

/// Whether `text` names the external crate `krate` (`use krate::`, `krate::` in a path).
fn uses_crate(text: &str, krate: &str) -> bool {
    text.lines().map(|l| l.split("//").next().unwrap_or("")).any(|code| {
        code.match_indices(&format!("{krate}::")).any(|(i, _)| {
            let before = code[..i].chars().last();
            !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':')
        })
    })
}

/// Every violation among `files`, each given as (top-level module, source text).
fn violations(files: &[(String, String)]) -> Vec<String> {
    let mut out = Vec::new();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, text) in files {
        let Some(own) = tier_of(module) else {
            out.push(format!("module `{module}` has no tier"));
            continue;
        };
        for target in crate_paths(text) {
            if target == *module {
                continue;
            }
            match tier_of(&target) {
                None => out.push(format!("`{module}` uses `{target}`, which has no tier")),
                Some(t) if t > own => out.push(format!("`{module}` (tier {own}) uses `{target}` (tier {t})")),
                Some(t) if t == own => {
                    edges.entry(module.clone()).or_default().insert(target);
                }
                Some(_) => {}
            }
        }
        for (krate, allowed) in CONFINED {
            if uses_crate(text, krate) && !allowed.contains(&module.as_str()) {
                out.push(format!("`{module}` uses the `{krate}` crate, which only {allowed:?} may"));
            }
        }
    }
    // A cycle within a tier: depth-first search over the same-tier edges.
    fn reaches(from: &str, to: &str, edges: &BTreeMap<String, BTreeSet<String>>, seen: &mut BTreeSet<String>) -> bool {
        if from == to {
            return true;
        }
        if !seen.insert(from.to_string()) {
            return false;
        }
        edges.get(from).is_some_and(|next| next.iter().any(|n| reaches(n, to, edges, seen)))
    }
    for (a, targets) in &edges {
        for b in targets {
            if reaches(b, a, &edges, &mut BTreeSet::new()) {
                out.push(format!("cycle within a tier: `{a}` → `{b}` → … → `{a}`"));
            }
        }
    }
    out
}

/// Every `.rs` file under `src/`, as (top-level module, text); `lib.rs` and `main.rs` wire the
/// modules together and belong to none.
fn source_files() -> Vec<(String, String)> {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    walk(&src, &mut paths);
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| {
            let rel = p.strip_prefix(&src).unwrap();
            let first = rel.components().next()?.as_os_str().to_string_lossy().into_owned();
            let module = first.strip_suffix(".rs").unwrap_or(&first).to_string();
            // The binaries (main.rs, bin/) use the library from outside, as `kiln::…`.
            if module == "lib" || module == "main" || module == "bin" {
                return None;
            }
            Some((module, std::fs::read_to_string(&p).unwrap()))
        })
        .collect()
}

#[test]
fn dependencies_point_one_way() {
    let files = source_files();
    assert!(files.len() > 40, "the checker must see the whole tree, saw {} files", files.len());
    let modules: BTreeSet<&str> = files.iter().map(|(m, _)| m.as_str()).collect();
    for tier in TIERS {
        for m in *tier {
            assert!(modules.contains(m), "tier module `{m}` not found in src/");
        }
    }
    let v = violations(&files);
    assert!(v.is_empty(), "{} dependency violation(s):\n{}", v.len(), v.join("\n"));
}

#[test]
fn a_planted_upward_edge_fails() {
    let mut files = source_files();
    assert!(violations(&files).is_empty());
    files.push(("scene".into(), "use crate::render::Renderer;\n".into()));
    let v = violations(&files);
    assert_eq!(v, ["`scene` (tier 2) uses `render` (tier 3)"]);
}

#[test]
fn a_planted_cycle_within_a_tier_fails() {
    let files = vec![
        ("bench".to_string(), "use crate::export::export_frame;".to_string()),
        ("export".to_string(), "fn f() { crate::bench::run(); }".to_string()),
    ];
    let v = violations(&files);
    assert_eq!(v.len(), 2, "{v:?}");
    assert!(v.iter().all(|m| m.starts_with("cycle within a tier")), "{v:?}");
}

#[test]
fn grouped_and_inline_paths_are_read() {
    let text = "use crate::{mesh::Mesh, scene::Scene};\nfn f() { let _ = crate::render::passes::PassId::ALL; } // crate::app::x\n";
    assert_eq!(crate_paths(text), BTreeSet::from(["mesh".to_string(), "scene".into(), "render".into()]));
    assert!(uses_crate("use wgpu::Device;", "wgpu"));
    assert!(!uses_crate("use wgpu_naga_bridge::x;", "wgpu"));
    assert!(!uses_crate("// wgpu::Device", "wgpu"));
}

#[test]
fn a_planted_gpu_type_in_the_scene_fails() {
    let files = vec![("scene".to_string(), "pub struct S { t: wgpu::Texture }".to_string())];
    assert_eq!(
        violations(&files),
        ["`scene` uses the `wgpu` crate, which only [\"render\", \"bench\", \"export\", \"app\", \"cli\"] may"]
    );
}

//! Dependencies point one way. Every module of `src/` sits in a tier; a module may use modules
//! of lower tiers, and modules of its own tier only where no cycle forms. The checker parses
//! every file with `syn` and resolves each path into the crate (`use` trees, inline paths,
//! `super::` from the file's own module, `use crate as k`, and paths inside macros), so an edge
//! cannot hide in a long path or a nested group. The planted tests show that it fails when it
//! should.

use std::collections::{BTreeMap, BTreeSet};
mod support;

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

/// The top-level modules that `text`, the source of module `module` (`render::passes::tonemap`,
/// or a top-level name), reaches: read with a real parser, so that `use crate::{a, b::{c}}`
/// groups over many lines, `super::` paths, `use crate as k` aliases, paths inside macros and
/// code after a `//` within a string are all seen. A file that does not parse is an error.
fn crate_paths(module: &str, text: &str) -> Result<BTreeSet<String>, String> {
    Ok(collect(module, text)?.found)
}

/// The [`Collector`] of `text`, the source of module `module`, after a visit of the whole file.
fn collect(module: &str, text: &str) -> Result<Collector, String> {
    let file = syn::parse_file(text).map_err(|e| format!("`{module}` does not parse: {e}"))?;
    let mut c = Collector {
        own: module.split("::").map(String::from).collect(),
        aliases: BTreeSet::from(["crate".to_string()]),
        // `mod x;` of the file: a path starting with `x` is relative to the file's module.
        children: file
            .items
            .iter()
            .filter_map(|i| match i {
                syn::Item::Mod(m) if m.content.is_none() => Some(m.ident.to_string()),
                _ => None,
            })
            .collect(),
        depth: 0,
        found: BTreeSet::new(),
        full: BTreeSet::new(),
    };
    // Aliases first, wherever they are declared in the file.
    struct Aliases<'a>(&'a mut BTreeSet<String>);
    impl<'ast> syn::visit::Visit<'ast> for Aliases<'_> {
        fn visit_use_rename(&mut self, r: &'ast syn::UseRename) {
            if r.ident == "crate" {
                self.0.insert(r.rename.to_string());
            }
        }
    }
    syn::visit::visit_file(&mut Aliases(&mut c.aliases), &file);
    syn::visit::visit_file(&mut c, &file);
    Ok(c)
}

/// Every path into the crate that `text` (module `module`) names, from the crate root
/// (`["render", "passes", "tonemap", "OUTPUT_FORMAT"]`).
fn crate_paths_full(module: &str, text: &str) -> Result<BTreeSet<Vec<String>>, String> {
    Ok(collect(module, text)?.full)
}

/// Collects the crate paths of one file.
struct Collector {
    /// The module the code being visited is in (inline `mod`s pushed on it).
    own: Vec<String>,
    /// Names of the crate root: `crate` and any `use crate as k`.
    aliases: BTreeSet<String>,
    /// The modules the file declares with `mod x;` (its children, in files of their own).
    children: BTreeSet<String>,
    /// How deep in inline `mod`s the visit is (a child's name is relative at depth 0 only).
    depth: usize,
    found: BTreeSet<String>,
    full: BTreeSet<Vec<String>>,
}

impl Collector {
    /// Records the top-level module `segments` names, if it is a path into this crate.
    fn record(&mut self, segments: &[String]) {
        let Some(first) = segments.first() else { return };
        let absolute: Vec<String> = if self.aliases.contains(first) {
            segments[1..].to_vec()
        } else if first == "super" || first == "self" {
            let ups = segments.iter().take_while(|s| *s == "super").count();
            if ups > self.own.len() {
                return;
            }
            let mut base = self.own[..self.own.len() - ups].to_vec();
            base.extend(segments[ups..].iter().filter(|s| *s != "self").cloned());
            base
        } else if self.depth == 0 && self.children.contains(first) {
            // `use pass::FramePass;` in `render/mod.rs`: the child module `render::pass`.
            self.own.iter().chain(segments).cloned().collect()
        } else {
            return;
        };
        if let Some(top) = absolute.first() {
            self.found.insert(top.clone());
            self.full.insert(absolute.clone());
        }
    }

    fn use_tree(&mut self, tree: &syn::UseTree, prefix: &mut Vec<String>) {
        match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                self.use_tree(&p.tree, prefix);
                prefix.pop();
            }
            syn::UseTree::Name(n) => self.record(&[prefix.clone(), vec![n.ident.to_string()]].concat()),
            syn::UseTree::Rename(r) => self.record(&[prefix.clone(), vec![r.ident.to_string()]].concat()),
            syn::UseTree::Glob(_) => self.record(prefix),
            syn::UseTree::Group(g) => {
                for item in &g.items {
                    self.use_tree(item, prefix);
                }
            }
        }
    }

    /// Paths inside a macro's tokens (`format!("{}", crate::x::y())`), which the parser leaves
    /// as tokens: every `root :: name` run.
    fn tokens(&mut self, tokens: proc_macro2::TokenStream) {
        let trees: Vec<proc_macro2::TokenTree> = tokens.into_iter().collect();
        let mut i = 0;
        while i < trees.len() {
            if let proc_macro2::TokenTree::Group(g) = &trees[i] {
                self.tokens(g.stream());
            }
            let mut run = Vec::new();
            let mut j = i;
            while let Some(proc_macro2::TokenTree::Ident(id)) = trees.get(j) {
                run.push(id.to_string());
                let colons = matches!(
                    (trees.get(j + 1), trees.get(j + 2)),
                    (Some(proc_macro2::TokenTree::Punct(a)), Some(proc_macro2::TokenTree::Punct(b)))
                        if a.as_char() == ':' && b.as_char() == ':'
                );
                if !colons {
                    break;
                }
                j += 3;
            }
            // `$crate` in a macro definition is whichever crate uses the macro.
            let dollar = i > 0 && matches!(&trees[i - 1], proc_macro2::TokenTree::Punct(p) if p.as_char() == '$');
            if run.len() > 1 && !dollar {
                self.record(&run);
            }
            i = j.max(i) + 1;
        }
    }
}

impl<'ast> syn::visit::Visit<'ast> for Collector {
    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        self.use_tree(&u.tree, &mut Vec::new());
    }

    fn visit_path(&mut self, p: &'ast syn::Path) {
        let segments: Vec<String> = p.segments.iter().map(|s| s.ident.to_string()).collect();
        self.record(&segments);
        syn::visit::visit_path(self, p);
    }

    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        self.own.push(m.ident.to_string());
        self.depth += 1;
        syn::visit::visit_item_mod(self, m);
        self.depth -= 1;
        self.own.pop();
    }

    fn visit_macro(&mut self, m: &'ast syn::Macro) {
        self.tokens(m.tokens.clone());
        syn::visit::visit_macro(self, m);
    }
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
    for (path, text) in files {
        // Each file is named by its module path; tiers are of the top-level module.
        let module = path.split("::").next().unwrap_or(path).to_string();
        let module = &module;
        let Some(own) = tier_of(module) else {
            out.push(format!("module `{module}` has no tier"));
            continue;
        };
        let targets = match crate_paths(path, text) {
            Ok(t) => t,
            Err(e) => {
                out.push(e);
                continue;
            }
        };
        for target in targets {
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
    out.extend(pass_rules(files));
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

/// Inside the renderer:
/// * a pass (a module of `render::passes`) uses the framework, never another pass nor the pass
///   list (`super::PassId`): what it needs of the others, the plan tells it;
/// * the framework (every module of `render` but `render` itself, which joins the passes to the
///   framework, and `render::passes`) names no pass and no pass id, not even through the
///   renderer's re-exports;
/// * nothing outside `render` reaches into `render::passes` (the renderer re-exports what
///   others need).
/// What `render/mod.rs` re-exports of `render::passes`: naming one is naming the passes.
const PASS_REEXPORTS: &[&str] = &["PassId", "plan_frame", "plan_frame_on", "bloom_plan"];

fn pass_rules(files: &[(String, String)]) -> Vec<String> {
    let mut out = Vec::new();
    for (module, text) in files {
        let Ok(paths) = crate_paths_full(module, text) else { continue };
        let own_pass = module.strip_prefix("render::passes::").map(|p| p.split("::").next().unwrap_or(p));
        let framework = module.starts_with("render::") && !module.starts_with("render::passes");
        for path in paths {
            let shown = path.join("::");
            match path.as_slice() {
                [render, passes, rest @ ..] if render == "render" && passes == "passes" => {
                    if !module.starts_with("render") {
                        out.push(format!("`{module}` reaches into `render::passes` ({shown})"));
                    } else if framework {
                        out.push(format!("framework module `{module}` names the passes ({shown})"));
                    } else if let Some(own) = own_pass {
                        match rest.first() {
                            Some(first) if first == own => {}
                            Some(other) => out.push(format!("pass `{own}` uses `{other}` of render::passes ({shown})")),
                            None => out.push(format!("pass `{own}` uses render::passes ({shown})")),
                        }
                    }
                }
                // The renderer's re-exports of the pass list and of a pass's own items.
                [render, item, ..] if render == "render" && PASS_REEXPORTS.contains(&item.as_str()) => {
                    if framework {
                        out.push(format!("framework module `{module}` names the passes ({shown})"));
                    } else if let Some(own) = own_pass {
                        out.push(format!("pass `{own}` uses `{item}` of render::passes ({shown})"));
                    }
                }
                _ => {}
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Import cycles among the modules of `render` (`render::plan`, `render::passes::bloom`, …, and
/// `render` itself for what its `mod.rs` holds): a path is an edge to the longest module it
/// names.
fn render_cycles(files: &[(String, String)]) -> Vec<String> {
    let modules: BTreeSet<&str> =
        files.iter().map(|(m, _)| m.as_str()).filter(|m| *m == "render" || m.starts_with("render::")).collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, text) in files {
        if !modules.contains(module.as_str()) {
            continue;
        }
        let Ok(paths) = crate_paths_full(module, text) else { continue };
        for path in paths {
            let target = (1..=path.len()).rev().map(|n| path[..n].join("::")).find(|m| modules.contains(m.as_str()));
            if let Some(target) = target
                && target != *module
            {
                edges.entry(module.clone()).or_default().insert(target);
            }
        }
    }
    // Depth-first search for a back edge; each cycle is reported by its members in order.
    fn visit(
        node: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
        out: &mut Vec<String>,
    ) {
        if let Some(at) = stack.iter().position(|s| s == node) {
            let mut cycle = stack[at..].to_vec();
            cycle.push(node.to_string());
            out.push(format!("import cycle in render: {}", cycle.join(" → ")));
            return;
        }
        if !done.insert(node.to_string()) {
            return;
        }
        stack.push(node.to_string());
        for next in edges.get(node).into_iter().flatten() {
            visit(next, edges, stack, done, out);
        }
        stack.pop();
    }
    let mut out = Vec::new();
    let mut done = BTreeSet::new();
    for m in &modules {
        visit(m, &edges, &mut Vec::new(), &mut done, &mut out);
    }
    out
}

/// Every `.rs` file under `src/`, as (top-level module, text); `lib.rs` and `main.rs` wire the
/// modules together and belong to none.
fn source_files() -> Vec<(String, String)> {
    support::rust_sources()
        .into_iter()
        .filter_map(|(mut path, text)| {
            let first = path.first()?;
            let module = first.strip_suffix(".rs").unwrap_or(first);
            // The binaries (main.rs, bin/) use the library from outside, as `kiln::…`.
            if module == "lib" || module == "main" || module == "bin" {
                return None;
            }
            // `render/passes/tonemap.rs` is `render::passes::tonemap`; a `mod.rs` is its folder.
            if let Some(last) = path.last_mut() {
                *last = last.strip_suffix(".rs").unwrap_or(last).to_string();
            }
            if path.last().is_some_and(|l| l == "mod") {
                path.pop();
            }
            Some((path.join("::"), text))
        })
        .collect()
}

#[test]
fn dependencies_point_one_way() {
    let files = source_files();
    assert!(files.len() > 40, "the checker must see the whole tree, saw {} files", files.len());
    let modules: BTreeSet<&str> = files.iter().map(|(m, _)| m.split("::").next().unwrap_or(m)).collect();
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

fn reached(module: &str, text: &str) -> BTreeSet<String> {
    crate_paths(module, text).unwrap_or_else(|e| panic!("{e}"))
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

#[test]
fn grouped_and_inline_paths_are_read() {
    let text = "use crate::{mesh::Mesh, scene::Scene};\nfn f() { let _ = crate::render::passes::PassId::ALL; } // crate::app::x\n";
    assert_eq!(reached("bench", text), set(&["mesh", "scene", "render"]), "a comment is no edge");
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

#[test]
fn multi_line_and_nested_groups_are_read() {
    let text = "use crate::{\n    mesh::Mesh,\n    scene::{\n        Scene,\n        framing::{bounds},\n    },\n    render::{self},\n};\n";
    assert_eq!(reached("app", text), set(&["mesh", "scene", "render"]));
    // A planted upward edge in a nested group fails.
    let v = violations(&[("scene".into(), "use crate::{\n    material::Material,\n    assets::{\n        AssetPath,\n    },\n    render::{Renderer},\n};\n".into())]);
    assert_eq!(v, ["`scene` (tier 2) uses `render` (tier 3)"]);
}

#[test]
fn super_paths_resolve_from_the_files_module() {
    // From `scene/framing.rs`, `super::super::render` is `crate::render`.
    assert_eq!(reached("scene::framing", "use super::super::render::Renderer;\n"), set(&["render"]));
    // From a top-level `mod.rs`, `super::` is the crate root.
    assert_eq!(reached("scene", "fn f() { super::app::run(); }\n"), set(&["app"]));
    // Within the module, and inside an inline `mod tests`, `super::` stays home.
    assert_eq!(reached("scene::framing", "use super::Scene;\nmod tests { use super::*; }\n"), set(&["scene"]));
    let v = violations(&[("scene::framing".into(), "use super::super::render::Renderer;\n".into())]);
    assert_eq!(v, ["`scene` (tier 2) uses `render` (tier 3)"]);
}

#[test]
fn a_crate_alias_is_followed() {
    let text = "use crate as k;\nfn f() { let _ = k::render::Renderer::new; }\n";
    assert_eq!(reached("scene", text), set(&["render"]));
    assert_eq!(violations(&[("scene".into(), text.into())]), ["`scene` (tier 2) uses `render` (tier 3)"]);
}

#[test]
fn code_after_a_double_slash_inside_a_string_is_read() {
    let text = "fn f() -> String { let url = \"http://example.org\"; crate::app::run(); url.into() }\n";
    assert_eq!(reached("scene", text), set(&["app"]));
    assert_eq!(violations(&[("scene".into(), text.into())]), ["`scene` (tier 2) uses `app` (tier 5)"]);
}

#[test]
fn paths_inside_macros_are_read() {
    let text = "fn f() { println!(\"{}\", crate::render::NAME); }\n";
    assert_eq!(reached("scene", text), set(&["render"]));
}

#[test]
fn a_pass_using_another_pass_fails_and_so_does_reaching_into_the_passes_from_outside() {
    let files = vec![
        ("render::passes::tonemap".to_string(), "pub const F: u32 = 1;\n".to_string()),
        ("render::passes::user_post".to_string(), "fn f() -> u32 { super::tonemap::F }\n".to_string()),
        ("app::panels".to_string(), "use crate::render::passes::tonemap::F;\n".to_string()),
    ];
    let v = pass_rules(&files);
    assert_eq!(
        v,
        [
            "`app::panels` reaches into `render::passes` (render::passes::tonemap::F)",
            "pass `user_post` uses `tonemap` of render::passes (render::passes::tonemap::F)",
        ]
    );
    // A pass's own module, and the framework, are what a pass may use.
    let fine = vec![
        (
            "render::passes::user_post".to_string(),
            "use super::user_post::MAX;\nuse crate::render::plan::FINAL;\n".to_string(),
        ),
        ("render".to_string(), "use crate::render::passes::PassId;\n".to_string()),
    ];
    assert!(pass_rules(&fine).is_empty(), "{:?}", pass_rules(&fine));
}

#[test]
fn a_pass_naming_the_pass_list_fails_and_so_does_the_framework_naming_a_pass() {
    let files = vec![
        ("render::passes::tonemap".to_string(), "use super::PassId;\n".to_string()),
        ("render::passes::composite".to_string(), "use crate::render::bloom_plan;\n".to_string()),
        ("render::plan".to_string(), "use crate::render::passes::PassId;\n".to_string()),
        ("render::targets".to_string(), "fn f() { let _ = crate::render::PassId::Bloom; }\n".to_string()),
    ];
    let v = pass_rules(&files);
    assert_eq!(
        v,
        [
            "framework module `render::plan` names the passes (render::passes::PassId)",
            "framework module `render::targets` names the passes (render::PassId::Bloom)",
            "pass `composite` uses `bloom_plan` of render::passes (render::bloom_plan)",
            "pass `tonemap` uses `PassId` of render::passes (render::passes::PassId)",
        ]
    );
}

#[test]
fn there_is_no_import_cycle_in_render() {
    let files = source_files();
    let v = render_cycles(&files);
    assert!(v.is_empty(), "{}", v.join("\n"));
    let v = pass_rules(&files);
    assert!(v.is_empty(), "{} pass rule violation(s):\n{}", v.len(), v.join("\n"));
}

#[test]
fn a_planted_import_cycle_in_render_fails() {
    let files = vec![
        ("render".to_string(), "pub mod plan;\npub mod pass;\npub struct Renderer;\n".to_string()),
        ("render::plan".to_string(), "use crate::render::pass::PassGpu;\n".to_string()),
        ("render::pass".to_string(), "use super::plan::FramePlan;\n".to_string()),
        ("render::targets".to_string(), "use crate::render::Renderer;\n".to_string()),
    ];
    assert_eq!(render_cycles(&files), ["import cycle in render: render::pass → render::plan → render::pass"]);
    // Reaching the renderer's own items from below it is an edge to `render` too.
    let files = vec![
        ("render".to_string(), "use crate::render::targets::Pool;\n".to_string()),
        ("render::targets".to_string(), "use crate::render::Renderer;\n".to_string()),
    ];
    assert_eq!(render_cycles(&files), ["import cycle in render: render → render::targets → render"]);
    // So is a path relative to a child module the file declares (`use targets::Pool;`).
    let files = vec![
        ("render".to_string(), "mod targets;\nuse targets::Pool;\n".to_string()),
        ("render::targets".to_string(), "use crate::render::Renderer;\n".to_string()),
    ];
    assert_eq!(render_cycles(&files), ["import cycle in render: render → render::targets → render"]);
}

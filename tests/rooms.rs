//! Rooms you can hold in your head: no function in `src/` runs over 120 lines. The checker parses
//! every file with `syn` and measures every `fn` item and every method of an `impl` or `trait`
//! block, nested ones and those in `mod tests` included, from its `fn` keyword to its closing
//! brace (doc comments and attributes do not count). The few exceptions are listed with their
//! reason, and an entry that no longer applies fails, so the list cannot rot. The renderer's
//! entry file has a budget of its own. The planted tests show that the check fails when it
//! should.

mod support;

/// The longest a function may be, in lines.
const MAX_LINES: usize = 120;

/// Functions allowed past [`MAX_LINES`]: (path under `src/`, function name, why).
const ALLOWED: &[(&str, &str, &str)] = &[(
    "fuzz/targets.rs",
    "dictionary",
    "a data table: one line per token the mutator may splice in, read as a list, not as steps",
)];

/// `src/render/mod.rs` wires the renderer's modules together; its work lives in them.
const RENDER_MOD_MAX_LINES: usize = 400;

/// One function as the checker saw it.
#[derive(Debug, Clone, PartialEq)]
struct Function {
    name: String,
    /// The line of its `fn` keyword (1-based).
    line: usize,
    /// From its `fn` keyword to its closing brace, both included.
    lines: usize,
}

/// Collects every function of one file, however deeply nested.
#[derive(Default)]
struct Functions(Vec<Function>);

impl Functions {
    fn record(&mut self, sig: &syn::Signature, end: proc_macro2::Span) {
        let start = sig.fn_token.span.start().line;
        let end = end.end().line;
        self.0.push(Function { name: sig.ident.to_string(), line: start, lines: end + 1 - start });
    }
}

impl<'ast> syn::visit::Visit<'ast> for Functions {
    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        self.record(&f.sig, f.block.brace_token.span.close());
        syn::visit::visit_item_fn(self, f);
    }

    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        self.record(&f.sig, f.block.brace_token.span.close());
        syn::visit::visit_impl_item_fn(self, f);
    }

    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        // A method without a default body is one signature; measure it to its `;` all the same.
        let end = match (&f.default, &f.semi_token) {
            (Some(block), _) => block.brace_token.span.close(),
            (None, Some(semi)) => semi.span,
            (None, None) => f.sig.ident.span(),
        };
        self.record(&f.sig, end);
        syn::visit::visit_trait_item_fn(self, f);
    }
}

/// Every function of `text`, in the order they appear. A file that does not parse is an error.
fn functions(text: &str) -> Result<Vec<Function>, String> {
    let file = syn::parse_file(text).map_err(|e| e.to_string())?;
    let mut found = Functions::default();
    syn::visit::visit_file(&mut found, &file);
    Ok(found.0)
}

/// The functions of `text` over [`MAX_LINES`], as `file:line fn_name (N lines)`, with `file`
/// named `path`; those in `allowed` (path, name) are left out.
fn long_functions(path: &str, text: &str, allowed: &[(&str, &str)]) -> Result<Vec<String>, String> {
    Ok(functions(text)
        .map_err(|e| format!("{path} does not parse: {e}"))?
        .into_iter()
        .filter(|f| f.lines > MAX_LINES && !allowed.contains(&(path, f.name.as_str())))
        .map(|f| format!("{path}:{} {} ({} lines)", f.line, f.name, f.lines))
        .collect())
}

/// Every `.rs` file under `src/`, as (path relative to `src/` with `/` separators, text).
fn source_files() -> Vec<(String, String)> {
    support::rust_sources().into_iter().map(|(rel, text)| (rel.join("/"), text)).collect()
}

fn allowed_pairs() -> Vec<(&'static str, &'static str)> {
    ALLOWED.iter().map(|&(path, name, _)| (path, name)).collect()
}

#[test]
fn no_function_is_over_120_lines() {
    let files = source_files();
    assert!(files.len() > 40, "the checker must see the whole tree, saw {} files", files.len());
    let allowed = allowed_pairs();
    let mut long = Vec::new();
    for (path, text) in &files {
        long.extend(long_functions(path, text, &allowed).unwrap());
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_LINES} lines (split them into named steps, or list one in ALLOWED with its reason):\n{}",
        long.join("\n")
    );
}

#[test]
fn every_allowed_function_still_exists_and_is_still_long() {
    let files = source_files();
    let mut stale = Vec::new();
    for &(path, name, why) in ALLOWED {
        assert!(!why.trim().is_empty(), "{path} {name}: an allowed function needs its reason");
        let Some((_, text)) = files.iter().find(|(p, _)| p == path) else {
            stale.push(format!("{path} {name}: no such file"));
            continue;
        };
        let found: Vec<Function> = functions(text).unwrap().into_iter().filter(|f| f.name == name).collect();
        if found.is_empty() {
            stale.push(format!("{path} {name}: no such function"));
        } else if found.iter().all(|f| f.lines <= MAX_LINES) {
            let f = &found[0];
            stale.push(format!("{path}:{} {name}: {} lines, within the limit now", f.line, f.lines));
        }
    }
    assert!(stale.is_empty(), "stale entries in ALLOWED (remove them):\n{}", stale.join("\n"));
}

#[test]
fn the_renderer_entry_file_is_under_400_lines() {
    let path = support::repo().join("src").join("render").join("mod.rs");
    let lines = std::fs::read_to_string(&path).unwrap().lines().count();
    assert!(
        lines < RENDER_MOD_MAX_LINES,
        "src/render/mod.rs has {lines} lines, the budget is under {RENDER_MOD_MAX_LINES}"
    );
}

/// A source file holding one function `name` of exactly `lines` lines, inside `wrap` (`{}` is
/// where the function goes), after a few lines of other code.
fn planted(name: &str, lines: usize, wrap: &str) -> String {
    assert!(lines >= 2);
    let mut f = format!("fn {name}() {{\n");
    for i in 0..lines - 2 {
        f.push_str(&format!("    let _x{i} = {i};\n"));
    }
    f.push_str("}\n");
    format!("//! A planted file.\n\nuse std::fmt;\n\n{}", wrap.replace("{}", &f))
}

#[test]
fn a_planted_long_function_is_reported() {
    let text = planted("too_long", 121, "{}");
    assert_eq!(long_functions("planted.rs", &text, &[]).unwrap(), ["planted.rs:5 too_long (121 lines)"]);
}

#[test]
fn a_planted_function_of_exactly_120_lines_is_not_reported() {
    let text = planted("just_fits", 120, "{}");
    assert_eq!(functions(&text).unwrap()[0].lines, 120);
    assert!(long_functions("planted.rs", &text, &[]).unwrap().is_empty());
}

#[test]
fn planted_long_methods_and_nested_functions_are_reported() {
    for (wrap, name) in [
        ("impl S {\n{}}\n", "in an impl block"),
        ("trait T {\n{}}\n", "in a trait block"),
        ("impl T for S {\n{}}\n", "in a trait impl"),
        ("#[cfg(test)]\nmod tests {\n{}}\n", "in mod tests"),
        ("fn outer() {\n{}}\n", "nested in a function"),
        ("mod a {\n    mod b {\n        impl S {\n{}}\n    }\n}\n", "in nested modules"),
    ] {
        let text = planted("too_long", 121, wrap);
        let long = long_functions("planted.rs", &text, &[]).unwrap();
        assert!(long.iter().any(|l| l.contains(" too_long (121 lines)")), "{name}: not reported: {long:?}");
    }
}

#[test]
fn an_allowed_planted_function_is_not_reported() {
    let text = planted("table", 121, "{}");
    assert!(long_functions("planted.rs", &text, &[("planted.rs", "table")]).unwrap().is_empty());
    // Only the named file's function is allowed, not one of the same name elsewhere.
    assert_eq!(long_functions("other.rs", &text, &[("planted.rs", "table")]).unwrap().len(), 1);
}

#[test]
fn a_file_that_does_not_parse_is_an_error() {
    assert!(long_functions("broken.rs", "fn f( {", &[]).unwrap_err().starts_with("broken.rs does not parse"));
}

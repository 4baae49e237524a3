//! Every accuracy fact the project cites is defined in `docs/accuracy.md`.
//!
//! Code, tests, shaders, scenes and the README cite `accuracy.md` by ID: its sections (§1, §9),
//! its acceptance figures (A1 … A12), the numbered hard cases of §8, and its Appendix table. This
//! test collects those citations from the text files of `src/`, `tests/` (not the data folders
//! `tests/data/`, `tests/fuzz/` and `tests/golden/`), `shaders/`, `assets/` and `README.md`, and
//! requires each ID to have a heading in `docs/accuracy.md` that starts with it. The planted tests
//! show that the check fails when it should.
//!
//! What counts as a citation (the rules are chosen against the citations the repository holds):
//!
//! * **§N**: on a line that mentions `accuracy.md`, or on either of the two lines after it (a
//!   comment that wraps, as in "accuracy.md §9 (…) and the hard cases of §8"). A § number with a
//!   decimal part is another document's ("glTF §3.9.6", "Real-Time Rendering §9.8") and never
//!   counts. `§6–§9` stands for each of §6, §7, §8, §9.
//! * **AN** (`A`, one or two digits, word boundaries on both sides): anywhere in a file that
//!   mentions `accuracy.md`, and on any line that holds a range such as `A1–A9`. A range stands
//!   for each of its members.
//! * **§8 case N**: "§8 case N" anywhere; in `tests/brdf.rs`, whose hard cases are §8's, also
//!   "case N", "cases N and M", "cases 1–11, 13", and the list in parentheses after "cases of §8".
//! * **Appendix**: the word "appendix" (any case) in a file that mentions `accuracy.md`, unless
//!   it is another document's lettered appendix ("glTF 2.0 Appendix B").
//!
//! This file is the checker, not a citer: its examples are not scanned.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

/// The document every citation refers to, relative to the repository root.
const DOC: &str = "docs/accuracy.md";
/// What is scanned for citations, relative to the repository root.
const SCANNED: &[&str] = &["src", "tests", "shaders", "assets", "README.md"];
/// Folders of data rather than text that cites.
const NOT_SCANNED: &[&str] = &["tests/data", "tests/fuzz", "tests/golden"];
/// This checker.
const SELF: &str = "tests/accuracy_doc.rs";
/// The file whose bare "case N" are §8's hard cases.
const HARD_CASE_TESTS: &str = "tests/brdf.rs";
/// How many lines after a mention of accuracy.md a § number still cites it.
const SECTION_CONTEXT_LINES: usize = 2;

/// One ID of accuracy.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Id {
    /// §N, a section.
    Section(u32),
    /// AN, an acceptance figure of §9.
    Fact(u32),
    /// Hard case N of §8.
    Case(u32),
    /// The Appendix table.
    Appendix,
}

impl fmt::Display for Id {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Id::Section(n) => write!(f, "§{n}"),
            Id::Fact(n) => write!(f, "A{n}"),
            Id::Case(n) => write!(f, "§8 case {n}"),
            Id::Appendix => write!(f, "Appendix"),
        }
    }
}

/// Where an ID is cited.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Citation {
    id: Id,
    path: String,
    line: usize,
}

fn is_word_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The digits at the start of `s` as a number, and the rest of `s`.
fn leading_number(s: &str) -> Option<(u32, &str)> {
    let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
    if end == 0 {
        return None;
    }
    Some((s[..end].parse().ok()?, &s[end..]))
}

/// `rest` with a range dash (en dash or hyphen) removed from its start.
fn strip_dash(rest: &str) -> Option<&str> {
    rest.strip_prefix('–').or_else(|| rest.strip_prefix('-'))
}

/// Every `§N` in `line` (a § number with a decimal part is another document's), ranges
/// `§N–§M` and `§N–M` expanded.
fn sections_in(line: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for (at, _) in line.match_indices('§') {
        let after = &line[at + '§'.len_utf8()..];
        let Some((n, rest)) = leading_number(after) else { continue };
        if rest.starts_with('.') && rest[1..].starts_with(|c: char| c.is_ascii_digit()) {
            continue;
        }
        out.push(n);
        if let Some(tail) = strip_dash(rest) {
            let tail = tail.strip_prefix('§').unwrap_or(tail);
            if let Some((m, rest)) = leading_number(tail)
                && m > n
                && !rest.starts_with('.')
            {
                out.extend(n + 1..=m);
            }
        }
    }
    out
}

/// The `AN` token (word boundaries, 1–2 digits) that starts at byte `at` of `line`: N and the
/// rest of the line after it.
fn fact_token(line: &str, at: usize) -> Option<(u32, &str)> {
    if line[..at].chars().next_back().is_some_and(is_word_char) {
        return None;
    }
    let after = line[at..].strip_prefix('A')?;
    let (n, rest) = leading_number(after)?;
    if after.len() - rest.len() > 2 || rest.starts_with(is_word_char) {
        return None;
    }
    Some((n, rest))
}

/// Every `AN` token of `line`, ranges `AN–AM` expanded, and whether the line holds a range.
fn facts_in(line: &str) -> (Vec<u32>, bool) {
    let mut out = Vec::new();
    let mut ranged = false;
    let mut at = 0;
    while let Some(found) = line[at..].find('A') {
        let start = at + found;
        at = start + 1;
        let Some((n, rest)) = fact_token(line, start) else { continue };
        out.push(n);
        at = line.len() - rest.len();
        if let Some(tail) = strip_dash(rest)
            && let Some((m, after)) = fact_token(line, line.len() - tail.len())
            && m > n
        {
            out.extend(n + 1..=m);
            ranged = true;
            at = line.len() - after.len();
        }
    }
    (out, ranged)
}

/// A list of case numbers at the start of `s`: "3", "1 and 5", "3, 8 and 9", "1–11, 13".
fn case_list(s: &str) -> (Vec<u32>, &str) {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some((n, mut tail)) = leading_number(rest) {
        out.push(n);
        if let Some(after) = strip_dash(tail)
            && let Some((m, after)) = leading_number(after)
            && m > n
        {
            out.extend(n + 1..=m);
            tail = after;
        }
        rest = tail;
        let next = [", and ", ", ", " and "].iter().find_map(|sep| rest.strip_prefix(sep));
        match next {
            Some(after) if leading_number(after).is_some() => rest = after,
            _ => break,
        }
    }
    (out, rest)
}

/// Hard-case numbers of `line`: after "§8 case(s)" anywhere, and (where `bare`) after any word
/// "case"/"cases" and in the parentheses that follow "cases of §8".
fn cases_in(line: &str, bare: bool) -> Vec<u32> {
    let mut out = Vec::new();
    // ASCII lowercase keeps every byte offset of `line`.
    let lower = line.to_ascii_lowercase();
    for (at, _) in lower.match_indices("case") {
        if lower[..at].chars().next_back().is_some_and(char::is_alphabetic) {
            continue;
        }
        let cited = bare || lower[..at].trim_end().ends_with("§8");
        if !cited {
            continue;
        }
        let rest = &line[at + 4..];
        let rest = rest.strip_prefix('s').unwrap_or(rest);
        let rest = rest.strip_prefix(' ').or_else(|| rest.strip_prefix('-')).unwrap_or(rest);
        out.extend(case_list(rest).0);
    }
    if bare
        && let Some(at) = lower.find("cases of §8")
        && let Some(open) = line[at..].find('(')
    {
        let inside = &line[at + open + 1..];
        let (list, rest) = case_list(inside);
        if rest.starts_with(')') {
            out.extend(list);
        }
    }
    out
}

/// Whether `line` names "appendix" as accuracy.md's: not a lettered appendix ("Appendix B").
fn cites_appendix(line: &str) -> bool {
    let lower = line.to_ascii_lowercase();
    lower.match_indices("appendix").any(|(at, _)| {
        let rest = &line[at + "appendix".len()..];
        let mut chars = rest.chars();
        let lettered = chars.next() == Some(' ')
            && chars.next().is_some_and(|c| c.is_ascii_uppercase())
            && !chars.next().is_some_and(is_word_char);
        !lettered && !lower[..at].chars().next_back().is_some_and(char::is_alphabetic)
    })
}

/// Every citation of an accuracy.md ID in `text`, the file at `path` (relative to the root).
fn citations(path: &str, text: &str) -> Vec<Citation> {
    let lines: Vec<&str> = text.lines().collect();
    let file_cites = text.contains("accuracy.md");
    let bare_cases = path == HARD_CASE_TESTS;
    let mut out = Vec::new();
    let mut since_mention: Option<usize> = None;
    for (i, line) in lines.iter().enumerate() {
        let mut cite = |id| out.push(Citation { id, path: path.to_string(), line: i + 1 });
        if line.contains("accuracy.md") {
            since_mention = Some(0);
        }
        if since_mention.is_some_and(|k| k <= SECTION_CONTEXT_LINES) {
            for n in sections_in(line) {
                cite(Id::Section(n));
            }
        }
        let (facts, ranged) = facts_in(line);
        if file_cites || ranged {
            for n in facts {
                cite(Id::Fact(n));
            }
        }
        for n in cases_in(line, bare_cases) {
            cite(Id::Case(n));
        }
        if file_cites && cites_appendix(line) {
            cite(Id::Appendix);
        }
        since_mention = since_mention.map(|k| k + 1);
    }
    out
}

/// The IDs `doc` defines: those a heading starts with ("## §1 …", "### A1 — …",
/// "### §8 case 3 — …", "## Appendix — …"). Lines in fenced code blocks are not headings.
fn definitions(doc: &str) -> BTreeSet<Id> {
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in doc.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !trimmed.starts_with('#') {
            continue;
        }
        let title = trimmed.trim_start_matches('#');
        let Some(title) = title.strip_prefix(' ') else { continue };
        let title = title.trim_start();
        if let Some(rest) = title.strip_prefix("§8 case ")
            && let Some((n, rest)) = leading_number(rest)
            && !rest.starts_with(is_word_char)
        {
            out.insert(Id::Case(n));
        } else if let Some(rest) = title.strip_prefix('§')
            && let Some((n, rest)) = leading_number(rest)
            && !rest.starts_with(|c: char| is_word_char(c) || c == '.')
        {
            out.insert(Id::Section(n));
        } else if let Some(rest) = title.strip_prefix('A')
            && let Some((n, rest)) = leading_number(rest)
            && !rest.starts_with(is_word_char)
        {
            out.insert(Id::Fact(n));
        } else if title.strip_prefix("Appendix").is_some_and(|rest| !rest.starts_with(is_word_char)) {
            out.insert(Id::Appendix);
        }
    }
    out
}

/// The cited IDs that `defined` lacks, each with where it is cited.
fn undefined(citations: &[Citation], defined: &BTreeSet<Id>) -> BTreeMap<Id, Vec<String>> {
    let mut out: BTreeMap<Id, Vec<String>> = BTreeMap::new();
    for c in citations.iter().filter(|c| !defined.contains(&c.id)) {
        out.entry(c.id).or_default().push(format!("{}:{}", c.path, c.line));
    }
    out
}

/// One line per undefined ID, with up to three places that cite it.
fn report(missing: &BTreeMap<Id, Vec<String>>) -> String {
    missing
        .iter()
        .map(|(id, at)| {
            let more = if at.len() > 3 { format!(" and {} more", at.len() - 3) } else { String::new() };
            format!("  {id}: cited at {}{more}", at[..at.len().min(3)].join(", "))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `path` relative to the root, with forward slashes.
fn relative(path: &Path) -> String {
    let rel = path.strip_prefix(root()).unwrap_or(path);
    rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/")
}

/// The UTF-8 files under `dir` (or `dir` itself), skipping the data folders and this checker.
fn collect(dir: &Path, out: &mut Vec<(String, String)>) {
    let rel = relative(dir);
    if NOT_SCANNED.contains(&rel.as_str()) || rel == SELF {
        return;
    }
    if dir.is_dir() {
        let mut entries: Vec<PathBuf> =
            std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{rel}: {e}")).map(|e| e.unwrap().path()).collect();
        entries.sort();
        for entry in entries {
            collect(&entry, out);
        }
    } else if let Ok(text) = String::from_utf8(std::fs::read(dir).unwrap_or_else(|e| panic!("{rel}: {e}"))) {
        out.push((rel, text));
    }
}

/// Every scanned text file of the repository, as (path relative to the root, text).
fn repository_texts() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for top in SCANNED {
        collect(&root().join(top), &mut out);
    }
    out
}

fn doc_definitions() -> BTreeSet<Id> {
    let path = root().join(DOC);
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{DOC} cannot be read: {e}"));
    definitions(&doc)
}

fn ids(citations: &[Citation]) -> BTreeSet<Id> {
    citations.iter().map(|c| c.id).collect()
}

#[test]
fn every_cited_accuracy_id_is_defined_in_docs_accuracy_md() {
    let cited: Vec<Citation> = repository_texts().iter().flat_map(|(path, text)| citations(path, text)).collect();
    let cited_ids = ids(&cited);
    eprintln!(
        "{} citations of {} IDs: {}",
        cited.len(),
        cited_ids.len(),
        cited_ids.iter().map(Id::to_string).collect::<Vec<_>>().join(", ")
    );
    // The scan sees the citations it is known to have to see (else an empty scan would pass).
    for known in [Id::Section(1), Id::Section(9), Id::Fact(1), Id::Fact(12), Id::Case(1), Id::Case(25), Id::Appendix] {
        assert!(cited_ids.contains(&known), "the scan missed the citation of {known}");
    }
    let missing = undefined(&cited, &doc_definitions());
    assert!(missing.is_empty(), "IDs cited but not defined by a heading of {DOC}:\n{}", report(&missing));
}

#[test]
fn a_citation_of_an_undefined_id_is_reported() {
    let defined = doc_definitions();
    let mut planted = citations("src/planted.rs", "// Within 1e-3, as accuracy.md A99 and §42 require.\n");
    planted.extend(citations(HARD_CASE_TESTS, "    // Case 99: a hard case accuracy.md does not have.\n"));
    assert_eq!(ids(&planted), BTreeSet::from([Id::Section(42), Id::Fact(99), Id::Case(99)]));
    let missing = undefined(&planted, &defined);
    assert_eq!(missing.keys().copied().collect::<Vec<_>>(), [Id::Section(42), Id::Fact(99), Id::Case(99)]);
    assert_eq!(missing[&Id::Fact(99)], ["src/planted.rs:1"]);
    let text = report(&missing);
    assert!(text.contains("A99: cited at src/planted.rs:1"), "{text}");
    assert!(text.contains("§8 case 99: cited at tests/brdf.rs:1"), "{text}");
    // Beside a defined ID, only the undefined one is reported.
    let mixed = citations("README.md", "| check (accuracy.md; A1 and A98) |\n");
    assert_eq!(undefined(&mixed, &defined).keys().copied().collect::<Vec<_>>(), [Id::Fact(98)]);
}

#[test]
fn ranges_stand_for_each_of_their_members() {
    let text = "//! accuracy.md §9 (A1–A4, A6–A9; A5 is not tested) and §6–§9\n\
                //! and the hard cases of §8 that concern a BRDF evaluation (1–13, 24, 25).\n";
    let found = ids(&citations(HARD_CASE_TESTS, text));
    let mut expected: BTreeSet<Id> = (6..=9).map(Id::Section).collect();
    expected.extend((1..=9).map(Id::Fact));
    expected.extend((1..=13).chain([24, 25]).map(Id::Case));
    assert_eq!(found, expected);
    // A range outside any mention of accuracy.md is still a citation of its members.
    let support = ids(&citations("tests/support/mod.rs", "/// (single scattering, the A1–A3 checks)\n"));
    assert_eq!(support, BTreeSet::from([Id::Fact(1), Id::Fact(2), Id::Fact(3)]));
}

#[test]
fn hard_cases_are_read_in_their_written_forms() {
    let lines = "// Cases 1 and 5: v = l = n\n// Cases 3, 8 and 9 together\n// Hard cases 1–11, 13\n\
                 // A9 / case 25, case 12\n// the case-1 bound\n    let mut cases = Vec::new();\n";
    let found = ids(&citations(HARD_CASE_TESTS, lines));
    let expected: BTreeSet<Id> = (1..=13).chain([25]).map(Id::Case).collect();
    assert_eq!(found, expected);
    // Elsewhere only "§8 case N" cites a hard case: a WGSL `case 3:` does not.
    assert_eq!(ids(&citations("shaders/x.wgsl", "        case 3: { d = v; }\n")), BTreeSet::new());
    assert_eq!(
        ids(&citations("src/x.rs", "// see accuracy.md §8 case 7\n")),
        BTreeSet::from([Id::Section(8), Id::Case(7)])
    );
}

#[test]
fn other_documents_sections_and_appendices_are_not_citations() {
    // A § number with a decimal part, even beside a mention of accuracy.md, is another document's.
    let text = "// Guards (accuracy.md §2); glTF §3.9.2 packs roughness in G\n\
                // Energy-normalised (Real-Time Rendering, 4th ed., §9.8)\n\
                // as in glTF 2.0 Appendix B: f = D·V·F\n";
    assert_eq!(ids(&citations("shaders/brdf.wgsl", text)), BTreeSet::from([Id::Section(2)]));
    // A § number far from any mention of accuracy.md is not counted.
    let far = "// accuracy.md §7\n//\n//\n// glTF §5\n";
    assert_eq!(ids(&citations("src/x.rs", far)), BTreeSet::from([Id::Section(7)]));
    // Without a mention of accuracy.md in the file, A-tokens, "Appendix" and § are not counted.
    assert_eq!(ids(&citations("src/x.rs", "// A4 paper, Appendix, §3\n")), BTreeSet::new());
    // Identifiers and hex digits are not tokens.
    assert_eq!(ids(&citations("src/x.rs", "// accuracy.md: 0xA1, A100, A1x, MA1\n")), BTreeSet::new());
}

#[test]
fn a_heading_defines_only_the_id_it_starts_with() {
    let doc = "# Accuracy (A1–A12, §1)\n## §1 Reference formulas\n### A4 — albedo against the Appendix\n\
               ### §8 case 3 — grazing view\n## Appendix — reference values\n\
               Body text: ## §5 is not a heading, nor is A6.\n```\n# §7 in a code block\n```\n";
    assert_eq!(definitions(doc), BTreeSet::from([Id::Section(1), Id::Fact(4), Id::Case(3), Id::Appendix]));
}

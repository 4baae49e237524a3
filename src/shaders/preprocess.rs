//! `#import "file.wgsl"` and `#ifdef NAME` / `#ifndef` / `#else` / `#endif`, with a source map.
//!
//! Imports resolve against the shader root, are included once, and a cycle is an error that
//! names it. Lines are copied verbatim, so a column in the composed text is the column in the
//! original; each composed line records the file and line it came from.

use super::{ShaderDiagnostic, ShaderError};

/// Where one composed line came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceLine {
    /// Index into [`ComposedSource::files`].
    pub file: usize,
    /// 1-based line in that file.
    pub line: u32,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComposedSource {
    pub text: String,
    /// Every file that went in, the entry file first.
    pub files: Vec<String>,
    /// Per composed line (0-based index), its origin.
    pub lines: Vec<SourceLine>,
    /// The original text of each file, for source snippets.
    pub sources: Vec<String>,
}

impl ComposedSource {
    /// A diagnostic at a composed (line, byte column), mapped back to its file.
    pub fn diagnostic(&self, at: Option<(u32, u32)>, message: String) -> ShaderDiagnostic {
        let Some((line, byte_col)) = at else {
            return ShaderDiagnostic {
                file: self.files[0].clone(),
                line: None,
                column: None,
                message,
                source_line: None,
            };
        };
        let origin = self.lines.get(line.saturating_sub(1) as usize);
        let Some(origin) = origin else {
            return ShaderDiagnostic {
                file: self.files[0].clone(),
                line: None,
                column: None,
                message,
                source_line: None,
            };
        };
        let src_line = self.sources[origin.file].lines().nth(origin.line as usize - 1).unwrap_or("").to_string();
        // naga reports byte columns; a person counts characters.
        let byte = (byte_col.saturating_sub(1) as usize).min(src_line.len());
        let column = src_line.get(..byte).map(|s| s.chars().count() as u32 + 1).unwrap_or(byte_col);
        ShaderDiagnostic {
            file: self.files[origin.file].clone(),
            line: Some(origin.line),
            column: Some(column),
            message,
            source_line: Some(src_line),
        }
    }
}

fn directive_error(file: &str, line: u32, text: &str, message: String) -> ShaderError {
    let column = text.find('#').map(|c| c as u32 + 1);
    ShaderError::Diagnostic(ShaderDiagnostic {
        file: file.to_string(),
        line: Some(line),
        column,
        message,
        source_line: Some(text.to_string()),
    })
}

/// Composes `entry` and everything it imports.
pub fn compose(
    entry: &str,
    defines: &[&str],
    read: &mut dyn FnMut(&str) -> Result<String, ShaderError>,
) -> Result<ComposedSource, ShaderError> {
    let mut out = ComposedSource { text: String::new(), files: Vec::new(), lines: Vec::new(), sources: Vec::new() };
    let mut stack = Vec::new();
    include(entry, defines, read, &mut out, &mut stack, None)?;
    Ok(out)
}

fn include(
    name: &str,
    defines: &[&str],
    read: &mut dyn FnMut(&str) -> Result<String, ShaderError>,
    out: &mut ComposedSource,
    stack: &mut Vec<String>,
    from: Option<(&str, u32, &str)>,
) -> Result<(), ShaderError> {
    if let Some(pos) = stack.iter().position(|s| s == name) {
        let mut cycle: Vec<&str> = stack[pos..].iter().map(String::as_str).collect();
        cycle.push(name);
        let (file, line, text) = from.expect("a cycle needs an importer");
        return Err(directive_error(file, line, text, format!("import cycle: {}", cycle.join(" → "))));
    }
    if out.files.iter().any(|f| f == name) {
        return Ok(()); // included once
    }
    let text = match read(name) {
        Ok(t) => t,
        Err(e) => {
            return Err(match (from, e) {
                (Some((file, line, src)), ShaderError::NotFound { .. }) => {
                    directive_error(file, line, src, format!("imported file `{name}` not found"))
                }
                (_, e) => e,
            });
        }
    };
    if text.trim().is_empty() {
        // An editor that truncates before writing shows an empty file mid-save: never compile it.
        return Err(ShaderError::Diagnostic(ShaderDiagnostic {
            file: name.to_string(),
            line: None,
            column: None,
            message: "the file is empty (it may be in the middle of a save)".into(),
            source_line: None,
        }));
    }
    let file_index = out.files.len();
    out.files.push(name.to_string());
    out.sources.push(text.clone());
    stack.push(name.to_string());
    // Each #if level: (this branch active, some branch of this level was taken).
    let mut conditions: Vec<(bool, bool)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i as u32 + 1;
        let trimmed = raw.trim();
        let active = conditions.iter().all(|(a, _)| *a);
        if let Some(rest) = trimmed.strip_prefix('#') {
            let mut words = rest.split_whitespace();
            let keyword = words.next().unwrap_or("");
            let arg = words.next();
            match keyword {
                "import" => {
                    if !active {
                        continue;
                    }
                    let target = arg
                        .and_then(|a| a.strip_prefix('"'))
                        .and_then(|a| a.strip_suffix('"'))
                        .ok_or_else(|| directive_error(name, line_no, raw, "expected #import \"file.wgsl\"".into()))?;
                    include(target, defines, read, out, stack, Some((name, line_no, raw)))?;
                }
                "ifdef" | "ifndef" => {
                    let def =
                        arg.ok_or_else(|| directive_error(name, line_no, raw, format!("#{keyword} needs a name")))?;
                    let is_set = defines.contains(&def);
                    let taken = if keyword == "ifdef" { is_set } else { !is_set };
                    conditions.push((taken, taken));
                }
                "else" => {
                    let last = conditions
                        .last_mut()
                        .ok_or_else(|| directive_error(name, line_no, raw, "#else without #ifdef".into()))?;
                    *last = (!last.1, true);
                }
                "endif" => {
                    conditions
                        .pop()
                        .ok_or_else(|| directive_error(name, line_no, raw, "#endif without #ifdef".into()))?;
                }
                _ => {
                    return Err(directive_error(name, line_no, raw, format!("unknown directive #{keyword}")));
                }
            }
            continue;
        }
        if active {
            out.text.push_str(raw);
            out.text.push('\n');
            out.lines.push(SourceLine { file: file_index, line: line_no });
        }
    }
    if !conditions.is_empty() {
        return Err(directive_error(name, text.lines().count() as u32, "", "#ifdef without #endif".into()));
    }
    stack.pop();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn files(pairs: &[(&str, &str)]) -> HashMap<String, String> {
        pairs.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect()
    }

    fn run(map: &HashMap<String, String>, entry: &str, defines: &[&str]) -> Result<ComposedSource, ShaderError> {
        compose(entry, defines, &mut |n| {
            map.get(n).cloned().ok_or(ShaderError::NotFound { name: n.into(), root: None })
        })
    }

    #[test]
    fn imports_are_included_once_and_mapped() {
        let m = files(&[("a", "#import \"b\"\n#import \"c\"\nA"), ("b", "#import \"c\"\nB"), ("c", "C")]);
        let c = run(&m, "a", &[]).unwrap();
        assert_eq!(c.text, "C\nB\nA\n");
        assert_eq!(c.lines[1], SourceLine { file: 1, line: 2 });
        assert_eq!(c.files, vec!["a", "b", "c"]);
    }

    #[test]
    fn import_cycle_is_an_error_naming_the_cycle() {
        let m = files(&[("a", "#import \"b\""), ("b", "\n#import \"a\"")]);
        let e = run(&m, "a", &[]).unwrap_err().to_string();
        assert!(e.contains("a → b → a"), "{e}");
        assert!(e.starts_with("b:2:1"), "{e}");
    }

    #[test]
    fn defines_select_branches() {
        let m = files(&[("a", "#ifdef X\nx\n#else\nnot_x\n#endif\n#ifndef Y\nno_y\n#endif")]);
        assert_eq!(run(&m, "a", &["X"]).unwrap().text, "x\nno_y\n");
        assert_eq!(run(&m, "a", &["Y"]).unwrap().text, "not_x\n");
    }

    #[test]
    fn empty_file_is_an_error_not_an_empty_shader() {
        let m = files(&[("a", "#import \"b\"\nA"), ("b", "  \n")]);
        let e = run(&m, "a", &[]).unwrap_err().to_string();
        assert!(e.starts_with("b: error: the file is empty"), "{e}");
    }

    #[test]
    fn missing_import_names_the_importing_line() {
        let m = files(&[("a", "\n\n#import \"nope.wgsl\"")]);
        let e = run(&m, "a", &[]).unwrap_err().to_string();
        assert!(e.starts_with("a:3:1: error: imported file `nope.wgsl` not found"), "{e}");
    }
}

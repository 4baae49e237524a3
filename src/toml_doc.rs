//! Reading hand-edited TOML with errors a person can act on.
//!
//! Scene and material files are edited by hand, so every error names the file, the line and the
//! key. Syntax errors come from the parser with a span; type errors and range checks come with a
//! key path (`lights[1].intensity`), which is mapped back to a line through a spanned parse of the
//! original text. `--set key=value` overrides are applied to the parsed table before typing, so
//! they go through exactly the same checks as the file.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};

/// An error in a TOML document, located as precisely as the source allows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), key.as_ref().map(|k| format!(": key `{k}`")).unwrap_or_default())]
pub struct DocError {
    /// The file the text came from.
    pub path: PathBuf,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// Dotted key path (`post.exposure_ev`, `lights[0].color`), where known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// One `--set key=value` override. The value is parsed as a TOML value, falling back to a bare
/// string so that `--set post.tonemap=agx` works without quotes.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: toml::Value,
}

impl std::str::FromStr for Override {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (key, raw) = s.split_once('=').ok_or_else(|| format!("`{s}` is not of the form key=value"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(format!("`{s}` has an empty key"));
        }
        let raw = raw.trim();
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.to_string()));
        Ok(Override { key: key.to_string(), value })
    }
}

/// One step of a key path.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// `a.b[0].c`, with TOML's quoted keys for names holding dots or spaces:
/// `objects[0].materials."Metal Parts.001".roughness`.
fn parse_key_path(key: &str) -> Option<Vec<Step>> {
    let mut steps = Vec::new();
    let mut rest = key;
    loop {
        // One segment: a quoted or bare name (either may be empty before an index), then indices.
        let (name, after) = if let Some(quoted) = rest.strip_prefix('"') {
            let end = quoted.find('"')?;
            (Some(&quoted[..end]), &quoted[end + 1..])
        } else {
            let end = rest.find(['.', '[', ']', '"']).unwrap_or(rest.len());
            ((end > 0).then_some(&rest[..end]), &rest[end..])
        };
        match name {
            Some(name) => steps.push(Step::Key(name.to_string())),
            None if !after.starts_with('[') => return None,
            None => {}
        }
        rest = after;
        while let Some(stripped) = rest.strip_prefix('[') {
            let end = stripped.find(']')?;
            steps.push(Step::Index(stripped[..end].parse().ok()?));
            rest = &stripped[end + 1..];
        }
        match rest.strip_prefix('.') {
            Some(next) if !next.is_empty() => rest = next,
            Some(_) => return None,
            None if rest.is_empty() => break,
            None => return None,
        }
    }
    (!steps.is_empty()).then_some(steps)
}

/// A parsed TOML document that remembers its text for locating errors.
pub struct TomlDoc {
    path: PathBuf,
    text: String,
    table: toml::Table,
}

impl TomlDoc {
    /// Parses `text`; a syntax error is reported with its line.
    pub fn parse(path: &Path, text: &str) -> Result<Self, DocError> {
        match toml::from_str::<toml::Table>(text) {
            Ok(table) => Ok(TomlDoc { path: path.to_path_buf(), text: text.to_string(), table }),
            Err(e) => Err(DocError {
                path: path.to_path_buf(),
                line: e.span().map(|s| line_of_offset(text, s.start)),
                key: None,
                message: e.message().trim().to_string(),
            }),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Sets `key` (a dotted path, `[i]` for array elements) to `value`, creating tables as needed.
    pub fn apply_override(&mut self, ov: &Override) -> Result<(), DocError> {
        let bad =
            |message: String| DocError { path: self.path.clone(), line: None, key: Some(ov.key.clone()), message };
        let steps =
            parse_key_path(&ov.key).ok_or_else(|| bad("is not a valid key path (use a.b.c or a[0].b)".into()))?;
        // Work on a copy so that a failed override leaves the document untouched.
        let mut root = toml::Value::Table(self.table.clone());
        set_path(&mut root, &steps, ov.value.clone()).map_err(bad)?;
        match root {
            toml::Value::Table(t) => self.table = t,
            _ => unreachable!("the root is always a table"),
        }
        Ok(())
    }

    /// The value at key path `key` (`objects[0].material`), if the document has one.
    pub fn value_at(&self, key: &str) -> Option<&toml::Value> {
        let mut current: Option<&toml::Value> = None;
        for step in parse_key_path(key)? {
            current = match (current, step) {
                (None, Step::Key(k)) => self.table.get(&k),
                (Some(v), Step::Key(k)) => v.as_table()?.get(&k),
                (Some(v), Step::Index(i)) => v.as_array()?.get(i),
                (None, Step::Index(_)) => None,
            };
            current?;
        }
        current
    }

    /// Replaces `preset = "name"` in the table at `path` by the preset's keys, under the keys the
    /// table gives itself: `[post.bloom] preset = "seed"` plus `intensity = 2` is the seed preset
    /// with intensity 2.
    pub fn expand_preset(
        &mut self,
        path: &[&str],
        preset: impl Fn(&str) -> Option<toml::Table>,
    ) -> Result<(), DocError> {
        let mut table = &mut self.table;
        for key in path {
            match table.get_mut(*key) {
                Some(toml::Value::Table(t)) => table = t,
                _ => return Ok(()),
            }
        }
        let Some(name) = table.remove("preset") else { return Ok(()) };
        let key = format!("{}.preset", path.join("."));
        let line = line_of_key(&self.text, &key);
        let err = |message: String| DocError { path: self.path.clone(), line, key: Some(key.clone()), message };
        let name = name.as_str().ok_or_else(|| err("must be a string".into()))?.to_string();
        let mut expanded = preset(&name).ok_or_else(|| err(format!("unknown preset `{name}`")))?;
        for (k, v) in std::mem::take(table) {
            expanded.insert(k, v);
        }
        *table = expanded;
        Ok(())
    }

    /// Deserializes into `T`, reporting the key path and line of the first problem.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, DocError> {
        let value = toml::Value::Table(self.table.clone());
        serde_path_to_error::deserialize::<_, T>(value).map_err(|e| {
            let path = e.path().to_string();
            let message = e.inner().message().trim().to_string();
            let mut key = (path != "." && !path.is_empty()).then_some(path);
            // `deny_unknown_fields` names the field in its message, not in the path.
            if let Some(field) = message.strip_prefix("unknown field `").and_then(|m| m.split('`').next()) {
                key = Some(match key {
                    Some(k) if k == field || k.ends_with(&format!(".{field}")) => k,
                    Some(k) => format!("{k}.{field}"),
                    None => field.to_string(),
                });
            }
            self.error(key.as_deref(), message)
        })
    }

    /// An error about `key` with its line looked up in the original text.
    pub fn error(&self, key: Option<&str>, message: impl Into<String>) -> DocError {
        DocError {
            path: self.path.clone(),
            line: key.and_then(|k| line_of_key(&self.text, k)),
            key: key.map(str::to_string),
            message: message.into(),
        }
    }
}

fn set_path(current: &mut toml::Value, steps: &[Step], value: toml::Value) -> Result<(), String> {
    let Some((step, rest)) = steps.split_first() else {
        *current = value;
        return Ok(());
    };
    match step {
        Step::Key(k) => {
            let table = current.as_table_mut().ok_or_else(|| format!("`{k}` is inside a value that is not a table"))?;
            let next_is_index = matches!(rest.first(), Some(Step::Index(_)));
            let slot = table.entry(k.clone()).or_insert_with(|| {
                if next_is_index { toml::Value::Array(Vec::new()) } else { toml::Value::Table(Default::default()) }
            });
            set_path(slot, rest, value)
        }
        Step::Index(idx) => {
            let array =
                current.as_array_mut().ok_or_else(|| format!("[{idx}] indexes a value that is not an array"))?;
            let len = array.len();
            let slot = array
                .get_mut(*idx)
                .ok_or_else(|| format!("index {idx} is out of range (the array has {len} elements)"))?;
            set_path(slot, rest, value)
        }
    }
}

/// 1-based line of a byte offset.
pub fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

/// The line on which `key` (a dotted path) is written in `text`, or the line of its nearest
/// written ancestor (a value that came from `--set` has no line of its own).
pub fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let steps = parse_key_path(key)?;
    let root = DeTable::parse(text).ok()?;
    let mut best = None;
    let mut current = DeValue::Table(root.into_inner());
    for step in steps {
        let next = match (&step, &current) {
            (Step::Key(k), DeValue::Table(t)) => {
                t.iter().find(|(name, _)| name.get_ref().as_ref() == k.as_str()).map(|(name, v)| {
                    best = Some(name.span().start);
                    v.clone()
                })
            }
            (Step::Index(i), DeValue::Array(a)) => a.get(*i).map(|v| {
                best = Some(v.span().start);
                v.clone()
            }),
            _ => None,
        };
        match next {
            Some(v) => current = v.into_inner(),
            None => break,
        }
    }
    best.map(|off| line_of_offset(text, off))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn override_parses_typed_and_bare_values() {
        let o: Override = "post.exposure_ev=1.5".parse().unwrap();
        assert_eq!(o.value, toml::Value::Float(1.5));
        let o: Override = "post.tonemap=agx".parse().unwrap();
        assert_eq!(o.value, toml::Value::String("agx".into()));
        let o: Override = "camera.position=[1,2,3]".parse().unwrap();
        assert!(o.value.is_array());
        assert!("nokey".parse::<Override>().is_err());
    }

    #[test]
    fn key_paths_take_quoted_names_with_dots() {
        let steps = parse_key_path(r#"objects[0].materials."Metal Parts.001".roughness"#).unwrap();
        assert_eq!(
            steps,
            [
                Step::Key("objects".into()),
                Step::Index(0),
                Step::Key("materials".into()),
                Step::Key("Metal Parts.001".into()),
                Step::Key("roughness".into())
            ]
        );
        assert_eq!(parse_key_path("a.b[2][3].c").unwrap().len(), 5);
        for bad in ["a..b", "a.", "a[x]", "\"open", "a]b"] {
            assert!(parse_key_path(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn key_lines_are_found_through_tables_and_arrays() {
        let text = "[camera]\nfov_y_deg = 30\n\n[[lights]]\nintensity = 1\n\n[[lights]]\n\nintensity = -2\n";
        assert_eq!(line_of_key(text, "camera.fov_y_deg"), Some(2));
        assert_eq!(line_of_key(text, "lights[1].intensity"), Some(9));
        assert_eq!(line_of_key(text, "lights[0]"), Some(4));
    }

    #[test]
    fn override_into_array_element_and_failure_keeps_document() {
        let mut doc = TomlDoc::parse(Path::new("s.toml"), "[[lights]]\nintensity = 1.0\n").unwrap();
        doc.apply_override(&"lights[0].intensity=3.0".parse().unwrap()).unwrap();
        assert_eq!(doc.table["lights"][0]["intensity"].as_float(), Some(3.0));
        let err = doc.apply_override(&"lights[4].intensity=3.0".parse().unwrap()).unwrap_err();
        assert!(err.message.contains("out of range"), "{err}");
        assert_eq!(doc.table["lights"][0]["intensity"].as_float(), Some(3.0));
    }
}

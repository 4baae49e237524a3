//! A material edited in two places at once: in the workbench, and in its file by another
//! program. Both sides are compared field by field against the file as Kiln last read or wrote
//! it (the base): a field only the file changed takes the file's value, a field the workbench
//! edited keeps the workbench's. Writing back goes the other way and touches only the keys whose
//! value changed, so the file's comments, order and untouched keys stay as their author left them.
//!
//! Fields are the file's keys, with a user shader's `params` one level down (`params.glow`), so
//! that two edits of different params do not collide.

use std::collections::{BTreeMap, BTreeSet};

use super::{Material, MaterialDesc};

/// A material's fields by key, as a file would write them.
pub type Fields = BTreeMap<String, toml::Value>;

/// Why a material's fields could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("the material does not serialise: {0}")]
    Serialise(#[from] toml::ser::Error),
    #[error("the merged fields are no material: {0}")]
    Deserialise(#[from] toml::de::Error),
    #[error("the material file is not TOML: {0}")]
    Parse(#[from] toml_edit::TomlError),
}

impl Material {
    /// The description with every constant the panels edit written out as its resolved value:
    /// two materials that render alike have equal normalised descriptions, whether a value came
    /// from the file, from a default or from a slider.
    pub fn normalised_desc(&self) -> MaterialDesc {
        let mut d = self.desc.clone();
        d.albedo = Some(self.albedo);
        d.roughness = Some(self.roughness);
        d.metallic = Some(self.metallic);
        d.emissive = Some(self.emissive);
        d.normal_scale = Some(self.normal_scale);
        d
    }
}

/// `v` with each float that is an f32 (every number of a material is) as the f64 of its
/// shortest decimal form, so that 0.7 is written `0.7`, not `0.699999988079071`.
fn as_written(v: toml::Value) -> toml::Value {
    match v {
        toml::Value::Float(x) if (x as f32) as f64 == x => {
            toml::Value::Float((x as f32).to_string().parse().unwrap_or(x))
        }
        toml::Value::Array(items) => toml::Value::Array(items.into_iter().map(as_written).collect()),
        toml::Value::Table(t) => toml::Value::Table(t.into_iter().map(|(k, v)| (k, as_written(v))).collect()),
        other => other,
    }
}

/// `desc`'s fields, `params` flattened to `params.<name>`.
pub fn fields(desc: &MaterialDesc) -> Result<Fields, MergeError> {
    let table = match as_written(toml::Value::Table(toml::Table::try_from(desc)?)) {
        toml::Value::Table(t) => t,
        _ => toml::Table::new(),
    };
    let mut out = Fields::new();
    for (k, v) in table {
        match (k.as_str(), v) {
            ("params", toml::Value::Table(params)) => {
                out.extend(params.into_iter().map(|(p, v)| (format!("params.{p}"), v)));
            }
            (_, v) => {
                out.insert(k, v);
            }
        }
    }
    Ok(out)
}

/// The description these fields make.
pub fn from_fields(fields: &Fields) -> Result<MaterialDesc, MergeError> {
    let mut table = toml::Table::new();
    let mut params = toml::Table::new();
    for (k, v) in fields {
        match k.strip_prefix("params.") {
            Some(p) => {
                params.insert(p.to_string(), v.clone());
            }
            None => {
                table.insert(k.clone(), v.clone());
            }
        }
    }
    if !params.is_empty() {
        table.insert("params".into(), toml::Value::Table(params));
    }
    Ok(toml::Value::Table(table).try_into()?)
}

/// The keys whose value differs between `a` and `b` (present in one only, or unequal).
pub fn changed_keys(a: &Fields, b: &Fields) -> BTreeSet<String> {
    a.keys().chain(b.keys()).filter(|k| a.get(*k) != b.get(*k)).cloned().collect()
}

/// The outcome of merging a file's new version into the workbench's edits.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// What the material is now.
    pub desc: MaterialDesc,
    /// Fields the workbench had not edited, which took the file's new value.
    pub taken: Vec<String>,
    /// Fields the workbench had edited since the base, which keep its value (whether or not the
    /// file changed them too).
    pub kept: Vec<String>,
}

/// Merges `theirs` (the file as it is now) into `ours` (the workbench's material), both measured
/// against `base` (the file as Kiln last read or wrote it). Descriptions should be normalised
/// ([`Material::normalised_desc`]) so that a default and its written value compare equal.
pub fn merge(base: &MaterialDesc, ours: &MaterialDesc, theirs: &MaterialDesc) -> Result<Merged, MergeError> {
    let (base, ours, theirs) = (fields(base)?, fields(ours)?, fields(theirs)?);
    let edited = changed_keys(&base, &ours);
    let mut result = ours.clone();
    let mut taken = Vec::new();
    for k in changed_keys(&base, &theirs) {
        if edited.contains(&k) {
            continue;
        }
        match theirs.get(&k) {
            Some(v) => result.insert(k.clone(), v.clone()),
            None => result.remove(&k),
        };
        taken.push(k);
    }
    Ok(Merged { desc: from_fields(&result)?, taken, kept: edited.into_iter().collect() })
}

/// The text of a material file after writing `new` into it: `old_text` (the file as it is), with
/// each key whose value differs from `on_disk` (what `old_text` reads as, normalised like `new`)
/// set or removed, and everything else (comments, order, keys written as defaults) left alone.
pub fn updated_file_text(old_text: &str, on_disk: &MaterialDesc, new: &MaterialDesc) -> Result<String, MergeError> {
    let mut doc: toml_edit::DocumentMut = old_text.parse()?;
    let (before, after) = (fields(on_disk)?, fields(new)?);
    for key in changed_keys(&before, &after) {
        let (table_key, leaf) = match key.strip_prefix("params.") {
            Some(p) => (Some("params"), p),
            None => (None, key.as_str()),
        };
        let table = match table_key {
            None => doc.as_table_mut() as &mut dyn toml_edit::TableLike,
            Some(t) => {
                if doc.get(t).is_none_or(|i| !i.is_table_like()) {
                    doc.insert(t, toml_edit::Item::Table(toml_edit::Table::new()));
                }
                doc.get_mut(t).and_then(toml_edit::Item::as_table_like_mut).expect("a table was just inserted")
            }
        };
        match after.get(&key) {
            Some(v) => {
                let item = edit_value(v)?;
                match table.get_mut(leaf).and_then(toml_edit::Item::as_value_mut) {
                    // Keep the key's own decoration (a comment after the value).
                    Some(existing) => {
                        let decor = existing.decor().clone();
                        *existing = item;
                        *existing.decor_mut() = decor;
                    }
                    None => {
                        table.insert(leaf, toml_edit::Item::Value(item));
                    }
                }
            }
            None => {
                table.remove(leaf);
            }
        }
    }
    Ok(doc.to_string())
}

/// A new material file holding `desc`.
pub fn new_file_text(desc: &MaterialDesc, comment: &str) -> Result<String, MergeError> {
    Ok(format!("# {comment}\n{}", toml::to_string(desc)?))
}

/// `v` as a `toml_edit` value (tables inline), formatted as `toml` writes it.
fn edit_value(v: &toml::Value) -> Result<toml_edit::Value, MergeError> {
    let mut t = toml::Table::new();
    t.insert("v".into(), v.clone());
    let doc: toml_edit::DocumentMut = toml::to_string(&t)?.parse()?;
    let item = doc.get("v").cloned().unwrap_or_default();
    let mut value = match item.into_value() {
        Ok(v) => v,
        // A table that cannot be inline (it never happens for a material's values).
        Err(_) => toml_edit::Value::from(v.to_string()),
    };
    value.decor_mut().clear();
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc(text: &str) -> MaterialDesc {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn a_field_only_the_file_changed_takes_the_files_value() {
        let base = desc("roughness = 0.5\nmetallic = 0.0\n");
        let ours = desc("roughness = 0.75\nmetallic = 0.0\n");
        let theirs = desc("roughness = 0.5\nmetallic = 1.0\n");
        let m = merge(&base, &ours, &theirs).unwrap();
        assert_eq!((m.desc.roughness, m.desc.metallic), (Some(0.75), Some(1.0)));
        assert_eq!(m.taken, ["metallic"]);
        assert_eq!(m.kept, ["roughness"]);
    }

    #[test]
    fn a_field_both_changed_keeps_the_workbenchs_value() {
        let base = desc("roughness = 0.5\n");
        let m = merge(&base, &desc("roughness = 0.75\n"), &desc("roughness = 0.2\n")).unwrap();
        assert_eq!(m.desc.roughness, Some(0.75));
        assert!(m.taken.is_empty());
        assert_eq!(m.kept, ["roughness"]);
    }

    #[test]
    fn params_merge_one_by_one_and_a_removed_key_goes() {
        let base = desc("shader = \"m.wgsl\"\nalbedo_map = \"a.png\"\nparams = { glow = [0.5], tint = [1.0] }\n");
        let ours = desc("shader = \"m.wgsl\"\nalbedo_map = \"a.png\"\nparams = { glow = [0.9], tint = [1.0] }\n");
        let theirs = desc("shader = \"m.wgsl\"\nparams = { glow = [0.5], tint = [0.2] }\n");
        let m = merge(&base, &ours, &theirs).unwrap();
        assert_eq!(m.desc.params["glow"].0, [0.9]);
        assert_eq!(m.desc.params["tint"].0, [0.2]);
        assert_eq!(m.desc.albedo_map, None, "the file removed the map, and the workbench had not touched it");
        assert_eq!(m.taken, ["albedo_map", "params.tint"]);
        assert_eq!(m.kept, ["params.glow"]);
    }

    #[test]
    fn writing_back_changes_only_the_edited_keys_and_keeps_comments() {
        let text = "# Brushed gold.\nname = \"gold\"\nalbedo = [1.0, 0.78, 0.34] # measured\nroughness = 0.3\n\n[params]\nglow = [0.5]\n";
        let on_disk = desc(text);
        let mut new = on_disk.clone();
        new.roughness = Some(0.75);
        new.metallic = Some(1.0);
        new.params.get_mut("glow").unwrap().0 = vec![0.25];
        let out = updated_file_text(text, &on_disk, &new).unwrap();
        assert!(out.starts_with("# Brushed gold.\nname = \"gold\"\nalbedo = [1.0, 0.78, 0.34] # measured\n"), "{out}");
        assert!(out.contains("roughness = 0.75\n"), "{out}");
        assert!(out.contains("metallic = 1.0"), "{out}");
        assert!(out.contains("glow = 0.25"), "{out}");
        assert_eq!(desc(&out), new, "the file reads back as the material written");
    }

    #[test]
    fn writing_back_a_map_table_and_removing_a_key() {
        let text = "roughness_map = \"r.png\"\nmetallic = 0.5\n";
        let on_disk = desc(text);
        let mut new = on_disk.clone();
        new.metallic = None;
        new.roughness_map = Some(crate::material::MapDesc::Layout(crate::material::MapLayout {
            path: "orm.png".into(),
            channel: Some(crate::material::Channel::G),
        }));
        let out = updated_file_text(text, &on_disk, &new).unwrap();
        assert!(!out.contains("metallic"), "{out}");
        assert_eq!(desc(&out), new, "{out}");
    }

    #[test]
    fn a_value_set_by_a_slider_is_written_as_typed() {
        let text = "roughness = 0.5\n";
        let on_disk = desc(text);
        let mut new = on_disk.clone();
        new.roughness = Some(0.7);
        new.albedo = Some([0.1, 0.2, 0.3]);
        let out = updated_file_text(text, &on_disk, &new).unwrap();
        assert!(out.contains("roughness = 0.7\n") && out.contains("albedo = [0.1, 0.2, 0.3]"), "{out}");
        assert_eq!(desc(&out), new);
    }

    #[test]
    fn normalised_descriptions_of_equal_materials_are_equal() {
        let base = crate::assets::AssetPath::File("/x".into());
        let written = desc("roughness = 0.5\n").resolve("m", &base).unwrap();
        let defaulted = desc("").resolve("m", &base).unwrap();
        assert_ne!(written.desc, defaulted.desc);
        assert_eq!(written.normalised_desc(), defaulted.normalised_desc());
    }
}

//! `--set` override paths: a `--set` key that reaches inside a material the scene names by path
//! (`objects[0].material.roughness`) first brings that material into the scene, so the
//! override lands on a field of the scene like any other.

use super::SceneError;
use crate::assets::AssetPath;
use crate::material::{MaterialError, load_material};
use crate::toml_doc::{Override, TomlDoc};

/// Applies `overrides` to `doc`, the text of the scene file `source`, in their order.
pub(super) fn apply_overrides(doc: &mut TomlDoc, source: &AssetPath, overrides: &[Override]) -> Result<(), SceneError> {
    for ov in overrides {
        inline_referenced_material(doc, source, &ov.key)?;
        doc.apply_override(ov)?;
    }
    Ok(())
}

/// An override of a key inside a material given by path (`objects[0].material.roughness`,
/// `objects[0].material.params.scale`) first inlines that material into the scene, with its map
/// and shader paths rewritten to resolve from the scene file, so the override reaches the field
/// with the same checks as the file.
fn inline_referenced_material(doc: &mut TomlDoc, source: &AssetPath, key: &str) -> Result<(), SceneError> {
    let Some(at) = key.find("].material.").map(|i| i + "].material".len()) else { return Ok(()) };
    let material_key = &key[..at];
    let Some(toml::Value::String(path)) = doc.value_at(material_key) else { return Ok(()) };
    let base = source.parent();
    let wrap = |inner: MaterialError| SceneError::Material {
        at: source.display_path(),
        line: None,
        key: material_key.to_string(),
        inner,
    };
    let material = load_material(&base.join(path)?).map_err(wrap)?;
    let scene_dir = base.display_path();
    let mut inline = material.desc.clone().with_maps_relative_to(&material.base, &scene_dir);
    inline.name = Some(material.name.clone());
    if let Some(shader) = &material.shader {
        inline.shader = Some(shader.source.relative_to(&scene_dir));
    }
    let table = toml::Table::try_from(&inline)
        .map_err(|e| SceneError::Doc(doc.error(Some(material_key), format!("cannot inline the material: {e}"))))?;
    doc.apply_override(&Override { key: material_key.to_string(), value: toml::Value::Table(table) })?;
    Ok(())
}

//! `[[post.passes]]`: post passes written by the user, one WGSL file each, with the values of
//! the file's `struct Params`. Plain data: the scene resolves the shader and checks the values
//! against its reflected fields; the renderer's `user_post` pass runs it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::settings::Problem;

/// The most `[[post.passes]]` a scene may have (each is timed with its own GPU timestamps).
pub const MAX_USER_PASSES: usize = 32;

/// Where in the frame a user pass runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PassStage {
    /// On linear, pre-exposed HDR radiance, after bloom and shafts: what the tone mapper and
    /// `final.exr` see.
    #[default]
    BeforeTonemap,
    /// On display-encoded values (sRGB, 0–1), after the tone mapper: what `final.png` shows.
    AfterTonemap,
}

impl PassStage {
    pub const ALL: [PassStage; 2] = [PassStage::BeforeTonemap, PassStage::AfterTonemap];

    /// As the scene format writes it.
    pub fn key(self) -> &'static str {
        match self {
            PassStage::BeforeTonemap => "before_tonemap",
            PassStage::AfterTonemap => "after_tonemap",
        }
    }
}

/// The value of one field of `struct Params`: one number per component. A file writes a scalar
/// as a number (`true`/`false` for a toggle) and a vector as an array.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamValue(pub Vec<f64>);

impl Serialize for ParamValue {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0.as_slice() {
            [x] => s.serialize_f64(*x),
            xs => xs.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for ParamValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct ValueVisitor;
        impl<'de> serde::de::Visitor<'de> for ValueVisitor {
            type Value = ParamValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number, true/false, or an array of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<ParamValue, E> {
                Ok(ParamValue(vec![v]))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ParamValue, E> {
                Ok(ParamValue(vec![v as f64]))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<ParamValue, E> {
                Ok(ParamValue(vec![v as f64]))
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<ParamValue, E> {
                Ok(ParamValue(vec![v as u32 as f64]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<ParamValue, A::Error> {
                <Vec<f64>>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(ParamValue)
            }
        }
        d.deserialize_any(ValueVisitor)
    }
}

/// One `[[post.passes]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserPassDesc {
    /// The pass's WGSL file, resolved against the scene file, or `builtin:shaders/user/…`. It
    /// defines `fn post(in: PostInput) -> vec4f` (README, "Write your own").
    pub shader: String,
    /// `before_tonemap` (default) or `after_tonemap`.
    #[serde(default)]
    pub at: PassStage,
    /// Off: the pass records, allocates and binds nothing (default: true).
    #[serde(default = "enabled_default")]
    pub enabled: bool,
    /// The name of its output target, which later passes read by it (default: the file's stem;
    /// a repeated name gets `_2`, `_3`…). Letters, digits and `_`, not starting with a digit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Values of the shader's `struct Params` fields; a field left out takes its `@default`.
    #[serde(default)]
    pub params: BTreeMap<String, ParamValue>,
}

fn enabled_default() -> bool {
    true
}

/// Whether `name` can name a target that WGSL reads as a variable.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl UserPassDesc {
    /// The name asked for: `name`, else the shader file's stem made into an identifier.
    pub fn base_name(&self) -> String {
        if let Some(n) = &self.name {
            return n.clone();
        }
        let stem = std::path::Path::new(&self.shader).file_stem().map(|s| s.to_string_lossy().into_owned());
        let mut id: String = stem
            .unwrap_or_default()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' })
            .collect();
        if !id.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
            id.insert_str(0, "pass_");
        }
        id
    }

    /// Every problem that needs no shader, keys relative to this entry.
    pub fn problems(&self) -> Vec<Problem> {
        let mut out = Vec::new();
        if self.shader.trim().is_empty() {
            out.push(("shader".into(), "must name a .wgsl file".into()));
        }
        if let Some(n) = &self.name
            && !is_identifier(n)
        {
            out.push(("name".into(), format!("`{n}` must be letters, digits and `_`, not starting with a digit")));
        }
        for (k, v) in &self.params {
            if v.0.is_empty() || v.0.iter().any(|x| !x.is_finite()) {
                out.push((format!("params.{k}"), format!("must be finite numbers, got {:?}", v.0)));
            }
        }
        out
    }
}

/// The target names of `passes`, in order: each its base name, made unique against the
/// built-in targets (the names `reserved` says are taken) and the passes before it.
pub fn unique_names(passes: &[UserPassDesc], reserved: &dyn Fn(&str) -> bool) -> Vec<String> {
    let mut names: Vec<String> = Vec::with_capacity(passes.len());
    for p in passes {
        // A built-in name (or family) becomes the user's own: `shafts` → `user_shafts`.
        let base = p.base_name();
        let base = if reserved(&base) { format!("user_{base}") } else { base };
        let mut name = base.clone();
        let mut k = 2;
        while reserved(&name) || names.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        names.push(name);
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pass(shader: &str) -> UserPassDesc {
        UserPassDesc {
            shader: shader.into(),
            at: PassStage::BeforeTonemap,
            enabled: true,
            name: None,
            params: BTreeMap::new(),
        }
    }

    #[test]
    fn names_come_from_the_file_stem_and_never_repeat_a_target() {
        let passes = [
            pass("a/vignette.wgsl"),
            pass("b/vignette.wgsl"),
            pass("chromatic-aberration.wgsl"),
            pass("final.wgsl"),
            pass("3d.wgsl"),
        ];
        assert_eq!(
            unique_names(&passes, &|n| ["scene_hdr", "final"].contains(&n) || n.starts_with("final_")),
            ["vignette", "vignette_2", "chromatic_aberration", "user_final", "pass_3d"]
        );
    }

    #[test]
    fn params_read_numbers_booleans_and_arrays() {
        let t: UserPassDesc = toml::from_str(
            "shader = \"v.wgsl\"\nat = \"after_tonemap\"\n[params]\nstrength = 0.6\ncount = 3\ninvert = true\ntint = [1, 0.5, 0]\n",
        )
        .unwrap();
        assert_eq!(t.at, PassStage::AfterTonemap);
        assert!(t.enabled);
        assert_eq!(t.params["strength"].0, [0.6]);
        assert_eq!(t.params["count"].0, [3.0]);
        assert_eq!(t.params["invert"].0, [1.0]);
        assert_eq!(t.params["tint"].0, [1.0, 0.5, 0.0]);
        let back = toml::to_string(&t).unwrap();
        assert_eq!(toml::from_str::<UserPassDesc>(&back).unwrap(), t, "{back}");
    }

    #[test]
    fn a_bad_name_is_a_problem_of_its_key() {
        let p = UserPassDesc { name: Some("my pass".into()), ..pass("v.wgsl") };
        assert_eq!(p.problems()[0].0, "name");
    }
}

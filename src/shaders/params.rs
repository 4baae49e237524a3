//! The parameters of a user shader: its `struct Params`, reflected from the WGSL by naga, and the
//! controls its `///` doc comments declare. Plain data, no GPU: the uniform buffer's layout, each
//! field's kind, range, step, default and tooltip, and a diagnostic (file, line, what is wrong)
//! for every annotation Kiln does not understand.
//!
//! ```wgsl
//! struct Params {
//!     /// Checks per unit of UV.
//!     /// @range(1, 64) @step(1) @default(8)
//!     scale: f32,
//!     /// @color @default(0.9, 0.2, 0.1)
//!     tint: vec3f,
//! }
//! ```
//!
//! Annotations: `@range(min, max)`, `@step(s)`, `@default(v…)` (one value per component),
//! `@color` (a vec3f or vec4f shown as a colour picker) and `@toggle` (a u32 shown as a checkbox,
//! 0 or 1). The doc comment's other words are the control's tooltip. The layout is naga's, so it
//! follows WGSL's uniform-buffer alignment rules with no Rust mirror to keep in step.

use crate::shaders::ShaderDiagnostic;

/// The scalar or vector type of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    F32,
    I32,
    U32,
    /// `vec2f`, `vec3f`, `vec4f`.
    Vec(u8),
}

impl ParamType {
    /// Components of the value.
    pub fn components(self) -> usize {
        match self {
            ParamType::Vec(n) => n as usize,
            _ => 1,
        }
    }
}

/// How the workbench shows a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamControl {
    Slider,
    Color,
    Toggle,
}

/// One field of `struct Params`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamField {
    pub name: String,
    pub ty: ParamType,
    /// Byte offset in the uniform buffer.
    pub offset: u32,
    pub control: ParamControl,
    pub range: Option<(f64, f64)>,
    pub step: Option<f64>,
    /// One value per component; zero when the file gives none.
    pub default: Vec<f64>,
    /// The doc comment without its annotations.
    pub tooltip: String,
}

/// A reflected `struct Params`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsLayout {
    /// Bytes of the uniform buffer (the struct's size, a multiple of 16).
    pub size: u32,
    pub fields: Vec<ParamField>,
}

impl ParamsLayout {
    /// The uniform buffer holding `values` (by field name, one f64 per component; missing
    /// fields take their default), encoded as each field's type.
    pub fn encode(&self, values: &dyn Fn(&str) -> Option<Vec<f64>>) -> Vec<u8> {
        let mut bytes = vec![0u8; self.size as usize];
        for f in &self.fields {
            let v = values(&f.name).unwrap_or_else(|| f.default.clone());
            for c in 0..f.ty.components() {
                let x = v.get(c).copied().unwrap_or(0.0);
                let at = f.offset as usize + 4 * c;
                let word = match f.ty {
                    ParamType::F32 | ParamType::Vec(_) => (x as f32).to_le_bytes(),
                    ParamType::I32 => (x.round() as i32).to_le_bytes(),
                    ParamType::U32 => (x.round().max(0.0) as u32).to_le_bytes(),
                };
                bytes[at..at + 4].copy_from_slice(&word);
            }
        }
        bytes
    }
}

/// Values (by field name) that `layout` refuses, as (`prefix` + field, message): the wrong
/// number of components, or outside the field's @range. A name without a field is no problem
/// here (it is kept and ignored, with a warning, so renaming a field back restores it).
pub fn value_problems(
    layout: &ParamsLayout,
    values: &std::collections::BTreeMap<String, crate::settings::ParamValue>,
    prefix: &str,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for f in &layout.fields {
        let Some(v) = values.get(&f.name) else { continue };
        let key = format!("{prefix}{}", f.name);
        if v.0.len() != f.ty.components() {
            out.push((key, format!("the field is {} numbers, got {}", f.ty.components(), v.0.len())));
        } else if let Some((lo, hi)) = f.range
            && v.0.iter().any(|x| *x < lo || *x > hi)
        {
            out.push((key, format!("must be in [{lo}, {hi}] (its @range), got {:?}", v.0)));
        }
    }
    out
}

fn diagnostic(file: &str, line: usize, source: &str, message: String) -> ShaderDiagnostic {
    ShaderDiagnostic {
        file: file.to_string(),
        line: Some(line as u32),
        column: None,
        message,
        source_line: Some(source.to_string()),
    }
}

fn param_type(module: &naga::Module, ty: naga::Handle<naga::Type>) -> Option<ParamType> {
    use naga::{ScalarKind, TypeInner, VectorSize};
    match &module.types[ty].inner {
        TypeInner::Scalar(s) if s.width == 4 => match s.kind {
            ScalarKind::Float => Some(ParamType::F32),
            ScalarKind::Sint => Some(ParamType::I32),
            ScalarKind::Uint => Some(ParamType::U32),
            _ => None,
        },
        TypeInner::Vector { size, scalar } if scalar.kind == ScalarKind::Float && scalar.width == 4 => {
            Some(ParamType::Vec(match size {
                VectorSize::Bi => 2,
                VectorSize::Tri => 3,
                VectorSize::Quad => 4,
            }))
        }
        _ => None,
    }
}

/// The numbers inside `@name(…)`.
fn numbers(args: &str) -> Result<Vec<f64>, String> {
    args.split(',').map(|a| a.trim().parse::<f64>().map_err(|_| format!("`{}` is not a number", a.trim()))).collect()
}

/// Reflects `struct Params` of `module`, reading the annotations from `source` (the file's own
/// text, named `file` in diagnostics). `Ok(None)` when the shader has no `Params`.
pub fn reflect(module: &naga::Module, source: &str, file: &str) -> Result<Option<ParamsLayout>, Vec<ShaderDiagnostic>> {
    let Some((_, ty)) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("Params")) else {
        return Ok(None);
    };
    let naga::TypeInner::Struct { members, span } = &ty.inner else { return Ok(None) };
    let lines: Vec<&str> = source.lines().collect();
    let struct_line = lines.iter().position(|l| {
        let t = l.trim_start();
        t.strip_prefix("struct Params").is_some_and(|rest| matches!(rest.chars().next(), None | Some(' ' | '{')))
    });
    let mut reader = FieldReader { module, lines: &lines, struct_line, file, errors: Vec::new() };
    // Every field is read, so that one compile reports every mistake in the struct.
    let fields: Vec<ParamField> = members.iter().filter_map(|m| reader.field(m)).collect();
    let errors = reader.errors;
    if errors.is_empty() { Ok(Some(ParamsLayout { size: *span, fields })) } else { Err(errors) }
}

/// Reads the members of `struct Params` (declared at line index `struct_line` of `lines`, the
/// file `file`) one by one, collecting every diagnostic.
struct FieldReader<'a> {
    module: &'a naga::Module,
    lines: &'a [&'a str],
    struct_line: Option<usize>,
    file: &'a str,
    errors: Vec<ShaderDiagnostic>,
}

impl<'a> FieldReader<'a> {
    /// Member `m` as a control, with the annotations of the `///` lines just above its
    /// declaration; `None` for a type that makes no control.
    fn field(&mut self, m: &naga::StructMember) -> Option<ParamField> {
        let name = m.name.clone().unwrap_or_default();
        let decl = self.declaration(&name);
        let (decl_line, decl_text) = decl.map_or((self.struct_line.unwrap_or(0) + 1, ""), |(i, l)| (i + 1, l));
        let Some(param_ty) = param_type(self.module, m.ty) else {
            self.errors.push(diagnostic(
                self.file,
                decl_line,
                decl_text,
                format!("Params.{name}: only f32, i32, u32 and vec2f/vec3f/vec4f fields become controls"),
            ));
            return None;
        };
        let doc = decl.map_or_else(Vec::new, |(i, _)| self.doc_lines(i));
        let mut field = ParamField {
            name: name.clone(),
            ty: param_ty,
            offset: m.offset,
            control: ParamControl::Slider,
            range: None,
            step: None,
            default: vec![0.0; param_ty.components()],
            tooltip: String::new(),
        };
        let mut words = Vec::new();
        for &(line_no, text) in &doc {
            self.annotations(&mut field, line_no, text, &mut words);
        }
        field.tooltip = words.into_iter().filter(|w| !w.is_empty()).collect::<Vec<_>>().join(" ");
        if let Some((lo, hi)) = field.range
            && field.default.iter().any(|d| *d < lo || *d > hi)
        {
            let line = doc.last().map_or(decl_line, |(l, _)| *l);
            self.errors.push(diagnostic(
                self.file,
                line,
                self.lines.get(line - 1).copied().unwrap_or(""),
                format!("Params.{name}: @default {:?} lies outside @range({lo}, {hi})", field.default),
            ));
        }
        if field.control == ParamControl::Toggle && field.default.iter().any(|d| *d != 0.0 && *d != 1.0) {
            self.errors.push(diagnostic(
                self.file,
                decl_line,
                decl_text,
                format!("Params.{name}: a @toggle's default is 0 or 1"),
            ));
        }
        Some(field)
    }

    /// The declaration of member `name` inside the struct, as (line index, text).
    fn declaration(&self, name: &str) -> Option<(usize, &'a str)> {
        let (s, lines) = (self.struct_line?, self.lines);
        lines.iter().enumerate().skip(s + 1).map(|(i, l)| (i, *l)).find(|(_, l)| {
            let t = l.trim_start();
            t.strip_prefix(name).is_some_and(|rest| rest.trim_start().starts_with(':'))
        })
    }

    /// The `///` lines just above line index `decl`, in order, as (line number, text after `///`).
    fn doc_lines(&self, decl: usize) -> Vec<(usize, &'a str)> {
        let mut doc = Vec::new();
        let (mut k, lines) = (decl, self.lines);
        while k > 0 {
            let t = lines[k - 1].trim_start();
            match t.strip_prefix("///") {
                Some(rest) => doc.push((k, rest)),
                None => break,
            }
            k -= 1;
        }
        doc.reverse();
        doc
    }

    /// Applies the `@name(…)` annotations of doc line `line_no` (its text after `///` is `text`)
    /// to `field`; the words around them go to `words`, the tooltip.
    fn annotations(&mut self, field: &mut ParamField, line_no: usize, text: &str, words: &mut Vec<String>) {
        let full = self.lines[line_no - 1];
        let mut rest = text;
        while let Some(at) = rest.find('@') {
            words.push(rest[..at].trim().to_string());
            let after = &rest[at + 1..];
            let name_end = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
            let annotation = &after[..name_end];
            let mut tail = &after[name_end..];
            let args = if let Some(inner) = tail.strip_prefix('(') {
                match inner.find(')') {
                    Some(close) => {
                        tail = &inner[close + 1..];
                        Some(&inner[..close])
                    }
                    None => {
                        self.errors.push(diagnostic(self.file, line_no, full, format!("@{annotation}: missing `)`")));
                        tail = "";
                        None
                    }
                }
            } else {
                None
            };
            if let Err(message) = apply_annotation(field, annotation, args.map(numbers)) {
                self.errors.push(diagnostic(self.file, line_no, full, format!("Params.{}: {message}", field.name)));
            }
            rest = tail;
        }
        words.push(rest.trim().to_string());
    }
}

/// Annotation `@annotation`, with the numbers `args` between its parentheses (`None`: none),
/// applied to `field`; why it does not apply to it.
fn apply_annotation(
    field: &mut ParamField,
    annotation: &str,
    args: Option<Result<Vec<f64>, String>>,
) -> Result<(), String> {
    let param_ty = field.ty;
    match (annotation, args) {
        ("range", Some(Ok(v))) if v.len() == 2 && v[0] < v[1] => field.range = Some((v[0], v[1])),
        ("range", _) => return Err("@range takes two numbers, min < max: @range(0, 1)".into()),
        ("step", Some(Ok(v))) if v.len() == 1 && v[0] > 0.0 => field.step = Some(v[0]),
        ("step", _) => return Err("@step takes one number > 0: @step(0.1)".into()),
        ("default", Some(Ok(v))) if v.len() == param_ty.components() => field.default = v,
        ("default", Some(Ok(v))) => {
            return Err(format!("@default gives {} values for a field of {}", v.len(), param_ty.components()));
        }
        ("default", Some(Err(e))) => return Err(format!("@default: {e}")),
        ("default", None) => return Err("@default takes the value: @default(0.5)".into()),
        ("color", None) if matches!(param_ty, ParamType::Vec(3 | 4)) => field.control = ParamControl::Color,
        ("color", _) => return Err("@color needs a vec3f or vec4f field and no arguments".into()),
        ("toggle", None) if param_ty == ParamType::U32 => field.control = ParamControl::Toggle,
        ("toggle", _) => return Err("@toggle needs a u32 field (0 or 1) and no arguments".into()),
        (other, _) => {
            return Err(format!("unknown annotation @{other} (known: @range, @step, @default, @color, @toggle)"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(src: &str) -> naga::Module {
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
    }

    fn reflect_src(src: &str) -> Result<Option<ParamsLayout>, Vec<ShaderDiagnostic>> {
        reflect(&parse(src), src, "user.wgsl")
    }

    const MIXED: &str = r#"
struct Params {
    /// How many checks per unit of UV.
    /// @range(1, 64) @step(1) @default(8)
    scale: f32,
    /// @color @default(0.9, 0.2, 0.1)
    tint: vec3f,
    /// Swap the two colours. @toggle @default(1)
    invert: u32,
    offset: vec2f,
    count: i32,
    /// @default(0, 0, 1, 1)
    mask: vec4f,
}
@group(0) @binding(0) var<uniform> params: Params;
@fragment fn main() -> @location(0) vec4f { return vec4f(params.tint * params.scale, 1.0); }
"#;

    #[test]
    fn the_layout_follows_the_wgsl_alignment_rules() {
        // By hand, from the WGSL spec's table (align, size): f32 (4, 4); vec3f (16, 12); u32 (4, 4);
        // vec2f (8, 8); i32 (4, 4); vec4f (16, 16). scale @0; tint rounds up to 16; invert fits
        // in tint's last 4 bytes at 28; offset at 32; count at 40; mask rounds up to 48; the
        // struct's size is 64, a multiple of its 16-byte alignment.
        let layout = reflect_src(MIXED).unwrap().unwrap();
        let offsets: Vec<(&str, u32)> = layout.fields.iter().map(|f| (f.name.as_str(), f.offset)).collect();
        assert_eq!(offsets, [("scale", 0), ("tint", 16), ("invert", 28), ("offset", 32), ("count", 40), ("mask", 48)]);
        assert_eq!(layout.size, 64);
    }

    #[test]
    fn doc_comments_become_controls_and_tooltips() {
        let layout = reflect_src(MIXED).unwrap().unwrap();
        let f = |n: &str| layout.fields.iter().find(|f| f.name == n).unwrap().clone();
        let scale = f("scale");
        assert_eq!((scale.range, scale.step, scale.default.clone()), (Some((1.0, 64.0)), Some(1.0), vec![8.0]));
        assert_eq!(scale.tooltip, "How many checks per unit of UV.");
        assert_eq!(f("tint").control, ParamControl::Color);
        assert_eq!(f("tint").default, [0.9, 0.2, 0.1]);
        assert_eq!(
            (f("invert").control, f("invert").tooltip.as_str()),
            (ParamControl::Toggle, "Swap the two colours.")
        );
        assert_eq!(f("offset").default, [0.0, 0.0], "no annotation: zero");
    }

    #[test]
    fn encoding_writes_each_field_at_its_offset_as_its_type() {
        let layout = reflect_src(MIXED).unwrap().unwrap();
        let bytes = layout.encode(&|name| match name {
            "scale" => Some(vec![4.0]),
            "count" => Some(vec![-3.0]),
            _ => None,
        });
        let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        assert_eq!(bytes.len(), 64);
        assert_eq!(f32_at(0), 4.0);
        assert_eq!((f32_at(16), f32_at(20), f32_at(24)), (0.9, 0.2, 0.1), "defaults where no value is given");
        assert_eq!(u32::from_le_bytes(bytes[28..32].try_into().unwrap()), 1);
        assert_eq!(i32::from_le_bytes(bytes[40..44].try_into().unwrap()), -3);
        assert_eq!((f32_at(56), f32_at(60)), (1.0, 1.0));
    }

    #[test]
    fn bad_annotations_are_diagnostics_on_their_line() {
        let src = "struct Params {\n    /// @rnage(0, 1)\n    a: f32,\n    /// @range(0, 1) @default(2)\n    b: f32,\n    /// @color\n    c: f32,\n}\n\
                   @group(0) @binding(0) var<uniform> params: Params;\n\
                   @fragment fn main() -> @location(0) vec4f { return vec4f(params.a + params.b + params.c); }\n";
        let errors = reflect_src(src).unwrap_err();
        let lines: Vec<(Option<u32>, &str)> = errors.iter().map(|e| (e.line, e.message.as_str())).collect();
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert_eq!(lines[0].0, Some(2));
        assert!(lines[0].1.contains("unknown annotation @rnage"), "{}", lines[0].1);
        assert_eq!(lines[1].0, Some(4));
        assert!(lines[1].1.contains("outside @range(0, 1)"), "{}", lines[1].1);
        assert_eq!(lines[2].0, Some(6));
        assert!(lines[2].1.contains("@color needs a vec3f or vec4f"), "{}", lines[2].1);
        assert!(errors[0].to_string().starts_with("user.wgsl:2"), "{}", errors[0]);
    }

    #[test]
    fn a_shader_without_params_has_none_and_unsupported_fields_are_named() {
        let src = "@fragment fn main() -> @location(0) vec4f { return vec4f(1.0); }\n";
        assert_eq!(reflect_src(src).unwrap(), None);
        let src = "struct Params {\n    m: mat2x2f,\n}\n@group(0) @binding(0) var<uniform> params: Params;\n\
                   @fragment fn main() -> @location(0) vec4f { return vec4f(params.m[0], 0.0, 1.0); }\n";
        let errors = reflect_src(src).unwrap_err();
        assert_eq!(errors[0].line, Some(2));
        assert!(errors[0].message.contains("Params.m: only f32, i32, u32 and vec2f/vec3f/vec4f"), "{}", errors[0]);
    }
}

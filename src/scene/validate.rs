//! Validation: every number of a scene description checked, each problem reported with the key
//! it is at (`objects[2].scale`), so that loading can name the file and line. The description
//! is checked as read ([`SceneDesc::problems`]); the user shaders' params once their shaders
//! are known ([`Scene::user_param_problems`]).

use glam::Vec3;

use super::{
    Background, BuiltinMesh, CameraDesc, EnvironmentDesc, LIGHT_KEYS_BY_KIND, LightDesc, LightKind, MaterialRef,
    ObjectDesc, Scene, SceneDesc, toml_key,
};

fn check_finite(out: &mut Vec<(String, String)>, key: &str, values: &[f32]) {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            let k = if values.len() > 1 { format!("{key}[{i}]") } else { key.to_string() };
            out.push((k, format!("must be a finite number, got {v}")));
        }
    }
}

fn check_non_negative(out: &mut Vec<(String, String)>, key: &str, values: &[f32]) {
    for (i, v) in values.iter().enumerate() {
        if *v < 0.0 {
            let k = if values.len() > 1 { format!("{key}[{i}]") } else { key.to_string() };
            out.push((k, format!("must be ≥ 0, got {v}")));
        }
    }
}

impl SceneDesc {
    /// Every problem as (key, message); empty when the scene is valid.
    pub fn problems(&self) -> Vec<(String, String)> {
        // Every part named, so that a new one has to be checked here (the provenance is not
        // read back).
        let SceneDesc { camera, environment, lights, objects, post, render, provenance: _ } = self;
        let mut out = Vec::new();
        camera_problems(&mut out, camera);
        environment_problems(&mut out, environment);
        for (i, l) in lights.iter().enumerate() {
            light_problems(&mut out, i, l);
        }
        for (i, o) in objects.iter().enumerate() {
            object_problems(&mut out, i, o);
        }
        out.extend(post.problems().into_iter().map(|(k, m)| (format!("post.{k}"), m)));
        out.extend(render.problems().into_iter().map(|(k, m)| (format!("render.{k}"), m)));
        out
    }
}

fn camera_problems(out: &mut Vec<(String, String)>, c: &CameraDesc) {
    check_finite(out, "camera.position", &c.position);
    check_finite(out, "camera.target", &c.target);
    check_finite(out, "camera.up", &c.up);
    check_finite(out, "camera.fov_y_deg", &[c.fov_y_deg]);
    if !(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
        out.push(("camera.fov_y_deg".into(), format!("must be in (0, 180) degrees, got {}", c.fov_y_deg)));
    }
    if !(c.near > 0.0) {
        out.push(("camera.near".into(), format!("must be > 0, got {}", c.near)));
    }
    if !(c.far > c.near) || !c.far.is_finite() {
        out.push(("camera.far".into(), format!("must be finite and > near ({}), got {}", c.near, c.far)));
    }
    let dir = Vec3::from(c.target) - Vec3::from(c.position);
    if dir.length_squared() < 1e-12 {
        out.push(("camera.target".into(), "must differ from camera.position".into()));
    } else if dir.normalize().cross(Vec3::from(c.up)).length_squared() < 1e-12 {
        out.push(("camera.up".into(), "must not be parallel to the view direction".into()));
    }
}

fn environment_problems(out: &mut Vec<(String, String)>, e: &EnvironmentDesc) {
    check_finite(out, "environment.ambient", &e.ambient);
    check_non_negative(out, "environment.ambient", &e.ambient);
    check_finite(out, "environment.intensity_ev", &[e.intensity_ev]);
    if e.intensity_ev.abs() > 20.0 {
        out.push(("environment.intensity_ev".into(), format!("must be in [-20, 20] stops, got {}", e.intensity_ev)));
    }
    check_finite(out, "environment.rotation_deg", &[e.rotation_deg]);
    if !(0.0..=1.0).contains(&e.background_roughness) {
        out.push((
            "environment.background_roughness".into(),
            format!("must be in [0, 1], got {}", e.background_roughness),
        ));
    }
    match e.background {
        Some(Background::Color(c)) => {
            check_finite(out, "environment.background", &c);
            check_non_negative(out, "environment.background", &c);
        }
        Some(b @ (Background::Map | Background::Blurred)) if e.map.is_none() => {
            let name = if b == Background::Map { "map" } else { "blurred" };
            out.push(("environment.background".into(), format!("`{name}` needs environment.map")));
        }
        _ => {}
    }
}

fn light_problems(out: &mut Vec<(String, String)>, i: usize, l: &LightDesc) {
    let k = |f: &str| format!("lights[{i}].{f}");
    let kind = l.kind;
    for (key, given) in l.kind_keys_given() {
        if given && !LightDesc::takes(kind, key) {
            let takers = LIGHT_KEYS_BY_KIND
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, kinds)| kinds.iter().map(|k| format!("`{}`", k.name())).collect::<Vec<_>>().join(" and "))
                .unwrap_or_default();
            out.push((k(key), format!("a {} light takes no `{key}`; only {takers} lights do", kind.name())));
        }
    }
    if let Some(p) = &l.position {
        check_finite(out, &k("position"), p);
    }
    check_finite(out, &k("color"), &l.color);
    check_non_negative(out, &k("color"), &l.color);
    check_finite(out, &k("intensity"), &[l.intensity]);
    check_non_negative(out, &k("intensity"), &[l.intensity]);
    if let Some(range) = l.range {
        check_finite(out, &k("range"), &[range]);
        check_non_negative(out, &k("range"), &[range]);
    }
    if let Some(r) = l.emitter_radius
        && !(r > 0.0 && r.is_finite())
    {
        out.push((k("emitter_radius"), format!("must be a finite number > 0, got {r}")));
    }
    if LightDesc::takes(kind, "direction") {
        match l.direction {
            None => out.push((
                k("direction"),
                format!("a {} light needs a `direction = [x, y, z]`, where it points", kind.name()),
            )),
            Some(d) if !Vec3::from(d).is_finite() => {
                out.push((k("direction"), format!("must be finite, got {d:?}")));
            }
            Some(d) if Vec3::from(d).try_normalize().is_none() => {
                out.push((k("direction"), format!("must be a non-zero vector, got {d:?}")));
            }
            Some(_) => {}
        }
    }
    if kind == LightKind::Spot {
        let (inner, outer) = (l.inner_cone_deg(), l.outer_cone_deg());
        if !(outer > 0.0 && outer <= 90.0) {
            out.push((k("outer_cone_deg"), format!("must be a half-angle in (0, 90] degrees, got {outer}")));
        } else if !(inner >= 0.0 && inner <= outer) {
            out.push((
                k("inner_cone_deg"),
                format!("must be a half-angle with 0 ≤ inner ≤ outer_cone_deg ({outer}), got {inner}"),
            ));
        }
    }
    if kind == LightKind::Directional {
        let a = l.angular_diameter_deg();
        if !(a > 0.0 && a <= 90.0) {
            out.push((k("angular_diameter_deg"), format!("must be in (0, 90] degrees, got {a}")));
        }
    }
}

fn object_problems(out: &mut Vec<(String, String)>, i: usize, o: &ObjectDesc) {
    let k = |f: &str| format!("objects[{i}].{f}");
    check_finite(out, &k("translation"), &o.translation);
    check_finite(out, &k("rotation_deg"), &o.rotation_deg);
    let s = o.scale.as_vec3();
    if !s.is_finite() || s.abs().min_element() < 1e-12 {
        out.push((k("scale"), format!("must be finite and non-zero, got {:?}", s.to_array())));
    }
    if BuiltinMesh::from_name(&o.mesh).is_none() {
        let lower = o.mesh.to_ascii_lowercase();
        if !(lower.ends_with(".gltf") || lower.ends_with(".glb")) {
            out.push((
                k("mesh"),
                format!("`{}` is neither a built-in mesh (sphere, cube, plane, torus) nor a .gltf/.glb path", o.mesh),
            ));
        }
    }
    if (o.import_lights || o.import_camera) && BuiltinMesh::from_name(&o.mesh).is_some() {
        let key = if o.import_lights { "import_lights" } else { "import_camera" };
        out.push((k(key), format!("needs a glTF mesh; `{}` is built in", o.mesh)));
    }
    if let Some(MaterialRef::Inline(m)) = &o.material {
        for (mk, msg) in m.problems() {
            out.push((format!("objects[{i}].material.{mk}"), msg));
        }
    }
    if !o.materials.is_empty() {
        if o.material.is_some() {
            out.push((
                k("materials"),
                "`material` replaces every material of the model and `materials` overrides them one by one: \
                         give one of the two"
                    .into(),
            ));
        } else if BuiltinMesh::from_name(&o.mesh).is_some() {
            out.push((k("materials"), format!("overrides a glTF model's materials; `{}` is built in", o.mesh)));
        }
        for (name, ov) in &o.materials {
            for (mk, msg) in ov.problems() {
                out.push((format!("objects[{i}].materials.{}.{mk}", toml_key(name)), msg));
            }
        }
    }
}

impl Scene {
    /// Values of user params that their shader's fields refuse, as (key, message): a value with
    /// the wrong number of components or outside the field's `@range`.
    pub fn user_param_problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (i, (pass, desc)) in self.user_passes.iter().zip(&self.desc.post.passes).enumerate() {
            let Some(layout) = pass.shader.as_ref().and_then(|s| s.params.as_ref()) else { continue };
            out.extend(crate::shaders::params::value_problems(
                layout,
                &desc.params,
                &format!("post.passes[{i}].params."),
            ));
        }
        for (i, o) in self.objects.iter().enumerate() {
            if let Some(MaterialRef::Inline(_)) = self.desc.objects.get(i).and_then(|d| d.material.as_ref()) {
                out.extend(
                    o.material.param_problems().into_iter().map(|(k, m)| (format!("objects[{i}].material.{k}"), m)),
                );
            }
        }
        out
    }
}

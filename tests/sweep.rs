//! `kiln render --sweep`: the cells, their bundles and index, the contact sheet, shards, resume,
//! and errors before anything renders.

mod support;

use std::path::Path;
use std::process::{Command, Output};

use kiln::export::read_exr;

use support::{kiln, output_text as text};

/// A small scene: a sphere under one light, post effects off so cells render fast.
const SCENE: &str = r#"
[render]
width = 40
height = 24
[camera]
position = [0.0, 0.0, 4.0]
[post.bloom]
enabled = false
[post.shafts]
enabled = false
[[lights]]
position = [2.0, 2.0, 3.0]
intensity = 30.0
[[objects]]
mesh = "sphere"
material = "materials/red.toml"
"#;

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("materials")).unwrap();
    std::fs::write(dir.path().join("materials/red.toml"), "albedo = [0.8, 0.1, 0.1]\nroughness = 0.5\n").unwrap();
    std::fs::write(dir.path().join("materials/blue.toml"), "albedo = [0.1, 0.2, 0.8]\nroughness = 0.3\n").unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    dir
}

const SWEEP: [&str; 4] = ["--sweep", "post.exposure_ev=-1..1:3", "--sweep", "objects[0].material.roughness=0.2,0.8"];

fn sweep(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["render", "scene.toml", "--out", out];
    args.extend_from_slice(&SWEEP);
    args.extend_from_slice(extra);
    kiln(&args, dir)
}

fn index(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap()
}

fn folders(dir: &Path) -> Vec<String> {
    let mut f: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    f.sort();
    f
}

#[test]
fn a_3_by_2_sweep_gives_6_bundles_an_index_and_a_sheet_that_reproduce() {
    let dir = setup();
    let d = dir.path();
    let o = sweep(d, "out", &["--cell-size", "40x24"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = d.join("out");
    let names = folders(&out);
    assert_eq!(names.len(), 6, "{names:?}");
    let idx = index(&out);
    let cells = idx["cells"].as_array().unwrap();
    let listed: Vec<String> = cells.iter().map(|c| c["folder"].as_str().unwrap().to_string()).collect();
    assert_eq!(listed, names, "index.json lists exactly the folders");
    assert_eq!(cells[0]["params"]["post.exposure_ev"], -1);
    assert_eq!(cells[1]["params"]["objects[0].material.roughness"], 0.8);
    assert_eq!(names[0], "000-post.exposure_ev=-1_objects_0_.material.roughness=0.2");
    for (c, name) in cells.iter().zip(&names) {
        assert_eq!(c["status"], "ok");
        // Each cell's settings.toml renders the same scene.exr alone.
        let again = format!("again_{name}");
        let o = kiln(&["render", &format!("out/{name}/settings.toml"), "--out", &again], d);
        assert!(o.status.success(), "{}", text(&o));
        let a = read_exr(&out.join(name).join("scene.exr")).unwrap();
        let b = read_exr(&d.join(&again).join("scene.exr")).unwrap();
        assert_eq!(a.texels, b.texels, "{name}");
    }
    // The cells differ as their values say: exposure does not touch scene.exr, roughness does.
    let exr = |i: usize| read_exr(&out.join(&names[i]).join("scene.exr")).unwrap().texels;
    assert_eq!(exr(0), exr(2), "exposure is divided out of scene.exr");
    assert_ne!(exr(0), exr(1), "roughness changes the sphere");
    // The sheet: title and labels, then 3 rows of 2 cells, none of them empty.
    let sheet = image::open(out.join("contact_sheet.png")).unwrap().to_rgba8();
    let (pad, title_h, head_h, row_label_w) = (6, 34, 22, 170);
    assert_eq!(sheet.width(), row_label_w + 2 * (40 + pad) + pad);
    assert_eq!(sheet.height(), title_h + head_h + 3 * (24 + pad) + pad);
    for r in 0..3 {
        for c in 0..2 {
            let (x0, y0) = (row_label_w + pad + c * (40 + pad), title_h + head_h + pad + r * (24 + pad));
            let centre = sheet.get_pixel(x0 + 20, y0 + 12);
            assert!(centre[0] > 40, "cell ({r}, {c}) shows no sphere: {centre:?}");
        }
    }
    // A rerun of the completed sweep renders nothing.
    let o = sweep(d, "out", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("rendered 0 cells, 6 already complete"), "{}", text(&o));
}

#[test]
fn two_shards_at_once_give_the_cells_of_the_unsharded_run_and_sheet_merges_them() {
    let dir = setup();
    let d = dir.path();
    let o = sweep(d, "whole", &[]);
    assert!(o.status.success(), "{}", text(&o));
    // Both shards at the same time, into one folder.
    let spawn = |shard: &str| {
        let mut args = vec!["render", "scene.toml", "--out", "sharded"];
        args.extend_from_slice(&SWEEP);
        args.extend_from_slice(&["--shard", shard]);
        Command::new(env!("CARGO_BIN_EXE_kiln"))
            .args(&args)
            .current_dir(d)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let (mut a, mut b) = (spawn("0/2"), spawn("1/2"));
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    assert_eq!(folders(&d.join("sharded")), folders(&d.join("whole")));
    for name in folders(&d.join("whole")) {
        let x = read_exr(&d.join("whole").join(&name).join("scene.exr")).unwrap();
        let y = read_exr(&d.join("sharded").join(&name).join("scene.exr")).unwrap();
        assert_eq!(x.texels, y.texels, "{name}");
    }
    assert!(d.join("sharded/index.0-of-2.json").is_file() && d.join("sharded/index.1-of-2.json").is_file());
    assert!(!d.join("sharded/index.json").exists(), "shards never write the same file");
    let o = kiln(&["sheet", "sharded"], d);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(index(&d.join("sharded")), index(&d.join("whole")));
    assert!(d.join("sharded/contact_sheet.png").is_file());
}

#[test]
fn a_material_glob_is_one_sweep_and_a_broken_material_fails_its_cell_alone() {
    let dir = setup();
    let d = dir.path();
    std::fs::write(d.join("materials/broken.toml"), "albedo = [0.5, 0.5\n").unwrap();
    let o = kiln(&["render", "scene.toml", "--out", "lib", "--sweep", "objects[0].material=materials/*.toml"], d);
    assert_eq!(o.status.code(), Some(1), "a failed cell fails the run: {}", text(&o));
    assert!(text(&o).contains("broken.toml"), "{}", text(&o));
    let idx = index(&d.join("lib"));
    let status: Vec<(String, String)> = idx["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["params"]["objects[0].material"].as_str().unwrap().to_string(),
                c["status"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        status,
        [("materials/blue.toml", "ok"), ("materials/broken.toml", "failed"), ("materials/red.toml", "ok")]
            .map(|(a, b)| (a.to_string(), b.to_string()))
    );
    assert!(idx["cells"][1]["error"].as_str().unwrap().contains("broken.toml"));
    assert!(d.join("lib/contact_sheet.png").is_file());
}

#[test]
fn a_bad_key_or_value_fails_before_anything_renders() {
    let dir = setup();
    let d = dir.path();
    for (arg, expect) in [
        ("post.exposur_ev=1,2", "exposur_ev"),
        ("objects[0].material.roughness=0.5,-3", "roughness"),
        ("post.tonemap=aces,sepia", "sepia"),
        ("post.exposure_ev=0..1:0", "count"),
        ("objects[0].material=nothing/*.toml", "matches no file"),
    ] {
        let o = kiln(&["render", "scene.toml", "--out", "bad", "--sweep", arg], d);
        assert_eq!(o.status.code(), Some(1), "{arg}: {}", text(&o));
        assert!(text(&o).contains(expect), "{arg}: expected `{expect}` in {}", text(&o));
        assert!(!text(&o).contains("panicked"));
        assert!(!d.join("bad").exists(), "{arg}: nothing is written before the check");
    }
    let o = kiln(&["render", "scene.toml", "--out", "bad", "--shard", "0/2"], d);
    assert!(text(&o).contains("--sweep"), "{}", text(&o));
    let o = kiln(&["render", "scene.toml", "--out", "bad", "--sweep", "post.exposure_ev=0,1", "--shard", "2/2"], d);
    assert!(text(&o).contains("--shard `2/2`"), "{}", text(&o));
}

/// The sweep scene with a cube beside the sphere, so a quarter turn changes the picture.
fn turntable_scene(d: &Path) {
    let text = format!(
        "{SCENE}\n[[objects]]\nmesh = \"cube\"\nscale = 0.4\ntranslation = [1.2, 0.3, 0.5]\nmaterial = \"materials/blue.toml\"\n"
    );
    std::fs::write(d.join("turn.toml"), text).unwrap();
}

#[test]
fn a_turntable_starts_at_the_plain_render_and_a_quarter_turn_is_the_camera_turned_90_degrees() {
    let dir = setup();
    let d = dir.path();
    turntable_scene(d);
    let o = kiln(&["render", "turn.toml", "--out", "tt", "--turntable", "8", "--size", "64x48"], d);
    assert!(o.status.success(), "{}", text(&o));
    let o = kiln(&["render", "turn.toml", "--out", "plain", "--size", "64x48"], d);
    assert!(o.status.success(), "{}", text(&o));
    let frame0 = read_exr(&d.join("tt/frame_000/scene.exr")).unwrap();
    let plain = read_exr(&d.join("plain/scene.exr")).unwrap();
    assert_eq!(frame0.texels, plain.texels, "frame 0 is texel-identical to a plain render");
    // Frame 2 of 8 is 90° of the camera about its target (the origin), right-handed about +Y:
    // (0, 0, 4) goes to (4, 0, 0).
    let o = kiln(
        &["render", "turn.toml", "--out", "quarter", "--size", "64x48", "--set", "camera.position=[4.0, 0.0, 0.0]"],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let png = |p: &str| image::open(d.join(p)).unwrap().to_rgba8();
    let flip = support::flip_mean(&png("quarter/final.png"), &png("tt/frame_002/final.png"));
    eprintln!("turntable frame N/4 against the camera turned 90°: FLIP {flip}");
    assert!(flip <= 0.005, "frame N/4 against the camera turned 90°: FLIP {flip}");
    // It is not the unturned view.
    assert!(support::flip_mean(&png("plain/final.png"), &png("tt/frame_002/final.png")) > 0.01);
    // One animated PNG of 8 frames that loops, and a sheet of 8 cells.
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(d.join("tt/turntable.png")).unwrap()));
    let reader = decoder.read_info().unwrap();
    let animation = reader.info().animation_control.expect("an animated PNG");
    assert_eq!((animation.num_frames, animation.num_plays), (8, 0));
    assert_eq!(index(&d.join("tt"))["cells"].as_array().unwrap().len(), 8);
    assert!(d.join("tt/contact_sheet.png").is_file());
}

#[test]
fn object_and_environment_turntables_start_at_the_plain_render_too() {
    let dir = setup();
    let d = dir.path();
    turntable_scene(d);
    let o = kiln(&["render", "turn.toml", "--out", "plain", "--size", "48x32"], d);
    assert!(o.status.success(), "{}", text(&o));
    let plain = read_exr(&d.join("plain/scene.exr")).unwrap();
    for orbit in ["object", "environment"] {
        let out = format!("tt_{orbit}");
        let o =
            kiln(&["render", "turn.toml", "--out", &out, "--turntable", "4", "--orbit", orbit, "--size", "48x32"], d);
        assert!(o.status.success(), "{orbit}: {}", text(&o));
        let frame0 = read_exr(&d.join(&out).join("frame_000/scene.exr")).unwrap();
        assert_eq!(frame0.texels, plain.texels, "{orbit}: frame 0");
        // Each frame reproduces from its own settings.
        let o = kiln(&["render", &format!("{out}/frame_001/settings.toml"), "--out", &format!("{out}_again")], d);
        assert!(o.status.success(), "{}", text(&o));
        let a = read_exr(&d.join(&out).join("frame_001/scene.exr")).unwrap();
        let b = read_exr(&d.join(format!("{out}_again/scene.exr"))).unwrap();
        assert_eq!(a.texels, b.texels, "{orbit}: frame 1 reproduces");
    }
    // Turning the object moves the cube in the picture; turning the map alone (no map here) does not.
    let object = read_exr(&d.join("tt_object/frame_001/scene.exr")).unwrap();
    assert_ne!(object.texels, plain.texels);
}

#[test]
fn a_user_pass_that_does_not_validate_fails_its_cell_and_a_shader_edit_renders_again() {
    let dir = setup();
    let d = dir.path();
    std::fs::create_dir(d.join("passes")).unwrap();
    std::fs::copy(support::repo().join("shaders/user/vignette.wgsl"), d.join("passes/a_good.wgsl")).unwrap();
    std::fs::write(d.join("passes/b_broken.wgsl"), "fn post(in: PostInput) -> vec4f { return undefined_x; }\n")
        .unwrap();
    std::fs::write(d.join("pass.toml"), format!("{SCENE}\n[[post.passes]]\nshader = \"passes/a_good.wgsl\"\n"))
        .unwrap();
    let args = ["render", "pass.toml", "--out", "p", "--sweep", "post.passes[0].shader=passes/*.wgsl"];
    let o = kiln(&args, d);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let idx = index(&d.join("p"));
    assert_eq!(idx["cells"][0]["status"], "ok");
    assert_eq!(idx["cells"][1]["status"], "failed", "a broken pass must not render as ok: {idx}");
    assert!(idx["cells"][1]["error"].as_str().unwrap().contains("b_broken.wgsl"), "{idx}");
    // A rerun skips the complete cell; an edit of its shader makes it incomplete.
    let o = kiln(&args, d);
    assert!(text(&o).contains("rendered 0 cells, 1 already complete, 1 failed"), "{}", text(&o));
    let good = d.join("passes/a_good.wgsl");
    let edited = format!("{}\n// edited\n", std::fs::read_to_string(&good).unwrap());
    std::fs::write(&good, edited).unwrap();
    let o = kiln(&args, d);
    assert!(text(&o).contains("rendered 1 cells, 0 already complete"), "{}", text(&o));
}

#[test]
fn a_stale_index_of_another_sweep_is_refused_by_sheet() {
    let dir = setup();
    let d = dir.path();
    let o = kiln(&["render", "scene.toml", "--out", "s", "--sweep", "post.exposure_ev=0,1", "--shard", "0/2"], d);
    assert!(o.status.success(), "{}", text(&o));
    let o = kiln(&["render", "scene.toml", "--out", "s", "--sweep", "post.tonemap=aces,agx", "--shard", "1/2"], d);
    assert!(o.status.success(), "{}", text(&o));
    let o = kiln(&["sheet", "s"], d);
    assert!(!o.status.success());
    assert!(text(&o).contains("index.1-of-2.json") && text(&o).contains("different sweep"), "{}", text(&o));
    assert!(!text(&o).contains("panicked"));
}

#[test]
fn turntable_orbits_turn_the_way_they_say() {
    let dir = setup();
    let d = dir.path();
    // No lights, constant ambient and no map: turning the object by +θ about its bounds' axis
    // is the camera turning by −θ about it. The bounds' centre is (0.3, 0, 0).
    let text_scene = "[render]\nwidth = 48\nheight = 32\n[camera]\nposition = [0.3, 0.0, 4.0]\ntarget = [0.3, 0.0, 0.0]\n\
        [environment]\nambient = [0.4, 0.4, 0.4]\n[post.bloom]\nenabled = false\n[post.shafts]\nenabled = false\n\
        [[objects]]\nmesh = \"sphere\"\nmaterial = \"materials/red.toml\"\n\
        [[objects]]\nmesh = \"cube\"\nscale = 0.4\ntranslation = [1.2, 0.3, 0.5]\nmaterial = \"materials/blue.toml\"\n";
    std::fs::write(d.join("ambient.toml"), text_scene).unwrap();
    for orbit in ["object", "camera"] {
        let o =
            kiln(&["render", "ambient.toml", "--out", &format!("t_{orbit}"), "--turntable", "4", "--orbit", orbit], d);
        assert!(o.status.success(), "{orbit}: {}", text(&o));
    }
    let png = |p: &str| image::open(d.join(p)).unwrap().to_rgba8();
    let flip = support::flip_mean(&png("t_camera/frame_003/final.png"), &png("t_object/frame_001/final.png"));
    assert!(flip <= 0.005, "object at +90° against camera at 270°: FLIP {flip}");
    assert!(support::flip_mean(&png("t_camera/frame_001/final.png"), &png("t_object/frame_001/final.png")) > 0.01);
    // The environment orbit turns environment.rotation_deg: frame 1 of 4 is the map at 90°.
    let env = "environment.map=builtin:assets/environments/studio.exr";
    let o = kiln(
        &["render", "ambient.toml", "--out", "t_env", "--turntable", "4", "--orbit", "environment", "--set", env],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let o =
        kiln(&["render", "ambient.toml", "--out", "env90", "--set", env, "--set", "environment.rotation_deg=90"], d);
    assert!(o.status.success(), "{}", text(&o));
    let a = read_exr(&d.join("t_env/frame_001/scene.exr")).unwrap();
    let b = read_exr(&d.join("env90/scene.exr")).unwrap();
    assert_eq!(a.texels, b.texels);
}

#[test]
fn a_top_view_turntable_of_a_model_renders_and_starts_at_the_plain_render() {
    let dir = setup();
    let d = dir.path();
    let models = support::repo().join("assets/models");
    for f in [
        "textured_cube.gltf",
        "textured_cube.bin",
        "textured_cube_albedo.png",
        "textured_cube_normal.png",
        "textured_cube_orm.png",
    ] {
        std::fs::copy(models.join(f), d.join(f)).unwrap();
    }
    let o = kiln(
        &["render", "textured_cube.gltf", "--out", "top", "--camera", "top", "--size", "48x32", "--turntable", "4"],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let o = kiln(&["render", "textured_cube.gltf", "--out", "plain", "--camera", "top", "--size", "48x32"], d);
    assert!(o.status.success(), "{}", text(&o));
    let a = read_exr(&d.join("top/frame_000/scene.exr")).unwrap();
    let b = read_exr(&d.join("plain/scene.exr")).unwrap();
    assert_eq!(a.texels, b.texels, "frame 0 keeps the framed top view's up");
}

//! `kiln bench --quick` produces its report with a finite error for every setting. No timing is
//! asserted: times depend on the machine.

mod support;

use std::process::Command;

#[test]
fn quick_bench_writes_a_report_with_finite_errors_and_a_plot() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args(["bench", "--quick", "--out"])
        .arg(out.path())
        .current_dir("/")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("report.json")).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    for knob in [
        "brdf",
        "hdr_format",
        "msaa",
        "tessellation",
        "sphere_shading",
        "texture_filter",
        "bloom_gaussian",
        "bloom_pyramid",
        "shaft_samples",
        "environment_size",
        "environment_samples",
        "irradiance",
        "dfg_size",
        "multiscatter",
        "dominant_direction",
        "shadow_map_size",
        "shadow_filter",
        "shadow_pcf_taps",
        "shadow_depth_bias",
        "shadow_normal_bias",
    ] {
        assert!(rows.iter().any(|r| r["knob"] == knob), "no {knob} row");
    }
    // Shadow rows carry their error in parts, each a fraction.
    for r in rows.iter().filter(|r| r["knob"].as_str().unwrap().starts_with("shadow_")) {
        for key in ["shadow_acne", "shadow_leaks"] {
            let v = r[key].as_f64().unwrap_or(f64::NAN);
            assert!((0.0..=1.0).contains(&v), "{key} of {r}");
        }
    }
    for r in rows {
        for key in ["median_ms", "p90_ms", "rel_rmse", "max_abs_error"] {
            let v = r[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v >= 0.0, "{key} of {r}");
        }
        // The environment rows are compared at the pixel centres only (the integral is costly),
        // and carry the bake's time.
        let environment = r["scene"] == "environment";
        let shadow = r["knob"].as_str().unwrap().starts_with("shadow_");
        if shadow {
            // Compared at the pixel centres with the traced soft shadows, with the maps' time.
            for key in ["energy_ratio", "prefilter_ms"] {
                let v = r[key].as_f64().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v >= 0.0, "{key} of {r}");
            }
        } else if environment {
            for key in ["flip_mean", "energy_ratio", "prefilter_ms", "rel_rmse_discretisation"] {
                let v = r[key].as_f64().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v > 0.0, "{key} of {r}");
            }
        } else if r["pass"] == "pbr_forward" {
            for key in ["rel_rmse_all_pixels", "flip_mean"] {
                let v = r[key].as_f64().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v >= 0.0, "{key} of {r}");
            }
        }
    }
    // Every knob and scene has a non-empty Pareto front.
    for r in rows {
        let same = |o: &&serde_json::Value| o["knob"] == r["knob"] && o["scene"] == r["scene"];
        assert!(rows.iter().filter(same).any(|o| o["pareto"] == true), "no front for {r}");
    }
    let find = |knob: &str, setting: &str| {
        rows.iter()
            .find(|r| r["knob"] == knob && r["setting"] == setting)
            .unwrap_or_else(|| panic!("no {knob} {setting} row"))
    };
    let f = |r: &serde_json::Value, key: &str| r[key].as_f64().unwrap();
    // Properties of the reference comparison that a wrong reference or a mislabelled row breaks.
    assert!(f(find("brdf", "seed"), "rel_rmse") > 2.0 * f(find("brdf", "standard"), "rel_rmse"));
    // Fewer segments move the silhouette (all pixels); the analytic sphere removes the facets'
    // shading error inside it.
    assert!(
        f(find("tessellation", "16 segments"), "rel_rmse_all_pixels")
            > f(find("tessellation", "128 segments"), "rel_rmse_all_pixels")
    );
    assert!(
        f(find("sphere_shading", "facets, 128 segments"), "rel_rmse")
            > f(find("sphere_shading", "analytic, 128 segments"), "rel_rmse")
    );
    assert!(f(find("msaa", "4×"), "rel_rmse_all_pixels") < f(find("msaa", "1×"), "rel_rmse_all_pixels"));
    // A coarser cube errs more against the f64 split sum (the discretisation alone).
    assert!(
        f(find("environment_size", "32 texels"), "rel_rmse_discretisation")
            > f(find("environment_size", "128 texels"), "rel_rmse_discretisation")
    );
    // Against the compensated reference, switching compensation off loses light.
    assert!(f(find("multiscatter", "off"), "energy_ratio") < f(find("multiscatter", "on"), "energy_ratio"));
    // More samples approach the 4096-sample reference.
    let shafts: Vec<f64> =
        rows.iter().filter(|r| r["knob"] == "shaft_samples").map(|r| r["rel_rmse"].as_f64().unwrap()).collect();
    assert!(shafts.windows(2).all(|w| w[1] < w[0]), "{shafts:?}");
    let passes: Vec<&str> = report["frame"].as_array().unwrap().iter().map(|p| p["pass"].as_str().unwrap()).collect();
    assert!(passes.contains(&"pbr_forward") && passes.contains(&"tonemap"), "{passes:?}");
    // The floor row, and every post pass measured against it with a positive, finite ratio.
    let frame = report["frame"].as_array().unwrap();
    let row = |name: &str| frame.iter().find(|p| p["pass"] == name).unwrap_or_else(|| panic!("no {name} row"));
    assert_eq!(row(kiln::bench::FLOOR_PASS)["floor_ratio"].as_f64(), Some(1.0));
    for name in ["shafts", "bloom", "composite", "tonemap", kiln::bench::BRIGHT_PASS] {
        for key in ["floor_ratio", "per_fetch_ratio"] {
            let v = row(name)[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v > 0.0, "{key} of {}", row(name));
        }
    }
    // The tone map fetches one texel per pixel, like the floor; the composite one per input.
    let fetches = |name: &str| row(name)["fetches"].as_u64().unwrap();
    assert_eq!(fetches("tonemap"), fetches(kiln::bench::FLOOR_PASS));
    assert_eq!(fetches("composite"), 3 * fetches("tonemap"), "scene_hdr, bloom and shafts");
    assert!(row("pbr_forward")["floor_ratio"].is_null(), "the lighting pass rasterises geometry: no ratio");
    let md = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(md.contains("| bloom | gaussian") && md.contains("| brdf | spheres | standard"), "{md}");
    assert!(md.contains("| irradiance | convolution"), "{md}");
    // --replot redraws the same tables from report.json alone.
    std::fs::remove_file(out.path().join("report.md")).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_kiln")).args(["bench", "--replot", "--out"]).arg(out.path()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(out.path().join("report.md")).unwrap(), md);
    let plot = image::open(out.path().join("speed_vs_error.png")).unwrap();
    assert_eq!((plot.width(), plot.height()), (2000, 1650));
    // Something was drawn on the white page: the axes, points and text.
    let dark = plot.to_luma8().pixels().filter(|p| p[0] < 128).count();
    assert!(dark > 10_000, "only {dark} dark pixels in the plot");
}

#[test]
fn quick_reload_bench_measures_every_stage() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args(["bench", "--reload", "--quick", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let samples: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("reload.json")).unwrap()).unwrap();
    let samples = samples.as_array().unwrap();
    assert_eq!(samples.len(), 5);
    for s in samples {
        let stages: f64 =
            ["detect_ms", "naga_ms", "reload_ms", "frame_ms"].iter().map(|k| s[*k].as_f64().unwrap()).sum();
        let total = s["total_ms"].as_f64().unwrap();
        // The stages account for the whole latency, within what an edit's own bookkeeping costs.
        assert!(total >= stages && total - stages < 10.0, "{s}");
        assert!(s["detect_ms"].as_f64().unwrap() >= 30.0, "the debounce is part of the latency: {s}");
    }
}

#[test]
fn hard_case_bench_finds_no_nonfinite_texel() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args(["bench", "--hard-cases", "--quick", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cases: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("hard_cases.json")).unwrap()).unwrap();
    let cases = cases.as_array().unwrap();
    assert!(cases.len() >= 10);
    let debug_views = cases.iter().filter(|c| c["case"].as_str().unwrap().starts_with("debug view")).count();
    assert!(debug_views >= 3, "the debug views are hard cases too");
    assert!(
        cases.iter().any(|c| c["case"].as_str().unwrap().starts_with("glTF overrides")),
        "a glTF model's overrides are a hard case too"
    );
    for c in cases {
        assert_eq!(c["nonfinite_texels"].as_u64(), Some(0), "{c}");
        if c["case"].as_str().unwrap().starts_with("glTF") {
            // The f64 reference traces the built-in meshes only; every pass still runs.
            assert_eq!(c["no_reference"], "glTF model", "{c}");
            assert!(c["rel_rmse"].is_null(), "{c}");
            assert!(c["targets"].as_array().unwrap().len() >= 7, "every pass's targets are checked: {c}");
            continue;
        }
        if c["case"].as_str().unwrap().starts_with("debug view") {
            // Under a debug view only the lighting pass and the tone map run, and its target
            // holds no radiance to compare with the f64 reference.
            assert!(c["targets"].as_array().unwrap().len() >= 2, "{c}");
            assert!(c["rel_rmse"].is_null() && c["max_abs_error"].is_null(), "{c}");
            continue;
        }
        assert!(c["targets"].as_array().unwrap().len() >= 7, "every pass's targets are checked: {c}");
        for key in ["rel_rmse", "max_abs_error"] {
            let v = c[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v >= 0.0, "{key} of {c}");
        }
    }
}

#[test]
fn quick_soak_keeps_gpu_objects_flat_and_ends_on_the_last_good_image() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args(["bench", "--soak", "--quick", "--out"])
        .arg(out.path())
        .current_dir("/")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("soak.json")).unwrap()).unwrap();
    assert_eq!(r["edits"], 60);
    for kind in ["material_edits", "shader_edits", "broken_shader_edits"] {
        assert!(r[kind].as_u64().unwrap() > 0, "no {kind}: {r}");
    }
    assert_eq!(r["live_objects_after_warm_up"], r["live_objects_at_end"]);
    assert!(r["live_objects_at_end"].as_array().unwrap().iter().all(|kv| kv[1].as_i64().unwrap() > 0), "{r}");
    assert_eq!(r["last_image_matches"], true, "{r}");
    assert!(std::fs::read_to_string(out.path().join("soak.md")).unwrap().contains("resident memory"));
}

//! What a material's maps cost in the lighting pass: the same full-screen plane drawn with the
//! four-map `worn_tiles` material and with a constants-only material, which uses the pipeline
//! variant that binds and samples no texture.
//!
//! `cargo run --release --example map_variant_cost [WxH] [frames]` (default 1280x720, 15 frames
//! per variant after 3 warm-up frames each, interleaved). Prints the median and p90 of the
//! pbr_forward pass (GPU timestamps where the adapter has them, else CPU wall time).

use kiln::assets::AssetPath;
use kiln::render::{GpuContext, Renderer};
use kiln::scene::Scene;
use kiln::shaders::ShaderLibrary;

fn scene(material: &str) -> Scene {
    let text = format!(
        "[camera]\nposition = [0.0, 3.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\nfov_y_deg = 60.0\n\
         [[lights]]\nposition = [1.0, 2.0, 1.0]\nintensity = 20.0\n\
         [[objects]]\nmesh = \"plane\"\nscale = 4.0\nmaterial = {material}\n"
    );
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    Scene::from_text(AssetPath::File(root.join("variant_cost.toml")), &text, &[]).expect("scene")
}

fn stats(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[(v.len() * 9 / 10).min(v.len() - 1)])
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (w, h) = args
        .get(1)
        .and_then(|s| s.split_once('x'))
        .map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap()))
        .unwrap_or((1280u32, 720u32));
    let frames: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(15);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut r = Renderer::new(GpuContext::new_headless()?, ShaderLibrary::with_root(root.join("shaders")))?;
    let mapped = scene("\"materials/worn_tiles.toml\"");
    let constant = scene("{ albedo = [0.6, 0.55, 0.5], roughness = 0.5, metallic = 0.0 }");
    let mut times = [Vec::new(), Vec::new()];
    let mut timing = String::new();
    for i in 0..3 + frames {
        for (k, s) in [&mapped, &constant].into_iter().enumerate() {
            let f = r.render(s, w, h)?;
            let p = &f.report.passes[0];
            timing = f.report.timing.clone();
            if i >= 3 {
                times[k].push(p.gpu_ms.unwrap_or(p.cpu_ms));
            }
        }
    }
    let (a, b) = (stats(times[0].clone()), stats(times[1].clone()));
    println!("{} at {w}x{h}, {frames} frames each ({timing}):", r.context().adapter_description());
    println!("  4 maps (albedo, roughness, metallic, normal): median {:.2} ms, p90 {:.2} ms", a.0, a.1);
    println!("  no maps (constants-only variant):             median {:.2} ms, p90 {:.2} ms", b.0, b.1);
    println!("  difference of the medians: {:.2} ms ({:+.0}%)", a.0 - b.0, (a.0 / b.0 - 1.0) * 100.0);
    Ok(())
}

//! A lost GPU device (a driver reset, an unplugged eGPU, a suspend; here `Device::destroy`) is an
//! error to report, never a panic: the headless renderer says so and `kiln watch`'s path renders
//! the next frame on a new device. Each test makes its own device, since it destroys it.

mod support;

use kiln::render::{GpuContext, RenderError, Renderer};

const SCENE: &str =
    "[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 20.0\n[[objects]]\nmaterial = \"materials/gold.toml\"\n";

fn own_renderer() -> (GpuContext, Renderer) {
    let ctx = GpuContext::new_headless().unwrap_or_else(|e| panic!("GPU test cannot run: {e}"));
    let r = Renderer::new(ctx.clone(), support::shaders()).unwrap();
    (ctx, r)
}

#[test]
fn a_destroyed_device_is_reported_as_lost_not_a_panic() {
    let (ctx, mut r) = own_renderer();
    let scene = support::scene(SCENE);
    r.render(&scene, 32, 24).expect("renders before the loss");
    ctx.device.destroy();
    match r.render(&scene, 32, 24) {
        Err(RenderError::DeviceLost { reason }) => assert!(reason.contains("destroyed"), "{reason}"),
        Err(other) => panic!("expected DeviceLost, got: {other}"),
        Ok(_) => panic!("a destroyed device rendered"),
    }
    assert!(ctx.lost_reason().is_some());
}

#[test]
fn watch_renders_the_next_frame_on_a_new_device_after_a_loss() {
    let (ctx, mut r) = own_renderer();
    let scene = support::scene(SCENE);
    let frame = r.render(&scene, 32, 24).unwrap();
    let before = r.read_target(frame.target("final").unwrap()).unwrap();
    ctx.device.destroy();
    let frame = r.render_recovering(&scene, 32, 24).unwrap_or_else(|e| panic!("not recovered: {e}"));
    assert!(r.context().lost_reason().is_none(), "the renderer is on a new device");
    let after = r.read_target(frame.target("final").unwrap()).unwrap();
    assert_eq!(before.texels, after.texels, "the same scene renders the same image on the new device");
}

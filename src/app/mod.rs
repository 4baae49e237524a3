//! The workbench window (egui). Placeholder until the window lands.
pub fn run(
    _scene: Option<std::path::PathBuf>,
    _shaders: Option<std::path::PathBuf>,
) -> anyhow::Result<()> {
    anyhow::bail!("the workbench window is not built yet; use `kiln render`")
}

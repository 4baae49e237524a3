// A user material that returns the material as the file gives it.
fn material(in: MaterialInput) -> MaterialOutput {
    return material_output(in);
}

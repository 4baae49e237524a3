// user_material_slot.wgsl: where a user material's file goes. Import-only. Under USER_MATERIAL
// Kiln composes the user's file in place of this one; this stand-in, the material unchanged, is
// what `kiln check` and the tests validate pbr_forward.wgsl with.
#import "user_material.wgsl"

fn material(in: MaterialInput) -> MaterialOutput {
    return material_output(in);
}

#ifdef USER_SHADE
// The stand-in's own lighting: only what it emits.
fn shade(in: ShadeInput) -> vec3f {
    return in.emissive;
}
#endif

// No material with a specular colour, texture or ior of its own (the
// variant's `specular-color` is off; twin of shaders/specular_color.wgsl):
// glTF's dielectric f0 = 0.04.

const HAS_SPECULAR_COLOR: bool = false;

fn specular_at(mi: u32, tri: u32, bary: vec2f) -> f32 { return 1.0; }
fn dielectric_fresnel(fw: f32) -> vec3f { return vec3f(0.04 + 0.96 * fw); }

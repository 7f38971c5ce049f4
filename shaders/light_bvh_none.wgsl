// No light BVH: no technique of the variant selects by it (twin of
// shaders/light_bvh.wgsl).

const HAS_LIGHT_BVH: bool = false;

fn light_bvh_sample(sel: u32, x: vec3f, n: vec3f, u: vec2f) -> u32 { return NONE; }
fn light_bvh_pmf(sel: u32, t: u32, g: Tri, x: vec3f, n: vec3f) -> f32 { return 0.0; }

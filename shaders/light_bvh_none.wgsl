// No light BVH: no technique of the variant selects by it (twin of
// shaders/light_bvh.wgsl).

const HAS_LIGHT_BVH: bool = false;

fn light_bvh_sample(x: vec3f, n: vec3f, u0: f32) -> u32 { return NONE; }
fn light_bvh_pmf(x: vec3f, n: vec3f, t: u32) -> f32 { return 0.0; }

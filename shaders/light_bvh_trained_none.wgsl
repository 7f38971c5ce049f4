// No trained cut: no technique of the variant selects by it (twin of
// shaders/light_bvh_trained.wgsl).

const HAS_LIGHT_BVH_TRAINED: bool = false;

fn light_bvh_trained_sample(x: vec3f, n: vec3f, u: vec2f) -> u32 { return NONE; }
fn light_bvh_trained_pmf(x: vec3f, n: vec3f, t: u32) -> f32 { return 0.0; }

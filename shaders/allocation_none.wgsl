// No pilot (the `pilot` feature off): shaders/allocation.wgsl's moments,
// behind HAS_PILOT in sample_pass.wgsl, are never summed.
fn count_vertex_moments() {}
fn accumulate_moments(f: vec3f, p: array<f32, 8>) {}
fn flush_moments(base: u32) {}

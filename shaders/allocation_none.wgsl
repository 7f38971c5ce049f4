// No pilot (the `pilot` feature off): shaders/allocation.wgsl's moments,
// behind HAS_PILOT in sample_pass.wgsl, are never summed.
fn count_vertex_moments() {}
fn accumulate_moments(ti: u32, f: vec3f, p: array<f32, 8>) {}
fn end_camera_moments() {}
fn flush_moments(base: u32) {}
fn camera_emission(le: f32) {}

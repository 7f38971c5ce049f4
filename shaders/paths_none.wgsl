// Direct light only (no `paths` feature): sample_pass.wgsl's calls into the
// vertex loop (shaders/paths.wgsl) sit behind paths(), false here.
fn path_ended(base: u32, k: u32) {}
fn flush_paths(base: u32) {}
fn path_continue(sh: Shading, dr: Draw, hit: Hit) {}
fn path(sh0: Shading, pixel: u32, smp: u32) -> vec3f { return vec3f(0.0); }

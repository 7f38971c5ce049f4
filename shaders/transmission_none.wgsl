// No transmitting material in the scene (the variant's `transmission` is
// off; twin of shaders/transmission.wgsl): no vertex is an interface.

const HAS_TRANSMISSION: bool = false;

fn material_transmits(mi: u32) -> bool { return false; }
fn interface_at(sh: ptr<function, Shading>, mi: u32, hit: Hit, front: bool, off: f32) {}
fn interface_chosen(sh: Shading, smp: u32, k: u32) -> bool { return false; }
fn interface_step(sh: Shading, smp: u32, k: u32) -> vec3f { return vec3f(0.0); }
fn rough_on() -> bool { return false; }
fn eta_scale() -> f32 { return 1.0; }
fn eta_scale_reset() {}
fn eta_scale_crossed(sh: Shading, wi: vec3f) {}
fn through_origin(sh: Shading) -> RayOrigin { return sh.ro; }
fn absorbed(hit: Hit, d: vec3f) -> vec3f { return vec3f(1.0); }
fn glass_eval(n: vec3f, wo: vec3f, wi: vec3f) -> vec3f { return vec3f(0.0); }
fn glass_pdf(n: vec3f, wo: vec3f, wi: vec3f) -> f32 { return 0.0; }
fn glass_sample(n: vec3f, wo: vec3f, u0: f32, u: vec2f) -> vec3f { return vec3f(0.0); }

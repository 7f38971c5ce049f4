// No coated material in the scene (the variant's `clearcoat` is off; twin
// of shaders/clearcoat.wgsl): no vertex has a coat.

const HAS_CLEARCOAT: bool = false;

fn coat_at(mi: u32, tri: u32, bary: vec2f, vn: VertexNormals, ng: vec3f, wo: vec3f) {}
fn coat_normal(n: vec3f) -> vec3f { return n; }
fn coat_normal_scale(mi: u32) -> f32 { return 1.0; }
fn coat_on() -> bool { return false; }
fn coat_weight(nv: f32) -> f32 { return 0.0; }
fn coat_probability(m: Bsdf, nv: f32) -> f32 { return 0.0; }
fn coat_eval(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nl: f32, nv: f32) -> f32 { return 0.0; }
fn coat_pdf(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nv: f32) -> f32 { return 0.0; }
fn coated_sample(m: Bsdf, n: vec3f, wo: vec3f, nv: f32, u0: f32, u: vec2f) -> vec3f { return vec3f(0.0); }

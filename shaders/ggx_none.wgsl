// Scenes whose materials have no specular lobe: the GGX entry points of
// ggx.wgsl, never reached (HAS_GGX is false), without their code.

fn specular_probability(m: Bsdf, nv: f32) -> f32 { return 0.0; }
fn glossy_eval(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nl: f32, nv: f32) -> vec3f { return m.base_color / PI; }
fn vndf_pdf(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nv: f32) -> f32 { return 0.0; }
fn vndf_sample(m: Bsdf, n: vec3f, wo: vec3f, t: vec3f, b: vec3f, nv: f32, u: vec2f) -> vec3f { return vec3f(0.0); }

// No environment map: rays that leave the scene see black and `env` samples
// fail (the variant's `env` is off; twin of shaders/env.wgsl).

const HAS_ENV: bool = false;

fn env_radiance(d: vec3f) -> vec3f { return vec3f(0.0); }
fn env_pdf(d: vec3f) -> f32 { return 0.0; }
struct EnvSample {
    d: vec3f,
    pdf: f32,
}
fn env_sample(u: vec4f) -> EnvSample { return EnvSample(vec3f(0.0, 1.0, 0.0), 0.0); }

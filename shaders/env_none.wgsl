// No environment map: rays that leave the scene see black and `env` samples
// fail (the variant's `env` is off; twin of shaders/env.wgsl).

const HAS_ENV: bool = false;

fn env_radiance(d: vec3f) -> vec3f { return vec3f(0.0); }

fn env_technique_sample(sh: Shading, tag: u32, u: vec4f) -> Draw {
    var dr: Draw;
    dr.wi = vec3f(0.0, 1.0, 0.0);
    dr.d = dr.wi;
    dr.tmax = 3.0e38;
    dr.failed = true;
    return dr;
}
fn env_technique_landing(sh: Shading, dr: Draw, hit: Hit) -> Landing {
    var l: Landing;
    l.failed = true;
    l.tri = NONE;
    return l;
}
fn env_technique_pdf(tag: u32, sh: Shading, wi: vec3f, l: Landing) -> f32 { return 0.0; }

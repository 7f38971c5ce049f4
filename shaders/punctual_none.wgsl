// No punctual lights (the variant's `punctual` is off; twin of
// shaders/punctual.wgsl).

const HAS_PUNCTUAL: bool = false;

fn punctual_direct(sh: Shading) -> vec3f { return vec3f(0.0); }

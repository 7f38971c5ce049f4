// No punctual lights (the variant's `punctual` is off; twin of
// shaders/punctual.wgsl).

fn punctual_direct(sh: Shading) -> vec3f { return vec3f(0.0); }

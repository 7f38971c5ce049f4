// No vertex normals in the scene: shading uses the geometric normal (the
// variant's `normals` is off; twin of shaders/normals.wgsl).

const HAS_NORMALS: bool = false;

fn shading_normal(tri: u32, bary: vec2f, ng: vec3f, wo: vec3f, mi: u32) -> vec3f { return ng; }

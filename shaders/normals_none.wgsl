// No vertex normals in the scene: shading uses the geometric normal (the
// variant's `normals` is off; twin of shaders/normals.wgsl).

const HAS_NORMALS: bool = false;

struct VertexNormals {
    n0: vec4f,
}
fn vertex_normals(tri: u32) -> VertexNormals { return VertexNormals(vec4f(0.0)); }
fn shading_normal(vn: VertexNormals, tri: u32, bary: vec2f, ng: vec3f, wo: vec3f, mi: u32) -> vec3f { return ng; }
fn mapped_normal(vn: VertexNormals, tri: u32, bary: vec2f, ng: vec3f, wo: vec3f, mi: u32, map: u32, coat: bool) -> vec3f { return ng; }
fn terminator_lift(vn: VertexNormals, g: Tri, bary: vec2f, ng: vec3f) -> vec3f { return vec3f(0.0); }

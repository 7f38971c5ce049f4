// Shading normals (twin of `shading_normal` in src/util/normals.rs): the
// interpolated vertex normal N — with a normal map, the tangent-space
// normal m = (2·rgb − 1) × (scale, scale, 1) in the frame (T, w N × T, N),
// T the interpolated tangent made orthogonal to N — turned to the side of
// ng (the geometric normal toward wo); ng itself for flat triangles, where
// the interpolation vanishes, or where wo lies below the shading
// hemisphere. The variant's `normals` is on; else shaders/normals_none.wgsl.

const HAS_NORMALS: bool = true;

// A triangle's vertex normals, read once for the shading normal and the
// terminator's lift: per triangle (n0, 1 = has normals | 0 = flat), (n1, -), (n2, -).
struct VertexNormals {
    n0: vec4f,
    n1: vec3f,
    n2: vec3f,
}
fn vertex_normals(tri: u32) -> VertexNormals {
    return VertexNormals(tri_n_at(3u * tri), tri_n_at(3u * tri + 1u).xyz, tri_n_at(3u * tri + 2u).xyz);
}

fn shading_normal(vn: VertexNormals, tri: u32, bary: vec2f, ng: vec3f, wo: vec3f, mi: u32) -> vec3f {
    var map = NONE;
    if (HAS_TEXTURES) { map = materials_at(mi).tex.w; }
    return mapped_normal(vn, tri, bary, ng, wo, mi, map, false);
}

// The shading normal with normal map `map` (NONE: the vertex normal) of
// material mi: its normalTexture's scale, or with `coat` its
// clearcoatNormalTexture's (shaders/clearcoat.wgsl).
fn mapped_normal(vn: VertexNormals, tri: u32, bary: vec2f, ng: vec3f, wo: vec3f, mi: u32, map: u32, coat: bool) -> vec3f {
    if (vn.n0.w == 0.0) { return ng; }
    let w = vec3f(1.0 - bary.x - bary.y, bary.x, bary.y);
    var ns = vn.n0.xyz * w.x + vn.n1 * w.y + vn.n2 * w.z;
    if (HAS_TEXTURES) {
        let t0 = tri_t_at(3u * tri);
        if (map != NONE && t0.w != 0.0) {
            let ln = length(ns);
            let nn = select(vec3f(0.0), ns / ln, ln > 0.0);
            var t = t0.xyz * w.x + tri_t_at(3u * tri + 1u).xyz * w.y + tri_t_at(3u * tri + 2u).xyz * w.z;
            t -= nn * dot(nn, t);
            let lt = length(t);
            if (lt > 0.0) {
                t /= lt;
                let b = cross(nn, t) * t0.w;
                var scale = materials_at(mi).emissive.w;
                if (coat) { scale = coat_normal_scale(mi); }
                let m = (texture_sample(map, surface_uv(tri, bary)).xyz * 2.0 - 1.0) * vec3f(scale, scale, 1.0);
                ns = t * m.x + b * m.y + nn * m.z;
            }
        }
    }
    let len = length(ns);
    if (!(len > 1e-12)) { return ng; }
    ns = select(ns, -ns, dot(ns, ng) < 0.0) / len;
    return select(ns, ng, dot(ns, wo) <= 0.0);
}

// Hanika's shadow-terminator offset (twin of `terminator_lift` in
// src/util/normals.rs): the point at bary of triangle g projected up onto
// each vertex's tangent plane where it lies below it, the projections
// interpolated, Σ wᵢ max(0, (pᵢ − x)·nᵢ) nᵢ with the normals turned to ng's
// side; pᵢ − x from the edges. Zero on flat triangles.
fn terminator_lift(vn: VertexNormals, g: Tri, bary: vec2f, ng: vec3f) -> vec3f {
    if (vn.n0.w == 0.0) { return vec3f(0.0); }
    let u = bary.x;
    let v = bary.y;
    let w = vec3f(1.0 - u - v, u, v);
    let side = select(1.0, -1.0, dot(vn.n0.xyz * w.x + vn.n1 * w.y + vn.n2 * w.z, ng) < 0.0);
    let h0 = max(side * dot(-(g.e1 * u + g.e2 * v), vn.n0.xyz), 0.0);
    let h1 = max(side * dot(g.e1 * (1.0 - u) - g.e2 * v, vn.n1), 0.0);
    let h2 = max(side * dot(g.e2 * (1.0 - v) - g.e1 * u, vn.n2), 0.0);
    return (vn.n0.xyz * (w.x * h0) + vn.n1 * (w.y * h1) + vn.n2 * (w.z * h2)) * side;
}

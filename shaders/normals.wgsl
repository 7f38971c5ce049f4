// Shading normals (twin of `shading_normal` in src/util/normals.rs): the
// interpolated vertex normal N — with a normal map, the tangent-space
// normal m = (2·rgb − 1) × (scale, scale, 1) in the frame (T, w N × T, N),
// T the interpolated tangent made orthogonal to N — turned to the side of
// ng (the geometric normal toward wo); ng itself for flat triangles, where
// the interpolation vanishes, or where wo lies below the shading
// hemisphere. The variant's `normals` is on; else shaders/normals_none.wgsl.

const HAS_NORMALS: bool = true;

fn shading_normal(tri: u32, bary: vec2f, ng: vec3f, wo: vec3f, mi: u32) -> vec3f {
    // Per triangle (n0, 1 = has normals | 0 = flat), (n1, -), (n2, -).
    let n0 = tri_n_at(3u * tri);
    if (n0.w == 0.0) { return ng; }
    let w = vec3f(1.0 - bary.x - bary.y, bary.x, bary.y);
    var ns = n0.xyz * w.x + tri_n_at(3u * tri + 1u).xyz * w.y + tri_n_at(3u * tri + 2u).xyz * w.z;
    if (HAS_TEXTURES) {
        let map = materials_at(mi).tex.w;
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
                let scale = materials_at(mi).emissive.w;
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

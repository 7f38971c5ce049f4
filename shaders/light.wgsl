// Light sampling ∝ power with the alias table, uniform point on the triangle;
// twin of src/mis/light.rs.  p_light(ω) = pmf / A · d² / |cos θ_l|.

struct LightPoint {
    tri: u32,
    bary: vec2f,
    y: vec3f,
}

fn light_sample(u0: f32, u1: f32, u2: f32) -> LightPoint {
    let n = params.n_emitters;
    let x = u0 * f32(n);
    let i = min(u32(x), n - 1u);
    let f = x - f32(i);
    let e = emitters[i];
    var k = i;
    if (f >= e.x) { k = bitcast<u32>(e.y); }
    let tri = bitcast<u32>(emitters[k].z);
    let su = sqrt(u1);
    let bary = vec2f(su * (1.0 - u2), su * u2);
    let y = tri_p0(tri) + tri_e1(tri) * bary.x + tri_e2(tri) * bary.y;
    return LightPoint(tri, bary, y);
}

fn light_pdf(tri: u32, x: vec3f, y: vec3f) -> f32 {
    let pmf = tri_light_pmf(tri);
    if (pmf <= 0.0) { return 0.0; }
    let c = cross(tri_e1(tri), tri_e2(tri));
    let len = length(c);
    let area = 0.5 * len;
    let d = y - x;
    let d2 = dot(d, d);
    let cos_l = abs(dot(c, d)) / (len * sqrt(d2));
    if (cos_l <= 0.0) { return 0.0; }
    return pmf / area * d2 / cos_l;
}

// Light sampling: an emitter from a selection distribution (power, uniform,
// trained cell, NoMax cell), a triangle in it ∝ area × radiance, a uniform
// point on it. Twin of src/mis/light.rs:
//   p(ω) = P_sel(e | x) · P(t | e) / A · d² / |cos θ_l|.

struct LightPoint {
    tri: u32,
    bary: vec2f,
    y: vec3f,
}

fn grid_cell(x: vec3f) -> u32 {
    let c = floor((x - params.grid_min) * params.grid_inv_cell);
    let d = params.grid_dims.xyz;
    let i = min(vec3u(max(c, vec3f(0.0))), d - vec3u(1u));
    return i.x + d.x * (i.y + d.y * i.z);
}

// Index of the distribution technique `sel` uses at x.
fn light_dist(sel: u32, x: vec3f) -> u32 {
    if (sel <= SEL_UNIFORM) { return sel; }
    let cell = grid_cell(x);
    if (sel == SEL_TRAINED) { return 2u + cell; }
    return 2u + params.grid_cells + cell;
}

// tri == NONE when the distribution is empty (the sample fails).
fn light_sample(sel: u32, x: vec3f, u: vec4f) -> LightPoint {
    let n = params.n_emitters;
    let base = light_dist(sel, x) * n;
    let xs = u.x * f32(n);
    let i = min(u32(xs), n - 1u);
    let s = selection[base + i];
    var e = i;
    if (xs - f32(i) >= s.x) { e = bitcast<u32>(s.y); }
    if (selection[base + e].z <= 0.0) { return LightPoint(NONE, vec2f(0.0), vec3f(0.0)); }
    let h = emitters[e];
    let first = bitcast<u32>(h.x);
    let count = bitcast<u32>(h.y);
    let xt = u.y * f32(count);
    let j = min(u32(xt), count - 1u);
    let t = emitters[first + j];
    var k = j;
    if (xt - f32(j) >= t.x) { k = bitcast<u32>(t.y); }
    let tri = bitcast<u32>(emitters[first + k].z);
    let su = sqrt(u.z);
    let bary = vec2f(su * (1.0 - u.w), su * u.w);
    let y = tri_p0(tri) + tri_e1(tri) * bary.x + tri_e2(tri) * bary.y;
    return LightPoint(tri, bary, y);
}

fn light_pdf(sel: u32, tri: u32, x: vec3f, y: vec3f) -> f32 {
    let e = tri_emitter(tri);
    if (e == NONE) { return 0.0; }
    let pmf = selection[light_dist(sel, x) * params.n_emitters + e].z * tri_pmf_in_emitter(tri);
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

// The trained cut of the light BVH (`light-bvh-trained`): a node of the cut
// by the shading point's grid cell's distribution (alias method), then a
// triangle below it by the light BVH's descent (shaders/light_bvh.wgsl).
// Twin of src/mis/light_bvh_trained.rs. It reads `light_tree`'s header:
// (leaf table base, nodes, cut base, cut nodes K), (grid min, cells), (grid
// cells per unit, tables base), (grid dims, 0); at the cut base the cut's
// nodes ascending, 4 to a vec4u; at the tables base per cell K entries
// (q, alias, pmf, 0).

const HAS_LIGHT_BVH_TRAINED: bool = true;

// The cut's grid cell of x (the arithmetic of `Grid::cell`).
fn light_cut_cell(x: vec3f) -> u32 {
    let lo = bitcast<vec3f>(light_tree_at(1u).xyz);
    let inv = bitcast<vec3f>(light_tree_at(2u).xyz);
    let d = light_tree_at(3u).xyz;
    let c = floor((x - lo) * inv);
    let i = min(vec3u(max(c, vec3f(0.0))), d - vec3u(1u));
    return i.x + d.x * (i.y + d.y * i.z);
}

fn light_cut_node(h: vec4u, k: u32) -> u32 { return light_tree_at(h.z + k / 4u)[k % 4u]; }

// A triangle from u (cut node, descent) at (x, n); NONE when the cell gives
// the node no probability or nothing below it has importance.
fn light_bvh_trained_sample(sel: u32, x: vec3f, n: vec3f, u: vec2f) -> u32 {
    let h = light_tree_at(0u);
    let k_count = h.w;
    if (k_count == 0u) { return NONE; }
    let base = light_tree_at(2u).w + light_cut_cell(x) * k_count;
    let xs = u.x * f32(k_count);
    let i = min(u32(xs), k_count - 1u);
    let s = light_tree_at(base + i);
    var k = i;
    if (xs - f32(i) >= bitcast<f32>(s.x)) { k = s.y; }
    if (bitcast<f32>(light_tree_at(base + k).z) <= 0.0) { return NONE; }
    return light_bvh_sample_below(light_cut_node(h, k), x, n, u.y);
}

// P(t | x, n): the probability light_bvh_trained_sample picks triangle t.
fn light_bvh_trained_pmf(sel: u32, t: u32, g: Tri, x: vec3f, n: vec3f) -> f32 {
    let h = light_tree_at(0u);
    let k_count = h.w;
    let leaf = light_bvh_leaf(t);
    if (k_count == 0u || leaf == NONE) { return 0.0; }
    // The last cut node at or before the leaf (binary search).
    var lo = 0u;
    var hi = k_count;
    while (hi - lo > 1u) {
        let mid = (lo + hi) / 2u;
        if (light_cut_node(h, mid) <= leaf) { lo = mid; } else { hi = mid; }
    }
    let p = bitcast<f32>(light_tree_at(light_tree_at(2u).w + light_cut_cell(x) * k_count + lo).z);
    if (p <= 0.0) { return 0.0; }
    return p * light_bvh_pmf_below(light_cut_node(h, lo), leaf, x, n, t);
}

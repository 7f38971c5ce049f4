// The light BVH selection (`light-bvh`): an emitter triangle by a stochastic
// descent of a BVH over the emitter triangles, each child chosen ∝ its
// importance at the shading point (x, n). Twin of src/mis/light_bvh.rs.
// `light_tree` (binding 22, `light_tree` in src/gpu/scene_arrays.rs): a
// header of LIGHT_TREE_HEADER vec4u (the first: leaf table base, nodes; the
// rest: the trained cut's, shaders/light_bvh_trained.wgsl), then 3 × vec4u
// per depth-first node: (min, φ), (max, right child | leaf: its first
// triangle), (axis (octahedral, 2 × 16 bits), leaf: its second triangle
// (NONE: one) and P(first | leaf), bits: cos θ_o in 15 bits, cos θ_e in the
// next 15, two-sided, leaf); then per scene triangle its leaf node (NONE:
// not an emitter), 4 to a vec4u.

const HAS_LIGHT_BVH: bool = true;

struct LightNode {
    lo: vec3f,
    phi: f32,
    hi: vec3f,
    child: u32,
    axis: vec3f,
    second: u32,
    split: f32,
    bits: u32,
}

fn sign_or_one(c: f32) -> f32 { return select(-1.0, 1.0, c >= 0.0); }

// The unit vector of 2 × 16 bits (octahedral; twin of oct_decode in src/mis/light_bvh.rs).
fn oct_decode(w: u32) -> vec3f {
    var x = f32(w & 0xffffu) / 65535.0 * 2.0 - 1.0;
    var y = f32(w >> 16u) / 65535.0 * 2.0 - 1.0;
    let z = 1.0 - abs(x) - abs(y);
    if (z < 0.0) {
        let x0 = x;
        x = (1.0 - abs(y)) * sign_or_one(x0);
        y = (1.0 - abs(x0)) * sign_or_one(y);
    }
    return normalize(vec3f(x, y, z));
}

fn light_node(i: u32) -> LightNode {
    let a = light_tree_at(LIGHT_TREE_HEADER + 3u * i);
    let b = light_tree_at(LIGHT_TREE_HEADER + 1u + 3u * i);
    let c = light_tree_at(LIGHT_TREE_HEADER + 2u + 3u * i);
    return LightNode(bitcast<vec3f>(a.xyz), bitcast<f32>(a.w), bitcast<vec3f>(b.xyz), b.w, oct_decode(c.x), c.y, bitcast<f32>(c.z), c.w);
}

fn light_node_leaf(nd: LightNode) -> bool { return (nd.bits >> 31u) != 0u; }

fn dequantise_cos(q: u32) -> f32 { return f32(q) / 32767.0 * 2.0 - 1.0; }

// cos(θ_a − θ_b), 1 when θ_a < θ_b; and its sine, 0 then.
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    return select(cos_a * cos_b + sin_a * sin_b, 1.0, cos_a > cos_b);
}
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    return select(sin_a * cos_b - cos_a * sin_b, 0.0, cos_a > cos_b);
}

// The node's importance at x with normal n (zero: none), as `importance` of
// src/mis/light_bvh.rs.
fn light_importance(nd: LightNode, x: vec3f, n: vec3f) -> f32 {
    let cos_o = dequantise_cos(nd.bits & 0x7fffu);
    let cos_e = dequantise_cos((nd.bits >> 15u) & 0x7fffu);
    let pc = 0.5 * (nd.lo + nd.hi);
    let hd = nd.hi - nd.lo;
    let r2 = 0.25 * dot(hd, hd);
    let dc = x - pc;
    let dc2 = dot(dc, dc);
    let d2 = max(dc2, r2);
    let wi = select(nd.axis, dc / sqrt(dc2), dc2 > 0.0);
    var cos_w = dot(nd.axis, wi);
    if (((nd.bits >> 30u) & 1u) != 0u) { cos_w = abs(cos_w); }
    let sin_w = sqrt(max(1.0 - cos_w * cos_w, 0.0));
    let cos_b = select(sqrt(max(1.0 - r2 / dc2, 0.0)), -1.0, dc2 < r2);
    let sin_b = sqrt(max(1.0 - cos_b * cos_b, 0.0));
    let sin_o = sqrt(max(1.0 - cos_o * cos_o, 0.0));
    let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, cos_o);
    let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, cos_o);
    let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
    if (cos_p <= cos_e) { return 0.0; }
    var imp = nd.phi * cos_p / d2;
    if (any(n != vec3f(0.0))) {
        let cos_i = -dot(wi, n);
        let sin_i = sqrt(max(1.0 - cos_i * cos_i, 0.0));
        imp *= max(cos_sub_clamped(sin_i, cos_i, sin_b, cos_b), 0.0);
    }
    return max(imp, 0.0);
}

// A triangle from u.x at (x, n): NONE when nothing has importance.
fn light_bvh_sample(sel: u32, x: vec3f, n: vec3f, u: vec2f) -> u32 {
    if (light_tree_at(0u).y == 0u) { return NONE; }
    return light_bvh_sample_below(0u, x, n, u.x);
}

// As light_bvh_sample, descending from node `start` (a leaf start needs importance).
fn light_bvh_sample_below(start: u32, x: vec3f, n: vec3f, u0: f32) -> u32 {
    var u = u0;
    var i = start;
    loop {
        let nd = light_node(i);
        if (light_node_leaf(nd)) {
            if (!(i != start || light_importance(nd, x, n) > 0.0)) { return NONE; }
            if (nd.second == NONE || u < nd.split) { return nd.child; }
            return nd.second;
        }
        let il = light_importance(light_node(i + 1u), x, n);
        let ir = light_importance(light_node(nd.child), x, n);
        if (il + ir <= 0.0) { return NONE; }
        let pl = il / (il + ir);
        if (u < pl) {
            u = min(u / pl, 0.99999994);
            i += 1u;
        } else {
            u = min((u - pl) / (1.0 - pl), 0.99999994);
            i = nd.child;
        }
    }
    return NONE;
}

// The leaf node of scene triangle t (NONE: no emitter).
fn light_bvh_leaf(t: u32) -> u32 {
    let h = light_tree_at(0u);
    if (h.y == 0u) { return NONE; }
    return light_tree_at(h.x + t / 4u)[t % 4u];
}

// P(t | x, n): the probability light_bvh_sample picks triangle t.
fn light_bvh_pmf(sel: u32, t: u32, g: Tri, x: vec3f, n: vec3f) -> f32 {
    let leaf = light_bvh_leaf(t);
    if (leaf == NONE) { return 0.0; }
    return light_bvh_pmf_below(0u, leaf, x, n, t);
}

// P(t | start, x, n): the probability light_bvh_sample_below(start) picks
// triangle t of leaf `leaf` (under start).
fn light_bvh_pmf_below(start: u32, leaf: u32, x: vec3f, n: vec3f, t: u32) -> f32 {
    var i = start;
    var pmf = 1.0;
    loop {
        let nd = light_node(i);
        if (light_node_leaf(nd)) {
            if (!(i != start || light_importance(nd, x, n) > 0.0)) { return 0.0; }
            if (nd.second == NONE) { return pmf; }
            return pmf * select(1.0 - nd.split, nd.split, t == nd.child);
        }
        let il = light_importance(light_node(i + 1u), x, n);
        let ir = light_importance(light_node(nd.child), x, n);
        let right = leaf >= nd.child;
        let chosen = select(il, ir, right);
        if (chosen <= 0.0) { return 0.0; }
        pmf *= chosen / (il + ir);
        i = select(i + 1u, nd.child, right);
    }
    return 0.0;
}

// Stack traversal of the depth-first BVH (src/bvh.rs): ordered closest hit for
// camera and BSDF rays, any-hit early exit for shadow rays.

// STACK_SIZE (the generated prelude) is the CPU traversal's: bvh::MAX_DEPTH + 2.

struct Hit {
    t: f32,
    tri: u32,
    bary: vec2f,
}

// Möller–Trumbore, two-sided; returns (t, u, v) or t < 0 for a miss.
// Branch-free: software rasterisers run both sides of a branch anyway, and
// each early return costs mask bookkeeping.
fn intersect_triangle(t: u32, o: vec3f, d: vec3f, tmax: f32) -> vec3f {
    let p0 = tri_p0(t);
    let e1 = tri_e1(t);
    let e2 = tri_e2(t);
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    let inv_det = 1.0 / det;
    let tv = o - p0;
    let u = dot(tv, pv) * inv_det;
    let qv = cross(tv, e1);
    let v = dot(d, qv) * inv_det;
    let tt = dot(e2, qv) * inv_det;
    let ok = (det != 0.0) & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (tt > 0.0) & (tt < tmax);
    return select(vec3f(-1.0), vec3f(tt, u, v), ok);
}

// Minimum and maximum without NaN handling (a compare and a blend on
// software rasterisers, not three instructions): slab operands are never NaN,
// as `trace` keeps 1/d finite.
fn min_f(a: f32, b: f32) -> f32 { return select(b, a, a < b); }
fn max_f(a: f32, b: f32) -> f32 { return select(b, a, a > b); }

// Entry distance into the box [lo, hi], or a huge value when missed.
fn slab(lo: vec3f, hi: vec3f, o: vec3f, inv: vec3f, tmax: f32) -> f32 {
    let t_lo = (lo - o) * inv;
    let t_hi = (hi - o) * inv;
    let t0 = max_f(max_f(min_f(t_lo.x, t_hi.x), min_f(t_lo.y, t_hi.y)), max_f(min_f(t_lo.z, t_hi.z), 0.0));
    let t1 = min_f(min_f(max_f(t_lo.x, t_hi.x), max_f(t_lo.y, t_hi.y)), min_f(max_f(t_lo.z, t_hi.z), tmax));
    return select(3.0e38, t0, t0 <= t1);
}

// Plane bytes k, k+1, k+2 of a node's 12 (little-endian in b.yzw) as floats.
fn plane_bytes(w: vec3u, k: u32) -> vec3f {
    var q: vec3u;
    for (var c = 0u; c < 3u; c++) {
        let i = k + c;
        q[c] = (w[i / 4u] >> (8u * (i % 4u))) & 255u;
    }
    return vec3f(q);
}

// The traversal stack. Module scope, not a local of `trace`: WGSL
// zero-initialises a function's variables at every call, which software
// rasterisers do lane by lane under the mask (50 words × 8 lanes × 3 traces
// per camera sample was 12 % of all instructions on lavapipe); a private
// variable is initialised once per invocation, and the traversal writes
// every entry before it reads it.
var<private> trace_stack: array<u32, STACK_SIZE>;

// A leaf reached by `descend`: its node (NONE: nothing left to visit), first
// triangle and triangle count.
struct Leaf {
    node: u32,
    first: u32,
    count: u32,
}

// From `node` down to a leaf, pushing the farther of two hit children and
// popping when both are missed (NONE once the stack is empty). Every loop here
// tests its exit at the bottom: software rasterisers run a loop until every
// lane has left it, so an exit at the top runs the whole body once more under
// an empty mask (one wasted slab step per descent on lavapipe).
fn descend(start: u32, o: vec3f, inv: vec3f, tmax: f32, sp: ptr<function, u32>) -> Leaf {
    var node = start;
    var first = nodes[node].a.x;
    var e = nodes[node].b.x;
    if ((e >> 24u) == 0u) {
        loop {
            // The children's boxes: planes org + q · s (exactly as
            // src/gpu/compact_bvh.rs rounds them, outward). Word by word, not
            // the whole node: storage loads cost per word and lane on software
            // rasterisers (8 words here, 14 with f32 boxes).
            let org = bitcast<vec3f>(nodes[node].a.yzw);
            let s = bitcast<vec3f>((vec3u(e, e >> 8u, e >> 16u) & vec3u(255u)) << vec3u(23u));
            let w = nodes[node].b.yzw;
            let l = node + 1u;
            let r = first;
            let tl = slab(org + plane_bytes(w, 0u) * s, org + plane_bytes(w, 3u) * s, o, inv, tmax);
            let tr = slab(org + plane_bytes(w, 6u) * s, org + plane_bytes(w, 9u) * s, o, inv, tmax);
            let hl = tl < 3.0e38;
            let hr = tr < 3.0e38;
            let swap = tr < tl;
            if (hl & hr & (*sp < STACK_SIZE)) {
                trace_stack[*sp] = select(r, l, swap);
                *sp += 1u;
            }
            if (hl | hr) {
                node = select(l, r, hr & (swap | !hl));
            } else if (*sp == 0u) {
                node = NONE;
            } else {
                *sp -= 1u;
                node = trace_stack[*sp];
            }
            let n = select(node, 0u, node == NONE);
            first = nodes[n].a.x;
            e = nodes[n].b.x;
            if (node == NONE || (e >> 24u) > 0u) { break; }
        }
    }
    return Leaf(node, first, e >> 24u);
}

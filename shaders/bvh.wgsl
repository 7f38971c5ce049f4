// Stack traversal of the 4-wide BVH (src/gpu/compact_bvh.rs): ordered closest
// hit for camera and BSDF rays, any-hit early exit for shadow rays.

// STACK_SIZE (the generated prelude) holds 3 entries per level.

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

// Plane bytes k, k+1, k+2 of a node's 24 (little-endian in w) as floats.
fn plane_bytes(w: array<u32, 6>, k: u32) -> vec3f {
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

// Child k's entry distance (3e38: missed, or no child k).
fn child_t(w: array<u32, 6>, k: u32, n: u32, org: vec3f, s: vec3f, o: vec3f, inv: vec3f, tmax: f32) -> f32 {
    let t = slab(org + plane_bytes(w, 6u * k) * s, org + plane_bytes(w, 6u * k + 3u) * s, o, inv, tmax);
    return select(3.0e38, t, k < n);
}

// Sorts two (distance, entry) pairs: the nearer first.
fn order(t: ptr<function, vec4f>, id: ptr<function, vec4u>, i: u32, j: u32) {
    let ti = (*t)[i];
    let tj = (*t)[j];
    let ii = (*id)[i];
    let ij = (*id)[j];
    let sw = tj < ti;
    (*t)[i] = select(ti, tj, sw);
    (*t)[j] = select(tj, ti, sw);
    (*id)[i] = select(ii, ij, sw);
    (*id)[j] = select(ij, ii, sw);
}

// From `node` down to a leaf: at each interior node the hit children are
// sorted near to far, the nearest is visited next and the others pushed
// (the farthest first); when none is hit the stack is popped (NONE once it
// is empty). Every loop here tests its exit at the bottom: software
// rasterisers run a loop until every lane has left it, so an exit at the top
// runs the whole body once more under an empty mask (one wasted step per
// descent on lavapipe).
fn descend(start: u32, o: vec3f, inv: vec3f, tmax: f32, sp: ptr<function, u32>) -> Leaf {
    var node = start;
    // The whole entry in one read: on software rasterisers each read
    // statement costs per lane (its mask test, the buffer's base and size)
    // on top of its words, so one read of a.xyzw beats a.x, then a.yzw.
    var nd = nodes_at(node);
    if ((nd.b.x >> 24u) == 0u) {
        loop {
            let na = nd.a;
            let nb = nd.b;
            let nc = nd.c;
            // The children's boxes: planes org + q · s (exactly as
            // src/gpu/compact_bvh.rs rounds them, outward).
            let e = nb.x;
            let org = bitcast<vec3f>(na.yzw);
            let s = bitcast<vec3f>((vec3u(e, e >> 8u, e >> 16u) & vec3u(255u)) << vec3u(23u));
            let w = array<u32, 6>(nb.y, nb.z, nb.w, nc.x, nc.y, nc.z);
            let n = nc.w;
            var t = vec4f(child_t(w, 0u, n, org, s, o, inv, tmax), child_t(w, 1u, n, org, s, o, inv, tmax),
                          child_t(w, 2u, n, org, s, o, inv, tmax), child_t(w, 3u, n, org, s, o, inv, tmax));
            var id = vec4u(na.x) + vec4u(0u, 1u, 2u, 3u);
            // A sorting network of 4.
            order(&t, &id, 0u, 1u);
            order(&t, &id, 2u, 3u);
            order(&t, &id, 0u, 2u);
            order(&t, &id, 1u, 3u);
            order(&t, &id, 1u, 2u);
            let room = STACK_SIZE - 3u;
            if ((t.w < 3.0e38) & (*sp < room)) { trace_stack[*sp] = id.w; *sp += 1u; }
            if ((t.z < 3.0e38) & (*sp < room)) { trace_stack[*sp] = id.z; *sp += 1u; }
            if ((t.y < 3.0e38) & (*sp < room)) { trace_stack[*sp] = id.y; *sp += 1u; }
            if (t.x < 3.0e38) {
                node = id.x;
            } else if (*sp == 0u) {
                node = NONE;
            } else {
                *sp -= 1u;
                node = trace_stack[*sp];
            }
            let m = select(node, 0u, node == NONE);
            nd = nodes_at(m);
            if (node == NONE || (nd.b.x >> 24u) > 0u) { break; }
        }
    }
    return Leaf(node, nd.a.x, nd.b.x >> 24u);
}

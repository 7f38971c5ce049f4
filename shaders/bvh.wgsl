// Stack traversal of the depth-first BVH (src/bvh.rs): ordered closest hit for
// camera and BSDF rays, any-hit early exit for shadow rays.

const STACK_SIZE: u32 = 50u;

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

// Entry distance into the node's box, or a huge value when missed.
fn slab(n: u32, o: vec3f, inv: vec3f, tmax: f32) -> f32 {
    let lo = (nodes[n].min - o) * inv;
    let hi = (nodes[n].max - o) * inv;
    let t0 = max(max(min(lo.x, hi.x), min(lo.y, hi.y)), max(min(lo.z, hi.z), 0.0));
    let t1 = min(min(max(lo.x, hi.x), max(lo.y, hi.y)), min(max(lo.z, hi.z), tmax));
    return select(3.0e38, t0, t0 <= t1);
}

// Closest hit (any == false) or any hit (any == true) in (0, tmax).
// "While-while" (Aila & Laine 2009): descend interior nodes until every lane
// stands at a leaf or is done, then test the leaves' triangles. Software
// rasterisers run every branch under a mask and every loop body at least once,
// so mixing leaf and interior work in one loop pays a triangle test per
// interior node.
fn trace(o: vec3f, d: vec3f, tmax: f32, any: bool) -> Hit {
    var hit = Hit(tmax, NONE, vec2f(0.0));
    let inv = 1.0 / d;
    var stack: array<u32, STACK_SIZE>;
    var sp = 0u;
    var node = 0u;
    loop {
        // Descend to a leaf (node = NONE: nothing left to visit).
        var count = 0u;
        var first = 0u;
        loop {
            // Two words of the node, not its 32 bytes (storage loads cost per
            // word and lane on software rasterisers).
            count = nodes[node].count;
            first = nodes[node].left_first;
            if (count > 0u) { break; }
            let l = node + 1u;
            let r = first;
            let tl = slab(l, o, inv, hit.t);
            let tr = slab(r, o, inv, hit.t);
            let hl = tl < 3.0e38;
            let hr = tr < 3.0e38;
            let swap = tr < tl;
            if (hl & hr & (sp < STACK_SIZE)) {
                stack[sp] = select(r, l, swap);
                sp++;
            }
            if (hl | hr) {
                node = select(l, r, hr & (swap | !hl));
            } else {
                if (sp == 0u) { node = NONE; break; }
                sp--;
                node = stack[sp];
            }
        }
        if (node == NONE) { break; }
        for (var i = first; i < first + count; i++) {
            let r = intersect_triangle(i, o, d, hit.t);
            if (r.x > 0.0) { hit = Hit(r.x, i, r.yz); }
        }
        if ((any && hit.tri != NONE) || sp == 0u) { break; }
        sp--;
        node = stack[sp];
    }
    return hit;
}

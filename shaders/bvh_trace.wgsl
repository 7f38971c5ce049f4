// `trace` through the BVH of bvh.wgsl (kernels with baked geometry compose
// their own `trace` instead: src/gpu/baked.rs); twin of the CPU traversal
// in src/bvh.rs.

// Closest hit (any == false) or any hit (any == true) in (0, tmax).
// "While-while" (Aila & Laine 2009): descend interior nodes until every lane
// stands at a leaf or is done, then test the leaves' triangles. Software
// rasterisers run every branch under a mask and every loop body at least once,
// so mixing leaf and interior work in one loop pays a triangle test per
// interior node.
// Rays leaving a surface skip the triangle they leave (`skip`; NONE: none),
// so their origins need no offset for the intersection test's error;
// shadow rays also the triangle they end on (`skip2`).
const TRACE_SKIPS_SOURCE: bool = true;
fn trace(o: vec3f, d: vec3f, tmax: f32, any: bool) -> Hit { return trace_skipping(o, d, tmax, any, NONE, NONE); }
fn trace_skipping(o: vec3f, d: vec3f, tmax: f32, any: bool, skip: u32, skip2: u32) -> Hit {
    // Overlapping emitters: the closest hit with coincident surfaces decided
    // by the lower index (`trace_ties`). The constant alone in the outer
    // condition: naga lowers `&&` with a run-time side to a branch, which
    // gpu::specialize could not cut in other scenes' kernels.
    if (HAS_COINCIDENT) {
        if (params.grid_dims.w != 0u && !any) { return trace_ties(o, d, tmax, skip, skip2); }
    }
    var hit = Hit(tmax, NONE, vec2f(0.0));
    // 1/d finite (a zero component becomes 1e-30): no 0 · ∞ = NaN in `slab`.
    let inv = 1.0 / select(d, vec3f(1e-30), abs(d) < vec3f(1e-30));
    var sp = 0u;
    var leaf = descend(0u, o, inv, hit.t, &sp);
    loop {
        if (leaf.node != NONE) {
            var i = leaf.first;
            loop {
                let r = intersect_triangle(i, o, d, hit.t);
                if (r.x > 0.0 && i != skip && i != skip2 && (!HAS_ALPHA || alpha_passes(i, r.yz))) { hit = Hit(r.x, i, r.yz); }
                i++;
                if (i >= leaf.first + leaf.count) { break; }
            }
            if ((any && hit.tri != NONE) || sp == 0u) {
                leaf.node = NONE;
            } else {
                sp--;
                leaf = descend(trace_stack[sp], o, inv, hit.t, &sp);
            }
        }
        if (leaf.node == NONE) { break; }
    }
    return hit;
}

// The closest hit in (0, tmax) where hits within TIE × t of the nearest are
// one surface seen twice (coincident or coplanar overlapping emitters): the
// lower triangle index wins (twin of Bvh::intersect_ties), so BSDF rays and
// light samples agree on which one is seen.
fn trace_ties(o: vec3f, d: vec3f, tmax: f32, skip: u32, skip2: u32) -> Hit {
    var hit = Hit(tmax, NONE, vec2f(0.0));
    let inv = 1.0 / select(d, vec3f(1e-30), abs(d) < vec3f(1e-30));
    var t_near = tmax;
    var sp = 0u;
    var leaf = descend(0u, o, inv, t_near * (1.0 + TIE), &sp);
    loop {
        if (leaf.node != NONE) {
            var i = leaf.first;
            loop {
                let r = intersect_triangle(i, o, d, t_near * (1.0 + TIE));
                if (r.x > 0.0 && i != skip && i != skip2 && (!HAS_ALPHA || alpha_passes(i, r.yz))) {
                    let wins = select(r.x < tmax, r.x < hit.t * (1.0 - TIE) || i < hit.tri, hit.tri != NONE);
                    if (wins) {
                        hit = Hit(r.x, i, r.yz);
                        t_near = min(t_near, r.x);
                    }
                }
                i++;
                if (i >= leaf.first + leaf.count) { break; }
            }
            if (sp == 0u) {
                leaf.node = NONE;
            } else {
                sp--;
                leaf = descend(trace_stack[sp], o, inv, t_near * (1.0 + TIE), &sp);
            }
        }
        if (leaf.node == NONE) { break; }
    }
    return hit;
}

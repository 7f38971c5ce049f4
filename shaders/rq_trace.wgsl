// `trace` by a hardware (or driver) ray query against the scene's TLAS
// (src/gpu/ray_query.rs): one BLAS of the BVH-ordered world-space triangles,
// so a hit's primitive index is the scene's triangle index and its
// barycentrics those of p1 and p2, as with the BVH's Möller–Trumbore test.
// Two-sided; shadow rays end at the first hit. Opaque, except that with
// alpha cutouts (shaders/alpha.wgsl) the BLAS is not, and each candidate
// is confirmed where its surface exists.

// `tlas` is a generated binding (src/gpu/features.rs).

// The driver's test neither skips the triangle a ray leaves nor has a known
// error: rays leaving a surface start off it by the conservative offset
// (util::geometry::RAY_OFFSET_REL) instead.
const TRACE_SKIPS_SOURCE: bool = false;
fn trace_skipping(o: vec3f, d: vec3f, tmax: f32, any: bool, skip: u32, skip2: u32) -> Hit { return trace(o, d, tmax, any); }
fn trace(o: vec3f, d: vec3f, tmax: f32, any: bool) -> Hit {
    var rq: ray_query;
    let flags = select(RAY_FLAG_FORCE_OPAQUE, 0u, HAS_ALPHA) | select(0u, RAY_FLAG_TERMINATE_ON_FIRST_HIT, any);
    rayQueryInitialize(&rq, tlas, RayDesc(flags, 0xFFu, 0.0, tmax, o, d));
    while (rayQueryProceed(&rq)) {
        if (HAS_ALPHA) {
            let c = rayQueryGetCandidateIntersection(&rq);
            if (alpha_passes(c.primitive_index, c.barycentrics)) { rayQueryConfirmIntersection(&rq); }
        }
    }
    let c = rayQueryGetCommittedIntersection(&rq);
    if (c.kind == RAY_QUERY_INTERSECTION_TRIANGLE) {
        return Hit(c.t, c.primitive_index, c.barycentrics);
    }
    return Hit(tmax, NONE, vec2f(0.0));
}

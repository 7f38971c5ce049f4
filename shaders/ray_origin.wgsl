// Rays that share an origin (a camera sample's technique samples) share what
// a trace computes from the origin alone. With the BVH that is the origin
// itself; baked geometry (src/gpu/baked.rs) keeps each triangle's terms in it.
// `src`: the triangle the rays leave, which they never hit (a plane is
// crossed once; util::geometry::ray_offset), or NONE.
struct RayOrigin {
    o: vec3f,
    src: u32,
}
fn ray_origin(o: vec3f, src: u32) -> RayOrigin { return RayOrigin(o, src); }
fn trace_from(ro: RayOrigin, d: vec3f, tmax: f32, any: bool) -> Hit { return trace_skipping(ro.o, d, tmax, any, ro.src, NONE); }
// `trace_from` that also never hits triangle `dst` (a shadow ray's end).
fn trace_through(ro: RayOrigin, d: vec3f, tmax: f32, any: bool, dst: u32) -> Hit { return trace_skipping(ro.o, d, tmax, any, ro.src, dst); }

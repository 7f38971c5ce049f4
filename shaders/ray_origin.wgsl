// Rays that share an origin (a camera sample's technique samples) share what
// a trace computes from the origin alone. With the BVH that is the origin
// itself; baked geometry (src/gpu/baked.rs) keeps each triangle's terms in it.
struct RayOrigin {
    o: vec3f,
}
fn ray_origin(o: vec3f) -> RayOrigin { return RayOrigin(o); }
fn trace_from(ro: RayOrigin, d: vec3f, tmax: f32, any: bool) -> Hit { return trace(ro.o, d, tmax, any); }

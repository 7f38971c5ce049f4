// Ray–triangle test for geometry compiled into the kernel (src/gpu/baked.rs
// writes `fn trace` as one call per triangle, with literal matrices).
// The triangle's affine frame (Woop et al. 2004): rows m0, m1, m2 of
// [e1 e2 n]⁻¹ with their offsets in w map a point p to (u, v, w), where
// p = p0 + u e1 + v e2 + w n. The ray meets the plane w = 0 at t, and (u, v)
// are the same barycentrics as Möller–Trumbore's. With the matrix constant
// this is six dot products with literals, about a fifth fewer instructions
// than Möller–Trumbore's two cross products.
fn intersect_frame(m0: vec4f, m1: vec4f, m2: vec4f, o: vec3f, d: vec3f, tmax: f32) -> vec3f {
    let t = -(dot(m2.xyz, o) + m2.w) / dot(m2.xyz, d);
    let u = dot(m0.xyz, o) + m0.w + t * dot(m0.xyz, d);
    let v = dot(m1.xyz, o) + m1.w + t * dot(m1.xyz, d);
    // A ray parallel to the plane gives t = ±∞ or NaN: not in (0, tmax).
    let ok = (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > 0.0) & (t < tmax);
    return select(vec3f(-1.0), vec3f(t, u, v), ok);
}

// Punctual lights (twin of src/scene/punctual.rs and `Shading::punctual` in
// src/reference/punctual.rs): each light once per camera sample, with a shadow ray,
// added outside the MIS combination (no technique has density on a delta
// light). The variant's `punctual` is on; else shaders/punctual_none.wgsl.
// Layout (`records` in src/scene/punctual.rs): (count, -, -, -), then per light
// (position, directional 0/1), (direction of travel, range or 0),
// (intensity RGB, -), (cone scale, cone offset, -, -).

fn punctual_direct(sh: Shading) -> vec3f {
    var sum = vec3f(0.0);
    let count = u32(punctual_at(0).x);
    for (var i = 0u; i < count; i++) {
        let at = 1u + 4u * i;
        let pos = punctual_at(at);
        let axis = punctual_at(at + 1u);
        var e = punctual_at(at + 2u).xyz;
        let cone = punctual_at(at + 3u);
        var wi = -axis.xyz;
        var d = wi;
        var tmax = 3.0e38;
        if (pos.w == 0.0) {
            let to_light = pos.xyz - sh.x;
            let d2 = dot(to_light, to_light);
            let dist = sqrt(d2);
            wi = to_light / dist;
            var window = 1.0;
            if (axis.w > 0.0) {
                let r = dist / axis.w;
                window = clamp(1.0 - (r * r) * (r * r), 0.0, 1.0);
            }
            let c = clamp(dot(axis.xyz, -wi) * cone.x + cone.y, 0.0, 1.0);
            e *= select(0.0, window * c * c / d2, d2 > 0.0);
            d = pos.xyz - origin_toward(sh, wi).o;
            tmax = 1.0 - 1e-3;
        }
        var cos_i = dot(sh.n, wi);
        var refused = cos_i <= 0.0 || below_surface(sh, wi);
        if (HAS_TRANSMISSION) { if (rough_on()) { refused = !rough_admits(sh, wi); cos_i = abs(cos_i); } }
        if (refused || all(e == vec3f(0.0))) { continue; }
        let hit = trace_from(origin_toward(sh, wi), d, tmax, true);
        if (hit.tri == NONE) { sum += bsdf_eval(sh.bsdf, sh.n, sh.wo, wi) * e * cos_i; }
    }
    return sum;
}

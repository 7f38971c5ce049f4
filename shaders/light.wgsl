// Light sampling: an emitter from a selection distribution (power, uniform,
// trained cell, NoMax cell), a triangle in it ∝ area × radiance (or the
// triangle from the light BVH: shaders/light_bvh.wgsl), a uniform
// point on it (by area, or in its solid angle: Arvo 1995). Twin of
// src/mis/light.rs:  p(ω) = P_sel(e | x) · P(t | e) / A · d² / |cos θ_l|,
// or P_sel · P(t | e) / Ω with solid-angle sampling where Ω ∈ [MIN_SPHERICAL, MAX_SPHERICAL].
// `tech` is the technique tag: selection (tag − LIGHT_TAGS) mod SELECTIONS, solid angle from SOLID_ANGLE_TAGS on
// (MIN_SPHERICAL, MAX_SPHERICAL: the generated prelude).

fn light_selection(tech: u32) -> u32 { return (tech - LIGHT_TAGS) % SELECTIONS; }
fn light_spherical(tech: u32) -> bool { return HAS_SPHERICAL && tech >= SOLID_ANGLE_TAGS; }

// Solid angle of triangle `tri` seen from x (Van Oosterom & Strackee).
fn solid_angle(x: vec3f, g: Tri) -> f32 {
    let p0 = g.p0;
    let a = normalize(p0 - x);
    let b = normalize(p0 + g.e1 - x);
    let c = normalize(p0 + g.e2 - x);
    let num = abs(dot(a, cross(b, c)));
    let den = 1.0 + dot(a, b) + dot(b, c) + dot(c, a);
    return 2.0 * atan2(num, den);
}

fn uses_spherical(tech: u32, omega: f32) -> bool {
    return light_spherical(tech) && omega >= MIN_SPHERICAL && omega <= MAX_SPHERICAL;
}

fn gram_schmidt(v: vec3f, w: vec3f) -> vec3f {
    let g = v - w * dot(v, w);
    let l = length(g);
    return select(vec3f(0.0), g / l, l > 0.0);
}

// Uniform direction in the spherical triangle (a, b, c); vec3f(0) if degenerate.
fn sample_spherical_triangle(a: vec3f, b: vec3f, c: vec3f, u: vec2f) -> vec3f {
    let nab0 = cross(a, b);
    let nbc0 = cross(b, c);
    let nca0 = cross(c, a);
    if (dot(nab0, nab0) == 0.0 || dot(nbc0, nbc0) == 0.0 || dot(nca0, nca0) == 0.0) { return vec3f(0.0); }
    let nab = normalize(nab0);
    let nbc = normalize(nbc0);
    let nca = normalize(nca0);
    let alpha = acos(clamp(dot(nab, -nca), -1.0, 1.0));
    let beta = acos(clamp(dot(nbc, -nab), -1.0, 1.0));
    let gamma = acos(clamp(dot(nca, -nbc), -1.0, 1.0));
    let ap_pi = PI + u.x * (alpha + beta + gamma - PI);
    let sin_a = sin(alpha);
    let cos_a = cos(alpha);
    let sin_phi = sin(ap_pi) * cos_a - cos(ap_pi) * sin_a;
    let cos_phi = cos(ap_pi) * cos_a + sin(ap_pi) * sin_a;
    let k1 = cos_phi + cos_a;
    let k2 = sin_phi - sin_a * dot(a, b);
    let cos_bp = clamp((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_a) / ((k2 * sin_phi + k1 * cos_phi) * sin_a), -1.0, 1.0);
    let sin_bp = sqrt(max(1.0 - cos_bp * cos_bp, 0.0));
    let cp = a * cos_bp + gram_schmidt(c, a) * sin_bp;
    let cos_t = 1.0 - u.y * (1.0 - dot(cp, b));
    let sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    let w = b * cos_t + gram_schmidt(cp, b) * sin_t;
    let l = length(w);
    if (!(l > 0.0) || !(l < 3.0e38)) { return vec3f(0.0); }
    return w / l;
}

struct LightPoint {
    tri: u32,
    bary: vec2f,
    y: vec3f,
    // The triangle's records (`tri_at`), for the caller's emission and pdfs.
    g: Tri,
}

// A failed light sample.
fn no_light_point() -> LightPoint {
    return LightPoint(NONE, vec2f(0.0), vec3f(0.0), Tri(vec3f(0.0), vec3f(0.0), vec3f(0.0), NONE, 0.0, NONE));
}

// A triangle of emitter e by the emitter's alias table from u (the
// selections of shaders/light_select*.wgsl pick the emitter). The
// selection's module picks the triangle: `select_triangle` and
// `triangle_pmf`, generated from mis::Selection::TABLE (the prelude).
fn triangle_in_emitter(e: u32, u: f32) -> u32 {
    let h = emitter_entry(e);
    let first = bitcast<u32>(h.x);
    let count = bitcast<u32>(h.y);
    let xt = u * f32(count);
    let j = min(u32(xt), count - 1u);
    let t = emitter_entry(first + j);
    var k = j;
    if (xt - f32(j) >= t.x) { k = bitcast<u32>(t.y); }
    return emitter_triangle(first + k);
}

// tri == NONE when the distribution is empty (the sample fails).
fn light_sample(tech: u32, x: vec3f, n: vec3f, u: vec4f) -> LightPoint {
    let tri = select_triangle(light_selection(tech), x, n, u.xy);
    if (tri == NONE) { return no_light_point(); }
    let g = emitter_tri(tri);
    if (light_spherical(tech) && uses_spherical(tech, solid_angle(x, g))) {
        let p0 = g.p0;
        let e1 = g.e1;
        let e2 = g.e2;
        let w = sample_spherical_triangle(normalize(p0 - x), normalize(p0 + e1 - x), normalize(p0 + e2 - x), u.zw);
        let ng = cross(e1, e2);
        let denom = dot(w, ng);
        if (denom == 0.0) { return no_light_point(); }
        let y = x + w * (dot(p0 - x, ng) / denom);
        let d = y - p0;
        let n2 = dot(ng, ng);
        let b = clamp(vec2f(dot(cross(d, e2), ng), dot(cross(e1, d), ng)) / n2, vec2f(0.0), vec2f(1.0));
        return LightPoint(tri, b, y, g);
    }
    let su = sqrt(u.z);
    let bary = vec2f(su * (1.0 - u.w), su * u.w);
    let y = g.p0 + g.e1 * bary.x + g.e2 * bary.y;
    return LightPoint(tri, bary, y, g);
}

// The pdf of technique `tech` for the point y of triangle tri (records g),
// seen from x with normal n.
fn light_pdf(tech: u32, tri: u32, g: Tri, x: vec3f, n: vec3f, y: vec3f) -> f32 {
    if (tri == NONE) { return 0.0; }
    let pmf = triangle_pmf(light_selection(tech), tri, g, x, n);
    if (pmf <= 0.0) { return 0.0; }
    if (light_spherical(tech)) {
        let omega = solid_angle(x, g);
        if (uses_spherical(tech, omega)) { return pmf / omega; }
    }
    let c = cross(g.e1, g.e2);
    let len = length(c);
    let area = 0.5 * len;
    let d = y - x;
    let d2 = dot(d, d);
    let cos_l = abs(dot(c, d)) / (len * sqrt(d2));
    if (cos_l <= 0.0) { return 0.0; }
    return pmf / area * d2 / cos_l;
}

// Light sampling as a technique, the unit the generated `technique_*`
// switches call (twin of src/reference/light.rs): an emitter point, its
// shadow ray ending just short of it, through the sampled triangle; it
// lands there when nothing is in between, and light techniques have no
// density toward the environment.
fn light_technique_sample(sh: Shading, tag: u32, u: vec4f) -> Draw {
    var dr: Draw;
    dr.tmax = 3.0e38;
    dr.shadow = true;
    dr.dst = NONE;
    dr.failed = params.n_emitters == 0u;
    if (!dr.failed) {
        dr.lp = light_sample(tag, sh.x, light_normal(sh), u);
        dr.failed = dr.lp.tri == NONE;
        // The shadow ray never stops on the sampled triangle itself: its
        // end, rounded to f32, lies up to an ulp off that triangle's plane.
        dr.dst = dr.lp.tri;
    }
    if (!dr.failed) {
        dr.wi = normalize(dr.lp.y - sh.x);
        dr.d = dr.lp.y - sh.ro.o;
        dr.tmax = 1.0 - 1e-3;
        if (HAS_COINCIDENT) {
            // Just past the point, closest hit: the sample counts where the
            // first surface toward it is the sampled triangle, as a BSDF ray
            // finds it (src/reference/light.rs).
            if (params.grid_dims.w != 0u) {
                dr.tmax = 1.0 + 1e-3;
                dr.shadow = false;
                dr.dst = NONE;
            }
        }
        dr.failed = dot(sh.n, dr.wi) <= 0.0 || below_surface(sh, dr.wi);
        // A rough interface (shaders/transmission.wgsl): either side.
        if (HAS_TRANSMISSION) {
            if (rough_on()) {
                dr.failed = !rough_admits(sh, dr.wi);
                dr.d = dr.lp.y - origin_toward(sh, dr.wi).o;
            }
        }
    }
    return dr;
}

fn light_technique_landing(sh: Shading, dr: Draw, hit: Hit) -> Landing {
    var l: Landing;
    l.failed = dr.failed;
    l.tri = NONE;
    if (!dr.failed) {
        l.failed = hit.tri != NONE;
        if (HAS_COINCIDENT) {
            if (params.grid_dims.w != 0u) { l.failed = hit.tri != dr.lp.tri; }
        }
        l.tri = dr.lp.tri;
        l.bary = dr.lp.bary;
        l.y = dr.lp.y;
        l.g = dr.lp.g;
    }
    return l;
}

fn light_technique_pdf(tag: u32, sh: Shading, wi: vec3f, l: Landing) -> f32 {
    if (l.to_env) { return 0.0; }
    return light_pdf(tag, l.tri, l.g, sh.x, light_normal(sh), l.y);
}

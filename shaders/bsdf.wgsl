// glTF metallic-roughness BRDF and its sampling technique; twin of src/mis/bsdf.rs
// (see there for the equations), the technique's unit that of
// src/reference/bsdf.rs. Pdfs are in solid angle. The specular (GGX)
// lobe lives in ggx.wgsl; scenes without one compose ggx_none.wgsl instead;
// KHR_materials_clearcoat's coat over it in clearcoat.wgsl.

// ALPHA_MIN: the generated prelude (mis::bsdf::ALPHA_MIN).

struct Bsdf {
    base_color: vec3f,
    metallic: f32,
    alpha: f32,
    specular: f32,
}

fn basis_t(n: vec3f) -> vec3f {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return vec3f(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
}
fn basis_b(n: vec3f) -> vec3f {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return vec3f(b, sign + n.y * n.y * a, -n.y);
}

fn luminance(c: vec3f) -> f32 { return dot(c, vec3f(0.2126, 0.7152, 0.0722)); }

fn bsdf_has_specular(m: Bsdf) -> bool { return HAS_GGX && (m.metallic > 0.0 || m.specular > 0.0); }

// A rough transmitting interface (shaders/transmission.wgsl) replaces
// the BRDF at the vertices it is.
fn bsdf_eval(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f) -> vec3f {
    if (HAS_TRANSMISSION) { if (rough_on()) { return glass_eval(n, wo, wi); } }
    let nl = dot(n, wi);
    let nv = dot(n, wo);
    if (nl <= 0.0 || nv <= 0.0) { return vec3f(0.0); }
    if (HAS_CLEARCOAT) {
        let c = coat_normal(n);
        let cv = dot(c, wo);
        if (coat_on() && cv > 0.0) {
            // The coat's lobe with its own cosine: f cos_n = … + w f_c cos_c.
            let w = coat_weight(cv);
            var base = m.base_color / PI;
            if (bsdf_has_specular(m)) { base = glossy_eval(m, n, wo, wi, nl, nv); }
            let cl = dot(c, wi);
            var f_c = 0.0;
            if (cl > 0.0) { f_c = w * coat_eval(m, c, wo, wi, cl, cv) * (cl / nl); }
            return base * (1.0 - w) + vec3f(f_c);
        }
    }
    if (!bsdf_has_specular(m)) { return m.base_color / PI; }
    return glossy_eval(m, n, wo, wi, nl, nv);
}

fn bsdf_pdf(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f) -> f32 {
    if (HAS_TRANSMISSION) { if (rough_on()) { return glass_pdf(n, wo, wi); } }
    let nl = dot(n, wi);
    let nv = dot(n, wo);
    if (nl <= 0.0 || nv <= 0.0) { return 0.0; }
    let ps = specular_probability(m, nv);
    var pdf = (1.0 - ps) * nl / PI;
    if (ps > 0.0) { pdf += ps * vndf_pdf(m, n, wo, wi, nv); }
    if (HAS_CLEARCOAT) {
        let c = coat_normal(n);
        let cv = dot(c, wo);
        if (coat_on() && cv > 0.0) {
            let pc = coat_probability(m, cv);
            var p_c = 0.0;
            if (dot(c, wi) > 0.0) { p_c = coat_pdf(m, c, wo, wi, cv); }
            return pc * p_c + (1.0 - pc) * pdf;
        }
    }
    return pdf;
}

// Returns a unit direction, or vec3f(0) below the horizon (a failed sample).
fn bsdf_sample(m: Bsdf, n: vec3f, wo: vec3f, u0: f32, u: vec2f) -> vec3f {
    if (HAS_TRANSMISSION) { if (rough_on()) { return glass_sample(n, wo, u0, u); } }
    let nv = dot(n, wo);
    if (nv <= 0.0) { return vec3f(0.0); }
    if (HAS_CLEARCOAT) { if (coat_on()) { return coated_sample(m, n, wo, nv, u0, u); } }
    return base_sample(m, n, wo, nv, u0, u);
}

// The metal-rough base's sample (n·v = nv > 0).
fn base_sample(m: Bsdf, n: vec3f, wo: vec3f, nv: f32, u0: f32, u: vec2f) -> vec3f {
    let t = basis_t(n);
    let b = basis_b(n);
    var wi: vec3f;
    if (u0 < specular_probability(m, nv)) {
        wi = vndf_sample(m, n, wo, t, b, nv, u);
    } else {
        let r = sqrt(u.x);
        let phi = 2.0 * PI * u.y;
        let z = sqrt(max(1.0 - u.x, 0.0));
        wi = t * (r * cos(phi)) + b * (r * sin(phi)) + n * z;
    }
    if (dot(n, wi) <= 0.0) { return vec3f(0.0); }
    return normalize(wi);
}

// BSDF sampling as a technique, the unit the generated `technique_*`
// switches call (twin of src/reference/bsdf.rs): a direction from the
// BSDF, landing where its ray first hits (emitter or not: the caller's
// emission test tells) or in the environment when it hits nothing.
fn bsdf_technique_sample(sh: Shading, tag: u32, u: vec4f) -> Draw {
    var dr: Draw;
    dr.wi = bsdf_sample(sh.bsdf, sh.n, sh.wo, u.x, u.yz);
    dr.d = dr.wi;
    dr.tmax = 3.0e38;
    dr.dst = NONE;
    dr.failed = all(dr.wi == vec3f(0.0)) || below_surface(sh, dr.wi);
    if (HAS_TRANSMISSION) { if (rough_on()) { dr.failed = all(dr.wi == vec3f(0.0)) || !rough_admits(sh, dr.wi); } }
    return dr;
}

fn bsdf_technique_landing(sh: Shading, dr: Draw, hit: Hit) -> Landing {
    var l: Landing;
    l.failed = dr.failed;
    l.tri = NONE;
    if (hit.tri != NONE) {
        l.tri = hit.tri;
        l.bary = hit.bary;
        l.y = sh.ro.o + dr.d * hit.t;
        if (HAS_TRANSMISSION) { l.y = origin_toward(sh, dr.d).o + dr.d * hit.t; }
        l.g = emitter_tri(hit.tri);
    } else {
        l.to_env = HAS_ENV && !dr.failed;
    }
    return l;
}

fn bsdf_technique_pdf(tag: u32, sh: Shading, wi: vec3f, l: Landing) -> f32 {
    return bsdf_pdf(sh.bsdf, sh.n, sh.wo, wi);
}

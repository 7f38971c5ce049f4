// glTF metallic-roughness BRDF and its sampling technique; twin of src/mis/bsdf.rs
// (see there for the equations). Pdfs are in solid angle.

const ALPHA_MIN: f32 = 1e-4;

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

fn bsdf_has_specular(m: Bsdf) -> bool { return m.metallic > 0.0 || m.specular > 0.0; }

fn ggx_d(m: Bsdf, n: vec3f, h: vec3f) -> f32 {
    let a2 = m.alpha * m.alpha;
    let c = dot(n, h);
    let x = cross(n, h);
    let t = c * c * a2 + dot(x, x);
    return a2 / (PI * t * t);
}

fn smith_v(m: Bsdf, nl: f32, nv: f32) -> f32 {
    let a2 = m.alpha * m.alpha;
    let d = nl * sqrt(nv * nv * (1.0 - a2) + a2) + nv * sqrt(nl * nl * (1.0 - a2) + a2);
    return select(0.0, 0.5 / d, d > 0.0);
}

fn bsdf_eval(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f) -> vec3f {
    let nl = dot(n, wi);
    let nv = dot(n, wo);
    if (nl <= 0.0 || nv <= 0.0) { return vec3f(0.0); }
    let c = m.base_color;
    let diffuse = c / PI;
    if (!bsdf_has_specular(m)) { return diffuse; }
    let h = normalize(wi + wo);
    let vh = abs(dot(wo, h));
    let fw = pow(1.0 - vh, 5.0);
    let vd = smith_v(m, nl, nv) * ggx_d(m, n, h);
    let f_d = 0.04 + 0.96 * fw;
    let dielectric = diffuse * (1.0 - m.specular * f_d) + vec3f(m.specular * f_d * vd);
    let metal = (c + (vec3f(1.0) - c) * fw) * vd;
    return mix(dielectric, metal, m.metallic);
}

fn specular_probability(m: Bsdf, nv: f32) -> f32 {
    if (!bsdf_has_specular(m)) { return 0.0; }
    if (m.metallic >= 1.0) { return 1.0; }
    let f = 0.04 + 0.96 * pow(1.0 - clamp(nv, 0.0, 1.0), 5.0);
    let e_spec = m.metallic + (1.0 - m.metallic) * m.specular * f;
    let e_diff = (1.0 - m.metallic) * (1.0 - m.specular * 0.04) * luminance(m.base_color);
    if (e_diff <= 0.0) { return 1.0; }
    return clamp(e_spec / (e_spec + e_diff), 0.1, 0.9);
}

fn smith_g1(m: Bsdf, nv: f32) -> f32 {
    let a2 = m.alpha * m.alpha;
    return 2.0 * nv / (nv + sqrt(a2 + (1.0 - a2) * nv * nv));
}

fn bsdf_pdf(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f) -> f32 {
    let nl = dot(n, wi);
    let nv = dot(n, wo);
    if (nl <= 0.0 || nv <= 0.0) { return 0.0; }
    let ps = specular_probability(m, nv);
    var pdf = (1.0 - ps) * nl / PI;
    if (ps > 0.0) {
        let h = normalize(wi + wo);
        pdf += ps * smith_g1(m, nv) * ggx_d(m, n, h) / (4.0 * nv);
    }
    return pdf;
}

// Returns a unit direction, or vec3f(0) below the horizon (a failed sample).
fn bsdf_sample(m: Bsdf, n: vec3f, wo: vec3f, u0: f32, u: vec2f) -> vec3f {
    let nv = dot(n, wo);
    if (nv <= 0.0) { return vec3f(0.0); }
    let t = basis_t(n);
    let b = basis_b(n);
    var wi: vec3f;
    if (u0 < specular_probability(m, nv)) {
        // Heitz 2018, visible normals.
        let a = m.alpha;
        let vl = vec3f(dot(wo, t), dot(wo, b), nv);
        let vh = normalize(vec3f(a * vl.x, a * vl.y, vl.z));
        let lensq = vh.x * vh.x + vh.y * vh.y;
        var t1 = vec3f(1.0, 0.0, 0.0);
        if (lensq > 0.0) { t1 = vec3f(-vh.y, vh.x, 0.0) / sqrt(lensq); }
        let t2 = cross(vh, t1);
        let r = sqrt(u.x);
        let phi = 2.0 * PI * u.y;
        let p1 = r * cos(phi);
        var p2 = r * sin(phi);
        let s = 0.5 * (1.0 + vh.z);
        p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * p2;
        let nh = t1 * p1 + t2 * p2 + vh * sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0));
        let ne = normalize(vec3f(a * nh.x, a * nh.y, max(nh.z, 0.0)));
        let hw = t * ne.x + b * ne.y + n * ne.z;
        wi = 2.0 * dot(wo, hw) * hw - wo;
    } else {
        let r = sqrt(u.x);
        let phi = 2.0 * PI * u.y;
        let z = sqrt(max(1.0 - u.x, 0.0));
        wi = t * (r * cos(phi)) + b * (r * sin(phi)) + n * z;
    }
    if (dot(n, wi) <= 0.0) { return vec3f(0.0); }
    return normalize(wi);
}

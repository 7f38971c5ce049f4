// The GGX specular lobe of the glTF BRDF (twin of src/mis/ggx.rs): D, Smith
// V and G1, the full BRDF with Fresnel, and visible-normal sampling (Heitz
// 2018). The distribution itself (D, V, G1, the visible normal) is a set of
// functions of α, which the clear coat (clearcoat.wgsl) and the rough glass
// (transmission.wgsl) use too: a scene with either has this feature.

fn ggx_d(a: f32, n: vec3f, h: vec3f) -> f32 {
    let a2 = a * a;
    let c = dot(n, h);
    let x = cross(n, h);
    let t = c * c * a2 + dot(x, x);
    return a2 / (PI * t * t);
}

fn smith_v(a: f32, nl: f32, nv: f32) -> f32 {
    let a2 = a * a;
    let d = nl * sqrt(nv * nv * (1.0 - a2) + a2) + nv * sqrt(nl * nl * (1.0 - a2) + a2);
    return select(0.0, 0.5 / d, d > 0.0);
}

fn max3(v: vec3f) -> f32 { return max(v.x, max(v.y, v.z)); }

fn specular_probability(m: Bsdf, nv: f32) -> f32 {
    if (!bsdf_has_specular(m)) { return 0.0; }
    if (m.metallic >= 1.0) { return 1.0; }
    let f = max3(dielectric_fresnel(pow(1.0 - clamp(nv, 0.0, 1.0), 5.0)));
    let e_spec = m.metallic + (1.0 - m.metallic) * m.specular * f;
    let e_diff = (1.0 - m.metallic) * (1.0 - m.specular * max3(dielectric_fresnel(0.0))) * luminance(m.base_color);
    if (e_diff <= 0.0) { return 1.0; }
    return clamp(e_spec / (e_spec + e_diff), 0.1, 0.9);
}

fn smith_g1(a: f32, nv: f32) -> f32 {
    let a2 = a * a;
    return 2.0 * nv / (nv + sqrt(a2 + (1.0 - a2) * nv * nv));
}

fn glossy_eval(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nl: f32, nv: f32) -> vec3f {
    let c = m.base_color;
    let diffuse = c / PI;
    let h = normalize(wi + wo);
    let vh = abs(dot(wo, h));
    let fw = pow(1.0 - vh, 5.0);
    let vd = smith_v(m.alpha, nl, nv) * ggx_d(m.alpha, n, h);
    // (1 − s max F) ρ/π + s F V D (specular_color.wgsl: F's f0); grey F in
    // scalars without it (the same rounding as before the colour).
    let f_d = dielectric_fresnel(fw);
    var dielectric = diffuse * (1.0 - m.specular * f_d.x) + vec3f(m.specular * f_d.x * vd);
    if (HAS_SPECULAR_COLOR) { dielectric = diffuse * (1.0 - m.specular * max3(f_d)) + m.specular * f_d * vd; }
    let metal = (c + (vec3f(1.0) - c) * fw) * vd;
    return mix(dielectric, metal, m.metallic);
}

// Visible-normal pdf D_v(h) / (4 |wo·h|) = G1(wo) D(h) / (4 n·v).
fn vndf_pdf(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nv: f32) -> f32 {
    let h = normalize(wi + wo);
    return smith_g1(m.alpha, nv) * ggx_d(m.alpha, n, h) / (4.0 * nv);
}

// A visible normal seen from wo (n·v = nv > 0) in the frame (t, b, n).
fn vndf_normal(a: f32, n: vec3f, wo: vec3f, t: vec3f, b: vec3f, nv: f32, u: vec2f) -> vec3f {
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
    return t * ne.x + b * ne.y + n * ne.z;
}

// A direction by visible normals: wo reflected about one (`vndf_normal`).
fn vndf_sample(m: Bsdf, n: vec3f, wo: vec3f, t: vec3f, b: vec3f, nv: f32, u: vec2f) -> vec3f {
    let hw = vndf_normal(m.alpha, n, wo, t, b, nv, u);
    return 2.0 * dot(wo, hw) * hw - wo;
}

// KHR_materials_clearcoat (issue 48): a GGX coat of ior 1.5 over the
// metal-rough base, (1 − w) f_base + w V_c D_c with w = c F_c(n·v), sampled
// as a mixture (the coat's lobe with probability p_c, the pdf the
// mixture's). Twin of src/mis/clearcoat.rs (see there for the equations);
// bsdf.wgsl's entry points call it. Composed only into kernels of scenes
// with a coated material (the variant's `clearcoat`;
// shaders/clearcoat_none.wgsl otherwise).

const HAS_CLEARCOAT: bool = true;

// The shading point's coat (`coat_at`): its factor (0: none) and GGX α,
// and its own normal (zero: the base's).
var<private> coat: vec2f;
var<private> coat_n: vec3f;

// The coat of material mi at a point of triangle tri (its material_words
// 8…11: factor, roughness, their textures' ids; R and G multiply them),
// its normal from its normal map (words 17, 18: id, scale), else the
// vertex normal under a normal-mapped base (vn, ng, wo as shading_normal's).
fn coat_at(mi: u32, tri: u32, bary: vec2f, vn: VertexNormals, ng: vec3f, wo: vec3f) {
    let b = MATERIAL_WORDS * mi + 8u;
    var c = material_words_at(b);
    var r = material_words_at(b + 1u);
    if (HAS_TEXTURES) {
        if (c > 0.0) {
            let tc = bitcast<u32>(material_words_at(b + 2u));
            let tr = bitcast<u32>(material_words_at(b + 3u));
            if (tc != NONE || tr != NONE) {
                let uv = surface_uv(tri, bary);
                if (tc != NONE) { c *= texture_sample(tc, uv).x; }
                if (tr != NONE) { r *= texture_sample(tr, uv).y; }
            }
        }
    }
    let rr = clamp(r, 0.0, 1.0);
    coat = vec2f(clamp(c, 0.0, 1.0), max(rr * rr, ALPHA_MIN));
    coat_n = vec3f(0.0);
    if (HAS_TEXTURES) {
        let map = bitcast<u32>(material_words_at(MATERIAL_WORDS * mi + 17u));
        if (c > 0.0 && (map != NONE || materials_at(mi).tex.w != NONE)) {
            coat_n = mapped_normal(vn, tri, bary, ng, wo, mi, map, true);
        }
    }
}

// Material mi's clearcoatNormalTexture scale.
fn coat_normal_scale(mi: u32) -> f32 { return material_words_at(MATERIAL_WORDS * mi + 18u); }

// The coat's normal at a vertex of shading normal n.
fn coat_normal(n: vec3f) -> vec3f { return select(coat_n, n, all(coat_n == vec3f(0.0))); }

fn coat_on() -> bool { return coat.x > 0.0; }

// The coat's share w = c F_c(n·v) of what reaches the eye.
fn coat_weight(nv: f32) -> f32 { return coat.x * (0.04 + 0.96 * pow(1.0 - clamp(nv, 0.0, 1.0), 5.0)); }

// The probability of sampling the coat's lobe.
fn coat_probability(m: Bsdf, nv: f32) -> f32 {
    let w = coat_weight(nv);
    var e = luminance(m.base_color);
    if (bsdf_has_specular(m)) {
        let f = 0.04 + 0.96 * pow(1.0 - clamp(nv, 0.0, 1.0), 5.0);
        e = m.metallic + (1.0 - m.metallic) * (m.specular * f + (1.0 - m.specular * 0.04) * luminance(m.base_color));
    }
    return clamp(w / (w + (1.0 - w) * e), 0.05, 0.95);
}

// The coat's lobe V_c D_c (n·l, n·v > 0).
fn coat_eval(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nl: f32, nv: f32) -> f32 {
    return smith_v(coat.y, nl, nv) * ggx_d(coat.y, n, normalize(wi + wo));
}

// The coat's visible-normal pdf G1(wo) D(h) / (4 n·v).
fn coat_pdf(m: Bsdf, n: vec3f, wo: vec3f, wi: vec3f, nv: f32) -> f32 {
    return smith_g1(coat.y, nv) * ggx_d(coat.y, n, normalize(wi + wo)) / (4.0 * nv);
}

// A direction from the coated BRDF (n·v = nv > 0): the coat's visible
// normal with probability p_c, else the base's sample with u0 rescaled
// (the base's alone where the coat's normal faces away from wo).
fn coated_sample(m: Bsdf, n: vec3f, wo: vec3f, nv: f32, u0: f32, u: vec2f) -> vec3f {
    let c = coat_normal(n);
    let cv = dot(c, wo);
    if (cv <= 0.0) { return base_sample(m, n, wo, nv, u0, u); }
    let pc = coat_probability(m, cv);
    if (u0 < pc) {
        let h = vndf_normal(coat.y, c, wo, basis_t(c), basis_b(c), cv, u);
        let wi = 2.0 * dot(wo, h) * h - wo;
        if (dot(n, wi) <= 0.0 || dot(c, wi) <= 0.0) { return vec3f(0.0); }
        return normalize(wi);
    }
    return base_sample(m, n, wo, nv, (u0 - pc) / (1.0 - pc), u);
}

// Glass (KHR_materials_transmission, _ior, _volume; issue 48): a vertex is
// the interface with probability (1 − metallic) × transmission, else the
// metal-rough BRDF with metallic m / (1 − g). A rough interface (α past
// ALPHA_MIN) is then the vertex's BSDF (`glass_rough`: bsdf.wgsl's entry
// points defer to `glass_eval` / `glass_pdf` / `glass_sample`), every
// technique drawn, directions on both sides admitted. At a smooth one no
// technique draws, its system gets the camera-miss group, and the path
// goes on by the interface's own sample (exact Fresnel for the ior,
// refraction scaled by 1/η′², a thin wall's 2F/(1 + F) straight through,
// Beer–Lambert inside a volume), the emission it finds added with its
// weight. Twin of src/mis/transmission.rs (the sample, the lobe choice)
// and of the interface vertex of src/reference/paths.rs; composed only
// into kernels of scenes with transmitting materials (the variant's
// `transmission`; shaders/transmission_none.wgsl otherwise).

const HAS_TRANSMISSION: bool = true;

// The shading point's interface (`interface_at`): the probability the
// vertex is it, the index, a thin wall or a volume, whether wo is inside,
// the tint, and the origin of rays that pass through the surface.
struct Interface {
    prob: f32,
    ior: f32,
    thin: bool,
    inside: bool,
    tint: vec3f,
    through: RayOrigin,
    // GGX α (the BRDF's: max(roughness², ALPHA_MIN)); rough past ALPHA_MIN.
    alpha: f32,
}
var<private> iface: Interface;
// The current vertex is the rough interface (`interface_chosen`).
var<private> glass_rough: bool;
// The product of η′² over a path's refractions: Russian roulette
// multiplies β by it (twin of `eta2` in src/reference/paths.rs).
var<private> path_eta2: f32;
fn eta_scale() -> f32 { return path_eta2; }
fn eta_scale_reset() { path_eta2 = 1.0; }
// The continuation toward wi from a rough interface's vertex: a refraction
// scales path_eta2 by η′².
fn eta_scale_crossed(sh: Shading, wi: vec3f) {
    if (glass_rough && !iface.thin && dot(sh.ng, wi) < 0.0) { path_eta2 *= rough_eta() * rough_eta(); }
}
fn rough_on() -> bool { return glass_rough; }
// The origin of rays through the surface.
fn through_origin(sh: Shading) -> RayOrigin { return iface.through; }

// Material mi's glass words (its `material_words` 1…7): transmission,
// ior, 1 with a volume, its texture id, σ.
fn glass_words(mi: u32) -> vec4f {
    let b = MATERIAL_WORDS * mi + 1u;
    return vec4f(material_words_at(b), material_words_at(b + 1u), material_words_at(b + 2u), material_words_at(b + 3u));
}
fn glass_sigma(mi: u32) -> vec3f {
    let b = MATERIAL_WORDS * mi + 5u;
    return vec3f(material_words_at(b), material_words_at(b + 1u), material_words_at(b + 2u));
}
fn material_transmits(mi: u32) -> bool {
    let w = glass_words(mi);
    return w.x > 0.0 || bitcast<u32>(w.w) != NONE;
}

// The interface of material mi at a hit seen from the front or not (a
// volume's back faces are its inside), the shading point's BRDF metallic
// made m / (1 − g); `off`: the ray offset (rays through the surface start
// off it on the other side).
fn interface_at(sh: ptr<function, Shading>, mi: u32, hit: Hit, front: bool, off: f32) {
    let w = glass_words(mi);
    var t = w.x;
    let tex = bitcast<u32>(w.w);
    if (HAS_TEXTURES) {
        if (tex != NONE) { t *= texture_sample(tex, surface_uv(hit.tri, hit.bary)).x; }
    }
    let prob = (1.0 - (*sh).bsdf.metallic) * clamp(t, 0.0, 1.0);
    iface.prob = prob;
    if (!(prob > 0.0)) { return; }
    if (prob < 1.0) { (*sh).bsdf.metallic = (*sh).bsdf.metallic / (1.0 - prob); }
    iface.ior = w.y;
    iface.thin = w.z == 0.0;
    iface.inside = !front && !iface.thin;
    iface.tint = (*sh).bsdf.base_color;
    iface.alpha = (*sh).bsdf.alpha;
    iface.through = ray_origin((*sh).x - (*sh).ng * off, hit.tri);
}

// The 2 random dimensions of vertex k's interface (twin of util::rng::interface_dim).
fn interface_dim(k: u32) -> u32 { return INTERFACE_DIMS | ((k - 1u) * 2u); }

// Whether vertex k (1-based) of camera sample smp is the smooth
// interface; a rough one it is instead sets `glass_rough`.
fn interface_chosen(sh: Shading, smp: u32, k: u32) -> bool {
    glass_rough = false;
    if (!(iface.prob > 0.0)) { return false; }
    let chosen = iface.prob >= 1.0 || rand(params.seed, sh.key, smp, interface_dim(k)) < iface.prob;
    glass_rough = chosen && iface.alpha > ALPHA_MIN;
    return chosen && !glass_rough;
}

// Fresnel reflectance of a dielectric for light arriving at cos θ > 0 from
// the side of relative index η (twin of mis::dielectric::fresnel).
fn fresnel_dielectric(c: f32, eta: f32) -> f32 {
    let sin2_t = max(1.0 - c * c, 0.0) / (eta * eta);
    if (sin2_t >= 1.0) { return 1.0; }
    let cos_t = sqrt(max(1.0 - sin2_t, 0.0));
    let r_par = (eta * c - cos_t) / (eta * c + cos_t);
    let r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return 0.5 * (r_par * r_par + r_perp * r_perp);
}

// The interface's sample at vertex k (twin of Interface::sample): its ray
// traced, cont_* set for the path's next vertex (Beer–Lambert on the way
// to a volume's inside); returns the emission it finds × its weight.
fn interface_step(sh: Shading, smp: u32, k: u32) -> vec3f {
    cont_taken = true;
    cont_ok = false;
    let u = rand(params.seed, sh.key, smp, interface_dim(k) + 1u);
    let c = dot(sh.n, sh.wo);
    if (!(c > 0.0)) { return vec3f(0.0); }
    let eta = select(iface.ior, 1.0 / iface.ior, iface.inside);
    var r = 0.0;
    if (iface.thin) {
        let f = fresnel_dielectric(c, iface.ior);
        r = 2.0 * f / (1.0 + f);
    } else {
        r = fresnel_dielectric(c, eta);
    }
    var wi = 2.0 * c * sh.n - sh.wo;
    var w = vec3f(1.0);
    var through = false;
    if (u >= r) {
        through = true;
        if (iface.thin) {
            wi = -sh.wo;
            w = iface.tint;
        } else {
            let cos_t = sqrt(max(1.0 - max(1.0 - c * c, 0.0) / (eta * eta), 0.0));
            wi = normalize(-sh.wo / eta + (c / eta - cos_t) * sh.n);
            w = iface.tint / (eta * eta);
            path_eta2 *= eta * eta;
        }
    }
    if ((dot(sh.ng, wi) > 0.0) == through) { return vec3f(0.0); }
    var ro = sh.ro;
    if (through) { ro = iface.through; }
    let hit = trace_from(ro, wi, 3.0e38, false);
    var le = vec3f(0.0);
    if (hit.tri == NONE) {
        le = env_radiance(wi);
    } else {
        let g = tri_at(hit.tri);
        let front = dot(cross(g.e1, g.e2), wi) < 0.0;
        let mrsd = material_mrsd(g.material);
        w *= absorbed(hit, wi);
        le = emission(g.material, hit.tri, hit.bary, front, mrsd.w != 0.0);
    }
    cont_w = w;
    cont_wi = wi;
    cont_hit = hit;
    cont_ok = hit.tri != NONE && all(abs(w) < vec3f(3.0e38));
    return w * le;
}

// Beer–Lambert on a path segment along unit d that found `hit`: a segment
// inside a volume ends on its back face (the volume word is 1 only for
// transmitting materials). Twin of PathScene::absorbed.
fn absorbed(hit: Hit, d: vec3f) -> vec3f {
    if (hit.tri == NONE) { return vec3f(1.0); }
    let g = tri_at(hit.tri);
    if (dot(cross(g.e1, g.e2), d) > 0.0 && glass_words(g.material).z != 0.0) {
        return exp(-glass_sigma(g.material) * hit.t);
    }
    return vec3f(1.0);
}

// The rough interface as the vertex's BSDF (twin of
// mis::transmission::RoughInterface; its lobes mis::dielectric's
// RoughDielectric, Walter et al. 2007, and RoughThinDielectric, the thin
// wall's mirrored reflection), in the shading frame: z the shading normal
// on wo's side, wi on either side; the GGX of α is ggx.wgsl's (a glass
// scene has that feature).
const FRAME_Z = vec3f(0.0, 0.0, 1.0);
// D(m) for a microfacet normal m on the outside.
fn rough_d(a: f32, m: vec3f) -> f32 { return select(0.0, ggx_d(a, FRAME_Z, m), m.z > 0.0); }
// Height-correlated Smith G = 4 |cos θ_o| |cos θ_i| V.
fn rough_g(a: f32, co: f32, ci: f32) -> f32 { return 4.0 * co * ci * smith_v(a, ci, co); }
// The density of visible normals from w (w.z > 0).
fn rough_visible(a: f32, w: vec3f, m: vec3f) -> f32 { return smith_g1(a, w.z) * abs(dot(w, m)) * rough_d(a, m) / w.z; }
// The relative index from wo's side (a thin wall's: its ior).
fn rough_eta() -> f32 {
    if (iface.thin) { return iface.ior; }
    return select(iface.ior, 1.0 / iface.ior, iface.inside);
}
// The reflectance for wo·m > 0: Fresnel, or the thin wall's 2F/(1 + F).
fn rough_reflectance(c: f32, eta: f32) -> f32 {
    let f = fresnel_dielectric(c, eta);
    if (iface.thin) { return 2.0 * f / (1.0 + f); }
    return f;
}
// f and the pdf of the pair (wo, wi) in the frame (lo.z > 0).
fn rough_f_pdf(lo: vec3f, li: vec3f) -> vec2f {
    let a = iface.alpha;
    let eta = rough_eta();
    if (li.z == 0.0) { return vec2f(0.0); }
    let reflect = li.z > 0.0;
    var etap = 1.0;
    var mh = lo + li;
    if (!reflect) {
        if (iface.thin) { mh = lo + vec3f(li.xy, -li.z); } else { etap = eta; mh = li * eta + lo; }
    }
    if (all(mh == vec3f(0.0))) { return vec2f(0.0); }
    var m = normalize(mh);
    if (m.z < 0.0) { m = -m; }
    let om = dot(lo, m);
    if (om < 0.0 || (iface.thin && om == 0.0) || (!iface.thin && dot(li, m) * li.z < 0.0)) { return vec2f(0.0); }
    let r = rough_reflectance(om, eta);
    let dg = rough_d(a, m) * rough_g(a, lo.z, abs(li.z));
    let vis = rough_visible(a, lo, m);
    if (reflect || iface.thin) {
        let p = select(1.0 - r, r, reflect);
        return vec2f(dg * p / (4.0 * lo.z * abs(li.z)), vis * p / (4.0 * abs(om)));
    }
    let im = dot(li, m);
    let denom = (im + om / etap) * (im + om / etap);
    let t = dg * (1.0 - r) * abs(im * om / (li.z * lo.z * denom));
    return vec2f(t / (etap * etap), vis * (1.0 - r) * abs(im) / denom);
}
fn glass_frame(n: vec3f, w: vec3f) -> vec3f { return vec3f(dot(w, basis_t(n)), dot(w, basis_b(n)), dot(w, n)); }
fn glass_eval(n: vec3f, wo: vec3f, wi: vec3f) -> vec3f {
    let lo = glass_frame(n, wo);
    let li = glass_frame(n, wi);
    if (!(lo.z > 0.0)) { return vec3f(0.0); }
    let f = rough_f_pdf(lo, li).x;
    return select(vec3f(f), iface.tint * f, li.z < 0.0);
}
fn glass_pdf(n: vec3f, wo: vec3f, wi: vec3f) -> f32 {
    let lo = glass_frame(n, wo);
    if (!(lo.z > 0.0)) { return 0.0; }
    return rough_f_pdf(lo, glass_frame(n, wi)).y;
}
// A direction by a visible normal, reflected with the reflectance, else
// passed (refracted, or the thin wall's mirror); vec3f(0) fails.
fn glass_sample(n: vec3f, wo: vec3f, u0: f32, u: vec2f) -> vec3f {
    let t = basis_t(n);
    let b = basis_b(n);
    let lo = vec3f(dot(wo, t), dot(wo, b), dot(wo, n));
    if (!(lo.z > 0.0)) { return vec3f(0.0); }
    let eta = rough_eta();
    let m = vndf_normal(iface.alpha, FRAME_Z, lo, vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), lo.z, u);
    let c = dot(lo, m);
    var l = 2.0 * c * m - lo;
    let r = rough_reflectance(c, eta);
    if (iface.thin) {
        if (!(l.z > 0.0)) { return vec3f(0.0); }
        l = normalize(l);
        if (u0 >= r) { l.z = -l.z; }
    } else if (u0 < r) {
        if (!(l.z > 0.0)) { return vec3f(0.0); }
    } else {
        let sin2_t = max(1.0 - c * c, 0.0) / (eta * eta);
        if (sin2_t >= 1.0) { return vec3f(0.0); }
        l = -lo / eta + (c / eta - sqrt(max(1.0 - sin2_t, 0.0))) * m;
        if (!(l.z < 0.0)) { return vec3f(0.0); }
    }
    return normalize(t * l.x + b * l.y + n * l.z);
}

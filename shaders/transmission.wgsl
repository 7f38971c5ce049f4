// Glass (KHR_materials_transmission, _ior, _volume; issue 48): a vertex is
// the smooth interface with probability (1 − metallic) × transmission,
// else the metal-rough BRDF with metallic m / (1 − g); at an interface no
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
}
var<private> iface: Interface;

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
    iface.through = ray_origin((*sh).x - (*sh).ng * off, hit.tri);
}

// The 2 random dimensions of vertex k's interface (twin of util::rng::interface_dim).
fn interface_dim(k: u32) -> u32 { return INTERFACE_DIMS | ((k - 1u) * 2u); }

// Whether vertex k (1-based) of camera sample smp is the interface.
fn interface_chosen(sh: Shading, smp: u32, k: u32) -> bool {
    if (!(iface.prob > 0.0)) { return false; }
    return iface.prob >= 1.0 || rand(params.seed, sh.key, smp, interface_dim(k)) < iface.prob;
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
        // A segment inside a volume ends on its back face (the volume word
        // is 1 only for transmitting materials).
        if (!front && glass_words(g.material).z != 0.0) {
            w *= exp(-glass_sigma(g.material) * hit.t);
        }
        le = emission(g.material, hit.tri, hit.bary, front, mrsd.w != 0.0);
    }
    cont_w = w;
    cont_wi = wi;
    cont_hit = hit;
    cont_ok = hit.tri != NONE && all(abs(w) < vec3f(3.0e38));
    return w * le;
}

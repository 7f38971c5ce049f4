// The sample pass: one invocation per pixel draws `params.spp` camera samples;
// each shades its first hit with every technique's n_i samples and hands each
// sample record (technique, f, p_1..p_N) to the estimator. Twin of
// src/reference.rs. Records of samples that contribute nothing are produced
// too (failed: p_i = 1, others 0; camera miss: all p_k = 1) so that estimators
// which count them (optimal MIS) see every sample.

// Running per-pixel sums: (Σ estimate RGB, camera samples).
@group(0) @binding(8) var<storage, read_write> accum: array<vec4f>;

struct Record {
    technique: u32,
    f: vec3f,
    p: array<f32, 8>,
}

struct Shading {
    x: vec3f,
    n: vec3f,
    wo: vec3f,
    bsdf: Bsdf,
}

fn failed_record(i: u32) -> Record {
    var r: Record;
    r.technique = i;
    r.f = vec3f(0.0);
    r.p[i] = 1.0;
    return r;
}

// Density of technique k for direction wi landing on `tri` at y (NONE: no
// emitter there or not facing x).
fn technique_pdf(k: u32, sh: Shading, wi: vec3f, tri: u32, y: vec3f) -> f32 {
    switch technique_tag(k) {
        case TECH_BSDF: { return bsdf_pdf(sh.bsdf, sh.n, sh.wo, wi); }
        case TECH_LIGHT_POWER: {
            if (tri == NONE) { return 0.0; }
            return light_pdf(tri, sh.x, y);
        }
        default: { return 0.0; }
    }
}

fn make_record(i: u32, f: vec3f, sh: Shading, wi: vec3f, tri: u32, y: vec3f) -> Record {
    var r: Record;
    r.technique = i;
    r.f = f;
    for (var k = 0u; k < params.n_techniques; k++) {
        r.p[k] = technique_pdf(k, sh, wi, tri, y);
    }
    return r;
}

fn emission(tri: u32, bary: vec2f, front: bool) -> vec3f {
    let m = materials[tri_material(tri)];
    if (all(m.emissive.xyz == vec3f(0.0)) || !(front || m.mrsd.w != 0.0)) { return vec3f(0.0); }
    var e = m.emissive.xyz;
    if (m.tex.z != NONE) { e *= texture_sample(m.tex.z, tri_uv_at(tri, bary)).xyz; }
    return e;
}

fn sample_technique(i: u32, sh: Shading, u: vec3f) -> Record {
    switch technique_tag(i) {
        case TECH_BSDF: {
            let wi = bsdf_sample(sh.bsdf, sh.n, sh.wo, u.x, u.yz);
            if (all(wi == vec3f(0.0))) { return failed_record(i); }
            let o = sh.x + sh.n * params.ray_eps;
            let hit = trace(o, wi, 3.0e38, false);
            if (hit.tri == NONE) { return make_record(i, vec3f(0.0), sh, wi, NONE, vec3f(0.0)); }
            let front = dot(cross(tri_e1(hit.tri), tri_e2(hit.tri)), wi) < 0.0;
            let le = emission(hit.tri, hit.bary, front);
            var tri = NONE;
            if (any(le != vec3f(0.0))) { tri = hit.tri; }
            let f = bsdf_eval(sh.bsdf, sh.n, sh.wo, wi) * le * dot(sh.n, wi);
            return make_record(i, f, sh, wi, tri, o + wi * hit.t);
        }
        case TECH_LIGHT_POWER: {
            if (params.n_emitters == 0u) { return failed_record(i); }
            let lp = light_sample(u.x, u.y, u.z);
            let d = lp.y - sh.x;
            let wi = normalize(d);
            let front = dot(cross(tri_e1(lp.tri), tri_e2(lp.tri)), wi) < 0.0;
            let le = emission(lp.tri, lp.bary, front);
            let cos_i = dot(sh.n, wi);
            if (all(le == vec3f(0.0)) || cos_i <= 0.0) { return failed_record(i); }
            let o = sh.x + sh.n * params.ray_eps;
            if (trace(o, lp.y - o, 1.0 - 1e-3, true).tri != NONE) { return failed_record(i); }
            let f = bsdf_eval(sh.bsdf, sh.n, sh.wo, wi) * le * cos_i;
            return make_record(i, f, sh, wi, lp.tri, lp.y);
        }
        default: { return failed_record(i); }
    }
}

// Heuristic weights: the weighted contribution w_i f / (n_i p_i).
fn contribution(r: Record) -> vec3f {
    if (all(r.f == vec3f(0.0))) { return vec3f(0.0); }
    var d = 0.0;
    var c = 0.0;
    if (params.weighting == WEIGHT_POWER) {
        for (var k = 0u; k < params.n_techniques; k++) {
            let q = f32(technique_count(k)) * r.p[k];
            d += q * q;
        }
        c = f32(technique_count(r.technique)) * r.p[r.technique] / d;
    } else {
        for (var k = 0u; k < params.n_techniques; k++) {
            d += f32(technique_count(k)) * r.p[k];
        }
        c = 1.0 / d;
    }
    if (!(d > 0.0) || !(c < 3.0e38)) { return vec3f(0.0); }
    return r.f * c;
}

// One camera sample: directly seen emission plus all technique samples.
fn camera_sample(px: u32, py: u32, smp: u32) -> vec3f {
    let pixel = py * params.width + px;
    let j = vec2f(rand(params.seed, pixel, smp, 0u), rand(params.seed, pixel, smp, 1u));
    let sx = ((f32(px) + j.x) / f32(params.width)) * 2.0 - 1.0;
    let sy = 1.0 - ((f32(py) + j.y) / f32(params.height)) * 2.0;
    let d = normalize(params.cam_fwd + params.cam_right * sx + params.cam_up * sy);
    let o = params.cam_pos;
    let hit = trace(o, d, 3.0e38, false);
    if (hit.tri == NONE) { return vec3f(0.0); }
    let tri = hit.tri;
    let c = cross(tri_e1(tri), tri_e2(tri));
    let ng = normalize(c);
    let front = dot(ng, d) < 0.0;
    let le = emission(tri, hit.bary, front);
    let m = materials[tri_material(tri)];
    if (!front && m.mrsd.w == 0.0) { return le; }
    let x = tri_p0(tri) + tri_e1(tri) * hit.bary.x + tri_e2(tri) * hit.bary.y;
    var sh: Shading;
    sh.x = x;
    sh.n = select(-ng, ng, front);
    sh.wo = -d;
    // Resolve the material's textures at the hit.
    var base = m.base_color.xyz;
    var metallic = m.mrsd.x;
    var roughness = m.mrsd.y;
    if (m.tex.x != NONE || m.tex.y != NONE) {
        let uv = tri_uv_at(tri, hit.bary);
        if (m.tex.x != NONE) { base *= texture_sample(m.tex.x, uv).xyz; }
        if (m.tex.y != NONE) {
            let mr = texture_sample(m.tex.y, uv);
            roughness *= mr.y;
            metallic *= mr.z;
        }
    }
    sh.bsdf = Bsdf(clamp(base, vec3f(0.0), vec3f(1.0)), clamp(metallic, 0.0, 1.0),
                   max(clamp(roughness, 0.0, 1.0) * clamp(roughness, 0.0, 1.0), ALPHA_MIN), clamp(m.mrsd.z, 0.0, 1.0));
    var total = le;
    var slot = 0u;
    for (var i = 0u; i < params.n_techniques; i++) {
        for (var s = 0u; s < technique_count(i); s++) {
            let dim = 2u + 3u * slot;
            let u = vec3f(rand(params.seed, pixel, smp, dim), rand(params.seed, pixel, smp, dim + 1u),
                          rand(params.seed, pixel, smp, dim + 2u));
            let r = sample_technique(i, sh, u);
            total += contribution(r);
            slot++;
        }
    }
    return total;
}

@compute @workgroup_size(8, 8, 1)
fn sample_pass(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) { return; }
    var sum = vec3f(0.0);
    for (var s = 0u; s < params.spp; s++) {
        let e = camera_sample(gid.x, gid.y, params.sample_base + s);
        // A non-finite sample would poison the pixel forever: drop it (counted).
        if (all(e == e) && all(abs(e) < vec3f(3.0e38))) { sum += e; }
    }
    let idx = gid.y * params.width + gid.x;
    accum[idx] = accum[idx] + vec4f(sum, f32(params.spp));
}

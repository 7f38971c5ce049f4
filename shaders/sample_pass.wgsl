// The sample pass: one invocation per pixel draws `params.spp` camera samples.
// Each camera sample is a sequence of ray jobs — job 0 the camera ray, then one
// job per technique sample — so the kernel has a single trace, BSDF and light
// call site each (software rasterisers such as lavapipe execute every inlined
// copy under a mask, so code size is run time there).
// Twin of src/reference.rs: every technique sample yields a record
// (technique i, f, p_1..p_N) — also when it contributes nothing (failed:
// p_i = 1, others 0, f = 0) — which the estimator consumes.

// Running per-pixel sums: (Σ estimate RGB, camera samples).
@group(0) @binding(8) var<storage, read_write> accum: array<vec4f>;

struct Shading {
    x: vec3f,
    n: vec3f,
    wo: vec3f,
    bsdf: Bsdf,
}

fn emission(tri: u32, bary: vec2f, front: bool) -> vec3f {
    let m = materials[tri_material(tri)];
    if (all(m.emissive.xyz == vec3f(0.0)) || !(front || m.mrsd.w != 0.0)) { return vec3f(0.0); }
    var e = m.emissive.xyz;
    if (m.tex.z != NONE) { e *= texture_sample(m.tex.z, tri_uv_at(tri, bary)).xyz; }
    return e;
}

// The material at a surface point, textures applied.
fn shading_bsdf(tri: u32, bary: vec2f) -> Bsdf {
    let m = materials[tri_material(tri)];
    var base = m.base_color.xyz;
    var metallic = m.mrsd.x;
    var roughness = m.mrsd.y;
    if (m.tex.x != NONE || m.tex.y != NONE) {
        let uv = tri_uv_at(tri, bary);
        for (var k = 0u; k < 2u; k++) {
            let id = m.tex[k];
            if (id == NONE) { continue; }
            let t = texture_sample(id, uv);
            if (k == 0u) { base *= t.xyz; } else { roughness *= t.y; metallic *= t.z; }
        }
    }
    let r = clamp(roughness, 0.0, 1.0);
    return Bsdf(clamp(base, vec3f(0.0), vec3f(1.0)), clamp(metallic, 0.0, 1.0), max(r * r, ALPHA_MIN), clamp(m.mrsd.z, 0.0, 1.0));
}

// Heuristic weights: the weighted contribution w_i f / (n_i p_i) of a record.
fn heuristic_contribution(i: u32, f: vec3f, p: array<f32, 8>) -> vec3f {
    if (all(f == vec3f(0.0))) { return vec3f(0.0); }
    var d = 0.0;
    var c = 0.0;
    if (params.weighting == WEIGHT_POWER) {
        for (var k = 0u; k < params.n_techniques; k++) {
            let q = f32(technique_count(k)) * p[k];
            d += q * q;
        }
        c = f32(technique_count(i)) * p[i] / d;
    } else {
        for (var k = 0u; k < params.n_techniques; k++) {
            d += f32(technique_count(k)) * p[k];
        }
        c = 1.0 / d;
    }
    if (!(d > 0.0) || !(c < 3.0e38)) { return vec3f(0.0); }
    return f * c;
}

// One camera sample: directly seen emission plus all technique samples.
fn camera_sample(px: u32, py: u32, smp: u32) -> vec3f {
    let pixel = py * params.width + px;
    var total = vec3f(0.0);
    var sh: Shading;
    // Technique of the current job and samples left of it.
    var ti = 0u;
    var left = technique_count(0u);
    let n_jobs = 1u + params.n_samples;
    for (var job = 0u; job < n_jobs; job++) {
        var o = params.cam_pos;
        var d: vec3f;
        var wi: vec3f;
        var tmax = 3.0e38;
        var any_hit = false;
        var failed = false;
        var tag = TECH_BSDF;
        var lp: LightPoint;
        if (job == 0u) {
            let j = vec2f(rand(params.seed, pixel, smp, 0u), rand(params.seed, pixel, smp, 1u));
            let sx = ((f32(px) + j.x) / f32(params.width)) * 2.0 - 1.0;
            let sy = 1.0 - ((f32(py) + j.y) / f32(params.height)) * 2.0;
            d = normalize(params.cam_fwd + params.cam_right * sx + params.cam_up * sy);
            wi = d;
        } else {
            while (left == 0u) {
                ti++;
                left = technique_count(ti);
            }
            left--;
            tag = technique_tag(ti);
            let dim = 2u + 3u * (job - 1u);
            let u = vec3f(rand(params.seed, pixel, smp, dim), rand(params.seed, pixel, smp, dim + 1u),
                          rand(params.seed, pixel, smp, dim + 2u));
            o = sh.x + sh.n * params.ray_eps;
            if (tag == TECH_BSDF) {
                wi = bsdf_sample(sh.bsdf, sh.n, sh.wo, u.x, u.yz);
                d = wi;
                failed = all(wi == vec3f(0.0));
            } else {
                failed = params.n_emitters == 0u;
                if (!failed) {
                    lp = light_sample(u.x, u.y, u.z);
                    wi = normalize(lp.y - sh.x);
                    d = lp.y - o;
                    tmax = 1.0 - 1e-3;
                    any_hit = true;
                    failed = dot(sh.n, wi) <= 0.0;
                }
            }
        }
        var hit = Hit(tmax, NONE, vec2f(0.0));
        if (!failed) { hit = trace(o, d, tmax, any_hit); }
        // Where the ray lands: an emitter point facing the shading point, or none.
        var ltri = NONE;
        var lbary = vec2f(0.0);
        var y = vec3f(0.0);
        if (tag == TECH_BSDF || job == 0u) {
            if (hit.tri != NONE) {
                ltri = hit.tri;
                lbary = hit.bary;
                y = o + d * hit.t;
            }
        } else if (!failed) {
            // A light sample is visible when the shadow ray hits nothing.
            failed = hit.tri != NONE;
            ltri = lp.tri;
            lbary = lp.bary;
            y = lp.y;
        }
        var le = vec3f(0.0);
        var front = false;
        if (ltri != NONE && !failed) {
            front = dot(cross(tri_e1(ltri), tri_e2(ltri)), wi) < 0.0;
            le = emission(ltri, lbary, front);
        }
        if (job == 0u) {
            // The first hit: emission seen directly, then the shading frame.
            if (ltri == NONE) { return total; }
            total += le;
            let m = materials[tri_material(ltri)];
            if (!front && m.mrsd.w == 0.0) { return total; }
            let ng = normalize(cross(tri_e1(ltri), tri_e2(ltri)));
            sh.x = tri_p0(ltri) + tri_e1(ltri) * lbary.x + tri_e2(ltri) * lbary.y;
            sh.n = select(-ng, ng, front);
            sh.wo = -d;
            sh.bsdf = shading_bsdf(ltri, lbary);
            continue;
        }
        // Technique sample ti: its record (f, p_1..p_N).
        var p: array<f32, 8>;
        var f = vec3f(0.0);
        if (failed || (tag != TECH_BSDF && all(le == vec3f(0.0)))) {
            p[ti] = 1.0;
        } else {
            f = bsdf_eval(sh.bsdf, sh.n, sh.wo, wi) * le * dot(sh.n, wi);
            let emitter = select(NONE, ltri, any(le != vec3f(0.0)));
            for (var k = 0u; k < params.n_techniques; k++) {
                if (technique_tag(k) == TECH_BSDF) {
                    p[k] = bsdf_pdf(sh.bsdf, sh.n, sh.wo, wi);
                } else if (emitter != NONE) {
                    p[k] = light_pdf(emitter, sh.x, y);
                }
            }
        }
        total += heuristic_contribution(ti, f, p);
    }
    return total;
}

@compute @workgroup_size(8, 8, 1)
fn sample_pass(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= params.width || gid.y >= params.height) { return; }
    var sum = vec3f(0.0);
    for (var s = 0u; s < params.spp; s++) {
        let e = camera_sample(gid.x, gid.y, params.sample_base + s);
        // A non-finite sample would poison the pixel forever: drop it.
        if (all(e == e) && all(abs(e) < vec3f(3.0e38))) { sum += e; }
    }
    let idx = gid.y * params.width + gid.x;
    accum[idx] = accum[idx] + vec4f(sum, f32(params.spp));
}

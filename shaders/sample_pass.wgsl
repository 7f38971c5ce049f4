// The sample pass: one invocation per pixel draws `params.spp` camera samples.
// Each camera sample traces its camera ray, then its technique samples. With
// the technique set fixed at pipeline build, each technique's samples are an
// inlined copy holding only that technique's code (software rasterisers such
// as lavapipe execute every branch under a mask, so code that runs is code
// that is there); otherwise one loop serves any set.
// Twin of src/reference/sample_pass.rs: every technique sample yields a record
// (technique i, f, p_1..p_N) — also when it contributes nothing (failed:
// p_i = 1, others 0, f = 0) — which the estimator consumes.

// `solved`, per pixel [F.rgb, cond, α (3N)] of the last solve
// (optimal-progressive weights new samples with it), is a generated binding.

// `solved` holds α of every optimal system (one per path vertex up to
// params.path.y): [F.rgb, cond, α_1 (3N), α_2 (3N), …].
// α_k of the current vertex's system (`path_sys`; 0 without paths).
fn alpha_at(pixel: u32, k: u32) -> vec3f {
    let n = n_tech();
    let o = pixel * params.solved_stride + solved_alpha_index(n, select(0u, path_sys, paths()), k);
    return vec3f(solved[o], solved[o + 1u], solved[o + 2u]);
}
// Index of A_jk (j ≤ k) in the packed upper triangle.
fn a_index(j: u32, k: u32) -> u32 { return sums_a_index(n_tech(), j, k); }
fn b_index(k: u32) -> u32 { return sums_b_index(n_tech(), k); }

// Optimal-MIS sums of this invocation's camera samples (one pixel), added to
// the pixel's sums once per dispatch (`flush_optimal`) instead of once per
// record: the reduction before the global atomics. Indices are loop
// constants once N is fixed, so these stay in registers — provided every loop
// over them has constant bounds: a loop `for k = j..N` is not unrolled (its
// trip count is not constant until the outer loop is), and one indirect
// access puts the whole array in scratch memory, per lane, on software
// rasterisers (+27 % instructions per sample on lavapipe). Hence `for k =
// 0..N` with `if (k >= j)`.
// Only A and b are kept: every record's weights satisfy Σ_k n_k W_k = S Σ_k
// n_k p_k = 1, so Σ W_j = Σ_k n_k A_jk and Σ f S = Σ_j n_j b_j — sums of
// non-negative terms (no cancellation). The pixel's sums have no slots for
// them: the solve pass and the host (`layout::optimal_sums`) form them from
// A and b, which spares the flush 3 + N per-lane read-modify-writes and the
// buffer 12 + 4N bytes per pixel.
var<private> acc_a: array<f32, 36>;
var<private> acc_b: array<vec3f, 8>;

// The path's state at its current vertex (paths(); twin of
// src/reference/paths.rs): the throughput β, the vertex's first random
// dimension (util::rng::vertex_dim), its optimal system (0-based), and the
// continuation the BSDF technique's first sample leaves (`path_continue`).
var<private> path_beta: vec3f;
var<private> path_vertex: u32;
var<private> path_dim: u32;
var<private> path_sys: u32;
var<private> cont_taken: bool;
var<private> cont_ok: bool;
var<private> cont_wi: vec3f;
var<private> cont_w: vec3f;
var<private> cont_hit: Hit;

// Index of A_jk (j ≤ k) in the packed upper triangle, relative to its start.
fn packed(j: u32, k: u32) -> u32 { return a_index(j, k) - a_index(0u, 0u); }

// Optimal MIS sums of one technique sample: A = Σ W Wᵀ and b = Σ f S W with
// S = 1/Σ n_k p_k and W = S p. Branch-free: software rasterisers run both
// sides of a branch under a mask, paying blends for every accumulator
// written inside, and most records (f = 0: failed, occluded, a BSDF ray that
// hit no emitter) would skip nothing on a lane that has f ≠ 0. A record whose
// pdfs sum to 0 or overflow adds nothing (S = 0).
fn accumulate_record(f: vec3f, p: array<f32, 8>) {
    if (HAS_ALLOCATION) {
        accumulate_allocated(f, p);
        return;
    }
    accumulate_sums(f, p);
}

// Adaptive allocation: W̃ = S p masked where n_k = 0 (src/mis/allocated.rs;
// S is the same, those p_k having weight 0 in it).
fn accumulate_allocated(f: vec3f, p_in: array<f32, 8>) {
    var p = p_in;
    for (var k = 0u; k < n_tech(); k++) { if (technique_count(k) == 0u) { p[k] = 0.0; } }
    accumulate_sums(f, p);
}

// A and b of one record.
fn accumulate_sums(f: vec3f, p: array<f32, 8>) {
    let n = n_tech();
    var d = 0.0;
    for (var k = 0u; k < n; k++) { d += f32(technique_count(k)) * p[k]; }
    let s = select(0.0, 1.0 / d, d > 0.0 && d < 3.0e38);
    let fs = f * s;
    for (var j = 0u; j < n; j++) {
        let wj = s * p[j];
        for (var k = 0u; k < n; k++) {
            if (k >= j) { acc_a[packed(j, k)] += wj * (s * p[k]); }
        }
        acc_b[j] += fs * wj;
    }
}

fn flush_optimal(base: u32) {
    let n = n_tech();
    for (var j = 0u; j < n; j++) {
        let bi = base + b_index(j);
        sum_add(bi, acc_b[j].x);
        sum_add(bi + 1u, acc_b[j].y);
        sum_add(bi + 2u, acc_b[j].z);
        for (var k = 0u; k < n; k++) {
            if (k >= j) { sum_add(base + a_index(j, k), acc_a[packed(j, k)]); }
        }
    }
    // Direct light: this invocation's camera samples all drew its pixel's
    // counts (paths flush each vertex's group: `flush_vertex`).
    if (HAS_ALLOCATION) { if (!paths()) { flush_allocated(base, 0u, f32(params.spp)); } }
}

// [Σ f S (3), Σ W̃ (N), M_k (N)] of optimal system `sys` of the pixel at
// `base` (none in a fixed render or without A and b: alloc.x = 0): `groups`
// groups drew the current counts. The pixel's sums keep Σ f S and Σ W̃
// apart from A and b (the counts change between dispatches), but within
// one invocation every record of a system drew the same counts, so its
// Σ W̃_j = Σ_k n_k A_jk and Σ f S = Σ_j n_j b_j, as in a fixed render
// (`acc_a`'s comment): formed here, not per record.
fn flush_allocated(base: u32, sys: u32, groups: f32) {
    let n = n_tech();
    let o = base + sums_allocated_index(params.alloc.x, n, sys);
    if (params.alloc.x != 0u) {
        var fs = vec3f(0.0);
        for (var j = 0u; j < n; j++) {
            let nj = f32(technique_count(j));
            fs += nj * acc_b[j];
            var w = 0.0;
            for (var k = 0u; k < n; k++) {
                let nk = f32(technique_count(k));
                if (k >= j) { w += nk * acc_a[packed(j, k)]; } else { w += nk * acc_a[packed(k, j)]; }
            }
            sum_add(o + 3u + j, w);
            sum_add(o + 3u + n + j, select(0.0, groups, technique_count(j) > 0u));
        }
        sum_add(o, fs.x);
        sum_add(o + 1u, fs.y);
        sum_add(o + 2u, fs.z);
    }
}

// Paths: a system's A_jk is at system_base(sys) + a_index(j, k), its b_j at
// system_base(sys) + b_index(j); every system counts its vertex groups G at
// groups_index(sys) (shaders/pixel_layout.wgsl; the path block at params.path.z).
fn system_base(base: u32, sys: u32) -> u32 { return sums_system_base(base, params.path.z, params.path.w, sys); }
fn groups_index(base: u32, sys: u32) -> u32 { return sums_groups_index(base, params.path.z, params.path.w, sys); }

// --aov sums of a record of technique i (src/pixel_layout.rs): technique i's
// own estimate f / (n_i p_i) and its optimal-weight statistics.
fn accumulate_aov(base: u32, i: u32, f: vec3f, p: array<f32, 8>) {
    let n = n_tech();
    let ni = f32(technique_count(i));
    let fl = luminance(f);
    if (fl <= 0.0 || !(p[i] > 0.0)) { return; }
    let img = base + sums_technique_image_index(n, i);
    let c = f / (ni * p[i]);
    sum_add(img, c.x);
    sum_add(img + 1u, c.y);
    sum_add(img + 2u, c.z);
    var d = 0.0;
    for (var k = 0u; k < n; k++) { d += f32(technique_count(k)) * p[k]; }
    let w = ni * p[i] / d;
    let ws = base + sums_weight_stats_index(n, i);
    sum_add(ws, 1.0);
    sum_add(ws + 1u, w);
    sum_add(ws + 2u, p[i] / fl);
    for (var k = 0u; k < n; k++) { sum_add(ws + 3u + k, w * p[k] / fl); }
}

// A camera sample without a surface to shade: each of its Σn technique samples
// has p_k = 1 for all k, so W_k = 1/Σn: A_jk += 1/Σn (and Σ W_k += 1, which
// the flush derives from A).
fn accumulate_miss() {
    if (HAS_ALLOCATION) {
        accumulate_miss_allocated();
        return;
    }
    let n = n_tech();
    let inv = 1.0 / f32(params.n_samples);
    for (var j = 0u; j < n; j++) {
        for (var k = 0u; k < n; k++) { if (k >= j) { acc_a[packed(j, k)] += inv; } }
    }
}

// Adaptive allocation: only the techniques drawn (W̃ masked; Σ W̃_j += 1).
fn accumulate_miss_allocated() {
    let n = n_tech();
    let inv = 1.0 / f32(samples_per_camera_sample());
    for (var j = 0u; j < n; j++) {
        if (technique_count(j) == 0u) { continue; }
        for (var k = 0u; k < n; k++) { if (k >= j && technique_count(k) > 0u) { acc_a[packed(j, k)] += inv; } }
    }
}

// Progressive estimator: a record's part of Eq. 16 with the previous α,
// (f − α·p) S; with adaptive allocation only the techniques drawn enter
// α·p (W̃ masked, src/mis/allocated.rs).
fn progressive_term(pixel: u32, f: vec3f, p: array<f32, 8>) -> vec3f {
    let n = n_tech();
    var d = 0.0;
    var ap = vec3f(0.0);
    for (var k = 0u; k < n; k++) {
        d += f32(technique_count(k)) * p[k];
        var used = p[k] != 0.0;
        if (HAS_ALLOCATION) { used = used && technique_count(k) > 0u; }
        if (used) { ap += alpha_at(pixel, k) * p[k]; }
    }
    if (!(d > 0.0)) { return vec3f(0.0); }
    return (f - ap) / d;
}

// Σ α of the vertex's system (adaptive allocation: the techniques drawn).
fn sum_alpha(pixel: u32) -> vec3f {
    var a = vec3f(0.0);
    for (var k = 0u; k < n_tech(); k++) {
        if (HAS_ALLOCATION) { if (technique_count(k) == 0u) { continue; } }
        a += alpha_at(pixel, k);
    }
    return a;
}

struct Shading {
    // The shading point: the hit, or Hanika's point above it (`lifted`).
    x: vec3f,
    // The technique samples' ray origin, x offset along n (shaders/ray_origin.wgsl).
    ro: RayOrigin,
    // The pixel's key for random numbers (its index in the whole image).
    key: u32,
    // The shading normal (shaders/normals.wgsl): the BSDF's frame and cosine.
    n: vec3f,
    // The geometric normal on wo's side: the ray offset; a direction below
    // it is a failed sample (no light through surfaces).
    ng: vec3f,
    wo: vec3f,
    bsdf: Bsdf,
    // x is the hit lifted by shaders/normals.wgsl's `terminator_lift`:
    // directions below the facet the shading hemisphere admits carry
    // light, traced without skipping the triangle (twin of Shading::lifted).
    lifted: bool,
}

// The radiance material mi of triangle tri emits at bary, toward its front
// side, or either side when double-sided.
fn emission(mi: u32, tri: u32, bary: vec2f, front: bool, double_sided: bool) -> vec3f {
    var e = material_emissive(mi);
    if (all(e == vec3f(0.0)) || !(front || double_sided)) { return vec3f(0.0); }
    if (HAS_TEXTURES) {
        let tex = materials_at(mi).tex.z;
        if (tex != NONE) { e *= texture_sample(tex, surface_uv(tri, bary)).xyz; }
    }
    return e;
}

// The material mi (its mrsd word already read) at a surface point of
// triangle tri, textures applied.
fn shading_bsdf(mi: u32, mrsd: vec4f, tri: u32, bary: vec2f) -> Bsdf {
    var base = material_base(mi);
    var metallic = mrsd.x;
    var roughness = mrsd.y;
    if (HAS_TEXTURES) {
        let tex = materials_at(mi).tex;
        if (tex.x != NONE || tex.y != NONE) {
        let uv = surface_uv(tri, bary);
        for (var k = 0u; k < 2u; k++) {
            let id = tex[k];
            if (id == NONE) { continue; }
            let t = texture_sample(id, uv);
            if (k == 0u) { base *= t.xyz; } else { roughness *= t.y; metallic *= t.z; }
        }
        }
    }
    let r = clamp(roughness, 0.0, 1.0);
    return Bsdf(clamp(base, vec3f(0.0), vec3f(1.0)), clamp(metallic, 0.0, 1.0), max(r * r, ALPHA_MIN), clamp(mrsd.z, 0.0, 1.0));
}

// A direction below the geometric surface: with shading normals, one the
// shading hemisphere admits can still point into the surface (but not from
// a lifted point: the shadow terminator).
fn below_surface(sh: Shading, wi: vec3f) -> bool {
    return HAS_NORMALS && dot(sh.ng, wi) <= 0.0 && !sh.lifted;
}

// Whether a sample toward wi can carry light at a rough interface
// (shaders/transmission.wgsl): on either side of the surface, the same
// side of the shading and the geometric normal (twin of Shading::admits;
// elsewhere: above both, `below_surface` and the shading cosine).
fn rough_admits(sh: Shading, wi: vec3f) -> bool {
    let cn = dot(sh.n, wi);
    let cg = dot(sh.ng, wi);
    return cn != 0.0 && cg != 0.0 && (cn > 0.0) == (cg > 0.0);
}

// The normal light selection sees (none at a rough interface: light
// arrives from both sides).
fn light_normal(sh: Shading) -> vec3f {
    if (HAS_TRANSMISSION) { if (rough_on()) { return vec3f(0.0); } }
    return sh.n;
}

// The origin of rays leaving x toward d: through the surface when d
// points below it at a rough interface; from a lifted x without skipping
// its triangle (twin of Shading::origin_toward and skip_toward).
fn origin_toward(sh: Shading, d: vec3f) -> RayOrigin {
    if (HAS_TRANSMISSION) { if (rough_on() && dot(sh.ng, d) < 0.0) { return through_origin(sh); } }
    if (HAS_NORMALS) { if (sh.lifted && dot(sh.ng, d) <= 0.0) { return ray_origin(sh.ro.o, NONE); } }
    return sh.ro;
}

// Heuristic weights: the weighted contribution w_i f / (n_i p_i) of a record.
fn heuristic_contribution(i: u32, f: vec3f, p: array<f32, 8>) -> vec3f {
    if (all(f == vec3f(0.0))) { return vec3f(0.0); }
    var d = 0.0;
    var c = 0.0;
    if (weighting() == WEIGHT_POWER) {
        for (var k = 0u; k < n_tech(); k++) {
            let q = f32(technique_count(k)) * p[k];
            d += q * q;
        }
        var pi = 0.0;
        for (var k = 0u; k < n_tech(); k++) { if (k == i) { pi = p[k]; } }
        c = f32(technique_count(i)) * pi / d;
    } else {
        for (var k = 0u; k < n_tech(); k++) {
            d += f32(technique_count(k)) * p[k];
        }
        c = 1.0 / d;
    }
    if (!(d > 0.0) || !(c < 3.0e38)) { return vec3f(0.0); }
    return f * c;
}

// What a technique draws from the shading point (each family's
// `X_technique_sample`): a direction, the ray that tests it from sh.ro (its
// direction d, scaled to the point for a point, its extent, and whether any
// hit ends it: a shadow ray), and for a light technique the emitter point.
struct Draw {
    wi: vec3f,
    d: vec3f,
    tmax: f32,
    shadow: bool,
    // A shadow ray's end triangle, which never occludes it (NONE: none).
    dst: u32,
    failed: bool,
    lp: LightPoint,
}

// Where a technique's ray lands (each family's `X_technique_landing`): an
// emitter point (tri ≠ NONE; whether it emits toward x is the caller's
// test), the environment (the ray left the scene), or nothing (failed).
struct Landing {
    failed: bool,
    to_env: bool,
    tri: u32,
    bary: vec2f,
    y: vec3f,
    g: Tri,
}

// Technique sample j of a camera sample (technique ti, tag `tag`) from the
// shading point: its record (f, p_1..p_N) goes to the estimator; returns what
// it adds to the pixel's estimate sum (heuristic weights or the progressive
// Eq. 16 term). The families' units (bsdf.wgsl, light.wgsl, env.wgsl) draw
// the sample, say where it lands and give each technique's pdf there,
// through the generated `technique_*` switches (src/gpu/wgsl_prelude.rs);
// with the tag a constant only its own sampling code remains.
fn technique_sample(sh: Shading, pixel: u32, smp: u32, j: u32, ti: u32, tag: u32) -> vec3f {
    let base = pixel * params.stride;
    let dim = select(2u, path_dim, paths()) + 4u * j;
    let u = vec4f(rand(params.seed, sh.key, smp, dim), rand(params.seed, sh.key, smp, dim + 1u),
                  rand(params.seed, sh.key, smp, dim + 2u), rand(params.seed, sh.key, smp, dim + 3u));
    let dr = technique_draw(tag, sh, u);
    var hit = Hit(dr.tmax, NONE, vec2f(0.0));
    if (!dr.failed) { hit = trace_through(origin_toward(sh, dr.d), dr.d, dr.tmax, dr.shadow, dr.dst); }
    // Paths continue from the BSDF technique's first sample.
    if (paths() && tag == BSDF_TAG && !cont_taken) { path_continue(sh, dr, hit); }
    let land = technique_landing(tag, sh, dr, hit);
    let wi = dr.wi;
    var le = vec3f(0.0);
    if (land.to_env) {
        le = env_radiance(wi);
    } else if (land.tri != NONE && !land.failed) {
        let front = dot(cross(land.g.e1, land.g.e2), wi) < 0.0;
        le = emitter_radiance(land.g, land.tri, land.bary, front);
    }
    // The record (f, p_1..p_N). A sample that lands on no emitter radiating
    // toward x and not on a lit part of the environment (le = 0: failed, a
    // light sample's back face, a BSDF ray that hit a non-emitter, or left a
    // scene without a map) is the failed record p = e_i, f = 0: no light or
    // env technique has density there and the one BSDF technique's p_i
    // cancels in W = S p = e_i / n_i, so its pdf and f need not be formed.
    var p: array<f32, 8>;
    var f = vec3f(0.0);
    if (land.failed || all(le == vec3f(0.0))) {
        // Constant indices only (the loop unrolls): a private array indexed
        // by a variable lives in scratch memory on software rasterisers.
        for (var k = 0u; k < n_tech(); k++) { if (k == ti) { p[k] = 1.0; } }
    } else {
        f = bsdf_eval(sh.bsdf, sh.n, sh.wo, wi) * le * dot(sh.n, wi);
        // Through a rough interface the cosine is negative (f ≥ 0 there).
        if (HAS_TRANSMISSION) { if (rough_on()) { f = abs(f); } }
        if (paths()) { f *= path_beta; }
        for (var k = 0u; k < n_tech(); k++) { p[k] = technique_pdf(technique_tag(k), sh, wi, land); }
    }
    if (HAS_PILOT) { accumulate_moments(ti, f, p); }
    if (optimal_sums()) {
        accumulate_record(f, p);
        // The AOV sums are the camera hit's (vertex 1).
        if (HAS_AOV && params.aov != 0u && (!paths() || path_vertex == 1u)) { accumulate_aov(base, ti, f, p); }
        if (progressive()) { return progressive_term(pixel, f, p); }
        return vec3f(0.0);
    }
    return heuristic_contribution(ti, f, p);
}

// The n_k samples of technique k (a constant), numbered from j; returns j
// after them. Each call site is an inlined copy holding only technique k's
// sampling code: software rasterisers run every branch under a mask, so a
// single loop over techniques would pay for every technique's code each time.
// With n_k fixed at pipeline build (TECH_COUNT_k), one sample is one copy
// without a loop: a loop is a real loop on software rasterisers even when
// it runs once (its mask bookkeeping, and the values live across it).
fn technique_samples(sh: Shading, pixel: u32, smp: u32, j0: u32, k: u32, total: ptr<function, vec3f>) -> u32 {
    let n = technique_count(k);
    if (counts_fixed() && n == 1u) {
        *total += technique_sample(sh, pixel, smp, j0, k, technique_tag(k));
        return j0 + 1u;
    }
    var j = j0;
    if (n > 0u) {
        loop {
            *total += technique_sample(sh, pixel, smp, j, k, technique_tag(k));
            j++;
            if (j - j0 >= n) { break; }
        }
    }
    return j;
}

// A shading vertex's own light, added to *total: what the light types no
// technique samples add (the generated `delta_lights`), then what its
// technique samples add; the optimal sums go to the private accumulators.
fn vertex_samples(sh: Shading, pixel: u32, smp: u32, total: ptr<function, vec3f>) {
    if (HAS_PILOT) { count_vertex_moments(); }
    if (HAS_DELTA_LIGHTS) {
        if (paths()) { *total += path_beta * delta_lights(sh); } else { *total += delta_lights(sh); }
    }
    if (N_TECHNIQUES == 0u) {
        // Any technique set: one loop over the Σ n_i samples in technique order.
        var ti = 0u;
        var left = technique_count(0u);
        let total_samples = samples_per_camera_sample();
        for (var j = 0u; j < total_samples; j++) {
            while (left == 0u) {
                ti++;
                left = technique_count(ti);
            }
            left--;
            *total += technique_sample(sh, pixel, smp, j, ti, technique_tag(ti));
        }
    } else {
        var j = technique_samples(sh, pixel, smp, 0u, 0u, total);
        if (N_TECHNIQUES > 1u) { j = technique_samples(sh, pixel, smp, j, 1u, total); }
        if (N_TECHNIQUES > 2u) { j = technique_samples(sh, pixel, smp, j, 2u, total); }
        if (N_TECHNIQUES > 3u) { j = technique_samples(sh, pixel, smp, j, 3u, total); }
        if (N_TECHNIQUES > 4u) { j = technique_samples(sh, pixel, smp, j, 4u, total); }
        if (N_TECHNIQUES > 5u) { j = technique_samples(sh, pixel, smp, j, 5u, total); }
        if (N_TECHNIQUES > 6u) { j = technique_samples(sh, pixel, smp, j, 6u, total); }
        if (N_TECHNIQUES > 7u) { j = technique_samples(sh, pixel, smp, j, 7u, total); }
    }
}

// The shading frame at a surface hit of ray direction d, seen from its front
// or a double-sided material's back (mrsd: the material's word).
fn shading_at(hit: Hit, g: Tri, d: vec3f, front: bool, mrsd: vec4f, key: u32) -> Shading {
    var sh: Shading;
    let ng = normalize(cross(g.e1, g.e2));
    sh.key = key;
    sh.x = g.p0 + g.e1 * hit.bary.x + g.e2 * hit.bary.y;
    sh.ng = select(-ng, ng, front);
    sh.wo = -d;
    let vn = vertex_normals(hit.tri);
    sh.n = shading_normal(vn, hit.tri, hit.bary, sh.ng, sh.wo, g.material);
    // Off the plane by the point's float error along ng (twin of
    // util::geometry::ray_offset): 0 in a coordinate where both edges are
    // 0 (x + 0·u is exact). Traces skip the triangle the rays leave; ray
    // queries cannot, and start off it by the conservative bound instead.
    let m = abs(g.p0) + abs(g.e1) + abs(g.e2);
    var off = params.ray_offset * max(m.x, max(m.y, m.z));
    if (TRACE_SKIPS_SOURCE) {
        let err = select(vec3f(0.0), POINT_ERROR_REL * m, (g.e1 != vec3f(0.0)) | (g.e2 != vec3f(0.0)));
        off = dot(abs(sh.ng), err);
    }
    // The shadow terminator (not at transmitting surfaces: their rays cross
    // them); a lift within its own float error is none (util::normals::lift_floor).
    sh.lifted = false;
    if (HAS_NORMALS) {
        let lift = terminator_lift(vn, g, hit.bary, sh.ng);
        var opaque = true;
        if (HAS_TRANSMISSION) { opaque = !material_transmits(g.material); }
        if (opaque && dot(lift, sh.ng) > 2.0 * POINT_ERROR_REL * dot(abs(sh.ng), abs(g.e1) + abs(g.e2))) {
            sh.x += lift;
            sh.lifted = true;
        }
    }
    sh.ro = ray_origin(sh.x + sh.ng * off, hit.tri);
    sh.bsdf = shading_bsdf(g.material, mrsd, hit.tri, hit.bary);
    if (HAS_SPECULAR_COLOR) { sh.bsdf.specular = clamp(mrsd.z * specular_at(g.material, hit.tri, hit.bary), 0.0, 1.0); }
    if (HAS_CLEARCOAT) { coat_at(g.material, hit.tri, hit.bary, vn, sh.ng, sh.wo); }
    if (HAS_TRANSMISSION) { interface_at(&sh, g.material, hit, front, off); }
    return sh;
}

// One camera sample: what it adds to the pixel's estimate sum — emission seen
// directly, plus the camera hit's own light (`vertex_samples`) or, for
// paths, every vertex's (`path`).
fn camera_sample(px: u32, py: u32, smp: u32, cam: vec3f) -> vec3f {
    // `pixel` indexes this render's buffers (the tile), `key` the whole image.
    let pixel = py * params.width + px;
    let ix = px + params.tile.x;
    let iy = py + params.tile.y;
    let key = iy * params.tile.z + ix;
    let jit = vec2f(rand(params.seed, key, smp, 0u), rand(params.seed, key, smp, 1u));
    let sx = ((f32(ix) + jit.x) / f32(params.tile.z)) * 2.0 - 1.0;
    let sy = 1.0 - ((f32(iy) + jit.y) / f32(params.tile.w)) * 2.0;
    let d = normalize(params.cam_fwd + params.cam_right * sx + params.cam_up * sy);
    let hit = trace(cam, d, 3.0e38, false);
    // The first hit: emission seen directly, then the shading frame. A
    // camera ray that leaves the scene sees the environment.
    if (hit.tri == NONE) {
        if (optimal_sums()) {
            if (paths()) { path_ended(pixel * params.stride, 1u); } else { accumulate_miss(); }
        }
        let le = env_radiance(d);
        if (HAS_PILOT) { camera_emission(luminance(le)); }
        return le;
    }
    let tri = hit.tri;
    let g = tri_at(tri);
    let c = cross(g.e1, g.e2);
    let front = dot(c, d) < 0.0;
    let mrsd = material_mrsd(g.material);
    var total = emission(g.material, tri, hit.bary, front, mrsd.w != 0.0);
    if (HAS_PILOT) { camera_emission(luminance(total)); }
    if (!front && mrsd.w == 0.0 && !(HAS_TRANSMISSION && material_transmits(g.material))) {
        if (optimal_sums()) {
            if (paths()) { path_ended(pixel * params.stride, 1u); } else { accumulate_miss(); }
        }
        return total;
    }
    let sh = shading_at(hit, g, d, front, mrsd, key);
    if (paths()) { return total + path(sh, pixel, smp); }
    // Direct light at a transmitting interface: its own sample's emission.
    if (HAS_TRANSMISSION) {
        if (interface_chosen(sh, smp, 1u)) {
            if (optimal_sums()) { accumulate_miss(); }
            return total + interface_step(sh, smp, 1u);
        }
    }
    if (progressive()) { total += sum_alpha(pixel); }
    vertex_samples(sh, pixel, smp, &total);
    return total;
}

// The workgroup shape of the adapter class (src/gpu/workgroup.rs).
override WG_X: u32 = 8u;
override WG_Y: u32 = 8u;
@compute @workgroup_size(WG_X, WG_Y, 1)
fn sample_pass(@builtin(global_invocation_id) gid: vec3u) {
    let py = gid.y + params.row0;
    if (gid.x >= params.width || gid.y >= params.rows || py >= params.height || gid.z >= params.slices) { return; }
    var sum = vec3f(0.0);
    // Adaptive allocation: this pixel's counts (an exact f32 in its solved values).
    if (HAS_ALLOCATION) {
        if (counts_allocated()) {
            alloc_word = u32(solved[(py * params.width + gid.x) * params.solved_stride + params.alloc.w]);
            alloc_counts = vertex_counts(1u);
        }
    }
    let first = params.sample_base + gid.z * params.spp;
    // The camera position read once, not per sample: a value the compiler
    // sees is loop-invariant, so with the geometry in the kernel the camera
    // ray's per-triangle terms in the origin are computed once per invocation.
    let cam = params.cam_pos;
    // Exit tested at the bottom (see `descend` in bvh.wgsl).
    if (params.spp > 0u) {
        var s = 0u;
        loop {
            let e = camera_sample(gid.x, py, first + s, cam);
            if (HAS_PILOT) { end_camera_moments(); }
            // A non-finite sample would poison the pixel forever: drop it.
            if (all(e == e) && all(abs(e) < vec3f(3.0e38))) { sum += e; }
            s++;
            if (s >= params.spp) { break; }
        }
    }
    let base = (py * params.width + gid.x) * params.stride;
    // Paths keep each vertex's sums per optimal system (`flush_vertex`).
    if (optimal_sums()) { if (paths()) { flush_paths(base); } else { flush_optimal(base); } }
    if (HAS_PILOT) { flush_moments(base); }
    sum_add(base, sum.x);
    sum_add(base + 1u, sum.y);
    sum_add(base + 2u, sum.z);
    sum_add(base + SUM_COUNT, f32(params.spp));
}

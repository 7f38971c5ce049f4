// Paths beyond direct light (the `paths` feature, --max-depth ≠ 2): the
// vertex loop and its sums, composed only into kernels that render paths
// (shaders/paths_none.wgsl otherwise): a direct-light kernel carrying it,
// even switched off by HAS_PATHS, cost lavapipe a second inlined copy of
// every technique's sampling code to compile (+1 s per pipeline; issue 43).
// The path state (path_beta, path_vertex, ...) is in sample_pass.wgsl.

// Paths: the vertex's sums go to its system at the end of the vertex (the
// next vertex may belong to another), and the private sums start afresh.
fn flush_vertex(base: u32, sys: u32) {
    let sb = system_base(base, sys);
    flush_optimal(sb);
    sum_add(groups_index(base, sys), 1.0);
    for (var j = 0u; j < 8u; j++) { acc_b[j] = vec3f(0.0); }
    for (var j = 0u; j < 36u; j++) { acc_a[j] = 0.0; }
    // Adaptive allocation: the group's Σ f S, Σ W̃ and M_k.
    if (HAS_ALLOCATION) {
        flush_allocated(base, sys, 1.0);
        for (var j = 0u; j < 8u; j++) { acc_w[j] = 0.0; }
        acc_fs = vec3f(0.0);
    }
}

// Paths: a path that ended before vertex k (1-based) gives every system it
// did not reach, k … params.path.y, the camera-miss group (as
// `accumulate_miss`), so each counts every camera sample.
fn path_ended(base: u32, k: u32) {
    if (HAS_ALLOCATION) {
        path_ended_allocated(base, k);
        return;
    }
    let n = n_tech();
    let inv = 1.0 / f32(params.n_samples);
    for (var sys = k - 1u; sys < params.path.y; sys++) {
        let sb = system_base(base, sys);
        for (var j = 0u; j < n; j++) {
            for (var q = 0u; q < n; q++) { if (q >= j) { sum_add(sb + a_index(j, q), inv); } }
        }
        sum_add(groups_index(base, sys), 1.0);
    }
}

// Adaptive allocation: each unreached system's group drawn with the
// counts of its (first) vertex: only the techniques drawn (W̃ masked),
// Σ W̃_j += 1 and M_j += 1 for each (as `accumulate_miss_allocated`).
fn path_ended_allocated(base: u32, k: u32) {
    let n = n_tech();
    for (var sys = k - 1u; sys < params.path.y; sys++) {
        let sb = system_base(base, sys);
        alloc_counts = vertex_counts(sys + 1u);
        let inv = 1.0 / f32(samples_per_camera_sample());
        let o = base + sums_allocated_index(params.alloc.x, n, sys);
        for (var j = 0u; j < n; j++) {
            if (technique_count(j) == 0u) { continue; }
            for (var q = 0u; q < n; q++) { if (q >= j && technique_count(q) > 0u) { sum_add(sb + a_index(j, q), inv); } }
            if (params.alloc.x != 0u) {
                sum_add(o + 3u + j, 1.0);
                sum_add(o + 3u + n + j, 1.0);
            }
        }
        sum_add(groups_index(base, sys), 1.0);
    }
}

// Whether the vertex's counts draw a BSDF sample to continue from.
fn vertex_draws_bsdf() -> bool {
    var has = false;
    for (var k = 0u; k < n_tech(); k++) { if (technique_tag(k) == BSDF_TAG && technique_count(k) > 0u) { has = true; } }
    return has;
}

// Paths: the next vertex from x along a BSDF sample dr whose ray found
// `hit`, and its weight f cos / p (the BSDF's own pdf); the path ends when
// the sample failed, left the scene or has no weight (cont_ok false).
fn path_continue(sh: Shading, dr: Draw, hit: Hit) {
    cont_taken = true;
    let pdf = bsdf_pdf(sh.bsdf, sh.n, sh.wo, dr.wi);
    let cos = dot(sh.n, dr.wi);
    cont_w = bsdf_eval(sh.bsdf, sh.n, sh.wo, dr.wi) * (cos / pdf);
    cont_ok = !dr.failed && hit.tri != NONE && pdf > 0.0 && cos > 0.0 && all(abs(cont_w) < vec3f(3.0e38));
    cont_wi = dr.wi;
    cont_hit = hit;
}

// Paths (twin of src/reference/paths.rs): from the camera hit, vertex k = 1 …
// D − 1 draws its technique samples with f × β_k into system
// min(k, params.path.y), then continues from the BSDF technique's first
// sample (or a BSDF sample of its own when the set has none: dimensions
// after the vertex's technique samples), with Russian roulette from vertex
// params.path.x on. Emission a continuation reaches is never added: it is
// that sample's record at vertex k.
fn path(sh0: Shading, pixel: u32, smp: u32) -> vec3f {
    let base = pixel * params.stride;
    var sh = sh0;
    var total = vec3f(0.0);
    path_beta = vec3f(1.0);
    // A set without BSDF sampling continues with a sample of its own (so
    // does a vertex whose allocated counts draw none).
    var own_continuation = !set_has_bsdf();
    var k = 1u;
    loop {
        if (k > params.last_vertex) {
            // D = 1: the camera hit is not shaded.
            if (optimal_sums()) { path_ended(base, k); }
            break;
        }
        path_vertex = k;
        path_sys = min(k, params.path.y) - 1u;
        if (HAS_ALLOCATION) {
            if (counts_allocated()) {
                alloc_counts = vertex_counts(k);
                own_continuation = !vertex_draws_bsdf();
            }
        }
        path_dim = 2u + (k - 1u) * 4u * (params.n_samples + 1u);
        cont_taken = false;
        cont_ok = false;
        if (progressive()) { total += sum_alpha(pixel); }
        vertex_samples(sh, pixel, smp, &total);
        if (optimal_sums()) { flush_vertex(base, path_sys); }
        if (k >= params.last_vertex) { break; }
        let cdim = path_dim + 4u * params.n_samples;
        if (own_continuation) {
            let u = vec4f(rand(params.seed, sh.key, smp, cdim), rand(params.seed, sh.key, smp, cdim + 1u), rand(params.seed, sh.key, smp, cdim + 2u), 0.0);
            let dr = bsdf_technique_sample(sh, BSDF_TAG, u);
            var hit = Hit(dr.tmax, NONE, vec2f(0.0));
            if (!dr.failed) { hit = trace_from(sh.ro, dr.d, dr.tmax, false); }
            path_continue(sh, dr, hit);
        }
        var alive = cont_ok;
        var g: Tri;
        var front = false;
        var mrsd = vec4f(0.0);
        if (alive) {
            g = tri_at(cont_hit.tri);
            front = dot(cross(g.e1, g.e2), cont_wi) < 0.0;
            mrsd = material_mrsd(g.material);
            alive = front || mrsd.w != 0.0;
        }
        if (alive) {
            path_beta *= cont_w;
            if (k >= params.path.x) {
                let q = min(max(path_beta.x, max(path_beta.y, path_beta.z)), 0.95);
                alive = rand(params.seed, sh.key, smp, cdim + 3u) < q;
                path_beta /= q;
            }
        }
        if (!alive) {
            if (optimal_sums()) { path_ended(base, k + 1u); }
            break;
        }
        sh = shading_at(cont_hit, g, cont_wi, front, mrsd, sh.key);
        k++;
    }
    return total;
}

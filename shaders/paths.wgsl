// Paths beyond direct light (the `paths` feature, --max-depth ≠ 2): the
// vertex loop and its sums, composed only into kernels that render paths
// (shaders/paths_none.wgsl otherwise): a direct-light kernel carrying it,
// even switched off by HAS_PATHS, cost lavapipe a second inlined copy of
// every technique's sampling code to compile (+1 s per pipeline; issue 43).
// The path state (path_beta, path_vertex, ...) is in sample_pass.wgsl.

// Paths: the sums of the first HELD optimal systems (the default's two:
// vertex 1 and the deeper vertices) are kept in registers over the
// invocation's camera samples and written once (`flush_paths`): on
// software rasterisers every sum written to the pixel is a per-lane
// read-modify-write, and writing each vertex's (fixed kernels at D = 5:
// 4 vertices per camera sample) took 30 % of a render. Systems beyond
// HELD (--optimal-vertices > 2) write every vertex's sums as it ends.
// `misses` counts the camera-miss groups (`path_ended`), expanded at the
// flush: the counts are the invocation's for every sample.
const HELD: u32 = 2u;
struct Held {
    a: array<f32, 36>,
    b: array<vec3f, 8>,
    groups: f32,
    misses: f32,
}
var<private> held0: Held;
var<private> held1: Held;

// The current vertex's sums (acc_a, acc_b)
// added to a held system's, then zeroed.
fn hold(h: ptr<private, Held>) {
    let n = n_tech();
    for (var j = 0u; j < n; j++) {
        for (var k = 0u; k < n; k++) { if (k >= j) { (*h).a[packed(j, k)] += acc_a[packed(j, k)]; } }
        (*h).b[j] += acc_b[j];
    }
    (*h).groups += 1.0;
    zero_current();
}

fn zero_current() {
    for (var j = 0u; j < 8u; j++) { acc_b[j] = vec3f(0.0); }
    for (var j = 0u; j < 36u; j++) { acc_a[j] = 0.0; }
}

// The current sums, `groups` groups of system `sys`, added to the pixel's
// (with allocation the groups' Σ f S, Σ W̃ and M_k), then zeroed.
fn store_current(base: u32, sys: u32, groups: f32) {
    flush_optimal(system_base(base, sys));
    sum_add(groups_index(base, sys), groups);
    if (HAS_ALLOCATION) { flush_allocated(base, sys, groups); }
    zero_current();
}

// The end of a vertex of system `sys`: its sums are one group.
fn flush_vertex(base: u32, sys: u32) {
    if (sys < HELD) {
        if (sys == 0u) { hold(&held0); } else { hold(&held1); }
    } else {
        store_current(base, sys, 1.0);
    }
}

// The current sums of one camera-miss group of system `sys` (as
// `accumulate_miss`, with the system's counts under allocation).
fn miss_group(sys: u32) {
    if (HAS_ALLOCATION) {
        if (counts_allocated()) { alloc_counts = vertex_counts(sys + 1u); }
    }
    accumulate_miss();
}

// Paths: a path that ended before vertex k (1-based) gives every system it
// did not reach, k … params.path.y, the camera-miss group, so each counts
// every camera sample. The current sums are zero between vertices.
fn path_ended(base: u32, k: u32) {
    for (var sys = k - 1u; sys < params.path.y; sys++) { system_missed(base, sys); }
}

// System `sys` gets one camera-miss group (a path that ended before it,
// or a transmitting interface's vertex).
fn system_missed(base: u32, sys: u32) {
    if (sys < HELD) {
        if (sys == 0u) { held0.misses += 1.0; } else { held1.misses += 1.0; }
    } else {
        miss_group(sys);
        store_current(base, sys, 1.0);
    }
}

// A held system's sums and its misses (one miss group's sums scaled by
// their number) added to the pixel's.
fn flush_held(base: u32, sys: u32, h: Held) {
    let n = n_tech();
    miss_group(sys);
    for (var j = 0u; j < n; j++) {
        for (var k = 0u; k < n; k++) { if (k >= j) { acc_a[packed(j, k)] = h.a[packed(j, k)] + h.misses * acc_a[packed(j, k)]; } }
        acc_b[j] = h.b[j];
    }
    store_current(base, sys, h.groups + h.misses);
}

// The invocation's end: the held systems' sums to the pixel's (one
// inlined copy of the flush for both).
fn flush_paths(base: u32) {
    for (var sys = 0u; sys < min(params.path.y, HELD); sys++) {
        var h = held1;
        if (sys == 0u) { h = held0; }
        flush_held(base, sys, h);
    }
}

// Whether the vertex's counts draw a BSDF sample to continue from (a
// constant once the tags and counts are fixed: whether the set has BSDF
// sampling).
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
    // A rough interface passes light below the surface (cos < 0);
    // Beer–Lambert when the segment ends on a volume's inside.
    if (HAS_TRANSMISSION) {
        if (rough_on()) {
            cont_w = abs(cont_w);
            cont_ok = !dr.failed && hit.tri != NONE && pdf > 0.0 && cos != 0.0 && all(cont_w < vec3f(3.0e38));
        }
        cont_w *= absorbed(hit, dr.wi);
        eta_scale_crossed(sh, dr.wi);
    }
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
    if (HAS_TRANSMISSION) { eta_scale_reset(); }
    // A set without BSDF sampling continues with a sample of its own (so
    // does a vertex whose allocated counts draw none).
    var own_continuation = !vertex_draws_bsdf();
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
        // A transmitting interface (shaders/transmission.wgsl): no
        // technique draws, the system gets the camera-miss group, the path
        // goes on by the interface's sample.
        // (Inside the constant branch, so that kernels without glass do not
        // carry it: tests/suite/speed_guard.rs.)
        var glass = false;
        if (HAS_TRANSMISSION) {
            glass = interface_chosen(sh, smp, k);
            if (glass) {
                if (optimal_sums()) { system_missed(base, path_sys); }
                total += path_beta * interface_step(sh, smp, k);
            }
        }
        if (!glass) {
            if (progressive()) { total += sum_alpha(pixel); }
            vertex_samples(sh, pixel, smp, &total);
            if (optimal_sums()) { flush_vertex(base, path_sys); }
        }
        if (k >= params.last_vertex) { break; }
        let cdim = path_dim + 4u * params.n_samples;
        if (own_continuation && !glass) {
            let u = vec4f(rand(params.seed, sh.key, smp, cdim), rand(params.seed, sh.key, smp, cdim + 1u), rand(params.seed, sh.key, smp, cdim + 2u), 0.0);
            let dr = bsdf_technique_sample(sh, BSDF_TAG, u);
            var hit = Hit(dr.tmax, NONE, vec2f(0.0));
            if (!dr.failed) { hit = trace_from(origin_toward(sh, dr.d), dr.d, dr.tmax, false); }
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
            alive = front || mrsd.w != 0.0 || (HAS_TRANSMISSION && material_transmits(g.material));
        }
        if (alive) {
            path_beta *= cont_w;
            if (k >= params.path.x) {
                var rr = max(path_beta.x, max(path_beta.y, path_beta.z));
                // β · η′² through glass (transmission.wgsl).
                if (HAS_TRANSMISSION) { rr *= eta_scale(); }
                let q = min(rr, 0.95);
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

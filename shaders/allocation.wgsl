// The pilot's moments of adaptive allocation (the `pilot` feature; twin of
// the f64 sums of src/mis/allocation.rs `EntryMoments`, which
// src/reference/allocation.rs sums per pixel and src/render/allocation.rs
// pools per tile): per menu entry e, [refused, Σ f² S / m, Σ f p_i S / m
// (N)] over the records with f ≠ 0 (luminance), S the drawn counts'
// 1/Σ n_k p_k, m = Σ n′_k p_k, and over every record with a density A's
// off-diagonal Σ p_i p_j S / m for the pairs i < j that e draws
// (mis::optimal_gain; N ≤ MAX_CROSS_TECHNIQUES). Composed only into the
// pilot's kernel (shaders/allocation_none.wgsl otherwise).
// Each allocation system's sums, [vertices, then N + 2 floats per entry],
// stay in registers: every index is a constant, each entry one inlined
// copy (`moment_entries`), so no array is indexed by a variable (one
// indirect access puts a whole private array in scratch memory, per lane,
// on software rasterisers: the pilot's kernel was 1.6× the cost per camera
// sample of the kernel after it). Paths keep vertex 1's (acc_mom) and the
// deeper vertices' (acc_mom_deep).
// After the entries, the same array holds the system's cross sums
// [cross_floats per entry] (`cross_slot`: 41 floats for two techniques,
// 57 for three, none for four).
var<private> acc_mom: array<f32, 91>;
var<private> acc_mom_deep: array<f32, 91>;

// Entry e's first cross sum in a system's private sums.
fn cross_slot(n: u32, e: u32) -> u32 {
    let entries = select(params.alloc.z, MENU_LEN, MENU_LEN > 0u);
    return moments_entry_index(n, entries) + e * cross_floats(n);
}

// Menu entry e's counts word: a constant in a kernel with MENU_LEN > 0
// (e a literal: `moment_entries`), else read from the parameters.
fn menu_word(e: u32) -> u32 {
    if (MENU_LEN == 0u) { return params.menu[e / 4u][e % 4u]; }
    switch (e) {
        case 0u: { return MENU_WORD_0; }
        case 1u: { return MENU_WORD_1; }
        case 2u: { return MENU_WORD_2; }
        case 3u: { return MENU_WORD_3; }
        case 4u: { return MENU_WORD_4; }
        case 5u: { return MENU_WORD_5; }
        case 6u: { return MENU_WORD_6; }
        case 7u: { return MENU_WORD_7; }
        case 8u: { return MENU_WORD_8; }
        case 9u: { return MENU_WORD_9; }
        case 10u: { return MENU_WORD_10; }
        case 11u: { return MENU_WORD_11; }
        case 12u: { return MENU_WORD_12; }
        case 13u: { return MENU_WORD_13; }
        case 14u: { return MENU_WORD_14; }
        default: { return 0u; }
    }
}

fn deeper_vertex() -> bool { return paths() && path_vertex >= 2u; }

// The camera's share of the variance (src/mis/camera_share.rs): each camera
// sample's emission seen Le, at vertex 1 its balance estimate F̂ and, per
// technique, the light estimated from each half of its samples (records
// alternating between the halves); per invocation, with G = Le + F̂, Σ G,
// Σ G², Σ Le (Le + 2 F̂) and per technique [Σ L̂_A L̂_B, camera samples]
// over the camera samples that drew it twice or more.
var<private> cam_fhat: f32;
var<private> cam_le: f32;
var<private> cam_a: array<f32, 4>;
var<private> cam_b: array<f32, 4>;
var<private> cam_half: array<bool, 4>;
var<private> acc_g: vec3f;
var<private> acc_pairs: array<f32, 8>;

// The emission a camera sample sees at its first hit or from the
// environment, counted up to a display's white (SEEN_EMISSION_MAX, from
// src/mis/camera_share.rs through the prelude).
fn camera_emission(le: f32) { cam_le = min(le, SEEN_EMISSION_MAX); }

// A vertex-1 record of technique ti (luminance fl, d = Σ n_k p_k).
fn share_record(ti: u32, fl: f32, p: array<f32, 8>, d: f32) {
    if (fl > 0.0 && d > 0.0) { cam_fhat += fl / d; }
    // Constant indices only (see technique_sample).
    for (var k = 0u; k < 4u; k++) {
        if (k == ti) {
            let y = select(0.0, fl / p[k], fl > 0.0 && p[k] > 0.0);
            if (cam_half[k]) { cam_b[k] += y; } else { cam_a[k] += y; }
            cam_half[k] = !cam_half[k];
        }
    }
}

// A camera sample ends (every one, whether its ray hit or not).
fn end_camera_moments() {
    let g = cam_le + cam_fhat;
    acc_g += vec3f(g, g * g, cam_le * (cam_le + 2.0 * cam_fhat));
    cam_fhat = 0.0;
    cam_le = 0.0;
    for (var k = 0u; k < 4u; k++) {
        let c = select(technique_count(k), word_count(vertex_counts(1u), k), counts_allocated());
        if (k < n_tech() && c >= 2u) {
            acc_pairs[2u * k] += cam_a[k] / f32((c + 1u) / 2u) * (cam_b[k] / f32(c / 2u));
            acc_pairs[2u * k + 1u] += 1.0;
        }
        cam_a[k] = 0.0;
        cam_b[k] = 0.0;
        cam_half[k] = false;
    }
}

// The current vertex's allocation system counts one more vertex.
fn count_vertex_moments() {
    if (deeper_vertex()) { acc_mom_deep[0] += 1.0; } else { acc_mom[0] += 1.0; }
}

// Entry e of a system's sums m (its cross sums included): with `at` = NONE, one
// record's moments added (fl its luminance, 0 for a record that only adds
// to the cross sums; d = Σ n_k p_k; branch-free); else the entry's sums
// added to the pixel's, whose system's first float is at `at` and first
// cross sum at `cross_at`.
fn moment_entry(m: ptr<private, array<f32, 91>>, e: u32, fl: f32, d: f32, p: array<f32, 8>, at: u32, cross_at: u32) {
    let n = n_tech();
    let o = moments_entry_index(n, e);
    let cf = cross_floats(n);
    let ec = cross_slot(n, e);
    if (at != NONE) {
        for (var k = 0u; k < n + 2u; k++) { sum_add(at + o + k, (*m)[o + k]); }
        for (var k = 0u; k < cf; k++) { sum_add(cross_at + e * cf + k, (*m)[ec + k]); }
        return;
    }
    let word = menu_word(e);
    var q = 0.0;
    for (var k = 0u; k < n; k++) { q += f32(word_count(word, k)) * p[k]; }
    let ok = q > 0.0;
    (*m)[o] += select(0.0, 1.0, !ok && fl > 0.0);
    let g = select(0.0, fl / (d * q), ok);
    (*m)[o + 1u] += g * fl;
    for (var k = 0u; k < n; k++) { (*m)[o + 2u + k] += g * p[k]; }
    // The pairs of MAX_CROSS_TECHNIQUES = 3 techniques written out: (0, 1),
    // and for three (0, 2), (1, 2).
    if (cf > 0u) {
        let h = select(0.0, 1.0 / (d * q), ok);
        let c0 = word_count(word, 0u) > 0u;
        let c1 = word_count(word, 1u) > 0u;
        let c2 = word_count(word, 2u) > 0u;
        (*m)[ec + cross_pair_index(n, 0u, 1u)] += select(0.0, h * p[0] * p[1], c0 && c1);
        if (cf > 1u) {
            (*m)[ec + cross_pair_index(n, 0u, 2u)] += select(0.0, h * p[0] * p[2], c0 && c2);
            (*m)[ec + cross_pair_index(n, 1u, 2u)] += select(0.0, h * p[1] * p[2], c1 && c2);
        }
    }
}

// `moment_entry` for every entry of the menu: one inlined copy each, the
// entry a literal.
fn moment_entries(m: ptr<private, array<f32, 91>>, fl: f32, d: f32, p: array<f32, 8>, at: u32, cross_at: u32) {
    if (MENU_LEN == 0u) {
        for (var e = 0u; e < params.alloc.z; e++) { moment_entry(m, e, fl, d, p, at, cross_at); }
        return;
    }
    moment_entry(m, 0u, fl, d, p, at, cross_at);
    if (MENU_LEN > 1u) { moment_entry(m, 1u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 2u) { moment_entry(m, 2u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 3u) { moment_entry(m, 3u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 4u) { moment_entry(m, 4u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 5u) { moment_entry(m, 5u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 6u) { moment_entry(m, 6u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 7u) { moment_entry(m, 7u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 8u) { moment_entry(m, 8u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 9u) { moment_entry(m, 9u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 10u) { moment_entry(m, 10u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 11u) { moment_entry(m, 11u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 12u) { moment_entry(m, 12u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 13u) { moment_entry(m, 13u, fl, d, p, at, cross_at); }
    if (MENU_LEN > 14u) { moment_entry(m, 14u, fl, d, p, at, cross_at); }
}

// A record's moments (records with no density add nothing; with f = 0,
// only to the cross sums, and only when two techniques have density: not
// the failed records, p = e_i).
fn accumulate_moments(ti: u32, f: vec3f, p: array<f32, 8>) {
    let n = n_tech();
    let fl = luminance(f);
    var d = 0.0;
    var dense = 0u;
    for (var k = 0u; k < n; k++) {
        d += f32(technique_count(k)) * p[k];
        dense += select(0u, 1u, p[k] > 0.0);
    }
    if (!deeper_vertex()) { share_record(ti, fl, p, d); }
    if (!(d > 0.0) || !(fl > 0.0 || (dense >= 2u && cross_floats(n) > 0u))) { return; }
    let g = select(0.0, fl, fl > 0.0);
    if (deeper_vertex()) {
        moment_entries(&acc_mom_deep, g, d, p, NONE, NONE);
    } else {
        moment_entries(&acc_mom, g, d, p, NONE, NONE);
    }
}

// One system's sums added to the pixel's at `at` (its first float), its
// cross sums at `cross_at`.
fn flush_system_moments(m: ptr<private, array<f32, 91>>, at: u32, cross_at: u32) {
    sum_add(at, (*m)[0]);
    var p: array<f32, 8>;
    moment_entries(m, 0.0, 0.0, p, at, cross_at);
}

// The invocation's moments added to the pixel's; nothing in a kernel with
// the pilot's code rendering a fixed render (no menu: the general kernel
// of every feature).
fn flush_moments(base: u32) {
    if (params.alloc.z == 0u) { return; }
    let at = base + params.alloc.y;
    let deep = paths() && params.last_vertex >= 2u;
    let systems = select(1u, 2u, deep);
    let entries = params.alloc.z;
    flush_system_moments(&acc_mom, at, at + sums_cross_index(0u, n_tech(), entries, systems, 0u));
    if (deep) {
        flush_system_moments(&acc_mom_deep, at + sums_moments_index(0u, n_tech(), entries, 1u), at + sums_cross_index(0u, n_tech(), entries, systems, 1u));
    }
    // The camera moments [Σ G, Σ G², Σ Le (Le + 2 F̂), (Σ L̂_A L̂_B, camera samples) per technique].
    let c = at + sums_camera_index(0u, n_tech(), entries, systems);
    sum_add(c, acc_g.x);
    sum_add(c + 1u, acc_g.y);
    sum_add(c + 2u, acc_g.z);
    for (var k = 0u; k < 4u; k++) {
        if (k < n_tech()) {
            sum_add(c + 3u + 2u * k, acc_pairs[2u * k]);
            sum_add(c + 4u + 2u * k, acc_pairs[2u * k + 1u]);
        }
    }
}

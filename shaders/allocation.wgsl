// The pilot's moments of adaptive allocation (the `pilot` feature; twin of
// the f64 sums of src/mis/allocation.rs `EntryMoments`, which
// src/reference/allocation.rs sums per pixel and src/render/allocation.rs
// pools per tile): per menu entry e, [refused, Σ f² S / m, Σ f p_i S / m
// (N)] over the records with f ≠ 0 (luminance), S the drawn counts'
// 1/Σ n_k p_k, m = Σ n′_k p_k. Composed only into the pilot's kernel
// (shaders/allocation_none.wgsl otherwise).
// Each allocation system's sums, [vertices, then N + 2 floats per entry],
// stay in registers: every index is a constant, each entry one inlined
// copy (`moment_entries`), so no array is indexed by a variable (one
// indirect access puts a whole private array in scratch memory, per lane,
// on software rasterisers: the pilot's kernel was 1.6× the cost per camera
// sample of the kernel after it). Paths keep vertex 1's (acc_mom) and the
// deeper vertices' (acc_mom_deep).
var<private> acc_mom: array<f32, 91>;
var<private> acc_mom_deep: array<f32, 91>;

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

// Entry e of a system's sums m: with `at` = NONE, one record's moments
// added (fl its luminance, d = Σ n_k p_k; branch-free); else the entry's
// sums added to the pixel's, whose system's first float is at `at`.
fn moment_entry(m: ptr<private, array<f32, 91>>, e: u32, fl: f32, d: f32, p: array<f32, 8>, at: u32) {
    let n = n_tech();
    let o = moments_entry_index(n, e);
    if (at != NONE) {
        for (var k = 0u; k < n + 2u; k++) { sum_add(at + o + k, (*m)[o + k]); }
        return;
    }
    let word = params.menu[e / 4u][e % 4u];
    var q = 0.0;
    for (var k = 0u; k < n; k++) { q += f32(word_count(word, k)) * p[k]; }
    let ok = q > 0.0;
    (*m)[o] += select(1.0, 0.0, ok);
    let g = select(0.0, fl / (d * q), ok);
    (*m)[o + 1u] += g * fl;
    for (var k = 0u; k < n; k++) { (*m)[o + 2u + k] += g * p[k]; }
}

// `moment_entry` for every entry of the menu: one inlined copy each, the
// entry a literal.
fn moment_entries(m: ptr<private, array<f32, 91>>, fl: f32, d: f32, p: array<f32, 8>, at: u32) {
    if (MENU_LEN == 0u) {
        for (var e = 0u; e < params.alloc.z; e++) { moment_entry(m, e, fl, d, p, at); }
        return;
    }
    moment_entry(m, 0u, fl, d, p, at);
    if (MENU_LEN > 1u) { moment_entry(m, 1u, fl, d, p, at); }
    if (MENU_LEN > 2u) { moment_entry(m, 2u, fl, d, p, at); }
    if (MENU_LEN > 3u) { moment_entry(m, 3u, fl, d, p, at); }
    if (MENU_LEN > 4u) { moment_entry(m, 4u, fl, d, p, at); }
    if (MENU_LEN > 5u) { moment_entry(m, 5u, fl, d, p, at); }
    if (MENU_LEN > 6u) { moment_entry(m, 6u, fl, d, p, at); }
    if (MENU_LEN > 7u) { moment_entry(m, 7u, fl, d, p, at); }
    if (MENU_LEN > 8u) { moment_entry(m, 8u, fl, d, p, at); }
    if (MENU_LEN > 9u) { moment_entry(m, 9u, fl, d, p, at); }
    if (MENU_LEN > 10u) { moment_entry(m, 10u, fl, d, p, at); }
    if (MENU_LEN > 11u) { moment_entry(m, 11u, fl, d, p, at); }
    if (MENU_LEN > 12u) { moment_entry(m, 12u, fl, d, p, at); }
    if (MENU_LEN > 13u) { moment_entry(m, 13u, fl, d, p, at); }
    if (MENU_LEN > 14u) { moment_entry(m, 14u, fl, d, p, at); }
}

// A record's moments (records with f = 0 or no density add nothing).
fn accumulate_moments(ti: u32, f: vec3f, p: array<f32, 8>) {
    let n = n_tech();
    let fl = luminance(f);
    var d = 0.0;
    for (var k = 0u; k < n; k++) { d += f32(technique_count(k)) * p[k]; }
    if (!deeper_vertex()) { share_record(ti, fl, p, d); }
    if (!(fl > 0.0) || !(d > 0.0)) { return; }
    if (deeper_vertex()) { moment_entries(&acc_mom_deep, fl, d, p, NONE); } else { moment_entries(&acc_mom, fl, d, p, NONE); }
}

// One system's sums added to the pixel's at `at` (its first float).
fn flush_system_moments(m: ptr<private, array<f32, 91>>, at: u32) {
    sum_add(at, (*m)[0]);
    var p: array<f32, 8>;
    moment_entries(m, 0.0, 0.0, p, at);
}

// The invocation's moments added to the pixel's; nothing in a kernel with
// the pilot's code rendering a fixed render (no menu: the general kernel
// of every feature).
fn flush_moments(base: u32) {
    if (params.alloc.z == 0u) { return; }
    let at = base + params.alloc.y;
    flush_system_moments(&acc_mom, at);
    let deep = paths() && params.last_vertex >= 2u;
    if (deep) { flush_system_moments(&acc_mom_deep, at + sums_moments_index(0u, n_tech(), params.alloc.z, 1u)); }
    // The camera moments [Σ G, Σ G², Σ Le (Le + 2 F̂), (Σ L̂_A L̂_B, camera samples) per technique].
    let c = at + sums_camera_index(0u, n_tech(), params.alloc.z, select(1u, 2u, deep));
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

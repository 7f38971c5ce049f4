// Emitter selection for scenes with several emitters: the power, uniform,
// trained (per grid cell) and NoMax distributions of src/mis/light_select.rs
// (the selections of mis::Selection::TABLE whose module this is).

// `selection` (binding 10): the distributions over emitters, E entries each:
// (q, alias, pmf, -).

fn grid_cell(x: vec3f) -> u32 {
    let c = floor((x - params.grid_min) * params.grid_inv_cell);
    let d = params.grid_dims.xyz;
    let i = min(vec3u(max(c, vec3f(0.0))), d - vec3u(1u));
    return i.x + d.x * (i.y + d.y * i.z);
}

// Index of the distribution selection `sel` uses at x.
fn light_dist(sel: u32, x: vec3f) -> u32 {
    if (sel <= SEL_UNIFORM) { return sel; }
    let cell = grid_cell(x);
    if (sel == SEL_TRAINED) { return 2u + cell; }
    return 2u + params.grid_cells + cell;
}

// The emitter selection `sel` picks at x from u (alias method); NONE when
// its distribution is empty.
fn select_emitter(sel: u32, x: vec3f, u: f32) -> u32 {
    let n = params.n_emitters;
    let base = light_dist(sel, x) * n;
    let xs = u * f32(n);
    let i = min(u32(xs), n - 1u);
    let s = selection_at(base + i);
    var e = i;
    if (xs - f32(i) >= s.x) { e = bitcast<u32>(s.y); }
    if (selection_at(base + e).z <= 0.0) { return NONE; }
    return e;
}

fn selection_pmf(sel: u32, x: vec3f, e: u32) -> f32 {
    return selection_at(light_dist(sel, x) * params.n_emitters + e).z;
}

// The selection's emitter triangle at (x, n) from u (emitter, triangle);
// NONE when the distribution is empty.
fn light_select_sample(sel: u32, x: vec3f, n: vec3f, u: vec2f) -> u32 {
    let e = select_emitter(sel, x, u.x);
    if (e == NONE) { return NONE; }
    return triangle_in_emitter(e, u.y);
}

// P(t | x): the probability the selection picks triangle tri (records g).
fn light_select_pmf(sel: u32, tri: u32, g: Tri, x: vec3f, n: vec3f) -> f32 {
    let e = g.emitter;
    if (e == NONE) { return 0.0; }
    return selection_pmf(sel, x, e) * g.pmf_in_emitter;
}

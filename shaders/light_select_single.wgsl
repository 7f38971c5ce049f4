// Emitter selection for scenes with one emitter: no selection table. Every
// selection picks it, except NoMax, which has nothing left (twin of the
// one-emitter distributions of src/mis/light_select.rs; stands in for
// shaders/light_select.wgsl).

// The selection's emitter triangle from u.y; NONE for NoMax.
fn light_select_sample(sel: u32, x: vec3f, n: vec3f, u: vec2f) -> u32 {
    if (sel == SEL_NOMAX) { return NONE; }
    return triangle_in_emitter(0u, u.y);
}

// P(t): the probability the selection picks triangle tri (records g).
fn light_select_pmf(sel: u32, tri: u32, g: Tri, x: vec3f, n: vec3f) -> f32 {
    if (g.emitter == NONE) { return 0.0; }
    return select(1.0, 0.0, sel == SEL_NOMAX) * g.pmf_in_emitter;
}

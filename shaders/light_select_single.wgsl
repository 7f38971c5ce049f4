// Emitter selection for scenes with one emitter: no selection table. Every
// selection picks it, except NoMax, which has nothing left.

fn select_emitter(sel: u32, x: vec3f, u: f32) -> u32 { return select(0u, NONE, sel == SEL_NOMAX); }
fn selection_pmf(sel: u32, x: vec3f, e: u32) -> f32 { return select(1.0, 0.0, sel == SEL_NOMAX); }

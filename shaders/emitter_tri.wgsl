// The triangle a technique sample lands on, as its emission and light pdfs
// need it: its records and its radiance toward the shading point (front:
// the sample's direction meets its front face). Read from the scene arrays;
// baked geometry with few emitter triangles has them as literals instead
// (src/gpu/baked.rs, `emitter_wgsl`), and the emitter table too.
fn emitter_entry(i: u32) -> vec4f { return emitters_at(i); }
// The triangle of alias entry i: its one word only (each word read by a
// per-lane index costs per lane on software rasterisers).
fn emitter_triangle(i: u32) -> u32 { return bitcast<u32>(emitters_at(i).z); }
fn emitter_tri(t: u32) -> Tri { return tri_at(t); }
fn emitter_radiance(g: Tri, t: u32, bary: vec2f, front: bool) -> vec3f {
    return emission(g.material, t, bary, front, material_mrsd(g.material).w != 0.0);
}

// Alpha cutouts (glTF alphaMode MASK; twin of src/scene/alpha.rs): a hit
// counts where base colour alpha × the base texture's alpha ≥ the
// material's cutoff. Every tracing path that can see such materials asks
// (bvh_trace.wgsl per candidate triangle, rq_trace.wgsl per candidate of
// a non-opaque BLAS); kernels with baked geometry are not built for such
// scenes. The variant's `alpha` is on; else shaders/alpha_none.wgsl.

const HAS_ALPHA: bool = true;

fn alpha_passes(tri: u32, bary: vec2f) -> bool {
    let mi = bitcast<u32>(tris_at(3u * tri).w);
    let cutoff = material_words_at(MATERIAL_WORDS * mi);
    if (cutoff < 0.0) { return true; }
    var a = materials_at(mi).base_color.w;
    if (HAS_TEXTURES) {
        let t = materials_at(mi).tex.x;
        if (t != NONE) { a *= texture_sample(t, surface_uv(tri, bary)).w; }
    }
    return a >= cutoff;
}

// KHR_materials_specular's dielectric Fresnel (issue 48; twin of
// src/mis/specular_color.rs): a coloured f0 = min(((ior − 1)/(ior + 1))² ×
// specularColour × its texture, 1), F = f0 + (1 − f0)(1 − |v·h|)⁵, the
// specular lobe s F V D over (1 − s max F) ρ/π; s = specularFactor × its
// texture's A. Composed only into kernels of scenes with such a material
// (the variant's `specular-color`; shaders/specular_color_none.wgsl: f0 = 0.04).

const HAS_SPECULAR_COLOR: bool = true;

// The shading point's dielectric f0 (`specular_at`).
var<private> spec_f0: vec3f;

// Material mi's f0 at a point of triangle tri (its material_words 12…16:
// ((ior − 1)/(ior + 1))² × specularColorFactor, the specular texture's id
// (A), the colour texture's (RGB)); returns what multiplies specularFactor.
fn specular_at(mi: u32, tri: u32, bary: vec2f) -> f32 {
    let b = MATERIAL_WORDS * mi + 12u;
    var f0 = vec3f(material_words_at(b), material_words_at(b + 1u), material_words_at(b + 2u));
    var s = 1.0;
    if (HAS_TEXTURES) {
        let ts = bitcast<u32>(material_words_at(b + 3u));
        let tc = bitcast<u32>(material_words_at(b + 4u));
        if (ts != NONE || tc != NONE) {
            let uv = surface_uv(tri, bary);
            if (ts != NONE) { s = texture_sample(ts, uv).w; }
            if (tc != NONE) { f0 *= texture_sample(tc, uv).xyz; }
        }
    }
    spec_f0 = clamp(f0, vec3f(0.0), vec3f(1.0));
    return s;
}

// The dielectric's Fresnel F for fw = (1 − |v·h|)⁵, per channel.
fn dielectric_fresnel(fw: f32) -> vec3f { return spec_f0 + (vec3f(1.0) - spec_f0) * fw; }

// Bilinear RGBA8 texture lookup with repeat wrapping; twin of src/scene/texture.rs.

fn srgb_to_linear(c: f32) -> f32 {
    if (c <= 0.04045) { return c / 12.92; }
    return pow((c + 0.055) / 1.055, 2.4);
}

fn texel(info: vec4u, x: i32, y: i32) -> vec4f {
    let w = i32(info.y);
    let h = i32(info.z);
    let xi = ((x % w) + w) % w;
    let yi = ((y % h) + h) % h;
    var c = unpack4x8unorm(texels_at(info.x + u32(yi * w + xi)));
    if (info.w != 0u) {
        c = vec4f(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z), c.w);
    }
    return c;
}

fn texture_sample(id: u32, uv: vec2f) -> vec4f {
    let info = tex_info_at(id);
    let x = uv.x * f32(info.y) - 0.5;
    let y = uv.y * f32(info.z) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xi = i32(x0);
    let yi = i32(y0);
    let a = mix(texel(info, xi, yi), texel(info, xi + 1, yi), fx);
    let b = mix(texel(info, xi, yi + 1), texel(info, xi + 1, yi + 1), fx);
    return mix(a, b, fy);
}

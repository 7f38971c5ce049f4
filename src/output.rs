//! Writing images: linear float32 EXR (R, G, B; first row = top) and an sRGB
//! tone-mapped PNG preview.

use crate::render::Image;
use anyhow::{anyhow, Context, Result};
use std::path::Path;

pub fn write_exr(img: &Image, path: &Path) -> Result<()> {
    let w = img.width as usize;
    exr::prelude::write_rgb_file(path, w, img.height as usize, |x, y| {
        let p = img.pixels[y * w + x];
        (p[0], p[1], p[2])
    })
    .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))
}

/// Linear → sRGB 8-bit with clamping (no exposure).
pub fn to_srgb8(v: f32) -> u8 {
    let c = v.clamp(0.0, 1.0);
    let s = if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

pub fn write_png(img: &Image, path: &Path) -> Result<()> {
    let mut buf = Vec::with_capacity(img.pixels.len() * 3);
    for p in &img.pixels {
        buf.extend(p.iter().map(|&c| to_srgb8(c)));
    }
    image::save_buffer(path, &buf, img.width, img.height, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Read an RGB EXR (first layer) into an image.
pub fn read_exr(path: &Path) -> Result<Image> {
    use exr::prelude::*;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), res.height(), vec![[0f32; 3]; res.width() * res.height()]),
        |(w, _, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * *w + pos.x()] = [r, g, b],
    )
    .map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
    let (w, h, pixels) = img.layer_data.channel_data.pixels;
    Ok(crate::render::Image { width: w as u32, height: h as u32, pixels })
}

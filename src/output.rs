//! Writing images: linear float32 EXR (R, G, B; first row = top) and an sRGB
//! tone-mapped PNG preview.

use crate::util::image::Image;
use anyhow::{anyhow, Context, Result};
use std::path::Path;

/// The image as R, G, B plus extra named float channels (e.g. `alpha.bsdf.R`),
/// all in one EXR layer, first row = top.
pub fn write_exr_layers(img: &Image, extra: &[(String, Vec<f32>)], path: &Path) -> Result<()> {
    if extra.is_empty() {
        return write_exr(img, path);
    }
    use exr::prelude::*;
    let n = img.pixels.len();
    let mut list: Vec<AnyChannel<FlatSamples>> =
        (0..3).map(|c| AnyChannel::new(["R", "G", "B"][c], FlatSamples::F32(img.pixels.iter().map(|p| p[c]).collect()))).collect();
    for (name, data) in extra {
        if data.len() != n {
            return Err(anyhow!("layer {name} has {} values for {n} pixels", data.len()));
        }
        list.push(AnyChannel::new(name.as_str(), FlatSamples::F32(data.clone())));
    }
    let channels = AnyChannels::sort(SmallVec::from_vec(list));
    // RLE in 64² tiles, as `write_exr`: at 1920×1080 with 22 AOV layers
    // 0.67 s and 88 MiB against ZIP16's 5.1 s and 78 MiB (docs/performance.md).
    let layer = Layer::new((img.width as usize, img.height as usize), LayerAttributes::default(), Encoding::FAST_LOSSLESS, channels);
    Image::from_layer(layer).write().to_file(path).map_err(|e| anyhow!("cannot write {}: {e}", path.display()))
}

/// Read every channel of the first layer of an EXR: (name, values) pairs.
pub fn read_exr_channels(path: &Path) -> Result<Channels> {
    Ok(read_exr_sized(path)?.2)
}

/// Named channels of an image: (name, one value per pixel, first row = top).
pub type Channels = Vec<(String, Vec<f32>)>;

/// `read_exr_channels` with the layer's size: (width, height, channels).
pub fn read_exr_sized(path: &Path) -> Result<(u32, u32, Channels)> {
    use exr::prelude::*;
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
    let size = img.layer_data.size;
    let channels = img.layer_data.channel_data.list.iter().map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect())).collect();
    Ok((size.width() as u32, size.height() as u32, channels))
}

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
    image::save_buffer(path, &buf, img.width, img.height, image::ExtendedColorType::Rgb8).with_context(|| format!("cannot write {}", path.display()))
}

pub use crate::util::image::read_exr;

//! Writing images: linear float32 EXR (R, G, B; first row = top) and an sRGB
//! tone-mapped PNG preview, each encoded in memory and written atomically
//! (`util::atomic_file`: an existing file is replaced only by a whole one).

use crate::util::atomic_file::AtomicFile;
use crate::util::image::Image;
use anyhow::{anyhow, Result};
use std::io::{BufWriter, Write};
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
    let mut f = AtomicFile::create(path)?;
    Image::from_layer(layer).write().to_buffered(BufWriter::new(f.file())).map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    f.commit()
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
    crate::util::io_plan::readable_file(path)?;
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
    use exr::prelude::*;
    let w = img.width as usize;
    let channels = SpecificChannels::rgb(|p: Vec2<usize>| {
        let c = img.pixels[p.y() * w + p.x()];
        (c[0], c[1], c[2])
    });
    let mut f = AtomicFile::create(path)?;
    Image::from_channels((w, img.height as usize), channels)
        .write()
        .to_buffered(BufWriter::new(f.file()))
        .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    f.commit()
}

/// Linear → sRGB 8-bit with clamping (no exposure).
pub fn to_srgb8(v: f32) -> u8 {
    let c = v.clamp(0.0, 1.0);
    let s = if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

pub fn write_png(img: &Image, path: &Path) -> Result<()> {
    let mut buf = crate::util::alloc::try_filled(img.pixels.len() * 3, 0u8, &format!("the {}x{} PNG", img.width, img.height))?;
    for (o, p) in buf.chunks_exact_mut(3).zip(&img.pixels) {
        for c in 0..3 {
            o[c] = to_srgb8(p[c]);
        }
    }
    write_png_rgb8(path, &buf, img.width, img.height)
}

/// 8-bit RGB rows (first row = top) as a PNG, written atomically.
pub fn write_png_rgb8(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<()> {
    use image::ImageEncoder;
    let mut f = AtomicFile::create(path)?;
    let mut w = BufWriter::new(f.file());
    image::codecs::png::PngEncoder::new(&mut w)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .and_then(|_| w.flush().map_err(image::ImageError::IoError))
        .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    drop(w);
    f.commit()
}

pub use crate::util::image::read_exr;

//! The image type every layer passes around.

/// A linear RGB image, first row = top.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

/// Read an RGB EXR (first layer) into an image.
pub fn read_exr(path: &std::path::Path) -> anyhow::Result<Image> {
    use exr::prelude::read_first_rgba_layer_from_file;
    super::io_plan::readable_file(path)?;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), res.height(), vec![[0f32; 3]; res.width() * res.height()]),
        |(w, _, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * *w + pos.x()] = [r, g, b],
    )
    .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    let (w, h, pixels) = img.layer_data.channel_data.pixels;
    Ok(Image { width: w as u32, height: h as u32, pixels })
}

/// Read a Radiance RGBE (.hdr) file into an image.
pub fn read_hdr(path: &std::path::Path) -> anyhow::Result<Image> {
    super::io_plan::readable_file(path)?;
    let f = std::fs::File::open(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    let img = image::load(std::io::BufReader::new(f), image::ImageFormat::Hdr).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    let rgb = img.into_rgb32f();
    let (width, height) = rgb.dimensions();
    Ok(Image { width, height, pixels: rgb.pixels().map(|p| p.0).collect() })
}

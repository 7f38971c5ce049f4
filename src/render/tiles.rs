//! Tiles: an image whose per-pixel buffers exceed the device's binding
//! limit renders as several small renders, each of one rectangle of its
//! pixels with the whole image's camera rays and random numbers.

use crate::pixel_layout::PixelLayout;
use crate::settings::Settings;
use anyhow::{bail, Result};

/// A rectangle of an image's pixels: first column and row, size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Tile {
    pub fn whole(settings: &Settings) -> Tile {
        Tile { x: 0, y: 0, width: settings.width, height: settings.height }
    }

    /// Copy the tile's row-major `part` into its place in `image`, an
    /// `image_width`-wide row-major array.
    pub fn blit<T: Copy>(&self, image: &mut [T], image_width: u32, part: &[T]) {
        let (w, tw) = (image_width as usize, self.width as usize);
        for row in 0..self.height as usize {
            let dst = (self.y as usize + row) * w + self.x as usize;
            image[dst..dst + tw].copy_from_slice(&part[row * tw..(row + 1) * tw]);
        }
    }
}

/// Bytes of the per-pixel buffers a render allocates: (sums, solved).
/// Heuristic methods (and single techniques) keep only RGB + count per
/// pixel: no A, b, ΣW and no solved buffer (a 16-byte placeholder binding).
pub(super) fn per_pixel_bytes(settings: &Settings) -> Result<(u64, u64)> {
    Ok(PixelLayout::of(settings)?.bytes(settings.width as u64 * settings.height as u64))
}

/// Bytes per pixel of a render's largest per-pixel buffer (sums, or the
/// solved buffer when it is more than its 16-byte placeholder): what one
/// binding must hold per pixel of a tile.
fn binding_bytes_per_pixel(settings: &Settings) -> Result<u64> {
    let one = Settings { width: 1, height: 1, ..settings.clone() };
    let (s1, v1) = per_pixel_bytes(&one)?;
    Ok(s1.max(if v1 > 16 { v1 } else { 0 }).max(1))
}

/// The tiles of a render, row-major: `forced` (width × height, clipped at
/// the image's edges) or else the whole image when its per-pixel buffers
/// (each of `per_pixel_bytes`) fit in `limit` bytes, else bands of
/// as many full rows as fit, else pieces of one row.
pub fn tiles(settings: &Settings, limit: u64, forced: Option<(u32, u32)>) -> Result<Vec<Tile>> {
    let (w, h) = (settings.width, settings.height);
    let per_pixel = binding_bytes_per_pixel(settings)?;
    let (tw, th) = match forced {
        Some((tw, th)) => {
            if tw == 0 || th == 0 {
                bail!("--tile {tw}x{th}: a tile needs at least one pixel");
            }
            if tw as u64 * th as u64 * per_pixel > limit {
                bail!(
                    "--tile {tw}x{th}: its buffers need {:.1} MiB, the device binds at most {:.1} MiB",
                    (tw as u64 * th as u64 * per_pixel) as f64 / 1048576.0,
                    limit as f64 / 1048576.0
                );
            }
            (tw.min(w), th.min(h))
        }
        None => {
            let fit = (limit / per_pixel).max(1);
            if fit >= w as u64 * h as u64 {
                (w, h)
            } else if fit >= w as u64 {
                (w, (fit / w as u64) as u32)
            } else {
                (fit as u32, 1)
            }
        }
    };
    let mut out = Vec::new();
    for y in (0..h).step_by(th as usize) {
        for x in (0..w).step_by(tw as usize) {
            out.push(Tile { x, y, width: tw.min(w - x), height: th.min(h - y) });
        }
    }
    Ok(out)
}

/// The largest image of `settings`' aspect whose per-pixel buffers fit
/// `limit` bytes in one piece (at least 1×1).
pub fn largest_untiled(settings: &Settings, limit: u64) -> Result<(u32, u32)> {
    let per_pixel = binding_bytes_per_pixel(settings)?;
    let (w, h) = (settings.width as f64, settings.height as f64);
    let scale = ((limit / per_pixel) as f64 / (w * h)).sqrt().min(1.0);
    let mut fit = (((w * scale) as u32).max(1), ((h * scale) as u32).max(1));
    while fit.0 as u64 * fit.1 as u64 * per_pixel > limit && fit.0.max(fit.1) > 1 {
        fit = ((fit.0 - 1).max(1), (fit.1 - 1).max(1));
    }
    Ok(fit)
}

//! Image error metrics against a reference (all in f64), and reading a
//! reference image: what `compare`, the viewer and scripts measure with.

use crate::util::image::{read_exr, Image};
use anyhow::{bail, Result};
use std::path::Path;

/// The ε of relMSE = mean (I − R)² / (R² + ε): keeps dark pixels from dominating.
pub const REL_EPS: f64 = 0.01;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Errors {
    /// Mean over pixels and channels of (I − R)².
    pub mse: f64,
    /// MSE of both images clamped to 1 (robust to fireflies).
    pub mse_clamped: f64,
    /// Mean over pixels and channels of (I − R)² / (R² + 0.01).
    pub relmse: f64,
}

pub fn errors(img: &Image, reference: &Image) -> Errors {
    let mut e = Errors::default();
    for (p, q) in img.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            let (i, r) = (p[c] as f64, q[c] as f64);
            let d = i - r;
            e.mse += d * d;
            e.mse_clamped += (i.min(1.0) - r.min(1.0)).powi(2);
            e.relmse += d * d / (r * r + REL_EPS);
        }
    }
    let n = (img.pixels.len() * 3).max(1) as f64;
    Errors { mse: e.mse / n, mse_clamped: e.mse_clamped / n, relmse: e.relmse / n }
}

/// Per pixel: mean over channels of (I − R)² / (R² + 0.01).
pub fn relative_error_map(img: &Image, reference: &Image) -> Vec<f64> {
    img.pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(p, q)| (0..3).map(|c| (p[c] as f64 - q[c] as f64).powi(2) / ((q[c] as f64).powi(2) + REL_EPS)).sum::<f64>() / 3.0)
        .collect()
}

/// Median (NaN-free input; empty → NaN).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

/// A reference EXR of exactly `width`×`height` finite pixels (`user` names who
/// renders at that size in the error, e.g. "the view").
pub fn read_reference(path: &Path, width: u32, height: u32, user: &str) -> Result<Image> {
    let image = read_exr(path)?;
    if (image.width, image.height) != (width, height) {
        bail!("reference {} is {}x{} but {user} renders {width}x{height} (pass --width/--height to match)", path.display(), image.width, image.height);
    }
    if image.pixels.iter().any(|p| p.iter().any(|c| !c.is_finite())) {
        bail!("reference {} has NaN or infinite pixels", path.display());
    }
    Ok(image)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_of_known_images() {
        let r = Image { width: 2, height: 1, pixels: vec![[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]] };
        let i = Image { width: 2, height: 1, pixels: vec![[2.0, 1.0, 1.0], [0.1, 0.0, 0.0]] };
        let e = errors(&i, &r);
        assert!((e.mse - (1.0 + 0.01) / 6.0).abs() < 1e-6);
        assert!((e.mse_clamped - 0.01 / 6.0).abs() < 1e-6);
        assert!((e.relmse - (1.0 / 1.01 + 0.01 / 0.01) / 6.0).abs() < 1e-6);
        let m = relative_error_map(&i, &r);
        assert!((m[0] - 1.0 / 1.01 / 3.0).abs() < 1e-9 && (m[1] - 1.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn medians() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}

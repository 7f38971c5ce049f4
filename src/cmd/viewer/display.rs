//! What the viewer shows: the image tone-mapped, or a per-pixel quantity
//! through a colour map (diverging for signed α and weights, log false colour
//! for the condition number and the variance).

use crate::output::to_srgb8;
use crate::util::color::{colour_map, diverging};

/// Linear RGB → sRGB8 RGBA with an exposure of 2^ev.
pub fn tone_map(pixels: &[[f32; 3]], ev: f32) -> Vec<u8> {
    let k = 2f32.powf(ev);
    pixels.iter().flat_map(|p| [to_srgb8(p[0] * k), to_srgb8(p[1] * k), to_srgb8(p[2] * k), 255]).collect()
}

/// The value below which `q` of the finite values lie (q in [0, 1]).
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize]
}

/// Signed values through the diverging map, symmetric range = 99th
/// percentile of |v| (returned for the legend).
pub fn signed_rgba(values: &[f64]) -> (Vec<u8>, f64) {
    let abs: Vec<f64> = values.iter().map(|v| v.abs()).collect();
    let range = quantile(&abs, 0.99).max(1e-12);
    (
        values
            .iter()
            .flat_map(|&v| {
                let c = diverging(v / range);
                [c[0], c[1], c[2], 255]
            })
            .collect(),
        range,
    )
}

/// Positive values on a log10 false-colour scale between the 1st and 99th
/// percentiles (returned for the legend).
pub fn log_rgba(values: &[f64]) -> (Vec<u8>, (f64, f64)) {
    let logs: Vec<f64> = values.iter().map(|&v| if v > 0.0 { v.log10() } else { f64::NAN }).collect();
    let (lo, hi) = (quantile(&logs, 0.01), quantile(&logs, 0.99));
    let span = (hi - lo).max(1e-6);
    let px = logs
        .iter()
        .flat_map(|&l| {
            let c = if l.is_finite() { colour_map((l - lo) / span) } else { [0, 0, 0] };
            [c[0], c[1], c[2], 255]
        })
        .collect();
    (px, (lo, hi))
}

/// Per-pixel variance of the pixel estimate from batch means (Welford over
/// the batches between display refreshes): var(batch mean)/batches.
#[derive(Clone, Debug, Default)]
pub struct BatchVariance {
    prev_sum: Vec<f64>,
    prev_count: Vec<f64>,
    n: Vec<f64>,
    mean: Vec<f64>,
    m2: Vec<f64>,
}

impl BatchVariance {
    /// Feed the running sums (luminance) and sample counts of every pixel.
    pub fn update(&mut self, sum: &[f64], count: &[f64]) {
        if self.prev_sum.len() != sum.len() {
            *self = BatchVariance {
                prev_sum: sum.to_vec(),
                prev_count: count.to_vec(),
                n: vec![0.0; sum.len()],
                mean: vec![0.0; sum.len()],
                m2: vec![0.0; sum.len()],
            };
            return;
        }
        for i in 0..sum.len() {
            let dm = count[i] - self.prev_count[i];
            if dm <= 0.0 {
                continue;
            }
            let x = (sum[i] - self.prev_sum[i]) / dm;
            self.n[i] += 1.0;
            let d = x - self.mean[i];
            self.mean[i] += d / self.n[i];
            self.m2[i] += d * (x - self.mean[i]);
            self.prev_sum[i] = sum[i];
            self.prev_count[i] = count[i];
        }
    }

    /// Variance of the pixel mean (NaN with fewer than two batches).
    pub fn variance(&self) -> Vec<f64> {
        (0..self.n.len()).map(|i| if self.n[i] >= 2.0 { self.m2[i] / (self.n[i] - 1.0) / self.n[i] } else { f64::NAN }).collect()
    }

    pub fn batches(&self) -> f64 {
        self.n.iter().copied().fold(f64::NAN, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_variance_of_known_batches() {
        let mut v = BatchVariance::default();
        v.update(&[0.0], &[0.0]);
        // Batch means 1, 3, 5 (2 samples each): sample variance 4, of the mean 4/3.
        let mut s = 0.0;
        for (k, x) in [1.0, 3.0, 5.0].iter().enumerate() {
            s += 2.0 * x;
            v.update(&[s], &[2.0 * (k + 1) as f64]);
        }
        assert!((v.variance()[0] - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!(v.batches(), 3.0);
    }

    #[test]
    fn colour_maps() {
        assert_eq!(diverging(0.0), [245, 245, 245]);
        assert_eq!(diverging(-1.0), [59, 76, 192]);
        assert_eq!(diverging(5.0), [180, 4, 38]);
        let (px, range) = signed_rgba(&[-2.0, 0.0, 2.0]);
        assert_eq!(range, 2.0);
        assert_eq!(&px[0..4], &[59, 76, 192, 255]);
        let (px, (lo, hi)) = log_rgba(&[1.0, 10.0, 100.0, 0.0]);
        assert_eq!((lo, hi), (0.0, 2.0));
        assert_eq!(&px[12..16], &[0, 0, 0, 255]);
        assert_eq!(tone_map(&[[1.0, 0.0, 0.5]], 0.0)[0..2], [255, 0]);
    }
}

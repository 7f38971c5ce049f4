//! The camera's share of a tile's variance (issue 47; docs/allocation-design.md,
//! "The camera's share"). A camera sample shades one point x, and all its
//! technique samples share it, so the variance of its estimate with counts
//! n′ is
//!
//! ```text
//! Var_x(L) + E_x[∫ f²/m] − Σ_i n′_i E_x[m_i(x)²],
//! ```
//!
//! m = Σ_k n′_k p_k, m_i(x) = ∫ f p_i / m dω and L(x) = Σ_i n′_i m_i(x) the
//! light at x. The pilot's entry moments (`EntryMoments`) give E_x[∫ f²/m]
//! and E_x[m_i]; pooling a tile's samples as if each technique sample had a
//! shading point of its own puts (E_x m_i)² for E_x[m_i²], which is right
//! at one sample per camera sample and overrates every count beyond: it
//! halves, with twice the samples, a variance whose camera part stays.
//!
//! What the pilot adds per pixel: each camera sample's G = Le + F̂(x), the
//! emission it sees plus its balance estimate of L(x) (their sum and sum of
//! squares: `pixel_squares`, the pixels' E[Ḡ_p²] without the noise of F̂;
//! and Σ Le (Le + 2 F̂)), and per technique drawn at least twice
//! the product of two independent estimates of L(x) from its two halves of
//! samples (`pairs`: E_x[L²]). Then, with technique i's share s_i =
//! E m_i / Σ_k n′_k E m_k of the light taken as the same at every x,
//! Σ_i n′_i E_x[m_i²] = E_x[L²] Σ_i n′_i s_i², and the part of the camera's
//! variance no count lowers (within a pixel; what varies between pixels is
//! the image, not noise) is C = E_x[(Le + L)²] − E_p[Ḡ_p²], the emission
//! a camera sample sees directly included.

/// The luminance up to which the emission a camera sample sees directly
/// counts in its variance: a display's white, where the image's clamped
/// error (`metrics`) and its PNG stop; an emitter brighter than that is
/// white whatever its pixel's coverage (shaders/allocation.wgsl has the
/// same constant).
pub const SEEN_EMISSION_MAX: f64 = 1.0;

/// A tile's (or a pixel's) camera-sample moments at one vertex system.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraMoments {
    /// Σ over pixels of M_p ≥ 2 camera samples of (S1² − S2) / (M_p − 1)
    /// (M_p times an unbiased estimate of Ḡ_p²; S1, S2 the sums of G and
    /// G² over the pixel's camera samples).
    pub pixel_squares: f64,
    /// Σ M_p over those pixels.
    pub pixel_samples: f64,
    /// Σ Le (Le + 2 F̂) over camera samples (Le the emission a camera
    /// sample sees: E_x[(Le + L)²] = E_x[Le (Le + 2 F̂)] + E_x[L²]), and
    /// their number.
    pub emission: f64,
    pub emission_samples: f64,
    /// Per technique: Σ L̂_A L̂_B over the camera samples that drew it at
    /// least twice, and their number.
    pub pairs: Vec<(f64, f64)>,
}

impl CameraMoments {
    /// Add one pixel's sums over its `m` camera samples: S1 = Σ G, S2 = Σ
    /// G² (G = Le + F̂) and `emission` = Σ Le (Le + 2 F̂).
    pub fn add_pixel(&mut self, s1: f64, s2: f64, emission: f64, m: f64) {
        self.emission += emission;
        self.emission_samples += m;
        if m >= 2.0 {
            self.pixel_squares += (s1 * s1 - s2) / (m - 1.0);
            self.pixel_samples += m;
        }
    }

    /// Add technique k's pair sums (`sum` over `count` camera samples).
    pub fn add_pairs(&mut self, k: usize, sum: f64, count: f64) {
        if self.pairs.len() <= k {
            self.pairs.resize(k + 1, (0.0, 0.0));
        }
        self.pairs[k].0 += sum;
        self.pairs[k].1 += count;
    }

    /// E_x[L²] from technique `t`'s pairs (None without any) and the
    /// count-independent variance C = max(0, E_x[(Le + L)²] − E_p[Ḡ_p²])
    /// (what varies within a pixel of the emission seen and of the light at
    /// x; 0 when no pixel has two camera samples).
    pub fn model(&self, t: usize) -> Option<(f64, f64)> {
        let &(sum, count) = self.pairs.get(t)?;
        if !(count > 0.0) {
            return None;
        }
        let squares = sum / count;
        let seen = if self.emission_samples > 0.0 { self.emission / self.emission_samples } else { 0.0 };
        let c = if self.pixel_samples > 0.0 { (seen + squares - self.pixel_squares / self.pixel_samples).max(0.0) } else { 0.0 };
        Some((squares, c))
    }
}

/// Σ_i n′_i E_x[m_i²] under the shares of `first` (Σ_i n′_i s_i² E_x[L²],
/// s_i = first_i / Σ_k n′_k first_k; 0 where no light was seen).
pub fn shared_squares(counts: &[u32], first: &[f64], light_squares: f64) -> f64 {
    let total: f64 = counts.iter().zip(first).map(|(&c, &f)| c as f64 * f).sum();
    if !(total > 0.0) {
        return 0.0;
    }
    light_squares * counts.iter().zip(first).map(|(&c, &f)| c as f64 * (f / total).powi(2)).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::allocation::{EntryMoments, SystemMoments};

    /// A two-level 1D problem with a known answer: pixel p of 4 covers
    /// x ∈ [p/4, (p+1)/4), where the light is g(x) = 1 + 3x; a shading
    /// point's integrand is g(x)·3ω² over ω ∈ [0, 1), sampled uniformly
    /// (p_1 = 1) and linearly (p_2 = 2ω). From a pilot drawn with (2, 2),
    /// the shared variance predicts each entry's variance within a pixel
    /// (the mean over the pixels of the variance of a camera sample's
    /// balance estimate) within 6 %; the pooled one is off by more than
    /// 10 % for every entry (it counts what varies between pixels as noise
    /// and halves the camera's part with twice the samples).
    #[test]
    fn the_shared_variance_predicts_every_entry_within_a_pixel() {
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut u = move || {
            state = state.wrapping_add(0x9e3779b97f4a7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let f = |x: f64, w: f64| (1.0 + 3.0 * x) * 3.0 * w * w;
        let pdf = |w: f64| [1.0, 2.0 * w];
        let draw = |k: usize, r: f64| if k == 0 { r } else { r.sqrt() };
        let menu: Vec<Vec<u32>> = vec![vec![1, 0], vec![0, 1], vec![2, 0], vec![0, 2], vec![1, 1]];
        let drawn = [2u32, 2];
        let (pixels, per_pixel) = (4, 4000);
        let mut sys = SystemMoments { vertices: 0.0, entries: vec![EntryMoments::default(); menu.len()], camera: CameraMoments::default(), optimal: false };
        for p in 0..pixels {
            let (mut s1, mut s2) = (0.0, 0.0);
            for _ in 0..per_pixel {
                let x = (p as f64 + u()) / pixels as f64;
                let (mut estimate, mut halves) = (0.0, [[0.0; 2]; 2]);
                for k in 0..2 {
                    for j in 0..drawn[k] as usize {
                        let w = draw(k, u());
                        let (fv, pw) = (f(x, w), pdf(w));
                        estimate += fv / (2.0 * pw[0] + 2.0 * pw[1]);
                        halves[k][j] = fv / pw[k];
                        for (e, c) in sys.entries.iter_mut().zip(&menu) {
                            e.add(fv, &pw, &drawn, c);
                        }
                    }
                }
                for (k, h) in halves.iter().enumerate() {
                    sys.camera.add_pairs(k, h[0] * h[1], 1.0);
                }
                (s1, s2) = (s1 + estimate, s2 + estimate * estimate);
            }
            sys.camera.add_pixel(s1, s2, 0.0, per_pixel as f64);
        }
        let m = (pixels * per_pixel) as f64;
        sys.vertices = m;
        // Each entry's variance within a pixel, by simulation.
        let within = |c: &[u32], u: &mut dyn FnMut() -> f64| {
            let mut v = 0.0;
            for p in 0..pixels {
                let (mut s1, mut s2, n) = (0.0, 0.0, 20000);
                for _ in 0..n {
                    let x = (p as f64 + u()) / pixels as f64;
                    let mut e = 0.0;
                    for k in 0..2 {
                        for _ in 0..c[k] {
                            let w = draw(k, u());
                            let pw = pdf(w);
                            e += f(x, w) / (c[0] as f64 * pw[0] + c[1] as f64 * pw[1]);
                        }
                    }
                    (s1, s2) = (s1 + e, s2 + e * e);
                }
                v += (s2 - s1 * s1 / n as f64) / (n - 1) as f64 / pixels as f64;
            }
            v
        };
        let camera = sys.camera_model(&menu, &drawn, m);
        assert!(camera.is_some_and(|(_, c)| c > 0.0), "{camera:?}");
        for (e, c) in sys.entries.iter().zip(&menu) {
            let want = within(c, &mut u);
            let shared = e.variance_sharing(c, &drawn, m, camera, false).unwrap();
            let pooled = e.variance(c, &drawn, m).unwrap();
            assert!((shared - want).abs() < 0.06 * want, "{c:?}: shared {shared}, within a pixel {want} (pooled {pooled})");
            assert!((pooled - want).abs() > 0.1 * want, "{c:?}: pooled {pooled} against {want}");
        }
    }
}

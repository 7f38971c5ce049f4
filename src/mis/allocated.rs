//! Optimal-MIS sums when the technique counts change between camera samples
//! (issue 47: counts chosen per tile from the samples so far). CPU (f64)
//! form of the estimator the kernels and the CPU reference use with
//! adaptive allocation.
//!
//! Camera sample c draws n_i(c) samples from each technique i, the counts
//! fixed before c is drawn (they may depend on earlier camera samples). A
//! sample x has S = 1/Σ_k n_k(c) p_k(x) and W = S p(x). Given n(c),
//!   E[Σ f S]   = ∫_{Σ n p > 0} f            (= μ where the drawn mixture covers f),
//!   E[Σ S p_k] = ∫_{Σ n p > 0} p_k.
//! The second is 1 for every technique drawn in c (n_k > 0: its whole
//! support is in the mixture's), but for a technique with n_k(c) = 0 it is
//! 1 minus its mass where no drawn technique has density — always its
//! failure records (a failed sample of technique k has p_k = 1, the others
//! 0: docs/ARCHITECTURE.md, "The counting rules"), which no other technique
//! produces. So Eq. 16 with one M, Σ α + (Σ f S − α·Σ W)/M, is biased by
//! Σ_k α_k (1 − E[Σ S p_k]) for every camera sample that drops technique k:
//! "unbiased for any fixed α" holds when every count stays ≥ 1, not when a
//! tile drops a technique.
//!
//! The estimator here keeps each camera sample's control variate to the
//! techniques it drew: W̃_k = S p_k when n_k(c) > 0, else 0, and
//!   F = (Σ_k α_k M_k + Σ f S − α·Σ W̃) / M,
//! M_k the camera samples that drew technique k. Per camera sample the
//! expectation is Σ_{drawn} α_k + μ − Σ_{drawn} α_k = μ for any fixed α, so
//! F is unbiased whatever the counts, provided every camera sample's drawn
//! mixture covers f (`allocation::predicted_variance` refuses counts that
//! leave a contribution the pilot saw uncovered). α is solved from
//! A = Σ W̃ W̃ᵀ, b = Σ f S W̃, the regression of the control variate actually
//! used; a technique never drawn has a zero row and column, which the
//! robust solve gives α_k = 0. With every count ≥ 1 in every camera sample
//! this is Eq. 16 exactly (`OptimalSums`). For the kernels it means: Σ f S
//! and Σ W̃ are summed explicitly (with fixed counts they follow from A and
//! b; with counts that change they do not), and M_k per technique.

use super::optimal::{OptimalSums, Solution};
use super::{SampleRecord, MAX_TECHNIQUES};
use glam::DVec3;

/// Per-pixel sums of camera samples drawn with counts that may change.
#[derive(Clone, Debug)]
pub struct AllocatedSums {
    /// A, b, Σ f S and Σ W̃ over the masked weights; `count` is M.
    pub sums: OptimalSums,
    /// M_k: camera samples that drew technique k.
    pub drawn: [f64; MAX_TECHNIQUES],
}

/// One optimal system's sums as a render keeps them: a fixed render's
/// (Σ W and Σ f S from A and b) or an adaptive one's (`AllocatedSums`);
/// `pixel_layout::PixelLayout::system_sums_of` decides which.
#[derive(Clone, Debug)]
pub enum SystemSums {
    Fixed(OptimalSums),
    Allocated(AllocatedSums),
}

impl SystemSums {
    pub fn solve(&self) -> Solution {
        match self {
            SystemSums::Fixed(o) => o.solve(),
            SystemSums::Allocated(o) => o.solve(),
        }
    }

    /// Eq. 16 with `alpha`.
    pub fn estimate(&self, alpha: &[DVec3; MAX_TECHNIQUES]) -> DVec3 {
        match self {
            SystemSums::Fixed(o) => o.estimate(alpha),
            SystemSums::Allocated(o) => o.estimate(alpha),
        }
    }
}

impl AllocatedSums {
    pub fn new(n: usize) -> AllocatedSums {
        AllocatedSums { sums: OptimalSums::new(n), drawn: [0.0; MAX_TECHNIQUES] }
    }

    /// One camera sample drawn with `counts`: every record of its technique
    /// samples (failed ones included).
    pub fn add_camera_sample(&mut self, counts: &[u32], records: &[SampleRecord]) {
        self.add_group(counts, records);
        self.sums.count += 1.0;
    }

    /// One vertex group drawn with `counts` (paths: a system holds one per
    /// vertex it shades, or a camera miss's, so M_k counts the groups that
    /// drew technique k and F = (Σ_k α_k G_k + Σ f S − α·Σ W̃) / M); M is
    /// the caller's (`sums.count`).
    pub fn add_group(&mut self, counts: &[u32], records: &[SampleRecord]) {
        for r in records {
            self.add_record(counts, r);
        }
        self.add_group_counts(counts);
    }

    /// A group's M_k (its records added one by one with `add_record`).
    pub fn add_group_counts(&mut self, counts: &[u32]) {
        for k in 0..self.sums.n {
            if counts[k] > 0 {
                self.drawn[k] += 1.0;
            }
        }
    }

    /// One record of a group drawn with `counts`: W̃ masked where n_k = 0.
    pub fn add_record(&mut self, counts: &[u32], r: &SampleRecord) {
        let n = self.sums.n;
        let mut c = [0.0; MAX_TECHNIQUES];
        for (c, &k) in c.iter_mut().zip(counts) {
            *c = k as f64;
        }
        let mut masked = *r;
        for k in 0..n {
            if counts[k] == 0 {
                masked.p[k] = 0.0;
            }
        }
        // S from the unmasked pdfs (the mixture that drew the sample);
        // the masked p_k are 0 where n_k = 0, so S is the same.
        self.sums.add(&masked, &c[..n]);
    }

    pub fn solve(&self) -> Solution {
        self.sums.solve()
    }

    /// F = (Σ_k α_k M_k + Σ f S − α·Σ W̃) / M.
    pub fn estimate(&self, alpha: &[DVec3; MAX_TECHNIQUES]) -> DVec3 {
        let o = &self.sums;
        if o.count <= 0.0 {
            return DVec3::ZERO;
        }
        let mut cv = o.sum_fs;
        for k in 0..o.n {
            cv += alpha[k] * (self.drawn[k] - o.sum_w[k]);
        }
        cv / o.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::rand;

    // [0, 1] with f(x) = 1 + 4x (μ = 3). Technique 0: uniform. Technique 1:
    // fails with probability Q (a failure record), else x ~ 2x on [0, 1]
    // (density (1 − Q) 2x).
    const Q: f64 = 0.3;
    fn f(x: f64) -> f64 {
        1.0 + 4.0 * x
    }
    fn p(x: f64) -> [f64; MAX_TECHNIQUES] {
        let mut p = [0.0; MAX_TECHNIQUES];
        p[0] = 1.0;
        p[1] = (1.0 - Q) * 2.0 * x;
        p
    }
    fn record(t: usize, x: f64) -> SampleRecord {
        SampleRecord { technique: t, f: DVec3::splat(f(x)), p: p(x) }
    }
    /// Camera sample c's records with `counts` (from random numbers keyed by c).
    fn camera_sample(seed: u32, c: u32, counts: &[u32]) -> Vec<SampleRecord> {
        let mut out = Vec::new();
        let mut dim = 0;
        let mut u = || {
            dim += 1;
            rand(seed, c, 0, dim) as f64
        };
        for _ in 0..counts[0] {
            out.push(record(0, u()));
        }
        for _ in 0..counts[1] {
            let (a, b) = (u(), u());
            out.push(if a < Q { SampleRecord::failed(1) } else { record(1, b.sqrt()) });
        }
        out
    }
    /// Half the camera samples drop technique 1 (the uniform one covers f).
    fn counts_of(c: u32) -> [u32; 2] {
        if c.is_multiple_of(2) {
            [1, 1]
        } else {
            [1, 0]
        }
    }

    /// With a fixed α, the masked estimator is unbiased when half the
    /// camera samples drop a technique; Eq. 16 with one M is off by
    /// α_1 (1 − E[Σ S p_1]) per dropping sample (here α_1 Q / 2 ≈ 0.171 on μ = 3; measured 0.1716, the masked one 2.99993 ± 0.0023).
    #[test]
    fn dropping_a_technique_keeps_the_masked_estimator_unbiased() {
        let mut alpha = [DVec3::ZERO; MAX_TECHNIQUES];
        alpha[0] = DVec3::splat(0.4);
        alpha[1] = DVec3::splat(0.8 / (1.0 - Q));
        let (runs, m) = (64u32, 4000u32);
        let (mut masked, mut masked2, mut plain) = (0.0, 0.0, 0.0);
        for seed in 0..runs {
            let mut a = AllocatedSums::new(2);
            let mut o = OptimalSums::new(2);
            for c in 0..m {
                let counts = counts_of(c);
                let recs = camera_sample(seed, c, &counts);
                a.add_camera_sample(&counts, &recs);
                let cf: Vec<f64> = counts.iter().map(|&k| k as f64).collect();
                for r in &recs {
                    o.add(r, &cf);
                }
                o.count += 1.0;
            }
            let e = a.estimate(&alpha).x;
            masked += e;
            masked2 += e * e;
            plain += o.estimate(&alpha).x;
        }
        let (mean, n) = (masked / runs as f64, runs as f64);
        let sd = ((masked2 / n - mean * mean).max(0.0) / (n - 1.0)).sqrt();
        assert!((mean - 3.0).abs() < 4.0 * sd + 1e-3, "masked {mean} ± {sd} vs 3");
        let bias = plain / n - 3.0;
        let expected = alpha[1].x * Q * 0.5;
        assert!((bias - expected).abs() < 0.25 * expected + 4.0 * sd, "Eq. 16 with one M: bias {bias}, expected {expected}");
    }

    /// With every count ≥ 1 the masked sums are Eq. 16's (`OptimalSums`),
    /// and α solved from them converges to the exact value.
    #[test]
    fn with_every_technique_drawn_it_is_eq_16() {
        let mut a = AllocatedSums::new(2);
        let mut o = OptimalSums::new(2);
        for c in 0..20_000 {
            let recs = camera_sample(3, c, &[1, 1]);
            a.add_camera_sample(&[1, 1], &recs);
            for r in &recs {
                o.add(r, &[1.0, 1.0]);
            }
            o.count += 1.0;
        }
        let sol = a.solve();
        assert!(!sol.fallback);
        let (ea, eo) = (a.estimate(&sol.alpha), o.estimate(&o.solve().alpha));
        assert!((ea - eo).abs().max_element() < 1e-9 * eo.x, "{ea} vs {eo}");
        assert!((ea.x - 3.0).abs() < 0.01, "{ea}");
    }

    /// A technique no camera sample draws gets α = 0 from the robust solve
    /// and the estimate is that of the techniques drawn.
    #[test]
    fn a_technique_never_drawn_gets_no_weight() {
        let mut a = AllocatedSums::new(2);
        for c in 0..20_000 {
            let recs = camera_sample(5, c, &[1, 0]);
            a.add_camera_sample(&[1, 0], &recs);
        }
        let sol = a.solve();
        assert_eq!(sol.alpha[1], DVec3::ZERO, "{sol:?}");
        assert_eq!(a.drawn[1], 0.0);
        assert!((a.estimate(&sol.alpha).x - 3.0).abs() < 0.02);
    }
}

//! Optimal MIS (Kondapaneni et al. 2019, Theorem 5.2 and Eq. 16): per-pixel
//! sums, the robust α solve and the direct/progressive estimates. f64 CPU
//! reference of `shaders/sample_pass.wgsl` (accumulation) and
//! `shaders/optimal.wgsl` (solve).
//!
//! With S(x) = 1/Σ_k n_k p_k(x) and W(x) = S(x) (p_1(x), …, p_N(x)):
//!   A = Σ W Wᵀ,  b = Σ f S W (per colour channel),  also Σ W and Σ f S,
//! summed over every technique sample of the pixel's M camera samples; α
//! solves A α = b and the estimate is (Eq. 16, a control variate)
//!   F = Σ_i α_i + (Σ f S − α · Σ W) / M.
//! E[Σ W_k] / M = ∫ p_k = 1 only if samples that contribute nothing are
//! counted too (see `SampleRecord`).
//!
//! Solve rule (same thresholds on CPU and GPU): Jacobi scaling
//! Â = D A D, D = diag(A)^{-1/2} (a technique with A_ii ≤ 0 gets α_i = 0);
//! cyclic Jacobi eigen-decomposition Â = V Λ Vᵀ (a rotation skipped when
//! |m_pq| ≤ ε √|m_pp m_qq|, ε the unit roundoff: f64 here, f32 or f64 on the
//! GPU; a sweep without one ends it); pseudo-inverse that keeps
//! eigenvalues λ > `EIGEN_REL_TOL` · λ_max; α = D V Λ⁺ Vᵀ D b. The condition
//! estimate is λ_max / λ_min of Â (∞ when an eigenvalue was dropped).
//! Non-finite sums or a non-finite α fall back to α = 0, the balance estimate,
//! and so do pixels with fewer than 4 camera samples per technique.

use super::{SampleRecord, MAX_TECHNIQUES};
use glam::DVec3;

/// Eigenvalues of the scaled matrix at or below this fraction of the largest
/// are treated as zero (f32 accumulation makes smaller ones noise).
pub const EIGEN_REL_TOL: f64 = 1e-5;
/// Cyclic Jacobi sweeps (converges quadratically; 8×8 needs ≲ 8).
pub const JACOBI_SWEEPS: usize = 12;
/// α is fitted only once a pixel holds this many camera samples per
/// technique (M ≥ 4 N); before, the balance estimate (α = 0) is used: fitted
/// to a handful of samples the direct estimator is biased and very noisy.
pub const MIN_SAMPLES_PER_TECHNIQUE: f64 = 4.0;

/// Per-pixel sums of the optimal-MIS estimators.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimalSums {
    pub n: usize,
    /// Camera samples M.
    pub count: f64,
    /// Vertex groups beyond M (`settings::PathDepth`: the last system of a
    /// path renderer gathers every deeper vertex; 0 for the others). The
    /// control variate of Eq. 16 subtracts Σ W − G per technique, G =
    /// M + `extra_groups` the groups whose E[Σ W_k] is 1 each.
    pub extra_groups: f64,
    pub sum_fs: DVec3,
    pub sum_w: [f64; MAX_TECHNIQUES],
    pub a: [[f64; MAX_TECHNIQUES]; MAX_TECHNIQUES],
    pub b: [DVec3; MAX_TECHNIQUES],
}

/// The solved α (per colour channel) and diagnostics.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub alpha: [DVec3; MAX_TECHNIQUES],
    /// λ_max / λ_min of the Jacobi-scaled A (∞ when rank-deficient).
    pub cond: f64,
    /// The solve fell back to α = 0 (balance) or dropped eigenvalues.
    pub fallback: bool,
}

impl OptimalSums {
    pub fn new(n: usize) -> OptimalSums {
        OptimalSums {
            n,
            count: 0.0,
            extra_groups: 0.0,
            sum_fs: DVec3::ZERO,
            sum_w: [0.0; MAX_TECHNIQUES],
            a: [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES],
            b: [DVec3::ZERO; MAX_TECHNIQUES],
        }
    }

    /// Add one technique sample; `counts` are the n_k.
    pub fn add(&mut self, r: &SampleRecord, counts: &[f64]) {
        let s = r.s(counts);
        let n = self.n;
        let mut w = [0.0; MAX_TECHNIQUES];
        for k in 0..n {
            w[k] = s * r.p[k];
        }
        self.sum_fs += r.f * s;
        for j in 0..n {
            self.sum_w[j] += w[j];
            self.b[j] += r.f * (s * w[j]);
            for k in 0..n {
                self.a[j][k] += w[j] * w[k];
            }
        }
    }

    /// Add the sums of another pixel accumulator (exact merge).
    pub fn merge(&mut self, o: &OptimalSums) {
        self.count += o.count;
        self.extra_groups += o.extra_groups;
        self.sum_fs += o.sum_fs;
        for j in 0..self.n {
            self.sum_w[j] += o.sum_w[j];
            self.b[j] += o.b[j];
            for k in 0..self.n {
                self.a[j][k] += o.a[j][k];
            }
        }
    }

    /// The robust solve of A α = b (see the module documentation), or the
    /// balance fallback while M < `MIN_SAMPLES_PER_TECHNIQUE` · N.
    pub fn solve(&self) -> Solution {
        if self.count < MIN_SAMPLES_PER_TECHNIQUE * self.n as f64 {
            return Solution { alpha: [DVec3::ZERO; MAX_TECHNIQUES], cond: f64::INFINITY, fallback: true };
        }
        solve(self.n, &self.a, &self.b)
    }

    /// Eq. 16: Σ α + (Σ f S − α·Σ W) / M (the direct-lighting part; emission
    /// seen directly is added separately), with Σ α · G / M when the system
    /// holds G ≠ M vertex groups.
    pub fn estimate(&self, alpha: &[DVec3; MAX_TECHNIQUES]) -> DVec3 {
        if self.count <= 0.0 {
            return DVec3::ZERO;
        }
        let mut sum_alpha = DVec3::ZERO;
        let mut alpha_w = DVec3::ZERO;
        for k in 0..self.n {
            sum_alpha += alpha[k];
            alpha_w += alpha[k] * self.sum_w[k];
        }
        if self.extra_groups != 0.0 {
            sum_alpha *= (self.count + self.extra_groups) / self.count;
        }
        sum_alpha + (self.sum_fs - alpha_w) / self.count
    }
}

/// Robust solve of the N×N symmetric system (shared by the CPU estimators).
pub fn solve(n: usize, a: &[[f64; MAX_TECHNIQUES]; MAX_TECHNIQUES], b: &[DVec3; MAX_TECHNIQUES]) -> Solution {
    let zero = Solution { alpha: [DVec3::ZERO; MAX_TECHNIQUES], cond: f64::INFINITY, fallback: true };
    let finite = (0..n).all(|j| b[j].is_finite() && (0..n).all(|k| a[j][k].is_finite()));
    if !finite || n == 0 {
        return zero;
    }
    // Jacobi scaling.
    let mut d = [0.0; MAX_TECHNIQUES];
    for j in 0..n {
        d[j] = if a[j][j] > 0.0 { 1.0 / a[j][j].sqrt() } else { 0.0 };
    }
    let mut m = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    for j in 0..n {
        for k in 0..n {
            m[j][k] = d[j] * a[j][k] * d[k];
        }
    }
    let (lambda, v) = jacobi_eigen(n, m);
    let lmax = (0..n).map(|j| lambda[j]).fold(0.0, f64::max);
    if lmax <= 0.0 {
        return zero;
    }
    let mut kept_min = f64::INFINITY;
    let mut dropped = false;
    let mut alpha = [DVec3::ZERO; MAX_TECHNIQUES];
    // α = D V Λ⁺ Vᵀ D b
    for e in 0..n {
        if lambda[e] <= EIGEN_REL_TOL * lmax {
            dropped = true;
            continue;
        }
        kept_min = kept_min.min(lambda[e]);
        let mut proj = DVec3::ZERO;
        for j in 0..n {
            proj += b[j] * (d[j] * v[j][e]);
        }
        proj /= lambda[e];
        for j in 0..n {
            alpha[j] += proj * (d[j] * v[j][e]);
        }
    }
    if !(0..n).all(|j| alpha[j].is_finite()) {
        return zero;
    }
    let dropped = dropped || (0..n).any(|j| d[j] == 0.0);
    Solution { alpha, cond: if dropped { f64::INFINITY } else { lmax / kept_min }, fallback: dropped }
}

/// Cyclic Jacobi eigenvalue algorithm: eigenvalues and eigenvectors (columns).
pub fn jacobi_eigen(n: usize, mut m: [[f64; MAX_TECHNIQUES]; MAX_TECHNIQUES]) -> ([f64; MAX_TECHNIQUES], [[f64; MAX_TECHNIQUES]; MAX_TECHNIQUES]) {
    let mut v = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    for (j, row) in v.iter_mut().enumerate().take(n) {
        row[j] = 1.0;
    }
    for _ in 0..JACOBI_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                // Rutishauser's test: skip a rotation that would move the
                // eigenvalues by less than f64 rounds (relative to the diagonal).
                if m[p][q].abs() <= f64::EPSILON * (m[p][p] * m[q][q]).abs().sqrt() {
                    continue;
                }
                rotated = true;
                // Rotation that zeroes m[p][q] (Golub & Van Loan 8.4).
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let mkp = m[k][p];
                    let mkq = m[k][q];
                    m[k][p] = c * mkp - s * mkq;
                    m[k][q] = s * mkp + c * mkq;
                }
                for k in 0..n {
                    let mpk = m[p][k];
                    let mqk = m[q][k];
                    m[p][k] = c * mpk - s * mqk;
                    m[q][k] = s * mpk + c * mqk;
                }
                for row in v.iter_mut().take(n) {
                    let vkp = row[p];
                    let vkq = row[q];
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut lambda = [0.0; MAX_TECHNIQUES];
    for j in 0..n {
        lambda[j] = m[j][j];
    }
    (lambda, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(rows: &[&[f64]]) -> [[f64; MAX_TECHNIQUES]; MAX_TECHNIQUES] {
        let mut m = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
        for (j, r) in rows.iter().enumerate() {
            for (k, x) in r.iter().enumerate() {
                m[j][k] = *x;
            }
        }
        m
    }

    #[test]
    fn well_conditioned_solve_is_exact() {
        let a = mat(&[&[4.0, 1.0, 0.5], &[1.0, 3.0, 0.2], &[0.5, 0.2, 2.0]]);
        let x = [DVec3::new(1.0, -2.0, 0.5), DVec3::new(0.3, 0.1, -1.0), DVec3::new(2.0, 0.0, 1.0)];
        let mut b = [DVec3::ZERO; MAX_TECHNIQUES];
        for j in 0..3 {
            for k in 0..3 {
                b[j] += x[k] * a[j][k];
            }
        }
        let s = solve(3, &a, &b);
        for k in 0..3 {
            assert!((s.alpha[k] - x[k]).abs().max_element() < 1e-10, "{:?}", s.alpha[k]);
        }
        assert!(!s.fallback && s.cond > 1.0 && s.cond < 10.0);
    }

    #[test]
    fn singular_duplicate_technique_gives_min_norm_solution() {
        // Two identical techniques: A = [[1,1],[1,1]]·c, b = (2,2): α1 + α2 = 2.
        let a = mat(&[&[1.0, 1.0], &[1.0, 1.0]]);
        let b = [DVec3::splat(2.0), DVec3::splat(2.0), DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO];
        let s = solve(2, &a, &b);
        assert!((s.alpha[0].x - 1.0).abs() < 1e-12 && (s.alpha[1].x - 1.0).abs() < 1e-12);
        assert!(s.fallback && s.cond.is_infinite());
    }

    #[test]
    fn zero_and_nan_fall_back_to_balance() {
        let z = solve(2, &mat(&[&[0.0, 0.0], &[0.0, 0.0]]), &[DVec3::ZERO; MAX_TECHNIQUES]);
        assert!(z.alpha.iter().all(|a| *a == DVec3::ZERO) && z.fallback);
        let nan = solve(2, &mat(&[&[f64::NAN, 0.0], &[0.0, 1.0]]), &[DVec3::ONE; MAX_TECHNIQUES]);
        assert!(nan.alpha.iter().all(|a| *a == DVec3::ZERO) && nan.fallback);
    }
}

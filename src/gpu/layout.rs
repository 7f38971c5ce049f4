//! Per-pixel buffer layouts shared by the sample pass, the solve pass and the
//! readback (WGSL `SUM_*` constants in shaders/common.wgsl).
//!
//! sums, per pixel: [0..3) estimate sum RGB (heuristics: Le + weighted
//! contributions; optimal: Le; progressive: Le + Eq. 16 terms), [3] camera
//! samples M; optimal estimators add Σ f S (3), Σ W (N), A as the packed upper
//! triangle (N(N+1)/2, row-major) and b (3N, RGB per technique).
//! solved, per pixel: [F.rgb, cond, α (3N)].

use crate::settings::Estimator;

pub const SUM_FS: usize = 4;
pub const SUM_W: usize = 7;

/// Floats per pixel in the sums buffer (without AOV sums).
pub fn sums_stride(e: Estimator, n: usize) -> usize {
    match e {
        Estimator::Heuristic => 4,
        _ => aov_base(n),
    }
}

/// Floats per pixel with `--aov`: after b, each technique's own image
/// (Σ f / (n_i p_i) over its samples, RGB) and its weight statistics
/// [samples with f_L > 0, Σ n_i p_i S, Σ p_i / f_L, Σ_k n_i p_i S p_k / f_L (N)].
pub fn sums_stride_aov(e: Estimator, n: usize, aov: bool) -> usize {
    if aov && e != Estimator::Heuristic { aov_base(n) + 3 * n + n * (n + 3) } else { sums_stride(e, n) }
}

/// Offset of the AOV sums.
pub fn aov_base(n: usize) -> usize {
    SUM_W + n + n * (n + 1) / 2 + 3 * n
}

/// Offset of technique i's own image (RGB).
pub fn technique_image_index(n: usize, i: usize) -> usize {
    aov_base(n) + 3 * i
}

/// Offset of technique i's weight statistics (N + 3 floats).
pub fn weight_stats_index(n: usize, i: usize) -> usize {
    aov_base(n) + 3 * n + i * (n + 3)
}

/// Offset of A_jk (j ≤ k) within a pixel.
pub fn a_index(n: usize, j: usize, k: usize) -> usize {
    let (j, k) = if j <= k { (j, k) } else { (k, j) };
    SUM_W + n + j * n - j * (j + 1) / 2 + k
}

/// Offset of b_k (RGB) within a pixel.
pub fn b_index(n: usize, k: usize) -> usize {
    SUM_W + n + n * (n + 1) / 2 + 3 * k
}

/// The optimal-MIS sums of one pixel's values (`pixel` starts at the pixel).
pub fn optimal_sums(pixel: &[f64], n: usize) -> crate::mis::optimal::OptimalSums {
    use glam::DVec3;
    let s = pixel;
    let mut o = crate::mis::optimal::OptimalSums::new(n);
    o.count = s[3];
    o.sum_fs = DVec3::new(s[SUM_FS], s[SUM_FS + 1], s[SUM_FS + 2]);
    for j in 0..n {
        o.sum_w[j] = s[SUM_W + j];
        let b = b_index(n, j);
        o.b[j] = DVec3::new(s[b], s[b + 1], s[b + 2]);
        for k in 0..n {
            o.a[j][k] = s[a_index(n, j, k)];
        }
    }
    o
}

/// Floats per pixel in the solved buffer.
pub fn solved_stride(n: usize) -> usize {
    4 + 3 * n
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn packed_triangle_is_dense_and_disjoint() {
        for n in 1..=8 {
            let mut seen = vec![false; sums_stride(Estimator::Optimal, n)];
            for j in 0..n {
                for k in j..n {
                    let i = a_index(n, j, k);
                    assert!(!seen[i]);
                    seen[i] = true;
                }
                for c in 0..3 {
                    assert!(!seen[b_index(n, j) + c]);
                    seen[b_index(n, j) + c] = true;
                }
                seen[SUM_W + j] = true;
            }
            assert!(seen[SUM_W..].iter().all(|&s| s), "n = {n}");
        }
    }
}

//! Accumulator sums from one layout into another: a fixed render's pixels
//! in the layout of adaptive allocation (`accum::merge` and
//! `Accumulators::merge` when an adaptive render's sums are merged in).

use super::header::AccumHeader;
use crate::pixel_layout::PixelLayout;
use anyhow::Result;

/// A file's pixels (`h`'s layout) in the merged layout `to`: a fixed
/// render's converted when an adaptive one is merged in.
pub fn as_merged(h: &AccumHeader, to: &AccumHeader, data: Vec<f64>) -> Result<Vec<f64>> {
    if h.allocated == to.allocated {
        return Ok(data);
    }
    let (from, into) = (h.layout()?, to.layout()?);
    let counts = h.technique_set()?.counts();
    Ok(data.chunks_exact(h.stride).flat_map(|p| allocated_pixel(p, &from, &into, &counts)).collect())
}

/// One pixel of a fixed render's sums in the allocation's layout `into`:
/// the same values first, then, with A and b, per optimal system
/// Σ f S = Σ_j n_j b_j, Σ W_j = Σ_k n_k A_jk and M_k = its groups (every
/// technique drawn in every group), and no pilot moments (zeros; the
/// allocation is chosen).
pub fn allocated_pixel(pixel: &[f64], from: &PixelLayout, into: &PixelLayout, counts: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; into.sums_stride()];
    out[..from.sums_stride()].copy_from_slice(&pixel[..from.sums_stride()]);
    if from.has_ab() {
        for sys in 0..from.systems() {
            into.put_fixed_allocated_sums(&mut out, &from.fixed_sums_of(pixel, counts, sys), sys);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::{SampleRecord, MAX_TECHNIQUES};
    use crate::settings::{Estimator, PathDepth};
    use glam::DVec3;

    /// A fixed render's pixel in the allocation's layout solves to the
    /// same estimate (every technique drawn in every group: the allocated
    /// form is Eq. 16), to rounding; direct light and paths (two systems,
    /// the second with more groups than camera samples).
    #[test]
    fn a_fixed_pixel_converted_solves_alike() {
        let counts = [1.0, 2.0];
        let n = counts.len();
        let mut sums = crate::mis::optimal::OptimalSums::new(n);
        for k in 0..40 {
            let x = (k as f64 + 0.5) / 40.0;
            let mut p = [0.0; MAX_TECHNIQUES];
            (p[0], p[1]) = (1.0, 2.0 * x);
            sums.add(&SampleRecord { technique: k % 2, f: DVec3::new(1.0 + x, 2.0 * x, 0.5), p }, &counts);
            if k % 3 == 0 {
                sums.count += 1.0;
            }
        }
        for path in [PathDepth::default(), PathDepth { max_depth: 4, ..PathDepth::default() }] {
            converts_alike(&sums, &counts, path);
        }
    }

    /// `sums` as every system of a pixel of `path` (the further systems'
    /// values scaled, their groups more than M), converted and solved.
    fn converts_alike(sums: &crate::mis::optimal::OptimalSums, counts: &[f64], path: PathDepth) {
        let n = counts.len();
        let from = PixelLayout::new(Estimator::Optimal, n, false, path, false);
        let into = PixelLayout::new(Estimator::Optimal, n, false, path, true);
        let mut pixel = vec![0.0; from.sums_stride()];
        pixel[crate::pixel_layout::SUM_COUNT] = sums.count;
        for sys in 0..from.systems() {
            let (base, scale) = (crate::pixel_layout::system_base(n, false, sys), 1.0 + sys as f64 * 0.7);
            for j in 0..n {
                let b = base + crate::pixel_layout::b_index(n, j);
                pixel[b..b + 3].copy_from_slice(&(sums.b[j] * scale).to_array());
                for k in j..n {
                    pixel[base + crate::pixel_layout::a_index(n, j, k)] = sums.a[j][k] * scale;
                }
            }
            if !path.is_direct() {
                pixel[crate::pixel_layout::groups_index(n, false, sys)] = sums.count * scale;
            }
        }
        let converted = allocated_pixel(&pixel, &from, &into, counts);
        assert_eq!(converted.len(), into.sums_stride());
        let header = |allocated| AccumHeader {
            scene_hash: "0".into(),
            scene_name: "t".into(),
            width: 1,
            height: 1,
            method: "optimal".into(),
            techniques: "bsdf=1,light-power=2".into(),
            aov: false,
            stride: if allocated { into.sums_stride() } else { from.sums_stride() },
            spp: 1,
            seeds: vec![0],
            path,
            allocated,
            allocations: vec![if allocated { "adaptive" } else { "fixed" }.into()],
        };
        let (a, _) = crate::accum::solve_pixels(&header(false), &pixel).unwrap();
        let (b, _) = crate::accum::solve_pixels(&header(true), &converted).unwrap();
        for c in 0..3 {
            assert!((a[0][c] - b[0][c]).abs() <= 1e-6 * a[0][c].abs().max(1e-6), "{a:?} vs {b:?}");
        }
        assert!(a[0][0] > 0.1, "{path:?}");
    }
}

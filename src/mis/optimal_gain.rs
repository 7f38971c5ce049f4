//! The optimal estimators' part of the allocation prediction (issue 47,
//! Deliver 2): how much less variance than the balance heuristic the
//! control variate of Eq. 16 leaves with other technique counts n′.
//!
//! With n′ fixed, m = Σ_k n′_k p_k and s the techniques with n′_k > 0
//! (the kernels' masked control variate, `mis::allocated`: a technique not
//! drawn has α_k = 0), the estimator Σ α + Σ (f − α·p) / m has, per camera
//! sample,
//!
//! ```text
//! Var(α) = ∫ (f − α·p)² / m − Σ_{j∈s} n′_j (b_j − (A α)_j)²,
//! A_ij = ∫ p_i p_j / m,   b_i = ∫ f p_i / m   (i, j ∈ s),
//! ```
//!
//! the balance heuristic's at α = 0 and ∫ f²/m − bᵀ A⁻¹ b at the optimum
//! α = A⁻¹ b, where the second term vanishes. The optimal variance is the
//! balance variance less the gain G = bᵀ A⁻¹ b − Σ_j n′_j b_j² ≥ 0 (0 for
//! one technique: A = 1/n′).
//!
//! The pilot has b already (`EntryMoments::first`). Of A it sums only the
//! off-diagonal Σ p_i p_j S / m (`EntryMoments::cross`, every record with
//! a density, f = 0 included); the diagonal follows exactly from
//! ∫ p_i = 1 over a technique's sample space (its failure records
//! included): Σ_{j∈s} n′_j A_ij = ∫ p_i m / m = 1, so
//! A_ii = (1 − Σ_{j≠i} n′_j A_ij) / n′_i. Estimated from samples, the
//! diagonal alone would miss that identity by a few per cent
//! (tests/suite/allocation_proxy.rs) and A would not reduce to 1/n′.
//!
//! A camera sample's technique samples share its shading point x
//! (`mis::camera_share`). The optimal α is the pixel's, not x's, so at x
//! the second term of Var(α) does not vanish; taking A's variation
//! between the shading points of a tile as small beside b's, the shared
//! variance is the balance shared variance less the same pooled G
//! (`EntryMoments::variance_sharing`; docs/allocation-design.md).

use super::optimal::solve;
use super::MAX_TECHNIQUES;
use glam::DVec3;

/// Techniques up to which the pilot sums A's off-diagonal per menu entry:
/// 1 float per entry for two techniques, 3 for three. Four would add 6 ×
/// 15 floats per allocation system to the pilot kernel's registers (its 91
/// already): there the optimal estimators are predicted by the balance
/// variance (the proxy; docs/allocation-design.md).
pub const MAX_CROSS_TECHNIQUES: usize = 3;

/// Pairs i < j of `MAX_CROSS_TECHNIQUES` techniques.
pub const MAX_CROSS: usize = MAX_CROSS_TECHNIQUES * (MAX_CROSS_TECHNIQUES - 1) / 2;

/// Floats of A's off-diagonal per menu entry for `n` techniques: the pairs
/// i < j, or 0 beyond `MAX_CROSS_TECHNIQUES`.
pub fn cross_floats(n: usize) -> usize {
    if (2..=MAX_CROSS_TECHNIQUES).contains(&n) {
        n * (n - 1) / 2
    } else {
        0
    }
}

/// Index of the pair i < j among `n` techniques' (row-major: (0, 1), (0, 2),
/// …, (1, 2), …; shaders/pixel_layout.wgsl `cross_pair_index`).
pub fn cross_index(n: usize, i: usize, j: usize) -> usize {
    debug_assert!(i < j && j < n);
    i * (2 * n - i - 1) / 2 + (j - i - 1)
}

/// The gain G = bᵀ A⁻¹ b − Σ_j n′_j b_j² per camera sample of the optimal
/// estimator over the balance heuristic with `counts` n′, from one entry's
/// pilot sums over `camera_samples` camera samples: `cross` Σ p_i p_j S / m
/// (`cross_index`), `first` Σ f p_i S / m. 0 with one technique drawn,
/// without cross sums (`cross_floats` 0) or where A's estimate leaves
/// nothing to solve; A⁻¹ is the robust solve's (`optimal::solve`: the
/// pseudo-inverse of A's positive part).
pub fn gain(cross: &[f64], first: &[f64], counts: &[u32], camera_samples: f64) -> f64 {
    let n = counts.len();
    let s: Vec<usize> = (0..n).filter(|&k| counts[k] > 0).collect();
    if s.len() < 2 || cross_floats(n) == 0 || !(camera_samples > 0.0) {
        return 0.0;
    }
    let m = camera_samples;
    let mut a = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    let mut b = [DVec3::ZERO; MAX_TECHNIQUES];
    for (x, &i) in s.iter().enumerate() {
        b[x] = DVec3::splat(first[i] / m);
        for (y, &j) in s.iter().enumerate() {
            if x != y {
                a[x][y] = cross[cross_index(n, i.min(j), i.max(j))] / m;
            }
        }
    }
    for (x, &i) in s.iter().enumerate() {
        let off: f64 = s.iter().enumerate().filter(|&(y, _)| y != x).map(|(y, &j)| counts[j] as f64 * a[x][y]).sum();
        a[x][x] = (1.0 - off) / counts[i] as f64;
    }
    let alpha = solve(s.len(), &a, &b).alpha;
    let quad: f64 = (0..s.len()).map(|x| b[x].x * alpha[x].x).sum();
    let balance: f64 = s.iter().enumerate().map(|(x, &i)| counts[i] as f64 * b[x].x * b[x].x).sum();
    let g = quad - balance;
    if g.is_finite() {
        g.max(0.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_indexed_row_major() {
        for n in 2..=MAX_TECHNIQUES {
            let mut k = 0;
            for i in 0..n {
                for j in i + 1..n {
                    assert_eq!(cross_index(n, i, j), k, "{n}: ({i}, {j})");
                    k += 1;
                }
            }
        }
        assert_eq!((cross_floats(1), cross_floats(2), cross_floats(3), cross_floats(4)), (0, 1, 3, 0));
    }

    /// On [0, 1], f = 1 + x, technique 0 uniform and technique 1 of density
    /// 2x, one sample each, by quadrature: the gain is the difference of
    /// the balance variance ∫ f²/m − Σ n′ b² and the optimal ∫ f²/m − bᵀA⁻¹b
    /// computed with the full A; with f = c_0 p_0 + c_1 p_1 (a combination
    /// of the densities) the optimal variance is 0.
    #[test]
    fn the_gain_is_balance_less_optimal_variance() {
        const G: usize = 100_000;
        let p = |x: f64| [1.0, 2.0 * x];
        for (f, exact_zero) in [(&(|x: f64| 1.0 + x) as &dyn Fn(f64) -> f64, false), (&|x: f64| 0.3 + 1.4 * x, true), (&|x: f64| (6.0 * x).sin().abs(), false)]
        {
            for counts in [[1u32, 1], [2, 1], [1, 2]] {
                let (mut cross, mut first, mut second, mut a) = (0.0, [0.0; 2], 0.0, [[0.0; 2]; 2]);
                for g in 0..G {
                    let x = (g as f64 + 0.5) / G as f64;
                    let pp = p(x);
                    let m = counts[0] as f64 * pp[0] + counts[1] as f64 * pp[1];
                    let w = 1.0 / (m * G as f64);
                    cross += pp[0] * pp[1] * w;
                    for i in 0..2 {
                        first[i] += f(x) * pp[i] * w;
                        for j in 0..2 {
                            a[i][j] += pp[i] * pp[j] * w;
                        }
                    }
                    second += f(x) * f(x) * w;
                }
                let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
                let quad = (a[1][1] * first[0] * first[0] - 2.0 * a[0][1] * first[0] * first[1] + a[0][0] * first[1] * first[1]) / det;
                let balance = second - (0..2).map(|i| counts[i] as f64 * first[i] * first[i]).sum::<f64>();
                let optimal = second - quad;
                let got = gain(&[cross], &first, &counts, 1.0);
                // (Tolerances relative to ∫ f²/m: f = 1 + x with n′ = (2, 1) is f/m = 1/2, no variance at all.)
                assert!((got - (balance - optimal)).abs() <= 1e-6 * second, "{counts:?}: gain {got}, balance {balance} − optimal {optimal}");
                if exact_zero {
                    assert!((balance - got).abs() <= 1e-6 * second, "{counts:?}: f in the span of the densities, optimal {}", balance - got);
                }
            }
        }
    }

    /// The prediction from pilot samples (`EntryMoments`, drawn with one
    /// sample of each technique) matches the optimal variance and its gain
    /// over the balance heuristic by quadrature for other counts: on
    /// [0, 1], densities 1, 2x and 2(1 − x), light f = 0.2 + 2x (0.2 p_0 +
    /// p_1: no variance left wherever both are drawn) and the same light on
    /// [0, 0.7) only, so the records beyond (f = 0) are a part of A that
    /// the prediction must count.
    #[test]
    fn pilot_samples_predict_the_optimal_variance_of_other_counts() {
        use crate::mis::allocation::EntryMoments;
        let p = |x: f64| [1.0, 2.0 * x, 2.0 * (1.0 - x)];
        let inverse: [fn(f64) -> f64; 3] = [|u| u, |u: f64| u.sqrt(), |u: f64| 1.0 - (1.0 - u).sqrt()];
        const K: usize = 40_000;
        let drawn = [1u32, 1, 1];
        type Light = fn(f64) -> f64;
        let lights: [(Light, bool); 2] = [(|x| 0.2 + 2.0 * x, true), (|x| if x < 0.7 { 0.2 + 2.0 * x } else { 0.0 }, false)];
        for (f, spanned) in lights {
            for counts in [[1u32, 1, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1], [2, 1, 1], [1, 0, 0]] {
                let mut em = EntryMoments::default();
                for inv in inverse {
                    for j in 0..K {
                        let x = inv((j as f64 + 0.5) / K as f64);
                        em.add(f(x), &p(x), &drawn, &counts);
                    }
                }
                // Quadrature over the drawn techniques s.
                let s: Vec<usize> = (0..3).filter(|&k| counts[k] > 0).collect();
                let (mut a, mut b, mut second) = ([[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES], [DVec3::ZERO; MAX_TECHNIQUES], 0.0);
                const G: usize = 200_000;
                for g in 0..G {
                    let x = (g as f64 + 0.5) / G as f64;
                    let pp = p(x);
                    let m: f64 = (0..3).map(|k| counts[k] as f64 * pp[k]).sum();
                    second += f(x) * f(x) / m / G as f64;
                    for (i, &ki) in s.iter().enumerate() {
                        b[i] += DVec3::splat(f(x) * pp[ki] / m / G as f64);
                        for (j, &kj) in s.iter().enumerate() {
                            a[i][j] += pp[ki] * pp[kj] / m / G as f64;
                        }
                    }
                }
                let alpha = solve(s.len(), &a, &b).alpha;
                let exact = second - (0..s.len()).map(|i| b[i].x * alpha[i].x).sum::<f64>();
                let exact_gain = (0..s.len()).map(|i| b[i].x * alpha[i].x - counts[s[i]] as f64 * b[i].x * b[i].x).sum::<f64>();
                let got = em.variance_sharing(&counts, &drawn, K as f64, None, true).unwrap();
                let balance = em.variance(&counts, &drawn, K as f64).unwrap();
                let tol = 1e-4 * second;
                assert!((got - exact).abs() <= 0.01 * exact + tol, "{counts:?}: predicted {got}, exact {exact} (balance {balance})");
                assert!(((balance - got) - exact_gain).abs() <= 0.02 * exact_gain + tol, "{counts:?}: gain {}, exact {exact_gain}", balance - got);
                if spanned && counts[0] > 0 && counts[1] > 0 {
                    assert!(got <= tol && balance > 0.01 * second, "{counts:?}: f in the densities' span, optimal {got} (balance {balance})");
                }
            }
        }
    }

    /// One technique drawn gains nothing; a technique not drawn does not
    /// enter A; two proportional densities (A singular) gain nothing and
    /// stay finite.
    #[test]
    fn one_technique_or_a_singular_system_gains_nothing() {
        assert_eq!(gain(&[0.4], &[0.5, 0.3], &[1, 0], 1.0), 0.0);
        assert_eq!(gain(&[0.4, 0.2, 0.1], &[0.5, 0.3, 0.2], &[0, 0, 2], 1.0), 0.0);
        // p_0 = p_1 = 1 on [0, 1], n′ = (1, 1): A_01 = 1/2, b_0 = b_1.
        let g = gain(&[0.5], &[0.7, 0.7], &[1, 1], 1.0);
        assert!(g.abs() < 1e-9, "{g}");
        assert_eq!(gain(&[f64::NAN], &[0.7, 0.7], &[1, 1], 1.0), 0.0);
    }
}

//! The paper's canonical 1D setting: exact A, b and variances by quadrature,
//! and a Monte Carlo check of the estimator itself.

use omis::mis::canonical::{exact, one_perfect_technique, two_bumps, variance, Problem};
use omis::mis::optimal::OptimalSums;
use omis::mis::{SampleRecord, MAX_TECHNIQUES};
use omis::util::rng::rand;

#[test]
fn optimal_variance_is_balance_minus_var_g_and_never_worse_than_any_technique() {
    for pr in [two_bumps(), one_perfect_technique()] {
        let e = exact(&pr);
        let rel = (e.var_optimal - (e.var_balance - e.var_g)).abs() / e.var_balance;
        assert!(rel < 1e-6, "{}: Var[opt] {} vs Var[bal] − Var[G] {}", pr.name, e.var_optimal, e.var_balance - e.var_g);
        assert!(e.var_g >= 0.0);
        let best = e.var_single.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(e.var_optimal <= best * (1.0 + 1e-6) + 1e-12, "{}: optimal {} vs best single {}", pr.name, e.var_optimal, best);
        assert!(e.var_optimal <= e.var_balance);
        // α* minimises the variance: any perturbation increases it.
        for k in 0..3 {
            let mut a = e.alpha;
            a[k] += 0.05 * (1.0 + e.alpha[k].abs());
            assert!(variance(&pr, a) > e.var_optimal);
        }
    }
}

#[test]
fn balance_can_be_worse_than_the_best_single_technique() {
    let e = exact(&one_perfect_technique());
    let best = e.var_single.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(best < 1e-6 * e.var_balance, "technique 1 alone is exact: {best}");
    assert!(e.var_balance > 1e-4, "balance is noisy: {}", e.var_balance);
    // Optimal recovers the perfect technique (α ≈ (3, 0, 0)).
    assert!(e.var_optimal < 1e-6 * e.var_balance, "{}", e.var_optimal);
}

/// Sample a density on [0, 1] by inverting its CDF on a grid.
fn sampler(p: fn(f64) -> f64) -> impl Fn(f64) -> f64 {
    let n = 4096;
    let mut cdf = vec![0.0];
    for i in 0..n {
        let x = (i as f64 + 0.5) / n as f64;
        cdf.push(cdf[i] + p(x) / n as f64);
    }
    let total = cdf[n];
    move |u: f64| {
        let t = u * total;
        let i = cdf.partition_point(|&c| c <= t).clamp(1, n) - 1;
        let f = (t - cdf[i]) / (cdf[i + 1] - cdf[i]).max(1e-300);
        (i as f64 + f) / n as f64
    }
}

/// The direct estimator built from OptimalSums converges to the integral and
/// its α to the exact α*; per-iteration variance with α* matches quadrature.
#[test]
fn monte_carlo_direct_estimator_matches_the_exact_solution() {
    let pr: Problem = two_bumps();
    let e = exact(&pr);
    let samplers = [sampler(pr.p[0]), sampler(pr.p[1]), sampler(pr.p[2])];
    let counts = [1.0, 1.0, 1.0];
    let mut sums = OptimalSums::new(3);
    let iters = 100_000u32;
    let (mut m1, mut m2) = (0.0, 0.0);
    for it in 0..iters {
        let mut one = OptimalSums::new(3);
        one.count = 1.0;
        for i in 0..3 {
            let x = samplers[i](rand(1, it, i as u32, 0) as f64);
            let mut p = [0.0; MAX_TECHNIQUES];
            for k in 0..3 {
                p[k] = (pr.p[k])(x);
            }
            let r = SampleRecord { technique: i, f: glam::DVec3::splat((pr.f)(x)), p };
            one.add(&r, &counts);
        }
        let alpha = [
            glam::DVec3::splat(e.alpha[0]),
            glam::DVec3::splat(e.alpha[1]),
            glam::DVec3::splat(e.alpha[2]),
            glam::DVec3::ZERO,
            glam::DVec3::ZERO,
            glam::DVec3::ZERO,
            glam::DVec3::ZERO,
            glam::DVec3::ZERO,
        ];
        let v = one.estimate(&alpha).x;
        m1 += v;
        m2 += v * v;
        sums.merge(&one);
    }
    let n = iters as f64;
    let var = m2 / n - (m1 / n).powi(2);
    assert!((var - e.var_optimal).abs() < 0.05 * e.var_optimal + 1e-9, "MC var {var} vs exact {}", e.var_optimal);
    let sol = sums.solve();
    let f = sums.estimate(&sol.alpha).x;
    assert!((f - e.integral).abs() < 4.0 * (e.var_optimal / n).sqrt() + 1e-4, "F {f} vs {}", e.integral);
    for k in 0..3 {
        assert!((sol.alpha[k].x - e.alpha[k]).abs() < 0.05 * e.alpha.iter().map(|a| a.abs()).fold(0.0, f64::max), "α {:?} vs {:?}", sol.alpha, e.alpha);
        // Σ W_k / M estimates ∫ p_k = 1.
        assert!((sums.sum_w[k] / sums.count - 1.0).abs() < 0.01);
    }
}

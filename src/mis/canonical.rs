//! The paper's canonical 1D setting (Kondapaneni et al. 2019, Sec. 5): a 1D
//! integrand on [0, 1], three techniques, one sample each, with the exact
//! technique matrix A, contribution vector b and variances by quadrature.
//!
//! One iteration of the estimator with fixed α is
//!   F̂ = Σ_k α_k + Σ_i (f(X_i) − α·p(X_i)) S(X_i),   X_i ~ p_i,  S = 1/Σ_k p_k.
//! Exactly: A = ∫ p pᵀ S dx, b = ∫ f p S dx, α* = A⁻¹ b, and
//!   Var[F̂] = ∫ (f − α·p)² S dx − Σ_i (∫ (f − α·p) S p_i dx)².
//! α = 0 is the balance heuristic; F̂ = balance − G with the control variate
//! G = Σ_i (α·p)(X_i) S(X_i) − Σ α_k, and at α* Var[optimal] = Var[balance] − Var[G].

use super::optimal::solve;
use super::MAX_TECHNIQUES;
use glam::DVec3;

/// A 1D problem: the integrand and three normalised densities on [0, 1].
pub struct Problem {
    pub name: &'static str,
    pub f: fn(f64) -> f64,
    pub p: [fn(f64) -> f64; 3],
}

fn gauss(x: f64, mu: f64, s: f64) -> f64 {
    (-0.5 * ((x - mu) / s).powi(2)).exp()
}

fn quad(g: impl Fn(f64) -> f64) -> f64 {
    let n = QUAD_POINTS;
    (0..n).map(|i| g((i as f64 + 0.5) / n as f64)).sum::<f64>() / n as f64
}
const QUAD_POINTS: usize = 100_000;

fn bump_a(x: f64) -> f64 {
    gauss(x, 0.3, 0.05)
}
fn bump_b(x: f64) -> f64 {
    gauss(x, 0.7, 0.1)
}
// Truncated-Gaussian densities, normalised numerically on [0, 1] once.
fn p_a(x: f64) -> f64 {
    static N: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    bump_a(x) / *N.get_or_init(|| quad(bump_a))
}
fn p_b(x: f64) -> f64 {
    static N: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    bump_b(x) / *N.get_or_init(|| quad(bump_b))
}
fn p_uniform(_: f64) -> f64 {
    1.0
}
fn p_ramp(x: f64) -> f64 {
    2.0 * x
}

/// Two bumps over a floor; techniques: one per bump and uniform (defensive).
pub fn two_bumps() -> Problem {
    // Not in the span of the densities, so no α makes the variance vanish.
    Problem { name: "two bumps", f: |x| bump_a(x) * (1.0 + x) + 0.5 * gauss(x, 0.75, 0.08) + 0.1 + 0.3 * x * x, p: [p_a, p_b, p_uniform] }
}

/// f ∝ p_1: technique 1 alone is exact; balance with two poor techniques is worse.
pub fn one_perfect_technique() -> Problem {
    Problem { name: "one perfect technique", f: |x| 3.0 * p_a(x), p: [p_a, p_ramp, p_b] }
}

/// Exact quantities of a problem.
#[derive(Debug, Clone)]
pub struct Exact {
    pub integral: f64,
    pub alpha: [f64; 3],
    pub var_balance: f64,
    pub var_optimal: f64,
    /// Var[G] at α*.
    pub var_g: f64,
    /// Var of technique i alone with its one sample: Var_i[f / p_i].
    pub var_single: [f64; 3],
}

/// Σ_i Var_i[(f − α·p) S] for a fixed α, by quadrature.
pub fn variance(pr: &Problem, alpha: [f64; 3]) -> f64 {
    let g = |x: f64| {
        let p = [(pr.p[0])(x), (pr.p[1])(x), (pr.p[2])(x)];
        let s = 1.0 / (p[0] + p[1] + p[2]);
        ((pr.f)(x) - alpha[0] * p[0] - alpha[1] * p[1] - alpha[2] * p[2]) * s
    };
    let second = quad(|x| {
        let p = [(pr.p[0])(x), (pr.p[1])(x), (pr.p[2])(x)];
        g(x) * g(x) * (p[0] + p[1] + p[2])
    });
    let firsts: f64 = (0..3).map(|i| quad(|x| g(x) * (pr.p[i])(x)).powi(2)).sum();
    second - firsts
}

pub fn exact(pr: &Problem) -> Exact {
    let mut a = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    let mut b = [DVec3::ZERO; MAX_TECHNIQUES];
    for j in 0..3 {
        for k in 0..3 {
            a[j][k] = quad(|x| {
                let p = [(pr.p[0])(x), (pr.p[1])(x), (pr.p[2])(x)];
                p[j] * p[k] / (p[0] + p[1] + p[2])
            });
        }
        b[j] = DVec3::splat(quad(|x| {
            let p = [(pr.p[0])(x), (pr.p[1])(x), (pr.p[2])(x)];
            (pr.f)(x) * p[j] / (p[0] + p[1] + p[2])
        }));
    }
    let sol = solve(3, &a, &b);
    let alpha = [sol.alpha[0].x, sol.alpha[1].x, sol.alpha[2].x];
    let var_balance = variance(pr, [0.0; 3]);
    let var_optimal = variance(pr, alpha);
    // Var[G] = Σ_i Var_i[(α·p) S].
    let var_g = {
        let h = |x: f64| {
            let p = [(pr.p[0])(x), (pr.p[1])(x), (pr.p[2])(x)];
            (alpha[0] * p[0] + alpha[1] * p[1] + alpha[2] * p[2]) / (p[0] + p[1] + p[2])
        };
        let second = quad(|x| h(x) * h(x) * ((pr.p[0])(x) + (pr.p[1])(x) + (pr.p[2])(x)));
        let firsts: f64 = (0..3).map(|i| quad(|x| h(x) * (pr.p[i])(x)).powi(2)).sum();
        second - firsts
    };
    let integral = quad(pr.f);
    let var_single = [0, 1, 2].map(|i| quad(|x| (pr.f)(x).powi(2) / (pr.p[i])(x)) - integral * integral);
    Exact { integral, alpha, var_balance, var_optimal, var_g, var_single }
}

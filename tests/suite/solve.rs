//! The α solve on stiff and extreme systems, CPU (f64) and GPU (f32 solve
//! pass): condition numbers 1e0 … 1e12, singular, rank 1, zero, NaN/Inf
//! entries, b outside A's range.

use crate::common;

use common::gpu;
use glam::DVec3;
use omis::mis::optimal::solve;
use omis::mis::{Technique, MAX_TECHNIQUES};
use omis::pixel_layout::{a_index, b_index, PixelLayout};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Estimator, Method, Settings};

type Mat = [[f64; MAX_TECHNIQUES]; MAX_TECHNIQUES];
type Vecs = [DVec3; MAX_TECHNIQUES];

/// A = Q diag(λ) Qᵀ with a fixed rotation Q and λ from 1 down to 1/cond.
fn conditioned(n: usize, cond: f64) -> Mat {
    // Q from Givens rotations by fixed angles.
    let mut q = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    for i in 0..n {
        q[i][i] = 1.0;
    }
    for (k, (i, j)) in [(0, 1), (1, 2), (0, 2), (2, 3), (1, 3), (0, 3)].iter().enumerate() {
        if *j >= n {
            continue;
        }
        let (s, c) = (0.4 + 0.3 * k as f64).sin_cos();
        for r in 0..n {
            let (a, b) = (q[r][*i], q[r][*j]);
            q[r][*i] = c * a - s * b;
            q[r][*j] = s * a + c * b;
        }
    }
    let lambda: Vec<f64> = (0..n).map(|i| cond.powf(-(i as f64) / (n as f64 - 1.0).max(1.0))).collect();
    let mut a = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    for r in 0..n {
        for c in 0..n {
            a[r][c] = (0..n).map(|k| q[r][k] * lambda[k] * q[c][k]).sum();
        }
    }
    a
}

fn times(n: usize, a: &Mat, x: &Vecs) -> Vecs {
    let mut b = [DVec3::ZERO; MAX_TECHNIQUES];
    for r in 0..n {
        for c in 0..n {
            b[r] += x[c] * a[r][c];
        }
    }
    b
}

fn x_true(n: usize) -> Vecs {
    let mut x = [DVec3::ZERO; MAX_TECHNIQUES];
    for (i, v) in x.iter_mut().enumerate().take(n) {
        *v = DVec3::new(1.0 + i as f64, -0.5 * i as f64, 0.25);
    }
    x
}

/// The cases: (name, n, A, b, exact α where it is determined).
fn cases() -> Vec<(String, usize, Mat, Vecs, Option<Vecs>)> {
    let mut v = Vec::new();
    for e in [0, 2, 4, 6, 8, 10, 12] {
        let n = 4;
        let a = conditioned(n, 10f64.powi(e));
        let x = x_true(n);
        v.push((format!("cond 1e{e}"), n, a, times(n, &a, &x), Some(x)));
    }
    // Exactly singular: two identical techniques.
    let mut a = conditioned(3, 10.0);
    for k in 0..3 {
        a[2][k] = a[1][k];
        a[k][2] = a[k][1];
    }
    a[2][2] = a[1][1];
    let x = x_true(3);
    v.push(("singular (duplicate)".into(), 3, a, times(3, &a, &x), None));
    // Rank 1: u uᵀ.
    let u = [1.0, 2.0, 0.5];
    let mut r1 = [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES];
    for i in 0..3 {
        for j in 0..3 {
            r1[i][j] = u[i] * u[j];
        }
    }
    v.push(("rank 1".into(), 3, r1, times(3, &r1, &x), None));
    // b outside the range of the rank-1 matrix.
    let mut b_out = times(3, &r1, &x);
    b_out[0] += DVec3::splat(1.0);
    b_out[1] -= DVec3::splat(0.5);
    v.push(("b outside range".into(), 3, r1, b_out, None));
    v.push(("zero".into(), 3, [[0.0; MAX_TECHNIQUES]; MAX_TECHNIQUES], [DVec3::ZERO; MAX_TECHNIQUES], None));
    let mut nan = conditioned(3, 10.0);
    nan[1][1] = f64::NAN;
    v.push(("NaN entry".into(), 3, nan, times(3, &conditioned(3, 10.0), &x), None));
    let mut inf = conditioned(3, 10.0);
    inf[0][2] = f64::INFINITY;
    inf[2][0] = f64::INFINITY;
    v.push(("Inf entry".into(), 3, inf, times(3, &conditioned(3, 10.0), &x), None));
    v
}

/// The expected behaviour, shared by both solves: accurate where
/// well-conditioned (tolerance `rel(cond)`), else finite and no larger than the
/// exact answer in A's scaled norm (the pseudo-inverse drops directions), and
/// α = 0 (balance) for zero or non-finite systems.
#[allow(clippy::too_many_arguments)]
fn check(name: &str, n: usize, a: &Mat, b: &Vecs, exact: &Option<Vecs>, alpha: &Vecs, rel: f64, cond_ok: f64, cond: f64) {
    assert!((0..n).all(|j| alpha[j].is_finite()), "{name}: non-finite α {alpha:?}");
    let finite_input = (0..n).all(|j| b[j].is_finite() && (0..n).all(|k| a[j][k].is_finite()));
    if name == "zero" || !finite_input {
        assert!((0..n).all(|j| alpha[j] == DVec3::ZERO), "{name}: falls back to α = 0");
        return;
    }
    let scaled_norm = |x: &Vecs| (0..n).map(|j| x[j].length_squared() * a[j][j].abs()).sum::<f64>();
    if let Some(x) = exact {
        if cond <= cond_ok {
            let scale = (0..n).map(|j| x[j].abs().max_element()).fold(0.0, f64::max);
            for j in 0..n {
                assert!((alpha[j] - x[j]).abs().max_element() <= rel * scale, "{name}: α{j} {:?} vs {:?}", alpha[j], x[j]);
            }
        }
        assert!(scaled_norm(alpha) <= scaled_norm(x) * 1.01 + 1e-9, "{name}: bounded by the exact answer");
    }
    // Least squares in the Jacobi-scaled system (D A D)(D⁻¹α) = D b: its
    // residual is never larger than D b itself (α = 0 is a candidate).
    let d: Vec<f64> = (0..n).map(|j| if a[j][j] > 0.0 { 1.0 / a[j][j].sqrt() } else { 0.0 }).collect();
    let r = times(n, a, alpha);
    let res: f64 = (0..n).map(|j| ((r[j] - b[j]) * d[j]).length_squared()).sum();
    let bb: f64 = (0..n).map(|j| (b[j] * d[j]).length_squared()).sum();
    assert!(res <= bb * (1.0 + 1e-6) + 1e-12, "{name}: residual {res} vs |b|² {bb}");
}

#[test]
fn cpu_solve_on_stiff_and_extreme_systems() {
    for (name, n, a, b, exact) in cases() {
        let s = solve(n, &a, &b);
        let cond = name.strip_prefix("cond 1e").map_or(f64::INFINITY, |e| 10f64.powi(e.parse().unwrap()));
        // f64: accurate up to cond 1e4 (the pseudo-inverse threshold is 1e-5).
        check(&name, n, &a, &b, &exact, &s.alpha, 1e-6 * cond.max(1.0), 1e4, cond);
        if cond > 1e5 {
            assert!(s.fallback, "{name}: eigenvalues below 1e-5 λmax are dropped");
        }
    }
}

/// Run the GPU solve pass of `pipelines` on every case of size n; α per case.
/// (case name, A, b, exact α, GPU α, F and cond).
type GpuCase = (String, Mat, Vecs, Option<Vecs>, Vecs, [f32; 4]);

fn gpu_alphas(pipelines: &omis::gpu::Pipelines, n: usize) -> Vec<GpuCase> {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, pipelines, &scene).unwrap();
    let all: Vec<_> = cases().into_iter().filter(|c| c.1 == n).collect();
    let mut s = Settings::new(all.len() as u32, 1, 1, Method::Optimal);
    s.samples = vec![(Technique::LIGHT_POWER, 1); n];
    let p = r.start(&s).unwrap();
    let st = PixelLayout::direct(Estimator::Optimal, n).sums_stride();
    let mut data = vec![0f32; all.len() * st];
    for (px, (_, _, a, b, _)) in all.iter().enumerate() {
        let d = &mut data[px * st..(px + 1) * st];
        d[3] = 1000.0;
        for j in 0..n {
            for k in j..n {
                d[a_index(n, j, k)] = a[j][k] as f32;
            }
            for c in 0..3 {
                d[b_index(n, j) + c] = b[j][c] as f32;
            }
        }
    }
    p.write_sums(&data).unwrap();
    let out = p.solved().unwrap();
    all.into_iter()
        .enumerate()
        .map(|(px, (name, _, a, b, exact))| {
            let o = &out[px * PixelLayout::direct(Estimator::Optimal, n).solved_stride()..];
            let mut alpha = [DVec3::ZERO; MAX_TECHNIQUES];
            for j in 0..n {
                alpha[j] = DVec3::new(o[4 + 3 * j] as f64, o[5 + 3 * j] as f64, o[6 + 3 * j] as f64);
            }
            (name, a, b, exact, alpha, [o[0], o[1], o[2], o[3]])
        })
        .collect()
}

/// Where the adapter has SHADER_F64: the f64 solve pass against the f32 one
/// on the same (f32) sums. Both meet their bounds; f64 is never worse by more
/// than rounding, and its gain is bounded by the f32 inputs (README).
#[test]
fn gpu_f64_solve_against_f32() {
    let g = gpu();
    if !g.ctx.features.contains(wgpu::Features::SHADER_F64) {
        assert!(std::env::var("CI").is_err(), "lavapipe has SHADER_F64: the f64 solve must be tested in CI");
        return;
    }
    let f64_pl = omis::gpu::Pipelines {
        sample: omis::gpu::SamplePass::new(&g.ctx, g.pass.sample.mode).unwrap(),
        solve: omis::gpu::SolvePass::with_precision(&g.ctx, true).unwrap(),
    };
    let n = 4;
    let a32 = gpu_alphas(&g.pass, n);
    let a64 = gpu_alphas(&f64_pl, n);
    for ((name, a, b, exact, al32, _), (_, _, _, _, al64, f64out)) in a32.iter().zip(&a64) {
        let cond = 10f64.powi(name[7..].parse().unwrap());
        check(name, n, a, b, exact, al64, 2e-6 * cond.max(10.0), 1e3, cond);
        assert!(f64out.iter().all(|v| v.is_finite()));
        let x = exact.unwrap();
        let err = |al: &Vecs| (0..n).map(|j| (al[j] - x[j]).abs().max_element()).fold(0.0, f64::max);
        println!("{name}: |α − x| f32 solve {:.2e}, f64 solve {:.2e}", err(al32), err(al64));
        if cond <= 1e4 {
            assert!(err(al64) <= err(al32) * 1.5 + 1e-6, "{name}: f64 {} vs f32 {}", err(al64), err(al32));
        }
    }
}

/// The GPU solve pass on the same systems (written into the sums buffer).
#[test]
fn gpu_solve_on_stiff_and_extreme_systems() {
    for n in [3usize, 4] {
        for (name, a, b, exact, alpha, f) in gpu_alphas(&gpu().pass, n) {
            assert!(f[..3].iter().all(|v| v.is_finite()), "{name}: F finite");
            let cond = name.strip_prefix("cond 1e").map_or(f64::INFINITY, |e| 10f64.powi(e.parse().unwrap()));
            // f32: accurate to ~1e-6·cond up to cond 1e3.
            check(&name, n, &a, &b, &exact, &alpha, 2e-6 * cond.max(10.0), 1e3, cond);
        }
    }
}

/// The pipelines specialised to N (loops unrolled, matrices in registers) and
/// the general one (N from the parameters) run the same algorithm: same α.
#[test]
fn gpu_specialised_solve_equals_general() {
    let g = gpu();
    let general = omis::gpu::Pipelines {
        sample: omis::gpu::SamplePass::new(&g.ctx, g.pass.sample.mode).unwrap(),
        solve: omis::gpu::SolvePass::with_options(&g.ctx, false, false).unwrap(),
    };
    for n in [3usize, 4] {
        for ((name, _, _, _, sa, sf), (_, _, _, _, ga, gf)) in gpu_alphas(&g.pass, n).iter().zip(&gpu_alphas(&general, n)) {
            let scale = (0..n).map(|j| ga[j].abs().max_element()).fold(1e-30, f64::max);
            for j in 0..n {
                assert!((sa[j] - ga[j]).abs().max_element() <= 1e-4 * scale, "{name}: α{j} specialised {:?} vs general {:?}", sa[j], ga[j]);
            }
            assert_eq!(sf[3].is_finite(), gf[3].is_finite(), "{name}: condition estimates agree on finiteness");
        }
    }
}

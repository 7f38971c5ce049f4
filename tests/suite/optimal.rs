//! Optimal MIS on the GPU against the CPU f64 reference: the accumulated sums,
//! the α solve, unbiasedness of the control variate (Σ W_k / M → 1),
//! consistency with balance, noise against balance, both atomic paths.

use crate::common;

use common::{block_means, block_vars, gpu};
use glam::DVec3;
use omis::gpu::{AtomicMode, Pipelines};
use omis::mis::optimal::OptimalSums;
use omis::mis::MAX_TECHNIQUES;
use omis::pixel_layout::{optimal_sums, PixelLayout};
use omis::reference;
use omis::render::Renderer;
use omis::scene::{load_gltf_slice, Scene};
use omis::settings::{Estimator, Method, Settings};

fn glossy() -> Scene {
    load_gltf_slice(omis::scene::bundled::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy").unwrap()
}

/// The Cornell box seen with a 100° field of view: many camera rays miss.
fn wide_cornell() -> Scene {
    let mut s = Scene::cornell();
    s.camera.yfov = 100f32.to_radians();
    s
}

/// One pixel's sums of `n` techniques taken once each per camera sample.
fn unpack(sums: &[f32], pixel: usize, n: usize) -> OptimalSums {
    let st = PixelLayout::direct(Estimator::Optimal, n).sums_stride();
    let p: Vec<f64> = sums[pixel * st..(pixel + 1) * st].iter().map(|&v| v as f64).collect();
    optimal_sums(&p, &vec![1.0; n])
}

fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

/// Same seed: the GPU's per-pixel A, b, ΣW, ΣfS equal the CPU's f64 sums of
/// the same samples (f32 rounding; a few pixels may differ where f32 and f64
/// take a different branch at a triangle edge), with both atomic paths and
/// with the plain adds of owned pixels (`Variant::owned_pixels`).
#[test]
fn gpu_sums_match_cpu_sums_with_float_and_cas_atomics() {
    let g = gpu();
    let cas = Pipelines::with_mode(&g.ctx, AtomicMode::CompareExchange).unwrap();
    let mut modes = vec![(&cas, "cas")];
    if g.pass.sample.mode == AtomicMode::Float {
        modes.push((&g.pass, "float"));
    } else {
        assert!(std::env::var("CI").is_err(), "lavapipe has float atomics: the float path must be tested in CI");
    }
    let scene = wide_cornell();
    for ((pl, name), owned) in modes.into_iter().flat_map(|m| [(m, false), (m, true)]) {
        let r = Renderer::new(&g.ctx, pl, &scene).unwrap();
        let s = Settings { seed: 4, ..Settings::new(16, 16, 16, Method::Optimal) };
        let mut p = r.start_with_variant(&s, omis::gpu::Variant { owned_pixels: owned, ..r.variant(&s) }).unwrap();
        p.step(s.spp).unwrap();
        let sums = p.sums().unwrap();
        let set = s.technique_set().unwrap();
        let cpu_integrator = reference::Integrator::new(&scene);
        let n = set.len();
        let mut bad = 0;
        for px in 0..256usize {
            let cpu = cpu_integrator.pixel(&s, &set, (px % 16) as u32, (px / 16) as u32).sums;
            let gs = unpack(&sums, px, n);
            assert_eq!(gs.count, 16.0);
            let mut ok = close(gs.sum_fs.x, cpu.sum_fs.x, 1e-3, 1e-6);
            for j in 0..n {
                ok &= close(gs.sum_w[j], cpu.sum_w[j], 1e-4, 1e-6) && close(gs.b[j].y, cpu.b[j].y, 1e-3, 1e-6);
                for k in 0..n {
                    ok &= close(gs.a[j][k], cpu.a[j][k], 1e-4, 1e-7);
                }
            }
            bad += !ok as usize;
        }
        assert!(bad <= 5, "{name}, owned pixels {owned}: {bad} of 256 pixels differ from the CPU sums");
    }
}

/// On the GPU's own sums, the GPU solve agrees with the f64 solve: α within
/// 1e-3 (relative to the pixel's largest |α|) where A is well conditioned,
/// finite everywhere, and F is Eq. 16 of that α.
#[test]
fn gpu_alpha_and_f_match_the_f64_solve_of_the_same_sums() {
    let g = gpu();
    for scene in [Scene::cornell(), glossy()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let s = Settings { seed: 9, ..Settings::new(24, 24, 32, Method::Optimal) };
        let mut p = r.start(&s).unwrap();
        p.step(s.spp).unwrap();
        let sums = p.sums().unwrap();
        let solved = p.solved().unwrap();
        // Raw buffers, before the readback's NaN guard: no NaN/Inf anywhere.
        assert!(sums.iter().all(|v| v.is_finite()), "{}: non-finite sums", scene.name);
        let n = 2;
        let st = PixelLayout::direct(Estimator::Optimal, n).solved_stride();
        let mut checked = 0;
        for px in 0..(24 * 24) {
            let o = unpack(&sums, px, n);
            let cpu = o.solve();
            let out = &solved[px * st..(px + 1) * st];
            assert!(out.iter().all(|v| v.is_finite() || *v == 3.0e38), "pixel {px}: {out:?}");
            let ga: Vec<f64> = (0..3 * n).map(|i| out[4 + i] as f64).collect();
            if cpu.cond < 1e3 {
                let scale = (0..n).map(|j| cpu.alpha[j].abs().max_element()).fold(1e-12, f64::max);
                for j in 0..n {
                    for c in 0..3 {
                        assert!(
                            (ga[3 * j + c] - cpu.alpha[j][c]).abs() <= 1e-3 * scale,
                            "{} pixel {px} α{j}: GPU {} vs f64 {}",
                            scene.name,
                            ga[3 * j + c],
                            cpu.alpha[j][c]
                        );
                    }
                }
                checked += 1;
            }
            let mut alpha = [DVec3::ZERO; MAX_TECHNIQUES];
            for j in 0..n {
                alpha[j] = DVec3::new(ga[3 * j], ga[3 * j + 1], ga[3 * j + 2]);
            }
            let le = DVec3::new(sums[px * PixelLayout::direct(Estimator::Optimal, n).sums_stride()] as f64, 0.0, 0.0) / o.count;
            let f = le.x + o.estimate(&alpha).x;
            assert!(close(out[0] as f64, f, 1e-3, 1e-5), "pixel {px}: F {} vs Eq. 16 {f}", out[0]);
        }
        assert!(checked > 100, "{}: {checked} well-conditioned pixels", scene.name);
    }
}

/// Σ W_k / M estimates ∫ p_k = 1 for every technique — with camera rays that
/// miss, a one-sided light and occluders — per pixel and on average.
#[test]
fn sum_w_estimates_one_for_every_technique() {
    let g = gpu();
    for scene in [wide_cornell(), glossy()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let s = Settings { seed: 21, ..Settings::new(16, 16, 256, Method::Optimal) };
        let mut p = r.start(&s).unwrap();
        p.step(s.spp).unwrap();
        let sums = p.sums().unwrap();
        for k in 0..2 {
            let mut mean = 0.0;
            for px in 0..256 {
                let o = unpack(&sums, px, 2);
                let v = o.sum_w[k] / o.count;
                // Per camera sample Σ W_k ∈ [0, Σn / n_k] = [0, 2]: σ ≤ 1/√256.
                assert!((v - 1.0).abs() < 5.0 / 16.0, "{} pixel {px} technique {k}: ΣW/M = {v}", scene.name);
                mean += v / 256.0;
            }
            assert!((mean - 1.0).abs() < 0.02, "{} technique {k}: mean ΣW/M = {mean}", scene.name);
        }
    }
}

/// optimal and optimal-progressive converge to balance (per 4×4 block, 4.5σ).
#[test]
fn optimal_and_progressive_match_balance_at_high_spp() {
    let g = gpu();
    for scene in [Scene::cornell(), glossy()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let base = Settings::new(16, 16, 512, Method::Balance);
        let cpu = reference::render(&scene, &Settings { seed: 77, ..base.clone() }).unwrap();
        let var: Vec<[f64; 3]> = cpu.var_of_mean.iter().map(|v| v.to_array()).collect();
        let cv = block_vars(&var, 16, 16, 4);
        let (bal, _) = r.render(&Settings { seed: 1, ..base.clone() }, &mut |_, _| {}).unwrap();
        let bm = block_means(&bal.pixels.iter().map(|p| p.map(|c| c as f64)).collect::<Vec<_>>(), 16, 16, 4);
        for (m, k) in [(Method::Optimal, 1), (Method::OptimalProgressive, 1), (Method::OptimalProgressive, 8)] {
            let (img, _) = r.render(&Settings { seed: 2, method: m, update_step: k, ..base.clone() }, &mut |_, _| {}).unwrap();
            assert!(img.pixels.iter().flatten().all(|v| v.is_finite()));
            let om = block_means(&img.pixels.iter().map(|p| p.map(|c| c as f64)).collect::<Vec<_>>(), 16, 16, 4);
            for b in 0..om.len() {
                let sigma = (2.0 * cv[b]).sqrt();
                assert!(
                    (om[b] - bm[b]).abs() <= 4.5 * sigma + 2e-3 * bm[b].abs() + 1e-4,
                    "{} {} K={k} block {b}: {} vs balance {} (σ {sigma})",
                    scene.name,
                    m.name(),
                    om[b],
                    bm[b]
                );
            }
        }
    }
}

/// At equal samples, optimal's MSE against a high-spp reference is at most
/// balance's on the glossy Cornell box (images clamped to 1, mean over seeds).
#[test]
fn optimal_is_less_noisy_than_balance_on_the_glossy_box() {
    let g = gpu();
    let scene = glossy();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let reference = reference::render(&scene, &Settings { seed: 1000, ..Settings::new(24, 24, 2048, Method::Power) }).unwrap();
    let mse = |m: Method, seed: u32| {
        let (img, _) = r.render(&Settings { seed, ..Settings::new(24, 24, 32, m) }, &mut |_, _| {}).unwrap();
        let mut e = 0.0;
        for (p, q) in img.pixels.iter().zip(&reference.mean) {
            for c in 0..3 {
                let d = (p[c] as f64).min(1.0) - q[c].min(1.0);
                e += d * d;
            }
        }
        e / (img.pixels.len() * 3) as f64
    };
    let (mut mo, mut mb) = (0.0, 0.0);
    for seed in 0..4 {
        mo += mse(Method::Optimal, 10 + seed);
        mb += mse(Method::Balance, 10 + seed);
    }
    assert!(mo <= mb, "MSE optimal {mo} vs balance {mb}");
}

//! Adaptive allocation on paths (issue 47, Deliver 3): vertex 1 and the
//! deeper vertices choose their own counts per tile, the continuation is
//! drawn by BSDF sampling whatever they choose; unbiased against fixed
//! renders, exact in the white furnace, the same choices as the CPU
//! reference.

use super::allocation::{adaptive, stats, total};
use omis::generate::furnace::radiance;
use omis::mis::allocation::menu;
use omis::reference::allocation::AllocationPlan;
use omis::reference::Integrator;
use omis::render::{ray_costs, Renderer};
use omis::scene::Scene;
use omis::settings::{Method, PathDepth, Settings};

fn depth(max_depth: i32) -> PathDepth {
    PathDepth { max_depth, ..PathDepth::default() }
}

/// On the Cornell box at D = 5 (Russian roulette from vertex 5: none here;
/// D = 7 with it), adaptive renders agree with fixed ones within noise
/// (the image's total over 8 seeds each), with the balance heuristic and
/// both optimal estimators; tiles drop a technique at vertex 1 or deeper
/// (else nothing was tested) and the deeper vertices' choices are their
/// own (some tile differs between the two); no pixel is non-finite.
#[test]
fn gpu_adaptive_paths_agree_with_fixed_ones() {
    let g = super::common::gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for (method, d) in [(Method::Balance, 5), (Method::Optimal, 5), (Method::Optimal, 7), (Method::OptimalProgressive, 5)] {
        let base = Settings { path: depth(d), update_step: 4, ..Settings::new(16, 16, 48, method) };
        let (mut a, mut f, mut dropped, mut own) = (Vec::new(), Vec::new(), 0, 0);
        for seed in 0..8 {
            let s = Settings { seed, allocation: adaptive(4, 8), ..base.clone() };
            let mut job = r.start(&s).unwrap();
            job.warm_up().unwrap();
            job.finish(&mut |_, _| {}).unwrap();
            let img = job.image().unwrap();
            assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "{method:?}: a non-finite pixel");
            let choices = job.allocation_choices();
            assert!(choices.len() == 16 && choices.iter().all(|c| c.deeper.len() == 2), "{choices:?}");
            dropped += choices.iter().filter(|c| c.counts.contains(&0) || c.deeper.contains(&0)).count();
            own += choices.iter().filter(|c| c.counts != c.deeper).count();
            a.push(total(&img));
            f.push(total(&r.render(&Settings { seed: 100 + seed, ..base.clone() }, &mut |_, _| {}).unwrap().0));
        }
        let ((ma, sa), (mf, sf)) = (stats(&a), stats(&f));
        let sd = (sa * sa + sf * sf).sqrt();
        assert!((ma - mf).abs() < 4.0 * sd, "{method:?} D = {d}: adaptive {ma} vs fixed {mf} (σ {sd})");
        assert!(dropped > 0 && own > 0, "{method:?} D = {d}: {dropped} tiles dropped a technique, {own} chose apart");
    }
}

/// The white furnace at D = 4 with a system per vertex (`--optimal-vertices
/// 4`; a shared system's vertices have different β, so one α cannot make
/// each exact) stays exact per pixel with the optimal estimator whatever
/// each vertex's tile chooses (f is BSDF sampling's density times ρ Le β at
/// every vertex), and the balance heuristic's mean is the furnace's within
/// noise.
#[test]
fn gpu_furnace_paths_stay_exact_with_adaptive_allocation() {
    let g = super::common::gpu();
    let scene = super::path::furnace(0.5, 0.5);
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let want = radiance(0.5, 0.5, 4);
    for method in [Method::Optimal, Method::Balance] {
        let s = Settings { seed: 3, path: PathDepth { vertices: 4, ..depth(4) }, allocation: adaptive(4, 4), ..Settings::new(16, 16, 32, method) };
        let mut job = r.start(&s).unwrap();
        job.warm_up().unwrap();
        job.finish(&mut |_, _| {}).unwrap();
        let img = job.image().unwrap();
        let v: Vec<f64> = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).collect();
        let (mean, sigma) = stats(&v);
        if method == Method::Optimal {
            let worst = v.iter().map(|x| (x - want).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-3 * want, "optimal: a pixel off the furnace's {want} by {worst}");
        }
        assert!((mean - want).abs() < 5.0 * sigma + 1e-4 * want, "{method:?}: mean {mean} vs {want} (σ {sigma})");
    }
}

/// The wall scene at D = 3: the GPU's tiles choose for both vertex systems
/// what the CPU reference's choose from the same pilot (same random
/// numbers, f32 against f64 sums: all but at most two of the 32 choices),
/// and the images agree within noise.
#[test]
fn gpu_path_tiles_choose_as_the_cpu_reference_does() {
    let g = super::common::gpu();
    let scene = omis::generate::wall::scene();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    use omis::mis::{Selection, Technique};
    let samples = vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::Light(Selection::Power), 1)];
    let s = Settings { samples, seed: 1, path: depth(3), allocation: adaptive(4, 8), ..Settings::new(16, 16, 48, Method::Optimal) };
    let mut job = r.start(&s).unwrap();
    job.warm_up().unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let img = job.image().unwrap();
    let (camera_cost, technique_costs) = ray_costs(3);
    let plan = AllocationPlan { tile: 4, pilot_spp: 8, menu: menu(3), camera_cost, technique_costs, min_gain: 0.0 };
    let cpu = Integrator::new(&scene).render_allocated(&s, &plan).unwrap();
    let gpu: Vec<(Vec<u32>, Vec<u32>)> = job.allocation_choices().iter().map(|c| (c.counts.clone(), c.deeper.clone())).collect();
    let cpu_choices: Vec<(Vec<u32>, Vec<u32>)> = cpu.tile_counts.iter().cloned().zip(cpu.tile_deeper.iter().cloned()).collect();
    let differ: usize = gpu.iter().zip(&cpu_choices).map(|(a, b)| (a.0 != b.0) as usize + (a.1 != b.1) as usize).sum();
    assert!(differ <= 2, "GPU {gpu:?}\nCPU {cpu_choices:?}");
    let cpu_total: f64 = cpu.image.mean.iter().map(|p| p.x + p.y + p.z).sum();
    let sd = cpu.image.var_of_mean.iter().map(|v| v.x + v.y + v.z).sum::<f64>().sqrt();
    assert!((total(&img) - cpu_total).abs() < 6.0 * sd + 1e-3 * cpu_total, "GPU {} vs CPU {cpu_total} (σ {sd})", total(&img));
}

/// `--aov` on an adaptive path render: every system's estimate and α
/// (`direct.v1`, `direct.v2`, `alpha.v2.<tech>`) beside the allocation's
/// maps (vertex 1's and the deeper vertices'), finite, and the same from
/// the accumulator file's f64 solve (`merge --aov`: each system's Σ f S,
/// Σ W̃ and M_k as summed).
#[test]
fn adaptive_paths_write_their_aov_layers() {
    use super::common::{omis, tmp};
    let (out, png, acc, merged) = (tmp("ap-aov.exr"), tmp("ap-aov.png"), tmp("ap-aov.omisacc"), tmp("ap-aov-merged.exr"));
    let (o, p, a, m) = (out.to_str().unwrap(), png.to_str().unwrap(), acc.to_str().unwrap(), merged.to_str().unwrap());
    let args = ["render", "--width", "16", "--height", "16", "--spp", "16", "--max-depth", "4", "--allocation", "adaptive", "--pilot-spp", "4"];
    let (code, _, stderr) = omis(&[&args[..], &["--aov", "--accumulators", a, "--out", o, "--png", p]].concat());
    assert_eq!(code, 0, "{stderr}");
    let layers = omis::output::read_exr_channels(&out).unwrap();
    let layer = |l: &omis::output::Channels, name: &str| l.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no {name}")).1.clone();
    for name in ["direct.v1.R", "direct.v2.G", "alpha.v2.light-power.R", "alloc.bsdf.Y", "alloc.deep.light-power.Y", "cond.Y"] {
        assert!(layer(&layers, name).iter().all(|v| v.is_finite()), "{name}");
    }
    let (code, _, stderr) = omis(&["merge", a, "--aov", "--out", m, "--png", p]);
    assert_eq!(code, 0, "{stderr}");
    let host = omis::output::read_exr_channels(&merged).unwrap();
    for name in ["direct.v1.R", "direct.v2.R"] {
        let (g, h) = (layer(&layers, name), layer(&host, name));
        let peak = h.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let close = g.iter().zip(&h).filter(|(g, h)| (*g - *h).abs() <= 1e-2 * peak).count();
        assert!(peak > 0.0 && close >= 9 * g.len() / 10, "{name}: GPU and host agree in {close} of {} pixels", g.len());
    }
}

/// Glass (issue 48) with adaptive allocation: the furnace with a lossless
/// glass cube in front of the camera, unbounded paths (Russian roulette
/// from vertex 5). Where vertex 1 is the interface no technique is drawn
/// (its system gets the camera-miss group with the tile's counts) and the
/// deeper vertices behind and inside the glass choose theirs. The GPU's
/// and the CPU reference's images are the furnace's Le / (1 − ρ) within
/// noise (optimal), no pixel non-finite, and the GPU's tiles choose what
/// the CPU's choose from the same pilot (all but two of the 32 choices:
/// f32 against f64 sums; here BSDF sampling alone, exact in a furnace, at
/// both systems).
#[test]
fn gpu_adaptive_glass_furnace_is_exact_and_chooses_as_the_cpu() {
    let g = super::common::gpu();
    let scene = omis::scene::load_gltf_slice(omis::generate::furnace::furnace_with_glass(0.5, 0.5, Some((false, 0.0))).as_bytes(), "glass furnace").unwrap();
    assert!(scene.materials.iter().any(|m| m.transmits()));
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let want = radiance(0.5, 0.5, -1);
    let n = omis::settings::Settings::new(16, 16, 32, Method::Optimal).technique_set().unwrap().len();
    let (camera_cost, technique_costs) = ray_costs(n);
    let plan = AllocationPlan { tile: 4, pilot_spp: 4, menu: menu(n), camera_cost, technique_costs, min_gain: 0.0 };
    let method = Method::Optimal;
    let s = Settings { seed: 2, path: depth(-1), allocation: adaptive(4, 4), ..Settings::new(16, 16, 32, method) };
    let mut job = r.start(&s).unwrap();
    job.warm_up().unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let img = job.image().unwrap();
    assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "{method:?}: a non-finite pixel");
    let v: Vec<f64> = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).collect();
    let (mean, sigma) = stats(&v);
    assert!((mean - want).abs() < 5.0 * sigma + 2e-3 * want, "GPU {method:?}: mean {mean} vs {want} (σ {sigma})");
    let cpu = Integrator::new(&scene).render_allocated(&s, &plan).unwrap();
    let c: Vec<f64> = cpu.image.mean.iter().map(|p| (p.x + p.y + p.z) / 3.0).collect();
    let (cmean, csigma) = stats(&c);
    assert!((cmean - want).abs() < 5.0 * csigma + 2e-3 * want, "CPU {method:?}: mean {cmean} vs {want} (σ {csigma})");
    let gpu: Vec<(Vec<u32>, Vec<u32>)> = job.allocation_choices().iter().map(|c| (c.counts.clone(), c.deeper.clone())).collect();
    let cpu_choices: Vec<(Vec<u32>, Vec<u32>)> = cpu.tile_counts.iter().cloned().zip(cpu.tile_deeper.iter().cloned()).collect();
    let differ: usize = gpu.iter().zip(&cpu_choices).map(|(a, b)| (a.0 != b.0) as usize + (a.1 != b.1) as usize).sum();
    assert!(gpu.len() == 16 && differ <= 2, "{method:?}: GPU {gpu:?}\nCPU {cpu_choices:?}");
}

/// The glass box (a smooth sphere, a rough absorbing block) at D = 5 on the
/// CPU reference: adaptive renders agree with fixed ones within noise (the
/// image's total over 8 seeds each, optimal), and tiles do drop a technique
/// at vertex 1 or deeper (else nothing was tested).
#[test]
fn cpu_adaptive_glass_box_agrees_with_fixed() {
    let scene = super::glass::glass_box();
    let base = Settings { path: depth(5), ..Settings::new(32, 32, 64, Method::Optimal) };
    let n = base.technique_set().unwrap().len();
    let (camera_cost, technique_costs) = ray_costs(n);
    let plan = AllocationPlan { tile: 4, pilot_spp: 4, menu: menu(n), camera_cost, technique_costs, min_gain: 0.0 };
    let cpu = Integrator::new(&scene);
    let (mut a, mut f, mut dropped) = (Vec::new(), Vec::new(), 0);
    let sum = |m: &[glam::DVec3]| m.iter().map(|p| p.x + p.y + p.z).sum::<f64>();
    for seed in 0..8 {
        let img = cpu.render_allocated(&Settings { seed, allocation: adaptive(4, 4), ..base.clone() }, &plan).unwrap();
        dropped += img.tile_counts.iter().chain(&img.tile_deeper).filter(|c| c.contains(&0)).count();
        a.push(sum(&img.image.mean));
        f.push(sum(&omis::reference::render(&scene, &Settings { seed: 100 + seed, ..base.clone() }).unwrap().mean));
    }
    let ((ma, sa), (mf, sf)) = (stats(&a), stats(&f));
    let sd = (sa * sa + sf * sf).sqrt();
    assert!((ma - mf).abs() < 4.0 * sd, "adaptive {ma} vs fixed {mf} (σ {sd})");
    assert!(dropped > 0, "no tile dropped a technique");
}

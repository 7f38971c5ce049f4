//! `omis bench`: Msamples/s and Mrays/s per method at a fixed size and spp.
//!
//! A sample is one camera ray with its technique samples. Rays per sample
//! are counted by the CPU reference on a 32×32 image of the same scene with
//! the same random numbers (camera rays: one per sample; BSDF and shadow rays
//! per technique sample: failed samples trace nothing; the GPU also traces
//! the shadow rays of back-facing emitter points, so these are lower bounds).

use super::common::{load_scene, AllocationArgs, EnvArgs, GpuOptions, PathArgs};
use crate::gpu::{GpuContext, Pipelines};
use crate::mis::Technique;
use crate::render::Renderer;
use crate::scene::{load_gltf_slice, Scene};
use crate::settings::{Method, Settings};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

pub struct BenchRow {
    pub scene: String,
    pub triangles: usize,
    pub method: String,
    pub msamples_per_s: f64,
    pub mrays_per_s: f64,
    /// Mrays/s by kind: camera, shadow (light samples), BSDF.
    pub camera_mrays: f64,
    pub shadow_mrays: f64,
    pub bsdf_mrays: f64,
    pub seconds: f64,
    /// The light selection's training (set-up, not in `seconds`).
    pub training_seconds: f64,
    /// One solve pass (optimal estimators), milliseconds.
    pub solve_ms: Option<f64>,
    /// GPU timestamps: one sample dispatch of 1 spp and one solve pass, ms.
    pub gpu_ms: Option<(f64, f64)>,
}

/// Rays per technique sample, (BSDF, shadow), from the CPU reference with the
/// scene's default technique set (power heuristic, 32×32, 4 spp), per camera
/// sample (a path's vertices all count).
pub fn rays_per_technique_sample(scene: &Scene, path: crate::settings::PathDepth) -> Result<(f64, f64)> {
    let samples = crate::settings::default_samples(scene.emitters.len());
    let s = Settings { seed: 1, samples: samples.clone(), path, ..Settings::new(32, 32, 4, Method::Power) };
    // Train before counting: only the render's rays count.
    let cpu = crate::reference::Integrator::new(scene);
    let (c0, s0) = crate::bvh::ray_counters();
    cpu.render(&s)?;
    let (c1, s1) = crate::bvh::ray_counters();
    let camera = (32 * 32 * 4) as f64;
    let n_bsdf: u32 = samples.iter().filter(|t| t.0 == Technique::Bsdf).map(|t| t.1).sum();
    let n_light: u32 = samples.iter().filter(|t| t.0 != Technique::Bsdf).map(|t| t.1).sum();
    let bsdf = ((c1 - c0) as f64 - camera).max(0.0) / (camera * n_bsdf.max(1) as f64);
    let shadow = (s1 - s0) as f64 / (camera * n_light.max(1) as f64);
    Ok((bsdf, shadow))
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Extra glTF scenes to measure besides the embedded Cornell boxes.
    pub scenes: Vec<PathBuf>,
    /// Image side in pixels (default 128; 256 with --full).
    #[arg(long)]
    pub size: Option<u32>,
    /// Camera samples per pixel (default 32; 64 with --full).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Alternating balance/optimal render pairs per scene for the optimal-MIS
    /// overhead (GPU timestamps; the median pair is reported; default 3, 5
    /// with --full).
    #[arg(long)]
    pub pairs: Option<u32>,
    /// The long version: 256², 64 spp, 5 pairs, and the specialised kernels
    /// against the general one (whose first build takes 30–40 s per scene
    /// on lavapipe). Without it a bench takes about a minute on lavapipe.
    #[arg(long)]
    pub full: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The environment of the scenes given here (not the embedded ones).
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub path: PathArgs,
    #[command(flatten)]
    pub allocation: AllocationArgs,
}

/// The sizes a bench runs at: (size, spp, pairs).
fn sizes(a: &BenchArgs) -> (u32, u32, u32) {
    let (size, spp, pairs) = if a.full { (256, 64, 5) } else { (128, 32, 3) };
    (a.size.unwrap_or(size), a.spp.unwrap_or(spp), a.pairs.unwrap_or(pairs))
}

pub fn run(g: &GpuOptions, a: &BenchArgs) -> Result<()> {
    let (size, spp, n_pairs) = sizes(a);
    let a = &BenchArgs { size: Some(size), spp: Some(spp), pairs: Some(n_pairs), ..a.clone() };
    let path = a.path.depth()?;
    // The size and spp checked as a render checks them, before any work.
    Settings { path, ..Settings::new(size, size, spp, Method::Power) }.validate().map_err(|e| anyhow::anyhow!("--size/--spp: {e}"))?;
    let mut gpu = GpuContext::new(&g.choice())?;
    g.apply(&mut gpu)?;
    g.self_test(&gpu)?;
    let pass = Pipelines::new(&gpu)?;
    let mut scenes: Vec<Scene> =
        vec![Scene::cornell(), load_gltf_slice(crate::scene::bundled::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy")?, Scene::many_lights()];
    for p in &a.scenes {
        scenes.push(load_scene(Some(p), &a.env)?);
    }
    let methods =
        [Method::Single(Technique::Bsdf), Method::Single(Technique::LIGHT_POWER), Method::Balance, Method::Power, Method::Optimal, Method::OptimalProgressive];
    // One renderer (scene buffers) per scene, shared by every measurement.
    let renderers = scenes.iter().map(|s| Renderer::new(&gpu, &pass, s)).collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    for (scene, r) in scenes.iter().zip(&renderers) {
        let (bsdf_rate, shadow_rate) = rays_per_technique_sample(scene, path)?;
        for m in methods {
            let mut s = Settings { seed: 1, path, ..Settings::new(size, size, spp, m) };
            // --allocation for the methods it can run (two or more techniques, not progressive).
            let adaptive = a.allocation.allocation()?;
            if adaptive.is_adaptive() && s.technique_set()?.len() >= 2 && m != Method::OptimalProgressive {
                s.allocation = adaptive;
            }
            // Warm-up: pipeline JIT and caches.
            r.render(&Settings { spp: 1, ..s.clone() }, &mut |_, _| {})?;
            let mut p = r.start(&s)?;
            let t0 = std::time::Instant::now();
            p.finish(&mut |_, _| {})?;
            p.image()?;
            // Sampling only (as render's seconds=); the training apart.
            let secs = t0.elapsed().as_secs_f64();
            let training = r.training_seconds(&s);
            let solve_ms = if m.estimator().solves() { Some(p.time_solve()? * 1e3) } else { None };
            let gpu_ms = p.timed_passes(1)?;
            let samples = size as f64 * size as f64 * spp as f64;
            let set = s.technique_set()?;
            let n_bsdf: u32 = set.techniques.iter().filter(|t| t.0 == Technique::Bsdf).map(|t| t.1).sum();
            let n_light = set.total_samples() - n_bsdf;
            let ms = samples / secs / 1e6;
            let (cam, shadow, bsdf) = (ms, ms * shadow_rate * n_light as f64, ms * bsdf_rate * n_bsdf as f64);
            rows.push(BenchRow {
                scene: scene.name.clone(),
                triangles: scene.triangles.len(),
                method: if s.allocation.is_adaptive() { format!("{}@adaptive", m.name()) } else { m.name() },
                msamples_per_s: ms,
                mrays_per_s: cam + shadow + bsdf,
                camera_mrays: cam,
                shadow_mrays: shadow,
                bsdf_mrays: bsdf,
                seconds: secs,
                training_seconds: training,
                solve_ms,
                gpu_ms,
            });
        }
    }
    // Specialised vs general kernel (same samples) on every scene (--full).
    let mut spec = Vec::new();
    for (scene, r) in scenes.iter().zip(&renderers).filter(|_| a.full) {
        for m in [Method::Power, Method::Optimal] {
            let s = Settings { seed: 1, samples: crate::settings::default_samples(scene.emitters.len()), path, ..Settings::new(size, size, spp, m) };
            let mut t = [0.0; 2];
            for (k, v) in [r.variant(&s), crate::gpu::Variant::GENERAL].into_iter().enumerate() {
                let mut warm = r.start_with_variant(&Settings { spp: 1, ..s.clone() }, v)?;
                warm.step(1)?;
                let mut p = r.start_with_variant(&s, v)?;
                let t0 = std::time::Instant::now();
                p.finish(&mut |_, _| {})?;
                t[k] = t0.elapsed().as_secs_f64();
            }
            let samples = size as f64 * size as f64 * spp as f64;
            spec.push((scene.name.clone(), m.name(), samples / t[0] / 1e6, samples / t[1] / 1e6));
        }
    }
    // Optimal-MIS overhead against balance (issue goal ≤ 5 %): alternating
    // pairs on the same samples, sample passes timed by GPU timestamps (wall
    // time without them), plus the direct estimator's one solve per image.
    let mut overhead = Vec::new();
    for (scene, r) in scenes.iter().zip(&renderers) {
        let mut pairs = Vec::new();
        for k in 0..n_pairs.max(1) {
            let mut t = [0.0; 2];
            let mut solve = 0.0;
            for (i, m) in [Method::Balance, Method::Optimal].into_iter().enumerate() {
                let s = Settings { seed: 1 + k, path, ..Settings::new(size, size, spp, m) };
                if k == 0 {
                    // Warm-up: pipeline JIT and caches.
                    r.render(&Settings { spp: 1, ..s.clone() }, &mut |_, _| {})?;
                }
                let mut p = r.start(&s)?;
                let timed = p.enable_gpu_timing();
                let t0 = std::time::Instant::now();
                p.finish(&mut |_, _| {})?;
                t[i] = if timed { p.pass_seconds } else { t0.elapsed().as_secs_f64() };
                if m == Method::Optimal {
                    solve = p.solve_seconds()?;
                }
            }
            pairs.push((t[0], t[1], solve));
        }
        overhead.push(Overhead::from_pairs(&scene.name, &pairs));
    }
    let adapter = format!("{} ({:?})", gpu.info.name, gpu.info.backend);
    let driver = gpu.driver();
    let workgroup = pass.sample.workgroup;
    if a.json {
        let v: Vec<_> = rows
            .iter()
            .map(|r| serde_json::json!({"scene": r.scene, "triangles": r.triangles, "method": r.method, "msamples_per_s": r.msamples_per_s, "mrays_per_s": r.mrays_per_s, "camera_mrays_per_s": r.camera_mrays, "shadow_mrays_per_s": r.shadow_mrays, "bsdf_mrays_per_s": r.bsdf_mrays, "seconds": r.seconds, "training_seconds": r.training_seconds, "solve_ms": r.solve_ms, "gpu_sample_ms_1spp": r.gpu_ms.map(|g| g.0), "gpu_solve_ms": r.gpu_ms.map(|g| g.1)}))
            .collect();
        let sv: Vec<_> = spec
            .iter()
            .map(|(sc, m, s, g)| serde_json::json!({"scene": sc, "method": m, "specialised_msamples_per_s": s, "general_msamples_per_s": g}))
            .collect();
        let sc: Vec<_> = scenes.iter().map(|s| serde_json::json!({"name": s.name, "triangles": s.triangles.len(), "bvh_nodes": s.bvh.nodes.len(), "bvh_depth": s.bvh.depth, "sah_cost": s.bvh.sah_cost()})).collect();
        let ov: Vec<_> = overhead.iter().map(|o| serde_json::json!({"scene": o.scene, "pairs": o.pairs, "balance_sample_s": o.balance_s, "optimal_sample_s": o.optimal_s, "solve_ms": o.solve_s * 1e3, "overhead_percent_median": o.median, "overhead_percent_min": o.min, "overhead_percent_max": o.max})).collect();
        outln!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"adapter": adapter, "driver": driver, "workgroup": [workgroup.x, workgroup.y], "size": size, "spp": spp, "full": a.full, "max_depth": path.max_depth, "rr_depth": path.rr_depth, "optimal_vertices": path.vertices, "scenes": sc, "results": v, "specialisation": sv, "optimal_overhead": ov})
            )?
        );
    } else {
        outln!("adapter: {adapter}; driver: {driver}; sample-pass workgroup {workgroup}; {}x{} at {} spp, max depth {}", size, size, spp, path.label());
        for s in &scenes {
            outln!(
                "scene {}: {} triangles, BVH {} nodes (32 B), depth {}, SAH cost {:.2}",
                s.name,
                s.triangles.len(),
                s.bvh.nodes.len(),
                s.bvh.depth,
                s.bvh.sah_cost()
            );
        }
        outln!("solve ms: wall time of one solve submit + wait; gpu ms: timestamps of one 1-spp sample dispatch / one solve pass");
        outln!("Mrays/s: camera / shadow / BSDF rays (rays per sample counted by the CPU reference)");
        outln!(
            "{:<20} {:>9} {:<20} {:>12} {:>22} {:>9} {:>9} {:>16}",
            "scene",
            "tris",
            "method",
            "Msamples/s",
            "Mrays/s cam/shd/bsdf",
            "seconds",
            "solve ms",
            "gpu ms smp/solve"
        );
        for r in &rows {
            let solve = r.solve_ms.map(|m| format!("{m:.2}")).unwrap_or_else(|| "-".into());
            let g = r.gpu_ms.map(|g| format!("{:.2}/{:.2}", g.0, g.1)).unwrap_or_else(|| "-".into());
            let rays = format!("{:.2}/{:.2}/{:.2}", r.camera_mrays, r.shadow_mrays, r.bsdf_mrays);
            outln!("{:<20} {:>9} {:<20} {:>12.2} {:>22} {:>9.3} {:>9} {:>16}", r.scene, r.triangles, r.method, r.msamples_per_s, rays, r.seconds, solve, g);
        }
        if a.full {
            outln!("specialised vs general kernel (default technique set of each scene):");
            for (sc, m, s, g) in &spec {
                outln!("  {sc:<20} {m:<10} specialised {s:.2} Msamples/s, general {g:.2} Msamples/s ({:.2}x)", s / g);
            }
        }
        outln!("optimal vs balance ({} alternating pairs, sample passes by GPU timestamps, + one solve per image):", n_pairs.max(1));
        for o in &overhead {
            outln!(
                "  {:<20} balance {:.3} s, optimal {:.3} s + solve {:.2} ms: overhead {:+.1} % (median pair; range {:+.1} … {:+.1} %)",
                o.scene,
                o.balance_s,
                o.optimal_s,
                o.solve_s * 1e3,
                o.median,
                o.min,
                o.max
            );
        }
        if !a.full {
            outln!("(the quick bench; `omis bench --full` is the long version: 256², 64 spp, 5 pairs, specialised against general kernels)");
        }
    }
    Ok(())
}

/// Optimal-MIS time per sample against balance over alternating pairs.
struct Overhead {
    scene: String,
    pairs: usize,
    /// Medians over the pairs (seconds for the whole render).
    balance_s: f64,
    optimal_s: f64,
    solve_s: f64,
    /// (optimal + solve) / balance − 1 in %: the median pair, min and max.
    median: f64,
    min: f64,
    max: f64,
}

impl Overhead {
    fn from_pairs(scene: &str, pairs: &[(f64, f64, f64)]) -> Overhead {
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            let n = v.len();
            if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            }
        };
        let pct: Vec<f64> = pairs.iter().map(|&(b, o, s)| ((o + s) / b - 1.0) * 100.0).collect();
        Overhead {
            scene: scene.to_string(),
            pairs: pairs.len(),
            balance_s: median(pairs.iter().map(|p| p.0).collect()),
            optimal_s: median(pairs.iter().map(|p| p.1).collect()),
            solve_s: median(pairs.iter().map(|p| p.2).collect()),
            median: median(pct.clone()),
            min: pct.iter().copied().fold(f64::INFINITY, f64::min),
            max: pct.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Overhead;

    #[test]
    fn overhead_is_the_median_pair() {
        // Pairs: +10 %, +0 %, +50 % (solve included in the last).
        let o = Overhead::from_pairs("x", &[(1.0, 1.1, 0.0), (2.0, 2.0, 0.0), (1.0, 1.25, 0.25)]);
        assert!((o.median - 10.0).abs() < 1e-9 && (o.min - 0.0).abs() < 1e-9 && (o.max - 50.0).abs() < 1e-9);
        assert_eq!((o.balance_s, o.optimal_s, o.solve_s, o.pairs), (1.0, 1.25, 0.0, 3));
    }
}

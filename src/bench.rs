//! `omis bench`: Msamples/s and Mrays/s per method at a fixed size and spp.
//!
//! A sample is one camera ray with its technique samples. Rays counted: one
//! camera ray per sample plus one ray per technique sample (BSDF or shadow
//! ray) — an upper bound, as failed technique samples trace nothing.

use crate::cli::{load_scene, BenchArgs, GlobalArgs};
use crate::gpu::{AdapterChoice, GpuContext, Pipelines};
use crate::mis::Technique;
use crate::render::Renderer;
use crate::scene::{load_gltf_slice, Scene};
use crate::settings::{Method, Settings};
use anyhow::Result;

pub struct BenchRow {
    pub scene: String,
    pub triangles: usize,
    pub method: String,
    pub msamples_per_s: f64,
    pub mrays_per_s: f64,
    pub seconds: f64,
    /// One solve pass (optimal estimators), milliseconds.
    pub solve_ms: Option<f64>,
    /// GPU timestamps: one sample dispatch of 1 spp and one solve pass, ms.
    pub gpu_ms: Option<(f64, f64)>,
}

pub fn run(g: &GlobalArgs, a: &BenchArgs) -> Result<()> {
    let gpu = GpuContext::new(&AdapterChoice { name: g.adapter.clone() })?;
    let pass = Pipelines::new(&gpu)?;
    let mut scenes: Vec<Scene> = vec![Scene::cornell(), load_gltf_slice(crate::scene::cornell::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy")?, Scene::many_lights()];
    for p in &a.scenes {
        scenes.push(load_scene(Some(p))?);
    }
    let methods = [Method::Single(Technique::Bsdf), Method::Single(Technique::LIGHT_POWER), Method::Balance, Method::Power, Method::Optimal, Method::OptimalProgressive];
    let mut rows = Vec::new();
    for scene in &scenes {
        let r = Renderer::new(&gpu, &pass, scene)?;
        for m in methods {
            let s = Settings { seed: 1, ..Settings::new(a.size, a.size, a.spp, m) };
            // Warm-up: pipeline JIT and caches.
            r.render(&Settings { spp: 1, ..s.clone() }, &mut |_, _| {})?;
            let mut p = r.start(&s)?;
            let t0 = std::time::Instant::now();
            p.finish(&mut |_, _| {})?;
            p.image()?;
            let secs = t0.elapsed().as_secs_f64();
            let solve_ms = if m.estimator() != crate::settings::Estimator::Heuristic { Some(p.time_solve()? * 1e3) } else { None };
            let gpu_ms = p.timed_passes(1)?;
            let samples = a.size as f64 * a.size as f64 * a.spp as f64;
            let rays = samples * (1 + s.technique_set()?.total_samples()) as f64;
            rows.push(BenchRow {
                scene: scene.name.clone(),
                triangles: scene.triangles.len(),
                method: m.name(),
                msamples_per_s: samples / secs / 1e6,
                mrays_per_s: rays / secs / 1e6,
                seconds: secs,
                solve_ms,
                gpu_ms,
            });
        }
    }
    // Specialised vs general kernel (same samples) on every scene.
    let mut spec = Vec::new();
    for scene in &scenes {
        let r = Renderer::new(&gpu, &pass, scene)?;
        for m in [Method::Power, Method::Optimal] {
            let s = Settings { seed: 1, samples: crate::settings::default_samples(scene.emitters.len()), ..Settings::new(a.size, a.size, a.spp, m) };
            let mut t = [0.0; 2];
            for (k, v) in [crate::gpu::Variant::for_render(scene, &s), crate::gpu::Variant::GENERAL].into_iter().enumerate() {
                let mut warm = r.start_with_variant(&Settings { spp: 1, ..s.clone() }, v)?;
                warm.step(1)?;
                let mut p = r.start_with_variant(&s, v)?;
                let t0 = std::time::Instant::now();
                p.finish(&mut |_, _| {})?;
                t[k] = t0.elapsed().as_secs_f64();
            }
            let samples = a.size as f64 * a.size as f64 * a.spp as f64;
            spec.push((scene.name.clone(), m.name(), samples / t[0] / 1e6, samples / t[1] / 1e6));
        }
    }
    let adapter = format!("{} ({:?})", gpu.info.name, gpu.info.backend);
    if a.json {
        let v: Vec<_> = rows
            .iter()
            .map(|r| serde_json::json!({"scene": r.scene, "triangles": r.triangles, "method": r.method, "msamples_per_s": r.msamples_per_s, "mrays_per_s": r.mrays_per_s, "seconds": r.seconds, "solve_ms": r.solve_ms, "gpu_sample_ms_1spp": r.gpu_ms.map(|g| g.0), "gpu_solve_ms": r.gpu_ms.map(|g| g.1)}))
            .collect();
        let sv: Vec<_> = spec.iter().map(|(sc, m, s, g)| serde_json::json!({"scene": sc, "method": m, "specialised_msamples_per_s": s, "general_msamples_per_s": g})).collect();
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({"adapter": adapter, "size": a.size, "spp": a.spp, "results": v, "specialisation": sv}))?);
    } else {
        println!("adapter: {adapter}; {}x{} at {} spp", a.size, a.size, a.spp);
        println!("solve ms: wall time of one solve submit + wait; gpu ms: timestamps of one 1-spp sample dispatch / one solve pass");
        println!("{:<20} {:>9} {:<20} {:>12} {:>10} {:>9} {:>9} {:>16}", "scene", "tris", "method", "Msamples/s", "Mrays/s", "seconds", "solve ms", "gpu ms smp/solve");
        for r in &rows {
            let solve = r.solve_ms.map(|m| format!("{m:.2}")).unwrap_or_else(|| "-".into());
            let g = r.gpu_ms.map(|g| format!("{:.2}/{:.2}", g.0, g.1)).unwrap_or_else(|| "-".into());
            println!("{:<20} {:>9} {:<20} {:>12.2} {:>10.2} {:>9.3} {:>9} {:>16}", r.scene, r.triangles, r.method, r.msamples_per_s, r.mrays_per_s, r.seconds, solve, g);
        }
        println!("specialised vs general kernel (default technique set of each scene):");
        for (sc, m, s, g) in &spec {
            println!("  {sc:<20} {m:<10} specialised {s:.2} Msamples/s, general {g:.2} Msamples/s ({:.2}x)", s / g);
        }
        // Optimal-MIS overhead per sample against balance on the same scene.
        for sc in scenes.iter().map(|s| &s.name) {
            let t = |m: &str| rows.iter().find(|r| &r.scene == sc && r.method == m).map(|r| r.seconds);
            if let (Some(b), Some(o)) = (t("balance"), t("optimal")) {
                println!("{sc}: optimal time per sample vs balance: {:+.1} %", (o / b - 1.0) * 100.0);
            }
        }
    }
    Ok(())
}

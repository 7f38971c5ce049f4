//! Instruction-count probe (run under callgrind): one render of SIZE² at SPP.
//! usage: perf_probe SIZE SPP [cornell|ml|SCENE.gltf] [power|balance|optimal] [TECHNIQUES]
//! (TECHNIQUES as `omis render --techniques`, e.g. bsdf,light-uniform; default: the scene's default set)
//! MAX_DEPTH / OPTIMAL_VERTICES (environment): `--max-depth` / `--optimal-vertices` (default 2 / 4)
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let size: u32 = a[1].parse()?;
    let spp: u32 = a[2].parse()?;
    let scene = match a.get(3).map(|s| s.as_str()) {
        Some("ml") => Scene::many_lights(),
        Some(f) if f.ends_with(".gltf") => omis::scene::Scene::load(Some(std::path::Path::new(f)))?,
        _ => Scene::cornell(),
    };
    let m = match a.get(4).map(|s| s.as_str()) {
        Some("optimal") => Method::Optimal,
        Some("balance") => Method::Balance,
        Some("optimal-progressive") => Method::OptimalProgressive,
        _ => Method::Power,
    };
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    let r = Renderer::new(&gpu, &pl, &scene)?;
    let samples = omis::settings::resolve_techniques(None, a.get(5).map(|s| s.as_str()), None, scene.emitters.len(), scene.environment.is_some())?;
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse().ok());
    let d = omis::settings::PathDepth::default();
    let path = omis::settings::PathDepth {
        max_depth: env("MAX_DEPTH").unwrap_or(d.max_depth),
        vertices: env("OPTIMAL_VERTICES").map_or(d.vertices, |v: i32| v as u32),
        ..d
    };
    let s = Settings { seed: 1, samples, path, ..Settings::new(size, size, spp, m) };
    let (img, t) = r.render(&s, &mut |_, _| {})?;
    // The mean radiance: an A/B of kernels must leave it unchanged (within noise).
    let mean = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).sum::<f64>() / img.pixels.len() as f64;
    println!("{t:.3} s, mean {mean:.6}");
    // Keep the JIT code alive for a debugger (e.g. vgdb) to read.
    if let Some(s) = std::env::var_os("OMIS_PROBE_PAUSE") {
        std::thread::sleep(std::time::Duration::from_secs(s.to_string_lossy().parse().unwrap_or(60)));
    }
    Ok(())
}

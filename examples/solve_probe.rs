//! Solve-pass timing probe: median GPU time of repeated solves of one render's
//! sums (SIZE², N techniques from the many-light scene's light selections).
//! usage: solve_probe SIZE N [general|specialised] [REPEATS]
use omis::gpu::{AdapterChoice, GpuContext, Pipelines, SamplePass, SolvePass};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let size: u32 = a[1].parse()?;
    let n: usize = a[2].parse()?;
    let general = a.get(3).map(|s| s == "general").unwrap_or(false);
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let sample = SamplePass::new(&gpu, omis::gpu::AtomicMode::best(gpu.features))?;
    let pl = Pipelines { sample, solve: SolvePass::with_options(&gpu, false, !general)? };
    let scene = Scene::many_lights();
    let r = Renderer::new(&gpu, &pl, &scene)?;
    let techs = omis::settings::resolve_techniques(
        None,
        Some(
            &[
                "bsdf",
                "light-uniform",
                "light-power",
                "light-trained",
                "light-nomax",
                "light-uniform:solid-angle",
                "light-power:solid-angle",
                "light-trained:solid-angle",
            ][..n]
                .join(","),
        ),
        None,
        scene.emitters.len(),
        false,
    )?;
    let s = Settings { seed: 1, samples: techs, ..Settings::new(size, size, 8, Method::Optimal) };
    let mut p = r.start(&s)?;
    p.enable_gpu_timing();
    p.finish(&mut |_, _| {})?;
    let repeats: usize = a.get(4).map_or(Ok(15), |s| s.parse())?;
    let mut t: Vec<f64> = (0..repeats.max(1)).map(|_| p.solve_seconds()).collect::<anyhow::Result<_>>()?;
    t.sort_by(f64::total_cmp);
    println!("N={n} {}: solve {:.2} ms median (min {:.2})", if general { "general" } else { "specialised" }, t[t.len() / 2] * 1e3, t[0] * 1e3);
    Ok(())
}

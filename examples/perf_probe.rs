use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};
fn main() -> anyhow::Result<()> {
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    let size: u32 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let spp: u32 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(32);
    for scene in [Scene::cornell(), Scene::many_lights()] {
        let r = Renderer::new(&gpu, &pl, &scene)?;
        for m in [Method::Power, Method::Optimal] {
            let s = Settings { seed: 1, samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(size, size, spp, m) };
            r.render(&Settings { spp: 1, ..s.clone() }, &mut |_, _| {})?;
            let mut best = f64::MAX;
            for _ in 0..2 {
                let (_, t) = r.render(&s, &mut |_, _| {})?;
                best = best.min(t);
            }
            println!("{:<12} {:<8} {:.3} Msamples/s", scene.name, m.name(), (size * size * spp) as f64 / best / 1e6);
        }
    }
    Ok(())
}

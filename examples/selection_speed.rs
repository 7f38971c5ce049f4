//! Render time of the default optimal set with the area-trained and the
//! camera-trained selection, alternating (best of R):
//! `cargo run --release --example selection_speed -- [SCENE.gltf] [WIDTH] [SPP] [R]`
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::mis::light_select::LightSelection;
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = match args.iter().find(|a| a.ends_with(".gltf")) {
        Some(p) => omis::scene::load_gltf_file(std::path::Path::new(p))?,
        None => Scene::many_lights(),
    };
    let n: Vec<u32> = args.iter().filter_map(|s| s.parse().ok()).collect();
    let (w, spp, reps) = (*n.first().unwrap_or(&192), *n.get(1).unwrap_or(&64), *n.get(2).unwrap_or(&5));
    let (sw, sh) = scene.camera.image_size(None, None);
    let h = (w as f64 * sh as f64 / sw as f64).round() as u32;
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    let area = Renderer::with_selection(&gpu, &pl, &scene, LightSelection::train(&scene))?;
    let camera = Renderer::new(&gpu, &pl, &scene)?;
    let s = Settings { seed: 1, samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(w, h, spp, Method::Optimal) };
    for r in [&area, &camera] {
        r.render(&Settings { spp: 2, ..s.clone() }, &mut |_, _| {})?;
    }
    let mut best = [f64::INFINITY; 2];
    for _ in 0..reps {
        for (k, r) in [&area, &camera].iter().enumerate() {
            best[k] = best[k].min(r.render(&s, &mut |_, _| {})?.1);
        }
    }
    println!(
        "{} {w}x{h} {spp} spp: area-trained {:.3} s, camera-trained {:.3} s (camera/area {:.3}); training {:.3} s",
        scene.name,
        best[0],
        best[1],
        best[1] / best[0],
        camera.training.seconds
    );
    Ok(())
}

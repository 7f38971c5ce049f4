//! Light-selection training measured: clamped MSE of light-trained alone and
//! of the default optimal set (bsdf + light-trained + light-uniform) for
//! the area-uniform training and camera trainings of several floors and grids.
//! `cargo run --release --example training_probe -- [SCENE.gltf] [WIDTH] [SPP] [REF_SPP] [SEEDS]`
//! (no scene: the bundled many-light corridor). The reference is the power
//! heuristic of bsdf + light-power + light-uniform, which no training touches.
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::mis::light_select::{Fallback, LightSelection};
use omis::mis::training::{train, CameraTraining};
use omis::mis::{Selection, Technique};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_path = args.iter().find(|a| a.ends_with(".gltf") || a.ends_with(".glb"));
    let n: Vec<u32> = args.iter().filter_map(|s| s.parse().ok()).collect();
    let (w, spp, ref_spp, seeds) = (*n.first().unwrap_or(&128), *n.get(1).unwrap_or(&64), *n.get(2).unwrap_or(&4096), *n.get(3).unwrap_or(&2));
    let scene = match scene_path {
        Some(p) => omis::scene::load_gltf_file(std::path::Path::new(p))?,
        None => Scene::many_lights(),
    };
    let (sw, sh) = scene.camera.image_size(None, None);
    let h = (w as f64 * sh as f64 / sw as f64).round() as u32;
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    use Selection::*;
    let t0 = std::time::Instant::now();
    let base = Renderer::with_selection(&gpu, &pl, &scene, LightSelection::untrained(&scene))?;
    let rs = Settings {
        seed: 777,
        samples: vec![(Technique::Bsdf, 1), (Technique::Light(Power), 1), (Technique::Light(Uniform), 1)],
        ..Settings::new(w, h, ref_spp, Method::Power)
    };
    let (reference, _) = base.render(&rs, &mut |_, _| {})?;
    eprintln!("reference {w}x{h} {ref_spp} spp in {:.1}s", t0.elapsed().as_secs_f64());
    let cam = CameraTraining::for_scene(&scene);
    // (label, training giving the selection and its seconds)
    type Config<'s> = (String, Box<dyn Fn() -> (LightSelection, f64) + 's>);
    let mut configs: Vec<Config> = vec![(
        "area-uniform points, floor 5 %, grid 8".into(),
        Box::new(|| {
            let t = std::time::Instant::now();
            let s = LightSelection::train(&scene);
            (s, t.elapsed().as_secs_f64())
        }),
    )];
    for (floor, grid, visible, empty, budget) in [
        (0.01, 8, false, Fallback::Uniform, 1.0),
        (0.01, 8, false, Fallback::Uniform, 0.25),
        (0.01, 8, false, Fallback::Uniform, 4.0),
        (0.05, 8, false, Fallback::Uniform, 1.0),
        (0.01, 8, true, Fallback::Uniform, 1.0),
        (0.01, 12, true, Fallback::Uniform, 1.0),
        (0.01, 16, true, Fallback::Uniform, 1.0),
    ] {
        let points = (cam.points as f64 * budget) as usize;
        let t = CameraTraining { floor, grid_cells: grid, visible_bounds: visible, empty, points };
        let sc = &scene;
        configs.push((
            format!("camera {points} rays, floor {:.0} %, grid {grid}{}, empty {:?}", floor * 100.0, if visible { " (visible)" } else { "" }, empty),
            Box::new(move || {
                let (s, st) = train(sc, &t);
                (s, st.seconds)
            }),
        ));
    }
    println!(
        "{} {w}x{h}, {spp} spp, {seeds} seeds, {} emitters, camera budget {} rays, adapter {}",
        scene.name,
        scene.emitters.len(),
        cam.points,
        gpu.info.name
    );
    println!("{:<52} {:>9} {:>13} {:>13} {:>13} {:>10} {:>8}", "training", "train s", "trained alone", "optimal set", "power set", "optimal s", "memory");
    let default_set = vec![(Technique::Bsdf, 1), (Technique::Light(Trained), 1), (Technique::Light(Uniform), 1)];
    // Mitsuba 3's `direct` (BSDF + uniform emitter selection, power heuristic) in omis.
    let mut direct = 0.0;
    for seed in 0..seeds {
        let s = Settings { seed: 1 + seed, samples: vec![(Technique::Bsdf, 1), (Technique::Light(Uniform), 1)], ..Settings::new(w, h, spp, Method::Power) };
        let (img, _) = base.render(&s, &mut |_, _| {})?;
        for (p, q) in img.pixels.iter().zip(&reference.pixels) {
            for c in 0..3 {
                direct += ((p[c] as f64).min(1.0) - (q[c] as f64).min(1.0)).powi(2);
            }
        }
    }
    println!("{:<52} {:>9} {:>13} {:>13.4e}", "power, bsdf + light-uniform (Mitsuba's direct)", "-", "-", direct / (w * h * 3 * seeds) as f64);
    for (label, make) in &configs {
        let (sel, secs) = make();
        let r = Renderer::with_selection(&gpu, &pl, &scene, sel)?;
        let mut mse = [0.0f64; 3];
        let mut opt_secs = f64::INFINITY;
        let memory = if r.buffers.uniform().is_some() { "uniform" } else { "storage" };
        for (k, m) in [Method::Single(Technique::Light(Trained)), Method::Optimal, Method::Power].into_iter().enumerate() {
            for seed in 0..seeds {
                let s = Settings { seed: 1 + seed, samples: default_set.clone(), ..Settings::new(w, h, spp, m) };
                if seed == 0 {
                    r.render(&Settings { spp: 1, ..s.clone() }, &mut |_, _| {})?;
                }
                let (img, t) = r.render(&s, &mut |_, _| {})?;
                if k == 1 {
                    opt_secs = opt_secs.min(t);
                }
                for (p, q) in img.pixels.iter().zip(&reference.pixels) {
                    for c in 0..3 {
                        mse[k] += ((p[c] as f64).min(1.0) - (q[c] as f64).min(1.0)).powi(2);
                    }
                }
            }
        }
        let norm = (w * h * 3 * seeds) as f64;
        println!("{:<52} {:>9.3} {:>13.4e} {:>13.4e} {:>13.4e} {:>10.3} {:>8}", label, secs, mse[0] / norm, mse[1] / norm, mse[2] / norm, opt_secs, memory);
    }
    Ok(())
}

//! Paper-style table on the bundled many-light corridor: MSE at equal samples
//! and efficiency (MSE × time) per method, against a CPU f64 reference.
//! `cargo run --release --example many_lights_table -- [WIDTH] [SPP] [REF_SPP] [SEEDS]`
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::mis::{Selection, Technique};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};

fn main() -> anyhow::Result<()> {
    let a: Vec<u32> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
    let (w, spp, ref_spp, seeds) = (*a.first().unwrap_or(&96), *a.get(1).unwrap_or(&64), *a.get(2).unwrap_or(&4096), *a.get(3).unwrap_or(&3));
    let h = w * 2 / 3;
    let scene = Scene::many_lights();
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    let r = Renderer::new(&gpu, &pl, &scene)?;
    let t0 = std::time::Instant::now();
    let reference = omis::reference::render(&scene, &Settings { seed: 12345, ..Settings::new(w, h, ref_spp, Method::Balance) })?;
    eprintln!("reference {w}x{h} {ref_spp} spp (CPU f64, balance of the default set) in {:.1}s", t0.elapsed().as_secs_f64());
    use Selection::*;
    let default_set = vec![(Technique::Bsdf, 1), (Technique::Light(Trained), 1), (Technique::Light(Uniform), 1)];
    let baseline = vec![(Technique::Bsdf, 1), (Technique::Light(Uniform), 1)];
    // (label, method, techniques, spp factor)
    type Row = (String, Method, Vec<(Technique, u32)>, u32);
    let mut rows: Vec<Row> = vec![];
    for t in [Technique::Bsdf, Technique::Light(Trained), Technique::Light(Uniform)] {
        rows.push((format!("{} alone", t.name()), Method::Single(t), default_set.clone(), 1));
    }
    for (name, m, k) in [
        ("balance", Method::Balance, 1),
        ("power", Method::Power, 1),
        ("optimal", Method::Optimal, 1),
        ("optimal-progressive K=1", Method::OptimalProgressive, 1),
        ("optimal-progressive K=10", Method::OptimalProgressive, 10),
    ] {
        rows.push((name.to_string(), m, default_set.clone(), k));
    }
    rows.push(("baseline: power, bsdf+light-uniform".into(), Method::Power, baseline, 1));
    for (name, m, k) in [("defensive (trained+uniform) optimal", Method::Optimal, 1), ("defensive power", Method::Power, 1)] {
        rows.push((name.into(), m, vec![(Technique::Light(Trained), 1), (Technique::Light(Uniform), 1)], k));
    }
    for (name, m) in [("nomax (trained+nomax) optimal", Method::Optimal), ("nomax balance", Method::Balance), ("nomax power", Method::Power)] {
        rows.push((name.into(), m, vec![(Technique::Light(Trained), 1), (Technique::Light(NoMax), 1)], 1));
    }
    // What drives optimal's gain within a set: complementary techniques and allocation.
    for (name, m) in [("bsdf+power+uniform optimal", Method::Optimal), ("bsdf+power+uniform power", Method::Power)] {
        rows.push((name.into(), m, vec![(Technique::Bsdf, 1), (Technique::Light(Power), 1), (Technique::Light(Uniform), 1)], 1));
    }
    for (name, m) in [("bsdf+trained×2+uniform optimal", Method::Optimal), ("bsdf+trained×2+uniform power", Method::Power)] {
        rows.push((name.into(), m, vec![(Technique::Bsdf, 1), (Technique::Light(Trained), 2), (Technique::Light(Uniform), 1)], 1));
    }
    for (name, m) in [("bsdf+trained:solid-angle+uniform optimal", Method::Optimal), ("bsdf+trained:solid-angle+uniform power", Method::Power)] {
        rows.push((name.into(), m, vec![(Technique::Bsdf, 1), (Technique::LightSolidAngle(Trained), 1), (Technique::Light(Uniform), 1)], 1));
    }
    println!("many-lights {w}x{h}, {spp} spp, {seeds} seeds, adapter {}", gpu.info.name);
    println!("{:<38} {:>12} {:>12} {:>9} {:>12} {:>12}", "method", "MSE", "MSE clamp1", "seconds", "x vs power", "x eq. time");
    let mut results = Vec::new();
    for (name, m, samples, k) in &rows {
        let (mut mse, mut mse_c, mut secs) = (0.0, 0.0, 0.0);
        for seed in 0..seeds {
            let s = Settings { seed: 100 + seed, samples: samples.clone(), update_step: *k, ..Settings::new(w, h, spp, *m) };
            let (img, t) = r.render(&s, &mut |_, _| {})?;
            secs += t / seeds as f64;
            for (p, q) in img.pixels.iter().zip(&reference.mean) {
                for c in 0..3 {
                    mse += (p[c] as f64 - q[c]).powi(2);
                    mse_c += ((p[c] as f64).min(1.0) - q[c].min(1.0)).powi(2);
                }
            }
        }
        let n = (w * h * 3 * seeds) as f64;
        results.push((name.clone(), mse / n, mse_c / n, secs));
    }
    let power = results.iter().find(|r| r.0 == "power").cloned().unwrap();
    for (name, mse, mse_c, secs) in &results {
        println!("{:<38} {:>12.4e} {:>12.4e} {:>9.3} {:>12.2} {:>12.2}", name, mse, mse_c, secs, power.2 / mse_c, power.2 * power.3 / (mse_c * secs));
    }
    Ok(())
}

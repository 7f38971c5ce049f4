//! The CPU drivers against each other (docs/performance.md, "Portability"):
//! lavapipe, SwiftShader and wgpu's GL backend on llvmpipe opened in one
//! process, each scene rendered once per driver to build its pipelines, then
//! ROUNDS rounds of one timed render per driver, the drivers' order rotating
//! each round so a drift in load hits all of them. A render is timed as
//! `Renderer::render` is (sample passes, solve, readback).
//! SwiftShader's manifest is added through VK_ADD_DRIVER_FILES when unset.
//! usage: driver_speed [SIZE] [SPP] [ROUNDS] [power|optimal] [SCENE.gltf...]
//!   (default 128 64 3 power; scenes: the Cornell box and the staircase
//!   `omis gen-scene staircase` writes, given as files)
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let size: u32 = a.get(1).map_or(Ok(128), |s| s.parse())?;
    let spp: u32 = a.get(2).map_or(Ok(64), |s| s.parse())?;
    let rounds: usize = a.get(3).map_or(Ok(3), |s| s.parse())?;
    let method = Method::parse(a.get(4).map_or("power", |s| s.as_str()))?;
    let mut scenes = vec![Scene::cornell()];
    for f in a.iter().skip(5) {
        scenes.push(Scene::load(Some(std::path::Path::new(f)))?);
    }
    let icd = "/usr/lib/chromium/vk_swiftshader_icd.json";
    if std::env::var_os("VK_ADD_DRIVER_FILES").is_none() && std::path::Path::new(icd).exists() {
        // SAFETY: one thread, before the first Vulkan instance.
        unsafe { std::env::set_var("VK_ADD_DRIVER_FILES", icd) };
    }
    let mut drivers = Vec::new();
    for (label, name, backend) in
        [("lavapipe", "llvmpipe", wgpu::Backend::Vulkan), ("swiftshader", "swiftshader", wgpu::Backend::Vulkan), ("gl", "llvmpipe", wgpu::Backend::Gl)]
    {
        match GpuContext::new(&AdapterChoice { name: Some(name.into()), backend: Some(backend), ..Default::default() }) {
            Ok(ctx) => {
                eprintln!("{label}: {}", ctx.describe());
                let pass = Pipelines::new(&ctx)?;
                drivers.push((label, ctx, pass));
            }
            Err(e) => eprintln!("{label}: not found ({e:#})"),
        }
    }
    println!("scene,driver,size,spp,method,round,seconds,msamples_per_s");
    for scene in &scenes {
        let s = Settings { samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(size, size, spp, method) };
        let renderers: Vec<Renderer> = drivers.iter().map(|(_, c, p)| Renderer::for_settings(c, p, scene, &s)).collect::<anyhow::Result<_>>()?;
        for r in &renderers {
            r.render(&Settings { spp: 1, ..s.clone() }, &mut |_, _| {})?;
        }
        for round in 0..rounds {
            for k in 0..renderers.len() {
                let d = (k + round) % renderers.len();
                let t0 = Instant::now();
                renderers[d].render(&s, &mut |_, _| {})?;
                let secs = t0.elapsed().as_secs_f64();
                let samples = size as f64 * size as f64 * spp as f64;
                println!("{},{},{size},{spp},{},{round},{secs:.3},{:.3}", scene.name, drivers[d].0, method.name(), samples / secs / 1e6);
            }
        }
    }
    Ok(())
}

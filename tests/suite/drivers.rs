//! The other CPU drivers CI runs on — SwiftShader (Vulkan, from Debian's
//! `chromium`; `common::gpu` adds its manifest) and wgpu's GL backend on
//! llvmpipe — each as a device beside the suite's lavapipe one: the same
//! random numbers give lavapipe's pixels, the GPU matches the CPU reference
//! per method, tiles equal the whole image and the accumulators solve to
//! it. With CI=true a missing driver fails; elsewhere it is skipped, saying so.

use crate::common::{self, block_gap, gpu};
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::reference;
use omis::render::Renderer;
use omis::scene::{load_gltf_slice, Environment, Scene};
use omis::settings::{Method, Settings};
use omis::util::image::Image;
use std::sync::OnceLock;

type Device = (GpuContext, Pipelines);

fn open(name: &str, backend: wgpu::Backend, install: &str) -> Option<Device> {
    let _ = gpu();
    let choice = AdapterChoice { name: Some(name.into()), backend: Some(backend), ..Default::default() };
    match GpuContext::new(&choice) {
        Ok(ctx) => {
            let pass = Pipelines::new(&ctx).unwrap_or_else(|e| panic!("{e:#}"));
            Some((ctx, pass))
        }
        Err(e) if std::env::var("CI").as_deref() == Ok("true") => panic!("the drivers tests need {install}: {e:#}"),
        Err(e) => {
            eprintln!("drivers: {name} ({backend:?}) not found, skipped ({e:#}; install {install})");
            None
        }
    }
}

fn swiftshader() -> Option<&'static Device> {
    static D: OnceLock<Option<Device>> = OnceLock::new();
    D.get_or_init(|| open("swiftshader", wgpu::Backend::Vulkan, "Debian's chromium (SwiftShader)")).as_ref()
}

fn gl() -> Option<&'static Device> {
    static D: OnceLock<Option<Device>> = OnceLock::new();
    D.get_or_init(|| open("llvmpipe", wgpu::Backend::Gl, "libegl1 libegl-mesa0 libgles2")).as_ref()
}

/// (share of channels within 1e-3 relative, worst 16×16 block's relative
/// difference of the mean) of `a` against `b`.
fn agreement(a: &Image, b: &Image) -> (f64, f64) {
    let (w, h) = (b.width as usize, b.height as usize);
    let close = a.pixels.iter().flatten().zip(b.pixels.iter().flatten()).filter(|(x, y)| (*x - *y).abs() <= 1e-3 * y.abs().max(1e-3)).count();
    let px = |i: &Image| i.pixels.iter().map(|p| p.map(|c| c as f64)).collect::<Vec<_>>();
    let (ma, mb) = (common::block_means(&px(a), w, h, 16), common::block_means(&px(b), w, h, 16));
    let worst = ma.iter().zip(&mb).map(|(x, y)| (x - y).abs() / y.abs().max(1e-6)).fold(0.0, f64::max);
    (close as f64 / (3 * w * h) as f64, worst)
}

/// Scenes with what a driver must get right: the Cornell box (kernel
/// geometry), the staircase (the BVH, 14 emitters, selection tables), a
/// textured glTF, textures + normal map + punctual light + environment,
/// and spheres under an HDR sky; every method on each.
fn scenes() -> Vec<(Scene, Vec<&'static str>, Settings)> {
    let all = vec!["balance", "power", "optimal", "optimal-progressive", "bsdf", "light"];
    let small = Settings { seed: 4, ..Settings::new(16, 16, 4, Method::Power) };
    let cube = omis::scene::load_gltf_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/Cube/Cube.gltf")).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (sky, _) = Environment::load(&root.join("assets/sky.exr"), 1.0, 0.0).unwrap();
    let spheres = load_gltf_slice(&std::fs::read(root.join("assets/spheres.gltf")).unwrap(), "spheres").unwrap().with_environment(sky);
    vec![
        (Scene::cornell(), all.clone(), Settings { seed: 3, ..Settings::new(32, 32, 16, Method::Power) }),
        (common::staircase().clone(), all.clone(), Settings { height: 12, ..small.clone() }),
        (common::with_light(cube, 4.0), all.clone(), small.clone()),
        (common::everything(), all.clone(), small.clone()),
        (spheres, all, small),
    ]
}

/// Everything a driver must reproduce (one test per driver).
fn matches_lavapipe_and_the_cpu(d: &Device, driver: &str) {
    let (ctx, pass) = d;
    let g = gpu();
    for (scene, methods, base) in scenes() {
        let lp = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let other = Renderer::new(ctx, pass, &scene).unwrap_or_else(|e| panic!("{driver} {}: {e:#}", scene.name));
        for m in &methods {
            let s = Settings { method: Method::parse(m).unwrap(), ..base.clone() };
            let (a, _) = other.render(&s, &mut |_, _| {}).unwrap();
            let (b, _) = lp.render(&s, &mut |_, _| {}).unwrap();
            let (close, worst) = agreement(&a, &b);
            eprintln!("drivers: {driver} {} {m}: {:.2} % of channels within 1e-3, worst block {:.4} %", scene.name, 100.0 * close, 100.0 * worst);
            assert!(a.pixels.iter().flatten().all(|v| v.is_finite()), "{driver} {} {m}: a non-finite pixel", scene.name);
            assert!(worst <= 0.01, "{driver} {} {m}: a 16×16 block is {:.2} % off lavapipe's", scene.name, 100.0 * worst);
            assert!(close >= 0.99, "{driver} {} {m}: only {:.2} % of channels within 1e-3 of lavapipe's", scene.name, 100.0 * close);
        }
    }
    // GPU = CPU reference per method (the Cornell box and its glossy variant).
    let glossy = load_gltf_slice(omis::scene::bundled::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy").unwrap();
    for scene in [Scene::cornell(), glossy] {
        let r = Renderer::new(ctx, pass, &scene).unwrap();
        for m in ["bsdf", "light", "balance", "power", "optimal"] {
            let s = Settings { seed: 3, method: Method::parse(m).unwrap(), ..Settings::new(32, 32, 16, Method::Power) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            let cpu = reference::render(&scene, &s).unwrap();
            let (gap, _) = block_gap(&img, &cpu, 0.02, 0.5);
            assert!(gap <= 1.0, "{driver} {} {m}: GPU and CPU differ by {gap:.2}× the tolerance", scene.name);
        }
    }
    // Tiles and accumulators (the staircase: the BVH, packed where the driver needs it).
    let scene = common::staircase();
    let r = Renderer::new(ctx, pass, scene).unwrap();
    for m in [Method::Power, Method::Optimal] {
        let s = Settings { seed: 5, ..Settings::new(14, 10, 4, m) };
        let (whole, _) = r.render(&s, &mut |_, _| {}).unwrap();
        let (tiled, _) = r.render_tiled(&s, Some((5, 4)), &mut |_, _| {}).unwrap();
        let (worst, peak) = common::worst_and_peak(&whole, &tiled);
        assert!(peak > 0.0 && worst <= 1e-5 * peak.max(1.0), "{driver} {}: tiled and whole differ by {worst}", m.name());
        if m == Method::Optimal {
            let mut job = r.start(&s).unwrap();
            job.finish(&mut |_, _| {}).unwrap();
            let (img, (solved, _)) = (job.image().unwrap(), job.accumulators().unwrap().solve().unwrap());
            let (worst, peak) = common::worst_and_peak(&img, &solved);
            assert!(worst <= 2e-3 * peak.max(1.0), "{driver}: the accumulators solve to {worst} off the image");
        }
    }
}

#[test]
fn swiftshader_matches_lavapipe_and_the_cpu() {
    if let Some(d) = swiftshader() {
        assert!(d.0.info.name.to_lowercase().contains("swiftshader"), "{}", d.0.info.name);
        matches_lavapipe_and_the_cpu(d, "SwiftShader");
    }
}

#[test]
fn gl_matches_lavapipe_and_the_cpu() {
    if let Some(d) = gl() {
        assert_eq!(d.0.info.backend, wgpu::Backend::Gl);
        matches_lavapipe_and_the_cpu(d, "GL");
    }
}

/// The suite's own device stays lavapipe beside SwiftShader and GL.
#[test]
fn the_default_adapter_is_the_one_with_the_most_features() {
    let g = gpu();
    if swiftshader().is_some() || gl().is_some() {
        assert!(g.ctx.info.name.contains("llvmpipe") && g.ctx.info.backend == wgpu::Backend::Vulkan, "{}", g.ctx.describe());
    }
}

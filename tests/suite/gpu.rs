//! GPU renderer against the CPU f64 reference, and unbiasedness of every
//! method. All GPU tests share one device (tests/common).

use crate::common;

use common::{block_means, block_vars, gpu};
use omis::mis::Technique;
use omis::reference;
use omis::render::Renderer;
use omis::scene::{load_gltf_slice, Scene};
use omis::settings::{Method, Settings};

const METHODS: [Method; 4] = [Method::Single(Technique::Bsdf), Method::Single(Technique::LIGHT_POWER), Method::Balance, Method::Power];

fn glossy() -> Scene {
    load_gltf_slice(omis::scene::bundled::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy").unwrap()
}

fn as_f64(px: &[[f32; 3]]) -> Vec<[f64; 3]> {
    px.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect()
}

/// With the same seed the GPU and CPU use the same random numbers, so their
/// images agree far more tightly than the noise: per 4×4 block within 2 % +
/// a small absolute term (f32 vs f64 rounding flips a few branch decisions).
#[test]
fn gpu_matches_cpu_reference_with_the_same_random_numbers() {
    let g = gpu();
    for scene in [Scene::cornell(), glossy()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        for m in METHODS {
            let s = Settings { seed: 3, ..Settings::new(32, 32, 16, m) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            let cpu = reference::render(&scene, &s).unwrap();
            let gm = block_means(&as_f64(&img.pixels), 32, 32, 4);
            let cm = block_means(&cpu.mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), 32, 32, 4);
            let cv = block_vars(&cpu.var_of_mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), 32, 32, 4);
            let mut worst = 0.0f64;
            for k in 0..gm.len() {
                let tol = 0.02 * cm[k].abs() + 0.5 * cv[k].sqrt() + 1e-4;
                worst = worst.max((gm[k] - cm[k]).abs() / tol);
            }
            assert!(worst <= 1.0, "{} {}: GPU and CPU differ by {worst:.2}× the tolerance", scene.name, m.name());
            assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
        }
    }
}

/// Independent seeds: every block of the GPU image is within 4.5σ of the CPU
/// reference (σ from the reference's own sample variance, both estimators).
#[test]
fn gpu_and_cpu_agree_statistically_with_independent_seeds() {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for m in [Method::Balance, Method::Power] {
        let s = Settings::new(32, 32, 64, m);
        let (img, _) = r.render(&Settings { seed: 11, ..s.clone() }, &mut |_, _| {}).unwrap();
        let cpu = reference::render(&scene, &Settings { seed: 12, ..s.clone() }).unwrap();
        let gm = block_means(&as_f64(&img.pixels), 32, 32, 8);
        let cm = block_means(&cpu.mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), 32, 32, 8);
        let cv = block_vars(&cpu.var_of_mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), 32, 32, 8);
        for k in 0..gm.len() {
            let sigma = (2.0 * cv[k]).sqrt();
            assert!((gm[k] - cm[k]).abs() <= 4.5 * sigma + 1e-3 * cm[k].abs() + 1e-5, "{} block {k}: {} vs {} (σ {sigma})", m.name(), gm[k], cm[k]);
        }
    }
}

/// bsdf, light, balance and power converge to the same image (each pair of
/// methods, per 8×8 block, within 4.5σ of their combined noise), on the GPU.
#[test]
fn all_methods_converge_to_the_same_image_on_the_gpu() {
    let g = gpu();
    for scene in [Scene::cornell(), glossy()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let mut results = Vec::new();
        for (k, m) in METHODS.iter().enumerate() {
            let s = Settings { seed: 100 + k as u32, ..Settings::new(32, 32, 128, *m) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            // σ from the CPU reference of the same method at 4× the spp (a
            // low-spp variance estimate of BSDF sampling a small light is 0 too often).
            let cpu = reference::render(&scene, &Settings { spp: 512, seed: 7, ..s.clone() }).unwrap();
            let var: Vec<[f64; 3]> = cpu.var_of_mean.iter().map(|v| (*v * 512.0 / 128.0).to_array()).collect();
            results.push((m.name(), block_means(&as_f64(&img.pixels), 32, 32, 8), block_vars(&var, 32, 32, 8)));
        }
        for a in 0..results.len() {
            for b in a + 1..results.len() {
                let (na, ma, va) = &results[a];
                let (nb, mb, vb) = &results[b];
                for k in 0..ma.len() {
                    let sigma = (va[k] + vb[k]).sqrt();
                    let d = (ma[k] - mb[k]).abs();
                    assert!(
                        d <= 4.5 * sigma + 2e-3 * ma[k].abs().max(mb[k].abs()) + 1e-4,
                        "{}: {na} vs {nb} block {k}: {} vs {} (σ {sigma})",
                        scene.name,
                        ma[k],
                        mb[k]
                    );
                }
            }
        }
    }
}

/// Seeds give independent images; the same settings give the same image.
#[test]
fn image_is_a_pure_function_of_its_settings() {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings::new(24, 16, 8, Method::Power);
    // Atomic sums of several invocations per pixel add in any order: equal up
    // to float rounding.
    let close = |a: &omis::util::image::Image, b: &omis::util::image::Image| {
        a.pixels.iter().zip(&b.pixels).all(|(x, y)| (0..3).all(|k| (x[k] - y[k]).abs() <= 1e-5 * x[k].abs().max(1e-3)))
    };
    let (a, _) = r.render(&s, &mut |_, _| {}).unwrap();
    let (b, _) = r.render(&s, &mut |_, _| {}).unwrap();
    assert!(close(&a, &b));
    // Same samples split over differently sized steps: same image.
    let mut p = r.start(&s).unwrap();
    p.step(3).unwrap();
    p.step(5).unwrap();
    assert!(close(&a, &p.image().unwrap()));
    let (d, _) = r.render(&Settings { seed: 1, ..s.clone() }, &mut |_, _| {}).unwrap();
    assert!(!close(&a, &d));
    // Every readback above went through one kept staging buffer (same size),
    // and it handed each render its own sums (d differs from a).
    assert_eq!(r.readback_buffers(), 1);
}

/// ~1M triangles (MetalRoughSpheresNoTextures) with an emitter added: fits
/// the device, and GPU traversal at scale agrees with the CPU reference.
#[test]
fn a_million_triangles_render_like_the_reference() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb");
    let scene = common::with_light(omis::scene::load_gltf_file(&path).unwrap(), 5.0);
    assert!(scene.triangles.len() > 1_000_000);
    let g = gpu();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let st = Settings { seed: 5, ..Settings::new(32, 32, 4, Method::Power) };
    let (img, _) = r.render(&st, &mut |_, _| {}).unwrap();
    let cpu = reference::render(&scene, &st).unwrap();
    let gm = block_means(&as_f64(&img.pixels), 32, 32, 8);
    let cm = block_means(&cpu.mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), 32, 32, 8);
    let lit = cm.iter().filter(|&&m| m > 1e-3).count();
    assert!(lit >= 4, "the spheres are lit ({lit} blocks)");
    for k in 0..gm.len() {
        assert!((gm[k] - cm[k]).abs() <= 0.03 * cm[k] + 1e-3, "block {k}: GPU {} vs CPU {}", gm[k], cm[k]);
    }
}

/// A scene whose buffers exceed the binding limit is refused with a clear error.
#[test]
fn scene_over_device_limits_is_refused() {
    let scene = Scene::cornell();
    let arrays = omis::gpu::SceneArrays::new(&scene, &omis::mis::light_select::LightSelection::untrained(&scene));
    let limits = wgpu::Limits { max_storage_buffer_binding_size: 512, ..wgpu::Limits::downlevel_defaults() };
    let e = arrays.check_fits(&scene, &limits, false).unwrap_err().to_string();
    assert!(e.contains("over device limits") && e.contains("MiB"), "{e}");
    assert!(arrays.check_fits(&scene, &gpu().ctx.limits, false).is_ok());
    // Packed, the packs are what must fit.
    let e = arrays.check_fits(&scene, &limits, true).unwrap_err().to_string();
    assert!(e.contains("packed") && e.contains("over device limits"), "{e}");
    assert!(arrays.check_fits(&scene, &gpu().ctx.limits, true).is_ok());
}

/// The viewer's banded rendering (`step_band`) takes the same samples as
/// whole-image steps: with one invocation per pixel the sums are identical;
/// `set_camera` with the scene's own camera changes nothing, another camera does.
#[test]
fn banded_rendering_and_camera_override_match_whole_steps() {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for m in [Method::Power, Method::Optimal, Method::OptimalProgressive] {
        let s = Settings { seed: 5, update_step: 2, ..Settings::new(16, 13, 4, m) };
        let mut whole = r.start(&s).unwrap();
        for _ in 0..4 {
            whole.step(1).unwrap();
        }
        let mut banded = r.start(&s).unwrap();
        banded.set_camera(&scene.camera).unwrap();
        let mut full = 0;
        while banded.spp_done < 4 {
            full += banded.step_band(5).unwrap() as u32;
        }
        assert_eq!(full, 4);
        assert_eq!(whole.sums().unwrap(), banded.sums().unwrap(), "{m:?}");
        assert!(banded.set_camera(&scene.camera).is_err());
    }
    let s = Settings { seed: 5, ..Settings::new(16, 13, 1, Method::Power) };
    let mut moved = r.start(&s).unwrap();
    let mut cam = scene.camera;
    cam.position += cam.right() * 0.3;
    moved.set_camera(&cam).unwrap();
    moved.step(1).unwrap();
    let mut same = r.start(&s).unwrap();
    same.step(1).unwrap();
    assert_ne!(moved.sums().unwrap(), same.sums().unwrap());
}

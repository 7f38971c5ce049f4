//! The environment map as a light and as a sampling technique (`env`) in the
//! CPU reference: every method estimates the same image, and the counting
//! rules keep Σ_k n_k W_k = 1 per camera sample.

use glam::{Vec2, Vec3, Vec4};
use omis::mis::Technique;
use omis::reference::Integrator;
use omis::scene::{Camera, Environment, Material, Scene};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;
use omis::util::image::Image;

use crate::common;

/// A sky (blue at the zenith, pale at the horizon, dark below) with a sun.
fn sky() -> Environment {
    let (w, h) = (64u32, 32u32);
    let pixels = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            let up = 1.0 - (j as f32 + 0.5) / h as f32 * 2.0;
            if (i, j) == (40, 9) {
                [400.0, 380.0, 340.0]
            } else if up > 0.0 {
                [0.3 + 0.5 * (1.0 - up), 0.5 + 0.3 * (1.0 - up), 1.0]
            } else {
                [0.05, 0.04, 0.03]
            }
        })
        .collect();
    Environment::from_image(&Image { width: w, height: h, pixels }, 1.0, 20.0).unwrap().0
}

/// A diffuse ground quad with a glossy panel hovering over it (it casts a
/// shadow and hides part of the sky), seen from above; no emitters.
fn ground_scene() -> Scene {
    let quad = |c: [Vec3; 4], material: u32| {
        [[c[0], c[1], c[2]], [c[0], c[2], c[3]]].map(|p| Triangle { p, uv: [Vec2::ZERO; 3], material, prim: material, normals: None, tangents: None })
    };
    let mut tris = Vec::new();
    tris.extend(quad([Vec3::new(-3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, -3.0), Vec3::new(-3.0, 0.0, -3.0)], 0));
    tris.extend(quad([Vec3::new(-0.6, 0.5, 0.6), Vec3::new(0.6, 0.7, 0.6), Vec3::new(0.6, 0.7, -0.6), Vec3::new(-0.6, 0.5, -0.6)], 1));
    let diffuse = Material { base_color: Vec4::new(0.7, 0.6, 0.5, 1.0), metallic: 0.0, roughness: 1.0, double_sided: true, ..Material::default() };
    let glossy = Material { base_color: Vec4::new(0.9, 0.9, 0.9, 1.0), metallic: 0.0, roughness: 0.35, double_sided: true, ..Material::default() };
    let pos = Vec3::new(0.0, 3.0, 3.5);
    let forward = (Vec3::ZERO - pos).normalize();
    let up = forward.cross(Vec3::Y).cross(forward).normalize() * -1.0;
    let camera = Camera { position: pos, forward, up: if up.y < 0.0 { -up } else { up }, yfov: 0.9, aspect: None };
    Scene::new("ground".into(), tris, vec![diffuse, glossy], vec![], Some(camera), vec![]).unwrap().with_environment(sky())
}

fn image_mean(scene: &Scene, method: Method, samples: Vec<(Technique, u32)>, spp: u32) -> (f64, f64) {
    let s = Settings { seed: 5, samples, ..Settings::new(24, 24, spp, method) };
    let img = Integrator::new(scene).render(&s).unwrap();
    let n = img.mean.len() as f64;
    let m = img.mean.iter().map(|c| (c.x + c.y + c.z) / 3.0).sum::<f64>() / n;
    let v = img.var_of_mean.iter().map(|c| (c.x + c.y + c.z) / 9.0).sum::<f64>() / (n * n);
    (m, v)
}

#[test]
fn every_method_estimates_the_same_image_under_the_environment() {
    let scene = ground_scene();
    let set = vec![(Technique::Bsdf, 1), (Technique::Env, 1)];
    let (want, var_want) = image_mean(&scene, Method::Optimal, set.clone(), 64);
    assert!(want > 0.1, "the sky lights the ground: {want}");
    for (method, spp) in [(Method::Single(Technique::Bsdf), 256), (Method::Single(Technique::Env), 128), (Method::Balance, 64), (Method::Power, 64)] {
        let (m, v) = image_mean(&scene, method, set.clone(), spp);
        let z = (m - want) / (v + var_want).sqrt();
        assert!(z.abs() < 4.5, "{}: image mean {m} against optimal's {want} (z = {z:.2})", method.name());
    }
}

#[test]
fn weights_sum_to_one_per_camera_sample_with_env_records() {
    let scene = ground_scene();
    let it = Integrator::new(&scene);
    let set = omis::mis::TechniqueSet::new(vec![(Technique::Bsdf, 1), (Technique::Env, 2), (Technique::Light(omis::mis::Selection::Uniform), 1)]).unwrap();
    let counts = set.counts();
    let s = Settings { seed: 2, samples: set.techniques.clone(), ..Settings::new(16, 16, 4, Method::Optimal) };
    let (mut escaped, mut env_hits) = (0, 0);
    for py in 0..16 {
        for px in 0..16 {
            for sample in 0..4 {
                let mut total = 0.0;
                it.camera_sample(&s, &set, px, py, sample, &mut |r| {
                    let sw = r.s(&counts);
                    total += (0..set.len()).map(|k| counts[k] * sw * r.p[k]).sum::<f64>() / set.total_samples() as f64;
                    if r.f != glam::DVec3::ZERO {
                        // A record that reaches the sky has env density and no light density.
                        assert!(r.p[1] > 0.0 && r.p[2] == 0.0, "{r:?}");
                        env_hits += (r.technique == 1) as u32;
                        escaped += (r.technique == 0) as u32;
                    }
                });
                assert!((total - 1.0).abs() < 1e-9, "Σ_k n_k W_k over a camera sample's records / Σn = {total}");
            }
        }
    }
    assert!(escaped > 50 && env_hits > 100, "BSDF rays that escaped {escaped}, env samples that arrived {env_hits}");
}

/// With the same seed the GPU and the CPU reference use the same random
/// numbers: under the environment, with env among the techniques or not,
/// every 4×4 block agrees within 2 % + half the CPU's noise (as tests/gpu.rs
/// on the Cornell box; f32 against f64 flips a few decisions).
#[test]
fn gpu_matches_the_cpu_reference_under_the_environment() {
    let g = common::gpu();
    let scene = ground_scene();
    let bsdf_env = vec![(Technique::Bsdf, 1), (Technique::Env, 1)];
    let cases = [
        (Method::Optimal, bsdf_env.clone()),
        (Method::Power, bsdf_env.clone()),
        (Method::Balance, vec![(Technique::Bsdf, 2), (Technique::Env, 1)]),
        (Method::Single(Technique::Env), bsdf_env.clone()),
        (Method::Single(Technique::Bsdf), bsdf_env.clone()),
        (Method::OptimalProgressive, bsdf_env),
    ];
    // The adapter's choice (geometry in the kernel on lavapipe: its any-hit
    // test must let the ground occlude rays to the sky), the BVH, and ray
    // queries where the adapter has them (tests/ray_query.rs makes them
    // mandatory in CI).
    let mut tracings = vec![None, Some(omis::gpu::plan::Tracing::Bvh)];
    if g.ctx.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
        tracings.push(Some(omis::gpu::plan::Tracing::RayQuery));
    }
    for tracing in tracings {
        let r = omis::render::Renderer::with_tuning(&g.ctx, &g.pass, &scene, &omis::gpu::plan::Tuning { tracing, ..Default::default() }).unwrap();
        for (m, samples) in cases.clone() {
            let s = Settings { seed: 3, samples, ..Settings::new(32, 32, 16, m) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            let cpu = omis::reference::render(&scene, &s).unwrap();
            let (worst, cm) = common::block_gap(&img, &cpu, 0.02, 0.5);
            assert!(worst <= 1.0, "{} ({tracing:?}): GPU and CPU differ by {worst:.2}× the tolerance", m.name());
            assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
            assert!(cm.iter().sum::<f64>() > 1.0, "the sky lights the image");
        }
    }
}

/// A scene without a map: env samples fail on both sides, misses are black.
#[test]
fn env_without_a_map_fails_its_samples_on_the_gpu_too() {
    let g = common::gpu();
    let mut scene = ground_scene();
    scene.environment = None;
    let scene = common::with_light(scene, 5.0);
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings {
        seed: 4,
        samples: vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::LIGHT_POWER, 1)],
        ..Settings::new(16, 16, 8, Method::Optimal)
    };
    let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
    let cpu = omis::reference::render(&scene, &s).unwrap();
    let (gs, cs): (f64, f64) = (img.pixels.iter().flatten().map(|&c| c as f64).sum(), cpu.mean.iter().map(|c| c.x + c.y + c.z).sum());
    assert!(gs > 0.0 && (gs - cs).abs() < 0.02 * cs, "GPU {gs} against CPU {cs}");
}

/// On the GPU too, Σ W_k / M estimates ∫ p_k = 1 for bsdf, env and a light
/// technique under the environment (misses, escapes, occluded env samples).
#[test]
fn gpu_sum_w_estimates_one_with_env_records() {
    use omis::pixel_layout::{optimal_sums, PixelLayout};
    let g = common::gpu();
    let scene = common::with_light(ground_scene(), 3.0);
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings {
        seed: 8,
        samples: vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::LIGHT_POWER, 1)],
        ..Settings::new(16, 16, 256, Method::Optimal)
    };
    let mut p = r.start(&s).unwrap();
    p.step(s.spp).unwrap();
    let sums = p.sums().unwrap();
    let st = PixelLayout::direct(omis::settings::Estimator::Optimal, 3).sums_stride();
    for k in 0..3 {
        let mut mean = 0.0;
        for px in 0..256 {
            let v: Vec<f64> = sums[px * st..(px + 1) * st].iter().map(|&x| x as f64).collect();
            let o = optimal_sums(&v, &[1.0; 3]);
            mean += o.sum_w[k] / o.count / 256.0;
        }
        assert!((mean - 1.0).abs() < 0.02, "technique {k}: mean ΣW/M = {mean}");
    }
}

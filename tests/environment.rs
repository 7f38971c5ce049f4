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
    let quad = |c: [Vec3; 4], material: u32| [[c[0], c[1], c[2]], [c[0], c[2], c[3]]].map(|p| Triangle { p, uv: [Vec2::ZERO; 3], material, prim: material });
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

#[test]
fn the_gpu_refuses_env_until_it_has_the_map() {
    let g = omis::gpu::GpuContext::new(&omis::gpu::AdapterChoice::default()).unwrap();
    let pl = omis::gpu::Pipelines::new(&g).unwrap();
    let scene = ground_scene();
    let r = omis::render::Renderer::new(&g, &pl, &scene).unwrap();
    let s = Settings { samples: vec![(Technique::Bsdf, 1), (Technique::Env, 1)], ..Settings::new(8, 8, 1, Method::Optimal) };
    let e = r.render(&s, &mut |_, _| {}).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("env technique") && !e.contains('\n'), "{e}");
}

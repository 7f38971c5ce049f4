//! Overlapping emitters (issue 43, item 1): every technique estimates the
//! same integral where emitters coincide — a light sample counts only
//! where its emitter is the first surface toward it, coincident surfaces
//! decided by the lower triangle index, as BSDF rays decide them. Floors
//! under coincident, half-overlapping, nested, touching and 1 mm apart
//! emitters of different colours; every method and technique alone on the
//! GPU, and the CPU reference, agree per colour channel.

use crate::common::gpu;
use glam::{Vec2, Vec3, Vec4};
use omis::mis::{Selection, Technique};
use omis::render::Renderer;
use omis::scene::{Camera, Material, Scene};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;

/// A one-sided square light at height y facing down, centre (x, z), half side h.
fn light(x: f32, y: f32, z: f32, h: f32, material: u32, prim: u32) -> Vec<Triangle> {
    let p = |dx: f32, dz: f32| Vec3::new(x + dx * h, y, z + dz * h);
    let (a, b, c, d) = (p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0));
    let t = |p: [Vec3; 3]| Triangle { p, uv: [Vec2::ZERO; 3], material, prim, normals: None, tangents: None };
    // Counter-clockwise seen from below: the front faces −y.
    vec![t([a, b, c]), t([a, c, d])]
}

fn scene(name: &str, lights: &[(f32, f32, f32, f32, u32)]) -> Scene {
    let floor = Material { base_color: Vec4::new(0.8, 0.8, 0.8, 1.0), specular: 0.0, metallic: 0.0, ..Material::default() };
    let lit = |c: Vec3| Material { base_color: Vec4::ZERO, emissive: c, specular: 0.0, metallic: 0.0, ..Material::default() };
    let mats = vec![floor, lit(Vec3::new(4.0, 0.0, 0.0)), lit(Vec3::new(0.0, 4.0, 0.0)), lit(Vec3::new(0.0, 0.0, 4.0))];
    let mut tris = Vec::new();
    let f = |x: f32, z: f32| Vec3::new(x, 0.0, z);
    let t = |p: [Vec3; 3]| Triangle { p, uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: None, tangents: None };
    tris.push(t([f(-3.0, -3.0), f(-3.0, 3.0), f(3.0, 3.0)]));
    tris.push(t([f(-3.0, -3.0), f(3.0, 3.0), f(3.0, -3.0)]));
    for (k, &(x, y, z, h, m)) in lights.iter().enumerate() {
        tris.extend(light(x, y, z, h, m, 1 + k as u32));
    }
    let eye = Vec3::new(0.0, 2.2, 2.6);
    let forward = (Vec3::new(0.0, 0.0, 0.0) - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let camera = Camera { position: eye, forward, up: right.cross(forward), yfov: 0.9, aspect: None };
    Scene::new(name.into(), tris, mats, vec![], Some(camera), vec![]).unwrap()
}

fn cases() -> Vec<(Scene, bool)> {
    vec![
        (scene("coincident", &[(0.0, 0.6, 0.0, 0.2, 1), (0.0, 0.6, 0.0, 0.2, 2)]), true),
        (scene("half overlap", &[(0.0, 0.6, 0.0, 0.2, 1), (0.2, 0.6, 0.1, 0.3, 2)]), true),
        (scene("nested", &[(0.0, 0.6, 0.0, 0.4, 1), (0.1, 0.6, 0.0, 0.1, 3)]), true),
        (scene("touching", &[(0.0, 0.6, 0.0, 0.2, 1), (0.4, 0.6, 0.0, 0.2, 2)]), false),
        (scene("1 mm apart", &[(0.0, 0.6, 0.0, 0.2, 1), (0.1, 0.601, 0.0, 0.2, 2)]), false),
    ]
}

/// Per channel: the image's mean over seeds, and its standard error.
fn channel_means(r: &Renderer, m: Method, samples: &[(Technique, u32)], seeds: u32, spp: u32) -> [(f64, f64); 3] {
    let sums: Vec<[f64; 3]> = (0..seeds)
        .map(|seed| {
            let mut s = Settings { seed: 100 + seed, ..Settings::new(32, 24, spp, m) };
            if !samples.is_empty() {
                s.samples = samples.to_vec();
            }
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            let n = img.pixels.len() as f64;
            [0, 1, 2].map(|c| img.pixels.iter().map(|p| p[c] as f64).sum::<f64>() / n)
        })
        .collect();
    [0, 1, 2].map(|c| mean_and_error(&sums.iter().map(|s| s[c]).collect::<Vec<_>>()))
}

/// The mean of independent estimates and its standard error.
fn mean_and_error(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
}

#[test]
fn every_technique_agrees_where_emitters_overlap() {
    let g = gpu();
    let light = |s| Technique::Light(s);
    let both = |t| vec![(Technique::Bsdf, 1), (t, 1)];
    let runs: Vec<(Method, Vec<(Technique, u32)>)> = vec![
        (Method::Single(Technique::Bsdf), vec![]),
        (Method::Single(light(Selection::Uniform)), vec![]),
        (Method::Single(light(Selection::Power)), vec![]),
        (Method::Single(light(Selection::Trained)), vec![]),
        (Method::Single(light(Selection::Bvh)), vec![]),
        (Method::Single(light(Selection::BvhTrained)), vec![]),
        (Method::Single(Technique::LightSolidAngle(Selection::Uniform)), vec![]),
        (Method::Power, both(light(Selection::Uniform))),
        (Method::Optimal, both(light(Selection::Power))),
    ];
    let mut failures = Vec::new();
    for (s, overlapping) in cases() {
        assert_eq!(!s.overlapping_emitters.is_empty(), overlapping, "{}: {:?}", s.name, s.overlapping_emitters);
        assert_eq!(s.warnings.iter().any(|w| w.contains("overlap in one plane")), overlapping, "{}: {:?}", s.name, s.warnings);
        let r = Renderer::new(&g.ctx, &g.pass, &s).unwrap();
        // The reference: power heuristic, BSDF + solid-angle light sampling, many samples.
        // Standard errors from 16 seeds (4 seeds' estimates of σ are off by
        // ±40 %, enough to call noise a 1 % bias).
        let want = channel_means(&r, Method::Power, &both(Technique::LightSolidAngle(Selection::Power)), 16, 128);
        for (m, samples) in &runs {
            let got = channel_means(&r, *m, samples, 16, 32);
            for c in 0..3 {
                let (w, we) = want[c];
                let (v, ve) = got[c];
                let line = format!("{} {} {samples:?} channel {c}: {v:.5} ± {ve:.5} against {w:.5} ± {we:.5}", s.name, m.name());
                eprintln!("{line}");
                if (v - w).abs() > 5.0 * (ve * ve + we * we).sqrt() + 0.01 * w.abs() + 1e-5 {
                    failures.push(line);
                }
            }
        }
        // The CPU reference applies the same rule: BSDF sampling, light
        // sampling and the power heuristic over several seeds.
        let cpu_runs: [(Method, Vec<(Technique, u32)>); 3] =
            [(Method::Single(Technique::Bsdf), vec![]), (Method::Single(light(Selection::Uniform)), vec![]), (Method::Power, both(light(Selection::Power)))];
        for (m, samples) in &cpu_runs {
            let per_seed: Vec<[f64; 3]> = (0..16)
                .map(|seed| {
                    let mut cs = Settings { seed: 300 + seed, ..Settings::new(32, 24, 16, *m) };
                    if !samples.is_empty() {
                        cs.samples = samples.clone();
                    }
                    let cpu = omis::reference::render(&s, &cs).unwrap();
                    let n = cpu.mean.len() as f64;
                    [0, 1, 2].map(|c| cpu.mean.iter().map(|p| p[c]).sum::<f64>() / n)
                })
                .collect();
            for c in 0..3 {
                let (v, se) = mean_and_error(&per_seed.iter().map(|p| p[c]).collect::<Vec<_>>());
                let (w, we) = want[c];
                let line = format!("{} CPU {} channel {c}: {v:.5} ± {se:.5} against {w:.5}", s.name, m.name());
                eprintln!("{line}");
                if (v - w).abs() > 5.0 * (se * se + we * we).sqrt() + 0.01 * w.abs() + 1e-5 {
                    failures.push(line);
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} disagreements:\n{}", failures.len(), failures.join("\n"));
}

/// Per pixel (R, G, B summed): the mean over seeds and the variance of one
/// render.
fn pixel_stats(r: &Renderer, s: &Settings, seeds: u32) -> (Vec<f64>, Vec<f64>) {
    let imgs: Vec<Vec<f64>> = (0..seeds)
        .map(|k| {
            let (img, _) = r.render(&Settings { seed: 7 + k, ..s.clone() }, &mut |_, _| {}).unwrap();
            img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64).collect()
        })
        .collect();
    let n = seeds as f64;
    let mean: Vec<f64> = (0..imgs[0].len()).map(|i| imgs.iter().map(|m| m[i]).sum::<f64>() / n).collect();
    let var = (0..imgs[0].len()).map(|i| imgs.iter().map(|m| (m[i] - mean[i]).powi(2)).sum::<f64>() / (n - 1.0)).collect();
    (mean, var)
}

/// The hall: 99,856 lights at 12 cm pitch, up to 30 cm wide, so
/// that neighbours overlap. The default method (optimal, bsdf +
/// light-bvh-trained) and power with bsdf + light-uniform converge to the
/// same image, and the default is no noisier (issue 43 measured it 4×
/// noisier before the tie-break rule). benches/overlap_hall.py is the
/// full-size figure.
#[test]
fn the_overlapping_hall_renders_alike_with_every_method() {
    let g = gpu();
    let dir = std::env::temp_dir().join(format!("omis-overlap-hall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("hall.gltf");
    let (text, bin) = omis::generate::hall::hall("hall.bin", 99_856, false, Some(0.3));
    std::fs::write(&path, text).unwrap();
    std::fs::write(dir.join("hall.bin"), bin).unwrap();
    let scene = Scene::load(Some(&path)).unwrap();
    assert!(scene.overlapping_emitters.len() > 100_000, "{}", scene.overlapping_emitters.len());
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let default = Settings { samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(48, 32, 32, Method::Optimal) };
    let mut power = Settings::new(48, 32, 32, Method::Power);
    power.samples = vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Uniform), 1)];
    let (md, vd) = pixel_stats(&r, &default, 8);
    let (mp, vp) = pixel_stats(&r, &power, 8);
    let n = md.len() as f64;
    let (sd, sp) = (md.iter().sum::<f64>() / n, mp.iter().sum::<f64>() / n);
    // The image means' standard errors from the per-pixel variances (pixels independent).
    let se = ((vd.iter().sum::<f64>() + vp.iter().sum::<f64>()) / 8.0).sqrt() / n;
    let (nd, np) = (vd.iter().sum::<f64>() / n, vp.iter().sum::<f64>() / n);
    eprintln!("hall: default mean {sd:.5}, power {sp:.5} (± {se:.5}); per-pixel variance {nd:.3e} against {np:.3e}");
    assert!((sd - sp).abs() < 5.0 * se + 0.01 * sp, "means differ: {sd} against {sp} ± {se}");
    assert!(nd <= 1.2 * np, "the default is noisier: variance {nd:.3e} against {np:.3e}");
    std::fs::remove_dir_all(&dir).ok();
}

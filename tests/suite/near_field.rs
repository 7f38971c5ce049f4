//! Near-contact light (issue 33): a small one-sided square 1 cm under a
//! diffuse ceiling, facing it, 30 m from the origin (so a ray offset
//! relative to the scene's size would be a third of the gap). Every
//! method must converge to the exact answer: each pixel's radiance is
//! ρ/π · E(x), E from Lambert's formula for a polygonal luminaire,
//! averaged over the pixel by stratified camera rays.

use crate::common::gpu;
use glam::{DVec2, DVec3, Vec2, Vec3, Vec4};
use omis::mis::{Selection, Technique};
use omis::reference;
use omis::render::Renderer;
use omis::scene::{Camera, Material, Scene};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;

const CENTRE: DVec3 = DVec3::new(30.0, 4.0, 30.0);
const GAP: f64 = 0.01;
const HALF: f64 = 0.05;
const RHO: f64 = 0.8;
const LE: f64 = 1.0;
const W: u32 = 32;
const H: u32 = 24;

fn tri(p: [DVec3; 3], material: u32, prim: u32, front: DVec3) -> Triangle {
    let p = p.map(|v| v.as_vec3());
    let flip = (p[1] - p[0]).cross(p[2] - p[0]).as_dvec3().dot(front) < 0.0;
    let p = if flip { [p[0], p[2], p[1]] } else { p };
    Triangle { p, uv: [Vec2::ZERO; 3], material, prim, normals: None, tangents: None }
}

/// The light's corners (counter-clockwise seen from above).
fn light_corners() -> [DVec3; 4] {
    let y = CENTRE.y - GAP;
    [(-HALF, -HALF), (HALF, -HALF), (HALF, HALF), (-HALF, HALF)].map(|(dx, dz)| DVec3::new(CENTRE.x + dx, y, CENTRE.z + dz))
}

fn scene() -> Scene {
    let ceiling = Material { base_color: Vec4::new(RHO as f32, RHO as f32, RHO as f32, 1.0), specular: 0.0, metallic: 0.0, ..Material::default() };
    let light = Material { base_color: Vec4::ZERO, emissive: Vec3::splat(LE as f32), specular: 0.0, metallic: 0.0, ..Material::default() };
    let c = |dx: f64, dz: f64| DVec3::new(CENTRE.x + dx, CENTRE.y, CENTRE.z + dz);
    let (a, b, cc, d) = (c(-2.0, -2.0), c(2.0, -2.0), c(2.0, 2.0), c(-2.0, 2.0));
    let l = light_corners();
    let tris = vec![
        tri([a, b, cc], 0, 0, -DVec3::Y),
        tri([a, cc, d], 0, 0, -DVec3::Y),
        tri([l[0], l[1], l[2]], 1, 1, DVec3::Y),
        tri([l[0], l[2], l[3]], 1, 1, DVec3::Y),
    ];
    let eye = CENTRE + DVec3::new(-0.1, -0.12, -0.01);
    let forward = (CENTRE + DVec3::new(0.02, 0.0, 0.0) - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let camera = Camera { position: eye.as_vec3(), forward: forward.as_vec3(), up: right.cross(forward).as_vec3(), yfov: 0.9, aspect: None };
    Scene::new("near-field".into(), tris, vec![ceiling, light], vec![], Some(camera), vec![]).unwrap()
}

/// Irradiance at x (normal n) from the uniformly emitting polygon `p`
/// (Lambert): E = Le / 2 · |Σ_i acos(v_i · v_i+1) (v_i × v_i+1)/|v_i × v_i+1| · n|.
fn polygon_irradiance(x: DVec3, n: DVec3, p: &[DVec3]) -> f64 {
    let mut s = 0.0;
    for i in 0..p.len() {
        let (a, b) = ((p[i] - x).normalize(), (p[(i + 1) % p.len()] - x).normalize());
        let c = a.cross(b);
        s += a.dot(b).clamp(-1.0, 1.0).acos() * c.normalize().dot(n);
    }
    LE * 0.5 * s.abs()
}

/// The exact image: per pixel the mean over 16 × 16 stratified rays of the
/// radiance they see (the light's back is black).
fn exact(scene: &Scene) -> Vec<f64> {
    let l = light_corners();
    let mut img = vec![0.0; (W * H) as usize];
    let k = 16;
    for py in 0..H {
        for px in 0..W {
            let mut s = 0.0;
            for j in 0..k * k {
                let jit = DVec2::new(((j % k) as f64 + 0.5) / k as f64, ((j / k) as f64 + 0.5) / k as f64);
                let (o, d) = reference::shading::camera_ray(scene, W, H, px, py, jit);
                if d.y <= 0.0 {
                    continue;
                }
                // The light's plane first: its back hides the ceiling.
                let tl = (l[0].y - o.y) / d.y;
                let hl = o + d * tl;
                if (hl.x - CENTRE.x).abs() <= HALF && (hl.z - CENTRE.z).abs() <= HALF {
                    continue;
                }
                let x = o + d * ((CENTRE.y - o.y) / d.y);
                if (x.x - CENTRE.x).abs() > 2.0 || (x.z - CENTRE.z).abs() > 2.0 {
                    continue;
                }
                s += RHO / std::f64::consts::PI * polygon_irradiance(x, -DVec3::Y, &l);
            }
            img[(py * W + px) as usize] = s / (k * k) as f64;
        }
    }
    img
}

/// The mean of `ratios` and its standard error.
fn mean_se(ratios: &[f64]) -> (f64, f64) {
    let n = ratios.len() as f64;
    let mean = ratios.iter().sum::<f64>() / n;
    (mean, (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
}

/// Every method converges to the exact image: the image's sum over six
/// seeds within 4 standard errors + 0.5 % (GPU), and the CPU reference's
/// for the power heuristic. Measured (32 × 24, 6 × 1024 spp, lavapipe)
/// with the old offset of 1e-4 × the scene's size (3.2 mm of the 1 cm
/// gap): power 0.9746 ± 0.0013, optimal 0.9621 ± 0.0016, BSDF alone
/// 0.8495 ± 0.0022 (the light sampled alone: 0.994 ± 0.006, unaffected);
/// with `util::geometry::ray_offset`: 1.0005 ± 0.0015, 1.0001 ± 0.0020,
/// 1.0032 ± 0.0023. From 3.2 mm closer the light is not larger but more
/// edge-on for every ceiling point more than √2 × the gap beside it (a
/// planar source's solid angle A·h/(r² + h²)^{3/2} falls with h there).
#[test]
fn near_contact_light_matches_lamberts_formula() {
    let s = scene();
    let want = exact(&s);
    let total: f64 = want.iter().sum();
    assert!(total > 0.0);
    let g = gpu();
    let r = Renderer::new(&g.ctx, &g.pass, &s).unwrap();
    let light = Technique::Light(Selection::Power);
    let both = vec![(Technique::Bsdf, 1), (light, 1)];
    let runs = [
        (Method::Power, both.clone()),
        (Method::Optimal, both.clone()),
        (Method::Single(Technique::Bsdf), vec![]),
        (Method::Single(light), vec![]),
        (Method::Single(Technique::LightSolidAngle(Selection::Power)), vec![]),
    ];
    let settings = |m: Method, samples: &[(Technique, u32)], seed: u32, spp: u32| {
        let mut st = Settings { seed, ..Settings::new(W, H, spp, m) };
        if !samples.is_empty() {
            st.samples = samples.to_vec();
        }
        st
    };
    for (k, (m, samples)) in runs.into_iter().enumerate() {
        let ratios: Vec<f64> = (0..6u32)
            .map(|seed| {
                let (img, _) = r.render(&settings(m, &samples, 10 + 16 * k as u32 + seed, 1024), &mut |_, _| {}).unwrap();
                img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / total
            })
            .collect();
        let (mean, se) = mean_se(&ratios);
        eprintln!("{} {samples:?}: GPU / exact = {mean:.5} ± {se:.5}", m.name());
        assert!((mean - 1.0).abs() <= 4.0 * se + 5e-3, "{} {samples:?}: GPU / exact = {mean:.5} ± {se:.5} ({ratios:.4?})", m.name());
    }
    let ratios: Vec<f64> = (0..3u32)
        .map(|seed| {
            let cpu = reference::render(&s, &settings(Method::Power, &both, 200 + seed, 256)).unwrap();
            cpu.mean.iter().map(|v| v.x).sum::<f64>() / total
        })
        .collect();
    let (mean, se) = mean_se(&ratios);
    assert!((mean - 1.0).abs() <= 4.0 * se + 5e-3, "CPU power: {mean:.5} ± {se:.5} ({ratios:.4?})");
}

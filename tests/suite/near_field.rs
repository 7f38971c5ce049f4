//! Near-contact light (issues 33 and 43): a small one-sided square a
//! centimetre or a millimetre under a diffuse ceiling, facing it or tilted
//! 30° away from it about its nearest edge, the ceiling one 40 m triangle
//! or a grid of 1 m tiles, at the origin, 15 m and 1.7 km from it. Every
//! technique and method must converge to the exact answer: each pixel's
//! radiance is ρ/π · E(x), E from Lambert's formula for a polygonal
//! luminaire, averaged over the pixel by stratified camera rays. The camera
//! looks at the ceiling across one edge of the light from a distance of 20
//! gaps, where a ray origin off the ceiling by a fraction of the gap shows
//! (a BSDF ray from 2.4 % of the gap closer sees the light more edge-on:
//! 2.7 % dark, issue 43).

use crate::common::gpu;
use glam::{DVec2, DVec3, Vec2, Vec3, Vec4};
use omis::gpu::plan::{Tracing, Tuning};
use omis::mis::{Selection, Technique};
use omis::reference;
use omis::render::Renderer;
use omis::scene::{Camera, Material, Scene};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;

const RHO: f64 = 0.8;
const LE: f64 = 1.0;
const W: u32 = 24;
const H: u32 = 16;

/// One case: where, how far, how the light is turned, what the ceiling is.
#[derive(Clone, Copy, Debug)]
struct Case {
    /// The ceiling's centre (the light's nearest edge is under it).
    centre: DVec3,
    gap: f64,
    /// The light's tilt away from the ceiling about its nearest edge (rad).
    tilt: f64,
    /// The ceiling as 1 m tiles (else one 40 m triangle).
    tiles: bool,
}

/// Half the light's side: 5 gaps (the view is 25 gaps wide).
fn half(c: &Case) -> f64 {
    5.0 * c.gap
}

fn tri(p: [DVec3; 3], material: u32, prim: u32, front: DVec3) -> Triangle {
    let p = p.map(|v| v.as_vec3());
    let flip = (p[1] - p[0]).cross(p[2] - p[0]).as_dvec3().dot(front) < 0.0;
    let p = if flip { [p[0], p[2], p[1]] } else { p };
    Triangle { p, uv: [Vec2::ZERO; 3], material, prim, normals: None, tangents: None }
}

/// The light's corners: a square spanning x ∈ [cx − 2 half(c), cx], its edge
/// nearest the ceiling along x at z = cz + half(c), `gap` below it; the rest
/// toward −z, turned down by the tilt (its front, up, then leans toward +z,
/// so the ceiling beside the edge x = cx stays in front of it).
fn light_corners(c: &Case) -> [DVec3; 4] {
    let y = c.centre.y - c.gap;
    let (s, co) = c.tilt.sin_cos();
    let far = DVec3::new(0.0, -2.0 * half(c) * s, -2.0 * half(c) * co);
    let a = DVec3::new(c.centre.x, y, c.centre.z + half(c));
    let b = DVec3::new(c.centre.x - 2.0 * half(c), y, c.centre.z + half(c));
    [a, b, b + far, a + far]
}

fn scene(c: &Case) -> Scene {
    let ceiling = Material { base_color: Vec4::new(RHO as f32, RHO as f32, RHO as f32, 1.0), specular: 0.0, metallic: 0.0, ..Material::default() };
    let light = Material { base_color: Vec4::ZERO, emissive: Vec3::splat(LE as f32), specular: 0.0, metallic: 0.0, ..Material::default() };
    let at = |dx: f64, dz: f64| DVec3::new(c.centre.x + dx, c.centre.y, c.centre.z + dz);
    let mut tris = Vec::new();
    if c.tiles {
        // Tile corners on whole metres from the centre: edges run under the light.
        for i in -5..5 {
            for j in -5..5 {
                let (x, z) = (i as f64, j as f64);
                let (a, b, cc, d) = (at(x, z), at(x + 1.0, z), at(x + 1.0, z + 1.0), at(x, z + 1.0));
                tris.push(tri([a, b, cc], 0, 0, -DVec3::Y));
                tris.push(tri([a, cc, d], 0, 0, -DVec3::Y));
            }
        }
    } else {
        tris.push(tri([at(-10.0, -10.0), at(30.0, -10.0), at(-10.0, 30.0)], 0, 0, -DVec3::Y));
    }
    // The light's front faces the ceiling (its normal up, turned by the tilt).
    let l = light_corners(c);
    let up = (l[1] - l[0]).cross(l[3] - l[0]).normalize();
    let up = if up.y < 0.0 { -up } else { up };
    tris.push(tri([l[0], l[1], l[2]], 1, 1, up));
    tris.push(tri([l[0], l[2], l[3]], 1, 1, up));
    // From below and beside the light (+x), 20 gaps away, looking at the
    // ceiling beside the edge x = cx, 5 gaps from the nearest corner.
    let g = c.gap;
    let target = c.centre + DVec3::new(2.0 * g, 0.0, half(c) - 5.0 * g);
    let eye = target + DVec3::new(12.0 * g, -14.0 * g, 0.3 * g);
    let forward = (target - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let camera = Camera { position: eye.as_vec3(), forward: forward.as_vec3(), up: right.cross(forward).as_vec3(), yfov: 0.8, aspect: None };
    Scene::new("near-field".into(), tris, vec![ceiling, light], vec![], Some(camera), vec![]).unwrap()
}

/// Irradiance at x (normal n) from the uniformly emitting polygon `p`
/// (Lambert): E = Le / 2 · |Σ_i acos(v_i · v_i+1) (v_i × v_i+1)/|v_i × v_i+1| · n|,
/// 0 behind the polygon's front (`front`: its normal).
fn polygon_irradiance(x: DVec3, n: DVec3, p: &[DVec3], front: DVec3) -> f64 {
    if (x - p[0]).dot(front) <= 0.0 {
        return 0.0;
    }
    let mut s = 0.0;
    for i in 0..p.len() {
        let (a, b) = ((p[i] - x).normalize(), (p[(i + 1) % p.len()] - x).normalize());
        let c = a.cross(b);
        s += a.dot(b).clamp(-1.0, 1.0).acos() * c.normalize().dot(n);
    }
    LE * 0.5 * s.abs()
}

/// Möller–Trumbore in f64 (either side), t > 0.
fn hits(p: [DVec3; 3], o: DVec3, d: DVec3) -> bool {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    let tv = o - p[0];
    let u = tv.dot(pv) / det;
    let qv = tv.cross(e1);
    let v = d.dot(qv) / det;
    det != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(qv) / det > 0.0
}

/// The exact image: per pixel the mean over 16 × 16 stratified rays of the
/// radiance they see (the light's back is black and hides the ceiling). The
/// light's corners are its triangles' f32 vertices, as the renderer sees them.
fn exact(scene: &Scene, c: &Case) -> Vec<f64> {
    let lt: Vec<[DVec3; 3]> = scene.triangles.iter().filter(|t| t.material == 1).map(|t| t.p.map(|v| v.as_dvec3())).collect();
    let q = light_corners(c).map(|v| v.as_vec3().as_dvec3());
    let front = (q[1] - q[0]).cross(q[2] - q[0]).normalize();
    let front = if front.y < 0.0 { -front } else { front };
    let ceiling_y = scene.triangles.iter().find(|t| t.material == 0).unwrap().p[0].y as f64;
    let mut img = vec![0.0; (W * H) as usize];
    let k = 16;
    for py in 0..H {
        for px in 0..W {
            let mut s = 0.0;
            for j in 0..k * k {
                let jit = DVec2::new(((j % k) as f64 + 0.5) / k as f64, ((j / k) as f64 + 0.5) / k as f64);
                let (o, d) = omis::mis::shading::camera_ray(scene, W, H, px, py, jit);
                if d.y <= 0.0 || lt.iter().any(|t| hits(*t, o, d)) {
                    continue;
                }
                let x = o + d * ((ceiling_y - o.y) / d.y);
                s += RHO / std::f64::consts::PI * polygon_irradiance(x, -DVec3::Y, &q, front);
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

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for centre in [DVec3::ZERO, DVec3::new(15.0, 0.0, 0.0), DVec3::new(1000.0, 1000.0, 1000.0)] {
        for gap in [0.01, 0.001] {
            for tilt in [0.0, 30f64.to_radians()] {
                for tiles in [false, true] {
                    v.push(Case { centre, gap, tilt, tiles });
                }
            }
        }
    }
    v
}

/// Every technique and method against the exact image, in every case (the
/// image's sum over seeds within 4 standard errors + 0.3 %), traced through
/// the BVH; the triangles in the kernel (baked) too for the 40 m triangle.
/// With the old offset of 16 ε × (|p0| + |e1| + |e2|) the BSDF technique
/// was 2.7 % dark under a 0.5 m light 1 cm from the 40 m triangle; with the
/// point's own float error (0 on a plane parallel to two axes) and traces
/// skipping the triangle a ray leaves: see docs/performance.md.
#[test]
fn near_contact_light_matches_lamberts_formula() {
    let g = gpu();
    let light = |s| Technique::Light(s);
    let both = vec![(Technique::Bsdf, 1), (light(Selection::Power), 1)];
    let mut runs: Vec<(Method, Vec<(Technique, u32)>)> =
        vec![(Method::Power, both.clone()), (Method::Optimal, both.clone()), (Method::Single(Technique::Bsdf), vec![])];
    for s in [Selection::Power, Selection::Uniform, Selection::Trained, Selection::Bvh, Selection::BvhTrained] {
        runs.push((Method::Single(light(s)), vec![]));
    }
    runs.push((Method::Single(Technique::LightSolidAngle(Selection::Power)), vec![]));
    let settings = |m: Method, samples: &[(Technique, u32)], seed: u32, spp: u32| {
        let mut st = Settings { seed, ..Settings::new(W, H, spp, m) };
        if !samples.is_empty() {
            st.samples = samples.to_vec();
        }
        st
    };
    // Per run name: every case's (mean, se) of GPU / exact, pooled at the end.
    let spp: u32 = std::env::var("OMIS_NEAR_FIELD_SPP").ok().and_then(|s| s.parse().ok()).unwrap_or(256);
    let mut pooled: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    let mut failures = Vec::new();
    let mut worst: f64 = 0.0;
    for (ci, c) in cases().iter().enumerate() {
        let s = scene(c);
        let want = exact(&s, c);
        let total: f64 = want.iter().sum();
        assert!(total > 0.0, "{c:?}");
        let mut tracings = vec![Some(Tracing::Bvh)];
        if !c.tiles {
            tracings.push(Some(Tracing::Kernel));
        }
        for tracing in tracings {
            let r = Renderer::with_tuning(&g.ctx, &g.pass, &s, &Tuning { tracing, ..Default::default() }).unwrap();
            for (k, (m, samples)) in runs.iter().enumerate() {
                // The baked kernel for the BSDF technique and the heuristics (its JIT is per scene).
                if tracing == Some(Tracing::Kernel) && k > 2 {
                    continue;
                }
                let ratios: Vec<f64> = (0..8u32)
                    .map(|seed| {
                        let (img, _) = r.render(&settings(*m, samples, 10 + 97 * ci as u32 + 16 * k as u32 + seed, spp), &mut |_, _| {}).unwrap();
                        img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / total
                    })
                    .collect();
                let (mean, se) = mean_se(&ratios);
                worst = worst.max((mean - 1.0).abs());
                let line = format!("{c:?} {tracing:?} {}: GPU / exact = {mean:.5} ± {se:.5}", m.name());
                eprintln!("{line}");
                pooled.entry(format!("{tracing:?} {}", m.name())).or_default().push((mean, se));
                // Area-sampled light techniques alone are heavy-tailed here (1/r² a
                // gap from the light): their per-case bound is looser; the pooled
                // one below is as tight as the others'.
                let area_light = matches!(m, Method::Single(Technique::Light(_)));
                let (k_se, slack) = if area_light { (6.0, 3e-2) } else { (4.0, 1e-2) };
                if (mean - 1.0).abs() > k_se * se + slack {
                    failures.push(line);
                }
            }
        }
        // The CPU reference (f64, the same offsets and skips) for the power heuristic.
        if ci % 3 == 0 {
            let ratios: Vec<f64> = (0..4u32)
                .map(|seed| {
                    let cpu = reference::render(&s, &settings(Method::Power, &both, 200 + seed, 64)).unwrap();
                    cpu.mean.iter().map(|v| v.x).sum::<f64>() / total
                })
                .collect();
            let (mean, se) = mean_se(&ratios);
            pooled.entry("CPU power".into()).or_default().push((mean, se));
            if (mean - 1.0).abs() > 4.0 * se + 1e-2 {
                failures.push(format!("{c:?} CPU power: {mean:.5} ± {se:.5} ({ratios:.4?})"));
            }
        }
    }
    // Pooled over the cases, a bias common to them (an offset's) stands out of the noise.
    for (name, v) in &pooled {
        let n = v.len() as f64;
        let mean = v.iter().map(|p| p.0).sum::<f64>() / n;
        let se = v.iter().map(|p| p.1 * p.1).sum::<f64>().sqrt() / n;
        let line = format!("pooled over {} cases, {name}: GPU / exact = {mean:.5} ± {se:.5}", v.len());
        eprintln!("{line}");
        if (mean - 1.0).abs() > 4.0 * se + 3e-3 {
            failures.push(line);
        }
    }
    eprintln!("worst |GPU / exact - 1| = {worst:.5}");
    assert!(failures.is_empty(), "{} of the runs off the exact image:\n{}", failures.len(), failures.join("\n"));
}

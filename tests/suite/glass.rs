//! Glass (KHR_materials_transmission, _ior, _volume; issue 48): answers
//! known exactly — the furnace with a lossless glass cube (solid and
//! thin-walled) at Le / (1 − ρ), a slab of absorbing glass against a white
//! sky at F + (1 − F)² a / (1 − F a) — on the CPU and the GPU, and GPU =
//! CPU on the Cornell box with glass, direct light and paths.

use super::path::METHODS;
use omis::generate::furnace::{furnace_with_glass, radiance};
use omis::generate::glass::cornell_glass_gltf;
use omis::generate::glass::slab_gltf;
use omis::mis::dielectric::fresnel;
use omis::reference;
use omis::scene::{load_gltf_slice, Environment, Scene};
use omis::settings::{Method, PathDepth, Settings};

pub fn glass_box() -> Scene {
    load_gltf_slice(cornell_glass_gltf().as_bytes(), "glass").unwrap()
}

fn glass_furnace(thin: bool) -> Scene {
    load_gltf_slice(furnace_with_glass(0.5, 0.5, Some((thin, 0.0))).as_bytes(), "glass furnace").unwrap()
}

/// Attenuation colour of the slab (its thickness is its attenuation distance).
const SLAB_COLOUR: [f32; 3] = [0.2, 0.5, 0.9];

/// The slab (`generate::glass::slab_gltf`) under a white sky.
fn slab() -> Scene {
    load_gltf_slice(slab_gltf(SLAB_COLOUR).as_bytes(), "slab").unwrap().with_environment(Environment::uniform_white(1.0, 0.0).unwrap())
}

/// The slab's radiance at normal incidence: reflected F, or through with
/// a = attenuation colour, every internal bounce included.
fn slab_radiance(channel: usize) -> f64 {
    let f = fresnel(1.0, 1.5);
    let a = SLAB_COLOUR[channel] as f64;
    f + (1.0 - f) * (1.0 - f) * a / (1.0 - f * a)
}

fn unbounded() -> PathDepth {
    PathDepth { max_depth: -1, ..PathDepth::default() }
}

/// The GPU image's mean of channel c.
fn gpu_mean(img: &omis::util::image::Image, c: usize) -> f64 {
    img.pixels.iter().map(|p| p[c] as f64).sum::<f64>() / img.pixels.len() as f64
}

/// Image mean per channel and its standard error.
fn channel_means(mean: &[glam::DVec3], var: &[glam::DVec3]) -> ([f64; 3], [f64; 3]) {
    let n = mean.len() as f64;
    let mut m = [0.0; 3];
    let mut s = [0.0; 3];
    for c in 0..3 {
        m[c] = mean.iter().map(|v| v[c]).sum::<f64>() / n;
        s[c] = (var.iter().map(|v| v[c]).sum::<f64>() / (n * n)).sqrt();
    }
    (m, s)
}

#[test]
fn cpu_glass_furnace_is_exact_for_every_method() {
    let want = radiance(0.5, 0.5, -1);
    for thin in [false, true] {
        let scene = glass_furnace(thin);
        for m in METHODS {
            let s = Settings { seed: 7, path: unbounded(), update_step: 4, ..Settings::new(8, 8, 64, Method::parse(m).unwrap()) };
            let img = reference::render(&scene, &s).unwrap();
            let (mean, sigma) = channel_means(&img.mean, &img.var_of_mean);
            for c in 0..3 {
                assert!(
                    (mean[c] - want).abs() <= 5.0 * sigma[c] + 2e-3 * want,
                    "thin {thin}, {m}: channel {c} mean {:.5} vs exact {want} (σ {:.2e})",
                    mean[c],
                    sigma[c]
                );
            }
        }
    }
}

#[test]
fn cpu_slab_attenuates_as_beer_lambert() {
    let scene = slab();
    for m in ["optimal", "balance"] {
        let s = Settings { seed: 3, path: unbounded(), ..Settings::new(8, 8, 256, Method::parse(m).unwrap()) };
        let img = reference::render(&scene, &s).unwrap();
        let (mean, sigma) = channel_means(&img.mean, &img.var_of_mean);
        for c in 0..3 {
            let want = slab_radiance(c);
            assert!((mean[c] - want).abs() <= 5.0 * sigma[c] + 1e-3, "{m}: channel {c} mean {:.5} vs exact {want:.5} (σ {:.2e})", mean[c], sigma[c]);
        }
    }
}

/// `gen-scene glass` writes the box; the loader reads its transmission,
/// ior and volume, and `omis info` lists them per material.
#[test]
fn the_glass_box_loads_and_info_lists_its_glass() {
    let scene = glass_box();
    let glassy: Vec<_> = scene.materials.iter().filter(|m| m.transmits()).collect();
    assert_eq!(glassy.len(), 2);
    assert!(glassy.iter().all(|m| m.has_volume() && m.ior == 1.5 && m.transmission == 1.0));
    let sigma = glassy[1].sigma();
    assert!((sigma.y - (-(0.8f32.ln()) / 0.4)).abs() < 1e-5 && glassy[0].sigma() == glam::Vec3::ZERO);
    let out = super::common::tmp("glass-box.gltf");
    let (code, _, err) = super::common::omis(&["gen-scene", "glass", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, info, err) = super::common::omis(&["info", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(info.contains("material 4: transmission 1, ior 1.5, smooth, volume (thickness 1)"), "{info}");
    assert!(
        info.contains("material 5: transmission 1, ior 1.5, rough (roughness 0.3, GGX), volume (thickness 1), attenuation (0.350, 0.800, 0.500) at 0.4"),
        "{info}"
    );
    assert!(!err.contains("transmission"), "no warning for what is rendered: {err}");
}

/// GPU: the furnace with a glass cube at Le / (1 − ρ) for every method,
/// solid and thin-walled.
#[test]
fn gpu_glass_furnace_is_exact_for_every_method() {
    let g = super::common::gpu();
    let want = radiance(0.5, 0.5, -1);
    for thin in [false, true] {
        let scene = glass_furnace(thin);
        let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        for m in METHODS {
            let s = Settings { seed: 5, path: unbounded(), update_step: 4, ..Settings::new(16, 16, 64, Method::parse(m).unwrap()) };
            let cpu = reference::render(&scene, &s).unwrap();
            let (_, sigma) = channel_means(&cpu.mean, &cpu.var_of_mean);
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "thin {thin}, {m}: a non-finite pixel");
            for c in 0..3 {
                let mean = gpu_mean(&img, c);
                assert!((mean - want).abs() <= 5.0 * sigma[c] + 2e-3 * want, "thin {thin}, {m}: GPU channel {c} mean {mean:.5} vs exact {want}");
            }
        }
    }
}

/// GPU: the slab's Beer–Lambert radiance per channel.
#[test]
fn gpu_slab_attenuates_as_beer_lambert() {
    let g = super::common::gpu();
    let scene = slab();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings { seed: 3, path: unbounded(), ..Settings::new(8, 8, 256, Method::Optimal) };
    let cpu = reference::render(&scene, &s).unwrap();
    let (_, sigma) = channel_means(&cpu.mean, &cpu.var_of_mean);
    let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
    for c in 0..3 {
        let mean = gpu_mean(&img, c);
        let want = slab_radiance(c);
        assert!((mean - want).abs() <= 5.0 * sigma[c] + 1e-3, "channel {c}: GPU mean {mean:.5} vs exact {want:.5}");
    }
}

/// GPU = CPU on the Cornell box with glass (same seeds, per 4×4 block):
/// direct light (the interface's own sample finds the light through and
/// in the glass), and paths at D = 5 for the heuristics and the optimal
/// estimators (one system per vertex and the shared one).
#[test]
fn gpu_matches_the_cpu_on_the_glass_box() {
    let d5 = PathDepth { max_depth: 5, ..PathDepth::default() };
    let shared = PathDepth { vertices: 1, ..d5 };
    let cases = [
        ("optimal", PathDepth::default()),
        ("balance", PathDepth::default()),
        ("balance", d5),
        ("optimal", d5),
        ("optimal-progressive", d5),
        ("optimal", shared),
    ];
    super::path::gpu_matches_cpu_per_block(&glass_box(), cases);
}

/// A pane of material `pane` (its texture 0: R = 1 on the left half, 0 on
/// the right) seen head-on under a white sky, rendered by the CPU (balance
/// and optimal) and the GPU: each half's mean against `want` (left, right).
pub fn pane_halves_match(pane: omis::scene::Material, want: (f64, f64)) {
    use glam::{Vec2, Vec3};
    use omis::scene::{Camera, Texture};
    use omis::util::geometry::Triangle;
    let c = [Vec3::new(-0.6, -0.6, 0.0), Vec3::new(0.6, -0.6, 0.0), Vec3::new(0.6, 0.6, 0.0), Vec3::new(-0.6, 0.6, 0.0)];
    let uv = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
    let tris = [[0, 1, 2], [0, 2, 3]].map(|k| Triangle { p: k.map(|i| c[i]), uv: k.map(|i| uv[i]), material: 0, prim: 0, normals: None, tangents: None });
    let texels = (0..16).map(|k| if k < 8 { [255, 0, 0, 255] } else { [0, 0, 0, 255] }).collect();
    let tex = Texture { width: 16, height: 1, texels, srgb: false };
    let camera = Camera { position: Vec3::new(0.0, 0.0, 100.0), forward: Vec3::NEG_Z, up: Vec3::Y, yfov: 0.01, aspect: None };
    let scene = Scene::new("pane".into(), tris.to_vec(), vec![pane], vec![tex], Some(camera), vec![])
        .unwrap()
        .with_environment(Environment::uniform_white(1.0, 0.0).unwrap());
    let (w, h) = (16usize, 16usize);
    let halves = |px: &dyn Fn(usize) -> f64| {
        let mean = |cols: std::ops::Range<usize>| {
            let n = (cols.len() * h) as f64;
            (0..h).flat_map(|y| cols.clone().map(move |x| y * w + x)).map(px).sum::<f64>() / n
        };
        // The view is x ∈ [−0.5, 0.5]: the texture's halves are exact (bilinear) away from the middle.
        (mean(0..7), mean(9..16))
    };
    let g = super::common::gpu();
    let rend = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for m in ["balance", "optimal"] {
        let s = Settings { seed: 4, path: unbounded(), ..Settings::new(w as u32, h as u32, 256, Method::parse(m).unwrap()) };
        let cpu = reference::render(&scene, &s).unwrap();
        let sigma = (cpu.var_of_mean.iter().map(|v| v.x).sum::<f64>() / (w * h) as f64 / (7 * h) as f64).sqrt();
        let (left, right) = halves(&|i| cpu.mean[i].x);
        assert!((left - want.0).abs() <= 5.0 * sigma + 1e-3, "{m}: CPU left {left:.4} against {:.4}", want.0);
        assert!((right - want.1).abs() <= 5.0 * sigma + 1e-3, "{m}: CPU right {right:.4} against {:.4}", want.1);
        let (img, _) = rend.render(&s, &mut |_, _| {}).unwrap();
        let (left, right) = halves(&|i| img.pixels[i][0] as f64);
        assert!(
            (left - want.0).abs() <= 5.0 * sigma + 1e-3 && (right - want.1).abs() <= 5.0 * sigma + 1e-3,
            "{m}: GPU {left:.4}, {right:.4} against {:.4}, {:.4}",
            want.0,
            want.1
        );
    }
}

/// A thin pane whose transmission texture is 1 on its left half and 0 on
/// its right (base colour 0.5, no specular layer), seen head-on under a
/// white sky: thin glass on the left, R + (1 − R) · 0.5 with R the wall's
/// reflectance at normal incidence; a white-sky Lambert of albedo 0.5 on
/// the right, 0.5 exactly. CPU (balance and optimal) and GPU.
#[test]
fn a_transmission_texture_mixes_glass_and_the_brdf() {
    let pane = omis::scene::Material {
        base_color: glam::Vec4::new(0.5, 0.5, 0.5, 1.0),
        metallic: 0.0,
        specular: 0.0,
        roughness: 0.0,
        transmission: 1.0,
        transmission_tex: Some(0),
        ..omis::scene::Material::default()
    };
    let r = omis::mis::transmission::thin_reflectance(1.0, 1.5);
    pane_halves_match(pane, (r + (1.0 - r) * 0.5, 0.5));
}

fn rough_furnace(thin: bool, roughness: f32) -> Scene {
    load_gltf_slice(furnace_with_glass(0.5, 0.5, Some((thin, roughness))).as_bytes(), "rough glass furnace").unwrap()
}

/// The methods with BSDF sampling: light sampling alone at a near-delta
/// lobe is unbiased but heavy-tailed (measured on the solid cube of
/// roughness 0.4, 4² pixels × 8192 spp: 0.96 ± 0.13 against balance's
/// 0.861 ± 0.002; thin: 0.905 ± 0.023 against 0.888 ± 0.001).
const ROUGH_METHODS: [&str; 5] = ["balance", "power", "optimal", "optimal-progressive", "bsdf"];

/// Rough glass (GGX transmission, solid and thin-walled) in the white
/// furnace: an ordinary vertex whose light techniques reach through the
/// surface. Every method has the same expectation; single scattering only
/// loses energy (at most Le / (1 − ρ)), and little when nearly smooth
/// (measured, 8² × 64 spp: 0.85 solid and 0.88 thin at roughness 0.4, 0.99
/// at 0.05).
#[test]
fn cpu_rough_glass_furnace_every_method_agrees() {
    let want = radiance(0.5, 0.5, -1);
    for (thin, roughness, low) in [(false, 0.4, 0.8), (true, 0.4, 0.8), (false, 0.05, 0.96)] {
        let scene = rough_furnace(thin, roughness);
        let mut first: Option<(f64, f64)> = None;
        for m in ROUGH_METHODS {
            let s = Settings { seed: 11, path: unbounded(), update_step: 4, ..Settings::new(8, 8, 64, Method::parse(m).unwrap()) };
            let img = reference::render(&scene, &s).unwrap();
            let (mean, sigma) = channel_means(&img.mean, &img.var_of_mean);
            let (mean, sigma) = (mean[1], sigma[1]);
            assert!(mean <= want + 5.0 * sigma && mean >= low * want, "thin {thin}, roughness {roughness}, {m}: {mean:.5} vs lossless {want}");
            if let Some((m0, s0)) = first {
                assert!((mean - m0).abs() <= 5.0 * (sigma * sigma + s0 * s0).sqrt() + 1e-3 * want, "thin {thin}, {m}: {mean:.5} vs the first method's {m0:.5}");
            } else {
                first = Some((mean, sigma));
            }
        }
    }
}

/// GPU = CPU on the rough glass furnace (solid and thin), every method.
#[test]
fn gpu_rough_glass_furnace_matches_the_cpu() {
    let g = super::common::gpu();
    for thin in [false, true] {
        let scene = rough_furnace(thin, 0.4);
        let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        for m in ROUGH_METHODS {
            let s = Settings { seed: 5, path: unbounded(), update_step: 4, ..Settings::new(16, 16, 64, Method::parse(m).unwrap()) };
            let cpu = reference::render(&scene, &s).unwrap();
            let (want, sigma) = channel_means(&cpu.mean, &cpu.var_of_mean);
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "thin {thin}, {m}: a non-finite pixel");
            for c in 0..3 {
                let mean = gpu_mean(&img, c);
                assert!((mean - want[c]).abs() <= 5.0 * sigma[c] + 1e-3 * want[c], "thin {thin}, {m}: GPU channel {c} mean {mean:.5} vs CPU {:.5}", want[c]);
            }
        }
    }
}

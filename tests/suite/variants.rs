//! Scene-specialised kernels: the same image as the general kernel, buffers
//! sized for what is used, `omis info`.

use crate::common;

use common::gpu;
use omis::gpu::Variant;
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};

/// Specialised and general kernels give the same image within float noise
/// (same random numbers; only the code that a scene does not need differs),
/// with one sample per technique and with unequal counts (fixed at pipeline
/// build or read from the parameters): power and optimal with both
/// allocations on the Cornell box, optimal with one and power with unequal
/// counts on the glossy box and the corridor.
#[test]
fn specialised_and_general_kernels_agree() {
    let g = gpu();
    for scene in [Scene::cornell(), Scene::cornell_glossy(), Scene::many_lights()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let unit = omis::settings::default_samples(scene.emitters.len());
        let mut unequal = unit.clone();
        unequal[0].1 = 2;
        unequal[1].1 = 3;
        // Every method × allocation on the Cornell box; one of each on the
        // others (each pair is two more kernels to JIT-compile on lavapipe).
        let all = [(Method::Power, &unit), (Method::Optimal, &unit), (Method::Power, &unequal), (Method::Optimal, &unequal)];
        let cases = if scene.name == "cornell" { &all[..] } else { &all[1..3] };
        for &(m, samples) in cases {
            let s = Settings { seed: 3, samples: samples.clone(), ..Settings::new(24, 16, 8, m) };
            let v = omis::gpu::plan::features(&scene, &s);
            assert_ne!(v, Variant::GENERAL);
            let counts: Vec<u32> = samples.iter().map(|t| t.1).collect();
            assert_eq!(&v.techniques.unwrap().counts.unwrap()[..counts.len()], &counts[..], "{v}");
            let run = |variant: Variant| {
                let mut p = r.start_with_variant(&s, variant).unwrap();
                p.step(s.spp).unwrap();
                p.image().unwrap()
            };
            let a = run(v);
            for other in [Variant::GENERAL, Variant { techniques: v.techniques.map(|f| omis::gpu::variant::FixedSet { counts: None, ..f }), ..v }] {
                let b = run(other);
                for (x, y) in a.pixels.iter().zip(&b.pixels) {
                    for c in 0..3 {
                        assert!(
                            (x[c] - y[c]).abs() <= 1e-4 * x[c].abs().max(y[c].abs()) + 1e-6,
                            "{} {} {counts:?} against {other}: {x:?} vs {y:?}",
                            scene.name,
                            m.name()
                        );
                    }
                }
            }
        }
        // A variant that lacks a feature the render needs is refused.
        let s = Settings::new(8, 8, 1, Method::Optimal);
        let lean = omis::gpu::plan::features(&scene, &s).with(omis::gpu::features::Feature::OptimalSums, false);
        assert!(r.start_with_variant(&s, lean).is_err());
    }
}

/// Heuristic methods and single techniques allocate no A/b/ΣW sums and no
/// solved buffer; optimal sizes them for its N techniques.
#[test]
fn buffers_are_sized_for_what_is_used() {
    let px = 32 * 32;
    let (h, hs) = Renderer::per_pixel_bytes(&Settings::new(32, 32, 1, Method::Power)).unwrap();
    assert_eq!((h, hs), (px * 16, 16));
    let (o, os) = Renderer::per_pixel_bytes(&Settings::new(32, 32, 1, Method::Single(omis::mis::Technique::Bsdf))).unwrap();
    assert_eq!((o, os), (px * 16, 16));
    let mut s3 = Settings::new(32, 32, 1, Method::Optimal);
    s3.samples = omis::settings::default_samples(24);
    let (o3, os3) = Renderer::per_pixel_bytes(&s3).unwrap();
    // N = 3: RGB + M, A (6), b (9) floats (no Σ W, Σ f S); solved 4 + 9.
    assert_eq!((o3, os3), (px * 19 * 4, px * 13 * 4));
}

#[test]
fn info_prints_the_variant_buffers_and_compile_times() {
    let (code, s, err) = common::omis(&["info", "--method", "power", "--general"]);
    assert_eq!(code, 0, "{err}");
    for needle in [
        "triangles: 32",
        "SAH cost",
        "kernel variant: ggx=off textures=off selection-tables=off light-bvh=off light-bvh-trained=off environment=off punctual=off normals=off alpha=off transmission=off clearcoat=off specular-color=off optimal-sums=off aov-sums=off paths=off coincident=off allocation=off pilot=off estimator=heuristic techniques=2",
        "punctual_none.wgsl",
        "normals_none.wgsl",
        "alpha_none.wgsl",
        "punctual lights: 0",
        "environment: none",
        "4-wide entries",
        "ggx_none.wgsl",
        "no A/b",
        "first dispatch; general kernel ",
    ] {
        assert!(s.contains(needle), "'{needle}' in:\n{s}");
    }
    assert!(!s.contains("not built"), "--general builds the general kernel:\n{s}");
}

/// The per-pixel sums of one render of `s` with `variant`.
fn sums(r: &Renderer, s: &Settings, variant: Variant) -> Vec<f32> {
    sums_split(r, s, variant, None)
}

/// `sums`, with `spi` camera samples per invocation when given.
fn sums_split(r: &Renderer, s: &Settings, variant: Variant, spi: Option<u32>) -> Vec<f32> {
    let mut p = r.start_with_variant(s, variant).unwrap();
    if let Some(k) = spi {
        p.set_spp_per_invocation(k);
    }
    p.step(s.spp).unwrap();
    p.sums().unwrap()
}

/// How many of two equally long sum arrays differ beyond float rounding.
fn differing(a: &[f32], b: &[f32]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(x, y)| (*x - *y).abs() > 1e-4 * x.abs().max(y.abs()) + 1e-6).count()
}

/// On CPU adapters (lavapipe) small scenes are read from uniform buffers
/// (one gather instead of a load per word and lane); the sums are the same
/// as through storage buffers within float rounding (only the loads differ,
/// but the two kernels compile to different instruction sequences).
#[test]
fn uniform_and_storage_scene_memory_agree() {
    let g = gpu();
    for scene in [Scene::cornell(), Scene::cornell_glossy(), Scene::many_lights()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let s = Settings { seed: 9, samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(16, 12, 4, Method::Optimal) };
        let v = r.variant(&s);
        if g.ctx.info.device_type == wgpu::DeviceType::Cpu {
            let u = v.uniform.unwrap_or_else(|| panic!("{}: a CPU adapter reads this small scene from uniform buffers", scene.name));
            assert!(u.nodes as usize >= omis::gpu::compact_bvh::compact_nodes(&scene.bvh).unwrap().len() && u.nodes.is_power_of_two());
        }
        let (a, b) = (sums(&r, &s, v), sums(&r, &s, Variant { uniform: None, ..v }));
        let bad = differing(&a, &b);
        assert!(bad <= a.len() / 1000, "{}: {bad} of {} sums differ", scene.name, a.len());
        // A uniform variant for other array sizes is refused.
        if let Some(u) = v.uniform {
            let other = Variant { uniform: Some(omis::gpu::UniformScene { nodes: u.nodes * 2, ..u }), ..v };
            assert!(r.start_with_variant(&s, other).is_err());
        }
    }
}

/// On CPU adapters small scenes' triangles are compiled into the kernel
/// (`omis::gpu::baked`), with their few emitter triangles and materials as literals: the
/// sums match the BVH kernel's (which reads the arrays) within float
/// rounding (the two ray–triangle tests round differently), and a kernel
/// baked for other geometry is refused. The two-emitter box has a
/// double-sided light (its back lights the ceiling) and a second emitter.
#[test]
fn kernel_and_bvh_geometry_agree() {
    use omis::generate::cornell::{cornell_with, CornellOptions};
    let g = gpu();
    let two =
        omis::scene::load_gltf_slice(cornell_with(&CornellOptions { occluded_emitter: true, ..CornellOptions::standard(false) }).as_bytes(), "two-emitters")
            .unwrap();
    let mut mats = two.materials.clone();
    mats.iter_mut().filter(|m| m.is_emissive()).for_each(|m| m.double_sided = true);
    let two = Scene::new(two.name.clone(), two.triangles.clone(), mats, two.textures.clone(), Some(two.camera), vec![]).unwrap();
    assert_eq!(two.emitters.len(), 2);
    for scene in [Scene::cornell(), Scene::cornell_glossy(), Scene::many_lights(), two] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let s = Settings { seed: 5, samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(16, 12, 4, Method::Optimal) };
        let v = r.variant(&s);
        let small = scene.triangles.len() <= omis::gpu::baked::MAX_BAKED_TRIANGLES;
        if g.ctx.info.device_type == wgpu::DeviceType::Cpu && std::env::var_os("OMIS_KERNEL_GEOMETRY").is_none() {
            assert_eq!(v.baked.is_some(), small, "{}: a CPU adapter bakes scenes of at most {} triangles", scene.name, omis::gpu::baked::MAX_BAKED_TRIANGLES);
        }
        let Some(key) = v.baked else { continue };
        assert_eq!(key.triangles as usize, scene.triangles.len());
        let lights = scene.emitters.triangle_count();
        assert_eq!(key.emitters as usize, if lights <= omis::gpu::baked::MAX_BAKED_EMITTER_TRIANGLES { lights } else { 0 }, "{}", scene.name);
        let m = scene.materials.len();
        assert_eq!(key.materials as usize, if m <= omis::gpu::baked::MAX_BAKED_MATERIALS { m } else { 0 }, "{}", scene.name);
        let (a, b) = (sums(&r, &s, v), sums(&r, &s, Variant { baked: None, ..v }));
        let bad = differing(&a, &b);
        assert!(bad <= a.len() / 200, "{}: {bad} of {} sums differ", scene.name, a.len());
        let other = Variant { baked: Some(omis::gpu::baked::BakedKey { hash: key.hash ^ 1, ..key }), ..v };
        let e = r.start_with_variant(&s, other).err().expect("a kernel baked for other geometry is refused");
        assert!(e.to_string().contains("other geometry"), "{e}");
    }
}

/// On CPU adapters every dispatch keeps one invocation per pixel, so the
/// sums are added without atomics (shaders/accum_owned.wgsl); the sums match
/// the atomic kernel's, which here splits each dispatch's 64 samples of a
/// pixel over two invocations (grid z = 2), within float rounding (the order
/// of the adds differs). Several dispatches: later ones add to the sums.
#[test]
fn owned_and_atomic_sums_agree() {
    let g = gpu();
    let cpu = g.ctx.info.device_type == wgpu::DeviceType::Cpu;
    for scene in [Scene::cornell(), Scene::many_lights()] {
        let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        for m in [Method::Power, Method::Optimal] {
            let s = Settings { seed: 7, samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(16, 12, 256, m) };
            let v = r.variant(&s);
            assert_eq!(v.owned_pixels, cpu, "{v}");
            assert!(v.to_string().ends_with(if cpu { "sums=owned" } else { "sums=atomic" }), "{v}");
            let owned = Variant { owned_pixels: true, ..v };
            // 32 samples per invocation: the atomic kernel gets 2 invocations per pixel.
            let (a, b) = (sums(&r, &s, owned), sums_split(&r, &s, Variant { owned_pixels: false, ..v }, Some(32)));
            // Every pixel got all its samples both ways (the count is exact).
            let stride = a.len() / (16 * 12);
            assert!((0..16 * 12).all(|i| a[i * stride + 3] == 256.0 && b[i * stride + 3] == 256.0));
            let bad = differing(&a, &b);
            assert!(bad <= a.len() / 1000, "{} {}: {bad} of {} sums differ", scene.name, m.name(), a.len());
        }
    }
}

/// Slots are unique over the scene and pass bindings, every feature has
/// one row, and a feature's module and twin are distinct files.
#[test]
fn the_feature_tables_are_consistent() {
    use omis::gpu::features::{pass, scene_bindings, FEATURES, PACKS};
    let mut slots: Vec<u32> = scene_bindings()
        .map(|(_, b)| b.slot)
        .chain(PACKS.iter().map(|p| p.slot))
        .chain([pass::PARAMS, pass::SUMS, pass::SOLVED, pass::TLAS, pass::SCENE_BASE])
        .collect();
    let n = slots.len();
    slots.sort();
    slots.dedup();
    assert_eq!(slots.len(), n, "a binding slot is used twice");
    for (k, r) in FEATURES.iter().enumerate() {
        assert_eq!(r.feature as usize, k, "{}: rows follow the enum's order", r.name);
        if let Some((on, off)) = r.modules {
            assert!(on.0 != off.0 && (off.0.contains("_none") || off.0.contains("single")), "{}", r.name);
        }
    }
    for (k, p) in PACKS.iter().enumerate() {
        assert_eq!(p.pack as usize, k, "{}: PACKS follow Pack's order", p.name);
    }
}

//! Paths (`--max-depth`): the white furnace's exact radiance for every
//! method, CPU and GPU; GPU = CPU per method at D = 3; D = 2 as before.

use omis::generate::furnace::{furnace_gltf, radiance};
use omis::reference;
use omis::scene::{load_gltf_slice, Scene};
use omis::settings::{Method, PathDepth, Settings};

pub fn furnace(le: f32, rho: f32) -> Scene {
    load_gltf_slice(furnace_gltf(le, rho).as_bytes(), "furnace").unwrap()
}

pub const METHODS: [&str; 6] = ["balance", "power", "optimal", "optimal-progressive", "bsdf", "light-power"];

/// Image mean and the standard error of it from per-pixel variances of the mean.
fn mean_and_sigma(mean: &[glam::DVec3], var: &[glam::DVec3]) -> (f64, f64) {
    let n = mean.len() as f64;
    let m = mean.iter().map(|v| v.element_sum() / 3.0).sum::<f64>() / n;
    let v = var.iter().map(|v| v.element_sum() / 3.0).sum::<f64>() / (n * n);
    (m, v.sqrt())
}

fn depth(max_depth: i32) -> PathDepth {
    PathDepth { max_depth, ..PathDepth::default() }
}

/// CPU: every method lands on Le Σ_{j<D} ρ^j (and Le / (1 − ρ) unbounded).
#[test]
fn cpu_furnace_is_exact_for_every_method_and_depth() {
    let (le, rho) = (0.5, 0.5);
    let scene = furnace(le, rho);
    for (d, k) in [(1, 4), (2, 4), (3, 4), (6, 4), (-1, 4), (6, 1), (-1, 1)] {
        for m in METHODS {
            let path = PathDepth { vertices: k, ..depth(d) };
            let s = Settings { seed: 11, path, update_step: 4, ..Settings::new(8, 8, 64, Method::parse(m).unwrap()) };
            let img = reference::render(&scene, &s).unwrap();
            let (mean, sigma) = mean_and_sigma(&img.mean, &img.var_of_mean);
            let want = radiance(le as f64, rho as f64, d);
            let tol = 5.0 * sigma + 2e-3 * want;
            assert!((mean - want).abs() <= tol, "D = {d}, K = {k}, {m}: mean {mean:.5} vs exact {want:.5} (σ {sigma:.2e})");
        }
    }
}

/// GPU: every method lands on the furnace's exact radiance at D = 1, 3 and
/// unbounded, and with deeper vertices sharing the first or second system
/// (`--optimal-vertices` 1 and 2; within 5σ of the CPU estimate of the
/// same settings).
#[test]
fn gpu_furnace_is_exact_for_every_method_and_depth() {
    let g = super::common::gpu();
    let (le, rho) = (0.5, 0.5);
    let scene = furnace(le, rho);
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for (d, k) in [(1, 4), (3, 4), (-1, 4), (6, 1), (-1, 2)] {
        for m in METHODS {
            let path = PathDepth { vertices: k, ..depth(d) };
            let s = Settings { seed: 5, path, update_step: 4, ..Settings::new(16, 16, 64, Method::parse(m).unwrap()) };
            let cpu = reference::render(&scene, &s).unwrap();
            let (_, sigma) = mean_and_sigma(&cpu.mean, &cpu.var_of_mean);
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "D = {d}, {m}: a non-finite pixel");
            let mean = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).sum::<f64>() / img.pixels.len() as f64;
            let want = radiance(le as f64, rho as f64, d);
            assert!((mean - want).abs() <= 5.0 * sigma + 2e-3 * want, "D = {d}, K = {k}, {m}: GPU mean {mean:.5} vs exact {want:.5} (σ {sigma:.2e})");
        }
    }
}

/// GPU = CPU per method at D = 3 on the Cornell box (same seed: the same
/// paths up to rounding; per 4×4 block), the optimal estimators with
/// every vertex in one system (D = 5, K = 1), and with a system per vertex
/// (D = 5, K = 4: two kept in registers over the invocation, two written
/// per vertex).
#[test]
fn gpu_paths_match_the_cpu_per_method() {
    let scene = Scene::cornell();
    let shared = PathDepth { vertices: 1, ..depth(5) };
    let apart = PathDepth { vertices: 4, ..depth(5) };
    let cases = METHODS.iter().map(|m| (*m, depth(3))).chain([
        ("optimal", shared),
        ("optimal-progressive", shared),
        ("optimal", apart),
        ("optimal-progressive", apart),
    ]);
    gpu_matches_cpu_per_block(&scene, cases);
}

/// GPU = CPU for each (method, path depth) on `scene` (seed 9, 16², 64
/// spp; the same paths up to rounding): every pixel finite, every 4×4
/// block within the tolerance.
pub fn gpu_matches_cpu_per_block<'m>(scene: &Scene, cases: impl IntoIterator<Item = (&'m str, PathDepth)>) {
    let g = super::common::gpu();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, scene).unwrap();
    for (m, path) in cases {
        let s = Settings { seed: 9, path, update_step: 4, ..Settings::new(16, 16, 64, Method::parse(m).unwrap()) };
        let cpu = reference::render(scene, &s).unwrap();
        let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
        assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "{m} ({path:?}): a non-finite pixel");
        let (gap, _) = super::common::block_gap(&img, &cpu, 0.02, 4.0);
        assert!(gap <= 1.0, "{m} ({path:?}): GPU and CPU differ (worst block {gap:.2} of the tolerance)");
    }
}

/// Paths' accumulator files: version 3 with the path settings, read back
/// equal; their f64 solve gives the GPU's image; files of other path
/// settings do not merge; direct-light files stay version 2.
#[test]
fn path_accumulators_round_trip_and_solve_to_the_image() {
    use omis::accum::Accumulators;
    let g = super::common::gpu();
    let scene = Scene::cornell();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings { seed: 3, path: PathDepth { max_depth: 4, rr_depth: 2, vertices: 2 }, ..Settings::new(8, 8, 32, Method::Optimal) };
    let mut job = r.start(&s).unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let img = job.image().unwrap();
    let acc = job.accumulators().unwrap();
    assert_eq!(acc.header.path, s.path);
    let file = super::common::tmp("path-d4.omisacc");
    acc.write(&file).unwrap();
    let back = Accumulators::read(&file).unwrap();
    assert_eq!(back.header, acc.header);
    let text = std::fs::read(&file).unwrap();
    assert!(String::from_utf8_lossy(&text[..400]).contains("\"version\":3"), "a path file is version 3");
    let (solved, _) = back.solve().unwrap();
    for (a, b) in solved.pixels.iter().zip(&img.pixels) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-3 * b[c].abs().max(0.05), "f64 solve {a:?} vs GPU {b:?}");
        }
    }
    let direct = Settings { path: PathDepth::default(), ..s.clone() };
    let mut job2 = r.start(&direct).unwrap();
    job2.finish(&mut |_, _| {}).unwrap();
    let acc2 = job2.accumulators().unwrap();
    let f2 = super::common::tmp("path-d2.omisacc");
    acc2.write(&f2).unwrap();
    assert!(String::from_utf8_lossy(&std::fs::read(&f2).unwrap()[..400]).contains("\"version\":2"), "a direct-light file stays version 2");
    let mut other = Accumulators::read(&f2).unwrap();
    other.header.seeds = vec![99];
    let err = Accumulators::merge(vec![back, other]).unwrap_err().to_string();
    assert!(err.contains("path settings differ"), "{err}");
    // Every vertex in the first system (K = 1): its groups are counted too.
    let one = Settings { path: PathDepth { vertices: 1, ..s.path }, ..s.clone() };
    let mut job3 = r.start(&one).unwrap();
    job3.finish(&mut |_, _| {}).unwrap();
    let (img3, (solved3, _)) = (job3.image().unwrap(), job3.accumulators().unwrap().solve().unwrap());
    for (a, b) in solved3.pixels.iter().zip(&img3.pixels) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-3 * b[c].abs().max(0.05), "K = 1: f64 solve {a:?} vs GPU {b:?}");
        }
    }
}

/// GPU = CPU per method at D = 6 with textures, a normal map, the
/// environment (and the env technique) and a punctual light; paths there
/// are brighter than direct light.
#[test]
fn gpu_paths_match_the_cpu_with_textures_normals_env_and_punctual_lights() {
    use omis::mis::Technique;
    let g = super::common::gpu();
    let scene = super::common::everything();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let samples = vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1), (Technique::Env, 1)];
    let base = Settings { seed: 21, path: depth(6), update_step: 4, samples, ..Settings::new(16, 16, 32, Method::Optimal) };
    for m in METHODS {
        let s = Settings { method: Method::parse(m).unwrap(), ..base.clone() };
        let cpu = reference::render(&scene, &s).unwrap();
        let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
        assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "{m}: a non-finite pixel");
        let (gap, _) = super::common::block_gap(&img, &cpu, 0.02, 4.0);
        assert!(gap <= 1.0, "{m}: GPU and CPU differ at D = 6 (worst block {gap:.2} of the tolerance)");
    }
    let direct = reference::render(&scene, &Settings { path: PathDepth::default(), method: Method::Power, ..base.clone() }).unwrap();
    let paths = reference::render(&scene, &Settings { method: Method::Power, ..base.clone() }).unwrap();
    let sum = |i: &reference::ReferenceImage| i.mean.iter().map(|v| v.element_sum()).sum::<f64>();
    assert!(sum(&paths) > 1.08 * sum(&direct), "inter-reflection adds light: {} vs direct {}", sum(&paths), sum(&direct));
}

/// Paths' AOVs: `direct.v<k>` and `alpha.v<k>.<tech>` per vertex system;
/// vertex 1's equal what a direct-light render of the same seed solves, and
/// the image is the emission seen plus Σ_k direct.v<k>.
#[test]
fn per_vertex_aovs_sum_to_the_image() {
    let g = super::common::gpu();
    let scene = Scene::cornell();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings { seed: 4, aov: true, path: PathDepth { max_depth: 5, rr_depth: 5, vertices: 2 }, ..Settings::new(8, 8, 32, Method::Optimal) };
    let mut job = r.start(&s).unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let img = job.image().unwrap();
    let layers = job.aov_layers().unwrap();
    let layer = |name: &str| layers.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no layer {name}")).1.clone();
    for k in 1..=2 {
        for t in ["bsdf", "light-power"] {
            layer(&format!("alpha.v{k}.{t}.G"));
        }
    }
    assert!(!layers.iter().any(|(n, _)| n.starts_with("direct.v3")), "two systems, two vertex layers");
    let direct = Settings { path: PathDepth::default(), ..s.clone() };
    let mut job2 = r.start(&direct).unwrap();
    job2.finish(&mut |_, _| {}).unwrap();
    let d2 = job2.image().unwrap();
    let (v1, v2) = (layer("direct.v1.G"), layer("direct.v2.G"));
    let (a1, a) = (layer("alpha.v1.bsdf.G"), layer("alpha.bsdf.G"));
    let mut unlit = 0;
    for p in 0..64 {
        let sum = v1[p] + v2[p];
        assert!(img.pixels[p][1] >= sum - 1e-3 * sum.abs().max(0.1), "pixel {p}: image {} below Σ F_k {sum}", img.pixels[p][1]);
        assert_eq!(a1[p], a[p], "alpha.v1 is alpha");
        // Pixels that see no emitter: the image is Σ F_k, and vertex 1 is the direct-light render.
        if (img.pixels[p][1] - sum).abs() <= 1e-3 * sum.abs().max(0.1) {
            unlit += 1;
            assert!((v1[p] - d2.pixels[p][1]).abs() <= 2e-3 * d2.pixels[p][1].abs().max(0.05), "pixel {p}: direct.v1 {} vs D = 2 {}", v1[p], d2.pixels[p][1]);
        }
    }
    assert!(unlit >= 40, "{unlit} of 64 pixels are Σ F_k");
}

/// The command line: bad path flags are one-line errors; path renders
/// write version-3 accumulators that `merge` combines, and refuses to mix
/// with another depth.
#[test]
fn cli_path_flags_and_merge() {
    use super::common::{omis, tmp};
    // info prints the path settings; bench refuses a bad depth before any GPU work.
    let (code, out, err) = omis(&["info", "--no-gpu", "--max-depth", "6", "--optimal-vertices", "3"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("path: max depth 6, Russian roulette from vertex 5, optimal systems 3"), "{out}");
    let (code, _, err) = omis(&["bench", "--max-depth", "0"]);
    assert_ne!(code, 0);
    assert!(err.contains("--max-depth 0 is out of range") && err.trim().lines().count() == 1, "{err}");
    for (flags, want) in [
        (&["--max-depth", "0"][..], "--max-depth 0 is out of range"),
        (&["--max-depth", "-2"][..], "--max-depth -2 is out of range"),
        (&["--rr-depth", "0"][..], "--rr-depth must be at least 1"),
        (&["--optimal-vertices", "17"][..], "--optimal-vertices 17 is out of range"),
    ] {
        let mut args = vec!["render", "--spp", "1", "--width", "4", "--height", "4"];
        args.extend_from_slice(flags);
        let (code, _, err) = omis(&args);
        assert_ne!(code, 0, "{flags:?}");
        assert!(err.contains(want) && err.trim().lines().count() == 1, "{flags:?}: {err}");
    }
    let part = |seed: &str, depth: &str| {
        let acc = tmp(&format!("cli-path-{seed}-{depth}.omisacc"));
        let (exr, png) = (tmp("cli-path.exr"), tmp("cli-path.png"));
        let (code, _, err) = omis(&[
            "render",
            "--spp",
            "8",
            "--width",
            "8",
            "--height",
            "8",
            "--max-depth",
            depth,
            "--seed",
            seed,
            "--accumulators",
            acc.to_str().unwrap(),
            "--out",
            exr.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        acc
    };
    let (a, b, c) = (part("1", "3"), part("2", "3"), part("3", "2"));
    let out = tmp("cli-path-merged.exr");
    let (code, stdout, err) =
        omis(&["merge", a.to_str().unwrap(), b.to_str().unwrap(), "--out", out.to_str().unwrap(), "--png", tmp("cli-path-merged.png").to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("spp=16"), "{stdout}");
    let (code, _, err) = omis(&["merge", a.to_str().unwrap(), c.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("path settings differ") && err.trim().lines().count() == 1, "{err}");
}

/// A path render in tiles equals the untiled one (each tile has the whole
/// image's random numbers and every system of its pixels).
#[test]
fn a_tiled_path_render_equals_the_untiled_one() {
    let g = super::common::gpu();
    let scene = Scene::cornell();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let s = Settings { seed: 6, path: PathDepth { max_depth: 4, rr_depth: 2, vertices: 2 }, ..Settings::new(16, 12, 16, Method::Optimal) };
    let (whole, _) = r.render(&s, &mut |_, _| {}).unwrap();
    let (tiled, _) = r.render_tiled(&s, Some((7, 5)), &mut |_, _| {}).unwrap();
    let (worst, peak) = super::common::worst_and_peak(&whole, &tiled);
    assert!(peak > 0.1 && worst <= 1e-4 * peak, "tiled and whole differ by {worst} (peak {peak})");
}

/// Unbiased: every method estimates the same image at D = 4 on the glossy
/// Cornell box (CPU, independent seeds, per 4×4 block against balance).
#[test]
fn every_method_agrees_at_depth_four() {
    let scene = load_gltf_slice(omis::scene::bundled::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy").unwrap();
    let base = Settings { path: depth(4), update_step: 8, ..Settings::new(8, 8, 512, Method::Balance) };
    let bal = reference::render(&scene, &Settings { seed: 100, ..base.clone() }).unwrap();
    let to_px = |v: &[glam::DVec3]| v.iter().map(|p| p.to_array()).collect::<Vec<_>>();
    let (bm, bv) = (super::common::block_means(&to_px(&bal.mean), 8, 8, 4), super::common::block_vars(&to_px(&bal.var_of_mean), 8, 8, 4));
    for (k, m) in METHODS.iter().enumerate() {
        let img = reference::render(&scene, &Settings { seed: 200 + k as u32, method: Method::parse(m).unwrap(), ..base.clone() }).unwrap();
        let (om, ov) = (super::common::block_means(&to_px(&img.mean), 8, 8, 4), super::common::block_vars(&to_px(&img.var_of_mean), 8, 8, 4));
        for b in 0..bm.len() {
            let sigma = (bv[b] + ov[b]).sqrt();
            assert!((om[b] - bm[b]).abs() <= 4.5 * sigma + 0.01 * bm[b], "{m} block {b}: {} vs balance {} (σ {sigma:.2e})", om[b], bm[b]);
        }
    }
}

/// `compare --max-depth` renders every method and the reference at that
/// depth: the reference is cached under a name with the depth, and is
/// brighter than the direct-light one; the paths kernel at D = 2 equals the
/// direct-light kernel (the same samples, up to rounding).
#[test]
fn compare_takes_the_depth_and_the_paths_kernel_reproduces_direct_light() {
    use super::common::{omis, tmp};
    let dir = tmp("cmp-path");
    let d = dir.to_str().unwrap();
    for depth in ["2", "3"] {
        let args = [
            "compare",
            "--width",
            "16",
            "--height",
            "16",
            "--methods",
            "optimal",
            "--time",
            "0.2",
            "--spp",
            "16",
            "--reference-spp",
            "256",
            "--max-depth",
            depth,
            "--out",
            d,
        ];
        let (code, out, err) = omis(&args);
        assert_eq!(code, 0, "stdout: {out}\nstderr: {err}");
    }
    let refs: Vec<_> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("reference-")).collect();
    let find = |tag: &str| refs.iter().find(|p| p.to_string_lossy().ends_with(tag)).unwrap_or_else(|| panic!("no reference *{tag} in {refs:?}"));
    let mean = |p: &std::path::Path| omis::output::read_exr(p).unwrap().pixels.iter().map(|c| (c[0] + c[1] + c[2]) as f64).sum::<f64>();
    let (d2, d3) = (mean(find("256spp.exr")), mean(find("256spp-d3-rr5.exr")));
    assert!(d3 > 1.1 * d2, "the D = 3 reference ({d3}) is brighter than the direct one ({d2})");

    let g = super::common::gpu();
    let scene = Scene::cornell();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for m in [Method::Power, Method::Optimal] {
        let s = Settings { seed: 8, ..Settings::new(16, 16, 16, m) };
        let (direct, _) = r.render(&s, &mut |_, _| {}).unwrap();
        let v = r.variant(&s).with(omis::gpu::features::Feature::Paths, true);
        let mut job = r.start_with_variant(&s, v).unwrap();
        job.finish(&mut |_, _| {}).unwrap();
        let paths = job.image().unwrap();
        let (worst, peak) = super::common::worst_and_peak(&direct, &paths);
        assert!(worst <= 1e-5 * peak, "{}: the paths kernel at D = 2 differs by {worst} (peak {peak})", m.name());
    }
}

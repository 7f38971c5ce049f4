//! Adaptive allocation on the GPU (`--allocation adaptive`, issue 47):
//! unbiased against fixed renders, exact in the white furnace, the same
//! per-tile choices as the CPU reference from the same pilot, the useless
//! technique dropped where it is useless, and the CLI's contract.

use omis::generate::furnace::radiance;
use omis::mis::allocation::menu;
use omis::reference::allocation::AllocationPlan;
use omis::reference::Integrator;
use omis::render::{ray_costs, Renderer};
use omis::scene::Scene;
use omis::settings::{Allocation, AllocationCosts, Method, Settings};

/// Adaptive with every ray costing 1 (deterministic: the CPU reference's
/// choice), every choice taken whatever its predicted gain (the tests below
/// exercise the choices; `a_choice_below_the_least_gain_keeps_the_set` the gain).
pub fn adaptive(tile: u32, pilot_spp: u32) -> Allocation {
    Allocation::Adaptive { tile, pilot_spp, costs: AllocationCosts::Rays, min_gain: 0.0 }
}

pub fn total(img: &omis::util::image::Image) -> f64 {
    img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64).sum()
}

/// Mean and standard error of the mean of `v`.
pub fn stats(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (m, (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64 / v.len() as f64).sqrt())
}

/// On the Cornell box, adaptive renders agree with fixed ones within noise
/// (the image's total over 8 seeds each, spread measured across seeds),
/// with the balance heuristic and both optimal estimators; tiles do
/// drop techniques (else nothing was tested); no pixel is non-finite.
#[test]
fn gpu_adaptive_renders_agree_with_fixed_ones() {
    let g = super::common::gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for method in [Method::Balance, Method::Optimal, Method::OptimalProgressive] {
        let base = Settings { update_step: 4, ..Settings::new(16, 16, 48, method) };
        let (mut a, mut f, mut dropped) = (Vec::new(), Vec::new(), 0);
        for seed in 0..8 {
            let s = Settings { seed, allocation: adaptive(4, 8), ..base.clone() };
            let mut job = r.start(&s).unwrap();
            job.warm_up().unwrap();
            job.finish(&mut |_, _| {}).unwrap();
            let img = job.image().unwrap();
            assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "{method:?}: a non-finite pixel");
            assert_eq!(job.allocation_choices().len(), 16);
            dropped += job.allocation_choices().iter().filter(|c| c.counts.contains(&0)).count();
            a.push(total(&img));
            f.push(total(&r.render(&Settings { seed: 100 + seed, ..base.clone() }, &mut |_, _| {}).unwrap().0));
        }
        let ((ma, sa), (mf, sf)) = (stats(&a), stats(&f));
        let sd = (sa * sa + sf * sf).sqrt();
        assert!((ma - mf).abs() < 4.0 * sd, "{method:?}: adaptive {ma} vs fixed {mf} (σ {sd})");
        assert!(dropped > 0, "{method:?}: no tile dropped a technique");
    }
}

/// The white furnace stays exact with allocation on: f = ρ Le cos/π is
/// BSDF sampling's density times ρ Le, so the optimal estimator is exact
/// per pixel whatever the tiles choose (up to f32 rounding); the
/// heuristics' and optimal-progressive's (its first update step weighted
/// with α = 0) image mean is Le (1 + ρ) within its noise.
#[test]
fn gpu_furnace_stays_exact_with_adaptive_allocation() {
    let g = super::common::gpu();
    let scene = super::path::furnace(0.5, 0.5);
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let want = radiance(0.5, 0.5, 2);
    for method in [Method::Optimal, Method::Balance, Method::Power, Method::OptimalProgressive] {
        let s = Settings { seed: 3, update_step: 4, allocation: adaptive(4, 4), ..Settings::new(16, 16, 32, method) };
        let mut job = r.start(&s).unwrap();
        job.warm_up().unwrap();
        job.finish(&mut |_, _| {}).unwrap();
        let img = job.image().unwrap();
        assert_eq!(job.allocation_choices().len(), 16);
        let v: Vec<f64> = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).collect();
        let (mean, sigma) = stats(&v);
        if method == Method::Optimal {
            let worst = v.iter().map(|x| (x - want).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-3 * want, "optimal: a pixel off the furnace's {want} by {worst}");
        }
        assert!((mean - want).abs() < 5.0 * sigma + 1e-4 * want, "{method:?}: mean {mean} vs {want} (σ {sigma})");
    }
}

/// The wall scene (light sampling useless behind the wall): the GPU's tiles
/// choose what the CPU reference's choose from the same pilot (same random
/// numbers, f32 against f64 sums: all but at most one tile), the tiles in
/// the wall's shadow drop light sampling, and the image agrees with the
/// CPU reference's allocated render.
#[test]
fn gpu_tiles_choose_as_the_cpu_reference_does() {
    let g = super::common::gpu();
    let scene = omis::generate::wall::scene();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    use omis::mis::{Selection, Technique};
    let samples = vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::Light(Selection::Power), 1)];
    // 48 spp: choices after 8 and again after 32 (4P), on both sides.
    let s = Settings { samples, seed: 1, allocation: adaptive(4, 8), ..Settings::new(16, 16, 48, Method::Optimal) };
    let mut job = r.start(&s).unwrap();
    job.warm_up().unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let img = job.image().unwrap();
    let (camera_cost, technique_costs) = ray_costs(3);
    let plan = AllocationPlan { tile: 4, pilot_spp: 8, menu: menu(3), camera_cost, technique_costs, min_gain: 0.0 };
    let cpu = Integrator::new(&scene).render_allocated(&s, &plan).unwrap();
    let gpu: Vec<Vec<u32>> = job.allocation_choices().iter().map(|c| c.counts.clone()).collect();
    let differ = gpu.iter().zip(&cpu.tile_counts).filter(|(a, b)| a != b).count();
    assert!(differ <= 1, "GPU {gpu:?}\nCPU {:?}", cpu.tile_counts);
    // The light technique is the set's third; the tiles of the left columns see the shadowed floor.
    let dropped_left = job.allocation_choices().iter().filter(|c| c.tile.0 == 0 && c.counts[2] == 0).count();
    assert!(dropped_left >= 2, "{gpu:?}");
    let kept = gpu.iter().filter(|c| c[2] > 0).count();
    assert!(kept >= 1, "no tile kept light sampling: {gpu:?}");
    let cpu_total: f64 = cpu.image.mean.iter().map(|p| p.x + p.y + p.z).sum();
    let sd = cpu.image.var_of_mean.iter().map(|v| v.x + v.y + v.z).sum::<f64>().sqrt();
    assert!((total(&img) - cpu_total).abs() < 6.0 * sd + 1e-3 * cpu_total, "GPU {} vs CPU {cpu_total} (σ {sd})", total(&img));
    // Four techniques (the menu's 15 entries, the most the kernel holds):
    // the pilot's moments give the same choices.
    let samples = vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::Light(Selection::Power), 1), (Technique::Light(Selection::Uniform), 1)];
    let s = Settings { samples, ..s };
    let mut job = r.start(&s).unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let (camera_cost, technique_costs) = ray_costs(4);
    let plan = AllocationPlan { tile: 4, pilot_spp: 8, menu: menu(4), camera_cost, technique_costs, min_gain: 0.0 };
    let cpu = Integrator::new(&scene).render_allocated(&s, &plan).unwrap();
    let gpu: Vec<Vec<u32>> = job.allocation_choices().iter().map(|c| c.counts.clone()).collect();
    let differ = gpu.iter().zip(&cpu.tile_counts).filter(|(a, b)| a != b).count();
    assert!(differ <= 1 && gpu.len() == cpu.tile_counts.len(), "four techniques: GPU {gpu:?}\nCPU {:?}", cpu.tile_counts);
}

/// A choice whose predicted gain over the set's counts is below
/// `--allocation-min-gain` keeps the set's counts in every tile and is the
/// last (`image_choice::choose_or_keep`): on the wall scene, with the least
/// gain just above the first choice's prediction, every tile draws the
/// set's counts to the end (no second choice at 4P: each pixel's map is the
/// pilot's pairs for 2 camera samples, then 1 of each for 46), the CPU
/// reference keeps them too, and the image is the CPU reference's within
/// noise; just below it the choice is the one taken with no least gain.
#[test]
fn a_choice_below_the_least_gain_keeps_the_set() {
    let g = super::common::gpu();
    let scene = omis::generate::wall::scene();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    use omis::mis::{Selection, Technique};
    let samples = vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::Light(Selection::Power), 1)];
    let with = |min_gain: f64, spp: u32| Settings {
        samples: samples.clone(),
        seed: 1,
        allocation: Allocation::Adaptive { tile: 4, pilot_spp: 8, costs: AllocationCosts::Rays, min_gain },
        ..Settings::new(16, 16, spp, Method::Optimal)
    };
    let run = |s: &Settings| {
        let mut job = r.start(s).unwrap();
        job.finish(&mut |_, _| {}).unwrap();
        let img = job.image().unwrap();
        let counts: Vec<Vec<u32>> = job.allocation_choices().iter().map(|c| c.counts.clone()).collect();
        (job.allocation_gain().unwrap(), counts, job.allocation_layers(), img)
    };
    // 16 spp: one choice, after the pilot.
    let ((gain, kept), taken, _, _) = run(&with(0.0, 16));
    let gain = gain.expect("the set's counts are in the menu");
    assert!(!kept && gain > 1.05, "the wall scene's choice predicts {gain}");
    assert!(taken.iter().any(|c| c[2] == 0), "{taken:?}");
    let ((below, kept), counts, _, _) = run(&with(0.99 * gain, 16));
    assert!(!kept && below == Some(gain) && counts == taken);
    // Just above: the set's counts everywhere, to 48 spp.
    let s = with(1.01 * gain, 48);
    let ((above, kept), counts, layers, img) = run(&s);
    assert!(kept && above == Some(gain), "{above:?} {kept}");
    assert!(counts.len() == 16 && counts.iter().all(|c| c == &[1, 1, 1]), "{counts:?}");
    let want = (2.0 * 2.0 + 46.0) / 48.0;
    for (name, v) in &layers {
        assert!(v.iter().all(|&x| (x as f64 - want).abs() < 1e-5), "{name}: {:?} against {want}", &v[..4]);
    }
    let (camera_cost, technique_costs) = ray_costs(3);
    let plan = AllocationPlan { tile: 4, pilot_spp: 8, menu: menu(3), camera_cost, technique_costs, min_gain: 1.01 * gain };
    let cpu = Integrator::new(&scene).render_allocated(&s, &plan).unwrap();
    assert!(cpu.tile_counts.iter().all(|c| c == &[1, 1, 1]), "CPU {:?}", cpu.tile_counts);
    let cpu_total: f64 = cpu.image.mean.iter().map(|p| p.x + p.y + p.z).sum();
    let sd = cpu.image.var_of_mean.iter().map(|v| v.x + v.y + v.z).sum::<f64>().sqrt();
    assert!((total(&img) - cpu_total).abs() < 6.0 * sd + 1e-3 * cpu_total, "GPU {} vs CPU {cpu_total} (σ {sd})", total(&img));
}

/// `omis render --allocation adaptive` prints its allocation line, writes
/// the alloc.<tech>.Y layers (mean n_i between 0 and the menu's most); bad
/// combinations are one-line errors.
#[test]
fn render_allocation_adaptive_writes_its_map() {
    use super::common::{omis, tmp};
    let out = tmp("alloc.exr");
    let png = tmp("alloc.png");
    // A 24×16 adaptive render with a 4-spp pilot, and `extra` flags.
    let render = |extra: &[&str]| {
        let mut a = vec!["render", "--width", "24", "--height", "16", "--spp", "16", "--allocation", "adaptive", "--pilot-spp", "4"];
        a.extend_from_slice(extra);
        a.extend(["--out", out.to_str().unwrap(), "--png", png.to_str().unwrap()]);
        omis(&a)
    };
    let (code, stdout, stderr) = render(&["--allocation-tile", "8", "--allocation-costs", "measured"]);
    assert_eq!(code, 0, "{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("allocation=adaptive")).unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("tiles=6") && line.contains("mean_counts=bsdf:") && line.contains("rays_per_camera_sample="), "{line}");
    // The choice's predicted gain over the set's counts (a number), and whether it kept them.
    let gain = line.split("predicted_gain=").nth(1).and_then(|g| g.split(' ').next()).map(|g| g.parse::<f64>());
    assert!(gain.is_some_and(|g| g.is_ok_and(|g| g > 0.0)) && (line.contains(" kept_set=yes ") || line.contains(" kept_set=no ")), "{line}");
    // The measured costs: the camera sample's 1, each technique's positive and finite.
    let costs: Vec<f64> = line.split("costs=").nth(1).unwrap().split(',').map(|c| c.trim().parse().unwrap()).collect();
    assert!(costs.len() == 3 && costs[0] == 1.0 && costs[1..].iter().all(|c| (0.05..100.0).contains(c)), "{line}");
    let layers = omis::output::read_exr_channels(&out).unwrap();
    for name in ["alloc.bsdf.Y", "alloc.light-power.Y"] {
        let (_, v) = layers.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no layer {name}"));
        assert!(v.len() == 24 * 16 && v.iter().all(|&x| (0.0..=2.0).contains(&x)), "{name}");
    }
    // With --aov: the optimal estimator's layers beside the map, from the solved values with their counts word.
    let acc = tmp("alloc-aov.omisacc");
    let (code, _, stderr) = render(&["--aov", "--accumulators", acc.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let layers = omis::output::read_exr_channels(&out).unwrap();
    for name in ["alpha.bsdf.R", "cond.Y", "weight.light-power.Y", "technique.bsdf.G", "alloc.bsdf.Y"] {
        let (_, v) = layers.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no layer {name} with --aov"));
        assert!(v.iter().all(|x| x.is_finite()), "{name}");
    }
    // The same α from the file's f64 solve (`merge --aov`, the allocated solved layout on the host).
    let merged = tmp("alloc-aov-merged.exr");
    let (code, _, stderr) = omis(&["merge", acc.to_str().unwrap(), "--aov", "--out", merged.to_str().unwrap(), "--png", png.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let host = omis::output::read_exr_channels(&merged).unwrap();
    let layer = |l: &omis::output::Channels, name: &str| l.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no {name}")).1.clone();
    let (gpu_alpha, host_alpha) = (layer(&layers, "alpha.light-power.R"), layer(&host, "alpha.light-power.R"));
    let peak = host_alpha.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let close = gpu_alpha.iter().zip(&host_alpha).filter(|(g, h)| (*g - *h).abs() <= 1e-2 * peak).count();
    assert!(peak > 0.0 && close >= 9 * gpu_alpha.len() / 10, "GPU and host α agree in {close} of {} pixels", gpu_alpha.len());
    for (args, want) in [
        (vec!["--allocation", "sometimes"], "unknown --allocation"),
        (vec!["--allocation", "adaptive", "--max-depth", "1"], "shades none"),
        (vec!["--allocation", "adaptive", "--pilot-spp", "0"], "at least 1"),
        (vec!["--allocation", "adaptive", "--allocation-costs", "1,2"], "3 positive costs"),
        (vec!["--allocation", "adaptive", "--allocation-costs", "cheap"], "--allocation-costs 'cheap'"),
    ] {
        let mut a = vec!["render", "--width", "8", "--height", "8", "--spp", "4", "--out", out.to_str().unwrap(), "--png", png.to_str().unwrap()];
        a.extend(args.iter());
        let (code, _, stderr) = omis(&a);
        assert!(code != 0 && stderr.contains(want) && stderr.trim().lines().count() == 1, "{args:?}: {code} {stderr}");
    }
}

/// The pilot draws its pairs (2 of each technique at vertex 1) for its first
/// quarter only (`settings::pair_points`), the set's counts after: a render
/// that ends with its 8-spp pilot (no choice) drew 2 of each for 2 camera
/// samples and 1 for 6, a mean of 1.25 in every pixel's map, 3.5 rays per
/// camera sample (2.0 and 5 before).
#[test]
fn the_pilot_draws_its_pairs_for_a_quarter_of_its_samples() {
    use super::common::{omis, tmp};
    let out = tmp("alloc-pairs.exr");
    let (code, stdout, stderr) =
        omis(&["render", "--width", "16", "--height", "8", "--spp", "8", "--allocation", "adaptive", "--pilot-spp", "8", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("allocation=adaptive")).unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("mean_counts=bsdf:1.250,light-power:1.250") && line.contains("rays_per_camera_sample=3.500"), "{line}");
    let layers = omis::output::read_exr_channels(&out).unwrap();
    for name in ["alloc.bsdf.Y", "alloc.light-power.Y"] {
        let (_, v) = layers.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no layer {name}"));
        assert!(v.len() == 16 * 8 && v.iter().all(|&x| x == 1.25), "{name}: {:?}", &v[..4]);
    }
    assert_eq!(omis::settings::pair_points(8), 2);
    assert_eq!(omis::settings::pair_points(4), 1);
    assert_eq!(omis::settings::pair_points(1), 1);
}

/// `omis compare` with `optimal@adaptive` beside `optimal`: both curves in
/// summary.csv and errors.csv, the adaptive one's final image finite; an
/// allocation it cannot run is an error.
#[test]
fn compare_runs_adaptive_beside_fixed() {
    use super::common::{omis, tmp};
    let d = tmp("compare-adaptive");
    let args = ["compare", "--time", "0.3", "--width", "16", "--height", "16", "--reference-spp", "64", "--out", d.to_str().unwrap()];
    let (code, _, stderr) = omis(&[&args[..], &["--methods", "optimal,optimal@adaptive", "--pilot-spp", "2"]].concat());
    assert_eq!(code, 0, "{stderr}");
    let summary = std::fs::read_to_string(d.join("summary.csv")).unwrap();
    assert!(summary.lines().any(|l| l.starts_with("optimal@adaptive,")) && summary.lines().any(|l| l.starts_with("optimal,")), "{summary}");
    let errors = std::fs::read_to_string(d.join("errors.csv")).unwrap();
    assert!(errors.lines().filter(|l| l.starts_with("optimal@adaptive,")).count() >= 2, "{errors}");
    let img = omis::util::image::read_exr(&d.join("optimal_adaptive.exr")).unwrap();
    assert!(img.pixels.iter().flatten().all(|v| v.is_finite()) && total(&img) > 0.0);
    let (code, _, stderr) = omis(&[&args[..], &["--methods", "optimal@adaptive", "--max-depth", "1"]].concat());
    assert!(code != 0 && stderr.contains("shades none"), "{stderr}");
}

/// `--accumulators` of an adaptive render (version 5, with the
/// allocation's sums): `merge` of the file alone solves to the render's
/// image (f64 against the GPU's f32 solve); merged with a fixed render of
/// another seed (its sums converted: Σ f S, Σ W and M_k from A, b and M;
/// exact: `accum::merge`'s unit test) the image is within noise of the
/// fixed render's (one 16² image's mean has σ ≈ 5 % here; a misplaced
/// block is off by far more); two adaptive files merge too. Direct light
/// and paths (D = 3: two optimal systems, each with its allocation block).
#[test]
fn adaptive_accumulators_merge_with_fixed_ones() {
    for depth in ["2", "3"] {
        accumulators_merge(depth);
    }
}

fn accumulators_merge(depth: &str) {
    use super::common::{omis, tmp};
    let d = tmp(&format!("alloc-acc-{depth}"));
    std::fs::create_dir_all(&d).unwrap();
    let p = |n: &str| d.join(n).to_str().unwrap().to_string();
    let render = |name: &str, seed: &str, extra: &[&str]| {
        let mut a = vec!["render", "--width", "16", "--height", "16", "--spp", "32", "--seed", seed, "--max-depth", depth];
        a.extend(extra);
        let (exr, png, acc) = (p(&format!("{name}.exr")), p(&format!("{name}.png")), p(&format!("{name}.omisacc")));
        a.extend(["--out", &exr, "--png", &png, "--accumulators", &acc]);
        let (code, _, stderr) = omis(&a);
        assert_eq!(code, 0, "{name}: {stderr}");
    };
    let adaptive = ["--allocation", "adaptive", "--pilot-spp", "4", "--allocation-tile", "4"];
    render("a1", "1", &adaptive);
    render("a2", "2", &adaptive);
    render("f3", "3", &[]);
    let mean = |f: &str| {
        let img = omis::util::image::read_exr(std::path::Path::new(&p(f))).unwrap();
        total(&img) / (3.0 * img.pixels.len() as f64)
    };
    let merge = |files: &[&str], out: &str| {
        let mut a = vec!["merge".to_string()];
        a.extend(files.iter().map(|f| p(f)));
        a.extend(["--out".into(), p(&format!("{out}.exr")), "--png".into(), p(&format!("{out}.png"))]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (code, stdout, stderr) = omis(&a);
        assert_eq!(code, 0, "{stderr}");
        stdout
    };
    merge(&["a1.omisacc"], "m1");
    let (a1, m1) =
        (omis::util::image::read_exr(std::path::Path::new(&p("a1.exr"))).unwrap(), omis::util::image::read_exr(std::path::Path::new(&p("m1.exr"))).unwrap());
    let worst = a1.pixels.iter().flatten().zip(m1.pixels.iter().flatten()).map(|(x, y)| (x - y).abs() / (x.abs() + 1e-2)).fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "D = {depth}: the file's solve differs from the render's image by {worst} (relative)");
    let out = merge(&["a1.omisacc", "f3.omisacc"], "mixed");
    assert!(out.contains("spp=64"), "{out}");
    // The merged file records how each render allocated, in seed order.
    let (code, _, stderr) =
        omis(&["merge", &p("a1.omisacc"), &p("f3.omisacc"), "--out", &p("mixed2.exr"), "--png", &p("mixed2.png"), "--accumulators", &p("mixed.omisacc")]);
    assert_eq!(code, 0, "{stderr}");
    let header = omis::accum::Accumulators::read(std::path::Path::new(&p("mixed.omisacc"))).unwrap().header;
    assert_eq!(header.seeds, [1, 3]);
    assert_eq!(header.allocations, ["adaptive tile=4 pilot_spp=4 costs=rays min_gain=1.1", "fixed"]);
    assert!(out.contains(r#"allocations=["adaptive tile=4 pilot_spp=4 costs=rays min_gain=1.1", "fixed"]"#), "{out}");
    merge(&["a1.omisacc", "a2.omisacc"], "both");
    let (mixed, fixed) = (mean("mixed.exr"), mean("f3.exr"));
    assert!((mixed - fixed).abs() < 0.2 * fixed, "D = {depth}: merged adaptive + fixed mean {mixed} vs fixed {fixed}");
    assert!((mean("both.exr") - fixed).abs() < 0.2 * fixed);
}

/// Adaptive = fixed within noise beyond the Cornell box: the many-light
/// corridor (three techniques: trained and uniform selection beside BSDF
/// sampling, the menu of 0/1 counts) and spheres under the HDR sky (BSDF
/// and environment sampling; the glossy and near-mirror spheres), with the
/// direct optimal estimator (the heuristics: the Cornell box test); 6
/// seeds each, the spread measured across seeds. (Each scene builds three
/// kernels: fixed, pilot, allocated; the staircase's would add a minute of
/// JIT on lavapipe.)
#[test]
fn gpu_adaptive_agrees_with_fixed_on_more_scenes() {
    use omis::scene::{load_gltf_slice, Environment};
    let g = super::common::gpu();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (sky, _) = Environment::load(&root.join("assets/sky.exr"), 1.0, 0.0).unwrap();
    let spheres = load_gltf_slice(&std::fs::read(root.join("assets/spheres.gltf")).unwrap(), "spheres").unwrap().with_environment(sky);
    let scenes = [Scene::many_lights(), spheres];
    for scene in &scenes {
        let r = Renderer::new(&g.ctx, &g.pass, scene).unwrap();
        let samples = if scene.environment.is_some() {
            omis::settings::resolve_techniques(None, None, None, scene.emitters.len(), true).unwrap()
        } else {
            omis::settings::default_samples(scene.emitters.len())
        };
        for method in [Method::Optimal] {
            let base = Settings { samples: samples.clone(), ..Settings::new(16, 12, 32, method) };
            let (mut a, mut f) = (Vec::new(), Vec::new());
            for seed in 0..6 {
                let (img, _) = r.render(&Settings { seed, allocation: adaptive(4, 4), ..base.clone() }, &mut |_, _| {}).unwrap();
                assert!(img.pixels.iter().flatten().all(|v| v.is_finite()), "{} {method:?}: a non-finite pixel", scene.name);
                a.push(total(&img));
                f.push(total(&r.render(&Settings { seed: 50 + seed, ..base.clone() }, &mut |_, _| {}).unwrap().0));
            }
            let ((ma, sa), (mf, sf)) = (stats(&a), stats(&f));
            let sd = (sa * sa + sf * sf).sqrt();
            assert!((ma - mf).abs() < 4.0 * sd + 1e-3 * mf.abs(), "{} {method:?}: adaptive {ma} vs fixed {mf} (σ {sd})", scene.name);
        }
    }
}

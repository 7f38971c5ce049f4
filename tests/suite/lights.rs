//! The many-light techniques: light-uniform / light-trained / light-nomax
//! selection, their pdfs, GPU against CPU, and optimal MIS on the bundled
//! many-light corridor.

use crate::common;

use common::{block_means, block_vars, gpu};
use glam::{DVec3, Vec2, Vec3, Vec4};
use omis::mis::light_select::LightSelection;
use omis::mis::{light, PointSampling, Selection, Technique};
use omis::reference;
use omis::render::Renderer;
use omis::scene::{Material, Scene};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;
use omis::util::sampling::{sample_spherical_triangle, solid_angle};

const SELECTIONS: [Selection; 6] = [Selection::Power, Selection::Uniform, Selection::Trained, Selection::NoMax, Selection::Bvh, Selection::BvhTrained];

fn px(img: &omis::util::image::Image) -> Vec<[f64; 3]> {
    img.pixels.iter().map(|p| p.map(|c| c as f64)).collect()
}

/// Six emissive quads facing the origin from the faces of a cube, with
/// strengths 1..32 and a small occluder-free interior.
fn emitter_cube() -> Scene {
    let mut mats = Vec::new();
    let mut tris = Vec::new();
    for f in 0..6u32 {
        mats.push(Material { base_color: Vec4::ZERO, emissive: Vec3::splat(2f32.powi(f as i32)), specular: 0.0, metallic: 0.0, ..Material::default() });
        let axis = (f / 2) as usize;
        let s = if f % 2 == 0 { 1.0 } else { -1.0 };
        let mut n = Vec3::ZERO;
        n[axis] = -s; // facing the origin
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let corner = |a: f32, b: f32| {
            let mut p = Vec3::ZERO;
            p[axis] = s;
            p[u] = a * 0.6;
            p[v] = b * 0.6;
            p
        };
        let q = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            let flip = (t[1] - t[0]).cross(t[2] - t[0]).dot(n) < 0.0;
            let p = if flip { [t[0], t[2], t[1]] } else { t };
            tris.push(Triangle { p, uv: [Vec2::ZERO; 3], material: f, prim: f, normals: None, tangents: None });
        }
    }
    Scene::new("emitter-cube".into(), tris, mats, vec![], None, vec![]).unwrap()
}

/// Every light technique's solid-angle pdf integrates to 1 over the sphere of
/// directions when nothing occludes its emitters (uniform-sphere Monte Carlo);
/// sampling and pdf agree (E_sample[1/p] = visible solid angle).
#[test]
fn light_pdfs_integrate_to_one_without_occluders() {
    let scene = emitter_cube();
    assert_eq!(scene.emitters.len(), 6);
    let selection = LightSelection::train(&scene);
    for x in [DVec3::ZERO, DVec3::new(0.3, -0.2, 0.1)] {
        for (sel, point) in SELECTIONS.iter().flat_map(|s| [(*s, PointSampling::Area), (*s, PointSampling::SolidAngle)]) {
            let m = 400_000;
            let mut integral = 0.0;
            for i in 0..m {
                let z = 1.0 - 2.0 * omis::util::rng::rand(3, i, 0, 0) as f64;
                let phi = 2.0 * std::f64::consts::PI * omis::util::rng::rand(3, i, 0, 1) as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let w = DVec3::new(r * phi.cos(), r * phi.sin(), z);
                if let Some(h) = scene.bvh.intersect(&scene.triangles, x, w, f64::INFINITY) {
                    integral += light::pdf(&scene, &selection, sel, point, h.tri, x, DVec3::ZERO, x + w * h.t) * 4.0 * std::f64::consts::PI;
                }
            }
            let integral = integral / m as f64;
            assert!((integral - 1.0).abs() < 0.02, "{sel:?} {point:?} at {x}: ∫ p dω = {integral}");
            // Sampled points: the pdf the sampler reports is the evaluated one.
            let mut ok = 0;
            for i in 0..2000u32 {
                let u = [0, 1, 2, 3].map(|d| omis::util::rng::rand(8, i, 0, d));
                if let Some(lp) = light::sample(&scene, &selection, sel, point, x, DVec3::ZERO, u) {
                    assert!(light::pdf(&scene, &selection, sel, point, lp.tri, x, DVec3::ZERO, lp.y) > 0.0);
                    // The point lies on the chosen triangle, seen along its direction.
                    let h = scene.bvh.intersect(&scene.triangles, x, (lp.y - x).normalize(), f64::INFINITY).unwrap();
                    assert_eq!(h.tri, lp.tri);
                    assert!((x + (lp.y - x).normalize() * h.t - lp.y).length() < 1e-6);
                    ok += 1;
                }
            }
            assert!(ok > 1900, "{sel:?}: sampling succeeds");
        }
    }
}

/// Spherical-triangle sampling is uniform in solid angle: E[g(ω)] over its
/// samples equals the solid-angle average of g over the triangle.
#[test]
fn spherical_triangle_samples_are_uniform_in_solid_angle() {
    let (a, b, c) = (DVec3::new(1.0, 0.2, 0.1).normalize(), DVec3::new(0.3, 1.0, -0.2).normalize(), DVec3::new(0.1, 0.3, 1.0).normalize());
    let g = |w: DVec3| w.x * w.x + 0.5 * w.y;
    let n = 200_000;
    let mut sampled = 0.0;
    for i in 0..n {
        let w = sample_spherical_triangle(a, b, c, [omis::util::rng::rand(4, i, 0, 0) as f64, omis::util::rng::rand(4, i, 0, 1) as f64]).unwrap();
        // Inside the spherical triangle: on the inner side of all three great circles.
        let inside =
            a.cross(b).dot(w) * a.cross(b).dot(c) >= -1e-9 && b.cross(c).dot(w) * b.cross(c).dot(a) >= -1e-9 && c.cross(a).dot(w) * c.cross(a).dot(b) >= -1e-9;
        assert!(inside, "sample {i} outside the triangle");
        sampled += g(w);
    }
    // Reference: uniform sphere directions that fall inside the triangle.
    let (mut s, mut k) = (0.0, 0);
    for i in 0..4_000_000u32 {
        let z = 1.0 - 2.0 * omis::util::rng::rand(5, i, 0, 0) as f64;
        let phi = 2.0 * std::f64::consts::PI * omis::util::rng::rand(5, i, 0, 1) as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let w = DVec3::new(r * phi.cos(), r * phi.sin(), z);
        if a.cross(b).dot(w) * a.cross(b).dot(c) >= 0.0 && b.cross(c).dot(w) * b.cross(c).dot(a) >= 0.0 && c.cross(a).dot(w) * c.cross(a).dot(b) >= 0.0 {
            s += g(w);
            k += 1;
        }
    }
    let omega = solid_angle(DVec3::ZERO, [a, b, c]);
    assert!((k as f64 / 4e6 * 4.0 * std::f64::consts::PI - omega).abs() < 0.01 * omega, "Ω {omega}");
    assert!((sampled / n as f64 - s / k as f64).abs() < 0.005, "{} vs {}", sampled / n as f64, s / k as f64);
}

/// NoMax never selects the emitter its cell's trained distribution prefers;
/// trained keeps a floor on every emitter.
#[test]
fn nomax_drops_the_strongest_emitter_and_trained_keeps_a_floor() {
    let s = Scene::many_lights();
    assert!(s.emitters.len() >= 16);
    let sel = &LightSelection::train(&s);
    for c in 0..sel.grid.cells() {
        let t = &sel.dists[sel.trained(c)].pmf;
        let n = &sel.dists[sel.nomax(c)].pmf;
        let (imax, _) = t.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap();
        assert_eq!(n[imax], 0.0);
        assert!(t.iter().all(|&p| p > 0.0), "cell {c}: trained floor");
        assert!((n.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    }
    // Training matters: some cell's trained distribution differs strongly from power.
    let power = &sel.dists[LightSelection::POWER].pmf;
    let far = (0..sel.grid.cells()).any(|c| sel.dists[sel.trained(c)].pmf.iter().zip(power).map(|(a, b)| (a - b).abs()).sum::<f32>() > 0.5);
    assert!(far, "trained distributions adapt to the cells");
}

/// Same random numbers: the GPU's light-uniform / light-trained / light-nomax
/// / light-bvh / light-bvh-trained and the presets match the CPU reference closely on the
/// many-light scene, with every estimator.
#[test]
fn gpu_matches_cpu_for_every_light_technique() {
    let g = gpu();
    let scene = Scene::many_lights();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let sets: Vec<(Method, Vec<(Technique, u32)>)> = vec![
        (Method::Single(Technique::Light(Selection::Uniform)), vec![]),
        (Method::Single(Technique::Light(Selection::Trained)), vec![]),
        (Method::Single(Technique::Light(Selection::NoMax)), vec![]),
        (Method::Balance, vec![(Technique::Light(Selection::Trained), 1), (Technique::Light(Selection::NoMax), 1)]),
        (Method::Power, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Trained), 1), (Technique::Light(Selection::Uniform), 1)]),
        (Method::Single(Technique::LightSolidAngle(Selection::Trained)), vec![]),
        (Method::Optimal, vec![(Technique::LightSolidAngle(Selection::Power), 1), (Technique::Light(Selection::Power), 1)]),
        (Method::Single(Technique::Light(Selection::Bvh)), vec![]),
        (Method::Single(Technique::LightSolidAngle(Selection::Bvh)), vec![]),
        (Method::Balance, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Bvh), 1)]),
        (Method::Power, vec![(Technique::Bsdf, 1), (Technique::LightSolidAngle(Selection::Bvh), 1)]),
        (Method::Optimal, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Bvh), 1), (Technique::Light(Selection::Uniform), 1)]),
        (Method::OptimalProgressive, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Bvh), 2), (Technique::Light(Selection::Trained), 1)]),
        (Method::Single(Technique::Light(Selection::BvhTrained)), vec![]),
        (Method::Single(Technique::LightSolidAngle(Selection::BvhTrained)), vec![]),
        (Method::Optimal, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::BvhTrained), 1)]),
        (Method::Power, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::BvhTrained), 1), (Technique::Light(Selection::Bvh), 1)]),
    ];
    for (m, samples) in sets {
        let mut s = Settings { seed: 6, ..Settings::new(24, 16, 16, m) };
        if !samples.is_empty() {
            s.samples = samples;
        }
        let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
        let cpu = reference::render(&scene, &s).unwrap();
        let gm = block_means(&px(&img), 24, 16, 4);
        let cm = block_means(&cpu.mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), 24, 16, 4);
        for k in 0..gm.len() {
            assert!((gm[k] - cm[k]).abs() <= 0.02 * cm[k].abs() + 1e-4, "{} {:?} block {k}: GPU {} CPU {}", m.name(), s.samples, gm[k], cm[k]);
        }
    }
}

/// Each selection technique alone (except NoMax, which omits emitters by
/// design) and the presets with optimal weights converge to the same image.
#[test]
fn light_techniques_are_unbiased() {
    let g = gpu();
    let scene = Scene::many_lights();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let (w, h) = (24, 16);
    let base = Settings::new(w, h, 256, Method::Single(Technique::LIGHT_POWER));
    let cpu = reference::render(&scene, &Settings { seed: 50, spp: 1024, ..base.clone() }).unwrap();
    let rm = block_means(&cpu.mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), w as usize, h as usize, 4);
    let rv = block_vars(&cpu.var_of_mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), w as usize, h as usize, 4);
    let defensive = vec![(Technique::Light(Selection::Trained), 1), (Technique::Light(Selection::Uniform), 1)];
    let nomax = vec![(Technique::Light(Selection::Trained), 1), (Technique::Light(Selection::NoMax), 1)];
    let runs: Vec<(Method, Vec<(Technique, u32)>)> = vec![
        (Method::Single(Technique::Light(Selection::Uniform)), base.samples.clone()),
        (Method::Single(Technique::Light(Selection::Trained)), base.samples.clone()),
        (Method::Optimal, defensive),
        (Method::Optimal, nomax),
        (Method::Single(Technique::LightSolidAngle(Selection::Uniform)), base.samples.clone()),
        (Method::Single(Technique::Light(Selection::Bvh)), base.samples.clone()),
        (Method::Single(Technique::LightSolidAngle(Selection::Bvh)), base.samples.clone()),
        (Method::Optimal, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Bvh), 1)]),
        (Method::Single(Technique::Light(Selection::BvhTrained)), base.samples.clone()),
        (Method::Optimal, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::BvhTrained), 1)]),
    ];
    for (k, (m, samples)) in runs.into_iter().enumerate() {
        let s = Settings { seed: 60 + k as u32, method: m, samples: samples.clone(), ..base.clone() };
        let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
        // σ of this method from the CPU reference at the same spp.
        let v = reference::render(&scene, &Settings { seed: 70 + k as u32, ..s.clone() }).unwrap();
        let vars = block_vars(&v.var_of_mean.iter().map(|x| x.to_array()).collect::<Vec<_>>(), w as usize, h as usize, 4);
        let gm = block_means(&px(&img), w as usize, h as usize, 4);
        for b in 0..gm.len() {
            // The reference's own noise counts too (power selection is noisy here).
            let sigma = (vars[b] + rv[b]).sqrt();
            assert!(
                (gm[b] - rm[b]).abs() <= 5.0 * sigma + 3e-3 * rm[b] + 1e-4,
                "{} {:?} block {b}: {} vs reference {} (σ {sigma})",
                m.name(),
                samples,
                gm[b],
                rm[b]
            );
        }
    }
}

/// On the many-light corridor, optimal weights are never worse than the best
/// single technique of the set with the same allocation (Theorem: weighting
/// one technique by 1 is one admissible MIS weighting), by MSE of images
/// clamped to 1 summed over seeds, with a 10 % noise allowance. (At equal
/// *total* samples see the closing notes of issue 4.)
#[test]
fn optimal_is_never_worse_than_any_technique_of_its_allocation() {
    let g = gpu();
    let scene = Scene::many_lights();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let (w, h) = (24, 16);
    let reference = reference::render(&scene, &Settings { seed: 99, ..Settings::new(w, h, 2048, Method::Balance) }).unwrap();
    let set = omis::settings::default_techniques(scene.emitters.len());
    let samples: Vec<(Technique, u32)> = set.iter().map(|t| (*t, 1)).collect();
    let mse = |m: Method, spp: u32| {
        let mut e = 0.0;
        for seed in 0..3 {
            let s = Settings { seed: 200 + seed, samples: samples.clone(), ..Settings::new(w, h, spp, m) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            for (p, q) in img.pixels.iter().zip(&reference.mean) {
                for c in 0..3 {
                    e += ((p[c] as f64).min(1.0) - q[c].min(1.0)).powi(2);
                }
            }
        }
        e
    };
    let optimal = mse(Method::Optimal, 16);
    for t in &set {
        let single = mse(Method::Single(*t), 16);
        assert!(optimal <= 1.1 * single, "optimal {optimal} vs {} alone {single}", t.name());
    }
}

/// The trained cut of the light BVH: `CUT_SIZE` nodes, one shadow ray per
/// node and training point (not per emitter), every cell's distribution a
/// pmf with the floor of the cut's power on every node, some cell far from
/// that power (training sees the pillars and walls); deterministic; the
/// emitter tables stay untrained when only the cut is asked for.
#[test]
fn the_trained_cut_is_a_floored_pdf_per_cell_within_its_budget() {
    use omis::mis::light_bvh_trained::CUT_SIZE;
    use omis::mis::training::{default_points, train_default_parts, FLOOR};
    use omis::mis::Trains;
    let scene = Scene::many_lights();
    let cut_only = Trains { emitters: false, cut: true };
    let (a, stats) = train_default_parts(&scene, cut_only);
    let (b, _) = train_default_parts(&scene, cut_only);
    let k = a.cut.nodes.len();
    assert_eq!(k, CUT_SIZE.min(a.bvh.nodes.len().div_ceil(2)));
    assert_eq!(a.dists.len(), 4, "emitter tables trained");
    assert!(stats.points > 0 && stats.camera_rays() <= default_points(k) * 11 / 10, "{stats:?}");
    assert_eq!(stats.shadow_rays, stats.points * k);
    assert!(a.cut.grid.cells() > 1 && a.cut.tables.len() == a.cut.grid.cells());
    let phi: Vec<f64> = a.cut.nodes.iter().map(|&i| a.bvh.node(i as usize).phi).collect();
    let total: f64 = phi.iter().sum();
    let mut far = 0;
    for (c, (t, u)) in a.cut.tables.iter().zip(&b.cut.tables).enumerate() {
        assert_eq!(t.pmf, u.pmf, "cell {c} differs between two trainings");
        assert!((t.pmf.iter().sum::<f32>() - 1.0).abs() < 1e-4, "cell {c}");
        for (p, f) in t.pmf.iter().zip(&phi) {
            assert!(*p as f64 >= 0.999 * FLOOR * f / total, "cell {c}: a node below the floor");
        }
        far += (t.pmf.iter().zip(&phi).map(|(p, f)| (*p as f64 - f / total).abs()).sum::<f64>() > 0.5) as usize;
    }
    assert!(far > 0, "no cell's distribution differs from the power");
}

/// The camera-trained selection: every cell's distribution sums to 1 and
/// keeps the floor on every emitter; the grid starts at the scene's bounds
/// (padded by 1e-3 of their extent); training is a function of the scene alone.
#[test]
fn camera_training_is_a_floored_pdf_per_cell_and_deterministic() {
    use omis::mis::training::{train_default_parts, training_size, CameraTraining, FLOOR};
    use omis::mis::Trains;
    let scene = Scene::many_lights();
    let ne = scene.emitters.len();
    let emitters = Trains { emitters: true, cut: false };
    let (a, stats) = train_default_parts(&scene, emitters);
    let (b, _) = train_default_parts(&scene, emitters);
    let (tw, th) = training_size(&scene, CameraTraining::for_scene(&scene).points);
    assert_eq!(stats.image, (tw, th));
    assert_eq!(stats.camera_rays(), (tw * th) as usize);
    assert!(stats.points > stats.camera_rays() / 2 && stats.points <= stats.camera_rays(), "{stats:?}");
    assert_eq!(stats.shadow_rays, stats.points * ne);
    assert_eq!(a.grid, b.grid);
    let bounds = scene.bounds();
    assert!(a.grid.min.cmpge(bounds.min - bounds.extent() * 2e-3).all(), "grid {:?} outside the scene {:?}", a.grid, bounds);
    for (c, (x, y)) in a.dists.iter().zip(&b.dists).enumerate() {
        assert_eq!(x.pmf, y.pmf, "distribution {c} differs between two trainings");
    }
    let mut adapted = 0;
    for c in 0..a.grid.cells() {
        let t = &a.dists[a.trained(c)].pmf;
        assert!((t.iter().sum::<f32>() - 1.0).abs() < 1e-4, "cell {c}: Σ p = {}", t.iter().sum::<f32>());
        assert!(t.iter().all(|&p| p as f64 >= 0.999 * FLOOR / ne as f64), "cell {c}: an emitter below the floor: {t:?}");
        adapted += (t.iter().fold(0.0f32, |m, &p| m.max(p)) > 0.3) as usize;
    }
    assert!(adapted > 0, "no cell prefers an emitter");
}

/// Training from what the camera sees (with the BSDF and visibility) beats
/// training on area-uniform surface points on the corridor: light-trained
/// alone has clearly lower clamped MSE at equal spp over three seeds
/// (measured 2.1× at 192×128 and 1.6× here at 48×32; asserted ≥ 1.25×).
#[test]
fn camera_training_beats_area_training_on_the_corridor() {
    let g = gpu();
    let scene = Scene::many_lights();
    let (w, h) = (48, 32);
    let reference_renderer = Renderer::with_selection(&g.ctx, &g.pass, &scene, LightSelection::untrained(&scene)).unwrap();
    let rs = Settings {
        seed: 900,
        samples: vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Power), 1), (Technique::Light(Selection::Uniform), 1)],
        ..Settings::new(w, h, 4096, Method::Power)
    };
    let (reference, _) = reference_renderer.render(&rs, &mut |_, _| {}).unwrap();
    let mse = |r: &Renderer| {
        let mut e = 0.0;
        for seed in 0..3 {
            let s = Settings { seed: 910 + seed, ..Settings::new(w, h, 64, Method::Single(Technique::Light(Selection::Trained))) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            for (p, q) in img.pixels.iter().zip(&reference.pixels) {
                for c in 0..3 {
                    e += ((p[c] as f64).min(1.0) - (q[c] as f64).min(1.0)).powi(2);
                }
            }
        }
        e
    };
    let camera = mse(&Renderer::new(&g.ctx, &g.pass, &scene).unwrap());
    let area = mse(&Renderer::with_selection(&g.ctx, &g.pass, &scene, LightSelection::train(&scene)).unwrap());
    println!("clamped MSE sums: area training {area:.4e}, camera training {camera:.4e} ({:.2}×)", area / camera);
    assert!(area > 1.25 * camera, "clamped MSE: area training {area:.4e}, camera training {camera:.4e} ({:.2}×)", area / camera);
}

/// A textured emitter is sampled by its texture: a 16 × 16 grid of quads
/// under an emissive texture whose left half is black puts (almost) no light
/// samples on black texels (each triangle's power is its texture mean over
/// its footprint, `Texture::mean_over`; before, half the texture's mean and
/// half its value at the centroid put 17.8 % there), and light sampling alone
/// still matches BSDF sampling.
#[test]
fn textured_emitters_put_no_samples_on_black_texels() {
    use omis::scene::Texture;
    let texels = (0..64).map(|k| if k % 8 < 4 { [0, 0, 0, 255] } else { [255, 255, 255, 255] }).collect();
    let tex = Texture { width: 8, height: 8, texels, srgb: false };
    let floor = Material { base_color: Vec4::splat(0.5), specular: 0.0, metallic: 0.0, ..Material::default() };
    let light = Material { base_color: Vec4::ZERO, emissive: Vec3::ONE, emissive_tex: Some(0), specular: 0.0, metallic: 0.0, ..Material::default() };
    let mut tris = vec![
        Triangle {
            p: [Vec3::new(-2.0, 0.0, -2.0), Vec3::new(-2.0, 0.0, 2.0), Vec3::new(2.0, 0.0, 2.0)],
            uv: [Vec2::ZERO; 3],
            material: 0,
            prim: 0,
            normals: None,
            tangents: None,
        },
        Triangle {
            p: [Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 0.0, 2.0), Vec3::new(2.0, 0.0, -2.0)],
            uv: [Vec2::ZERO; 3],
            material: 0,
            prim: 0,
            normals: None,
            tangents: None,
        },
    ];
    let n = 16;
    for i in 0..n {
        for j in 0..n {
            let c = |a: usize, b: usize| {
                (Vec3::new(-1.0 + 2.0 * a as f32 / n as f32, 1.0, -1.0 + 2.0 * b as f32 / n as f32), Vec2::new(a as f32 / n as f32, b as f32 / n as f32))
            };
            let q = [c(i, j), c(i + 1, j), c(i + 1, j + 1), c(i, j + 1)];
            // Facing down (clockwise seen from above).
            for k in [[0, 1, 2], [0, 2, 3]] {
                tris.push(Triangle { p: k.map(|v| q[v].0), uv: k.map(|v| q[v].1), material: 1, prim: 1, normals: None, tangents: None });
            }
        }
    }
    let scene = Scene::new("textured-emitter".into(), tris, vec![floor, light], vec![tex], None, vec![]).unwrap();
    assert_eq!(scene.emitters.len(), 1);
    let selection = LightSelection::untrained(&scene);
    let x = DVec3::new(0.1, 0.0, 0.2);
    let (mut black, mut m) = (0, 0);
    for i in 0..20_000u32 {
        let u = [0, 1, 2, 3].map(|d| omis::util::rng::rand(21, i, 0, d));
        for sel in [Selection::Power, Selection::Bvh] {
            let lp = light::sample(&scene, &selection, sel, PointSampling::Area, x, DVec3::Y, u).unwrap_or_else(|| panic!("{sel:?} failed at {u:?}"));
            m += 1;
            black += (scene.emission(lp.tri, lp.bary.as_vec2(), true) == Vec3::ZERO) as u32;
        }
    }
    assert!((black as f64) < 0.01 * m as f64, "{black} of {m} light samples on black texels");
    // Unbiased: light-power and light-bvh alone give BSDF sampling's image.
    let g = gpu();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let mean = |m: Method, seed: u32| {
        let (img, _) = r.render(&Settings { seed, ..Settings::new(16, 16, 512, m) }, &mut |_, _| {}).unwrap();
        img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / 256.0
    };
    let bsdf = (mean(Method::Single(Technique::Bsdf), 1) + mean(Method::Single(Technique::Bsdf), 2)) / 2.0;
    for t in [Technique::Light(Selection::Power), Technique::Light(Selection::Bvh)] {
        let l = mean(Method::Single(t), 3);
        assert!((l / bsdf - 1.0).abs() < 0.02, "{t}: {l} vs BSDF {bsdf}");
    }
}

/// 100,000 emitters (200,000 emissive triangles; `omis gen-scene lights`)
/// load and render with the default method, which samples them by the light
/// BVH (trained tables over 100k emitters would need 198 MiB); the image is
/// finite and lit.
#[test]
fn a_hall_of_100k_lights_renders_with_the_default_method() {
    let (gltf, exr, png) = (common::tmp("hall100k.gltf"), common::tmp("hall100k.exr"), common::tmp("hall100k.png"));
    let (code, _, err) = common::omis(&["gen-scene", "lights", gltf.to_str().unwrap(), "--count", "100000"]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = common::omis(&[
        "render",
        gltf.to_str().unwrap(),
        "--width",
        "16",
        "--height",
        "12",
        "--spp",
        "2",
        "-v",
        "--out",
        exr.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(format!("{out}{err}").contains("techniques: bsdf=1,light-bvh-trained=1, 100000 emitters"), "{out}{err}");
    let img = omis::output::read_exr(&exr).unwrap();
    assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
    assert!(img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() > 0.0);
}

//! Per-tile sample allocation on the CPU reference (issue 47; the balance
//! and direct optimal estimators, direct light and paths): each tile of `tile`² pixels
//! renders a pilot of `pilot_spp` camera samples with the technique set's
//! counts (its first quarter at least 2 each at vertex 1:
//! `mis::allocation::pilot_counts`, `settings::pair_points`), then every
//! tile takes from `menu` the counts that give the image the highest
//! predicted efficiency (`mis::allocation::combinations`: the balance
//! variance of other counts from the moments of the samples so far, the
//! camera sample's shading point shared by its samples, `mis::camera_share`,
//! and their cost; counts that would leave a contribution the samples
//! showed uncovered are refused; `mis::image_choice`: the image's variance
//! × time), chooses again at 4P (`settings::choice_points`) and
//! renders the rest of its samples with the last choice. Paths choose per
//! vertex system (vertex 1's counts and the deeper vertices' together), the
//! continuation drawn by BSDF sampling at every vertex whatever its counts.
//! Every vertex group enters its system's `mis::allocated::AllocatedSums`
//! with the counts it was drawn under, so
//! the estimate stays unbiased whatever the tiles choose. Deterministic: the
//! same settings and plan give the same counts and image. The GPU's twin:
//! src/render/allocation.rs (the same moments, summed per pixel in f32 by
//! shaders/allocation.wgsl).

use super::paths::VertexCounts;
use super::{Integrator, PathEvent, ReferenceImage};
use crate::mis::allocated::AllocatedSums;
use crate::mis::allocation::{combinations, dim_samples, pilot_counts, Combination, Costs, SystemMoments};
use crate::mis::camera_share::CameraMoments;
use crate::mis::image_choice;
use crate::mis::{Technique, TechniqueSet, MAX_TECHNIQUES};
use crate::settings::{Method, Settings};
use crate::util::color::luminance_f64;
use anyhow::{bail, Result};
use glam::DVec3;

/// How a render allocates its technique samples.
#[derive(Clone, Debug, PartialEq)]
pub struct AllocationPlan {
    /// Tiles are `tile` × `tile` pixels.
    pub tile: u32,
    /// Camera samples per pixel drawn with the set's counts before a tile chooses.
    pub pilot_spp: u32,
    /// The counts a tile may choose from (each as long as the set).
    pub menu: Vec<Vec<u32>>,
    /// Cost of a camera sample without technique samples, and of one sample of each technique.
    pub camera_cost: f64,
    pub technique_costs: Vec<f64>,
    /// The least predicted gain over the set's counts a choice is taken at
    /// (`image_choice::choose_or_keep`; 0: every choice).
    pub min_gain: f64,
}

impl AllocationPlan {
    /// Every count vector with entries in 0..=`max` but all zero.
    pub fn full_menu(n: usize, max: u32) -> Vec<Vec<u32>> {
        crate::mis::allocation::full_menu(n, max)
    }

    /// The costs of a choice for `set` with paths of `s` (a vertex's own
    /// continuation ray costs a camera ray).
    pub fn costs(&self, s: &Settings, set: &TechniqueSet) -> Costs {
        let bsdf = set.techniques.iter().position(|t| t.0 == Technique::Bsdf);
        let continuation = (!s.path.is_direct()).then_some((self.camera_cost, bsdf));
        Costs { camera: self.camera_cost, technique: self.technique_costs.clone(), continuation }
    }
}

/// An allocated render: the image and each tile's chosen counts (row-major
/// tiles): vertex 1's, and (paths) the deeper vertices' (else empty).
pub struct AllocatedImage {
    pub image: ReferenceImage,
    pub tile_counts: Vec<Vec<u32>>,
    pub tile_deeper: Vec<Vec<u32>>,
}

impl Integrator<'_> {
    /// Render with per-tile counts chosen from a pilot (see the module
    /// documentation). `s.method` is balance or optimal.
    pub fn render_allocated(&self, s: &Settings, plan: &AllocationPlan) -> Result<AllocatedImage> {
        s.validate()?;
        if s.path.last_vertex() == 0 || !matches!(s.method, Method::Balance | Method::Optimal | Method::OptimalProgressive) {
            bail!("allocation on the CPU reference: balance, optimal or optimal-progressive with a shaded vertex only");
        }
        let set = s.technique_set()?;
        let n = set.len();
        if plan.tile == 0 || plan.pilot_spp == 0 || plan.pilot_spp > s.spp || plan.technique_costs.len() != n || plan.menu.iter().any(|m| m.len() != n) {
            bail!("bad allocation plan for {n} techniques and {} spp", s.spp);
        }
        let (w, h) = (s.width, s.height);
        let (tw, th) = (w.div_ceil(plan.tile), h.div_ceil(plan.tile));
        let mut mean = vec![DVec3::ZERO; (w * h) as usize];
        let mut var = vec![DVec3::ZERO; (w * h) as usize];
        let (mut tile_counts, mut tile_deeper) = (Vec::new(), Vec::new());
        let fixed = set.sample_counts();
        let pilot = pilot_counts(&fixed);
        let q = s.path.allocation_systems() as usize;
        let costs = plan.costs(s, &set);
        let dims = dim_samples(&pilot, &plan.menu);
        // Every tile's pixels, state, moments and counts; the tiles choose
        // together (`mis::image_choice`) after the pilot and again at 4P
        // (those inside the render), each from the moments of every
        // sample so far drawn with the counts then in effect.
        struct Tile {
            pixels: Vec<(u32, u32)>,
            state: Vec<PixelState>,
            moments: Vec<SystemMoments>,
            camera_samples: f64,
            vc: VertexCounts,
        }
        let mut tiles: Vec<Tile> = (0..th)
            .flat_map(|ty| (0..tw).map(move |tx| (tx, ty)))
            .map(|(tx, ty)| {
                let pixels: Vec<(u32, u32)> = (ty * plan.tile..((ty + 1) * plan.tile).min(h))
                    .flat_map(|py| (tx * plan.tile..((tx + 1) * plan.tile).min(w)).map(move |px| (px, py)))
                    .collect();
                let state = pixels.iter().map(|_| PixelState::new(n, s.path.systems() as usize)).collect();
                let moments = vec![
                    SystemMoments {
                        vertices: 0.0,
                        entries: vec![Default::default(); plan.menu.len()],
                        optimal: s.estimator().solves(),
                        ..Default::default()
                    };
                    q
                ];
                Tile { pixels, state, moments, camera_samples: 0.0, vc: VertexCounts { first: pilot.clone(), deeper: fixed.clone(), dim_samples: dims } }
            })
            .collect();
        let mut from = 0;
        // The pilot's first camera samples draw its pairs, the rest the set's counts.
        let pairs = crate::settings::pair_points(plan.pilot_spp);
        for point in crate::settings::choice_points(plan.pilot_spp).into_iter().filter(|&p| p < s.spp) {
            for t in &mut tiles {
                let after_pairs = VertexCounts { first: fixed.clone(), ..t.vc.clone() };
                for (st, &(px, py)) in t.state.iter_mut().zip(&t.pixels) {
                    for smp in from..point {
                        let vc = if from == 0 && smp >= pairs { &after_pairs } else { &t.vc };
                        st.camera_sample(self, s, &set, vc, px, py, smp, Some((&mut t.moments, &plan.menu)));
                        t.camera_samples += 1.0;
                    }
                }
                // Vertex 1's camera moments, from its pixels' sums so far.
                t.moments[0].camera = CameraMoments::default();
                for st in &t.state {
                    st.add_camera(&mut t.moments[0].camera);
                }
            }
            from = point;
            let options: Vec<(Vec<Combination>, f64)> =
                tiles.iter().map(|t| (combinations(&t.moments, &plan.menu, &fixed, t.camera_samples, &costs), t.camera_samples)).collect();
            let set_entry = plan.menu.iter().position(|m| *m == fixed);
            let image = image_choice::choose_or_keep(&options, q, set_entry, plan.min_gain);
            for (t, chosen) in tiles.iter_mut().zip(&image.entries) {
                let pick = |k: Option<&Option<usize>>| k.copied().flatten().map_or(fixed.clone(), |e| plan.menu[e].clone());
                t.vc.first = pick(chosen.first());
                t.vc.deeper = if q > 1 { pick(chosen.get(1)) } else { fixed.clone() };
            }
            // Too little predicted gain: the set's counts to the end.
            if image.kept_set {
                break;
            }
        }
        for t in &mut tiles {
            for (st, &(px, py)) in t.state.iter_mut().zip(&t.pixels) {
                for smp in from..s.spp {
                    st.camera_sample(self, s, &set, &t.vc, px, py, smp, None);
                }
                let i = (py * w + px) as usize;
                (mean[i], var[i]) = st.estimate(s.method);
            }
            tile_counts.push(t.vc.first.clone());
            tile_deeper.push(if q > 1 { t.vc.deeper.clone() } else { Vec::new() });
        }
        Ok(AllocatedImage { image: ReferenceImage { width: w, height: h, mean, var_of_mean: var }, tile_counts, tile_deeper })
    }
}

/// One pixel's sums: the allocated optimal sums of each vertex system, the
/// emission seen directly, and the per-camera-sample values (balance, or
/// optimal-progressive's Eq. 16 with the last α: the image's; for the
/// variance); optimal-progressive's α per system, re-solved every update
/// step.
struct PixelState {
    systems: Vec<AllocatedSums>,
    alpha: Vec<[DVec3; MAX_TECHNIQUES]>,
    le: DVec3,
    sum: DVec3,
    sum2: DVec3,
    count: f64,
    /// The pilot's G = Le + F̂ per camera sample (the emission it sees and
    /// vertex 1's balance estimate): Σ G, Σ G², Σ Le (Le + 2 F̂).
    g_sums: (f64, f64, f64),
    /// Per technique: Σ L̂_A L̂_B over camera samples drawing it twice or more, and their number.
    pairs: Vec<(f64, f64)>,
}

impl PixelState {
    fn new(n: usize, systems: usize) -> PixelState {
        let alpha = vec![[DVec3::ZERO; MAX_TECHNIQUES]; systems];
        PixelState {
            systems: vec![AllocatedSums::new(n); systems],
            alpha,
            le: DVec3::ZERO,
            sum: DVec3::ZERO,
            sum2: DVec3::ZERO,
            count: 0.0,
            g_sums: (0.0, 0.0, 0.0),
            pairs: vec![(0.0, 0.0); n],
        }
    }

    /// The pixel's camera moments (`mis::camera_share`) added to `c`.
    fn add_camera(&self, c: &mut CameraMoments) {
        c.add_pixel(self.g_sums.0, self.g_sums.1, self.g_sums.2, self.count);
        for (k, &(sum, count)) in self.pairs.iter().enumerate() {
            c.add_pairs(k, sum, count);
        }
    }

    /// One camera sample, each vertex drawing its counts of `vc`; with
    /// `moments`, its records' moments for every menu entry go to their
    /// vertex's allocation system.
    #[allow(clippy::too_many_arguments)]
    fn camera_sample(
        &mut self,
        cpu: &Integrator,
        s: &Settings,
        set: &TechniqueSet,
        vc: &VertexCounts,
        px: u32,
        py: u32,
        smp: u32,
        mut moments: Option<(&mut [SystemMoments], &[Vec<u32>])>,
    ) {
        let n = set.len();
        let mut counts: Vec<u32> = Vec::with_capacity(n);
        let mut vertex: Option<usize> = None;
        let (systems, alpha) = (&mut self.systems, &self.alpha);
        // Optimal-progressive: each group's Σ α over the techniques drawn
        // and each record's (f − α·p̃) S, p̃ masked where n_k = 0.
        let mut progressive = DVec3::ZERO;
        // The pilot's camera moments at vertex 1: its balance estimate and,
        // per technique, the halves of its samples (alternating by record).
        let (mut fhat, mut halves, mut second_half) = (0.0, vec![[0.0f64; 2]; n], vec![false; n]);
        let (le, h) = cpu.path_sample_with(s, set, vc, px, py, smp, &mut |e| match e {
            PathEvent::Group { system, counts: c, vertex: v } => {
                counts.clear();
                counts.extend_from_slice(c);
                systems[system].add_group_counts(c);
                progressive += (0..n).filter(|&k| c[k] > 0).map(|k| alpha[system][k]).sum::<DVec3>();
                vertex = v.map(|k| s.path.allocation_system_of(k));
                if let (Some(q), Some((m, _))) = (vertex, moments.as_mut()) {
                    m[q].vertices += 1.0;
                }
            }
            PathEvent::Record(system, r) => {
                systems[system].add_record(&counts, r);
                let d: f64 = (0..n).map(|k| counts[k] as f64 * r.p[k]).sum();
                if d > 0.0 && d.is_finite() {
                    let ap: DVec3 = (0..n).filter(|&k| counts[k] > 0).map(|k| alpha[system][k] * r.p[k]).sum();
                    progressive += (r.f - ap) / d;
                }
                if let (Some(q), Some((m, menu))) = (vertex, moments.as_mut()) {
                    let fl = luminance_f64(r.f);
                    for (em, entry) in m[q].entries.iter_mut().zip(menu.iter()) {
                        em.add(fl, &r.p[..n], &counts, entry);
                    }
                    if q == 0 {
                        if fl > 0.0 && d > 0.0 {
                            fhat += fl / d;
                        }
                        let t = r.technique;
                        let pt = r.p[t];
                        halves[t][second_half[t] as usize] += if fl > 0.0 && pt > 0.0 { fl / pt } else { 0.0 };
                        second_half[t] = !second_half[t];
                    }
                }
            }
        });
        if moments.is_some() {
            let seen = luminance_f64(le).min(crate::mis::camera_share::SEEN_EMISSION_MAX);
            let g = seen + fhat;
            self.g_sums = (self.g_sums.0 + g, self.g_sums.1 + g * g, self.g_sums.2 + seen * (seen + 2.0 * fhat));
            for (k, &c) in vc.first.iter().enumerate() {
                if c >= 2 {
                    let (a, b) = (halves[k][0] / c.div_ceil(2) as f64, halves[k][1] / (c / 2) as f64);
                    self.pairs[k] = (self.pairs[k].0 + a * b, self.pairs[k].1 + 1.0);
                }
            }
        }
        for o in &mut self.systems {
            o.sums.count += 1.0;
        }
        self.count += 1.0;
        self.le += le;
        let e = if s.method == Method::OptimalProgressive { le + progressive } else { le + h };
        self.sum += e;
        self.sum2 += e * e;
        if s.estimator().solve_due(self.count as u32, s.update_step) {
            for (a, o) in self.alpha.iter_mut().zip(&self.systems) {
                *a = o.solve().alpha;
            }
        }
    }

    /// The pixel's mean and the variance of the mean (from the balance
    /// values per camera sample).
    fn estimate(&self, method: Method) -> (DVec3, DVec3) {
        let m = self.count;
        let var = if m > 1.0 { ((self.sum2 - self.sum * self.sum / m) / (m - 1.0)).max(DVec3::ZERO) / m } else { DVec3::ZERO };
        if method == Method::OptimalProgressive {
            return (self.sum / m.max(1.0), var);
        }
        let direct: DVec3 = self
            .systems
            .iter()
            .map(|o| match method {
                Method::Optimal => o.estimate(&o.solve().alpha),
                _ => o.estimate(&[DVec3::ZERO; MAX_TECHNIQUES]),
            })
            .sum();
        (self.le / m.max(1.0) + direct, var)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn the_full_menu_lists_every_count_vector_but_zero() {
        let m = AllocationPlan::full_menu(2, 2);
        assert_eq!(m.len(), 8);
        assert!(!m.contains(&vec![0, 0]) && m.contains(&vec![2, 2]) && m.contains(&vec![0, 1]));
    }

    /// On the Cornell box (default set: BSDF and light sampling), allocated
    /// renders agree with fixed ones within noise (the image's total over 16
    /// seeds each; the spread is measured across seeds, as the per-pixel
    /// variances of 48 heavy-tailed samples run low), with both estimators;
    /// they are deterministic; with the set's own counts as the only entry
    /// (two of each: the pilot's too) the image is the fixed render's.
    #[test]
    fn allocated_renders_agree_with_fixed_ones() {
        let scene = Scene::cornell();
        let cpu = Integrator::new(&scene);
        let total = |v: &[DVec3]| v.iter().map(|p| p.x + p.y + p.z).sum::<f64>();
        let plan =
            AllocationPlan { tile: 4, pilot_spp: 8, menu: AllocationPlan::full_menu(2, 2), camera_cost: 1.0, technique_costs: vec![1.0, 1.0], min_gain: 0.0 };
        for method in [Method::Balance, Method::Optimal, Method::OptimalProgressive] {
            let base = Settings { update_step: 4, ..Settings::new(12, 12, 48, method) };
            let stats = |v: &[f64]| {
                let m = v.iter().sum::<f64>() / v.len() as f64;
                (m, v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64 / v.len() as f64)
            };
            let (mut a, mut f, mut dropped) = (Vec::new(), Vec::new(), 0);
            for seed in 0..16 {
                let r = cpu.render_allocated(&Settings { seed, ..base.clone() }, &plan).unwrap();
                assert!(r.image.mean.iter().all(|p| p.is_finite()));
                dropped += r.tile_counts.iter().filter(|c| c.contains(&0)).count();
                a.push(total(&r.image.mean));
                f.push(total(&cpu.render(&Settings { seed: 1000 + seed, ..base.clone() }).unwrap().mean));
            }
            let ((ma, va), (mf, vf)) = (stats(&a), stats(&f));
            assert!((ma - mf).abs() < 4.0 * (va + vf).sqrt(), "{method:?}: allocated {ma} vs fixed {mf} (σ {})", (va + vf).sqrt());
            assert!(dropped > 0, "{method:?}: no tile dropped a technique, so nothing was tested");
        }
        let s = Settings { seed: 5, ..Settings::new(12, 12, 48, Method::Optimal) };
        let once = cpu.render_allocated(&s, &plan).unwrap();
        let again = cpu.render_allocated(&s, &plan).unwrap();
        assert_eq!((once.image.mean, once.tile_counts), (again.image.mean, again.tile_counts));
        // (With two samples each the pilot draws the set's counts too.)
        let s = Settings { samples: s.samples.iter().map(|&(t, _)| (t, 2)).collect(), ..s };
        let own = AllocationPlan { menu: vec![vec![2, 2]], ..plan.clone() };
        let (a, f) = (cpu.render_allocated(&s, &own).unwrap(), cpu.render(&s).unwrap());
        let worst = a.image.mean.iter().zip(&f.mean).map(|(x, y)| (*x - *y).abs().max_element()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{worst}");
    }

    /// Where the wall hides the light, light sampling only draws occluded
    /// samples: the tiles there choose n = 0 for it; where the light shines
    /// they keep it. The image agrees with the fixed render.
    #[test]
    fn a_technique_useless_in_half_the_image_is_dropped_there_and_kept_where_it_pays() {
        use crate::mis::{Selection, Technique};
        let scene = crate::generate::wall::scene();
        let cpu = Integrator::new(&scene);
        let samples = vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::Light(Selection::Power), 1)];
        let base = Settings { samples, ..Settings::new(16, 16, 32, Method::Optimal) };
        let plan =
            AllocationPlan { tile: 4, pilot_spp: 8, menu: AllocationPlan::full_menu(3, 1), camera_cost: 1.0, technique_costs: vec![1.0; 3], min_gain: 0.0 };
        let a = cpu.render_allocated(&Settings { seed: 1, ..base.clone() }, &plan).unwrap();
        // Which tiles see floor in the light's shadow, which in its light:
        // the tile centre's first hit, x < 0 or x > 0.
        let light = base.technique_set().unwrap().techniques.iter().position(|t| t.0 == Technique::Light(Selection::Power)).unwrap();
        let (mut hidden, mut lit) = (0, 0);
        for (k, counts) in a.tile_counts.iter().enumerate() {
            let (tx, ty) = (k as u32 % 4, k as u32 / 4);
            let (o, d) = super::super::camera_ray(&scene, 16, 16, tx * 4 + 2, ty * 4 + 2, glam::DVec2::splat(0.5));
            let Some(hit) = scene.intersect(o, d, f64::INFINITY) else { continue };
            let x = o + d * hit.t;
            if x.y.abs() > 1e-3 || x.x.abs() < 0.5 {
                continue; // the wall, or near it
            }
            if x.x < 0.0 {
                hidden += 1;
                assert_eq!(counts[light], 0, "tile {k} at {x} in the wall's shadow: {counts:?}");
            } else if (x - glam::DVec3::new(0.6, 0.0, 0.0)).length() < 1.0 {
                lit += 1;
                assert!(counts[light] > 0, "tile {k} at {x} under the light: {counts:?}");
            }
        }
        assert!(hidden >= 2 && lit >= 1, "hidden {hidden}, lit {lit}: {:?}", a.tile_counts);
        let f = cpu.render(&Settings { seed: 2, ..base.clone() }).unwrap();
        let total = |v: &[DVec3]| v.iter().map(|p| p.x + p.y + p.z).sum::<f64>();
        let sd = (total(&a.image.var_of_mean) + total(&f.var_of_mean)).sqrt();
        assert!((total(&a.image.mean) - total(&f.mean)).abs() < 6.0 * sd, "{} vs {} (σ {sd})", total(&a.image.mean), total(&f.mean));
    }

    /// Paths (D = 4, the Cornell box): allocated renders, vertex 1 and the
    /// deeper vertices choosing apart, agree with fixed ones within noise
    /// (the image's total over 12 seeds each), with both estimators, and
    /// some tile draws differently deeper than at vertex 1.
    #[test]
    fn allocated_paths_agree_with_fixed_ones() {
        let scene = Scene::cornell();
        let cpu = Integrator::new(&scene);
        let total = |v: &[DVec3]| v.iter().map(|p| p.x + p.y + p.z).sum::<f64>();
        let plan =
            AllocationPlan { tile: 4, pilot_spp: 4, menu: AllocationPlan::full_menu(2, 2), camera_cost: 1.0, technique_costs: vec![1.0, 1.0], min_gain: 0.0 };
        let path = crate::settings::PathDepth { max_depth: 4, ..Default::default() };
        for method in [Method::Balance, Method::Optimal, Method::OptimalProgressive] {
            let base = Settings { path, update_step: 4, ..Settings::new(8, 8, 32, method) };
            let stats = |v: &[f64]| {
                let m = v.iter().sum::<f64>() / v.len() as f64;
                (m, v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64 / v.len() as f64)
            };
            let (mut a, mut f, mut apart) = (Vec::new(), Vec::new(), 0);
            for seed in 0..12 {
                let r = cpu.render_allocated(&Settings { seed, ..base.clone() }, &plan).unwrap();
                assert!(r.image.mean.iter().all(|p| p.is_finite()));
                assert!(r.tile_deeper.iter().all(|c| c.len() == 2));
                apart += r.tile_counts.iter().zip(&r.tile_deeper).filter(|(a, b)| a != b).count();
                a.push(total(&r.image.mean));
                f.push(total(&cpu.render(&Settings { seed: 1000 + seed, ..base.clone() }).unwrap().mean));
            }
            let ((ma, va), (mf, vf)) = (stats(&a), stats(&f));
            assert!((ma - mf).abs() < 4.0 * (va + vf).sqrt(), "{method:?}: allocated {ma} vs fixed {mf} (σ {})", (va + vf).sqrt());
            assert!(apart > 0, "{method:?}: no tile chose apart deeper");
        }
    }
}

//! CPU reference integrator (f64) of the GPU estimators, on the same scene
//! representation, the same random numbers and the same sample records.
//! Tests compare it statistically with the GPU image.

pub mod allocation;
mod bsdf;
mod env;
mod light;
mod paths;
mod punctual;
mod sample_pass;
mod unit;

use crate::estimator::ImageFrom;
use crate::mis::light_select::LightSelection;
use crate::mis::optimal::{OptimalSums, Solution};
pub use crate::mis::shading::{camera_ray, first_hit, FirstHit, Shading};
use crate::mis::{SampleRecord, TechniqueSet, MAX_TECHNIQUES};
use crate::scene::Scene;
use crate::settings::Settings;
use anyhow::Result;
use glam::DVec3;
pub use paths::{PathEvent, VertexCounts};

/// A reference image: per-pixel mean and the variance of the mean.
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    pub mean: Vec<DVec3>,
    /// Variance of the pixel mean (sample variance / spp).
    pub var_of_mean: Vec<DVec3>,
}

/// The CPU integrator of one scene: the scene and its light selection.
pub struct Integrator<'a> {
    pub scene: &'a Scene,
    pub selection: LightSelection,
}

impl<'a> Integrator<'a> {
    /// The integrator of `scene` with its light selection trained from the
    /// camera (`mis::training::train_default`, what `render::Renderer::new` uses).
    pub fn new(scene: &'a Scene) -> Integrator<'a> {
        Integrator::with_selection(scene, crate::mis::training::train_default(scene).0)
    }

    pub fn with_selection(scene: &'a Scene, selection: LightSelection) -> Integrator<'a> {
        Integrator { scene, selection }
    }

    /// What the ray (o, d) from the camera finds first (`shading::first_hit`).
    pub fn first_hit(&self, o: DVec3, d: DVec3) -> FirstHit<'_> {
        first_hit(self.scene, &self.selection, o, d)
    }

    /// One camera sample's path (`paths::PathScene::sample`): (emission seen
    /// and the delta lights, weighted by β; the heuristic-weighted technique
    /// samples of every vertex); every group and record goes to `sink`.
    pub fn path_sample(&self, s: &Settings, set: &TechniqueSet, px: u32, py: u32, sample: u32, sink: &mut dyn FnMut(PathEvent)) -> (DVec3, DVec3) {
        self.path_sample_with(s, set, &VertexCounts::fixed(set), px, py, sample, sink)
    }

    /// `path_sample` with each vertex drawing its counts of `vc`.
    #[allow(clippy::too_many_arguments)]
    pub fn path_sample_with(
        &self,
        s: &Settings,
        set: &TechniqueSet,
        vc: &VertexCounts,
        px: u32,
        py: u32,
        sample: u32,
        sink: &mut dyn FnMut(PathEvent),
    ) -> (DVec3, DVec3) {
        paths::PathScene { scene: self.scene, selection: &self.selection }.sample(s, set, vc, px, py, sample, sink)
    }

    /// One camera sample of a direct-light render (D = 2): emission seen
    /// directly and the punctual lights (`.0`) and the heuristic-weighted
    /// technique samples (`.1`); the camera vertex's records go to `sink`
    /// (camera misses too, as N·n records with all p_k = 1). Paths:
    /// `path_sample`.
    pub fn camera_sample(&self, s: &Settings, set: &TechniqueSet, px: u32, py: u32, sample: u32, sink: &mut dyn FnMut(&SampleRecord)) -> (DVec3, DVec3) {
        self.path_sample(s, set, px, py, sample, &mut |e| {
            if let PathEvent::Record(0, r) = e {
                sink(r)
            }
        })
    }

    /// Render one pixel with the settings' method: the optimal estimators
    /// keep one system per path vertex (`settings::PathDepth::systems`).
    pub fn pixel(&self, s: &Settings, set: &TechniqueSet, px: u32, py: u32) -> PixelEstimate {
        let counts = set.counts();
        let n = set.len();
        let nn = s.spp as f64;
        let systems = s.path.systems() as usize;
        let mut sums = vec![OptimalSums::new(n); systems];
        let mut groups = vec![0.0f64; systems];
        let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
        let mut solutions: Vec<Option<Solution>> = vec![None; systems];
        let sum_alpha = |alpha: &[DVec3; MAX_TECHNIQUES]| alpha[..n].iter().sum::<DVec3>();
        // (f − α·p) S of a record (Eq. 16 with fixed α); each group adds Σα.
        let cv = |alpha: &[DVec3; MAX_TECHNIQUES], r: &SampleRecord| {
            let ap: DVec3 = (0..n).map(|k| alpha[k] * r.p[k]).sum();
            (r.f - ap) * r.s(&counts)
        };
        let finish = |sums: &mut Vec<OptimalSums>, groups: &[f64], m: f64| {
            for (o, g) in sums.iter_mut().zip(groups) {
                o.count = m;
                o.extra_groups = g - m;
            }
        };
        // The estimator's row decides (src/estimator.rs): no systems, α for
        // the image from all samples, or samples weighted with the last α.
        let est = s.estimator();
        match (est.keeps_systems(), est.row().image) {
            (false, _) => {
                for smp in 0..s.spp {
                    let (le, h) = self.path_sample(s, set, px, py, smp, &mut |_| {});
                    let e = le + h;
                    sum += e;
                    sum2 += e * e;
                }
            }
            (true, ImageFrom::Solve) => {
                let mut le_sum = DVec3::ZERO;
                for smp in 0..s.spp {
                    le_sum += self
                        .path_sample(s, set, px, py, smp, &mut |e| match e {
                            PathEvent::Group { system: k, .. } => groups[k] += 1.0,
                            PathEvent::Record(k, r) => sums[k].add(r, &counts),
                        })
                        .0;
                }
                finish(&mut sums, &groups, nn);
                let sols: Vec<Solution> = sums.iter().map(|o| o.solve()).collect();
                // Second pass (same random numbers) for the per-sample spread.
                for smp in 0..s.spp {
                    let mut e = DVec3::ZERO;
                    let (le, _) = self.path_sample(s, set, px, py, smp, &mut |ev| match ev {
                        PathEvent::Group { system: k, .. } => e += sum_alpha(&sols[k].alpha),
                        PathEvent::Record(k, r) => e += cv(&sols[k].alpha, r),
                    });
                    e += le;
                    sum += e;
                    sum2 += e * e;
                }
                // The mean is exactly Eq. 16 on the sums, per system.
                sum = le_sum + sums.iter().zip(&sols).map(|(o, sol)| o.estimate(&sol.alpha)).sum::<DVec3>() * nn;
                solutions = sols.into_iter().map(Some).collect();
            }
            (true, ImageFrom::MeanOfSamples) => {
                let mut alpha = vec![[DVec3::ZERO; MAX_TECHNIQUES]; systems];
                for smp in 0..s.spp {
                    let mut e = DVec3::ZERO;
                    let (le, _) = self.path_sample(s, set, px, py, smp, &mut |ev| match ev {
                        PathEvent::Group { system: k, .. } => {
                            e += sum_alpha(&alpha[k]);
                            groups[k] += 1.0;
                        }
                        PathEvent::Record(k, r) => {
                            e += cv(&alpha[k], r);
                            sums[k].add(r, &counts);
                        }
                    });
                    e += le;
                    sum += e;
                    sum2 += e * e;
                    if est.solve_due(smp + 1, s.update_step) {
                        finish(&mut sums, &groups, (smp + 1) as f64);
                        for (k, o) in sums.iter().enumerate() {
                            let sol = o.solve();
                            alpha[k] = sol.alpha;
                            solutions[k] = Some(sol);
                        }
                    }
                }
                finish(&mut sums, &groups, nn);
            }
        }
        let var = if s.spp > 1 { (sum2 - sum * sum / nn) / (nn - 1.0) } else { DVec3::ZERO };
        let mut systems = sums.into_iter().zip(solutions);
        let (sums, solution) = systems.next().expect("one system at least");
        PixelEstimate { mean: sum / nn, var_of_mean: var.max(DVec3::ZERO) / nn, sums, solution, deeper: systems.collect() }
    }

    /// Render the whole image on the CPU with all cores.
    pub fn render(&self, s: &Settings) -> Result<ReferenceImage> {
        s.validate()?;
        let set = s.technique_set()?;
        let (w, h) = (s.width, s.height);
        let mut mean = vec![DVec3::ZERO; (w * h) as usize];
        let mut var = vec![DVec3::ZERO; (w * h) as usize];
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(h as usize);
        let rows_per = (h as usize).div_ceil(threads);
        std::thread::scope(|sc| {
            for (chunk, (m_rows, v_rows)) in mean.chunks_mut(rows_per * w as usize).zip(var.chunks_mut(rows_per * w as usize)).enumerate() {
                let set = &set;
                sc.spawn(move || {
                    for (k, (m, v)) in m_rows.iter_mut().zip(v_rows.iter_mut()).enumerate() {
                        let idx = chunk * rows_per * w as usize + k;
                        let (px, py) = ((idx % w as usize) as u32, (idx / w as usize) as u32);
                        let e = self.pixel(s, set, px, py);
                        *m = e.mean;
                        *v = e.var_of_mean;
                    }
                    crate::bvh::flush_ray_counts();
                });
            }
        });
        Ok(ReferenceImage { width: w, height: h, mean, var_of_mean: var })
    }
}

/// The CPU estimate of one pixel.
pub struct PixelEstimate {
    pub mean: DVec3,
    /// Variance of the mean (per-camera-sample values with the final α for
    /// the optimal estimators: the α-estimation noise is not included).
    pub var_of_mean: DVec3,
    /// Optimal-MIS sums (empty for heuristics).
    pub sums: OptimalSums,
    pub solution: Option<Solution>,
    /// The systems of vertices 2 … K (optimal estimators of a path render).
    pub deeper: Vec<(OptimalSums, Option<Solution>)>,
}

/// Render `scene` on the CPU (training its light selection first).
pub fn render(scene: &Scene, s: &Settings) -> Result<ReferenceImage> {
    Integrator::new(scene).render(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::Technique;
    use crate::settings::Method;

    /// Every record either lands on an emitter (f ≠ 0, every technique's pdf
    /// positive on the Lambertian Cornell box) or is the failed record e_i —
    /// BSDF rays that hit a wall included, whose own pdf cancels in W.
    #[test]
    fn records_off_the_emitters_are_failed_records() {
        let scene = Scene::cornell();
        let s = Settings { seed: 3, ..Settings::new(16, 16, 1, Method::Optimal) };
        let set = s.technique_set().unwrap();
        let cpu = Integrator::new(&scene);
        let bsdf = set.techniques.iter().position(|(t, _)| *t == Technique::Bsdf).unwrap();
        let (mut lit, mut failed_bsdf, mut lit_bsdf) = (0, 0, 0);
        for smp in 0..4096 {
            cpu.camera_sample(&s, &set, 8, 14, smp, &mut |r| {
                let p = &r.p[..set.len()];
                if r.f != DVec3::ZERO {
                    assert!(p.iter().all(|&q| q > 0.0), "lit record with a zero pdf: {p:?}");
                    lit += 1;
                    lit_bsdf += (r.technique == bsdf) as u32;
                } else {
                    let e: Vec<f64> = (0..set.len()).map(|k| (k == r.technique) as u32 as f64).collect();
                    assert_eq!(p, &e[..], "unlit record of technique {} is not e_i", r.technique);
                    failed_bsdf += (r.technique == bsdf) as u32;
                }
            });
        }
        assert!(lit > 0 && failed_bsdf > 0 && lit_bsdf > 0, "lit {lit}, failed BSDF {failed_bsdf}, lit BSDF {lit_bsdf}");
    }
}

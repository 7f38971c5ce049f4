//! CPU reference integrator (f64) of the GPU estimators, on the same scene
//! representation, the same random numbers and the same sample records.
//! Tests compare it statistically with the GPU image.

use crate::mis::bsdf::Bsdf;
use crate::mis::optimal::{OptimalSums, Solution};
use crate::mis::selection::LightSelection;
use crate::mis::{light, SampleRecord, Technique, TechniqueSet, Weighting, MAX_TECHNIQUES};
use crate::scene::Scene;
use crate::settings::{Estimator, Settings};
use crate::util::geometry::{interpolate_uv, ray_epsilon, shading_normal};
use crate::util::rng::{rand, technique_sample_dim};
use anyhow::Result;
use glam::{DVec2, DVec3, Vec2};

/// A reference image: per-pixel mean and the variance of the mean.
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    pub mean: Vec<DVec3>,
    /// Variance of the pixel mean (sample variance / spp).
    pub var_of_mean: Vec<DVec3>,
}

/// The CPU integrator of one scene: the scene, its light selection and the ray offset.
pub struct Integrator<'a> {
    pub scene: &'a Scene,
    pub selection: LightSelection,
    /// Ray offset (`util::geometry::ray_epsilon` of the scene's bounds).
    pub eps: f64,
}

/// Shading context at the first hit.
pub struct Shading<'a> {
    pub scene: &'a Scene,
    pub selection: &'a LightSelection,
    pub x: DVec3,
    /// The shading normal (`util::geometry::shading_normal`): the BSDF's
    /// frame and cosine.
    pub n: DVec3,
    /// The geometric normal on wo's side: ray offsets, and a direction
    /// below it is a failed sample.
    pub ng: DVec3,
    pub wo: DVec3,
    pub bsdf: Bsdf,
    pub eps: f64,
}

/// Where a direction from the shading point lands, radiating towards x: an
/// emitter point (front face, or double-sided), as the light pdfs need it,
/// or the environment (the ray left the scene).
enum Landing {
    Emitter { tri: usize, y: DVec3 },
    Environment,
}

impl Shading<'_> {
    /// A direction below the geometric surface: with shading normals, one the
    /// shading hemisphere admits can still point into the surface (twin of
    /// `below_surface` in shaders/sample_pass.wgsl).
    fn below_surface(&self, wi: DVec3) -> bool {
        self.ng.dot(wi) <= 0.0
    }

    /// p_t(wi) per solid angle: the light techniques have density only on
    /// emitters, `env` only where rays leave the scene.
    fn pdf(&self, t: Technique, wi: DVec3, land: &Landing) -> f64 {
        match (t, land) {
            (Technique::Bsdf, _) => self.bsdf.pdf(self.n, self.wo, wi),
            (Technique::Env, Landing::Environment) => self.scene.environment.as_ref().map_or(0.0, |e| e.pdf(wi)),
            (Technique::Env, Landing::Emitter { .. }) => 0.0,
            (_, Landing::Emitter { tri, y }) => {
                let (sel, point) = t.light().expect("a light technique");
                light::pdf(self.scene, self.selection, sel, point, *tri, self.x, *y)
            }
            (_, Landing::Environment) => 0.0,
        }
    }

    /// The record of a sample of technique i toward the environment: f with
    /// the radiance arriving from wi (failed when there is none).
    fn environment_record(&self, set: &TechniqueSet, i: usize, wi: DVec3) -> SampleRecord {
        let le = self.scene.environment.as_ref().map_or(DVec3::ZERO, |e| e.radiance(wi).as_dvec3());
        let cos_i = self.n.dot(wi);
        if le == DVec3::ZERO || cos_i <= 0.0 || self.below_surface(wi) {
            return SampleRecord::failed(i);
        }
        let f = self.bsdf.eval(self.n, self.wo, wi) * le * cos_i;
        self.record(set, i, f, wi, &Landing::Environment)
    }

    /// The record of a sample of technique i landing on an emitter or the
    /// environment. One that lands elsewhere is `SampleRecord::failed`: no
    /// light or environment technique has density there and the (single)
    /// BSDF technique's p_i cancels in W = S p = e_i / n_i.
    fn record(&self, set: &TechniqueSet, i: usize, f: DVec3, wi: DVec3, land: &Landing) -> SampleRecord {
        let mut p = [0.0; MAX_TECHNIQUES];
        for (k, (t, _)) in set.techniques.iter().enumerate() {
            p[k] = self.pdf(*t, wi, land);
        }
        SampleRecord { technique: i, f, p }
    }

    /// What the punctual lights add at x (`scene::punctual`): each one once,
    /// with a shadow ray, outside the MIS combination (no technique has
    /// density on a delta light).
    pub fn punctual(&self) -> DVec3 {
        let scene = self.scene;
        let o = self.x + self.ng * self.eps;
        let mut sum = DVec3::ZERO;
        for l in &scene.punctual {
            let Some(a) = l.arrival(self.x) else { continue };
            let cos_i = self.n.dot(a.wi);
            if cos_i <= 0.0 || self.below_surface(a.wi) {
                continue;
            }
            let blocked =
                if a.distance.is_finite() { scene.occluded(o, l.position.as_dvec3() - o, 1.0 - 1e-3) } else { scene.occluded(o, a.wi, f64::INFINITY) };
            if !blocked {
                sum += self.bsdf.eval(self.n, self.wo, a.wi) * a.irradiance * cos_i;
            }
        }
        sum
    }

    /// Draw one sample of technique `i` of `set` from uniforms `u`.
    pub fn sample(&self, set: &TechniqueSet, i: usize, u: [f32; 4]) -> SampleRecord {
        let scene = self.scene;
        let technique = set.techniques[i].0;
        if technique == Technique::Env {
            let Some((wi, _)) = scene.environment.as_ref().and_then(|e| e.sample(u)) else {
                return SampleRecord::failed(i);
            };
            let o = self.x + self.ng * self.eps;
            if self.n.dot(wi) <= 0.0 || self.below_surface(wi) || scene.occluded(o, wi, f64::INFINITY) {
                return SampleRecord::failed(i);
            }
            return self.environment_record(set, i, wi);
        }
        match technique.light() {
            None => {
                let Some(wi) = self.bsdf.sample(self.n, self.wo, u[0] as f64, DVec2::new(u[1] as f64, u[2] as f64)).filter(|wi| !self.below_surface(*wi))
                else {
                    return SampleRecord::failed(i);
                };
                let o = self.x + self.ng * self.eps;
                let Some(hit) = scene.intersect(o, wi, f64::INFINITY) else {
                    return self.environment_record(set, i, wi);
                };
                let t = &scene.triangles[hit.tri];
                let y = o + wi * hit.t;
                let front = t.cross().as_dvec3().dot(wi) < 0.0;
                let le = scene.emission(hit.tri, Vec2::new(hit.u as f32, hit.v as f32), front).as_dvec3();
                if le == DVec3::ZERO {
                    return SampleRecord::failed(i);
                }
                let f = self.bsdf.eval(self.n, self.wo, wi) * le * self.n.dot(wi);
                self.record(set, i, f, wi, &Landing::Emitter { tri: hit.tri, y })
            }
            Some((sel, point)) => {
                let Some(lp) = light::sample(scene, self.selection, sel, point, self.x, u) else {
                    return SampleRecord::failed(i);
                };
                let d = lp.y - self.x;
                let dist = d.length();
                let wi = d / dist;
                let t = &scene.triangles[lp.tri];
                let front = t.cross().as_dvec3().dot(wi) < 0.0;
                let le = scene.emission(lp.tri, lp.bary.as_vec2(), front).as_dvec3();
                let cos_i = self.n.dot(wi);
                if le == DVec3::ZERO || cos_i <= 0.0 || self.below_surface(wi) {
                    return SampleRecord::failed(i);
                }
                let o = self.x + self.ng * self.eps;
                if scene.occluded(o, lp.y - o, 1.0 - 1e-3) {
                    return SampleRecord::failed(i);
                }
                let f = self.bsdf.eval(self.n, self.wo, wi) * le * cos_i;
                self.record(set, i, f, wi, &Landing::Emitter { tri: lp.tri, y: lp.y })
            }
        }
    }
}

/// Camera ray through pixel (px, py) with jitter j ∈ [0,1)²: origin, unit direction.
pub fn camera_ray(scene: &Scene, width: u32, height: u32, px: u32, py: u32, j: DVec2) -> (DVec3, DVec3) {
    let c = &scene.camera;
    let tan = (0.5 * c.yfov as f64).tan();
    let aspect = width as f64 / height as f64;
    let sx = ((px as f64 + j.x) / width as f64 * 2.0 - 1.0) * tan * aspect;
    let sy = (1.0 - (py as f64 + j.y) / height as f64 * 2.0) * tan;
    let d = c.forward.as_dvec3() + c.right().as_dvec3() * sx + c.up.as_dvec3() * sy;
    (c.position.as_dvec3(), d.normalize())
}

impl<'a> Integrator<'a> {
    /// The integrator of `scene` with its trained light selection.
    pub fn new(scene: &'a Scene) -> Integrator<'a> {
        Integrator::with_selection(scene, LightSelection::train(scene))
    }

    pub fn with_selection(scene: &'a Scene, selection: LightSelection) -> Integrator<'a> {
        Integrator { scene, selection, eps: ray_epsilon(&scene.bounds()) }
    }

    /// One camera sample: emission seen directly and the punctual lights (`.0`) and the heuristic-weighted
    /// technique samples (`.1`); every record goes to `sink` (camera misses too,
    /// as N·n records with all p_k = 1).
    pub fn camera_sample(&self, s: &Settings, set: &TechniqueSet, px: u32, py: u32, sample: u32, sink: &mut dyn FnMut(&SampleRecord)) -> (DVec3, DVec3) {
        let (scene, eps) = (self.scene, self.eps);
        let pixel = py * s.width + px;
        let r = |dim: u32| rand(s.seed, pixel, sample, dim);
        let (o, d) = camera_ray(scene, s.width, s.height, px, py, DVec2::new(r(0) as f64, r(1) as f64));
        let nk = set.len();
        let counts = set.counts();
        let weighting: Weighting = s.method.weighting();
        let miss = |sink: &mut dyn FnMut(&SampleRecord)| {
            for (i, (_, n)) in set.techniques.iter().enumerate() {
                for _ in 0..*n {
                    sink(&SampleRecord::camera_miss(i, nk));
                }
            }
        };
        let Some(hit) = scene.intersect(o, d, f64::INFINITY) else {
            miss(sink);
            let seen = scene.environment.as_ref().map_or(DVec3::ZERO, |e| e.radiance(d).as_dvec3());
            return (seen, DVec3::ZERO);
        };
        let tri = &scene.triangles[hit.tri];
        let c = tri.cross().as_dvec3();
        let ng = c.normalize();
        let front = ng.dot(d) < 0.0;
        let bary = Vec2::new(hit.u as f32, hit.v as f32);
        let le = scene.emission(hit.tri, bary, front).as_dvec3();
        let mat = &scene.materials[tri.material as usize];
        if !front && !mat.double_sided {
            miss(sink);
            return (le, DVec3::ZERO);
        }
        let p0 = tri.p[0].as_dvec3();
        let x = p0 + (tri.p[1].as_dvec3() - p0) * hit.u + (tri.p[2].as_dvec3() - p0) * hit.v;
        let ng = if front { ng } else { -ng };
        let uv = interpolate_uv(tri, bary);
        let map = mat.normal_tex.map(|t| (scene.textures[t as usize].sample(uv).truncate(), mat.normal_scale));
        let n = shading_normal(tri, bary, ng, -d, map);
        let params = mat.resolve(uv, &scene.textures);
        let sh = Shading { scene, selection: &self.selection, x, n, ng, wo: -d, bsdf: Bsdf::new(&params), eps };
        let le = le + sh.punctual();
        let mut total = DVec3::ZERO;
        let mut slot = 0;
        for (i, (_, count)) in set.techniques.iter().enumerate() {
            for _ in 0..*count {
                let dim = technique_sample_dim(slot);
                let rec = sh.sample(set, i, [r(dim), r(dim + 1), r(dim + 2), r(dim + 3)]);
                total += rec.contribution(&counts, weighting);
                sink(&rec);
                slot += 1;
            }
        }
        (le, total)
    }

    /// Render one pixel with the settings' method.
    pub fn pixel(&self, s: &Settings, set: &TechniqueSet, px: u32, py: u32) -> PixelEstimate {
        let counts = set.counts();
        let n = set.len();
        let nn = s.spp as f64;
        let mut sums = OptimalSums::new(n);
        let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
        let mut solution = None;
        // Σα + Σ (f − α·p) S over a camera sample's records (Eq. 16 with fixed α).
        let cv = |alpha: &[DVec3; MAX_TECHNIQUES], r: &SampleRecord| {
            let ap: DVec3 = (0..n).map(|k| alpha[k] * r.p[k]).sum();
            (r.f - ap) * r.s(&counts)
        };
        match s.estimator() {
            Estimator::Heuristic => {
                for smp in 0..s.spp {
                    let (le, h) = self.camera_sample(s, set, px, py, smp, &mut |_| {});
                    let e = le + h;
                    sum += e;
                    sum2 += e * e;
                }
            }
            Estimator::Optimal => {
                let mut le_sum = DVec3::ZERO;
                for smp in 0..s.spp {
                    le_sum += self.camera_sample(s, set, px, py, smp, &mut |r| sums.add(r, &counts)).0;
                }
                sums.count = nn;
                let sol = sums.solve();
                let alpha = sol.alpha;
                // Second pass (same random numbers) for the per-sample spread.
                for smp in 0..s.spp {
                    let mut e = alpha[..n].iter().sum::<DVec3>();
                    let (le, _) = self.camera_sample(s, set, px, py, smp, &mut |r| e += cv(&alpha, r));
                    e += le;
                    sum += e;
                    sum2 += e * e;
                }
                // The mean is exactly Eq. 16 on the sums.
                sum = le_sum + sums.estimate(&alpha) * nn;
                solution = Some(sol);
            }
            Estimator::Progressive => {
                let mut alpha = [DVec3::ZERO; MAX_TECHNIQUES];
                for smp in 0..s.spp {
                    let mut e = alpha[..n].iter().sum::<DVec3>();
                    let (le, _) = self.camera_sample(s, set, px, py, smp, &mut |r| {
                        e += cv(&alpha, r);
                        sums.add(r, &counts);
                    });
                    sums.count += 1.0;
                    e += le;
                    sum += e;
                    sum2 += e * e;
                    if (smp + 1) % s.update_step == 0 {
                        let sol = sums.solve();
                        alpha = sol.alpha;
                        solution = Some(sol);
                    }
                }
            }
        }
        let var = if s.spp > 1 { (sum2 - sum * sum / nn) / (nn - 1.0) } else { DVec3::ZERO };
        PixelEstimate { mean: sum / nn, var_of_mean: var.max(DVec3::ZERO) / nn, sums, solution }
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
}

/// Render `scene` on the CPU (training its light selection first).
pub fn render(scene: &Scene, s: &Settings) -> Result<ReferenceImage> {
    Integrator::new(scene).render(s)
}

#[cfg(test)]
mod tests {
    use super::*;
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

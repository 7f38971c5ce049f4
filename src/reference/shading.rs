//! The shading context at a camera ray's first hit and the samples each
//! technique draws there (the CPU twin of shaders/sample_pass.wgsl).

use crate::mis::bsdf::Bsdf;
use crate::mis::selection::LightSelection;
use crate::mis::{light, SampleRecord, Technique, TechniqueSet, MAX_TECHNIQUES};
use crate::scene::Scene;
use crate::util::geometry::{interpolate_uv, shading_normal};
use glam::{DVec2, DVec3, Vec2};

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

/// What a camera ray finds first.
pub enum FirstHit<'a> {
    /// No surface: the environment's radiance along the ray.
    Miss(DVec3),
    /// The back of a one-sided surface: its emission toward the ray (none
    /// unless double-sided emission), nothing to shade.
    Back(DVec3),
    /// A surface to shade, with the emission it sends along the ray.
    Surface(DVec3, Shading<'a>),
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
    pub(super) fn below_surface(&self, wi: DVec3) -> bool {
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

/// What the ray (o, d) from the camera finds first: the shading of
/// `Integrator::camera_sample` and of the light-selection training.
pub fn first_hit<'a>(scene: &'a Scene, selection: &'a LightSelection, eps: f64, o: DVec3, d: DVec3) -> FirstHit<'a> {
    let Some(hit) = scene.intersect(o, d, f64::INFINITY) else {
        return FirstHit::Miss(scene.environment.as_ref().map_or(DVec3::ZERO, |e| e.radiance(d).as_dvec3()));
    };
    let tri = &scene.triangles[hit.tri];
    let ng = tri.cross().as_dvec3().normalize();
    let front = ng.dot(d) < 0.0;
    let bary = Vec2::new(hit.u as f32, hit.v as f32);
    let le = scene.emission(hit.tri, bary, front).as_dvec3();
    let mat = &scene.materials[tri.material as usize];
    if !front && !mat.double_sided {
        return FirstHit::Back(le);
    }
    let p0 = tri.p[0].as_dvec3();
    let x = p0 + (tri.p[1].as_dvec3() - p0) * hit.u + (tri.p[2].as_dvec3() - p0) * hit.v;
    let ng = if front { ng } else { -ng };
    let uv = interpolate_uv(tri, bary);
    let map = mat.normal_tex.map(|t| (scene.textures[t as usize].sample(uv).truncate(), mat.normal_scale));
    let n = shading_normal(tri, bary, ng, -d, map);
    let params = mat.resolve(uv, &scene.textures);
    FirstHit::Surface(le, Shading { scene, selection, x, n, ng, wo: -d, bsdf: Bsdf::new(&params), eps })
}

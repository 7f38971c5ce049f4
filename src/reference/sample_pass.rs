//! A technique sample at the shading point (the CPU twin of
//! shaders/sample_pass.wgsl's `technique_sample`): the technique family's
//! unit (`bsdf`, `light`, `env` beside this file) draws it, traces it and
//! gives every technique's pdf where it lands; this file forms the record.

use super::unit::{Landing, Unit};
use crate::mis::shading::Shading;
use crate::mis::{Family, SampleRecord, Technique, TechniqueSet, MAX_TECHNIQUES};
use glam::DVec3;

/// The unit of a technique's family.
fn unit(t: Technique) -> &'static dyn Unit {
    match t.family() {
        Family::Bsdf => &super::bsdf::BsdfSampling,
        Family::Light => &super::light::LightSampling,
        Family::Env => &super::env::EnvSampling,
    }
}

impl Shading<'_> {
    /// The radiance arriving at x from a landing along wi: the emission of
    /// the surface point toward x, or the environment's.
    fn arriving(&self, land: &Landing, wi: DVec3) -> DVec3 {
        match land {
            Landing::Environment => self.scene.environment.as_ref().map_or(DVec3::ZERO, |e| e.radiance(wi).as_dvec3()),
            Landing::Emitter { tri, bary, .. } => {
                let front = self.scene.triangles[*tri].cross().as_dvec3().dot(wi) < 0.0;
                self.scene.emission(*tri, *bary, front).as_dvec3()
            }
        }
    }

    /// Draw one sample of technique `i` of `set` from uniforms `u`: the
    /// technique's unit draws it and traces its ray; its record has f with
    /// the radiance arriving and every technique's pdf at the landing. A
    /// sample that lands where no radiance arrives is `SampleRecord::failed`:
    /// no light or environment technique has density there and the (single)
    /// BSDF technique's p_i cancels in W = S p = e_i / n_i.
    pub fn sample(&self, set: &TechniqueSet, i: usize, u: [f32; 4]) -> SampleRecord {
        let t = set.techniques[i].0;
        let Some(dr) = unit(t).sample(self, t, u) else {
            return SampleRecord::failed(i);
        };
        let Some(land) = unit(t).landing(self, &dr) else {
            return SampleRecord::failed(i);
        };
        let wi = dr.wi;
        let le = self.arriving(&land, wi);
        let cos_i = self.cos(wi);
        if le == DVec3::ZERO || !self.admits(wi) {
            return SampleRecord::failed(i);
        }
        let mut p = [0.0; MAX_TECHNIQUES];
        for (k, (tk, _)) in set.techniques.iter().enumerate() {
            p[k] = unit(*tk).pdf(self, *tk, wi, &land);
        }
        SampleRecord { technique: i, f: self.bsdf_eval(wi) * le * cos_i, p }
    }
}

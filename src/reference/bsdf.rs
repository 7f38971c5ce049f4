//! BSDF sampling as a technique on the CPU (twin of the
//! `bsdf_technique_*` entry points of shaders/bsdf.wgsl): a direction from
//! the BSDF (`mis::bsdf`), landing where its ray first hits — an emitter or
//! not, the caller's emission test tells — or in the environment when it
//! hits nothing.

use super::unit::{Draw, Landing, Unit};
use crate::mis::shading::Shading;
use crate::mis::Technique;
use glam::{DVec2, DVec3, Vec2};

pub(super) struct BsdfSampling;

impl Unit for BsdfSampling {
    fn sample(&self, sh: &Shading, _: Technique, u: [f32; 4]) -> Option<Draw> {
        let wi = sh.bsdf_sample(u[0] as f64, DVec2::new(u[1] as f64, u[2] as f64)).filter(|wi| sh.admits(*wi))?;
        Some(Draw { wi, d: wi, tmax: f64::INFINITY, point: None })
    }

    fn landing(&self, sh: &Shading, dr: &Draw) -> Option<Landing> {
        let o = sh.origin_toward(dr.d);
        Some(match sh.intersect(dr.d, dr.tmax) {
            Some(hit) => Landing::Emitter { tri: hit.tri, bary: Vec2::new(hit.u as f32, hit.v as f32), y: o + dr.d * hit.t },
            None => Landing::Environment,
        })
    }

    fn pdf(&self, sh: &Shading, _: Technique, wi: DVec3, _: &Landing) -> f64 {
        sh.bsdf_pdf(wi)
    }
}

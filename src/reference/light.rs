//! Light sampling as a technique on the CPU (twin of the
//! `light_technique_*` entry points of shaders/light.wgsl): an emitter point
//! from the technique's selection and point sampling (`mis::light`), which
//! the sample reaches when its shadow ray, ending just short of it, is
//! clear. Light techniques have no density toward the environment.

use super::unit::{Draw, Landing, Unit};
use crate::mis::shading::Shading;
use crate::mis::{light, Technique};
use glam::DVec3;

pub(super) struct LightSampling;

impl Unit for LightSampling {
    fn sample(&self, sh: &Shading, t: Technique, u: [f32; 4]) -> Option<Draw> {
        let (sel, point) = t.light()?;
        let lp = light::sample(sh.scene, sh.selection, sel, point, sh.x, sh.light_normal(), u)?;
        let wi = (lp.y - sh.x).normalize();
        if !sh.admits(wi) {
            return None;
        }
        // With overlapping emitters the ray goes just past the point: the
        // sample counts where the first surface it hits is the sampled
        // triangle (as a BSDF ray would find it; twin of shaders/light.wgsl).
        let tmax = if sh.scene.overlapping_emitters.is_empty() { 1.0 - 1e-3 } else { 1.0 + 1e-3 };
        Some(Draw { wi, d: lp.y - sh.origin_toward(wi), tmax, point: Some(lp) })
    }

    fn landing(&self, sh: &Shading, dr: &Draw) -> Option<Landing> {
        let lp = dr.point?;
        if !sh.scene.overlapping_emitters.is_empty() {
            if sh.intersect(dr.d, dr.tmax).is_none_or(|h| h.tri != lp.tri) {
                return None;
            }
        } else if sh.occluded_through(dr.d, dr.tmax, lp.tri) {
            return None;
        }
        Some(Landing::Emitter { tri: lp.tri, bary: lp.bary.as_vec2(), y: lp.y })
    }

    fn pdf(&self, sh: &Shading, t: Technique, _: DVec3, land: &Landing) -> f64 {
        let (Some((sel, point)), Landing::Emitter { tri, y, .. }) = (t.light(), land) else {
            return 0.0;
        };
        light::pdf(sh.scene, sh.selection, sel, point, *tri, sh.x, sh.light_normal(), *y)
    }
}

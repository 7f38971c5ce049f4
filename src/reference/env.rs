//! The environment map as a technique on the CPU (twin of the
//! `env_technique_*` entry points of shaders/env.wgsl): a direction from the
//! map's density (`scene::Environment::sample`), which arrives when its ray
//! hits nothing. The technique has density only where rays leave the scene.

use super::unit::{Draw, Landing, Unit};
use crate::mis::shading::Shading;
use crate::mis::Technique;
use glam::DVec3;

pub(super) struct EnvSampling;

impl Unit for EnvSampling {
    fn sample(&self, sh: &Shading, _: Technique, u: [f32; 4]) -> Option<Draw> {
        let (wi, _) = sh.scene.environment.as_ref()?.sample(u)?;
        if !sh.admits(wi) {
            return None;
        }
        Some(Draw { wi, d: wi, tmax: f64::INFINITY, point: None })
    }

    fn landing(&self, sh: &Shading, dr: &Draw) -> Option<Landing> {
        (!sh.occluded(dr.d, dr.tmax)).then_some(Landing::Environment)
    }

    fn pdf(&self, sh: &Shading, _: Technique, wi: DVec3, land: &Landing) -> f64 {
        match (land, &sh.scene.environment) {
            (Landing::Environment, Some(env)) => env.pdf(wi),
            _ => 0.0,
        }
    }
}

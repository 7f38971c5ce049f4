//! Punctual lights on the CPU (twin of shaders/punctual.wgsl): each light
//! once per camera sample with a shadow ray, outside the MIS combination.

use crate::mis::shading::Shading;
use glam::DVec3;

impl Shading<'_> {
    /// What the punctual lights add at x (`scene::punctual`): each one once,
    /// with a shadow ray, outside the MIS combination (no technique has
    /// density on a delta light).
    pub fn punctual(&self) -> DVec3 {
        let scene = self.scene;
        let mut sum = DVec3::ZERO;
        for l in &scene.punctual {
            let Some(a) = l.arrival(self.x) else { continue };
            let cos_i = self.cos(a.wi);
            if !self.admits(a.wi) {
                continue;
            }
            let blocked = if a.distance.is_finite() {
                self.occluded(l.position.as_dvec3() - self.origin_toward(a.wi), 1.0 - 1e-3)
            } else {
                self.occluded(a.wi, f64::INFINITY)
            };
            if !blocked {
                sum += self.bsdf_eval(a.wi) * a.irradiance * cos_i;
            }
        }
        sum
    }
}

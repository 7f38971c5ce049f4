//! A technique family's unit on the CPU (`mis::Family`): what it draws and
//! where it lands (twins of WGSL's `Draw` and `Landing` in
//! shaders/sample_pass.wgsl), and its three entry points.

use crate::mis::light::LightPoint;
use crate::mis::shading::Shading;
use crate::mis::Technique;
use glam::{DVec3, Vec2};

/// What a technique draws from the shading point (WGSL `Draw`): a
/// direction, the ray that tests it from `Shading::origin` (its direction d,
/// scaled to the point for a point, and its extent) and a light technique's
/// emitter point.
pub struct Draw {
    pub wi: DVec3,
    pub d: DVec3,
    pub tmax: f64,
    pub point: Option<LightPoint>,
}

/// Where a technique's ray lands (WGSL `Landing`): a surface point (an
/// emitter radiating toward x or not: `Shading::sample` tests the emission)
/// or the environment (the ray left the scene).
pub enum Landing {
    Emitter { tri: usize, bary: Vec2, y: DVec3 },
    Environment,
}

/// A technique family's unit (`mis::Family`; twin of the WGSL entry points
/// `X_technique_sample`, `_landing` and `_pdf`). `None` is a failed sample.
pub trait Unit {
    /// Draw a sample of technique `t` from uniforms `u`.
    fn sample(&self, sh: &Shading, t: Technique, u: [f32; 4]) -> Option<Draw>;
    /// Trace the drawn ray: where the sample lands, or `None` when it
    /// reaches nothing the technique lands on (occluded).
    fn landing(&self, sh: &Shading, dr: &Draw) -> Option<Landing>;
    /// p_t(wi) per solid angle of technique `t` of this family, for a
    /// sample (of any technique) landing at `land`.
    fn pdf(&self, sh: &Shading, t: Technique, wi: DVec3, land: &Landing) -> f64;
}

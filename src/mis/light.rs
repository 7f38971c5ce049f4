//! Light sampling: an emissive triangle chosen ∝ power with the alias table,
//! then a uniform point on it (area pdf 1/A), converted to solid angle:
//!   p_light(ω) = pmf(tri) / A · d² / |cos θ_l|.
//! f64 reference of `shaders/light.wgsl`.

use crate::scene::Scene;
use glam::{DVec2, DVec3};

/// A point sampled on an emitter.
#[derive(Clone, Copy, Debug)]
pub struct LightPoint {
    pub tri: usize,
    /// Barycentrics (of p1, p2).
    pub bary: DVec2,
    pub y: DVec3,
}

/// Uniform barycentrics from two uniforms (square-root parameterisation).
pub fn uniform_triangle(u1: f64, u2: f64) -> DVec2 {
    let su = u1.sqrt();
    DVec2::new(su * (1.0 - u2), su * u2)
}

pub fn sample(scene: &Scene, u0: f32, u1: f64, u2: f64) -> Option<LightPoint> {
    if scene.emitters.is_empty() {
        return None;
    }
    let k = scene.emitters.table.sample(u0);
    let tri = scene.emitters.triangles[k] as usize;
    let t = &scene.triangles[tri];
    let bary = uniform_triangle(u1, u2);
    let p0 = t.p[0].as_dvec3();
    let y = p0 + (t.p[1].as_dvec3() - p0) * bary.x + (t.p[2].as_dvec3() - p0) * bary.y;
    Some(LightPoint { tri, bary, y })
}

/// Solid-angle density at shading point `x` of choosing point `y` on `tri`.
pub fn pdf(scene: &Scene, tri: usize, x: DVec3, y: DVec3) -> f64 {
    let pmf = scene.emitters.pmf_of_triangle[tri] as f64;
    if pmf <= 0.0 {
        return 0.0;
    }
    let t = &scene.triangles[tri];
    let c = t.cross().as_dvec3();
    let area = 0.5 * c.length();
    let ng = c / (2.0 * area);
    let d = y - x;
    let d2 = d.length_squared();
    let cos_l = ng.dot(d).abs() / d2.sqrt();
    if cos_l <= 0.0 {
        return 0.0;
    }
    pmf / area * d2 / cos_l
}

//! Light sampling: an emitter chosen by a selection distribution (power,
//! uniform, trained, NoMax: `scene::selection`), a triangle inside it ∝ area ×
//! radiance, then a uniform point on the triangle (area pdf 1/A), converted
//! to solid angle:
//!   p(ω) = P_sel(e | x) · P(t | e) / A_t · d² / |cos θ_l|.
//! f64 reference of `shaders/light.wgsl`.

use super::Selection;
use crate::scene::{LightSelection, Scene, NO_EMITTER};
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

/// The selection distribution a technique uses at shading point `x`.
pub fn distribution(scene: &Scene, sel: Selection, x: DVec3) -> usize {
    let s = &scene.selection;
    match sel {
        Selection::Power => LightSelection::POWER,
        Selection::Uniform => LightSelection::UNIFORM,
        Selection::Trained => s.trained(s.grid.cell(x.as_vec3())),
        Selection::NoMax => s.nomax(s.grid.cell(x.as_vec3())),
    }
}

/// Sample a point from uniforms `u` (emitter, triangle, point ×2); None when
/// the distribution is empty.
pub fn sample(scene: &Scene, sel: Selection, x: DVec3, u: [f32; 4]) -> Option<LightPoint> {
    if scene.emitters.is_empty() {
        return None;
    }
    let d = &scene.selection.dists[distribution(scene, sel, x)];
    let e = d.sample(u[0]);
    if d.pmf[e] <= 0.0 {
        return None;
    }
    let em = &scene.emitters.list[e];
    let tri = em.triangles[em.table.sample(u[1])] as usize;
    let t = &scene.triangles[tri];
    let bary = uniform_triangle(u[2] as f64, u[3] as f64);
    let p0 = t.p[0].as_dvec3();
    let y = p0 + (t.p[1].as_dvec3() - p0) * bary.x + (t.p[2].as_dvec3() - p0) * bary.y;
    Some(LightPoint { tri, bary, y })
}

/// Solid-angle density at shading point `x` of choosing point `y` on `tri`.
pub fn pdf(scene: &Scene, sel: Selection, tri: usize, x: DVec3, y: DVec3) -> f64 {
    let e = scene.emitters.of_triangle[tri];
    if e == NO_EMITTER {
        return 0.0;
    }
    let p_sel = scene.selection.dists[distribution(scene, sel, x)].pmf[e as usize] as f64;
    let pmf = p_sel * scene.emitters.pmf_in_emitter[tri] as f64;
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

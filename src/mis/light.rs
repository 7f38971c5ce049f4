//! Light sampling: an emitter chosen by a selection distribution (power,
//! uniform, trained, NoMax: `mis::light_select`; the rows of
//! `mis::selection`), a triangle inside it ∝ area ×
//! radiance — or the triangle directly by the light BVH (`mis::light_bvh`,
//! P(t | x, n)) — then a uniform point on the triangle (area pdf 1/A),
//! converted to solid angle:
//!   p(ω) = P_sel(e | x) · P(t | e) / A_t · d² / |cos θ_l|.
//! With `PointSampling::SolidAngle` the point is instead uniform in the
//! spherical triangle the emitter triangle subtends from x (Arvo 1995), so
//! P(t | e) / Ω replaces P(t | e) / A · d² / |cos θ_l| — where Ω lies in
//! [MIN_SPHERICAL, MAX_SPHERICAL]; tiny or huge solid angles (f32 precision)
//! keep area sampling, decided the same way in `sample` and `pdf`.
//! f64 reference of `shaders/light.wgsl` (warps: `util::sampling`).

use super::light_select::LightSelection;
use super::selection::Selection;
use super::PointSampling;
use crate::scene::Scene;
use crate::util::sampling::{sample_spherical_triangle, solid_angle, uniform_triangle};
use glam::{DVec2, DVec3};

/// A point sampled on an emitter.
#[derive(Clone, Copy, Debug)]
pub struct LightPoint {
    pub tri: usize,
    /// Barycentrics (of p1, p2).
    pub bary: DVec2,
    pub y: DVec3,
}

/// Solid angles (sr) within which spherical sampling is used (as pbrt-v4).
pub const MIN_SPHERICAL: f64 = 3e-4;
pub const MAX_SPHERICAL: f64 = 6.22;

fn uses_spherical(point: PointSampling, omega: f64) -> bool {
    point == PointSampling::SolidAngle && (MIN_SPHERICAL..=MAX_SPHERICAL).contains(&omega)
}

/// Sample a point from uniforms `u` (emitter, triangle, point ×2) at shading
/// point x with normal n (the light BVH's importance; zero: none); None when
/// the distribution is empty.
#[allow(clippy::too_many_arguments)]
pub fn sample(scene: &Scene, selection: &LightSelection, sel: Selection, point: PointSampling, x: DVec3, n: DVec3, u: [f32; 4]) -> Option<LightPoint> {
    let tri = sel.sample(selection, scene, x, n, [u[0], u[1]])?;
    let t = &scene.triangles[tri];
    let p = t.p.map(|v| v.as_dvec3());
    if point == PointSampling::SolidAngle && uses_spherical(point, solid_angle(x, p)) {
        let w = sample_spherical_triangle((p[0] - x).normalize(), (p[1] - x).normalize(), (p[2] - x).normalize(), [u[2] as f64, u[3] as f64])?;
        // The point where the direction meets the triangle's plane.
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let ng = e1.cross(e2);
        let denom = w.dot(ng);
        if denom == 0.0 {
            return None;
        }
        let y = x + w * ((p[0] - x).dot(ng) / denom);
        // Barycentrics of y (for textured emission), clamped into the triangle.
        let (d, n2) = (y - p[0], ng.length_squared());
        let b1 = d.cross(e2).dot(ng) / n2;
        let b2 = e1.cross(d).dot(ng) / n2;
        let bary = DVec2::new(b1.clamp(0.0, 1.0), b2.clamp(0.0, 1.0));
        return Some(LightPoint { tri, bary, y });
    }
    let bary = uniform_triangle(u[2] as f64, u[3] as f64);
    let y = p[0] + (p[1] - p[0]) * bary.x + (p[2] - p[0]) * bary.y;
    Some(LightPoint { tri, bary, y })
}

/// Solid-angle density at shading point `x` (normal `n`) of choosing point `y` on `tri`.
#[allow(clippy::too_many_arguments)]
pub fn pdf(scene: &Scene, selection: &LightSelection, sel: Selection, point: PointSampling, tri: usize, x: DVec3, n: DVec3, y: DVec3) -> f64 {
    let pmf = sel.pmf(selection, scene, x, n, tri);
    if pmf <= 0.0 {
        return 0.0;
    }
    let t = &scene.triangles[tri];
    if point == PointSampling::SolidAngle {
        let omega = solid_angle(x, t.p.map(|v| v.as_dvec3()));
        if uses_spherical(point, omega) {
            return pmf / omega;
        }
    }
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

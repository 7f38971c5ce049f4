//! Light sampling: an emitter chosen by a selection distribution (power,
//! uniform, trained, NoMax: `scene::selection`), a triangle inside it ∝ area ×
//! radiance, then a uniform point on the triangle (area pdf 1/A), converted
//! to solid angle:
//!   p(ω) = P_sel(e | x) · P(t | e) / A_t · d² / |cos θ_l|.
//! With `PointSampling::SolidAngle` the point is instead uniform in the
//! spherical triangle the emitter triangle subtends from x (Arvo 1995), so
//! P(t | e) / Ω replaces P(t | e) / A · d² / |cos θ_l| — where Ω lies in
//! [MIN_SPHERICAL, MAX_SPHERICAL]; tiny or huge solid angles (f32 precision)
//! keep area sampling, decided the same way in `sample` and `pdf`.
//! f64 reference of `shaders/light.wgsl`.

use super::{PointSampling, Selection};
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

/// Solid angles (sr) within which spherical sampling is used (as pbrt-v4).
pub const MIN_SPHERICAL: f64 = 3e-4;
pub const MAX_SPHERICAL: f64 = 6.22;

/// Solid angle of triangle (p0, p1, p2) seen from x (Van Oosterom & Strackee).
pub fn solid_angle(x: DVec3, p: [DVec3; 3]) -> f64 {
    let a = (p[0] - x).normalize();
    let b = (p[1] - x).normalize();
    let c = (p[2] - x).normalize();
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

fn uses_spherical(point: PointSampling, omega: f64) -> bool {
    point == PointSampling::SolidAngle && (MIN_SPHERICAL..=MAX_SPHERICAL).contains(&omega)
}

/// Uniform direction in the spherical triangle (a, b, c) (unit vectors),
/// Arvo 1995 in pbrt-v4's formulation.
pub fn sample_spherical_triangle(a: DVec3, b: DVec3, c: DVec3, u: [f64; 2]) -> Option<DVec3> {
    let (nab, nbc, nca) = (a.cross(b), b.cross(c), c.cross(a));
    if nab.length_squared() == 0.0 || nbc.length_squared() == 0.0 || nca.length_squared() == 0.0 {
        return None;
    }
    let (nab, nbc, nca) = (nab.normalize(), nbc.normalize(), nca.normalize());
    let angle = |v: DVec3, w: DVec3| v.dot(w).clamp(-1.0, 1.0).acos();
    let alpha = angle(nab, -nca);
    let beta = angle(nbc, -nab);
    let gamma = angle(nca, -nbc);
    let a_pi = alpha + beta + gamma;
    let ap_pi = std::f64::consts::PI + u[0] * (a_pi - std::f64::consts::PI);
    let (sin_a, cos_a) = alpha.sin_cos();
    let sin_phi = ap_pi.sin() * cos_a - ap_pi.cos() * sin_a;
    let cos_phi = ap_pi.cos() * cos_a + ap_pi.sin() * sin_a;
    let k1 = cos_phi + cos_a;
    let k2 = sin_phi - sin_a * a.dot(b);
    let cos_bp = ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_a) / ((k2 * sin_phi + k1 * cos_phi) * sin_a)).clamp(-1.0, 1.0);
    let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
    let gs = |v: DVec3, w: DVec3| (v - w * v.dot(w)).normalize_or_zero();
    let cp = a * cos_bp + gs(c, a) * sin_bp;
    let cos_t = 1.0 - u[1] * (1.0 - cp.dot(b));
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let w = b * cos_t + gs(cp, b) * sin_t;
    if w.is_finite() && w != DVec3::ZERO { Some(w.normalize()) } else { None }
}

/// Sample a point from uniforms `u` (emitter, triangle, point ×2); None when
/// the distribution is empty.
pub fn sample(scene: &Scene, sel: Selection, point: PointSampling, x: DVec3, u: [f32; 4]) -> Option<LightPoint> {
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

/// Solid-angle density at shading point `x` of choosing point `y` on `tri`.
pub fn pdf(scene: &Scene, sel: Selection, point: PointSampling, tri: usize, x: DVec3, y: DVec3) -> f64 {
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

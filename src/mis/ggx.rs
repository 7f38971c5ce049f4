//! The GGX specular lobe of the glTF BRDF (`mis::bsdf::Bsdf`): D, Smith V
//! and G1, the full BRDF with Fresnel, and visible-normal sampling (Heitz
//! 2018). f64 twin of shaders/ggx.wgsl, function by function. The
//! distribution itself (D, V, G1, the visible normal) is also a set of free
//! functions of α, which the dielectric interface (`mis::dielectric`) uses.

use super::bsdf::Bsdf;
use crate::util::color::luminance_f64;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// GGX normal distribution D(h) of roughness α about n, with sin² from a
/// cross product for precision.
pub fn ggx_d(alpha: f64, n: DVec3, h: DVec3) -> f64 {
    let a2 = alpha * alpha;
    let c = n.dot(h);
    let s2 = n.cross(h).length_squared();
    let t = c * c * a2 + s2;
    a2 / (PI * t * t)
}

/// Height-correlated Smith visibility V = G / (4 n·l n·v) (n·l, n·v ≥ 0).
pub fn smith_v(alpha: f64, nl: f64, nv: f64) -> f64 {
    let a2 = alpha * alpha;
    let gv = nl * (nv * nv * (1.0 - a2) + a2).sqrt();
    let gl = nv * (nl * nl * (1.0 - a2) + a2).sqrt();
    let d = gv + gl;
    if d > 0.0 {
        0.5 / d
    } else {
        0.0
    }
}

/// Smith G1 for GGX (n·v ≥ 0).
pub fn smith_g1(alpha: f64, nv: f64) -> f64 {
    let a2 = alpha * alpha;
    2.0 * nv / (nv + (a2 + (1.0 - a2) * nv * nv).sqrt())
}

/// A visible normal seen from wo (n·v = nv > 0) in the frame (t, b, n), by
/// Heitz 2018, "Sampling the GGX distribution of visible normals".
pub fn vndf_normal(alpha: f64, n: DVec3, wo: DVec3, t: DVec3, b: DVec3, nv: f64, u: DVec2) -> DVec3 {
    let a = alpha;
    let vl = DVec3::new(wo.dot(t), wo.dot(b), nv);
    let vh = DVec3::new(a * vl.x, a * vl.y, vl.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 { DVec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt() } else { DVec3::X };
    let t2 = vh.cross(t1);
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    let s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    let ne = DVec3::new(a * nh.x, a * nh.y, nh.z.max(0.0)).normalize();
    t * ne.x + b * ne.y + n * ne.z
}

impl Bsdf {
    pub(super) fn ggx_d(&self, n: DVec3, h: DVec3) -> f64 {
        ggx_d(self.alpha, n, h)
    }

    pub(super) fn smith_v(&self, nl: f64, nv: f64) -> f64 {
        smith_v(self.alpha, nl, nv)
    }

    /// Probability of choosing the specular lobe (depends on n·v only).
    pub fn specular_probability(&self, nv: f64) -> f64 {
        if !self.has_specular() {
            return 0.0;
        }
        if self.metallic >= 1.0 {
            return 1.0;
        }
        let f = self.dielectric_fresnel((1.0 - nv.clamp(0.0, 1.0)).powi(5)).max_element();
        let e_spec = self.metallic + (1.0 - self.metallic) * self.specular * f;
        let e_diff = (1.0 - self.metallic) * (1.0 - self.specular * self.dielectric_fresnel(0.0).max_element()) * luminance_f64(self.base_color);
        if e_diff <= 0.0 {
            return 1.0;
        }
        (e_spec / (e_spec + e_diff)).clamp(0.1, 0.9)
    }

    pub(super) fn smith_g1(&self, nv: f64) -> f64 {
        smith_g1(self.alpha, nv)
    }

    /// The whole BRDF of a material with a specular lobe (n·l, n·v > 0).
    pub(super) fn glossy_eval(&self, n: DVec3, wo: DVec3, wi: DVec3, nl: f64, nv: f64) -> DVec3 {
        let c = self.base_color;
        let diffuse = c / PI;
        let h = (wi + wo).normalize();
        let vh = wo.dot(h).abs();
        let fw = (1.0 - vh).powi(5);
        let vd = self.smith_v(nl, nv) * self.ggx_d(n, h);
        let dielectric = self.dielectric(diffuse, fw, vd);
        let metal = (c + (DVec3::ONE - c) * fw) * vd;
        dielectric.lerp(metal, self.metallic)
    }

    /// Visible-normal pdf D_v(h) / (4 |wo·h|) = G1(wo) D(h) / (4 n·v).
    pub(super) fn vndf_pdf(&self, n: DVec3, wo: DVec3, wi: DVec3, nv: f64) -> f64 {
        let h = (wi + wo).normalize();
        self.smith_g1(nv) * self.ggx_d(n, h) / (4.0 * nv)
    }

    /// A direction by visible normals: wo reflected about one (`vndf_normal`).
    pub(super) fn vndf_sample(&self, n: DVec3, wo: DVec3, t: DVec3, b: DVec3, nv: f64, u: DVec2) -> DVec3 {
        let hw = vndf_normal(self.alpha, n, wo, t, b, nv, u);
        2.0 * wo.dot(hw) * hw - wo
    }
}

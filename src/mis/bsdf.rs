//! The glTF 2.0 metallic-roughness BRDF (specification Appendix B) with
//! KHR_materials_specular's specularFactor s, and its sampling technique:
//! a mixture of cosine sampling (diffuse lobe) and GGX visible-normal sampling
//! (Heitz 2018, specular lobe). f64 reference of `shaders/bsdf.wgsl` (its
//! GGX lobe: `shaders/ggx.wgsl`).
//!
//!   α = roughness², D = α² / (π ((n·h)²(α²−1) + 1)²)
//!   V = 0.5 / (n·l √((n·v)²(1−α²)+α²) + n·v √((n·l)²(1−α²)+α²))
//!   dielectric = (1 − s F) c/π + s F V D,  F = 0.04 + 0.96 (1 − |v·h|)⁵
//!   metal      = V D (c + (1 − c)(1 − |v·h|)⁵)
//!   f          = mix(dielectric, metal, metallic)
//!
//! All pdfs are in solid angle. Directions are world-space unit vectors; `n`
//! is the shading normal on the side of `wo`.

use crate::scene::material::SurfaceParams;
use crate::util::color::luminance_f64;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// Smallest GGX α used (roughness 0.01): keeps D and the pdfs finite in f32.
pub const ALPHA_MIN: f64 = 1e-4;

#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    pub base_color: DVec3,
    pub metallic: f64,
    pub alpha: f64,
    pub specular: f64,
}

/// Orthonormal basis around unit `n` (Duff et al. 2017).
pub fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

impl Bsdf {
    pub fn new(p: &SurfaceParams) -> Bsdf {
        Bsdf {
            base_color: p.base_color.as_dvec3(),
            metallic: p.metallic as f64,
            alpha: ((p.roughness as f64) * (p.roughness as f64)).max(ALPHA_MIN),
            specular: p.specular as f64,
        }
    }

    fn has_specular(&self) -> bool {
        self.metallic > 0.0 || self.specular > 0.0
    }

    /// GGX normal distribution D(h), with sin² from a cross product for precision.
    fn d(&self, n: DVec3, h: DVec3) -> f64 {
        let a2 = self.alpha * self.alpha;
        let c = n.dot(h);
        let s2 = n.cross(h).length_squared();
        let t = c * c * a2 + s2;
        a2 / (PI * t * t)
    }

    /// Height-correlated Smith visibility V = G / (4 n·l n·v).
    fn v(&self, nl: f64, nv: f64) -> f64 {
        let a2 = self.alpha * self.alpha;
        let gv = nl * (nv * nv * (1.0 - a2) + a2).sqrt();
        let gl = nv * (nl * nl * (1.0 - a2) + a2).sqrt();
        let d = gv + gl;
        if d > 0.0 {
            0.5 / d
        } else {
            0.0
        }
    }

    /// f(wo, wi), zero below either horizon.
    pub fn eval(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        let nl = n.dot(wi);
        let nv = n.dot(wo);
        if nl <= 0.0 || nv <= 0.0 {
            return DVec3::ZERO;
        }
        let c = self.base_color;
        let diffuse = c / PI;
        if !self.has_specular() {
            return diffuse;
        }
        let h = (wi + wo).normalize();
        let vh = wo.dot(h).abs();
        let fw = (1.0 - vh).powi(5);
        let vd = self.v(nl, nv) * self.d(n, h);
        let f_d = 0.04 + 0.96 * fw;
        let dielectric = diffuse * (1.0 - self.specular * f_d) + DVec3::splat(self.specular * f_d * vd);
        let metal = (c + (DVec3::ONE - c) * fw) * vd;
        dielectric.lerp(metal, self.metallic)
    }

    /// Probability of choosing the specular lobe (depends on n·v only).
    pub fn specular_probability(&self, nv: f64) -> f64 {
        if !self.has_specular() {
            return 0.0;
        }
        if self.metallic >= 1.0 {
            return 1.0;
        }
        let f = 0.04 + 0.96 * (1.0 - nv.clamp(0.0, 1.0)).powi(5);
        let e_spec = self.metallic + (1.0 - self.metallic) * self.specular * f;
        let e_diff = (1.0 - self.metallic) * (1.0 - self.specular * 0.04) * luminance_f64(self.base_color);
        if e_diff <= 0.0 {
            return 1.0;
        }
        (e_spec / (e_spec + e_diff)).clamp(0.1, 0.9)
    }

    /// Smith G1 for GGX.
    fn g1(&self, nv: f64) -> f64 {
        let a2 = self.alpha * self.alpha;
        2.0 * nv / (nv + (a2 + (1.0 - a2) * nv * nv).sqrt())
    }

    /// Solid-angle pdf of sampling `wi` given `wo`.
    pub fn pdf(&self, n: DVec3, wo: DVec3, wi: DVec3) -> f64 {
        let nl = n.dot(wi);
        let nv = n.dot(wo);
        if nl <= 0.0 || nv <= 0.0 {
            return 0.0;
        }
        let ps = self.specular_probability(nv);
        let mut pdf = (1.0 - ps) * nl / PI;
        if ps > 0.0 {
            let h = (wi + wo).normalize();
            // Visible-normal pdf D_v(h) / (4 |wo·h|) = G1(wo) D(h) / (4 n·v)
            pdf += ps * self.g1(nv) * self.d(n, h) / (4.0 * nv);
        }
        pdf
    }

    /// Sample a direction from uniforms (u0 picks the lobe, u picks the direction).
    /// Returns None below the horizon (the sample then fails).
    pub fn sample(&self, n: DVec3, wo: DVec3, u0: f64, u: DVec2) -> Option<DVec3> {
        let nv = n.dot(wo);
        if nv <= 0.0 {
            return None;
        }
        let (t, b) = basis(n);
        let wi = if u0 < self.specular_probability(nv) {
            // Heitz 2018, "Sampling the GGX distribution of visible normals".
            let a = self.alpha;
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
            let hw = t * ne.x + b * ne.y + n * ne.z;
            2.0 * wo.dot(hw) * hw - wo
        } else {
            // Cosine-weighted hemisphere (concentric-free polar form).
            let r = u.x.sqrt();
            let phi = 2.0 * PI * u.y;
            let z = (1.0 - u.x).max(0.0).sqrt();
            t * (r * phi.cos()) + b * (r * phi.sin()) + n * z
        };
        if n.dot(wi) <= 0.0 {
            None
        } else {
            Some(wi.normalize())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::rand;

    fn params(base: f32, metallic: f32, roughness: f32, specular: f32) -> SurfaceParams {
        SurfaceParams { base_color: glam::Vec3::splat(base), metallic, roughness, specular }
    }

    /// ∫ pdf dω over the hemisphere ≈ 1 (uniform-sphere Monte Carlo), and the
    /// sampler's histogram follows the pdf: E_sample[g] = ∫ g pdf.
    #[test]
    fn pdf_integrates_to_one_and_matches_sampler() {
        let n = DVec3::new(0.3, 0.2, 0.93).normalize();
        let wo = DVec3::new(-0.5, 0.1, 0.6).normalize();
        for p in [params(0.8, 0.0, 1.0, 0.0), params(0.5, 0.0, 0.5, 1.0), params(0.9, 1.0, 0.3, 1.0), params(0.2, 0.5, 0.7, 0.5)] {
            let bsdf = Bsdf::new(&p);
            let m = 400_000;
            let (mut integral, mut sampled_g, mut quad_g) = (0.0, 0.0, 0.0);
            let g = |w: DVec3| (w.dot(n)).max(0.0).powi(3) + 0.3 * w.x.max(0.0);
            let mut accepted = 0;
            for i in 0..m {
                // Uniform sphere direction.
                let z = 1.0 - 2.0 * rand(9, i, 0, 0) as f64;
                let phi = 2.0 * PI * rand(9, i, 0, 1) as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let w = DVec3::new(r * phi.cos(), r * phi.sin(), z);
                let pdf = bsdf.pdf(n, wo, w);
                integral += pdf * 4.0 * PI;
                quad_g += g(w) * pdf * 4.0 * PI;
                if let Some(wi) = bsdf.sample(n, wo, rand(5, i, 0, 0) as f64, DVec2::new(rand(5, i, 0, 1) as f64, rand(5, i, 0, 2) as f64)) {
                    sampled_g += g(wi);
                    accepted += 1;
                }
            }
            let integral = integral / m as f64;
            // Samples lost below the horizon are exactly the pdf mass missing above it.
            let kept = accepted as f64 / m as f64;
            assert!((integral - kept).abs() < 0.03, "{p:?}: ∫pdf = {integral}, kept {kept}");
            let a = sampled_g / m as f64;
            let b = quad_g / m as f64;
            assert!((a - b).abs() < 0.03 * b.max(0.05), "{p:?}: sampled {a} vs pdf-weighted {b}");
        }
    }

    #[test]
    fn lambert_is_albedo_over_pi_and_energy_is_bounded() {
        let n = DVec3::Z;
        let wo = DVec3::new(0.0, 0.6, 0.8);
        let b = Bsdf::new(&params(0.5, 0.0, 1.0, 0.0));
        let f = b.eval(n, wo, DVec3::new(0.3, 0.0, 0.95).normalize());
        assert!((f.x - 0.5 / PI).abs() < 1e-12);
        // White furnace: ∫ f cos ≤ 1 for every material.
        for p in [params(1.0, 1.0, 0.2, 1.0), params(1.0, 0.0, 0.5, 1.0), params(1.0, 0.0, 1.0, 0.0)] {
            let b = Bsdf::new(&p);
            let mut e = 0.0;
            let m = 200_000;
            for i in 0..m {
                if let Some(wi) = b.sample(n, wo, rand(2, i, 0, 0) as f64, DVec2::new(rand(2, i, 0, 1) as f64, rand(2, i, 0, 2) as f64)) {
                    e += b.eval(n, wo, wi).x * n.dot(wi) / b.pdf(n, wo, wi);
                }
            }
            let e = e / m as f64;
            assert!(e <= 1.02 && e > 0.5, "{p:?}: albedo {e}");
        }
    }
}

//! The glTF 2.0 metallic-roughness BRDF (specification Appendix B) with
//! KHR_materials_specular's specularFactor s, and its sampling technique:
//! a mixture of cosine sampling (diffuse lobe) and GGX visible-normal sampling
//! (Heitz 2018, specular lobe). f64 reference of `shaders/bsdf.wgsl` (its
//! GGX lobe: `mis/ggx.rs`, twin of `shaders/ggx.wgsl`).
//!
//!   α = roughness², D = α² / (π ((n·h)²(α²−1) + 1)²)
//!   V = 0.5 / (n·l √((n·v)²(1−α²)+α²) + n·v √((n·l)²(1−α²)+α²))
//!   dielectric = (1 − s max F) c/π + s F V D,  F = f0 + (1 − f0)(1 − |v·h|)⁵
//!                (f0 = 0.04, or KHR_materials_specular's colour: `mis::specular_color`)
//!   metal      = V D (c + (1 − c)(1 − |v·h|)⁵)
//!   f          = mix(dielectric, metal, metallic)
//!
//! under KHR_materials_clearcoat's coat when the material has one
//! (`mis::clearcoat`: (1 − w) f + w V_c D_c, sampled as a mixture).
//!
//! All pdfs are in solid angle. Directions are world-space unit vectors; `n`
//! is the shading normal on the side of `wo`.

use crate::scene::material::SurfaceParams;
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
    /// The dielectric's Fresnel at normal incidence (`mis::specular_color`);
    /// None: glTF's grey 0.04.
    pub f0: Option<DVec3>,
    /// The clear coat's factor (0: none) and GGX α (`mis::clearcoat`).
    pub coat: f64,
    pub coat_alpha: f64,
    /// The coat's own shading normal (`Material::has_coat_normal`; None:
    /// the base's).
    pub coat_n: Option<DVec3>,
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
            f0: p.specular_f0.map(|f| f.as_dvec3()),
            coat: p.clearcoat as f64,
            coat_alpha: ((p.clearcoat_roughness as f64) * (p.clearcoat_roughness as f64)).max(ALPHA_MIN),
            coat_n: None,
        }
    }

    pub(super) fn has_specular(&self) -> bool {
        self.metallic > 0.0 || self.specular > 0.0
    }

    /// f(wo, wi), zero below either horizon.
    pub fn eval(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        let nl = n.dot(wi);
        let nv = n.dot(wo);
        if nl <= 0.0 || nv <= 0.0 {
            return DVec3::ZERO;
        }
        let base = if self.has_specular() { self.glossy_eval(n, wo, wi, nl, nv) } else { self.base_color / PI };
        if let Some((c, cv)) = self.coat_frame(n, wo) {
            // The coat's lobe with its own cosine: f cos_n = … + w f_c cos_c.
            let w = self.coat_weight(cv);
            let cl = c.dot(wi);
            let coat = if cl > 0.0 { w * self.coat_eval(c, wo, wi, cl, cv) * (cl / nl) } else { 0.0 };
            return base * (1.0 - w) + DVec3::splat(coat);
        }
        base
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
            pdf += ps * self.vndf_pdf(n, wo, wi, nv);
        }
        if let Some((c, cv)) = self.coat_frame(n, wo) {
            let pc = self.coat_probability(cv);
            let coat = if c.dot(wi) > 0.0 { self.coat_pdf(c, wo, wi, cv) } else { 0.0 };
            return pc * coat + (1.0 - pc) * pdf;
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
        let mut u0 = u0;
        if let Some((c, cv)) = self.coat_frame(n, wo) {
            let pc = self.coat_probability(cv);
            if u0 < pc {
                let (tc, bc) = basis(c);
                let wi = self.coat_sample(c, wo, tc, bc, cv, u);
                return (n.dot(wi) > 0.0 && c.dot(wi) > 0.0).then(|| wi.normalize());
            }
            u0 = (u0 - pc) / (1.0 - pc);
        }
        let wi = if u0 < self.specular_probability(nv) {
            self.vndf_sample(n, wo, t, b, nv, u)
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

/// The lobe checks the mixture's parts share (mis/clearcoat.rs,
/// mis/specular_color.rs).
#[cfg(test)]
pub(crate) mod checks {
    use super::Bsdf;
    use crate::util::rng::rand;
    use glam::{DVec2, DVec3};

    /// Each case's sampler at n = +Z from its wo against its pdf
    /// (chi-square over the sphere, 200 000 samples in 16 × 32 bins;
    /// failures as many as the pdf lacks above the horizon) and its albedo
    /// ∫ f cos (100 000 samples) ≤ 1.01 per channel, random numbers keyed by
    /// the case's key; the cases in parallel, labelled by their names.
    pub fn samples_its_pdf_and_keeps_the_energy(cases: &[(String, Bsdf, DVec3, u32)]) {
        let n = DVec3::Z;
        std::thread::scope(|s| {
            let jobs: Vec<_> = cases
                .iter()
                .map(|(name, b, wo, key)| {
                    s.spawn(move || {
                        let (wo, key) = (*wo, *key);
                        let u = |k, d| rand(key, k, d, 0) as f64;
                        let draw = |k| b.sample(n, wo, u(k, 1), DVec2::new(u(k, 2), u(k, 3)));
                        let chi = crate::util::chi2::test(200_000, 16, 32, draw, |wi| b.pdf(n, wo, wi));
                        let m = 100_000;
                        let mut e = DVec3::ZERO;
                        for k in 0..m {
                            if let Some(wi) = b.sample(n, wo, u(k, 4), DVec2::new(u(k, 5), u(k, 6))) {
                                e += b.eval(n, wo, wi) * n.dot(wi) / b.pdf(n, wo, wi);
                            }
                        }
                        (name, chi, e / m as f64)
                    })
                })
                .collect();
            let n = jobs.len() as f64;
            for j in jobs {
                let (name, r, e) = j.join().unwrap();
                assert!(r.p_value > 1e-3 / n, "{name}: {r:?}");
                assert!(r.failures_agree(1e-3), "{name}: {r:?}");
                assert!(e.max_element() <= 1.01, "{name}: albedo {e}");
            }
        });
    }

    /// wo at `deg` degrees from +Z in the xz-plane.
    pub fn wo_at(deg: f64) -> DVec3 {
        let t = deg.to_radians();
        DVec3::new(t.sin(), 0.0, t.cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::rand;

    fn params(base: f32, metallic: f32, roughness: f32, specular: f32) -> SurfaceParams {
        SurfaceParams {
            base_color: glam::Vec3::splat(base),
            metallic,
            roughness,
            specular,
            specular_f0: None,
            transmission: 0.0,
            clearcoat: 0.0,
            clearcoat_roughness: 0.0,
        }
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

    /// Chi-square of the sampler against its pdf (`util::chi2`): several
    /// materials and roughnesses, incident angles up to grazing (89°).
    #[test]
    fn sampling_passes_chi_square_against_the_pdf() {
        let n = DVec3::Z;
        let cases =
            [params(0.8, 0.0, 1.0, 0.0), params(0.5, 0.0, 0.5, 1.0), params(0.9, 1.0, 0.3, 1.0), params(0.2, 0.5, 0.1, 0.5), params(0.9, 1.0, 0.05, 1.0)];
        let runs: Vec<(usize, f64)> = (0..cases.len()).flat_map(|c| [0.0f64, 45.0, 80.0, 89.0].map(|d| (c, d))).collect();
        std::thread::scope(|s| {
            let jobs: Vec<_> = runs
                .iter()
                .map(|&(c, deg)| {
                    let p = cases[c];
                    s.spawn(move || {
                        let b = Bsdf::new(&p);
                        let t = deg.to_radians();
                        let wo = DVec3::new(t.sin(), 0.0, t.cos());
                        let key = 40 + c as u32;
                        let draw = |k| b.sample(n, wo, rand(key, k, 1, 0) as f64, DVec2::new(rand(key, k, 1, 1) as f64, rand(key, k, 1, 2) as f64));
                        (p, deg, crate::util::chi2::test(200_000, 16, 32, draw, |wi| b.pdf(n, wo, wi)))
                    })
                })
                .collect();
            for j in jobs {
                let (p, deg, r) = j.join().unwrap();
                assert!(r.p_value > 1e-3 / 20.0, "{p:?} at {deg}°: {r:?}");
                // As many failures (below the horizon) as the pdf lacks (its
                // mass known to ~5e-4 for the narrowest lobe).
                assert!(r.failures_agree(1e-3), "{p:?} at {deg}°: {r:?}");
            }
        });
    }
}

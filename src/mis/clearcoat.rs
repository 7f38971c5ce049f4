//! KHR_materials_clearcoat: a smooth or rough clear coat (ior 1.5) over the
//! metal-rough base, layered as the extension specifies, its lobe a GGX
//! reflection of the coat's own roughness about the coat's normal (the
//! base's shading normal; or, with a normal-mapped base or a
//! clearcoatNormalTexture, the vertex normal or that map's: `coat_n`, its
//! lobe then weighed by its own cosine, f_c (n_c·l)/(n·l)). f64
//! twin of shaders/clearcoat.wgsl, function by function; the mixture lives
//! in `Bsdf::eval`, `pdf`, `sample` (mis/bsdf.rs).
//!
//!   w = c F_c(n·v),  F_c(x) = 0.04 + 0.96 (1 − x)⁵  (the coat's f0 for ior 1.5)
//!   f = (1 − w) f_base + w V_c D_c,  α_c = max(clearcoatRoughness², ALPHA_MIN)
//!
//! Sampling picks the coat with probability p_c = w / (w + (1 − w) E_base)
//! (E_base the base's expected albedo, as `specular_probability` weighs
//! the base's lobes), clamped to [0.05, 0.95] so that both lobes keep
//! density wherever their f is not zero; the pdf is the mixture
//! p_c pdf_coat + (1 − p_c) pdf_base, which every MIS weight reads.
//! The layering weighs by n·v alone (the extension's form), so the coated
//! BRDF is not reciprocal; ∫ f cos ≤ 1 holds (the coat's lobe reflects at
//! most w, the base gets 1 − w).

use super::bsdf::Bsdf;
use super::ggx::{ggx_d, smith_g1, smith_v, vndf_normal};
use crate::util::color::luminance_f64;
use glam::{DVec2, DVec3};

impl Bsdf {
    pub(super) fn has_coat(&self) -> bool {
        self.coat > 0.0
    }

    /// The coat's normal at a vertex of shading normal n and its cosine
    /// with wo, when the coat is there (its normal faces wo).
    pub(super) fn coat_frame(&self, n: DVec3, wo: DVec3) -> Option<(DVec3, f64)> {
        if !self.has_coat() {
            return None;
        }
        let c = self.coat_n.unwrap_or(n);
        let cv = c.dot(wo);
        (cv > 0.0).then_some((c, cv))
    }

    /// The coat's share w = c F_c(n·v) of what reaches the eye.
    pub fn coat_weight(&self, nv: f64) -> f64 {
        self.coat * (0.04 + 0.96 * (1.0 - nv.clamp(0.0, 1.0)).powi(5))
    }

    /// The probability of sampling the coat's lobe.
    pub fn coat_probability(&self, nv: f64) -> f64 {
        let w = self.coat_weight(nv);
        let c = self.base_color;
        let e_base = if self.has_specular() {
            let f = 0.04 + 0.96 * (1.0 - nv.clamp(0.0, 1.0)).powi(5);
            self.metallic + (1.0 - self.metallic) * (self.specular * f + (1.0 - self.specular * 0.04) * luminance_f64(c))
        } else {
            luminance_f64(c)
        };
        (w / (w + (1.0 - w) * e_base)).clamp(0.05, 0.95)
    }

    /// The coat's lobe V_c D_c (n·l, n·v > 0).
    pub(super) fn coat_eval(&self, n: DVec3, wo: DVec3, wi: DVec3, nl: f64, nv: f64) -> f64 {
        let h = (wi + wo).normalize();
        smith_v(self.coat_alpha, nl, nv) * ggx_d(self.coat_alpha, n, h)
    }

    /// The coat's visible-normal pdf G1(wo) D(h) / (4 n·v).
    pub(super) fn coat_pdf(&self, n: DVec3, wo: DVec3, wi: DVec3, nv: f64) -> f64 {
        let h = (wi + wo).normalize();
        smith_g1(self.coat_alpha, nv) * ggx_d(self.coat_alpha, n, h) / (4.0 * nv)
    }

    /// wo reflected about a visible normal of the coat.
    pub(super) fn coat_sample(&self, n: DVec3, wo: DVec3, t: DVec3, b: DVec3, nv: f64, u: DVec2) -> DVec3 {
        let h = vndf_normal(self.coat_alpha, n, wo, t, b, nv, u);
        2.0 * wo.dot(h) * h - wo
    }
}

#[cfg(test)]
mod tests {
    use crate::mis::bsdf::checks::{samples_its_pdf_and_keeps_the_energy, wo_at};
    use crate::mis::bsdf::Bsdf;
    use crate::scene::material::SurfaceParams;
    use crate::util::rng::rand;
    use glam::{DVec2, DVec3, Vec3};

    fn coated(base: f32, metallic: f32, roughness: f32, coat: f32, coat_roughness: f32) -> Bsdf {
        Bsdf::new(&SurfaceParams {
            base_color: Vec3::splat(base),
            metallic,
            roughness,
            specular: 1.0,
            specular_f0: None,
            transmission: 0.0,
            clearcoat: coat,
            clearcoat_roughness: coat_roughness,
        })
    }

    /// The coated BRDF's sampler against its pdf (chi-square over the
    /// sphere; failures as many as the pdf lacks above the horizon), several
    /// bases, coats (roughness ≥ 0.05: the bins cannot resolve a narrower
    /// lobe) and angles up to grazing; and a white furnace bound per
    /// material: ∫ f cos ≤ 1, the smooth coat over white Lambert at normal
    /// incidence (1 − w) + w exactly (its lobe is a mirror there).
    #[test]
    fn the_coat_samples_its_pdf_and_keeps_the_energy() {
        let cases = [(0.8, 0.0, 1.0, 1.0, 0.08), (0.5, 0.0, 0.5, 1.0, 0.3), (0.9, 1.0, 0.4, 0.5, 0.1), (0.0, 0.0, 1.0, 1.0, 0.6), (0.2, 0.5, 0.7, 0.3, 0.05)];
        let runs: Vec<_> = (0..cases.len())
            .flat_map(|c| {
                let (base, m, r, coat, cr) = cases[c];
                [0.0f64, 50.0, 85.0].map(|deg| (format!("{:?} at {deg}°", cases[c]), coated(base, m, r, coat, cr), wo_at(deg), 170 + c as u32))
            })
            .collect();
        samples_its_pdf_and_keeps_the_energy(&runs);
        let b = coated(1.0, 0.0, 1.0, 1.0, 0.0);
        let b = Bsdf { specular: 0.0, ..b };
        let (m, mut e) = (200_000, 0.0);
        for k in 0..m {
            let wo = DVec3::Z;
            if let Some(wi) = b.sample(DVec3::Z, wo, rand(3, k, 0, 0) as f64, DVec2::new(rand(3, k, 0, 1) as f64, rand(3, k, 0, 2) as f64)) {
                e += b.eval(DVec3::Z, wo, wi).x * wi.z / b.pdf(DVec3::Z, wo, wi);
            }
        }
        let e = e / m as f64;
        assert!((e - 1.0).abs() < 2e-3, "white Lambert under a smooth coat: albedo {e}");
    }

    /// A coat with its own normal (tilted 25° and 45° from the base's, as a
    /// coat normal map or the vertex normal under a normal-mapped base
    /// makes it): the sampler against the mixture pdf (chi-square;
    /// failures as the pdf lacks: directions below either normal fail),
    /// energy ≤ 1, from normal incidence to grazing on either side.
    #[test]
    fn a_coat_with_its_own_normal_samples_its_pdf() {
        let runs: Vec<_> = [25.0f64, 45.0]
            .iter()
            .flat_map(|&tilt| {
                let cr = 0.1 + tilt / 150.0;
                let b = Bsdf { coat_n: Some(wo_at(tilt)), ..coated(0.6, 0.0, 0.5, 1.0, cr as f32) };
                [-60.0f64, 0.0, 40.0, 80.0].map(|deg| (format!("tilt {tilt}° at {deg}°"), b, wo_at(deg), 230 + (tilt as u32) + (deg + 90.0) as u32))
            })
            .collect();
        samples_its_pdf_and_keeps_the_energy(&runs);
    }
}

//! KHR_materials_specular's dielectric Fresnel on the metal-rough BRDF
//! (`mis::bsdf`), as the extension layers it: a coloured f0 (per channel
//! min(((ior − 1)/(ior + 1))² × specularColour, 1), `Material::specular_f0`
//! with its texture), F = f0 + (1 − f0)(1 − |v·h|)⁵, the specular lobe s F V D
//! over the diffuse base (1 − s max F) ρ/π (s: specularFactor × its
//! texture's A). With glTF's default f0 = 0.04 (grey) it is the core BRDF.
//! f64 twin of shaders/specular_color.wgsl; kernels of scenes without such a
//! material compose shaders/specular_color_none.wgsl (f0 = 0.04).

use super::bsdf::Bsdf;
use glam::DVec3;

impl Bsdf {
    /// The dielectric's Fresnel F for fw = (1 − |v·h|)⁵, per channel.
    pub(super) fn dielectric_fresnel(&self, fw: f64) -> DVec3 {
        match self.f0 {
            Some(f0) => f0 + (DVec3::ONE - f0) * fw,
            None => DVec3::splat(0.04 + 0.96 * fw),
        }
    }

    /// The dielectric BRDF (1 − s max F) ρ/π + s F V D for the diffuse
    /// ρ/π, fw = (1 − |v·h|)⁵ and vd = V D (glTF's grey F in scalars).
    pub(super) fn dielectric(&self, diffuse: DVec3, fw: f64, vd: f64) -> DVec3 {
        let f = self.dielectric_fresnel(fw);
        match self.f0 {
            Some(_) => diffuse * (1.0 - self.specular * f.max_element()) + self.specular * f * vd,
            None => diffuse * (1.0 - self.specular * f.x) + DVec3::splat(self.specular * f.x * vd),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::mis::bsdf::checks::{samples_its_pdf_and_keeps_the_energy, wo_at};
    use crate::mis::bsdf::Bsdf;
    use crate::scene::material::SurfaceParams;
    use glam::{DVec3, Vec3};

    fn coloured(base: f32, metallic: f32, roughness: f32, specular: f32, f0: Vec3) -> Bsdf {
        Bsdf::new(&SurfaceParams {
            base_color: Vec3::splat(base),
            metallic,
            roughness,
            specular,
            specular_f0: Some(f0),
            transmission: 0.0,
            clearcoat: 0.0,
            clearcoat_roughness: 0.0,
        })
    }

    /// The sampler against the pdf (chi-square over the sphere; failures as
    /// many as the pdf lacks above the horizon) and energy ≤ 1 per channel,
    /// for coloured and extreme f0 (1: a white mirror's Fresnel), from
    /// normal to grazing incidence.
    #[test]
    fn coloured_fresnel_samples_its_pdf_and_conserves_energy() {
        let cases = [
            (0.8, 0.0, 0.4, 1.0, Vec3::new(0.9, 0.5, 0.02)),
            (0.0, 0.0, 0.1, 1.0, Vec3::ONE),
            (0.5, 0.3, 0.7, 0.6, Vec3::new(0.0, 0.2, 1.0)),
            // Not a white base: glTF's layering (the base weighed by 1 − s max F
            // of each half vector) then exceeds 1 at grazing (1.09 at 85°).
            (0.7, 0.0, 0.25, 0.3, Vec3::splat(0.16)),
        ];
        let runs: Vec<_> = (0..cases.len())
            .flat_map(|c| {
                let (base, m, r, sp, f0) = cases[c];
                [0.0f64, 50.0, 85.0].map(|deg| (format!("case {c} at {deg}°"), coloured(base, m, r, sp, f0), wo_at(deg), 190 + c as u32))
            })
            .collect();
        samples_its_pdf_and_keeps_the_energy(&runs);
    }

    /// f0 = 0.04 grey is the core glTF BRDF's dielectric (1 − s F) ρ/π + s F V D.
    #[test]
    fn the_default_f0_is_the_core_brdf() {
        let b = coloured(0.6, 0.0, 0.5, 0.8, Vec3::splat(0.04));
        let core = Bsdf { f0: None, ..b };
        for fw in [0.0, 0.01, 0.3, 1.0] {
            let f = 0.04 + 0.96 * fw;
            let want = DVec3::splat(0.6 / std::f64::consts::PI) * (1.0 - 0.8 * f) + DVec3::splat(0.8 * f * 2.5);
            for m in [b, core] {
                let got = m.dielectric(DVec3::splat(0.6 / std::f64::consts::PI), fw, 2.5);
                assert!((got - want).abs().max_element() < 1e-6, "{got} against {want}");
            }
        }
    }
}

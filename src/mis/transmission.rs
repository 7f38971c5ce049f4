//! glTF transmission (KHR_materials_transmission, _ior, _volume; issue 48)
//! as a smooth interface, a delta lobe: the CPU (f64) twin of
//! shaders/transmission.wgsl. Design: docs/gi-design.md, "Glass".
//!
//! The glTF model mixes, for the dielectric part, the diffuse lobe and the
//! specular BTDF by the transmission factor t, under the Fresnel-weighted
//! specular layer, and the metal by metallic m; it is linear in the lobes:
//!
//!   f = m·metal + (1 − m)(1 − t)·opaque dielectric + g·interface,  g = (1 − m) t,
//!
//! where the interface is the Fresnel-weighted reflection and transmission
//! of a smooth dielectric (`mis::dielectric`, exact Fresnel for the ior;
//! glTF's Schlick form has no total internal reflection, which is the
//! difference near the critical angle). A vertex *is* the interface with
//! probability g (`Interface::prob`) and otherwise the metal-rough BRDF
//! with metallic m / (1 − g), each estimate with weight 1 (the probability
//! cancels the mixture's coefficient), so every other vertex is shaded and
//! sampled as before. At an interface vertex no technique is drawn (no
//! light technique can reach a delta lobe): its system gets the camera-miss
//! group, zero for any α, and the path goes on by the interface's own
//! sample, the emission that sample finds added with its weight.
//!
//! A volume (thicknessFactor > 0) refracts, radiance scaled by 1/η′² at
//! each crossing, and attenuates by exp(−σ t) along a path segment that
//! ends on the volume's inside (Beer–Lambert; `Material::sigma`); without
//! a volume the surface is thin-walled: light passes without bending, the
//! reflectance summed over the wall's internal bounces, 2F/(1 + F)
//! (Mitsuba's `thindielectric`). The base colour tints what passes.
//! Rough transmission (roughness > 0) is rendered smooth (the loader
//! warns): the rough interface (`dielectric::RoughDielectric`) is not yet
//! a material.

use super::dielectric::{fresnel, refract};
use crate::scene::material::{Material, SurfaceParams};
use glam::DVec3;

/// The transmitting interface at a shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interface {
    /// The probability that the vertex is the interface, (1 − m) t.
    pub prob: f64,
    /// The index of refraction (inside over outside).
    pub ior: f64,
    /// Thin-walled (no volume): light passes without bending.
    pub thin: bool,
    /// What passes is multiplied by the base colour.
    pub tint: DVec3,
    /// wo is inside the volume (the ray hit the volume's back face).
    pub inside: bool,
}

/// The interface's sample: the direction, its weight f |cos| / p, and
/// whether it passes through the surface (its ray leaves from the other side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceSample {
    pub wi: DVec3,
    pub weight: DVec3,
    pub through: bool,
}

/// The reflectance of a thin wall (both faces, every internal bounce) for
/// light arriving at cos θ: R = F + (1 − F)² F / (1 − F²) = 2F / (1 + F).
pub fn thin_reflectance(cos: f64, ior: f64) -> f64 {
    let f = fresnel(cos.abs(), ior);
    2.0 * f / (1.0 + f)
}

impl Interface {
    /// The interface of material `mat` at a point whose resolved
    /// parameters are `params` (None: it does not transmit there), seen from
    /// the volume's inside or not; `params.metallic` becomes the metallic
    /// of the BRDF the vertex is otherwise, m / (1 − g).
    pub fn of(mat: &Material, params: &mut SurfaceParams, inside: bool) -> Option<Interface> {
        let prob = (1.0 - params.metallic as f64) * params.transmission as f64;
        if !(prob > 0.0) {
            return None;
        }
        if prob < 1.0 {
            params.metallic = (params.metallic as f64 / (1.0 - prob)) as f32;
        }
        Some(Interface { prob, ior: mat.ior as f64, thin: !mat.has_volume(), tint: params.base_color.as_dvec3(), inside: inside && mat.has_volume() })
    }

    /// The relative index η′ from wo's side to the other: ior entering, 1/ior leaving.
    pub fn eta(&self) -> f64 {
        if self.inside {
            1.0 / self.ior
        } else {
            self.ior
        }
    }

    /// The sample from wo about the shading normal n (on wo's side; ng the
    /// geometric normal there) with uniform u: reflected with probability
    /// R (Fresnel, or the thin wall's), else passed through. None where the
    /// direction is on the wrong side of the geometric surface (shading
    /// normals) or wo grazes.
    pub fn sample(&self, n: DVec3, ng: DVec3, wo: DVec3, u: f64) -> Option<InterfaceSample> {
        let c = n.dot(wo);
        if !(c > 0.0) {
            return None;
        }
        let r = if self.thin { thin_reflectance(c, self.ior) } else { fresnel(c, self.eta()) };
        let s = if u < r {
            InterfaceSample { wi: 2.0 * c * n - wo, weight: DVec3::ONE, through: false }
        } else if self.thin {
            InterfaceSample { wi: -wo, weight: self.tint, through: true }
        } else {
            let (wi, etap) = refract(wo, n, self.eta())?;
            InterfaceSample { wi: wi.normalize(), weight: self.tint / (etap * etap), through: true }
        };
        let above = ng.dot(s.wi) > 0.0;
        (above != s.through).then_some(s)
    }
}

/// Beer–Lambert: what a length t inside a volume of coefficient σ lets through.
pub fn attenuation(sigma: DVec3, t: f64) -> DVec3 {
    DVec3::new((-sigma.x * t).exp(), (-sigma.y * t).exp(), (-sigma.z * t).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass(thin: bool, inside: bool) -> Interface {
        Interface { prob: 1.0, ior: 1.5, thin, tint: DVec3::ONE, inside }
    }

    /// The sample's reflect/pass split is the Fresnel reflectance and
    /// refraction obeys Snell's law; a white interface's weights have mean
    /// 1/η′² × T + R (radiance), exactly.
    #[test]
    fn solid_interface_splits_by_fresnel_and_obeys_snell() {
        let n = DVec3::Z;
        for inside in [false, true] {
            let g = glass(false, inside);
            for &cos in &[1.0, 0.8, 0.5, 0.2, 0.05] {
                let wo = DVec3::new((1.0f64 - cos * cos).sqrt(), 0.0, cos);
                let f = fresnel(cos, g.eta());
                let m = 20_000;
                let mut reflected = 0;
                for j in 0..m {
                    let u = (j as f64 + 0.5) / m as f64;
                    let s = g.sample(n, n, wo, u).expect("a sample");
                    if s.through {
                        let sin_t = (1.0 - s.wi.z * s.wi.z).sqrt();
                        assert!((g.eta() * sin_t - (1.0 - cos * cos).sqrt()).abs() < 1e-9, "Snell");
                        assert!(s.wi.z < 0.0 && (s.weight.x - 1.0 / (g.eta() * g.eta())).abs() < 1e-12);
                    } else {
                        reflected += 1;
                        assert!((s.wi - DVec3::new(-wo.x, 0.0, wo.z)).length() < 1e-12);
                    }
                }
                assert!((reflected as f64 / m as f64 - f).abs() < 2.0 / m as f64, "cos {cos} inside {inside}: {reflected} vs F {f}");
            }
        }
        // Past the critical angle from inside: all reflected.
        let wo = DVec3::new(0.9f64, 0.0, (1.0f64 - 0.81).sqrt());
        assert!(!glass(false, true).sample(DVec3::Z, DVec3::Z, wo, 0.999).unwrap().through);
    }

    #[test]
    fn thin_wall_passes_straight_with_its_reflectance() {
        let g = Interface { tint: DVec3::new(0.5, 0.6, 0.7), ..glass(true, false) };
        let wo = DVec3::new(0.6, 0.0, 0.8);
        let r = thin_reflectance(0.8, 1.5);
        let f = fresnel(0.8, 1.5);
        assert!((r - (f + (1.0 - f) * (1.0 - f) * f / (1.0 - f * f))).abs() < 1e-15);
        let s = g.sample(DVec3::Z, DVec3::Z, wo, r + 1e-9).unwrap();
        assert!(s.through && s.wi == -wo && s.weight == g.tint);
        assert!(!g.sample(DVec3::Z, DVec3::Z, wo, r - 1e-9).unwrap().through);
    }

    #[test]
    fn directions_on_the_wrong_side_of_the_surface_fail() {
        // A shading normal tilted so far that the reflection goes below ng.
        let n = DVec3::new(0.8, 0.0, 0.6);
        let wo = DVec3::new(-0.2, 0.0, 0.98).normalize();
        let g = glass(true, false);
        let s = g.sample(n, DVec3::Z, wo, 0.0);
        assert!(s.is_none() || s.unwrap().wi.z > 0.0);
        assert!(g.sample(DVec3::Z, DVec3::Z, DVec3::new(1.0, 0.0, 0.0), 0.0).is_none(), "grazing");
    }

    #[test]
    fn attenuation_is_beer_lambert() {
        let a = attenuation(DVec3::new(0.0, 1.0, 2.0), 0.5);
        assert_eq!(a.x, 1.0);
        assert!((a.y - (-0.5f64).exp()).abs() < 1e-15 && (a.z - (-1.0f64).exp()).abs() < 1e-15);
    }
}

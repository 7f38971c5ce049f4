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
//!
//! A rough interface (roughness r > 0.01, α = r² > `bsdf::ALPHA_MIN`) is
//! no delta lobe: the vertex is then an ordinary vertex whose BSDF is the
//! interface (`RoughInterface`: GGX by Walter et al. 2007 for a volume,
//! `dielectric::RoughDielectric`; the mirrored thin-wall lobe without one,
//! `dielectric::RoughThinDielectric`), every technique drawn, directions
//! on either side of the surface admitted (`Shading::admits`), rays through
//! the surface leaving from its other side.

use super::bsdf::{basis, ALPHA_MIN};
use super::dielectric::{fresnel, refract, RoughDielectric, RoughThinDielectric};
use crate::scene::material::{Material, SurfaceParams};
use glam::{DVec2, DVec3};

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
    /// GGX α of a rough interface; 0: smooth (a delta lobe).
    pub alpha: f64,
}

/// A rough interface as the vertex's BSDF (world space: n the shading
/// normal on wo's side; directions on either side of it): reflection and,
/// tinted by the base colour, transmission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughInterface {
    pub alpha: f64,
    /// The relative index from wo's side to the other (a thin wall's ior).
    pub eta: f64,
    pub thin: bool,
    pub tint: DVec3,
}

impl RoughInterface {
    fn local(n: DVec3, w: DVec3) -> DVec3 {
        let (t, b) = basis(n);
        DVec3::new(w.dot(t), w.dot(b), w.dot(n))
    }

    /// f(wo, wi), radiance (refraction scaled by 1/η′²), transmission tinted.
    pub fn eval(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        let (lo, li) = (Self::local(n, wo), Self::local(n, wi));
        if !(lo.z > 0.0) {
            return DVec3::ZERO;
        }
        let f = if self.thin {
            RoughThinDielectric { alpha: self.alpha, eta: self.eta }.eval(lo, li)
        } else {
            RoughDielectric { alpha: self.alpha, eta: self.eta }.eval(lo, li)
        };
        if li.z < 0.0 {
            self.tint * f
        } else {
            DVec3::splat(f)
        }
    }

    /// The solid-angle pdf of `sample`.
    pub fn pdf(&self, n: DVec3, wo: DVec3, wi: DVec3) -> f64 {
        let (lo, li) = (Self::local(n, wo), Self::local(n, wi));
        if !(lo.z > 0.0) {
            return 0.0;
        }
        if self.thin {
            RoughThinDielectric { alpha: self.alpha, eta: self.eta }.pdf(lo, li)
        } else {
            RoughDielectric { alpha: self.alpha, eta: self.eta }.pdf(lo, li)
        }
    }

    /// A direction by a visible normal: reflected with the microfacet's
    /// Fresnel reflectance, else passed through.
    pub fn sample(&self, n: DVec3, wo: DVec3, u0: f64, u: DVec2) -> Option<DVec3> {
        let (t, b) = basis(n);
        let lo = DVec3::new(wo.dot(t), wo.dot(b), wo.dot(n));
        if !(lo.z > 0.0) {
            return None;
        }
        let l = if self.thin {
            RoughThinDielectric { alpha: self.alpha, eta: self.eta }.sample(lo, u0, u)
        } else {
            RoughDielectric { alpha: self.alpha, eta: self.eta }.sample(lo, u0, u)
        }?;
        Some((t * l.x + b * l.y + n * l.z).normalize())
    }
}

/// The interface's sample: the direction, its weight f |cos| / p, and
/// whether it passes through the surface (its ray leaves from the other side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceSample {
    pub wi: DVec3,
    pub weight: DVec3,
    pub through: bool,
    /// η′² of the refraction (1 reflected or through a thin wall): what
    /// Russian roulette multiplies β by (`reference::paths`).
    pub eta2: f64,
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
        let r = params.roughness.clamp(0.0, 1.0) as f64;
        let alpha = if r * r > ALPHA_MIN { r * r } else { 0.0 };
        let thin = !mat.has_volume();
        Some(Interface { prob, ior: mat.ior as f64, thin, tint: params.base_color.as_dvec3(), inside: inside && !thin, alpha })
    }

    /// The rough interface the vertex is (None: a smooth one).
    pub fn rough(&self) -> Option<RoughInterface> {
        let eta = if self.thin { self.ior } else { self.eta() };
        (self.alpha > 0.0).then_some(RoughInterface { alpha: self.alpha, eta, thin: self.thin, tint: self.tint })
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
            InterfaceSample { wi: 2.0 * c * n - wo, weight: DVec3::ONE, through: false, eta2: 1.0 }
        } else if self.thin {
            InterfaceSample { wi: -wo, weight: self.tint, through: true, eta2: 1.0 }
        } else {
            let (wi, etap) = refract(wo, n, self.eta())?;
            InterfaceSample { wi: wi.normalize(), weight: self.tint / (etap * etap), through: true, eta2: etap * etap }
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
        Interface { prob: 1.0, ior: 1.5, thin, tint: DVec3::ONE, inside, alpha: 0.0 }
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

    /// The rough interface in world space (a tilted shading normal), solid
    /// from either side and thin: its sampler against its pdf (chi-square
    /// over the sphere), transmission tinted and reflection not.
    #[test]
    fn the_rough_interface_samples_its_pdf_in_world_space() {
        use crate::util::rng::rand;
        let n = DVec3::new(0.3, -0.2, 0.93).normalize();
        let wo = DVec3::new(-0.1, 0.3, 0.9).normalize();
        let tint = DVec3::new(0.2, 0.5, 1.0);
        let cases = [(false, 1.5), (false, 1.0 / 1.5), (true, 1.5)];
        for (c, &(thin, eta)) in cases.iter().enumerate() {
            let g = RoughInterface { alpha: 0.3, eta, thin, tint };
            let key = 150 + c as u32;
            let draw = |k| g.sample(n, wo, rand(key, k, 0, 0) as f64, DVec2::new(rand(key, k, 0, 1) as f64, rand(key, k, 0, 2) as f64));
            let r = crate::util::chi2::test(100_000, 16, 32, draw, |wi| g.pdf(n, wo, wi));
            assert!(r.p_value > 1e-3 / 3.0 && r.failures_agree(2e-3), "thin {thin}, η {eta}: {r:?}");
            let up = (n * 0.9 + wo * 0.1).normalize();
            let f = g.eval(n, wo, up);
            assert!(f.x > 0.0 && f.x == f.z, "reflection is untinted: {f}");
            // Through along the smooth interface's direction (the peak of the lobe).
            let down = if thin { -wo } else { refract(wo, n, eta).unwrap().0.normalize() };
            let t = g.eval(n, wo, down);
            assert!(t.z > 0.0 && (t.x / t.z - 0.2).abs() < 1e-12, "thin {thin}, η {eta}: transmission is tinted: {t}");
        }
    }
}

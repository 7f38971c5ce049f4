//! A dielectric interface (issue 48, its CPU f64 twin first; not yet a
//! material): exact unpolarised Fresnel for a relative index of refraction
//! η = η_inside / η_outside, and the rough interface of Walter et al. 2007
//! (GGX, Smith G) sampled by visible normals, reflection or refraction
//! picked with probability F(wo·m). Directions are in the local frame of
//! the surface: the normal is +z, +z the outside; wo and wi on either
//! side. The forms follow pbrt-v4's `DielectricBxDF` (radiance transport:
//! refracted radiance scaled by 1/η'²).
//!
//!   F(cos θ_i, η): r∥ = (η cos θ_i − cos θ_t)/(η cos θ_i + cos θ_t),
//!                  r⊥ = (cos θ_i − η cos θ_t)/(cos θ_i + η cos θ_t),
//!                  F = (r∥² + r⊥²)/2, 1 past the critical angle.
//!   reflection:    f = D(m) G(wo, wi) F / (4 |cos θ_o| |cos θ_i|)
//!   refraction:    f = D(m) G (1 − F) |wi·m| |wo·m| / (|cos θ_o| |cos θ_i| (wi·m + wo·m/η')²) / η'²
//!   pdf:           D_wo(m) F / (4 |wo·m|)  or  D_wo(m) (1 − F) |wi·m| / (wi·m + wo·m/η')²
//!
//! glTF's KHR_materials_transmission uses Schlick's F0 form; this is the
//! exact one, which differs most near the critical angle (Schlick has no
//! total internal reflection).

use super::ggx;
use glam::{DVec2, DVec3};

/// Fresnel reflectance of a dielectric interface for light arriving at
/// cos θ_i (negative: from inside), η = η_inside / η_outside.
pub fn fresnel(cos_i: f64, eta: f64) -> f64 {
    let (mut c, mut eta) = (cos_i.clamp(-1.0, 1.0), eta);
    if c < 0.0 {
        eta = 1.0 / eta;
        c = -c;
    }
    let sin2_t = (1.0 - c * c).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_par = (eta * c - cos_t) / (eta * c + cos_t);
    let r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    0.5 * (r_par * r_par + r_perp * r_perp)
}

/// The direction refracted from `wi` about `n` (on wi's side or not), with
/// the relative index η' it crossed; None under total internal reflection.
pub fn refract(wi: DVec3, n: DVec3, eta: f64) -> Option<(DVec3, f64)> {
    let (mut n, mut eta, mut c) = (n, eta, n.dot(wi));
    if c < 0.0 {
        eta = 1.0 / eta;
        c = -c;
        n = -n;
    }
    let sin2_t = (1.0 - c * c).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    Some((-wi / eta + (c / eta - cos_t) * n, eta))
}

/// A smooth dielectric interface (roughness 0): a delta lobe. Only BSDF
/// sampling can draw it; at such a vertex no light technique is drawn and
/// the vertex adds nothing to the optimal systems (their A and b would get
/// only zeros); the path goes on by this sample alone, the emission it
/// finds counted with weight 1.
#[derive(Clone, Copy, Debug)]
pub struct SmoothDielectric {
    pub eta: f64,
}

impl SmoothDielectric {
    /// The direction from wo and the sample's weight f |cos θ_i| / pdf
    /// (radiance: 1 for reflection, 1/η'² for refraction), reflected with
    /// probability F(cos θ_o), else refracted.
    pub fn sample(&self, wo: DVec3, u0: f64) -> Option<(DVec3, f64)> {
        if wo.z == 0.0 {
            return None;
        }
        let f = fresnel(wo.z, self.eta);
        if u0 < f {
            return Some((DVec3::new(-wo.x, -wo.y, wo.z), 1.0));
        }
        let (wi, etap) = refract(wo, DVec3::Z, self.eta)?;
        Some((wi.normalize(), 1.0 / (etap * etap)))
    }
}

/// A rough dielectric interface: GGX of roughness α (isotropic), index η.
#[derive(Clone, Copy, Debug)]
pub struct RoughDielectric {
    pub alpha: f64,
    pub eta: f64,
}

impl RoughDielectric {
    /// GGX D(m) for a microfacet normal m (on the outside): `ggx::ggx_d`.
    pub fn d(&self, m: DVec3) -> f64 {
        if m.z <= 0.0 {
            return 0.0;
        }
        ggx::ggx_d(self.alpha, DVec3::Z, m)
    }
    fn g1(&self, w: DVec3) -> f64 {
        ggx::smith_g1(self.alpha, w.z.abs())
    }
    /// Height-correlated Smith G = 4 |cos θ_o| |cos θ_i| V (`ggx::smith_v`).
    fn g(&self, wo: DVec3, wi: DVec3) -> f64 {
        4.0 * wo.z.abs() * wi.z.abs() * ggx::smith_v(self.alpha, wi.z.abs(), wo.z.abs())
    }
    /// The density of visible normals from w: G1(w) max(0, w·m) D(m) / |cos θ_w|.
    fn d_visible(&self, w: DVec3, m: DVec3) -> f64 {
        self.g1(w) * w.dot(m).abs() * self.d(m) / w.z.abs()
    }
    /// A visible normal from w (`ggx::vndf_normal`), w on either side: from
    /// inside, the normals −w sees (the same microfacets, facing up).
    fn sample_m(&self, w: DVec3, u: DVec2) -> DVec3 {
        let w = if w.z < 0.0 { -w } else { w };
        ggx::vndf_normal(self.alpha, DVec3::Z, w, DVec3::X, DVec3::Y, w.z, u)
    }

    /// The microfacet normal of the pair (wo, wi) and the relative index η'
    /// (1 for reflection); None where no microfacet joins them.
    fn half(&self, wo: DVec3, wi: DVec3) -> Option<(DVec3, f64, bool)> {
        let (co, ci) = (wo.z, wi.z);
        if co == 0.0 || ci == 0.0 {
            return None;
        }
        let reflect = co * ci > 0.0;
        let etap = if reflect {
            1.0
        } else if co > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let m = wi * etap + wo;
        if m.length_squared() == 0.0 {
            return None;
        }
        let m = m.normalize();
        let m = if m.z < 0.0 { -m } else { m };
        // Back-facing microfacets carry nothing.
        if m.dot(wi) * ci < 0.0 || m.dot(wo) * co < 0.0 {
            return None;
        }
        Some((m, etap, reflect))
    }

    /// f(wo, wi) (radiance), either side.
    pub fn eval(&self, wo: DVec3, wi: DVec3) -> f64 {
        let Some((m, etap, reflect)) = self.half(wo, wi) else { return 0.0 };
        let f = fresnel(wo.dot(m), self.eta);
        if reflect {
            self.d(m) * self.g(wo, wi) * f / (4.0 * wo.z.abs() * wi.z.abs())
        } else {
            let denom = (wi.dot(m) + wo.dot(m) / etap).powi(2);
            let t = self.d(m) * self.g(wo, wi) * (1.0 - f) * (wi.dot(m) * wo.dot(m) / (wi.z * wo.z * denom)).abs();
            t / (etap * etap)
        }
    }

    /// The solid-angle pdf of `sample` drawing wi from wo.
    pub fn pdf(&self, wo: DVec3, wi: DVec3) -> f64 {
        let Some((m, etap, reflect)) = self.half(wo, wi) else { return 0.0 };
        let f = fresnel(wo.dot(m), self.eta);
        if reflect {
            self.d_visible(wo, m) * f / (4.0 * wo.dot(m).abs())
        } else {
            let denom = (wi.dot(m) + wo.dot(m) / etap).powi(2);
            self.d_visible(wo, m) * (1.0 - f) * wi.dot(m).abs() / denom
        }
    }

    /// A direction from wo by a visible normal, reflected with probability
    /// F(wo·m), else refracted; None when it leaves on the wrong side (or
    /// the refraction is total internal reflection's).
    pub fn sample(&self, wo: DVec3, u0: f64, u: DVec2) -> Option<DVec3> {
        if wo.z == 0.0 {
            return None;
        }
        let m = self.sample_m(wo, u);
        let f = fresnel(wo.dot(m), self.eta);
        if u0 < f {
            let wi = 2.0 * wo.dot(m) * m - wo;
            (wi.z * wo.z > 0.0).then(|| wi.normalize())
        } else {
            let (wi, _) = refract(wo, m, self.eta)?;
            (wi.z * wo.z < 0.0).then(|| wi.normalize())
        }
    }
}

/// A rough thin wall (glTF's thin-walled transmission with roughness > 0):
/// GGX microfacets of roughness α whose transmission is the reflection
/// mirrored through the surface (the spec's thin-walled BTDF: light
/// passes without bending), reflected with the wall's reflectance
/// R = 2F/(1 + F) for the microfacet's angle (`transmission::thin_reflectance`),
/// passed with 1 − R. Single scattering, as the GGX metal: energy lost
/// where the lobe leaves the hemisphere.
#[derive(Clone, Copy, Debug)]
pub struct RoughThinDielectric {
    pub alpha: f64,
    pub eta: f64,
}

/// w mirrored through the surface plane.
fn mirror(w: DVec3) -> DVec3 {
    DVec3::new(w.x, w.y, -w.z)
}

impl RoughThinDielectric {
    fn reflectance(&self, cos: f64) -> f64 {
        let f = fresnel(cos.abs(), self.eta);
        2.0 * f / (1.0 + f)
    }
    /// The microfacet normal joining wo and wi (wi mirrored when it passes),
    /// facing wo's side, and whether wi is reflected.
    fn half(&self, wo: DVec3, wi: DVec3) -> Option<(DVec3, bool)> {
        if wo.z == 0.0 || wi.z == 0.0 {
            return None;
        }
        let reflect = wo.z * wi.z > 0.0;
        let m = wo + if reflect { wi } else { mirror(wi) };
        if m.length_squared() == 0.0 {
            return None;
        }
        let m = m.normalize();
        let m = if m.z < 0.0 { -m } else { m };
        (m.dot(wo) * wo.z > 0.0).then_some((m, reflect))
    }
    fn lobe(&self) -> RoughDielectric {
        RoughDielectric { alpha: self.alpha, eta: self.eta }
    }

    /// f(wo, wi): D G R / (4 |cos θ_o| |cos θ_i|), 1 − R for wi passed.
    pub fn eval(&self, wo: DVec3, wi: DVec3) -> f64 {
        let Some((m, reflect)) = self.half(wo, wi) else { return 0.0 };
        let l = self.lobe();
        let r = self.reflectance(wo.dot(m));
        l.d(m) * l.g(wo, wi) * if reflect { r } else { 1.0 - r } / (4.0 * wo.z.abs() * wi.z.abs())
    }

    /// The solid-angle pdf of `sample`: D_wo(m) / (4 |wo·m|) × R or 1 − R.
    pub fn pdf(&self, wo: DVec3, wi: DVec3) -> f64 {
        let Some((m, reflect)) = self.half(wo, wi) else { return 0.0 };
        let l = self.lobe();
        let r = self.reflectance(wo.dot(m));
        l.d_visible(wo, m) / (4.0 * wo.dot(m).abs()) * if reflect { r } else { 1.0 - r }
    }

    /// wo reflected about a visible normal, kept with probability R, else
    /// mirrored through the wall; None where the reflection leaves on the
    /// wrong side.
    pub fn sample(&self, wo: DVec3, u0: f64, u: DVec2) -> Option<DVec3> {
        if wo.z == 0.0 {
            return None;
        }
        let m = self.lobe().sample_m(wo, u);
        let wr = 2.0 * wo.dot(m) * m - wo;
        if !(wr.z * wo.z > 0.0) {
            return None;
        }
        let wr = wr.normalize();
        Some(if u0 < self.reflectance(wo.dot(m)) { wr } else { mirror(wr) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::rand;

    #[test]
    fn fresnel_has_its_known_values_and_total_internal_reflection() {
        let eta: f64 = 1.5;
        let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        assert!((fresnel(1.0, eta) - f0).abs() < 1e-12);
        assert!((fresnel(-1.0, eta) - f0).abs() < 1e-12, "the same from inside at normal incidence");
        assert!((fresnel(1e-9, eta) - 1.0).abs() < 1e-6, "grazing reflects all");
        // From inside past the critical angle asin(1/1.5) = 41.8°: total.
        let crit = (1.0 / eta).asin();
        assert_eq!(fresnel(-(crit + 0.01).cos(), eta), 1.0);
        assert!(fresnel(-(crit - 0.01).cos(), eta) < 1.0);
        // Brewster's angle atan(η): no p-polarised reflection, F = r⊥²/2.
        let b = eta.atan();
        let (ci, ct) = (b.cos(), (b.sin() / eta).asin().cos());
        let r_perp = (ci - eta * ct) / (ci + eta * ct);
        assert!((fresnel(ci, eta) - 0.5 * r_perp * r_perp).abs() < 1e-12);
        // Snell: the refracted direction obeys sin θ_t = sin θ_i / η.
        let wi = DVec3::new(0.6, 0.0, 0.8);
        let (wt, etap) = refract(wi, DVec3::Z, eta).unwrap();
        assert!((wt.length() - 1.0).abs() < 1e-12 && wt.z < 0.0 && etap == eta);
        assert!((wt.x.abs() - 0.6 / eta).abs() < 1e-12);
        assert!(refract(DVec3::new(0.9, 0.0, -(1.0f64 - 0.81).sqrt()), DVec3::Z, eta).is_none(), "TIR from inside");
    }

    /// The smooth interface: reflection with probability F, refraction by
    /// Snell otherwise, no energy lost (the radiance scaling undone), total
    /// internal reflection from inside past the critical angle.
    #[test]
    fn the_smooth_interface_splits_by_fresnel_and_keeps_the_energy() {
        let b = SmoothDielectric { eta: 1.5 };
        for (deg, inside) in [(0.0f64, false), (30.0, false), (80.0, false), (20.0, true), (45.0, true)] {
            let t = deg.to_radians();
            let wo = DVec3::new(t.sin(), 0.0, if inside { -t.cos() } else { t.cos() });
            let (m, mut reflected, mut energy) = (100_000, 0.0, 0.0);
            for k in 0..m {
                let (wi, w) = b.sample(wo, rand(21, k, 0, 0) as f64).unwrap();
                let etap2 = if wi.z * wo.z < 0.0 { (if wo.z > 0.0 { b.eta } else { 1.0 / b.eta }).powi(2) } else { 1.0 };
                energy += w * etap2;
                if wi.z * wo.z > 0.0 {
                    reflected += 1.0;
                    assert!((wi - DVec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-12);
                } else {
                    assert!((wi.x.abs() * if inside { 1.0 / b.eta } else { b.eta } - wo.x.abs()).abs() < 1e-9, "Snell at {deg}°");
                }
            }
            let f = fresnel(wo.z, b.eta);
            assert!(
                (reflected / m as f64 - f).abs() < 4.0 * (f * (1.0 - f) / m as f64).sqrt() + 1e-9,
                "{deg}° inside {inside}: {} vs F {f}",
                reflected / m as f64
            );
            assert!((energy / m as f64 - 1.0).abs() < 1e-12);
            if inside && deg > 42.0 {
                assert_eq!(f, 1.0, "total internal reflection");
            }
        }
    }

    /// The sampler against its pdf over the whole sphere (reflection and
    /// refraction, from outside and from inside, grazing included), and
    /// reflection's reciprocity.
    #[test]
    fn sampling_passes_chi_square_from_either_side() {
        let mut cases = Vec::new();
        for alpha in [0.1, 0.3, 0.7] {
            for deg in [0.0f64, 40.0, 70.0, 85.0] {
                for inside in [false, true] {
                    cases.push((alpha, deg, inside));
                }
            }
        }
        std::thread::scope(|s| {
            let jobs: Vec<_> = cases
                .iter()
                .enumerate()
                .map(|(c, &(alpha, deg, inside))| {
                    s.spawn(move || {
                        let b = RoughDielectric { alpha, eta: 1.5 };
                        let t = deg.to_radians();
                        let wo = DVec3::new(t.sin(), 0.0, if inside { -t.cos() } else { t.cos() });
                        let key = 70 + c as u32;
                        let draw = |k| b.sample(wo, rand(key, k, 2, 0) as f64, DVec2::new(rand(key, k, 2, 1) as f64, rand(key, k, 2, 2) as f64));
                        ((alpha, deg, inside), crate::util::chi2::test(100_000, 16, 32, draw, |wi| b.pdf(wo, wi)))
                    })
                })
                .collect();
            let n = jobs.len() as f64;
            for j in jobs {
                let (case, r) = j.join().unwrap();
                assert!(r.p_value > 1e-3 / n, "{case:?}: {r:?}");
                assert!(r.failures_agree(2e-3), "{case:?}: {r:?}");
            }
        });
        let b = RoughDielectric { alpha: 0.4, eta: 1.5 };
        let (a, c) = (DVec3::new(0.3, 0.1, 0.9).normalize(), DVec3::new(-0.5, 0.2, 0.6).normalize());
        assert!((b.eval(a, c) - b.eval(c, a)).abs() < 1e-12 * b.eval(a, c));
    }

    /// A white furnace bound: ∫ f |cos θ_i| over both sides (energy: the
    /// radiance scaling 1/η'² undone) ≤ 1, the estimate G/G1 per sample.
    /// Single scattering loses energy, more when rough and from inside
    /// (measured: 0.9997 and 0.997 at α = 0.05, normal incidence from outside
    /// and inside; 0.53 at α = 0.8 from inside, 0.78 at α = 0.3 from inside
    /// at 60°, past the critical angle).
    #[test]
    fn the_interface_loses_no_more_than_single_scattering_does() {
        for (alpha, low) in [(0.05, 0.99), (0.3, 0.75), (0.8, 0.5)] {
            let b = RoughDielectric { alpha, eta: 1.5 };
            for deg in [0.0f64, 60.0] {
                let t = deg.to_radians();
                for wo in [DVec3::new(t.sin(), 0.0, t.cos()), DVec3::new(t.sin(), 0.0, -t.cos())] {
                    let m = 200_000;
                    let mut e = 0.0;
                    for k in 0..m {
                        if let Some(wi) = b.sample(wo, rand(9, k, 3, 0) as f64, DVec2::new(rand(9, k, 3, 1) as f64, rand(9, k, 3, 2) as f64)) {
                            let etap2 = if wi.z * wo.z < 0.0 { (if wo.z > 0.0 { b.eta } else { 1.0 / b.eta }).powi(2) } else { 1.0 };
                            e += b.eval(wo, wi) * wi.z.abs() / b.pdf(wo, wi) * etap2;
                        }
                    }
                    let e = e / m as f64;
                    assert!(e <= 1.005 && e >= low, "α {alpha}, wo {wo}: albedo {e}");
                }
            }
        }
    }

    /// The rough thin wall: its sampler against its pdf over the sphere
    /// (either side, grazing included), reciprocity of both lobes, and its
    /// energy: all but single scattering's loss, nothing made (the
    /// estimate f |cos| / p per sample is G/G1 ≤ 1).
    #[test]
    fn the_rough_thin_wall_samples_its_pdf_and_keeps_its_energy() {
        let mut cases = Vec::new();
        for alpha in [0.05, 0.3, 0.7] {
            for deg in [0.0f64, 45.0, 85.0] {
                for below in [false, true] {
                    cases.push((alpha, deg, below));
                }
            }
        }
        std::thread::scope(|s| {
            let jobs: Vec<_> = cases
                .iter()
                .enumerate()
                .map(|(c, &(alpha, deg, below))| {
                    s.spawn(move || {
                        let b = RoughThinDielectric { alpha, eta: 1.5 };
                        let t = deg.to_radians();
                        let wo = DVec3::new(t.sin(), 0.0, if below { -t.cos() } else { t.cos() });
                        let key = 120 + c as u32;
                        let draw = |k| b.sample(wo, rand(key, k, 2, 0) as f64, DVec2::new(rand(key, k, 2, 1) as f64, rand(key, k, 2, 2) as f64));
                        let chi = crate::util::chi2::test(100_000, 16, 32, draw, |wi| b.pdf(wo, wi));
                        let m = 50_000;
                        let mut e = 0.0;
                        for k in 0..m {
                            if let Some(wi) = b.sample(wo, rand(key, k, 3, 0) as f64, DVec2::new(rand(key, k, 3, 1) as f64, rand(key, k, 3, 2) as f64)) {
                                let w = b.eval(wo, wi) * wi.z.abs() / b.pdf(wo, wi);
                                assert!(w <= 1.0 + 1e-9, "a sample's weight {w}");
                                e += w;
                            }
                        }
                        ((alpha, deg, below), chi, e / m as f64)
                    })
                })
                .collect();
            let n = jobs.len() as f64;
            for j in jobs {
                let (case, r, e) = j.join().unwrap();
                assert!(r.p_value > 1e-3 / n, "{case:?}: {r:?}");
                assert!(r.failures_agree(2e-3), "{case:?}: {r:?}");
                let low = if case.0 < 0.1 && case.1 < 60.0 { 0.99 } else { 0.5 };
                assert!(e <= 1.0 && e >= low, "{case:?}: albedo {e}");
            }
        });
        let b = RoughThinDielectric { alpha: 0.4, eta: 1.5 };
        let a = DVec3::new(0.3, 0.1, 0.9).normalize();
        for c in [DVec3::new(-0.5, 0.2, 0.6).normalize(), DVec3::new(-0.5, 0.2, -0.6).normalize()] {
            assert!(b.eval(a, c) > 0.0 && (b.eval(a, c) - b.eval(c, a)).abs() < 1e-12 * b.eval(a, c), "reciprocal");
        }
    }
}

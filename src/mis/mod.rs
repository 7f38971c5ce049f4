//! Sampling techniques and their combination (CPU f64 reference).
//!
//! Vocabulary (Kondapaneni et al. 2019): technique i draws n_i samples per
//! camera sample; p_k(x) is technique k's solid-angle density for a direction;
//! f(x) is the integrand (BRDF · Le · cos). Every sample produces a
//! [`SampleRecord`] — also when it contributes nothing, because optimal MIS
//! counts those samples (docs/ARCHITECTURE.md, "The counting rules"): a failed sample of technique i has
//! p_i = 1, the others 0, f = 0; a camera ray that misses gives p_k = 1 for all k.

pub mod allocated;
pub mod allocation;
pub mod bsdf;
mod camera_pass;
pub mod camera_share;
pub mod canonical;
pub mod clearcoat;
pub mod dielectric;
pub mod ggx;
pub mod grid;
pub mod image_choice;
pub mod light;
pub mod light_bvh;
pub mod light_bvh_trained;
mod light_bvh_trained_training;
pub mod light_select;
mod light_select_training;
pub mod optimal;
pub mod optimal_gain;
pub mod selection;
pub mod shading;
pub mod specular_color;
pub mod training;
pub mod transmission;

use anyhow::{bail, Result};
use glam::DVec3;
use std::fmt;

/// Maximum number of techniques in one combination (A is N×N).
pub const MAX_TECHNIQUES: usize = 8;

pub use selection::{Selection, Training, Trains};

/// How a light technique picks the point on the chosen triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PointSampling {
    /// Uniform by area.
    Area = 0,
    /// Uniform in the solid angle the triangle subtends (Arvo 1995), where
    /// that angle lies in [light::MIN_SPHERICAL, light::MAX_SPHERICAL];
    /// by area otherwise.
    SolidAngle = 1,
}

/// A sampling technique. The `u32` tag is shared with WGSL: 0 is BSDF
/// sampling, 1 + selection + 4·point-sampling a light technique.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Technique {
    /// BSDF sampling: cosine for the diffuse lobe, GGX visible normals for the specular lobe.
    Bsdf,
    /// An emitter chosen by the selection, a triangle in it ∝ area × radiance,
    /// a uniform point on that triangle.
    Light(Selection),
    /// As `Light`, with the point sampled in the triangle's solid angle.
    LightSolidAngle(Selection),
    /// A direction toward the environment map, ∝ its luminance × sin θ
    /// (`scene::Environment`).
    Env,
}

/// A technique family: one sampling unit each, with the same three entry
/// points — draw a sample, say where its ray lands, give the pdf of a
/// landing — in WGSL (`{name}_technique_sample`, `_landing`, `_pdf` in
/// shaders/{name}.wgsl, called through switches the prelude generates) and
/// on the CPU (`reference::{name}`). Adding a technique family is a variant
/// here, its WGSL entry points and its CPU unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Family {
    Bsdf,
    Light,
    Env,
}

impl Family {
    pub const ALL: [Family; 3] = [Family::Bsdf, Family::Light, Family::Env];
    /// The family's name: its WGSL file and entry-point prefix, its CPU unit's module.
    pub fn name(self) -> &'static str {
        match self {
            Family::Bsdf => "bsdf",
            Family::Light => "light",
            Family::Env => "env",
        }
    }
    /// The tags of the family's techniques.
    pub fn tags(self) -> impl Iterator<Item = u32> {
        Technique::ALL.into_iter().filter(move |t| t.family() == self).map(Technique::tag)
    }
}

/// `Technique::tag` of the first solid-angle light technique: tags from here
/// on sample points by solid angle (WGSL's `light_spherical`).
pub const SOLID_ANGLE_TAGS: u32 = LIGHT_TAGS + SELECTIONS;
/// `Technique::tag` of the first light technique: a light technique's tag is
/// `LIGHT_TAGS + selection`, plus `SELECTIONS` with solid-angle points.
pub const LIGHT_TAGS: u32 = 1;
/// Emitter selections (`Selection`): the light tags' selection is
/// `(tag − LIGHT_TAGS) mod SELECTIONS`.
pub const SELECTIONS: u32 = Selection::TABLE.len() as u32;
/// `Technique::tag` of `Env`, after the solid-angle light techniques.
pub const ENV_TAG: u32 = SOLID_ANGLE_TAGS + SELECTIONS;

impl Technique {
    pub const LIGHT_POWER: Technique = Technique::Light(Selection::Power);
    /// Every technique, in tag order (`ALL[k].tag() == k`): BSDF, the light
    /// selections (`Selection::TABLE`) with area points, then with
    /// solid-angle points, the environment. Names, help texts and "unknown
    /// technique" errors are made from it.
    pub const ALL: [Technique; 2 + 2 * Selection::ALL.len()] = {
        let n = Selection::ALL.len();
        let mut a = [Technique::Bsdf; 2 + 2 * Selection::ALL.len()];
        let mut i = 0;
        while i < n {
            a[1 + i] = Technique::Light(Selection::ALL[i]);
            a[1 + n + i] = Technique::LightSolidAngle(Selection::ALL[i]);
            i += 1;
        }
        a[1 + 2 * n] = Technique::Env;
        a
    };
    /// The area-sampling techniques (each light one also exists with solid-angle sampling).
    pub const AREA: [Technique; 1 + Selection::ALL.len()] = {
        let mut a = [Technique::Bsdf; 1 + Selection::ALL.len()];
        let mut i = 0;
        while i < Selection::ALL.len() {
            a[1 + i] = Technique::Light(Selection::ALL[i]);
            i += 1;
        }
        a
    };

    pub fn tag(self) -> u32 {
        match self {
            Technique::Bsdf => 0,
            Technique::Light(s) => LIGHT_TAGS + s as u32,
            Technique::LightSolidAngle(s) => SOLID_ANGLE_TAGS + s as u32,
            Technique::Env => ENV_TAG,
        }
    }
    /// The family whose unit draws this technique's samples.
    pub fn family(self) -> Family {
        match self {
            Technique::Bsdf => Family::Bsdf,
            Technique::Light(_) | Technique::LightSolidAngle(_) => Family::Light,
            Technique::Env => Family::Env,
        }
    }
    /// Selection and point sampling of a light technique.
    pub fn light(self) -> Option<(Selection, PointSampling)> {
        match self {
            Technique::Bsdf | Technique::Env => None,
            Technique::Light(s) => Some((s, PointSampling::Area)),
            Technique::LightSolidAngle(s) => Some((s, PointSampling::SolidAngle)),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Technique::Bsdf => "bsdf",
            Technique::Light(s) => s.row().technique,
            Technique::LightSolidAngle(s) => s.row().solid_angle,
            Technique::Env => "env",
        }
    }
    /// The known technique names, for help texts and errors (from `ALL`).
    pub fn known() -> String {
        let names: Vec<&str> = Technique::ALL.iter().map(|t| t.name()).collect();
        format!("known: {}; `light` is light-power, `:area` (the default) names a light technique's area sampling", names.join(", "))
    }
    /// `bsdf`, `env`, `light` (= `light-power`), `light-SEL`, `light-SEL:area`, `light-SEL:solid-angle`.
    pub fn parse(s: &str) -> Result<Technique> {
        if s == "env" {
            return Ok(Technique::Env);
        }
        let (base, point) = match s.split_once(':') {
            Some((b, "area")) => (b, PointSampling::Area),
            Some((b, "solid-angle")) => (b, PointSampling::SolidAngle),
            Some((_, p)) => anyhow::bail!("unknown point sampling '{p}' in '{s}' (known: area, solid-angle)"),
            None => (s, PointSampling::Area),
        };
        let base = if base == "light" { "light-power" } else { base };
        let t = Technique::AREA.into_iter().find(|t| t.name() == base).ok_or_else(|| anyhow::anyhow!("unknown technique '{s}' ({})", Technique::known()))?;
        Ok(match (t, point) {
            (Technique::Light(sel), PointSampling::SolidAngle) => Technique::LightSolidAngle(sel),
            (Technique::Bsdf, PointSampling::SolidAngle) => anyhow::bail!("bsdf has no point sampling ('{s}')"),
            (t, _) => t,
        })
    }
}

impl fmt::Display for Technique {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the samples of several techniques are weighted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// w_i = n_i p_i / Σ_k n_k p_k.
    Balance = 0,
    /// w_i = (n_i p_i)^2 / Σ_k (n_k p_k)^2 (β = 2).
    Power = 1,
}

/// The techniques in use and their sample counts n_i per camera sample.
#[derive(Clone, Debug, PartialEq)]
pub struct TechniqueSet {
    pub techniques: Vec<(Technique, u32)>,
}

impl TechniqueSet {
    pub fn new(techniques: Vec<(Technique, u32)>) -> Result<TechniqueSet> {
        let techniques: Vec<_> = techniques.into_iter().filter(|t| t.1 > 0).collect();
        if techniques.is_empty() {
            bail!("no technique has samples");
        }
        if techniques.len() > MAX_TECHNIQUES {
            bail!("at most {MAX_TECHNIQUES} techniques can be combined");
        }
        let total: u32 = techniques.iter().map(|t| t.1).sum();
        if total > 64 {
            bail!("at most 64 technique samples per camera sample ({total} requested)");
        }
        Ok(TechniqueSet { techniques })
    }
    pub fn len(&self) -> usize {
        self.techniques.len()
    }
    pub fn is_empty(&self) -> bool {
        self.techniques.is_empty()
    }
    pub fn total_samples(&self) -> u32 {
        self.techniques.iter().map(|t| t.1).sum()
    }
    pub fn counts(&self) -> Vec<f64> {
        self.techniques.iter().map(|t| t.1 as f64).collect()
    }
    /// n_i of every technique.
    pub fn sample_counts(&self) -> Vec<u32> {
        self.techniques.iter().map(|t| t.1).collect()
    }
    /// The same techniques drawn `counts` times each (an allocation's
    /// choice; a count may be 0).
    pub fn with_counts(&self, counts: &[u32]) -> TechniqueSet {
        TechniqueSet { techniques: self.techniques.iter().zip(counts).map(|(t, &c)| (t.0, c)).collect() }
    }
    /// A technique selects emitters by the trained (or NoMax) distributions
    /// or by the trained cut of the light BVH.
    pub fn uses_trained_selection(&self) -> bool {
        let t = self.trains();
        t.emitters || t.cut
    }
    /// The selections of its light techniques.
    pub fn selections(&self) -> impl Iterator<Item = Selection> + '_ {
        self.techniques.iter().filter_map(|(t, _)| t.light().map(|(s, _)| s))
    }
    /// The trained distributions the techniques read (their rows' `training`).
    pub fn trains(&self) -> Trains {
        self.selections().fold(Trains::default(), |t, s| t.with(s.row().training))
    }
    /// Whether a technique's selection needs kernel feature `feature` (`SelectionRow::features`).
    pub fn selections_need(&self, feature: &str) -> bool {
        self.selections().any(|s| s.row().features.contains(&feature))
    }
}

/// One technique sample as the estimators see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleRecord {
    /// Index (into the technique set) of the technique that drew it.
    pub technique: usize,
    /// Integrand f(x) = BRDF · Le · cos θ (RGB), in solid angle.
    pub f: DVec3,
    /// p_k(x) for every technique of the set (solid angle); unused tail is 0.
    pub p: [f64; MAX_TECHNIQUES],
}

impl SampleRecord {
    /// A sample of technique `i` that failed (occluded, back-facing, below the
    /// horizon) or landed on no emitter radiating toward the shading point.
    pub fn failed(i: usize) -> SampleRecord {
        let mut p = [0.0; MAX_TECHNIQUES];
        p[i] = 1.0;
        SampleRecord { technique: i, f: DVec3::ZERO, p }
    }
    /// A technique sample of a camera ray that found no surface to shade.
    pub fn camera_miss(i: usize, n: usize) -> SampleRecord {
        let mut p = [0.0; MAX_TECHNIQUES];
        p[..n].fill(1.0);
        SampleRecord { technique: i, f: DVec3::ZERO, p }
    }

    /// S(x) = 1 / Σ_k n_k p_k(x).
    pub fn s(&self, n: &[f64]) -> f64 {
        let d: f64 = n.iter().zip(&self.p).map(|(n, p)| n * p).sum();
        if d > 0.0 && d.is_finite() {
            1.0 / d
        } else {
            0.0
        }
    }

    /// The weighted contribution w_i(x) f(x) / (n_i p_i(x)) of this sample.
    pub fn contribution(&self, n: &[f64], weighting: Weighting) -> DVec3 {
        if self.f == DVec3::ZERO {
            return DVec3::ZERO;
        }
        let c = match weighting {
            // w_i / (n_i p_i) = 1 / Σ n_k p_k
            Weighting::Balance => self.s(n),
            // w_i / (n_i p_i) = n_i p_i / Σ (n_k p_k)^2
            Weighting::Power => {
                let d: f64 = n.iter().zip(&self.p).map(|(n, p)| (n * p) * (n * p)).sum();
                let i = self.technique;
                if d > 0.0 && d.is_finite() {
                    n[i] * self.p[i] / d
                } else {
                    0.0
                }
            }
        };
        self.f * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Technique::ALL` is in tag order, its names are distinct and parse
    /// back, and the tag encoding the WGSL prelude declares recovers each
    /// light technique's selection and point sampling.
    #[test]
    fn the_technique_table_is_the_tag_encoding() {
        for (k, t) in Technique::ALL.iter().enumerate() {
            assert_eq!(t.tag(), k as u32, "{t}");
            assert_eq!(Technique::parse(t.name()).unwrap(), *t);
            assert!(Technique::known().contains(t.name()));
            if let Some((sel, point)) = t.light() {
                assert_eq!((t.tag() - LIGHT_TAGS) % SELECTIONS, sel as u32, "{t}");
                assert_eq!(t.tag() >= SOLID_ANGLE_TAGS, point == PointSampling::SolidAngle, "{t}");
            }
        }
        let mut names: Vec<&str> = Technique::ALL.iter().map(|t| t.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Technique::ALL.len());
        assert_eq!(Technique::Env.tag(), ENV_TAG);
        // Every technique belongs to one family, and every family has techniques.
        let tags: usize = Family::ALL.iter().map(|f| f.tags().count()).sum();
        assert_eq!(tags, Technique::ALL.len());
        assert!(Family::ALL.iter().all(|f| f.tags().count() > 0));
        let e = Technique::parse("light-sideways").unwrap_err().to_string();
        assert!(e.contains("env") && e.contains("light-nomax:solid-angle"), "{e}");
    }
}

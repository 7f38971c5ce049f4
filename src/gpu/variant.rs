//! Kernel specialisation: the features a scene and method need, as WGSL
//! pipeline-overridable constants (`override HAS_GGX`, … in
//! shaders/common.wgsl). Code behind a `false` constant folds away when the
//! pipeline is built; software rasterisers such as lavapipe execute every
//! branch under a mask, so leaving code out is run time saved.

use crate::scene::Scene;
use crate::settings::{Estimator, Settings};
use std::fmt;

/// `Variant::estimator` of a kernel that reads the estimator from its parameters.
pub const ANY_ESTIMATOR: u32 = 99;
/// `Variant::weighting` of a kernel that reads the heuristic from its parameters.
pub const ANY_WEIGHTING: u32 = 99;
/// A tag slot not fixed (WGSL's default of `TECH_TAG_*`).
pub const ANY_TAG: u32 = 99;
const MAX_TAGS: usize = crate::mis::MAX_TECHNIQUES;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    /// Some material has a specular lobe (metallic > 0 or specularFactor > 0).
    pub ggx: bool,
    /// Some material has a texture.
    pub textures: bool,
    /// More than one emitter: selection tables (light_select.wgsl) are needed.
    pub many_emitters: bool,
    /// The optimal-MIS sums (A, b, ΣW) are accumulated.
    pub optimal: bool,
    /// The AOV sums are accumulated.
    pub aov: bool,
    /// The estimator (`Estimator as u32`), or `ANY_ESTIMATOR`.
    pub estimator: u32,
    /// The heuristic of the heuristic estimator (`Weighting as u32`), or
    /// `ANY_WEIGHTING` (also for the optimal estimators, which have none).
    pub weighting: u32,
    /// Techniques fixed at build time (0: any number, read from the parameters).
    pub n_techniques: u32,
    /// With `n_techniques > 0`: the technique tags (`Technique::tag`), so a
    /// pdf evaluation of technique k has only technique k's code and the
    /// solid-angle sampling code is left out when no technique uses it.
    pub tags: [u32; MAX_TAGS],
    /// With `n_techniques > 0`: each technique's samples per camera sample
    /// (n_k; 0: read from the parameters), so a technique with one sample is
    /// one inlined copy of its code, not a loop, and n_k is a constant in the
    /// sums.
    pub counts: [u32; MAX_TAGS],
    /// Scene arrays read from uniform buffers of these sizes (CPU adapters;
    /// set by the renderer from its `SceneBuffers`), else storage buffers.
    pub uniform: Option<super::UniformScene>,
    /// The scene's triangles compiled into `trace` (CPU adapters, small
    /// scenes; set by the renderer from its `SceneBuffers`), else the BVH.
    pub baked: Option<super::baked::BakedKey>,
    /// Every dispatch runs one invocation per pixel (grid z = 1), so the
    /// sums are added by plain read-modify-write (shaders/accum_owned.wgsl)
    /// instead of atomics; set by the renderer, which then keeps one slice.
    pub owned_pixels: bool,
}

impl Variant {
    /// Everything on: valid for every scene and method.
    pub const GENERAL: Variant = Variant { ggx: true, textures: true, many_emitters: true, optimal: true, aov: true, estimator: ANY_ESTIMATOR, weighting: ANY_WEIGHTING, n_techniques: 0, tags: [ANY_TAG; MAX_TAGS], counts: [0; MAX_TAGS], uniform: None, baked: None, owned_pixels: false };

    /// Exactly what `settings` on `scene` needs.
    pub fn for_render(scene: &Scene, settings: &Settings) -> Variant {
        let est = settings.estimator();
        let set = settings.technique_set().ok();
        let (mut tags, mut counts) = ([ANY_TAG; MAX_TAGS], [0; MAX_TAGS]);
        for (k, (t, n)) in set.iter().flat_map(|s| &s.techniques).enumerate().take(MAX_TAGS) {
            tags[k] = t.tag();
            counts[k] = *n;
        }
        Variant {
            ggx: scene.materials.iter().any(|m| m.metallic > 0.0 || m.specular > 0.0),
            textures: scene.materials.iter().any(|m| m.base_color_tex.is_some() || m.metallic_roughness_tex.is_some() || m.emissive_tex.is_some()),
            many_emitters: scene.emitters.len() > 1,
            optimal: est != Estimator::Heuristic,
            aov: settings.aov && est != Estimator::Heuristic,
            estimator: est as u32,
            weighting: if est == Estimator::Heuristic { settings.method.weighting() as u32 } else { ANY_WEIGHTING },
            n_techniques: set.map(|s| s.len() as u32).unwrap_or(0),
            tags,
            counts,
            uniform: None,
            baked: None,
            owned_pixels: false,
        }
    }

    /// The pipeline-overridable constants.
    pub fn constants(&self) -> Vec<(String, f64)> {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        let fixed = self.n_techniques > 0;
        let spherical = !fixed || self.tags[..self.n_techniques as usize].iter().any(|&t| t >= crate::mis::SOLID_ANGLE_TAGS);
        let mut c: Vec<(String, f64)> = vec![
            ("HAS_GGX".into(), b(self.ggx)),
            ("HAS_TEXTURES".into(), b(self.textures)),
            ("HAS_OPTIMAL".into(), b(self.optimal)),
            ("HAS_AOV".into(), b(self.aov)),
            ("HAS_SPHERICAL".into(), b(spherical)),
            ("N_TECHNIQUES".into(), self.n_techniques as f64),
            ("FIXED_ESTIMATOR".into(), self.estimator as f64),
            ("FIXED_WEIGHTING".into(), self.weighting as f64),
        ];
        if fixed {
            c.extend(self.tags.iter().enumerate().map(|(k, &t)| (format!("TECH_TAG_{k}"), t as f64)));
            if self.counts[0] > 0 {
                c.extend(self.counts.iter().enumerate().map(|(k, &n)| (format!("TECH_COUNT_{k}"), n as f64)));
            }
        }
        c
    }

    /// The WGSL modules composed for this variant (shaders/).
    pub fn modules(&self) -> Vec<&'static str> {
        vec![
            if self.ggx { "ggx.wgsl" } else { "ggx_none.wgsl" },
            if self.many_emitters { "light_select.wgsl" } else { "light_select_single.wgsl" },
        ]
    }

    /// Whether this variant can run `other`'s renders (a superset of features;
    /// the scene memory is checked against the buffers by the renderer).
    pub fn covers(&self, other: &Variant) -> bool {
        (self.ggx || !other.ggx)
            && (self.textures || !other.textures)
            && (self.many_emitters || !other.many_emitters)
            && (self.optimal || !other.optimal)
            && (self.aov || !other.aov)
            && (self.n_techniques == 0 || (self.n_techniques == other.n_techniques && self.tags == other.tags && (self.counts[0] == 0 || self.counts == other.counts)))
            && (self.estimator == ANY_ESTIMATOR || self.estimator == other.estimator)
            && (self.weighting == ANY_WEIGHTING || self.weighting == other.weighting)
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let on = |b: bool| if b { "on" } else { "off" };
        write!(
            f,
            "ggx={} textures={} selection-tables={} optimal-sums={} aov-sums={} estimator={} techniques={} samples={} weighting={} scene-memory={} geometry={} sums={}",
            on(self.ggx),
            on(self.textures),
            on(self.many_emitters),
            on(self.optimal),
            on(self.aov),
            match self.estimator {
                0 => "heuristic",
                1 => "optimal",
                2 => "progressive",
                _ => "any",
            },
            if self.n_techniques == 0 { "any".to_string() } else { self.n_techniques.to_string() },
            if self.n_techniques == 0 || self.counts[0] == 0 {
                "any".to_string()
            } else {
                self.counts[..self.n_techniques as usize].iter().map(|n| n.to_string()).collect::<Vec<_>>().join(",")
            },
            match self.weighting {
                0 => "balance",
                1 => "power",
                _ => "any",
            },
            match self.uniform {
                None => "storage".to_string(),
                Some(u) => format!("uniform({} nodes, {} tri vec4, {} materials, {} emitter vec4, {} selection vec4)", u.nodes, u.tris, u.materials, u.emitters, u.selection),
            },
            match self.baked {
                None => "bvh".to_string(),
                Some(b) => format!("kernel({} triangles, {} occluders, {} emitter triangles, {} materials)", b.triangles, b.occluders, b.emitters, b.materials),
            },
            if self.owned_pixels { "owned" } else { "atomic" }
        )
    }
}

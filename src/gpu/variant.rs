//! Kernel specialisation: the features a scene and method need (whole
//! modules swapped for their `_none` twins, or pipeline-overridable
//! constants: `gpu::features`), the technique set, estimator and heuristic.
//! Code behind a `false` constant folds away when the pipeline is built;
//! software rasterisers such as lavapipe execute every branch under a mask,
//! so leaving code out is run time saved.

use super::feature_set::Features;
use super::features::{Feature, FEATURES};
use super::wgsl_prelude::ANY;
use crate::mis::Weighting;
use crate::settings::Estimator;
use std::fmt;

pub const MAX_TAGS: usize = crate::mis::MAX_TECHNIQUES;

/// A technique set fixed when the pipeline is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FixedSet {
    /// Techniques.
    pub n: u32,
    /// The first `n` are the technique tags (`Technique::tag`), so a pdf
    /// evaluation of technique k has only technique k's code and the
    /// solid-angle sampling code is left out when no technique uses it.
    pub tags: [u32; MAX_TAGS],
    /// Each technique's samples per camera sample n_k (the first `n`; `None`:
    /// read from the parameters), so a technique with one sample is one
    /// inlined copy of its code, not a loop, and n_k is a constant in the sums.
    pub counts: Option<[u32; MAX_TAGS]>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    /// The kernel features on (one bit per row of `gpu::features::FEATURES`).
    pub features: Features,
    /// The estimator; `None`: read from the parameters.
    pub estimator: Option<Estimator>,
    /// The heuristic of the heuristic estimator; `None`: read from the
    /// parameters (also for the optimal estimators, which have none).
    pub weighting: Option<Weighting>,
    /// The technique set; `None`: any, read from the parameters.
    pub techniques: Option<FixedSet>,
    /// Scene arrays read from uniform buffers of these sizes (CPU adapters;
    /// set by the kernel plan from the scene's buffers), else storage buffers.
    pub uniform: Option<super::scene_arrays::UniformScene>,
    /// The scene's storage arrays are packed into the few buffers of
    /// `features::PACKS` (devices that bind fewer storage buffers than the
    /// scene has arrays: WebGPU's limits; set by the kernel plan from the
    /// scene's buffers), else one storage buffer each.
    pub packed: bool,
    /// The scene's triangles compiled into `trace` (CPU adapters, small
    /// scenes; set by the kernel plan), else the BVH.
    pub baked: Option<super::baked::BakedKey>,
    /// `trace` is a ray query against the scene's TLAS (`gpu::ray_query`;
    /// set by the kernel plan), else the BVH or the baked geometry.
    pub ray_query: bool,
    /// Every dispatch runs one invocation per pixel (grid z = 1), so the
    /// sums are added by plain read-modify-write (shaders/accum_owned.wgsl)
    /// instead of atomics; set by the kernel plan, and the renderer then keeps one slice.
    pub owned_pixels: bool,
}

impl Variant {
    /// Everything on: valid for every scene and method.
    pub const GENERAL: Variant = Variant {
        features: Features::ALL,
        estimator: None,
        weighting: None,
        techniques: None,
        uniform: None,
        packed: false,
        baked: None,
        ray_query: false,
        owned_pixels: false,
    };

    /// The pipeline-overridable constants (`ANY`: read from the parameters).
    pub fn constants(&self) -> Vec<(String, f64)> {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        let spherical = self.techniques.is_none_or(|f| f.tags[..f.n as usize].iter().any(|&t| t >= crate::mis::SOLID_ANGLE_TAGS));
        let mut c: Vec<(String, f64)> = vec![
            ("HAS_SPHERICAL".into(), b(spherical)),
            ("N_TECHNIQUES".into(), self.techniques.map_or(0, |f| f.n) as f64),
            ("FIXED_ESTIMATOR".into(), self.estimator.map_or(ANY, |e| e as u32) as f64),
            ("FIXED_WEIGHTING".into(), self.weighting.map_or(ANY, |w| w as u32) as f64),
            // The pilot's menu, fixed with the number of techniques (0: read the parameters).
            ("MENU_LEN".into(), self.techniques.map_or(0, |f| crate::mis::allocation::menu_len(f.n as usize)) as f64),
        ];
        // Its entries' counts words (shaders/allocation.wgsl `menu_word`).
        if let Some(f) = self.techniques.filter(|f| crate::mis::allocation::menu_len(f.n as usize) > 0) {
            let menu = crate::mis::allocation::menu(f.n as usize);
            c.extend(menu.iter().enumerate().map(|(e, m)| (format!("MENU_WORD_{e}"), crate::pixel_layout::allocation_word(m) as f64)));
        }
        c.extend(FEATURES.iter().filter_map(|r| r.constant.map(|k| (k.to_string(), b(self.has(r.feature))))));
        if let Some(f) = self.techniques {
            c.extend((0..MAX_TAGS).map(|k| (format!("TECH_TAG_{k}"), if k < f.n as usize { f.tags[k] } else { ANY } as f64)));
            if let Some(counts) = f.counts {
                c.extend((0..MAX_TAGS).map(|k| (format!("TECH_COUNT_{k}"), if k < f.n as usize { counts[k] } else { 0 } as f64)));
            }
        }
        c
    }

    /// Whether feature `f` is on.
    pub fn has(&self, f: Feature) -> bool {
        self.features.has(f)
    }

    /// This variant with feature `f` on or off.
    #[must_use]
    pub fn with(self, f: Feature, on: bool) -> Variant {
        Variant { features: self.features.with(f, on), ..self }
    }

    /// Whether this variant can run `other`'s renders (a superset of features;
    /// the scene memory is checked against the buffers by the renderer).
    pub fn covers(&self, other: &Variant) -> bool {
        let set = match (self.techniques, other.techniques) {
            (None, _) => true,
            (Some(s), Some(o)) => {
                s.n == o.n
                    && s.tags[..s.n as usize] == o.tags[..o.n as usize]
                    && s.counts.is_none_or(|c| o.counts.is_some_and(|oc| c[..s.n as usize] == oc[..o.n as usize]))
            }
            (Some(_), None) => false,
        };
        self.features.contains(other.features)
            && set
            && (self.estimator.is_none() || self.estimator == other.estimator)
            && (self.weighting.is_none() || self.weighting == other.weighting)
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        for r in FEATURES {
            write!(f, "{}={} ", r.name, if self.has(r.feature) { "on" } else { "off" })?;
        }
        write!(
            f,
            "estimator={} techniques={} samples={} weighting={} scene-memory={} tracing={} geometry={} sums={}",
            self.estimator.map_or("any", Estimator::name),
            self.techniques.map_or("any".to_string(), |f| f.n.to_string()),
            match self.techniques {
                Some(FixedSet { n, counts: Some(c), .. }) => c[..n as usize].iter().map(|n| n.to_string()).collect::<Vec<_>>().join(","),
                _ => "any".to_string(),
            },
            match self.weighting {
                Some(Weighting::Balance) => "balance",
                Some(Weighting::Power) => "power",
                None => "any",
            },
            match self.uniform {
                None if self.packed => "packed".to_string(),
                None => "storage".to_string(),
                Some(u) => format!(
                    "uniform({} nodes, {} tri vec4, {} materials, {} emitter vec4, {} selection vec4){}",
                    u.nodes,
                    u.tris,
                    u.materials,
                    u.emitters,
                    u.selection,
                    if self.packed { "+packed" } else { "" }
                ),
            },
            match (self.baked, self.ray_query) {
                (Some(_), _) => "kernel",
                (None, true) => "ray-query",
                (None, false) => "bvh",
            },
            match self.baked {
                None if self.ray_query => "acceleration-structure".to_string(),
                None => "bvh".to_string(),
                Some(b) => format!("kernel({} triangles, {} occluders, {} emitter triangles, {} materials)", b.triangles, b.occluders, b.emitters, b.materials),
            },
            if self.owned_pixels { "owned" } else { "atomic" }
        )
    }
}

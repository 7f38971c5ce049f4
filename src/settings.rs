//! Validated render settings shared by the GPU renderer and the CPU reference.

use crate::mis::{Technique, TechniqueSet, Weighting};
use anyhow::{bail, Context, Result};

/// How the technique samples are combined into a pixel estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// One technique alone.
    Single(Technique),
    /// Balance heuristic over all techniques.
    Balance,
    /// Power heuristic (β = 2) over all techniques.
    Power,
    /// Optimal MIS, direct estimator: α from all samples of the pixel so far.
    Optimal,
    /// Optimal MIS, progressive estimator: samples are weighted with the α
    /// solved before them; α is re-solved every `Settings::update_step` spp.
    OptimalProgressive,
}

/// Which per-pixel estimator a method runs (its row: src/estimator.rs).
pub use crate::estimator::Estimator;

impl Method {
    pub fn parse(s: &str) -> Result<Method> {
        Ok(match s {
            "balance" => Method::Balance,
            "power" => Method::Power,
            "optimal" => Method::Optimal,
            "optimal-progressive" => Method::OptimalProgressive,
            other => Method::Single(Technique::parse(other).map_err(|_| {
                anyhow::anyhow!("unknown method '{other}' (balance, power, optimal, optimal-progressive, or a technique alone; {})", Technique::known())
            })?),
        })
    }
    pub fn name(&self) -> String {
        match self {
            Method::Single(t) => t.name().to_string(),
            Method::Balance => "balance".into(),
            Method::Power => "power".into(),
            Method::Optimal => "optimal".into(),
            Method::OptimalProgressive => "optimal-progressive".into(),
        }
    }
    pub fn estimator(&self) -> Estimator {
        match self {
            Method::Optimal => Estimator::Optimal,
            Method::OptimalProgressive => Estimator::Progressive,
            _ => Estimator::Heuristic,
        }
    }
    pub fn weighting(&self) -> Weighting {
        match self {
            Method::Power => Weighting::Power,
            _ => Weighting::Balance,
        }
    }
}

/// The longest side of an image, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;

#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub width: u32,
    pub height: u32,
    /// Camera samples per pixel.
    pub spp: u32,
    pub seed: u32,
    pub method: Method,
    /// n_i for every technique (`--samples bsdf=1,light=1`).
    pub samples: Vec<(Technique, u32)>,
    /// optimal-progressive: re-solve α every K camera samples per pixel.
    pub update_step: u32,
    /// Accumulate the AOV sums (technique images, weight statistics).
    pub aov: bool,
    /// Path length, Russian roulette and the optimal systems per vertex.
    pub path: PathDepth,
    /// How many samples each technique draws where (`--allocation`).
    pub allocation: Allocation,
}

/// How a render allocates its technique samples (`--allocation`): every
/// camera sample with the set's n_i, or per tile from a pilot (issue 47,
/// docs/allocation-design.md).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Allocation {
    #[default]
    Fixed,
    /// A pilot of `pilot_spp` camera samples with the set's counts, then per
    /// `tile` × `tile` pixels (image coordinates) the counts from
    /// `mis::allocation::menu` of highest predicted efficiency at `costs`;
    /// a choice that predicts less than `min_gain` times the set's counts'
    /// efficiency for the image keeps the set's counts everywhere, and is
    /// the last (`mis::image_choice::choose_or_keep`).
    Adaptive { tile: u32, pilot_spp: u32, costs: AllocationCosts, min_gain: f64 },
}

/// What a camera sample and each technique sample cost in the choice
/// (`--allocation-costs`).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum AllocationCosts {
    /// Timed on the device when the pilot ends (a batch of one camera
    /// sample per pixel with the camera ray alone, then with one sample of
    /// each technique): the choice then depends on the timing.
    Measured,
    /// Every ray costs 1 (the camera's and each technique sample's).
    #[default]
    Rays,
    /// The camera sample's cost, then each technique sample's (N + 1 values).
    Given(Vec<f64>),
}

impl AllocationCosts {
    /// `measured`, `rays` or `C,C_1,…,C_N`.
    pub fn parse(s: &str) -> Result<AllocationCosts> {
        match s {
            "measured" => Ok(AllocationCosts::Measured),
            "rays" => Ok(AllocationCosts::Rays),
            _ => {
                let v: Vec<f64> = s
                    .split(',')
                    .map(|x| x.trim().parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| anyhow::anyhow!("--allocation-costs '{s}': measured, rays or the camera's and each technique's cost (C,C1,...)"))?;
                Ok(AllocationCosts::Given(v))
            }
        }
    }
}

/// The camera samples per pixel after which an adaptive render's tiles
/// choose their counts: after the pilot P, then again at 4P from all the
/// moments so far (each sample weighted by its own mixture). A third choice
/// at 16P moved no tile's counts enough to change the error (Staircase II,
/// 256 spp: clamped MSE within 0.1 %) and kept the moment-summing kernel
/// (+14 % per sample) running 4× longer: docs/performance.md.
pub fn choice_points(pilot_spp: u32) -> Vec<u32> {
    [1u32, 4].iter().filter_map(|k| pilot_spp.checked_mul(*k)).collect()
}

/// The camera samples per pixel at the start of an adaptive render's pilot
/// that draw the pilot's pairs at vertex 1 (`mis::allocation::pilot_counts`:
/// at least 2 of each technique, for the camera's share of the variance,
/// `mis::camera_share`); the rest of the pilot draws the set's counts. A
/// quarter of the pilot, at least 1: the pairs estimate one number per tile
/// (E_x[L²]), and the pilot's length hardly moves the error (P = 2, 4, 8
/// within 1 %: docs/performance.md), while the pairs cost twice the set's
/// light samples per camera sample.
pub fn pair_points(pilot_spp: u32) -> u32 {
    pilot_spp.div_ceil(4).max(1)
}

/// `--pilot-spp` by default.
pub const DEFAULT_PILOT_SPP: u32 = 8;
/// `--allocation-min-gain` by default: the predicted efficiency gain over
/// the set's counts a choice must reach to be taken. On lavapipe the kernel
/// that reads each pixel's counts costs 3–8 % more per sample than the
/// fixed render's (Cornell box, D = 5: the set's counts in both), and the
/// moments to the second choice cost about 4 % of a 256-spp render, so a
/// predicted 1.04 (the Cornell box and the glass box at D = 5) lost 1–13 %
/// at equal time while 1.25 and above won (docs/performance.md, twelfth
/// session).
pub const DEFAULT_ALLOCATION_MIN_GAIN: f64 = 1.1;
/// `--allocation-tile` by default: a workgroup's pixels on GPUs (8 × 8),
/// whole rows of lavapipe's 8-wide groups.
pub const DEFAULT_ALLOCATION_TILE: u32 = 8;
/// The most techniques an adaptive render allocates (its menu grows as 2^N).
pub const MAX_ALLOCATED_TECHNIQUES: usize = 4;
/// The largest n_i of a set an adaptive render takes (3 bits per technique
/// in the per-pixel counts word).
pub const MAX_ALLOCATED_COUNT: u32 = 7;

impl Allocation {
    /// `--allocation fixed|adaptive` with its tile, pilot, costs and least gain.
    pub fn parse(name: &str, tile: u32, pilot_spp: u32, costs: AllocationCosts, min_gain: f64) -> Result<Allocation> {
        match name {
            "fixed" => Ok(Allocation::Fixed),
            "adaptive" => Ok(Allocation::Adaptive { tile, pilot_spp, costs, min_gain }),
            _ => bail!("unknown --allocation '{name}' (known: fixed, adaptive)"),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Allocation::Fixed => "fixed",
            Allocation::Adaptive { .. } => "adaptive",
        }
    }
    pub fn is_adaptive(&self) -> bool {
        matches!(self, Allocation::Adaptive { .. })
    }
    /// How a render allocated, as its accumulator file records it
    /// (`accum::AccumHeader::allocations`): `fixed`, or `adaptive tile=T
    /// pilot_spp=P costs=C min_gain=G` (C `rays`, `measured` or the given
    /// costs; files written before the least gain have no `min_gain`).
    pub fn label(&self) -> String {
        match self {
            Allocation::Fixed => "fixed".into(),
            Allocation::Adaptive { tile, pilot_spp, costs, min_gain } => {
                let c = match costs {
                    AllocationCosts::Measured => "measured".to_string(),
                    AllocationCosts::Rays => "rays".to_string(),
                    AllocationCosts::Given(v) => v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","),
                };
                format!("adaptive tile={tile} pilot_spp={pilot_spp} costs={c} min_gain={min_gain}")
            }
        }
    }
}

/// The longest path and how the optimal estimators keep its vertices apart
/// (`--max-depth`, `--rr-depth`, `--optimal-vertices`).
///
/// Mitsuba 3's convention: `max_depth` counts segments from the camera, so
/// 1 is the emission the camera sees, 2 direct illumination (the default:
/// one shading vertex, the camera hit) and −1 unbounded. Shading vertices
/// are k = 1 … D − 1. From vertex `rr_depth` on, a path continuing to the
/// next vertex survives with q = min(max(β), 0.95) (β the path throughput
/// after the continuation's BSDF weight) and divides β by q. The optimal
/// estimators keep one system A_k, b_k per vertex k up to `vertices`;
/// vertices beyond share the last.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PathDepth {
    pub max_depth: i32,
    pub rr_depth: u32,
    pub vertices: u32,
}

/// The longest `--max-depth` accepted (a path of more segments is almost
/// always a mistake for −1, which has no bound but Russian roulette).
pub const MAX_DEPTH_LIMIT: i32 = 1024;
/// The last vertex of an unbounded path (`PathDepth::last_vertex`).
pub const UNBOUNDED_VERTICES: u32 = 1 << 16;
/// The most optimal systems per pixel (`--optimal-vertices`).
pub const MAX_OPTIMAL_VERTICES: u32 = 16;
/// `--optimal-vertices` by default: on the staircase at D = 8 a second
/// system lowers the MSE by 1.8 % and more systems by nothing measurable
/// (docs/performance.md, "Paths").
pub const DEFAULT_OPTIMAL_VERTICES: u32 = 2;

impl Default for PathDepth {
    fn default() -> PathDepth {
        PathDepth { max_depth: 2, rr_depth: 5, vertices: DEFAULT_OPTIMAL_VERTICES }
    }
}

impl PathDepth {
    /// Direct light only (D = 2): the kernels without a vertex loop.
    pub fn is_direct(&self) -> bool {
        self.max_depth == 2
    }
    /// The last shading vertex D − 1 (0 for D = 1: no vertex is shaded;
    /// `UNBOUNDED_VERTICES` for −1, a guard for the GPU's loop only: a path
    /// gets there with probability below 0.95^65000).
    pub fn last_vertex(&self) -> u32 {
        if self.max_depth < 0 {
            UNBOUNDED_VERTICES
        } else {
            (self.max_depth - 1) as u32
        }
    }
    /// Optimal systems per pixel: one per vertex up to `vertices`, at least
    /// one (D = 1 keeps the camera samples' empty system).
    pub fn systems(&self) -> u32 {
        self.last_vertex().clamp(1, self.vertices.max(1))
    }
    /// Vertex systems an adaptive render chooses counts for (issue 47):
    /// vertex 1's, and one shared by every deeper vertex when the path has one.
    pub fn allocation_systems(&self) -> u32 {
        if self.last_vertex() >= 2 {
            2
        } else {
            1
        }
    }
    /// The allocation system (0-based) of vertex k (1-based).
    pub fn allocation_system_of(&self, k: u32) -> usize {
        (k.min(self.allocation_systems()) as usize).saturating_sub(1)
    }
    /// The system of vertex k (1-based): k, or the last one shared.
    pub fn system_of(&self, k: u32) -> u32 {
        k.min(self.systems())
    }
    pub fn label(&self) -> String {
        if self.max_depth < 0 {
            "unbounded".into()
        } else {
            self.max_depth.to_string()
        }
    }
    pub fn validate(&self) -> Result<()> {
        if self.max_depth == 0 || self.max_depth < -1 || self.max_depth > MAX_DEPTH_LIMIT {
            bail!("--max-depth {} is out of range (-1 for unbounded, or 1..{MAX_DEPTH_LIMIT})", self.max_depth);
        }
        if self.rr_depth == 0 {
            bail!("--rr-depth must be at least 1");
        }
        if self.vertices == 0 || self.vertices > MAX_OPTIMAL_VERTICES {
            bail!("--optimal-vertices {} is out of range (1..{MAX_OPTIMAL_VERTICES})", self.vertices);
        }
        Ok(())
    }
}

/// Camera samples per pixel of a render without a time budget or `--spp`.
pub const DEFAULT_SPP: u32 = 64;

/// The spp a render asks for: `spp`, else 64 without a time budget and no
/// limit with one; a budget must be in (0, 10^7] seconds (`flag` names it
/// in the error: `--seconds`, `seconds`).
pub fn spp_within_budget(spp: Option<u32>, seconds: Option<f64>, flag: &str) -> Result<u32> {
    if let Some(s) = seconds {
        if !(s > 0.0 && s <= 1e7) {
            bail!("{flag} must be a positive number of seconds (at most 10^7), not {s}");
        }
    }
    Ok(spp.unwrap_or(if seconds.is_some() { u32::MAX } else { DEFAULT_SPP }))
}

impl Settings {
    pub fn new(width: u32, height: u32, spp: u32, method: Method) -> Settings {
        Settings {
            width,
            height,
            spp,
            seed: 0,
            method,
            samples: vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1)],
            update_step: 1,
            aov: false,
            path: PathDepth::default(),
            allocation: Allocation::Fixed,
        }
    }

    /// Some technique the method samples draws from the environment map.
    pub fn samples_environment(&self) -> bool {
        self.technique_set().is_ok_and(|t| t.techniques.iter().any(|t| t.0 == Technique::Env))
    }

    /// Some light technique of the method selects by a selection that needs
    /// kernel feature `feature` (`mis::selection::SelectionRow::features`).
    pub fn selections_need(&self, feature: &str) -> bool {
        self.technique_set().is_ok_and(|t| t.selections_need(feature))
    }

    /// The techniques the method actually samples, with their n_i.
    pub fn technique_set(&self) -> Result<TechniqueSet> {
        match self.method {
            Method::Single(t) => {
                let n = self.samples.iter().find(|s| s.0 == t).map(|s| s.1).unwrap_or(1).max(1);
                TechniqueSet::new(vec![(t, n)])
            }
            _ => TechniqueSet::new(self.samples.clone()),
        }
    }

    /// The estimator the GPU runs: one technique needs no α (its estimate is
    /// the single-technique one), so it runs as a heuristic.
    pub fn estimator(&self) -> Estimator {
        match self.technique_set() {
            Ok(s) if s.len() == 1 => Estimator::Heuristic,
            _ => self.method.estimator(),
        }
    }

    pub fn validate(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 || self.width > MAX_IMAGE_SIDE || self.height > MAX_IMAGE_SIDE {
            bail!("image size {}x{} is out of range (1..{MAX_IMAGE_SIDE})", self.width, self.height);
        }
        if self.spp == 0 {
            bail!("--spp must be at least 1");
        }
        if self.aov && !self.estimator().keeps_systems() {
            bail!("--aov needs --method optimal or optimal-progressive with at least two techniques (the AOVs are α, weights and A's condition)");
        }
        if self.update_step == 0 {
            bail!("--update-step must be at least 1");
        }
        self.path.validate()?;
        let set = self.technique_set()?;
        if let Allocation::Adaptive { tile, pilot_spp, costs, min_gain } = &self.allocation {
            if *tile == 0 || *pilot_spp == 0 {
                bail!("--allocation-tile and --pilot-spp must be at least 1");
            }
            if !(min_gain.is_finite() && *min_gain >= 0.0) {
                bail!("--allocation-min-gain must be a number >= 0, not {min_gain}");
            }
            if self.path.last_vertex() == 0 {
                bail!("--allocation adaptive needs a shaded vertex (--max-depth 1 shades none)");
            }
            if set.len() < 2 || set.len() > MAX_ALLOCATED_TECHNIQUES {
                bail!("--allocation adaptive needs 2 to {MAX_ALLOCATED_TECHNIQUES} techniques, not {}", set.len());
            }
            if set.techniques.iter().any(|t| t.1 > MAX_ALLOCATED_COUNT) {
                bail!("--allocation adaptive takes at most {MAX_ALLOCATED_COUNT} samples per technique");
            }
            if let AllocationCosts::Given(c) = costs {
                if c.len() != set.len() + 1 || !c.iter().all(|&x| x.is_finite() && x > 0.0) {
                    bail!("--allocation-costs needs {} positive costs (the camera sample's, then each technique's), not {c:?}", set.len() + 1);
                }
            }
        }
        Ok(())
    }
}

/// A named technique set (the paper's two applications), from the light
/// selections' rows (`SelectionRow::preset`): the trained selection and the
/// row's beside it (`defensive`: uniform, Application I; `nomax`: NoMax,
/// Application II).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Preset(crate::mis::Selection);

impl Preset {
    pub fn parse(s: &str) -> Result<Preset> {
        let rows = crate::mis::Selection::TABLE.iter().filter(|r| r.preset.is_some());
        match rows.clone().find(|r| r.preset == Some(s)) {
            Some(r) => Ok(Preset(r.selection)),
            None => bail!("unknown preset '{s}' (known: {})", rows.map(|r| r.preset.unwrap_or_default()).collect::<Vec<_>>().join(", ")),
        }
    }
    pub fn techniques(self) -> Vec<Technique> {
        vec![Technique::Light(crate::mis::Selection::Trained), Technique::Light(self.0)]
    }
}

/// Above this many emitters the default set samples lights by the trained
/// cut of the light BVH instead of trained tables over emitters
/// (docs/performance.md, "Many lights"): the tables grow as grid cells ×
/// emitters (≈ 2 KiB per emitter) and their training spends its budget on
/// one shadow ray per emitter, so at 10,000 emitters only 26 camera rays
/// train them; the cut's tables and training do not grow with the emitters.
pub const TRAINED_MAX_EMITTERS: usize = 4096;

/// The default technique set of a scene: BSDF + power-proportional light
/// sampling for one emitter (selection is moot), BSDF + trained + uniform
/// selection for up to `TRAINED_MAX_EMITTERS`, BSDF + the light BVH's
/// trained cut beyond.
pub fn default_techniques(n_emitters: usize) -> Vec<Technique> {
    use crate::mis::Selection::*;
    if n_emitters > TRAINED_MAX_EMITTERS {
        vec![Technique::Bsdf, Technique::Light(BvhTrained)]
    } else if n_emitters > 1 {
        vec![Technique::Bsdf, Technique::Light(Trained), Technique::Light(Uniform)]
    } else {
        vec![Technique::Bsdf, Technique::Light(Power)]
    }
}

/// The default technique set with one sample each.
pub fn default_samples(n_emitters: usize) -> Vec<(Technique, u32)> {
    default_techniques(n_emitters).into_iter().map(|t| (t, 1)).collect()
}

/// The default set under an environment map: BSDF, env, then the scene's
/// light techniques (`default_techniques`).
pub fn default_techniques_with_env(n_emitters: usize) -> Vec<Technique> {
    let mut v = vec![Technique::Bsdf, Technique::Env];
    if n_emitters > 0 {
        v.extend(default_techniques(n_emitters).into_iter().filter(|t| *t != Technique::Bsdf));
    }
    v
}

/// Resolve `--preset`, `--techniques` and `--samples` into n_i per technique:
/// the set is the preset's, else `--techniques`, else the techniques `--samples`
/// names, else the scene's default (`default_techniques`, or
/// `default_techniques_with_env` under an environment); n_i comes from
/// `--samples` (default 1).
pub fn resolve_techniques(
    preset: Option<&str>,
    techniques: Option<&str>,
    samples: Option<&str>,
    n_emitters: usize,
    env: bool,
) -> Result<Vec<(Technique, u32)>> {
    let counts = samples.map(parse_samples).transpose()?;
    let list: Vec<Technique> = match (preset, techniques) {
        (Some(_), Some(_)) => bail!("give --preset or --techniques, not both"),
        (Some(p), None) => Preset::parse(p)?.techniques(),
        (None, Some(t)) => {
            let mut v = Vec::new();
            for name in t.split(',').filter(|x| !x.is_empty()) {
                v.push(Technique::parse(name.trim())?);
            }
            if v.is_empty() {
                bail!("--techniques is empty");
            }
            v
        }
        (None, None) => match &counts {
            Some(c) => c.iter().map(|c| c.0).collect(),
            None if env => default_techniques_with_env(n_emitters),
            None => default_techniques(n_emitters),
        },
    };
    if let Some(c) = &counts {
        if let Some(extra) = c.iter().find(|c| !list.contains(&c.0)) {
            bail!("--samples names {} which is not among the techniques ({})", extra.0, list.iter().map(|t| t.name()).collect::<Vec<_>>().join(","));
        }
    }
    Ok(list.iter().map(|t| (*t, counts.as_ref().and_then(|c| c.iter().find(|c| c.0 == *t)).map(|c| c.1).unwrap_or(1))).collect())
}

/// Parse `bsdf=1,light=2` into per-technique sample counts.
pub fn parse_samples(s: &str) -> Result<Vec<(Technique, u32)>> {
    let mut out: Vec<(Technique, u32)> = Vec::new();
    for part in s.split(',').filter(|p| !p.is_empty()) {
        let (name, n) = part.split_once('=').with_context(|| format!("--samples entry '{part}' is not NAME=COUNT"))?;
        let t = Technique::parse(name.trim())?;
        let n: u32 = n.trim().parse().with_context(|| format!("--samples: '{n}' is not a count"))?;
        if out.iter().any(|o| o.0 == t) {
            bail!("--samples names {t} twice");
        }
        out.push((t, n));
    }
    if out.is_empty() {
        bail!("--samples is empty");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::Selection;

    /// The default set by emitter count: power for one, trained + uniform up
    /// to `TRAINED_MAX_EMITTERS`, the light BVH's trained cut beyond (no tables to outgrow).
    #[test]
    fn the_default_set_follows_the_emitter_count() {
        assert_eq!(default_techniques(1), vec![Technique::Bsdf, Technique::Light(Selection::Power)]);
        assert_eq!(default_techniques(2)[1], Technique::Light(Selection::Trained));
        assert_eq!(default_techniques(TRAINED_MAX_EMITTERS)[1], Technique::Light(Selection::Trained));
        assert_eq!(default_techniques(TRAINED_MAX_EMITTERS + 1), vec![Technique::Bsdf, Technique::Light(Selection::BvhTrained)]);
        assert_eq!(default_techniques_with_env(100_000), vec![Technique::Bsdf, Technique::Env, Technique::Light(Selection::BvhTrained)]);
    }

    /// The presets are the rows' (`SelectionRow::preset`): the paper's two
    /// applications, each the trained selection with the row's beside it.
    #[test]
    fn the_presets_come_from_the_selection_rows() {
        let light = Technique::Light;
        assert_eq!(Preset::parse("defensive").unwrap().techniques(), vec![light(Selection::Trained), light(Selection::Uniform)]);
        assert_eq!(Preset::parse("nomax").unwrap().techniques(), vec![light(Selection::Trained), light(Selection::NoMax)]);
        for r in Selection::TABLE.iter().filter(|r| r.preset.is_some()) {
            assert_eq!(Preset::parse(r.preset.unwrap()).unwrap().techniques()[1], light(r.selection));
        }
        let e = Preset::parse("uniform").unwrap_err().to_string();
        assert!(e.contains("known: defensive, nomax"), "{e}");
    }
}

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

/// Which per-pixel estimator the GPU runs (WGSL `EST_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    Heuristic = 0,
    Optimal = 1,
    Progressive = 2,
}

impl Method {
    pub fn parse(s: &str) -> Result<Method> {
        Ok(match s {
            "balance" => Method::Balance,
            "power" => Method::Power,
            "optimal" => Method::Optimal,
            "optimal-progressive" => Method::OptimalProgressive,
            other => Method::Single(Technique::parse(other).with_context(|| {
                format!("unknown method '{other}' (known: bsdf, light, light-power, balance, power, optimal, optimal-progressive)")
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
}

impl Settings {
    pub fn new(width: u32, height: u32, spp: u32, method: Method) -> Settings {
        Settings { width, height, spp, seed: 0, method, samples: vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1)], update_step: 1, aov: false }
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

    pub fn validate(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            bail!("image size {}x{} is out of range (1..16384)", self.width, self.height);
        }
        if self.spp == 0 {
            bail!("--spp must be at least 1");
        }
        if self.aov && self.method.estimator() == Estimator::Heuristic {
            bail!("--aov needs --method optimal or optimal-progressive (the AOVs are α, weights and A's condition)");
        }
        if self.update_step == 0 {
            bail!("--update-step must be at least 1");
        }
        self.technique_set()?;
        Ok(())
    }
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

//! The accumulator file's header (`AccumHeader`: the settings that
//! produced the sums) and a file's contents in memory (`Accumulators`).

use crate::gpu::layout::sums_stride_aov;
use crate::mis::TechniqueSet;
use crate::settings::{parse_samples, Estimator, Method, Settings};
use anyhow::{anyhow, bail, Context, Result};
use serde_json::json;

pub(super) const MAGIC: &[u8; 8] = b"OMISACC1";

#[derive(Clone, Debug, PartialEq)]
pub struct AccumHeader {
    pub scene_hash: String,
    pub scene_name: String,
    pub width: u32,
    pub height: u32,
    pub method: String,
    /// `bsdf=1,light-power=1`: techniques and allocation.
    pub techniques: String,
    pub aov: bool,
    pub stride: usize,
    /// Camera samples per pixel in the file (sum over merged renders).
    pub spp: u32,
    pub seeds: Vec<u32>,
}

#[derive(Clone, Debug)]
pub struct Accumulators {
    pub header: AccumHeader,
    pub data: Vec<f64>,
}

impl AccumHeader {
    pub fn new(scene: &crate::scene::Scene, s: &Settings, set: &TechniqueSet) -> AccumHeader {
        let techniques = set.techniques.iter().map(|(t, n)| format!("{t}={n}")).collect::<Vec<_>>().join(",");
        AccumHeader {
            scene_hash: format!("{:016x}", scene.content_hash()),
            scene_name: scene.name.clone(),
            width: s.width,
            height: s.height,
            method: s.method.name(),
            techniques,
            aov: s.aov,
            stride: sums_stride_aov(s.estimator(), set.len(), s.aov),
            spp: s.spp,
            seeds: vec![s.seed],
        }
    }
    pub(super) fn to_json(&self) -> String {
        json!({
            "format": "omis accumulators", "version": 2, "scene_hash": self.scene_hash, "scene_name": self.scene_name,
            "width": self.width, "height": self.height, "method": self.method, "techniques": self.techniques,
            "aov": self.aov, "stride": self.stride, "spp": self.spp, "seeds": self.seeds,
        })
        .to_string()
    }
    /// The header and the file's format version (1 or 2).
    pub(super) fn from_json(s: &str) -> Result<(AccumHeader, u64)> {
        let v: serde_json::Value = serde_json::from_str(s).context("header is not JSON")?;
        let str_of = |k: &str| v[k].as_str().map(str::to_string).ok_or_else(|| anyhow!("header lacks '{k}'"));
        let u_of = |k: &str| v[k].as_u64().ok_or_else(|| anyhow!("header lacks '{k}'"));
        let version = match v["version"].as_u64() {
            Some(x @ (1 | 2)) => x,
            _ => bail!("unsupported accumulator version {}", v["version"]),
        };
        let header = AccumHeader {
            scene_hash: str_of("scene_hash")?,
            scene_name: str_of("scene_name")?,
            width: u_of("width")? as u32,
            height: u_of("height")? as u32,
            method: str_of("method")?,
            techniques: str_of("techniques")?,
            aov: v["aov"].as_bool().unwrap_or(false),
            stride: u_of("stride")? as usize,
            spp: u_of("spp")? as u32,
            seeds: v["seeds"].as_array().ok_or_else(|| anyhow!("header lacks 'seeds'"))?.iter().map(|s| s.as_u64().unwrap_or(0) as u32).collect(),
        };
        Ok((header, version))
    }

    pub fn method(&self) -> Result<Method> {
        Method::parse(&self.method)
    }
    pub fn technique_set(&self) -> Result<TechniqueSet> {
        TechniqueSet::new(parse_samples(&self.techniques)?)
    }
    /// The estimator of the sums (one technique: the heuristic's layout).
    pub fn estimator(&self) -> Result<Estimator> {
        Ok(if self.technique_set()?.len() == 1 { Estimator::Heuristic } else { self.method()?.estimator() })
    }
    pub(super) fn values(&self) -> u64 {
        self.width as u64 * self.height as u64 * self.stride as u64
    }

    /// Refuse the progressive estimator's sums (one line).
    pub fn check_merges(&self) -> Result<()> {
        if self.method == "optimal-progressive" {
            bail!("optimal-progressive renders cannot be merged: each sample was weighted with the α of its own render's past, so the sums of several renders are no single estimator's; render with --method optimal (direct estimator) to merge");
        }
        Ok(())
    }

    /// Refuse (one line) to merge `b` into sums with this header: other
    /// scene, method, techniques, size or layout, a seed in both, or the
    /// progressive estimator.
    pub fn check_mergeable(&self, b: &AccumHeader) -> Result<()> {
        let a = self;
        a.check_merges()?;
        for (what, x, y) in [("scene", &a.scene_hash, &b.scene_hash), ("method", &a.method, &b.method), ("techniques/allocation", &a.techniques, &b.techniques)]
        {
            if x != y {
                bail!("cannot merge: {what} differs ({x} vs {y})");
            }
        }
        if (a.width, a.height) != (b.width, b.height) {
            bail!("cannot merge: size differs ({}x{} vs {}x{})", a.width, a.height, b.width, b.height);
        }
        if a.aov != b.aov || a.stride != b.stride {
            bail!("cannot merge: one file has --aov sums and the other not");
        }
        if let Some(s) = b.seeds.iter().find(|s| a.seeds.contains(s)) {
            bail!("cannot merge: seed {s} appears twice (the same samples would count twice)");
        }
        Ok(())
    }

    /// The header of this file's sums merged with `b`'s (after `check_mergeable`).
    pub(super) fn merged_with(&mut self, b: &AccumHeader) {
        self.seeds.extend(b.seeds.iter().copied());
        self.spp += b.spp;
    }
}

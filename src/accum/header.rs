//! The accumulator file's header (`AccumHeader`: the settings that
//! produced the sums) and a file's contents in memory (`Accumulators`).

use crate::mis::TechniqueSet;
use crate::pixel_layout::PixelLayout;
use crate::settings::{parse_samples, Estimator, Method, PathDepth, Settings, MAX_IMAGE_SIDE};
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
    /// `--max-depth`, `--rr-depth`, `--optimal-vertices` (version 3; files
    /// of version 1 and 2 are direct light, D = 2).
    pub path: PathDepth,
    /// Some render of the file allocated adaptively (`"allocation":
    /// "adaptive"`, version 7; 6 without the pilot's cross moments, 5
    /// without its camera moments too, read as zeros): its sums have the
    /// allocation's blocks
    /// (src/pixel_layout.rs), a fixed render's are converted when merged.
    pub allocated: bool,
    /// How each render of `seeds` allocated (`Allocation::label`, in the
    /// same order), written by files that are `allocated`; files without
    /// it read as `fixed` per seed, or `adaptive (unrecorded)` when
    /// allocated.
    pub allocations: Vec<String>,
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
            stride: PixelLayout::new(s.estimator(), set.len(), s.aov, s.path, s.allocation.is_adaptive()).sums_stride(),
            spp: s.spp,
            seeds: vec![s.seed],
            path: s.path,
            allocated: s.allocation.is_adaptive(),
            allocations: vec![s.allocation.label()],
        }
    }
    /// Version 2 for direct light (what omis wrote before paths, so older
    /// readers still read it), 3 with the path settings, 7 with adaptive
    /// allocation's blocks (and the path settings for paths; older readers
    /// refuse it; version 6 lacked the pilot's cross moments, the last
    /// block, version 5 its camera moments too, the block before: both are
    /// read with them zero). Version 4, the first adaptive
    /// layout (direct light, its moments without vertex counts), is refused.
    pub fn to_json(&self) -> String {
        let mut v = json!({
            "format": "omis accumulators", "version": 2, "scene_hash": self.scene_hash, "scene_name": self.scene_name,
            "width": self.width, "height": self.height, "method": self.method, "techniques": self.techniques,
            "aov": self.aov, "stride": self.stride, "spp": self.spp, "seeds": self.seeds,
        });
        if !self.path.is_direct() {
            v["version"] = json!(3);
            v["max_depth"] = json!(self.path.max_depth);
            v["rr_depth"] = json!(self.path.rr_depth);
            v["optimal_vertices"] = json!(self.path.vertices);
        }
        if self.allocated {
            v["version"] = json!(7);
            v["allocation"] = json!("adaptive");
            v["allocations"] = json!(self.allocations);
        }
        v.to_string()
    }
    /// The header and the file's format version (1, 2, 3, 5, 6 or 7).
    pub(super) fn from_json(s: &str) -> Result<(AccumHeader, u64)> {
        let v: serde_json::Value = serde_json::from_str(s).context("header is not JSON")?;
        let str_of = |k: &str| v[k].as_str().map(str::to_string).ok_or_else(|| anyhow!("header lacks '{k}'"));
        // A count: present, a whole number, within 1..=max.
        let u_of = |k: &str, max: u64| match &v[k] {
            serde_json::Value::Null => Err(anyhow!("header lacks '{k}'")),
            x => x.as_u64().filter(|n| (1..=max).contains(n)).ok_or_else(|| anyhow!("header's '{k}' is {x}, not a whole number in 1..={max}")),
        };
        let version = match v["version"].as_u64() {
            Some(4) => bail!("accumulator version 4 (an adaptive render of an older omis): render it again"),
            Some(x @ (1..=7)) => x,
            _ => bail!("unsupported accumulator version {}", v["version"]),
        };
        let mut header = AccumHeader {
            scene_hash: str_of("scene_hash")?,
            scene_name: str_of("scene_name")?,
            width: u_of("width", MAX_IMAGE_SIDE as u64)? as u32,
            height: u_of("height", MAX_IMAGE_SIDE as u64)? as u32,
            method: str_of("method")?,
            techniques: str_of("techniques")?,
            aov: v["aov"].as_bool().unwrap_or(false),
            stride: u_of("stride", 1 << 16)? as usize,
            spp: u_of("spp", u32::MAX as u64)? as u32,
            seeds: v["seeds"].as_array().ok_or_else(|| anyhow!("header lacks 'seeds'"))?.iter().map(|s| s.as_u64().unwrap_or(0) as u32).collect(),
            path: PathDepth::default(),
            allocated: v["allocation"].as_str() == Some("adaptive"),
            allocations: Vec::new(),
        };
        let recorded: Option<Vec<String>> = v["allocations"].as_array().map(|a| a.iter().map(|x| x.as_str().unwrap_or("").to_string()).collect());
        header.allocations = match recorded {
            Some(a) if a.len() == header.seeds.len() && a.iter().all(|x| !x.is_empty()) => a,
            Some(_) => bail!("header's 'allocations' does not list one allocation per seed"),
            None => vec![if header.allocated { "adaptive (unrecorded)" } else { "fixed" }.to_string(); header.seeds.len()],
        };
        if version >= 5 && !header.allocated {
            bail!("accumulator version {version} without an adaptive allocation");
        }
        if version == 3 || (version >= 5 && !v["max_depth"].is_null()) {
            let i_of = |k: &str| v[k].as_i64().and_then(|x| i32::try_from(x).ok()).ok_or_else(|| anyhow!("header lacks '{k}'"));
            header.path = PathDepth { max_depth: i_of("max_depth")?, rr_depth: i_of("rr_depth")? as u32, vertices: i_of("optimal_vertices")? as u32 };
            header.path.validate()?;
        }
        Ok((header, version))
    }

    pub fn method(&self) -> Result<Method> {
        Method::parse(&self.method)
    }
    pub fn technique_set(&self) -> Result<TechniqueSet> {
        TechniqueSet::new(parse_samples(&self.techniques)?)
    }
    /// The layout its sums were written in.
    pub fn layout(&self) -> Result<PixelLayout> {
        Ok(PixelLayout::new(self.estimator()?, self.technique_set()?.len(), self.aov, self.path, self.allocated))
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
        if a.scene_hash != b.scene_hash {
            bail!("cannot merge: the renders are of different scenes ({} vs {}, or the same file changed between them)", a.scene_name, b.scene_name);
        }
        for (what, flag, x, y) in [
            ("method", "--method / method=", &a.method, &b.method),
            ("techniques", "--techniques and --samples / techniques= and samples=", &a.techniques, &b.techniques),
        ] {
            if x != y {
                bail!("cannot merge: the renders used different {what} ({x} vs {y}); render every part with the same {flag}");
            }
        }
        if (a.width, a.height) != (b.width, b.height) {
            bail!(
                "cannot merge: the renders have different sizes ({}x{} vs {}x{}); render every part with the same --width/--height",
                a.width,
                a.height,
                b.width,
                b.height
            );
        }
        if a.path != b.path {
            bail!(
                "cannot merge: path settings differ (--max-depth {} --rr-depth {} --optimal-vertices {} vs {} {} {})",
                a.path.label(),
                a.path.rr_depth,
                a.path.vertices,
                b.path.label(),
                b.path.rr_depth,
                b.path.vertices
            );
        }
        if a.aov != b.aov || (a.allocated == b.allocated && a.stride != b.stride) {
            bail!("cannot merge: one render kept the AOV sums (--aov / aov=True) and the other did not; render every part alike");
        }
        if let Some(s) = b.seeds.iter().find(|s| a.seeds.contains(s)) {
            bail!("cannot merge: seed {s} appears twice (the same samples would count twice)");
        }
        Ok(())
    }

    /// The header of this file's sums merged with `b`'s (after `check_mergeable`).
    /// A fixed render's sums merged with an adaptive one's are converted to
    /// the allocation's layout (`accum::merge::allocated_pixel`).
    pub(super) fn merged_with(&mut self, b: &AccumHeader) {
        self.seeds.extend(b.seeds.iter().copied());
        self.allocations.extend(b.allocations.iter().cloned());
        self.spp += b.spp;
        if b.allocated && !self.allocated {
            self.allocated = true;
            self.stride = b.stride;
        }
    }
}

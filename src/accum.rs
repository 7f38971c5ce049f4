//! Accumulator files: the raw per-pixel sums of a render and the settings
//! that produced them, so renders with different seeds can be merged exactly
//! (`omis render --accumulators`, `omis merge`).
//!
//! Format (little-endian), version 1:
//!   8 bytes  magic `OMISACC1`
//!   u64      header length H, then H bytes of JSON (`AccumHeader`)
//!   u64      value count V = width · height · stride, then V × f64
//!   u64      FNV-1a 64 of the header and value bytes
//! Values are the sums of `gpu::layout` (per pixel `stride` values), stored as
//! f64 so that merged files add without further rounding (the GPU sums are
//! f32; an f64 file costs 2× the size of an f32 one and keeps merges exact).

use crate::gpu::layout::{solved_alpha_index, solved_stride, sums_stride_aov, technique_image_index, weight_stats_index, SOLVED_COND, SUM_COUNT};
use crate::mis::optimal::{OptimalSums, Solution};
use crate::mis::TechniqueSet;
use crate::settings::{parse_samples, Estimator, Method, Settings};
use crate::util::color::LUMINANCE;
use crate::util::hash::Fnv1a;
use crate::util::image::Image;
use anyhow::{anyhow, bail, Context, Result};
use glam::DVec3;
use serde_json::json;
use std::path::Path;

const MAGIC: &[u8; 8] = b"OMISACC1";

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
    fn to_json(&self) -> String {
        json!({
            "format": "omis accumulators", "version": 1, "scene_hash": self.scene_hash, "scene_name": self.scene_name,
            "width": self.width, "height": self.height, "method": self.method, "techniques": self.techniques,
            "aov": self.aov, "stride": self.stride, "spp": self.spp, "seeds": self.seeds,
        })
        .to_string()
    }
    fn from_json(s: &str) -> Result<AccumHeader> {
        let v: serde_json::Value = serde_json::from_str(s).context("header is not JSON")?;
        let str_of = |k: &str| v[k].as_str().map(str::to_string).ok_or_else(|| anyhow!("header lacks '{k}'"));
        let u_of = |k: &str| v[k].as_u64().ok_or_else(|| anyhow!("header lacks '{k}'"));
        if v["version"].as_u64() != Some(1) {
            bail!("unsupported accumulator version {}", v["version"]);
        }
        Ok(AccumHeader {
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
        })
    }

    pub fn method(&self) -> Result<Method> {
        Method::parse(&self.method)
    }
    pub fn technique_set(&self) -> Result<TechniqueSet> {
        TechniqueSet::new(parse_samples(&self.techniques)?)
    }
}

impl Accumulators {
    pub fn write(&self, path: &Path) -> Result<()> {
        let header = self.header.to_json();
        let mut out = Vec::with_capacity(40 + header.len() + self.data.len() * 8);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(header.len() as u64).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&(self.data.len() as u64).to_le_bytes());
        for v in &self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let mut h = Fnv1a::new();
        h.eat(&out[8..]);
        let sum = h.finish();
        out.extend_from_slice(&sum.to_le_bytes());
        std::fs::write(path, out).with_context(|| format!("cannot write {}", path.display()))
    }

    pub fn read(path: &Path) -> Result<Accumulators> {
        let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        Self::parse(&bytes).with_context(|| format!("{} is not a valid omis accumulator file", path.display()))
    }

    fn parse(b: &[u8]) -> Result<Accumulators> {
        let u64_at = |o: usize| -> Result<u64> { b.get(o..o + 8).map(|s| u64::from_le_bytes(s.try_into().unwrap())).ok_or_else(|| anyhow!("truncated")) };
        if b.len() < 8 || &b[..8] != MAGIC {
            bail!("wrong magic");
        }
        let hl = u64_at(8)? as usize;
        let h_end = 16usize.checked_add(hl).filter(|&e| e <= b.len()).ok_or_else(|| anyhow!("truncated header"))?;
        let header = AccumHeader::from_json(std::str::from_utf8(&b[16..h_end]).context("header is not UTF-8")?)?;
        let n = u64_at(h_end)? as usize;
        let d0 = h_end + 8;
        let d_end = n.checked_mul(8).and_then(|l| d0.checked_add(l)).filter(|&e| e + 8 <= b.len()).ok_or_else(|| anyhow!("truncated data"))?;
        if d_end + 8 != b.len() {
            bail!("trailing bytes");
        }
        let mut h = Fnv1a::new();
        h.eat(&b[8..d_end]);
        if h.finish() != u64_at(d_end)? {
            bail!("checksum mismatch (corrupted)");
        }
        if n != header.width as usize * header.height as usize * header.stride {
            bail!("{n} values for {}x{} pixels of stride {}", header.width, header.height, header.stride);
        }
        let data = b[d0..d_end].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        Ok(Accumulators { header, data })
    }

    /// Sum compatible accumulators in f64 (same scene, size, method,
    /// techniques, allocation and layout; distinct seeds).
    pub fn merge(parts: Vec<Accumulators>) -> Result<Accumulators> {
        let mut it = parts.into_iter();
        let mut acc = it.next().ok_or_else(|| anyhow!("nothing to merge"))?;
        if acc.header.method == "optimal-progressive" {
            bail!("optimal-progressive renders cannot be merged: each sample was weighted with the α of its own render's past, so the sums of several renders are no single estimator's; render with --method optimal (direct estimator) to merge");
        }
        for p in it {
            let (a, b) = (&acc.header, &p.header);
            for (what, x, y) in
                [("scene", &a.scene_hash, &b.scene_hash), ("method", &a.method, &b.method), ("techniques/allocation", &a.techniques, &b.techniques)]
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
            acc.header.seeds.extend(b.seeds.iter().copied());
            acc.header.spp += b.spp;
            for (x, y) in acc.data.iter_mut().zip(&p.data) {
                *x += y;
            }
        }
        Ok(acc)
    }

    fn pixel_sums(&self, p: usize, n: usize) -> OptimalSums {
        crate::gpu::layout::optimal_sums(&self.data[p * self.header.stride..], n)
    }

    /// Per pixel: the estimate, and for the optimal estimator its solution (f64 solve).
    pub fn solve(&self) -> Result<(Image, Vec<Option<Solution>>)> {
        let h = &self.header;
        let method = h.method()?;
        let set = h.technique_set()?;
        let n = set.len();
        let px = (h.width * h.height) as usize;
        let mut pixels = Vec::with_capacity(px);
        let mut sols = Vec::with_capacity(px);
        for p in 0..px {
            let s = &self.data[p * h.stride..];
            let m = s[3].max(1.0);
            let le = DVec3::new(s[0], s[1], s[2]) / m;
            let est = if n == 1 { Estimator::Heuristic } else { method.estimator() };
            let (v, sol) = match est {
                Estimator::Optimal => {
                    let o = self.pixel_sums(p, n);
                    let sol = o.solve();
                    (le + o.estimate(&sol.alpha), Some(sol))
                }
                _ => (le, None),
            };
            pixels.push(v.to_array().map(|c| if c.is_finite() { c as f32 } else { 0.0 }));
            sols.push(sol);
        }
        Ok((Image { width: h.width, height: h.height, pixels }, sols))
    }

    /// The `--aov` layers from the sums (same names as `omis render --aov`).
    pub fn aov_layers(&self, sols: &[Option<Solution>]) -> Result<Vec<(String, Vec<f32>)>> {
        let set = self.header.technique_set()?;
        let n = set.len();
        let px = sols.len();
        let mut solved = vec![0.0f64; px * solved_stride(n)];
        for (p, s) in sols.iter().enumerate() {
            let Some(s) = s else { return Ok(Vec::new()) };
            let o = &mut solved[p * solved_stride(n)..];
            o[SOLVED_COND] = if s.cond.is_finite() { s.cond } else { 3.0e38 };
            for j in 0..n {
                for c in 0..3 {
                    o[solved_alpha_index(j) + c] = s.alpha[j][c];
                }
            }
        }
        let sums = if self.header.aov { Some((&self.data[..], self.header.stride)) } else { None };
        Ok(aov_layers(&set, px, &solved, sums))
    }
}

/// AOV layers from per-pixel solved values [F, cond, α] and optionally the
/// AOV sums (README "AOV channels").
pub fn aov_layers(set: &TechniqueSet, px: usize, solved: &[f64], sums: Option<(&[f64], usize)>) -> Vec<(String, Vec<f32>)> {
    let n = set.len();
    let ss = solved_stride(n);
    let fin = |v: f64| if v.is_finite() { v as f32 } else { 0.0 };
    let mut out = Vec::new();
    for (i, (t, _)) in set.techniques.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            out.push((format!("alpha.{}.{ch}", t.name()), (0..px).map(|p| fin(solved[p * ss + solved_alpha_index(i) + c])).collect()));
        }
    }
    out.push(("cond.Y".to_string(), (0..px).map(|p| solved[p * ss + SOLVED_COND] as f32).collect()));
    let Some((sums, st)) = sums else { return out };
    let lum = LUMINANCE;
    let alpha_l = |p: usize, k: usize| (0..3).map(|c| lum[c] * solved[p * ss + solved_alpha_index(k) + c]).sum::<f64>();
    for (i, (t, _)) in set.techniques.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            let v = (0..px).map(|p| fin(sums[p * st + technique_image_index(n, i) + c] / sums[p * st + SUM_COUNT].max(1.0))).collect();
            out.push((format!("technique.{}.{ch}", t.name()), v));
        }
        let v = (0..px)
            .map(|p| {
                let w = &sums[p * st + weight_stats_index(n, i)..];
                if w[0] <= 0.0 {
                    return 0.0;
                }
                // w_i = n_i p_i S + (α_i p_i − n_i p_i S α·p) / f  (luminance α)
                let mut m = w[1] + alpha_l(p, i) * w[2];
                for k in 0..n {
                    m -= alpha_l(p, k) * w[3 + k];
                }
                fin(m / w[0])
            })
            .collect();
        out.push((format!("weight.{}.Y", t.name()), v));
    }
    out
}

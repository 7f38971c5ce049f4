//! Accumulator files: the raw per-pixel sums of a render and the settings
//! that produced them, so renders with different seeds can be merged exactly
//! (`omis render --accumulators`, `omis merge`).
//!
//! Format (little-endian), version 2:
//!   8 bytes  magic `OMISACC1`
//!   u64      header length H, then H bytes of JSON (`AccumHeader`)
//!   u64      value count V = width · height · stride, then V × f64
//!   u64      FNV-1a 64 of the header and value bytes
//! Values are the sums of `gpu::layout` (per pixel `stride` values), stored as
//! f64 so that merged files add without further rounding (the GPU sums are
//! f32; an f64 file costs 2× the size of an f32 one and keeps merges exact).
//! Version 1 also stored Σ f S (3) and Σ W (N) after M, which A and b
//! determine; such files are read and their pixels converted.

use crate::gpu::layout::{solved_alpha_index, solved_stride, sums_stride_aov, technique_image_index, weight_stats_index, SOLVED_COND, SUM_COUNT};
use crate::mis::optimal::Solution;
use crate::mis::TechniqueSet;
use crate::settings::{parse_samples, Estimator, Method, Settings};
use crate::util::color::LUMINANCE;
use crate::util::hash::Fnv1a;
use crate::util::image::Image;
use anyhow::{anyhow, bail, Context, Result};
use glam::DVec3;
use serde_json::json;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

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
            "format": "omis accumulators", "version": 2, "scene_hash": self.scene_hash, "scene_name": self.scene_name,
            "width": self.width, "height": self.height, "method": self.method, "techniques": self.techniques,
            "aov": self.aov, "stride": self.stride, "spp": self.spp, "seeds": self.seeds,
        })
        .to_string()
    }
    /// The header and the file's format version (1 or 2).
    fn from_json(s: &str) -> Result<(AccumHeader, u64)> {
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
    fn values(&self) -> u64 {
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
    fn merged_with(&mut self, b: &AccumHeader) {
        self.seeds.extend(b.seeds.iter().copied());
        self.spp += b.spp;
    }
}

/// The file name an `AccumWriter` writes before its last byte: renamed to
/// the real name by `finish`, removed when the writer is dropped unfinished.
fn partial_path(path: &Path) -> PathBuf {
    let mut p = path.as_os_str().to_owned();
    p.push(".partial");
    PathBuf::from(p)
}

/// An accumulator file written in rectangles of pixels (the tiles of a
/// render, the bands of a merge), so no full-size array of sums is held.
/// Rows written in file order are hashed as they go; otherwise `finish`
/// reads the file back once for its checksum.
pub struct AccumWriter {
    file: BufWriter<File>,
    path: PathBuf,
    partial: PathBuf,
    header: AccumHeader,
    data_start: u64,
    /// The checksum so far and the file offset it reached, while writes
    /// come in file order.
    hash: Option<(Fnv1a, u64)>,
    done: bool,
}

impl AccumWriter {
    /// Create `path` (as `path.partial` until `finish`) for sums with `header`.
    pub fn create(path: &Path, header: &AccumHeader) -> Result<AccumWriter> {
        let partial = partial_path(path);
        let json = header.to_json();
        let mut head = Vec::with_capacity(32 + json.len());
        head.extend_from_slice(MAGIC);
        head.extend_from_slice(&(json.len() as u64).to_le_bytes());
        head.extend_from_slice(json.as_bytes());
        head.extend_from_slice(&header.values().to_le_bytes());
        let data_start = head.len() as u64;
        let file = File::create(&partial).with_context(|| format!("cannot write {}", path.display()))?;
        file.set_len(data_start + header.values() * 8 + 8).with_context(|| format!("cannot write {}", path.display()))?;
        let mut file = BufWriter::with_capacity(1 << 20, file);
        file.write_all(&head).with_context(|| format!("cannot write {}", path.display()))?;
        let mut h = Fnv1a::new();
        h.eat(&head[8..]);
        Ok(AccumWriter { file, path: path.to_path_buf(), partial, header: header.clone(), data_start, hash: Some((h, data_start)), done: false })
    }

    /// Write the pixels of `width`-wide rows from column `x`, row `y` on:
    /// `data` holds whole rows of `width` pixels of `stride` values each.
    pub fn write_rect<T: Copy + Into<f64>>(&mut self, x: u32, y: u32, width: u32, data: &[T]) -> Result<()> {
        let (w, st) = (self.header.width as u64, self.header.stride as u64);
        let row_values = width as usize * st as usize;
        if width == 0 || !data.len().is_multiple_of(row_values) || x as u64 + width as u64 > w {
            bail!("{} values are not rows of {width} pixels inside the {w}-pixel-wide image", data.len());
        }
        let rows = (data.len() / row_values) as u64;
        if y as u64 + rows > self.header.height as u64 {
            bail!("rows {y}..{} are outside the {}-row image", y as u64 + rows, self.header.height);
        }
        let mut bytes = Vec::with_capacity(row_values * 8);
        for (r, row) in data.chunks_exact(row_values).enumerate() {
            let offset = self.data_start + ((y as u64 + r as u64) * w + x as u64) * st * 8;
            bytes.clear();
            for &v in row {
                bytes.extend_from_slice(&v.into().to_le_bytes());
            }
            if let Some((h, at)) = &mut self.hash {
                if *at == offset {
                    h.eat(&bytes);
                    *at += bytes.len() as u64;
                } else {
                    self.hash = None;
                }
            }
            self.file
                .seek(SeekFrom::Start(offset))
                .and_then(|_| self.file.write_all(&bytes))
                .with_context(|| format!("cannot write {}", self.path.display()))?;
        }
        Ok(())
    }

    /// Append the checksum and give the file its name.
    pub fn finish(mut self) -> Result<()> {
        let end = self.data_start + self.header.values() * 8;
        let ctx = || format!("cannot write {}", self.path.display());
        self.file.flush().with_context(ctx)?;
        let sum = match self.hash {
            Some((h, at)) if at == end => h.finish(),
            _ => {
                let mut f = BufReader::with_capacity(1 << 20, File::open(&self.partial).with_context(ctx)?);
                let mut h = Fnv1a::new();
                f.seek(SeekFrom::Start(8)).with_context(ctx)?;
                let mut left = end - 8;
                let mut buf = vec![0u8; 1 << 20];
                while left > 0 {
                    let k = left.min(buf.len() as u64) as usize;
                    f.read_exact(&mut buf[..k]).with_context(ctx)?;
                    h.eat(&buf[..k]);
                    left -= k as u64;
                }
                h.finish()
            }
        };
        self.file.seek(SeekFrom::Start(end)).and_then(|_| self.file.write_all(&sum.to_le_bytes())).and_then(|_| self.file.flush()).with_context(ctx)?;
        std::fs::rename(&self.partial, &self.path).with_context(ctx)?;
        self.done = true;
        Ok(())
    }
}

impl Drop for AccumWriter {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// An accumulator file read in bands of rows (`read_rows`), its checksum
/// checked once every row was read (`finish`). Version 1 pixels come back
/// in the version 2 layout.
pub struct AccumReader {
    file: BufReader<File>,
    path: PathBuf,
    pub header: AccumHeader,
    /// Values per pixel in the file (version 1: 3 + N more than `header.stride`).
    file_stride: usize,
    rows_read: u32,
    hash: Fnv1a,
}

impl AccumReader {
    pub fn open(path: &Path) -> Result<AccumReader> {
        let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        Self::start(file, path).with_context(|| format!("{} is not a valid omis accumulator file", path.display()))
    }

    fn start(file: File, path: &Path) -> Result<AccumReader> {
        let len = file.metadata()?.len();
        let mut f = BufReader::with_capacity(1 << 20, file);
        let mut head = [0u8; 16];
        if len < 8 {
            bail!("wrong magic");
        }
        f.read_exact(&mut head[..8])?;
        if &head[..8] != MAGIC {
            bail!("wrong magic");
        }
        if len < 16 {
            bail!("truncated");
        }
        f.read_exact(&mut head[8..])?;
        let hl = u64::from_le_bytes(head[8..16].try_into().unwrap());
        if hl > (1 << 20) || 16 + hl + 8 > len {
            bail!("truncated header");
        }
        let mut json = vec![0u8; hl as usize];
        f.read_exact(&mut json)?;
        let (mut header, version) = AccumHeader::from_json(std::str::from_utf8(&json).context("header is not UTF-8")?)?;
        let mut count = [0u8; 8];
        f.read_exact(&mut count)?;
        let n = u64::from_le_bytes(count);
        let data_end = n.checked_mul(8).and_then(|b| b.checked_add(16 + hl + 8)).ok_or_else(|| anyhow!("truncated data"))?;
        if data_end + 8 > len {
            bail!("truncated data");
        }
        if data_end + 8 != len {
            bail!("trailing bytes");
        }
        if n != header.values() {
            bail!("{n} values for {}x{} pixels of stride {}", header.width, header.height, header.stride);
        }
        let file_stride = header.stride;
        if version == 1 && header.stride > SUM_COUNT + 1 {
            // Version 1: [RGB, M, Σ f S (3), Σ W (N), A, b, AOV]: 3 + N derived values go.
            let drop = 3 + header.technique_set()?.len();
            header.stride =
                header.stride.checked_sub(drop).filter(|&s| s > SUM_COUNT).ok_or_else(|| anyhow!("stride {} is too small for its techniques", file_stride))?;
        }
        let set = header.technique_set()?;
        let want = sums_stride_aov(header.estimator()?, set.len(), header.aov);
        if header.stride != want {
            bail!("stride {} is not that of {} with {} ({want})", header.stride, header.method, header.techniques);
        }
        let mut hash = Fnv1a::new();
        hash.eat(&head[8..]);
        hash.eat(&json);
        hash.eat(&count);
        Ok(AccumReader { file: f, path: path.to_path_buf(), header, file_stride, rows_read: 0, hash })
    }

    /// Rows not read yet.
    pub fn rows_left(&self) -> u32 {
        self.header.height - self.rows_read
    }

    /// The next `rows` rows' pixels (fewer at the end), `header.stride` values each.
    pub fn read_rows(&mut self, rows: u32) -> Result<Vec<f64>> {
        let rows = rows.min(self.rows_left());
        let px = rows as usize * self.header.width as usize;
        let mut bytes = vec![0u8; px * self.file_stride * 8];
        self.file.read_exact(&mut bytes).with_context(|| format!("cannot read {}", self.path.display()))?;
        self.hash.eat(&bytes);
        self.rows_read += rows;
        let values = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap()));
        if self.file_stride == self.header.stride {
            return Ok(values.collect());
        }
        let (old, drop) = (self.file_stride, self.file_stride - self.header.stride);
        Ok(values.enumerate().filter(|(i, _)| !(SUM_COUNT + 1..SUM_COUNT + 1 + drop).contains(&(i % old))).map(|(_, v)| v).collect())
    }

    /// Check the checksum (every row must have been read).
    pub fn finish(mut self) -> Result<()> {
        let ctx = || format!("{} is not a valid omis accumulator file", self.path.display());
        if self.rows_left() > 0 {
            bail!("{} rows of {} were not read", self.rows_left(), self.path.display());
        }
        let mut sum = [0u8; 8];
        self.file.read_exact(&mut sum).with_context(ctx)?;
        if self.hash.finish() != u64::from_le_bytes(sum) {
            return Err(anyhow!("checksum mismatch (corrupted)")).with_context(ctx);
        }
        Ok(())
    }
}

impl Accumulators {
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut w = AccumWriter::create(path, &self.header)?;
        w.write_rect(0, 0, self.header.width, &self.data)?;
        w.finish()
    }

    pub fn read(path: &Path) -> Result<Accumulators> {
        let mut r = AccumReader::open(path)?;
        let data = r.read_rows(r.header.height)?;
        let header = r.header.clone();
        r.finish()?;
        Ok(Accumulators { header, data })
    }

    /// Sum compatible accumulators in f64 (same scene, size, method,
    /// techniques, allocation and layout; distinct seeds).
    pub fn merge(parts: Vec<Accumulators>) -> Result<Accumulators> {
        let mut it = parts.into_iter();
        let mut acc = it.next().ok_or_else(|| anyhow!("nothing to merge"))?;
        acc.header.check_merges()?;
        for p in it {
            acc.header.check_mergeable(&p.header)?;
            acc.header.merged_with(&p.header);
            for (x, y) in acc.data.iter_mut().zip(&p.data) {
                *x += y;
            }
        }
        Ok(acc)
    }

    /// Per pixel: the estimate, and for the optimal estimator its solution (f64 solve).
    pub fn solve(&self) -> Result<(Image, Vec<Option<Solution>>)> {
        let (pixels, sols) = solve_pixels(&self.header, &self.data)?;
        Ok((Image { width: self.header.width, height: self.header.height, pixels }, sols))
    }

    /// The `--aov` layers from the sums (same names as `omis render --aov`).
    pub fn aov_layers(&self, sols: &[Option<Solution>]) -> Result<Vec<(String, Vec<f32>)>> {
        aov_layers_of(&self.header, &self.data, sols)
    }
}

/// Solved pixels: the estimates and (optimal estimator) the solutions.
pub type SolvedPixels = (Vec<[f32; 3]>, Vec<Option<Solution>>);

/// Per pixel of `data` (whole pixels of `h.stride` values): the estimate,
/// and for the optimal estimator its solution (f64 solve).
pub fn solve_pixels(h: &AccumHeader, data: &[f64]) -> Result<SolvedPixels> {
    let set = h.technique_set()?;
    let est = h.estimator()?;
    let counts = set.counts();
    let px = data.len() / h.stride;
    let mut pixels = Vec::with_capacity(px);
    let mut sols = Vec::with_capacity(px);
    for s in data.chunks_exact(h.stride) {
        let m = s[SUM_COUNT].max(1.0);
        let le = DVec3::new(s[0], s[1], s[2]) / m;
        let (v, sol) = match est {
            Estimator::Optimal => {
                let o = crate::gpu::layout::optimal_sums(s, &counts);
                let sol = o.solve();
                (le + o.estimate(&sol.alpha), Some(sol))
            }
            _ => (le, None),
        };
        pixels.push(v.to_array().map(|c| if c.is_finite() { c as f32 } else { 0.0 }));
        sols.push(sol);
    }
    Ok((pixels, sols))
}

/// The `--aov` layers of the pixels of `data` and their solutions (none
/// when a pixel has no solution: the heuristic estimators).
pub fn aov_layers_of(h: &AccumHeader, data: &[f64], sols: &[Option<Solution>]) -> Result<Vec<(String, Vec<f32>)>> {
    let set = h.technique_set()?;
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
    let sums = if h.aov { Some((data, h.stride)) } else { None };
    Ok(aov_layers(&set, px, &solved, sums))
}

/// A merge of accumulator files: the merged header, image and (when asked) AOV layers.
pub struct Merged {
    pub header: AccumHeader,
    pub image: Image,
    pub layers: Vec<(String, Vec<f32>)>,
}

/// Values of one band of a merge, per file (the memory a merge holds
/// besides the image and its layers).
const MERGE_BAND_VALUES: usize = 1 << 21;

/// `omis merge`: sum the files' sums and solve once per pixel, in bands of
/// rows, so memory holds one band per file besides the image and its
/// layers; `out` gets the merged sums. The checksums are checked before
/// `out` is given its name.
pub fn merge_files(paths: &[PathBuf], aov: bool, out: Option<&Path>) -> Result<Merged> {
    merge_files_in_bands(paths, aov, out, MERGE_BAND_VALUES)
}

/// `merge_files` in bands of at most `band_values` values per file (at least a row).
pub fn merge_files_in_bands(paths: &[PathBuf], aov: bool, out: Option<&Path>, band_values: usize) -> Result<Merged> {
    let mut readers = paths.iter().map(|p| AccumReader::open(p)).collect::<Result<Vec<_>>>()?;
    let mut header = readers.first().ok_or_else(|| anyhow!("nothing to merge"))?.header.clone();
    header.check_merges()?;
    for r in &readers[1..] {
        header.check_mergeable(&r.header)?;
        header.merged_with(&r.header);
    }
    let (w, h) = (header.width as usize, header.height);
    let mut writer = out.map(|p| AccumWriter::create(p, &header)).transpose()?;
    let band = ((band_values / (w * header.stride)) as u32).clamp(1, h);
    let mut pixels = Vec::with_capacity(w * h as usize);
    let mut layers: Vec<(String, Vec<f32>)> = Vec::new();
    for y in (0..h).step_by(band as usize) {
        let mut sum = readers[0].read_rows(band)?;
        for r in &mut readers[1..] {
            for (x, v) in sum.iter_mut().zip(r.read_rows(band)?) {
                *x += v;
            }
        }
        if let Some(wr) = &mut writer {
            wr.write_rect(0, y, header.width, &sum)?;
        }
        let (px, sols) = solve_pixels(&header, &sum)?;
        pixels.extend(px);
        if aov {
            for (k, (name, v)) in aov_layers_of(&header, &sum, &sols)?.into_iter().enumerate() {
                if k == layers.len() {
                    layers.push((name, Vec::with_capacity(w * h as usize)));
                }
                layers[k].1.extend(v);
            }
        }
    }
    for r in readers {
        r.finish()?;
    }
    if let Some(wr) = writer {
        wr.finish()?;
    }
    Ok(Merged { image: Image { width: header.width, height: header.height, pixels }, header, layers })
}

/// AOV layers from per-pixel solved values [F, cond, α] and optionally the
/// AOV sums (README "AOV channels").
pub fn aov_layers<T: Copy + Into<f64>>(set: &TechniqueSet, px: usize, solved: &[T], sums: Option<(&[T], usize)>) -> Vec<(String, Vec<f32>)> {
    let n = set.len();
    let ss = solved_stride(n);
    let fin = |v: f64| if v.is_finite() { v as f32 } else { 0.0 };
    let sv = |i: usize| -> f64 { solved[i].into() };
    let mut out = Vec::new();
    for (i, (t, _)) in set.techniques.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            out.push((format!("alpha.{}.{ch}", t.name()), (0..px).map(|p| fin(sv(p * ss + solved_alpha_index(i) + c))).collect()));
        }
    }
    out.push(("cond.Y".to_string(), (0..px).map(|p| sv(p * ss + SOLVED_COND) as f32).collect()));
    let Some((sums, st)) = sums else { return out };
    let sm = |i: usize| -> f64 { sums[i].into() };
    let lum = LUMINANCE;
    let alpha_l = |p: usize, k: usize| (0..3).map(|c| lum[c] * sv(p * ss + solved_alpha_index(k) + c)).sum::<f64>();
    for (i, (t, _)) in set.techniques.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            let v = (0..px).map(|p| fin(sm(p * st + technique_image_index(n, i) + c) / sm(p * st + SUM_COUNT).max(1.0))).collect();
            out.push((format!("technique.{}.{ch}", t.name()), v));
        }
        let v = (0..px)
            .map(|p| {
                let w = p * st + weight_stats_index(n, i);
                if sm(w) <= 0.0 {
                    return 0.0;
                }
                // w_i = n_i p_i S + (α_i p_i − n_i p_i S α·p) / f  (luminance α)
                let mut m = sm(w + 1) + alpha_l(p, i) * sm(w + 2);
                for k in 0..n {
                    m -= alpha_l(p, k) * sm(w + 3 + k);
                }
                fin(m / sm(w))
            })
            .collect();
        out.push((format!("weight.{}.Y", t.name()), v));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(stride: usize) -> AccumHeader {
        AccumHeader {
            scene_hash: "0123456789abcdef".into(),
            scene_name: "test".into(),
            width: 3,
            height: 2,
            method: "optimal".into(),
            techniques: "bsdf=1,light-power=2".into(),
            aov: false,
            stride,
            spp: 4,
            seeds: vec![7],
        }
    }

    /// A version-1 file (Σ f S and Σ W stored after M) reads as the version-2
    /// sums of the same pixels; written again it is version 2.
    #[test]
    fn version_1_files_read_as_version_2() {
        let n = 2;
        let stride = sums_stride_aov(Estimator::Optimal, n, false);
        let v2: Vec<f64> = (0..6 * stride).map(|i| 0.5 + i as f64).collect();
        let mut v1 = Vec::new();
        for px in v2.chunks_exact(stride) {
            v1.extend_from_slice(&px[..SUM_COUNT + 1]);
            v1.extend((0..3 + n).map(|k| -1.0 - k as f64));
            v1.extend_from_slice(&px[SUM_COUNT + 1..]);
        }
        let json = header(stride + 3 + n).to_json().replace("\"version\":2", "\"version\":1");
        assert!(json.contains("\"version\":1"), "{json}");
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
        bytes.extend_from_slice(json.as_bytes());
        bytes.extend_from_slice(&(v1.len() as u64).to_le_bytes());
        for v in &v1 {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let mut h = Fnv1a::new();
        h.eat(&bytes[8..]);
        bytes.extend_from_slice(&h.finish().to_le_bytes());
        let dir = std::env::temp_dir().join(format!("omis-accum-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p1, p2) = (dir.join("v1.omisacc"), dir.join("v2.omisacc"));
        std::fs::write(&p1, &bytes).unwrap();
        let a = Accumulators::read(&p1).unwrap();
        assert_eq!(a.header.stride, stride);
        assert_eq!(a.data, v2);
        a.write(&p2).unwrap();
        let b = Accumulators::read(&p2).unwrap();
        assert_eq!((b.header, b.data), (a.header, a.data));
        assert!(!partial_path(&p2).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Rectangles written out of file order give the file one whole write
    /// gives (the checksum then comes from reading the file back).
    #[test]
    fn rectangles_in_any_order_write_the_same_file() {
        let stride = sums_stride_aov(Estimator::Optimal, 2, false);
        let h = header(stride);
        let data: Vec<f64> = (0..6 * stride).map(|i| i as f64 * 0.25).collect();
        let dir = std::env::temp_dir().join(format!("omis-rect-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (whole, parts) = (dir.join("whole.omisacc"), dir.join("parts.omisacc"));
        Accumulators { header: h.clone(), data: data.clone() }.write(&whole).unwrap();
        let mut w = AccumWriter::create(&parts, &h).unwrap();
        let px = |x: usize, y: usize| &data[(y * 3 + x) * stride..(y * 3 + x + 1) * stride];
        // The right column (2 rows), then the left 2x2 block.
        w.write_rect(2, 0, 1, &[px(2, 0), px(2, 1)].concat()).unwrap();
        w.write_rect(0, 0, 2, &[px(0, 0), px(1, 0), px(0, 1), px(1, 1)].concat()).unwrap();
        assert!(partial_path(&parts).exists() && !parts.exists());
        assert!(w.write_rect(2, 0, 2, px(0, 0)).is_err(), "outside the image");
        w.finish().unwrap();
        assert_eq!(std::fs::read(&whole).unwrap(), std::fs::read(&parts).unwrap());
        // Dropped unfinished: no file, no partial one.
        let gone = dir.join("gone.omisacc");
        drop(AccumWriter::create(&gone, &h).unwrap());
        assert!(!gone.exists() && !partial_path(&gone).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

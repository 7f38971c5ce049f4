//! Accumulator files on disk: written in rectangles (`AccumWriter`), read in
//! bands (`AccumReader`), both checksummed.

use super::header::{AccumHeader, Accumulators, MAGIC};
use super::solve::{aov_layers_of, solve_pixels};
use crate::mis::optimal::Solution;
use crate::pixel_layout::SUM_COUNT;
use crate::util::atomic_file::AtomicFile;
use crate::util::hash::Fnv1a;
use crate::util::image::Image;
use anyhow::{anyhow, bail, Context, Result};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// An accumulator file written in rectangles of pixels (the tiles of a
/// render, the bands of a merge), so no full-size array of sums is held.
/// Rows written in file order are hashed as they go; otherwise `finish`
/// reads the file back once for its checksum. The file is an `AtomicFile`:
/// it has its name only once `finish` wrote its last byte; dropped
/// unfinished, nothing is left and an older file of that name is untouched.
pub struct AccumWriter {
    file: BufWriter<File>,
    atomic: AtomicFile,
    path: PathBuf,
    header: AccumHeader,
    data_start: u64,
    /// The checksum so far and the file offset it reached, while writes
    /// come in file order.
    hash: Option<(Fnv1a, u64)>,
}

impl AccumWriter {
    /// Create `path` (under a temporary name until `finish`) for sums with `header`.
    pub fn create(path: &Path, header: &AccumHeader) -> Result<AccumWriter> {
        let mut atomic = AtomicFile::create(path)?;
        let json = header.to_json();
        let mut head = Vec::with_capacity(32 + json.len());
        head.extend_from_slice(MAGIC);
        head.extend_from_slice(&(json.len() as u64).to_le_bytes());
        head.extend_from_slice(json.as_bytes());
        head.extend_from_slice(&header.values().to_le_bytes());
        let data_start = head.len() as u64;
        let file = atomic.file().try_clone().with_context(|| format!("cannot write {}", path.display()))?;
        file.set_len(data_start + header.values() * 8 + 8).with_context(|| format!("cannot write {}", path.display()))?;
        let mut file = BufWriter::with_capacity(1 << 20, file);
        file.write_all(&head).with_context(|| format!("cannot write {}", path.display()))?;
        let mut h = Fnv1a::new();
        h.eat(&head[8..]);
        Ok(AccumWriter { file, atomic, path: path.to_path_buf(), header: header.clone(), data_start, hash: Some((h, data_start)) })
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
                let mut f = BufReader::with_capacity(1 << 20, self.atomic.file().try_clone().with_context(ctx)?);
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
        self.atomic.commit()
    }
}

/// An accumulator file read in bands of rows (`read_rows`), its checksum
/// checked once every row was read (`finish`). Version 1 pixels come back
/// in the version 2 layout.
pub struct AccumReader {
    file: BufReader<File>,
    path: PathBuf,
    pub header: AccumHeader,
    /// Values per pixel in the file (version 1: 3 + N more than
    /// `header.stride`; version 5: the pilot's camera and cross moments
    /// fewer, version 6 its cross moments).
    file_stride: usize,
    rows_read: u32,
    hash: Fnv1a,
}

impl AccumReader {
    pub fn open(path: &Path) -> Result<AccumReader> {
        crate::util::io_plan::readable_file(path)?;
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
        let layout = header.layout()?;
        // Version 5: the same pixels without the pilot's camera and cross
        // moments (the last two blocks), version 6 without the cross
        // moments: read as zeros.
        let missing = match version {
            5 => layout.camera_floats() + layout.cross_block_floats(),
            6 => layout.cross_block_floats(),
            _ => 0,
        };
        if missing > 0 && header.stride + missing == layout.sums_stride() {
            header.stride = layout.sums_stride();
        }
        let want = layout.sums_stride();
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
        if self.file_stride < self.header.stride {
            // Versions 5 and 6: each pixel's missing last values are zeros.
            let (old, new) = (self.file_stride, self.header.stride);
            let values: Vec<f64> = values.collect();
            return Ok(values.chunks_exact(old).flat_map(|p| p.iter().copied().chain(std::iter::repeat_n(0.0, new - old))).collect());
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
    /// Zero sums for `header`'s image (filled tile by tile with `put_rect`).
    pub fn zeros(header: AccumHeader) -> Accumulators {
        let n = header.width as usize * header.height as usize * header.stride;
        Accumulators { header, data: vec![0.0; n] }
    }

    /// `AccumWriter::write_rect` in memory: whole rows of `width` pixels from
    /// column `x`, row `y` on (a tile's sums into the image's).
    pub fn put_rect<T: Copy + Into<f64>>(&mut self, x: u32, y: u32, width: u32, data: &[T]) -> Result<()> {
        let (w, st) = (self.header.width as usize, self.header.stride);
        let row_values = width as usize * st;
        if width == 0 || !data.len().is_multiple_of(row_values) || x as usize + width as usize > w {
            bail!("{} values are not rows of {width} pixels inside the {w}-pixel-wide image", data.len());
        }
        let rows = data.len() / row_values;
        if y as usize + rows > self.header.height as usize {
            bail!("rows {y}..{} are outside the {}-row image", y as usize + rows, self.header.height);
        }
        for (r, row) in data.chunks_exact(row_values).enumerate() {
            let at = ((y as usize + r) * w + x as usize) * st;
            for (d, &v) in self.data[at..at + row_values].iter_mut().zip(row) {
                *d = v.into();
            }
        }
        Ok(())
    }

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
            let before = acc.header.clone();
            acc.header.merged_with(&p.header);
            acc.data = super::convert::as_merged(&before, &acc.header, std::mem::take(&mut acc.data))?;
            for (x, y) in acc.data.iter_mut().zip(super::convert::as_merged(&p.header, &acc.header, p.data)?) {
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

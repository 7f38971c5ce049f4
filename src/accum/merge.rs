//! `omis merge`: accumulator files summed and solved in bands of rows.

use super::convert::as_merged;
use super::file::{AccumReader, AccumWriter};
use super::header::AccumHeader;
use super::solve::{aov_layers_of, solve_pixels};
use crate::util::image::Image;
use anyhow::{anyhow, Result};
use std::path::{Path, PathBuf};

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
        let first = readers[0].read_rows(band)?;
        let mut sum = as_merged(&readers[0].header, &header, first)?;
        for r in &mut readers[1..] {
            let rows = r.read_rows(band)?;
            let part = as_merged(&r.header, &header, rows)?;
            for (x, v) in sum.iter_mut().zip(part) {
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

//! `omis merge`: accumulator files of several seeds, solved once.

use crate::accum::Accumulators;
use crate::output::{write_exr_layers, write_png};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// Accumulator files written by `omis render --accumulators`.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the merged sums too (to merge further later).
    #[arg(long, value_name = "MERGED")]
    pub accumulators: Option<PathBuf>,
    /// Add the AOV layers (alpha, cond; technique images and weights when the
    /// inputs were rendered with --aov).
    #[arg(long)]
    pub aov: bool,
}

pub fn run(m: &MergeArgs) -> Result<()> {
    let parts = m.files.iter().map(|f| Accumulators::read(f)).collect::<Result<Vec<_>>>()?;
    let merged = Accumulators::merge(parts)?;
    let (img, sols) = merged.solve()?;
    let layers = if m.aov { merged.aov_layers(&sols)? } else { Vec::new() };
    write_exr_layers(&img, &layers, &m.out)?;
    if let Some(p) = &m.png {
        write_png(&img, p)?;
    }
    if let Some(p) = &m.accumulators {
        merged.write(p)?;
    }
    outln!("merged {} files: spp={} seeds={:?}", m.files.len(), merged.header.spp, merged.header.seeds);
    Ok(())
}

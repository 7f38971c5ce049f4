//! `omis merge`: accumulator files of several seeds, solved once.

use crate::accum::merge_files;
use crate::output::{write_exr_layers, write_png};
use crate::util::io_plan::IoPlan;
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
    let mut plan = IoPlan::new().inputs("an input of the merge", &m.files).output("--out", &m.out, &["exr"]);
    if let Some(p) = &m.png {
        plan = plan.output("--png", p, &["png"]);
    }
    if let Some(p) = &m.accumulators {
        plan = plan.output("--accumulators", p, &[]);
    }
    plan.check()?;
    let merged = merge_files(&m.files, m.aov, m.accumulators.as_deref())?;
    write_exr_layers(&merged.image, &merged.layers, &m.out)?;
    if let Some(p) = &m.png {
        write_png(&merged.image, p)?;
    }
    // (An adaptive part's file records how each render allocated.)
    let allocations = if merged.header.allocated { format!(" allocations={:?}", merged.header.allocations) } else { String::new() };
    outln!("merged {} files: spp={} seeds={:?}{allocations}", m.files.len(), merged.header.spp, merged.header.seeds);
    Ok(())
}

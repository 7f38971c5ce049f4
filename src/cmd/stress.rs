//! `omis stress`: every stress scene × method on the GPU against a CPU f64
//! reference: NaN/Inf count in the raw GPU buffers, relMSE, the ratio of the
//! image means, and the fraction of pixels whose solve dropped eigenvalues or
//! fell back to balance.

use super::common::GpuOptions;
use crate::stress::{rows, StressRow};
use anyhow::Result;
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct StressArgs {
    #[arg(long, default_value_t = 32)]
    pub size: u32,
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// spp of the CPU f64 reference.
    #[arg(long, default_value_t = 512)]
    pub reference_spp: u32,
}

pub fn run(g: &GpuOptions, a: &StressArgs) -> Result<()> {
    let gpu = g.open()?;
    print(&rows(&gpu, a.size, a.spp, a.reference_spp)?)
}

pub fn print(rows: &[StressRow]) -> Result<()> {
    outln!("{:<18} {:<28} {:>5} {:>8} {:>10} {:>10} {:>9}", "scene", "method", "spp", "NaN/Inf", "relMSE", "mean/ref", "fallback");
    for r in rows {
        outln!("{:<18} {:<28} {:>5} {:>8} {:>10.3e} {:>10.3} {:>8.1}%", r.scene, r.method, r.spp, r.nan, r.rel_mse, r.mean_ratio, 100.0 * r.fallback);
    }
    Ok(())
}

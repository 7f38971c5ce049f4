//! `omis gen-scene NAME OUT.gltf`: write one of the generated benchmark
//! scenes (`staircase`, `million`: `scene::interior`) as OUT.gltf with its
//! buffer beside it (OUT.bin).

use crate::generate::interior;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct GenSceneArgs {
    /// staircase (≈ 30k triangles, 14 emitters) or million (≥ 1M triangles, 3 emitters).
    pub name: String,
    /// Output .gltf; the buffer goes to the same name with .bin.
    pub out: PathBuf,
}

pub fn run(a: &GenSceneArgs) -> Result<()> {
    if a.out.extension().is_none_or(|e| e != "gltf") {
        bail!("gen-scene writes a .gltf file (got {})", a.out.display());
    }
    let bin_path = a.out.with_extension("bin");
    let bin_uri = bin_path.file_name().and_then(|n| n.to_str()).context("output file name is not UTF-8")?.to_string();
    let (text, bin) = match a.name.as_str() {
        "staircase" => interior::staircase(&bin_uri),
        "million" => interior::million(&bin_uri),
        other => bail!("unknown scene '{other}' (known: staircase, million)"),
    };
    std::fs::write(&a.out, text).with_context(|| format!("cannot write {}", a.out.display()))?;
    std::fs::write(&bin_path, bin).with_context(|| format!("cannot write {}", bin_path.display()))?;
    outln!("wrote {} and {}", a.out.display(), bin_path.display());
    Ok(())
}

//! `omis gen-scene NAME OUT.gltf`: write one of the generated benchmark
//! scenes (`staircase`, `million`: `scene::interior`) as OUT.gltf with its
//! buffer beside it (OUT.bin), or the white furnace (`generate::furnace`).

use crate::generate::interior;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct GenSceneArgs {
    /// staircase (≈ 30k triangles, 14 emitters), million (≥ 1M triangles, 3
    /// emitters) or furnace (a closed emitting box of radiance 0.5 and
    /// albedo 0.5: Le · Σ_{j<D} ρ^j at every pixel; no .bin).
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
    if a.name == "furnace" {
        let text = crate::generate::furnace::furnace_gltf(crate::generate::furnace::LE, crate::generate::furnace::RHO);
        std::fs::write(&a.out, text).with_context(|| format!("cannot write {}", a.out.display()))?;
        outln!("wrote {}", a.out.display());
        return Ok(());
    }
    let (text, bin) = match a.name.as_str() {
        "staircase" => interior::staircase(&bin_uri),
        "million" => interior::million(&bin_uri),
        other => bail!("unknown scene '{other}' (known: staircase, million, furnace)"),
    };
    std::fs::write(&a.out, text).with_context(|| format!("cannot write {}", a.out.display()))?;
    std::fs::write(&bin_path, bin).with_context(|| format!("cannot write {}", bin_path.display()))?;
    outln!("wrote {} and {}", a.out.display(), bin_path.display());
    Ok(())
}

//! `omis gen-scene NAME OUT.gltf`: write one of the generated benchmark
//! scenes (`staircase`, `million`: `generate::interior`; `lights`:
//! `generate::hall`) as OUT.gltf with its
//! buffer beside it (OUT.bin), or, with the buffer inside, the white
//! furnace (`generate::furnace`) or the Cornell box with glass (`glass`).

use crate::generate::{hall, interior};

/// The most lights `gen-scene lights` writes.
const MAX_LIGHTS: usize = 4_000_000;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct GenSceneArgs {
    /// staircase (≈ 30k triangles, 14 emitters), million (≥ 1M triangles, 3
    /// emitters), lights (a 40 m hall with 49 pillars and --count small
    /// lights under the ceiling, each its own emitter; --near-field) or
    /// furnace (a closed emitting box of radiance 0.5 and albedo 0.5:
    /// Le · Σ_{j<D} ρ^j at every pixel; no .bin) or glass (the Cornell box
    /// with a clear glass sphere and a block of tinted rough glass; no .bin).
    pub name: String,
    /// Output .gltf; the buffer goes to the same name with .bin.
    pub out: PathBuf,
    /// lights: the number of emitters.
    #[arg(long, default_value_t = 10_000)]
    pub count: usize,
    /// lights: hang the lights 1 cm under the ceiling, facing it.
    #[arg(long)]
    pub near_field: bool,
    /// lights: the largest light's edge in metres (default 0.6 × the
    /// grid's pitch, at most 0.4); sizes are 0.3–1 of it. Above the pitch,
    /// neighbours overlap in their plane.
    #[arg(long, value_name = "M")]
    pub light_size: Option<f32>,
}

pub fn run(a: &GenSceneArgs) -> Result<()> {
    if a.out.extension().is_none_or(|e| e != "gltf") {
        bail!("gen-scene writes a .gltf file (got {})", a.out.display());
    }
    let bin_path = a.out.with_extension("bin");
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let plan = crate::util::io_plan::IoPlan::new().output("OUT", &a.out, &["gltf"]);
    let inline = a.name == "furnace" || a.name == "glass";
    if inline { plan } else { plan.output("its buffer", &bin_path, &["bin"]) }.check()?;
    let bin_uri = bin_path.file_name().and_then(|n| n.to_str()).context("output file name is not UTF-8")?.to_string();
    if inline {
        let text = if a.name == "glass" {
            crate::generate::glass::cornell_glass_gltf()
        } else {
            crate::generate::furnace::furnace_gltf(crate::generate::furnace::LE, crate::generate::furnace::RHO)
        };
        crate::util::atomic_file::write(&a.out, text.as_bytes())?;
        outln!("wrote {}", a.out.display());
        return Ok(());
    }
    let (text, bin) = match a.name.as_str() {
        "staircase" => interior::staircase(&bin_uri),
        "million" => interior::million(&bin_uri),
        "lights" => {
            if a.count == 0 || a.count > MAX_LIGHTS {
                bail!("--count must be between 1 and {MAX_LIGHTS} (got {})", a.count);
            }
            if let Some(m) = a.light_size {
                if !(m.is_finite() && m > 0.0 && m <= 10.0) {
                    bail!("--light-size must be a length in metres in (0, 10] (got {m})");
                }
            }
            hall::hall(&bin_uri, a.count, a.near_field, a.light_size)
        }
        other => bail!("unknown scene '{other}' (known: staircase, million, lights, furnace, glass)"),
    };
    crate::util::atomic_file::write(&a.out, text.as_bytes())?;
    crate::util::atomic_file::write(&bin_path, &bin)?;
    outln!("wrote {} and {}", a.out.display(), bin_path.display());
    Ok(())
}

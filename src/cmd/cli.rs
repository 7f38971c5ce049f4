//! The command line: `omis [COMMAND] [FLAGS]`, parsed by clap into each
//! command's options struct and dispatched. `main.rs` calls [`run`] and
//! prints errors.

use super::bench::{self, BenchArgs};
use super::common::GpuOptions;
use super::compare::{self, CompareArgs};
use super::gen_assets;
use super::gen_scene::{self, GenSceneArgs};
use super::info::{self, InfoArgs};
use super::merge::{self, MergeArgs};
use super::render::{self, RenderArgs};
use super::stress::{self, StressArgs};
use super::viewer::{self, ViewArgs};
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "omis", version, about = "Optimal multiple importance sampling on the GPU (direct illumination)")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub global: GpuOptions,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a glTF scene (or the embedded Cornell box) to EXR/PNG.
    Render(RenderArgs),
    /// Measure Mrays/s and Msamples/s per method at a fixed size and spp.
    Bench(BenchArgs),
    /// Error against run time: every method for the same time budget (and spp)
    /// against a reference; CSV, plots, images and index.html in --out.
    Compare(CompareArgs),
    /// The interactive progressive viewer (egui).
    View(ViewArgs),
    /// Scene summary, the kernel variant a render would use, buffer sizes and compile times.
    Info(InfoArgs),
    /// Merge accumulator files of renders with different seeds and solve once.
    Merge(MergeArgs),
    /// Every stress scene × method: NaN/Inf count, relMSE, fallback fraction.
    Stress(StressArgs),
    /// Write a generated benchmark scene (staircase, million) as OUT.gltf + OUT.bin.
    GenScene(GenSceneArgs),
    /// Regenerate the Cornell boxes in DIR (assets/).
    #[command(hide = true)]
    GenAssets { dir: PathBuf },
}

pub fn run(cli: Cli) -> Result<()> {
    let g = &cli.global;
    match cli.command {
        None => render::run(g, &RenderArgs::default()),
        Some(Command::Render(a)) => render::run(g, &a),
        Some(Command::Bench(a)) => bench::run(g, &a),
        Some(Command::Merge(a)) => merge::run(&a),
        Some(Command::Compare(a)) => compare::run(g, &a),
        Some(Command::View(a)) => viewer::run(g, a),
        Some(Command::Info(a)) => info::run(g, &a),
        Some(Command::Stress(a)) => stress::run(g, &a),
        Some(Command::GenScene(a)) => gen_scene::run(&a),
        Some(Command::GenAssets { dir }) => gen_assets::run(&dir),
    }
}

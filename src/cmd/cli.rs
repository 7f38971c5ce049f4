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
#[command(
    name = "omis",
    version,
    about = "Optimal multiple importance sampling on the GPU: direct light, and with --max-depth every vertex of a path",
    after_help = "Without a command, omis renders (`omis --spp 16` is `omis render --spp 16`). Exit codes: 0 done, 1 an input or device error, 2 a usage error; each error is one `error:` line."
)]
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
    /// Every stress scene × MIS method: NaN/Inf count, relMSE, fallback fraction.
    Stress(StressArgs),
    /// Write a generated scene (staircase, million, lights, furnace) as OUT.gltf (+ OUT.bin).
    GenScene(GenSceneArgs),
    /// Regenerate the Cornell boxes in DIR (assets/).
    #[command(hide = true)]
    GenAssets { dir: PathBuf },
}

/// The exit code of a usage error (an unknown flag, a bad value): clap's 2.
/// Input errors (a bad scene, a failed write) exit with 1.
pub const USAGE_EXIT: i32 = 2;

/// Parse the command line; `render` is the default command, flags and all
/// (`omis --width 16`, `omis scene.gltf --spp 4`): a line that does not
/// parse as given and names no command is parsed again as `render …`.
pub fn parse<I: IntoIterator<Item = std::ffi::OsString>>(args: I) -> std::result::Result<Cli, clap::Error> {
    use clap::CommandFactory;
    let args: Vec<std::ffi::OsString> = args.into_iter().collect();
    let first = match Cli::try_parse_from(&args) {
        Ok(cli) => return Ok(cli),
        Err(e) => e,
    };
    use clap::error::ErrorKind;
    if matches!(first.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand) {
        return Err(first);
    }
    let names: Vec<String> =
        Cli::command().get_subcommands().flat_map(|c| std::iter::once(c.get_name().to_string()).chain(c.get_all_aliases().map(str::to_string))).collect();
    if args.iter().skip(1).any(|a| a.to_str().is_some_and(|a| names.iter().any(|n| n == a) || a == "help")) {
        return Err(first);
    }
    let mut with_render = args.clone();
    with_render.insert(1.min(with_render.len()), "render".into());
    Cli::try_parse_from(&with_render)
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

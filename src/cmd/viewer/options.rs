//! The flags of `omis view`.

use crate::cmd::common::{AllocationArgs, EnvArgs, PathArgs, TechniqueArgs};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// glTF/GLB file; without it the embedded Cornell box.
    pub scene: Option<PathBuf>,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    /// Initial method (switch in the side panel).
    #[arg(long, default_value = "optimal")]
    pub method: String,
    #[arg(long, default_value_t = 10, value_name = "K")]
    pub update_step: u32,
    #[command(flatten)]
    pub set: TechniqueArgs,
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub path: PathArgs,
    /// (The side panel's "adaptive allocation" switches it live.)
    #[command(flatten)]
    pub allocation: AllocationArgs,
    /// Full camera samples per pixel per frame at most (sampling also stops
    /// when the frame's budget is spent: ~50 ms with painting while the
    /// window is used, 80 % of the wall time while it is left alone).
    #[arg(long, default_value_t = 64)]
    pub spp_per_frame: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Reference EXR for the live relMSE-against-time plot.
    #[arg(long, value_name = "REF.exr")]
    pub reference: Option<PathBuf>,
    /// Render this many frames, save --screenshot and exit.
    #[arg(long)]
    pub frames: Option<u32>,
    /// PNG of the window's contents after --frames frames.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
    /// Initial display: image, alpha:I, weight:I, alloc:I, cond, variance (I = technique index).
    #[arg(long, default_value = "image")]
    pub mode: String,
    /// Window size in logical pixels.
    #[arg(long, default_value_t = 900)]
    pub window_width: u32,
    #[arg(long, default_value_t = 560)]
    pub window_height: u32,
}

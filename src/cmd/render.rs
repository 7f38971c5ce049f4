//! `omis render`: one image to EXR (with AOV layers) and PNG.

use super::common::{load_scene, AllocationArgs, EnvArgs, GpuOptions, PathArgs, Progress, TechniqueArgs};
use crate::accum::{AccumHeader, AccumWriter};
use crate::gpu::Pipelines;
use crate::output::{write_exr_layers, write_png};
use crate::render::{RenderJob, Renderer, Tile};
use crate::settings::{spp_within_budget, Method, Settings};
use crate::util::io_plan::IoPlan;
use anyhow::Result;
use clap::{Args, Parser};
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// glTF/GLB file; without it the embedded Cornell box.
    pub scene: Option<PathBuf>,
    /// Camera samples per pixel [default: 64; with --seconds, at most this
    /// many, default no limit].
    #[arg(long)]
    pub spp: Option<u32>,
    /// Render until S seconds of sampling have passed (after the set-up),
    /// then solve and write; prints the spp reached.
    #[arg(long, value_name = "S")]
    pub seconds: Option<f64>,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    #[arg(long, default_value = "optimal", help = super::common::method_help())]
    pub method: String,
    /// optimal-progressive: re-solve α every K camera samples per pixel.
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub update_step: u32,
    /// Add EXR layers: alpha.<tech>, weight.<tech>, cond, technique.<tech>.
    #[arg(long)]
    pub aov: bool,
    #[command(flatten)]
    pub set: TechniqueArgs,
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub path: PathArgs,
    #[command(flatten)]
    pub allocation: AllocationArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Linear float32 EXR output.
    #[arg(long, default_value = "omis.exr")]
    pub out: PathBuf,
    /// sRGB PNG preview.
    #[arg(long, default_value = "omis.png")]
    pub png: PathBuf,
    /// Also write the raw per-pixel sums and settings (for `omis merge`).
    #[arg(long, value_name = "FILE")]
    pub accumulators: Option<PathBuf>,
    /// Render in tiles of this size, e.g. 512x256 (default: tiles only when
    /// the image's per-pixel buffers exceed the device's binding limit).
    #[arg(long, value_name = "WxH", value_parser = super::common::parse_tile)]
    pub tile: Option<(u32, u32)>,
}

impl Default for RenderArgs {
    fn default() -> Self {
        RenderArgs::parse_from(["render"])
    }
}

#[derive(Parser, Debug, Clone)]
#[command(name = "render")]
struct RenderOnly {
    #[command(flatten)]
    args: RenderArgs,
}

impl RenderArgs {
    fn parse_from<I: IntoIterator<Item = &'static str>>(it: I) -> RenderArgs {
        RenderOnly::parse_from(it).args
    }
}

/// The files a render reads (`inputs`) and writes, checked before any work.
fn io_plan<'a>(a: &RenderArgs, what: &str, inputs: impl IntoIterator<Item = &'a PathBuf>) -> IoPlan {
    let plan = IoPlan::new().inputs(what, inputs).output("--out", &a.out, &["exr"]).output("--png", &a.png, &["png"]);
    match &a.accumulators {
        Some(p) => plan.output("--accumulators", p, &[]),
        None => plan,
    }
}

pub fn run(g: &GpuOptions, a: &RenderArgs) -> Result<()> {
    let t_start = std::time::Instant::now();
    io_plan(a, "the scene", &a.scene).inputs("the environment map", &a.env.env).check()?;
    let scene = load_scene(a.scene.as_deref(), &a.env)?;
    io_plan(a, "a file the scene was read from", &scene.sources).check()?;
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let method = Method::parse(&a.method)?;
    let samples = a.set.resolve(&scene)?;
    let spp = spp_within_budget(a.spp, a.seconds, "--seconds")?;
    let settings = Settings {
        width,
        height,
        spp,
        seed: a.seed,
        method,
        samples,
        update_step: a.update_step,
        aov: a.aov,
        path: a.path.depth()?,
        allocation: a.allocation.allocation()?,
    };
    settings.validate()?;
    super::common::needs_no_missing_environment(&scene, &settings.technique_set()?.techniques)?;
    if g.verbose {
        let set = settings.technique_set()?;
        let list: Vec<String> = set.techniques.iter().map(|(t, n)| format!("{t}={n}")).collect();
        eprintln!("method: {}, techniques: {}, {} emitters", settings.method.name(), list.join(","), scene.emitters.len());
    }
    let gpu = g.open()?;
    let pass = Pipelines::new(&gpu)?;
    let renderer = Renderer::for_settings(&gpu, &pass, &scene, &settings)?;
    let mut progress = Progress::new("render");
    let tiles = renderer.tiles(&settings, a.tile)?.len();
    if tiles > 1 {
        progress.set_label(&format!("render ({tiles} tiles)"));
    }
    // The image and the AOV layers are the only full-size arrays: each
    // tile's layers go into their place, its sums straight to the file.
    let mut layers: Vec<(String, Vec<f32>)> = Vec::new();
    let set = settings.technique_set()?;
    // With --seconds the file's header (its spp) is known once the samples are in.
    let header = |spp| AccumHeader::new(&scene, &Settings { spp, ..settings.clone() }, &set);
    let mut acc = match (&a.accumulators, a.seconds) {
        (Some(p), None) => Some(AccumWriter::create(p, &header(settings.spp))?),
        _ => None,
    };
    let (mut tiles_chosen, mut mean_counts) = (0, vec![0.0; set.len() * settings.path.allocation_systems() as usize]);
    let mut costs = None;
    let mut gains = Vec::new();
    let mut visit = |tile: Tile, job: &RenderJob| {
        if let (Some(p), None) = (&a.accumulators, &acc) {
            acc = Some(AccumWriter::create(p, &header(job.spp_done))?);
        }
        // The tile's sums read back once, as f32, for both.
        let sums = if job.aov_layers_read_sums() || acc.is_some() { job.sums()? } else { Vec::new() };
        job.blit_aov_layers(tile, &sums, (width, height), &mut layers)?;
        tiles_chosen += job.allocation_choices().len();
        for (m, (_, v)) in mean_counts.iter_mut().zip(job.allocation_layers()) {
            *m += v.iter().map(|&x| x as f64).sum::<f64>() / (width as f64 * height as f64);
        }
        costs = job.allocation_costs().cloned().or(costs.take());
        gains.extend(job.allocation_gain());
        if let Some(w) = &mut acc {
            w.write_rect(tile.x, tile.y, tile.width, &sums)?;
        }
        Ok(())
    };
    let (img, secs, spp) = match a.seconds {
        Some(budget) => renderer.render_seconds(
            &settings,
            a.tile,
            budget,
            &mut |s, spp| {
                progress.update_time(s, budget, spp);
                Ok(())
            },
            &mut visit,
        )?,
        None => {
            let (img, secs) = renderer.render_tiles(&settings, a.tile, &mut |d, t| progress.update(d, t), &mut visit)?;
            (img, secs, settings.spp)
        }
    };
    // Everything before the samples (device, scene upload, training, the
    // kernels' build and first run) is the set-up, printed apart.
    let setup = (t_start.elapsed().as_secs_f64() - secs).max(0.0);
    write_exr_layers(&img, &layers, &a.out)?;
    if let Some(w) = acc {
        w.finish()?;
    }
    write_png(&img, &a.png)?;
    if settings.allocation.is_adaptive() {
        outln!("{}", crate::render::allocation_summary(&set, tiles_chosen, &mean_counts, costs.as_ref(), &gains));
    }
    let samples = width as f64 * height as f64 * spp as f64;
    let tiled = if tiles > 1 { format!(" tiles={tiles}") } else { String::new() };
    let training = renderer.training_seconds(&settings);
    outln!(
        "spp={spp} seconds={:.3} setup_seconds={setup:.3} training_seconds={training:.3} msamples_per_s={}{tiled}",
        secs,
        super::common::rate(samples / secs.max(1e-9) / 1e6)
    );
    Ok(())
}

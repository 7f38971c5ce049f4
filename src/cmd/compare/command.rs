//! `omis compare`: flags to `CompareOptions`, the run, the summary table.

use super::engine::{compare, CompareOptions};
use super::report;
use super::spec::{parse_methods, MethodSpec};
use crate::cmd::common::{load_scene, AllocationArgs, EnvArgs, GpuOptions, PathArgs, TechniqueArgs};
use crate::settings::Method;
use crate::util::io_plan::IoPlan;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    /// glTF/GLB file; without it the embedded Cornell box.
    pub scene: Option<PathBuf>,
    /// Comma-separated METHOD[:K][:TECHNIQUES], e.g.
    /// power,balance,optimal,optimal-progressive:10,optimal:bsdf+light-trained=2.
    /// `power` is added when missing (the baseline of the speed-ups).
    #[arg(long, default_value = "power,balance,optimal,optimal-progressive:10")]
    pub methods: String,
    /// Time budget per method and repeat, seconds.
    #[arg(long)]
    pub time: f64,
    /// Also render every method to this many spp (equal-sample comparison).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Reference EXR (same size); without it omis renders one and caches it in --out.
    #[arg(long, value_name = "REF.exr")]
    pub reference: Option<PathBuf>,
    /// spp of the reference omis renders.
    #[arg(long, default_value_t = 4096)]
    pub reference_spp: u32,
    /// Seeds per method; the summary reports medians.
    #[arg(long, default_value_t = 1)]
    pub repeats: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    /// Default technique set of the methods (as for `render`).
    #[command(flatten)]
    pub set: TechniqueArgs,
    #[command(flatten)]
    pub env: EnvArgs,
    /// The path length of every method and of the reference.
    #[command(flatten)]
    pub path: PathArgs,
    #[command(flatten)]
    pub allocation: AllocationArgs,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(g: &GpuOptions, a: &CompareArgs) -> Result<()> {
    let scene = load_scene(a.scene.as_deref(), &a.env)?;
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let default_samples = a.set.resolve(&scene)?;
    crate::cmd::common::needs_no_missing_environment(&scene, &default_samples)?;
    let path = a.path.depth()?;
    let mut methods = parse_methods(&a.methods, &default_samples, scene.emitters.len())?;
    if !methods.iter().any(|m| m.method == Method::Power) {
        eprintln!("adding method 'power' (the baseline of the speed-up columns)");
        methods.insert(0, MethodSpec::parse("power", &default_samples, scene.emitters.len())?);
    }
    // The files it will write, checked against its inputs before any work
    // (a --reference inside --out named like a method's image, say).
    let mut plan = IoPlan::new().inputs("a file the scene was read from", &scene.sources);
    if let Some(r) = &a.reference {
        plan = plan.input("the reference", r);
    }
    for name in report::fixed_files().into_iter().chain(methods.iter().flat_map(report::method_files)) {
        plan = plan.output("--out", &a.out.join(&name), &[]);
    }
    if a.out.is_dir() {
        plan.check()?;
    }
    let gpu = g.open()?;
    let o = CompareOptions {
        methods,
        width,
        height,
        time: a.time,
        spp: a.spp,
        reference: a.reference.clone(),
        reference_spp: a.reference_spp,
        repeats: a.repeats,
        seed: a.seed,
        out: a.out.clone(),
        reference_samples: default_samples,
        path,
        allocation: a.allocation.allocation()?,
        adaptive: AllocationArgs { allocation: "adaptive".into(), ..a.allocation.clone() }.allocation()?,
    };
    let c = compare(&gpu, &scene, o)?;
    report::write_all(&c)?;
    out!("{}", report::summary_table(&c, &report::summary(&c)));
    outln!("wrote {}", c.options.out.join("index.html").display());
    Ok(())
}

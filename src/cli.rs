//! Command-line front end: parses flags into validated settings and runs the
//! library. `main.rs` only calls [`run`] and prints errors.

use crate::gpu::{AdapterChoice, GpuContext, Pipelines};
use crate::output::{write_exr_layers, write_png};
use crate::render::Renderer;
use crate::scene::{load_gltf_file, Scene};
use crate::settings::{resolve_techniques, Method, Settings};
use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(name = "omis", version, about = "Optimal multiple importance sampling on the GPU (direct illumination)")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub global: GlobalArgs,
}

#[derive(Args, Debug, Clone, Default)]
pub struct GlobalArgs {
    /// Print the adapter, backend and optional features used.
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// Use the adapter whose name contains this (case-insensitive); env OMIS_ADAPTER.
    #[arg(long, global = true, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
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
    View(crate::viewer::ViewArgs),
    /// Scene summary, the kernel variant a render would use, buffer sizes and compile times.
    Info(InfoArgs),
    /// Merge accumulator files of renders with different seeds and solve once.
    Merge(MergeArgs),
    /// Every stress scene × method: NaN/Inf count, relMSE, fallback fraction.
    Stress {
        #[arg(long, default_value_t = 32)]
        size: u32,
        #[arg(long, default_value_t = 16)]
        spp: u32,
        /// spp of the CPU f64 reference.
        #[arg(long, default_value_t = 512)]
        reference_spp: u32,
    },
    /// Regenerate the Cornell boxes in DIR (assets/).
    #[command(hide = true)]
    GenAssets { dir: PathBuf },
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// glTF/GLB file; without it the embedded Cornell box.
    pub scene: Option<PathBuf>,
    /// Camera samples per pixel.
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    /// bsdf | light | light-power | balance | power | optimal | optimal-progressive
    #[arg(long, default_value = "optimal")]
    pub method: String,
    /// optimal-progressive: re-solve α every K camera samples per pixel.
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub update_step: u32,
    /// Add EXR layers: alpha.<tech>, weight.<tech>, cond, technique.<tech>.
    #[arg(long)]
    pub aov: bool,
    #[command(flatten)]
    pub set: TechniqueArgs,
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

/// The technique set and allocation (`render`, `info`, `compare`, `view`).
#[derive(Args, Debug, Clone, Default)]
pub struct TechniqueArgs {
    /// Techniques to combine, e.g. bsdf,light-trained,light-uniform (default:
    /// bsdf,light-power for one emitter, bsdf,light-trained,light-uniform for many).
    #[arg(long, value_name = "LIST")]
    pub techniques: Option<String>,
    /// defensive (light-trained + light-uniform) or nomax (light-trained + light-nomax).
    #[arg(long)]
    pub preset: Option<String>,
    /// Samples per technique per camera sample, e.g. bsdf=1,light=1 (default 1 each).
    #[arg(long)]
    pub samples: Option<String>,
}

impl TechniqueArgs {
    /// n_i per technique for a scene with `n_emitters` emitters.
    pub fn resolve(&self, n_emitters: usize) -> Result<Vec<(crate::mis::Technique, u32)>> {
        resolve_techniques(self.preset.as_deref(), self.techniques.as_deref(), self.samples.as_deref(), n_emitters)
    }
}

#[derive(Args, Debug, Clone)]
pub struct InfoArgs {
    pub scene: Option<PathBuf>,
    #[arg(long, default_value = "optimal")]
    pub method: String,
    #[command(flatten)]
    pub set: TechniqueArgs,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    #[arg(long)]
    pub aov: bool,
    /// Do not open a GPU (no compile times).
    #[arg(long)]
    pub no_gpu: bool,
}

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
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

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

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Extra glTF scenes to measure besides the embedded Cornell boxes.
    pub scenes: Vec<PathBuf>,
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Alternating balance/optimal render pairs per scene for the optimal-MIS
    /// overhead (GPU timestamps; the median pair is reported).
    #[arg(long, default_value_t = 5)]
    pub pairs: u32,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `load_scene` for a command that renders it: the loader's warnings go to stderr.
pub fn load_scene_warning(path: Option<&Path>) -> Result<Scene> {
    let scene = load_scene(path)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok(scene)
}

pub fn load_scene(path: Option<&Path>) -> Result<Scene> {
    match path {
        None => Ok(Scene::cornell()),
        Some(p) => load_gltf_file(p),
    }
}

fn open_gpu(g: &GlobalArgs) -> Result<GpuContext> {
    let gpu = GpuContext::new(&AdapterChoice { name: g.adapter.clone() })?;
    if g.verbose {
        eprintln!("{}", gpu.describe());
    }
    Ok(gpu)
}

/// Progress bar on stderr (only when it is a terminal).
pub struct Progress {
    enabled: bool,
    start: Instant,
    label: String,
}

impl Progress {
    pub fn new(label: &str) -> Progress {
        Progress { enabled: std::io::stderr().is_terminal(), start: Instant::now(), label: label.into() }
    }
    pub fn set_label(&mut self, label: &str) {
        self.label = label.into();
        self.start = Instant::now();
    }
    fn bar(f: f64) -> String {
        let w = 30;
        let n = ((f.clamp(0.0, 1.0) * w as f64) as usize).min(w);
        format!("[{}{}]", "#".repeat(n), " ".repeat(w - n))
    }
    pub fn update(&mut self, done: u32, total: u32) {
        if !self.enabled || total == 0 {
            return;
        }
        let f = done as f64 / total as f64;
        let el = self.start.elapsed().as_secs_f64();
        let eta = if f > 0.0 { el / f - el } else { 0.0 };
        eprint!("\r{} {} {done}/{total} spp {el:.1}s eta {eta:.1}s \x1b[K", self.label, Self::bar(f));
        let _ = std::io::stderr().flush();
        if done >= total {
            eprintln!();
        }
    }
    /// A time-budgeted run: `seconds` of `budget` measured, `spp` so far.
    pub fn update_time(&mut self, seconds: f64, budget: f64, spp: u32) {
        if self.enabled {
            eprint!("\r{} {} {seconds:.2}/{budget:.2} s {spp} spp \x1b[K", self.label, Self::bar(seconds / budget));
            let _ = std::io::stderr().flush();
        }
    }
    /// End the bar's line with a message (printed also when not a terminal).
    pub fn finish_line(&mut self, msg: &str) {
        if self.enabled {
            eprint!("\r\x1b[K");
        }
        eprintln!("{msg}");
    }
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => render(&cli.global, &RenderArgs::default()),
        Some(Command::Render(a)) => render(&cli.global, &a),
        Some(Command::Bench(b)) => crate::bench::run(&cli.global, &b),
        Some(Command::Merge(m)) => merge(&m),
        Some(Command::Compare(c)) => compare(&cli.global, &c),
        Some(Command::View(v)) => crate::viewer::run(AdapterChoice { name: cli.global.adapter.clone() }, cli.global.verbose, v),
        Some(Command::Info(i)) => info(&cli.global, &i),
        Some(Command::Stress { size, spp, reference_spp }) => {
            let gpu = open_gpu(&cli.global)?;
            let rows = crate::stress::run(&gpu, size, spp, reference_spp)?;
            crate::stress::print(&rows);
            Ok(())
        }
        Some(Command::GenAssets { dir }) => {
            std::fs::create_dir_all(&dir)?;
            use crate::scene::{cornell::cornell_gltf, many_lights::many_lights_gltf};
            let mut files = vec![("cornell.gltf".to_string(), cornell_gltf(false)), ("cornell-glossy.gltf".into(), cornell_gltf(true)), ("many-lights.gltf".into(), many_lights_gltf())];
            std::fs::create_dir_all(dir.join("stress"))?;
            for (name, text) in crate::scene::stress::stress_scenes() {
                files.push((format!("stress/{name}.gltf"), text));
            }
            for (name, text) in files {
                let p = dir.join(name);
                std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
            }
            Ok(())
        }
    }
}

fn mib(b: u64) -> String {
    if b >= 1 << 20 { format!("{:.2} MiB", b as f64 / 1048576.0) } else { format!("{:.1} KiB", b as f64 / 1024.0) }
}

fn info(g: &GlobalArgs, a: &InfoArgs) -> Result<()> {
    use crate::gpu::{SceneArrays, Variant};
    let scene = load_scene_warning(a.scene.as_deref())?;
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let samples = a.set.resolve(scene.emitters.len())?;
    let settings = Settings { width, height, spp: 1, seed: 0, method: Method::parse(&a.method)?, samples, update_step: 1, aov: a.aov };
    settings.validate()?;
    let set = settings.technique_set()?;
    let b = &scene.bvh;
    println!("scene: {} ({:016x})", scene.name, scene.content_hash());
    println!("  triangles: {}, materials: {}, textures: {}", scene.triangles.len(), scene.materials.len(), scene.textures.len());
    println!("  bvh: {} nodes (32 B), depth {}, SAH cost {:.2}", b.nodes.len(), b.depth, b.sah_cost());
    println!("  emitters: {} ({} emissive triangles), selection grid {:?} ({} distributions)", scene.emitters.len(), scene.emitters.triangle_count(), scene.selection.grid.dims, scene.selection.dists.len());
    let list: Vec<String> = set.techniques.iter().map(|(t, n)| format!("{t}={n}")).collect();
    println!("render: {}x{}, method {}, techniques {}, estimator {:?}", width, height, settings.method.name(), list.join(","), settings.estimator());
    let v = Variant::for_render(&scene, &settings);
    println!("kernel variant: {v}");
    println!("  composed modules: {}", v.modules().join(", "));
    println!("buffers:");
    let arrays = SceneArrays::new(&scene);
    for (label, bytes) in arrays.sizes() {
        println!("  {label:<16} {}", mib(bytes));
    }
    let (sums, solved) = Renderer::per_pixel_bytes(&settings)?;
    println!("  {:<16} {} ({} floats per pixel){}", "sums", mib(sums), sums / 4 / (width as u64 * height as u64), if settings.estimator() == crate::settings::Estimator::Heuristic { ", no A/b" } else { "" });
    println!("  {:<16} {}", "solved", mib(solved));
    if !a.no_gpu {
        let gpu = open_gpu(g)?;
        let pl = Pipelines::new(&gpu)?;
        let r = Renderer::new(&gpu, &pl, &scene)?;
        let tiny = Settings { width: 1, height: 1, ..settings.clone() };
        let v = r.variant(&settings);
        println!("on {}: kernel variant {v}, workgroup {}", gpu.info.name, pl.sample.workgroup);
        // Backends such as lavapipe compile at the first dispatch: time both.
        let mut times = Vec::new();
        for variant in [v, Variant::GENERAL] {
            let (_, create) = pl.sample.pipeline_timed(&gpu, variant, &r.buffers)?;
            let t0 = std::time::Instant::now();
            let mut p = r.start_with_variant(&tiny, variant)?;
            p.step(1)?;
            times.push((create, t0.elapsed().as_secs_f64()));
        }
        println!(
            "compile ({}): this variant {:.2} s create + {:.2} s first dispatch; general kernel {:.2} s + {:.2} s; wgpu pipeline cache {}",
            gpu.info.name,
            times[0].0,
            times[0].1,
            times[1].0,
            times[1].1,
            if gpu.features.contains(wgpu::Features::PIPELINE_CACHE) { "on" } else { "unsupported" }
        );
    }
    Ok(())
}

fn compare(g: &GlobalArgs, a: &CompareArgs) -> Result<()> {
    use crate::compare::{parse_methods, report, CompareOptions, MethodSpec};
    let scene = load_scene_warning(a.scene.as_deref())?;
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let default_samples = a.set.resolve(scene.emitters.len())?;
    let mut methods = parse_methods(&a.methods, &default_samples, scene.emitters.len())?;
    if !methods.iter().any(|m| m.method == Method::Power) {
        eprintln!("adding method 'power' (the baseline of the speed-up columns)");
        methods.insert(0, MethodSpec::parse("power", &default_samples, scene.emitters.len())?);
    }
    let gpu = open_gpu(g)?;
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
    };
    let c = crate::compare::run(&gpu, &scene, o)?;
    print!("{}", report::summary_table(&c, &report::summary(&c)));
    println!("wrote {}", c.options.out.join("index.html").display());
    Ok(())
}

fn merge(m: &MergeArgs) -> Result<()> {
    use crate::accum::Accumulators;
    let parts = m.files.iter().map(|f| Accumulators::read(f)).collect::<Result<Vec<_>>>()?;
    let merged = Accumulators::merge(parts)?;
    let (img, sols) = merged.solve()?;
    let layers = if m.aov { merged.aov_layers(&sols)? } else { Vec::new() };
    write_exr_layers(&img, &layers, &m.out)?;
    if let Some(p) = &m.png {
        write_png(&img, p)?;
    }
    if let Some(p) = &m.accumulators {
        merged.write(p)?;
    }
    println!("merged {} files: spp={} seeds={:?}", m.files.len(), merged.header.spp, merged.header.seeds);
    Ok(())
}

fn render(g: &GlobalArgs, a: &RenderArgs) -> Result<()> {
    let scene = load_scene_warning(a.scene.as_deref())?;
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let method = Method::parse(&a.method)?;
    let samples = a.set.resolve(scene.emitters.len())?;
    let settings = Settings { width, height, spp: a.spp, seed: a.seed, method, samples, update_step: a.update_step, aov: a.aov };
    settings.validate()?;
    if g.verbose {
        let set = settings.technique_set()?;
        let list: Vec<String> = set.techniques.iter().map(|(t, n)| format!("{t}={n}")).collect();
        eprintln!("method: {}, techniques: {}, {} emitters", settings.method.name(), list.join(","), scene.emitters.len());
    }
    for p in [&a.out, &a.png] {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            if !dir.is_dir() {
                bail!("output directory {} does not exist", dir.display());
            }
        }
    }
    let gpu = open_gpu(g)?;
    let pass = Pipelines::new(&gpu)?;
    let renderer = Renderer::new(&gpu, &pass, &scene)?;
    let mut progress = Progress::new("render");
    let mut run = renderer.start(&settings)?;
    let t0 = Instant::now();
    run.finish(&mut |d, t| progress.update(d, t))?;
    let img = run.image()?;
    let secs = t0.elapsed().as_secs_f64();
    let layers = if settings.aov { run.aov_layers()? } else { Vec::new() };
    write_exr_layers(&img, &layers, &a.out)?;
    if let Some(p) = &a.accumulators {
        run.accumulators()?.write(p)?;
    }
    write_png(&img, &a.png)?;
    let samples = width as f64 * height as f64 * settings.spp as f64;
    println!("spp={} seconds={:.3} msamples_per_s={:.2}", settings.spp, secs, samples / secs / 1e6);
    Ok(())
}

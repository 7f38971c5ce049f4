//! What the commands share: the GPU choice, the technique and environment
//! flags, loading a scene with its warnings on stderr, and the progress bar.

use crate::gpu::plan::Tracing;
use crate::gpu::{AdapterChoice, DeviceLimits, GpuContext};
use crate::mis::Technique;
use crate::scene::{EnvChoice, Scene};
use crate::settings::{resolve_techniques, PathDepth};
use anyhow::{bail, Result};
use clap::Args;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Flags of every command: the adapter and verbosity.
#[derive(Args, Debug, Clone, Default)]
pub struct GpuOptions {
    /// Print the adapter, backend and optional features used.
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// Use the adapter whose name contains this (case-insensitive); env OMIS_ADAPTER.
    #[arg(long, global = true, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// How rays are traced: ray-query, bvh or kernel (default: chosen per
    /// adapter and scene); env OMIS_TRACING.
    #[arg(long, global = true, value_name = "T")]
    pub tracing: Option<String>,
    /// Bind storage buffers of at most this many MiB (default: the device's
    /// limit); a smaller value makes large images render in more tiles.
    #[arg(long, global = true, value_name = "MIB", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_buffer: Option<u64>,
    /// The device's limits and optional features: adapter (its own, the
    /// default) or webgpu (WebGPU's default limits, no optional feature);
    /// env OMIS_LIMITS.
    #[arg(long, global = true, value_name = "L", value_parser = ["adapter", "webgpu"])]
    pub limits: Option<String>,
    /// Skip the device's known-answer self-test (a tiny render checked
    /// against the CPU reference, once per driver; env OMIS_NO_SELF_TEST=1).
    #[arg(long, global = true)]
    pub no_self_test: bool,
}

impl GpuOptions {
    pub fn choice(&self) -> AdapterChoice {
        AdapterChoice { name: self.adapter.clone(), limits: self.limits.as_deref().and_then(|l| DeviceLimits::parse(l).ok()), backend: None }
    }
    /// Apply the flags that override the kernel plan to a context.
    pub fn apply(&self, gpu: &mut GpuContext) -> Result<()> {
        if let Some(t) = &self.tracing {
            gpu.tuning.tracing = Some(Tracing::parse(t).map_err(|e| anyhow::anyhow!("--tracing: {e}"))?);
        }
        if let Some(mib) = self.max_buffer {
            let l = &mut gpu.limits;
            l.max_storage_buffer_binding_size = l.max_storage_buffer_binding_size.min(mib << 20);
            l.max_buffer_size = l.max_buffer_size.min(mib << 20);
        }
        Ok(())
    }

    /// Open the chosen adapter (described on stderr with `--verbose`),
    /// refused when it fails the self-test (`render::self_test`).
    pub fn open(&self) -> Result<GpuContext> {
        let mut gpu = GpuContext::new(&self.choice())?;
        self.apply(&mut gpu)?;
        if self.verbose {
            eprintln!("{}", gpu.describe());
        }
        self.self_test(&gpu)?;
        Ok(gpu)
    }

    /// The device's self-test unless `--no-self-test`.
    pub fn self_test(&self, gpu: &GpuContext) -> Result<()> {
        if self.no_self_test {
            return Ok(());
        }
        crate::render::self_test::ensure(gpu)
    }
}

/// The technique set and allocation (`render`, `info`, `compare`, `view`).
#[derive(Args, Debug, Clone, Default)]
pub struct TechniqueArgs {
    #[arg(long, value_name = "LIST", help = techniques_help())]
    pub techniques: Option<String>,
    /// defensive (light-trained + light-uniform) or nomax (light-trained + light-nomax).
    #[arg(long)]
    pub preset: Option<String>,
    /// Samples per technique per camera sample, e.g. bsdf=1,light=1 (default 1 each).
    #[arg(long)]
    pub samples: Option<String>,
}

impl TechniqueArgs {
    /// n_i per technique for `scene` (its emitters and environment: the
    /// default set under an environment is bsdf, env and the light techniques).
    /// A technique named twice is a warning (legal: A is then singular,
    /// which the solve handles).
    pub fn resolve(&self, scene: &Scene) -> Result<Vec<(Technique, u32)>> {
        let set =
            resolve_techniques(self.preset.as_deref(), self.techniques.as_deref(), self.samples.as_deref(), scene.emitters.len(), scene.environment.is_some())?;
        for (k, (t, _)) in set.iter().enumerate() {
            if set[..k].iter().any(|(u, _)| u == t) {
                eprintln!("warning: {t} is named twice in --techniques: its samples count twice and A is singular (--samples {t}=2 gives the same image at less cost)");
            }
        }
        Ok(set)
    }
}

/// A rate with three significant digits (never 0.00 for a finished render).
pub fn rate(x: f64) -> String {
    if !(x.is_finite() && x > 0.0) {
        return format!("{x}");
    }
    let decimals = (2 - x.log10().floor() as i32).clamp(0, 12) as usize;
    format!("{x:.decimals$}")
}

/// The env technique samples the environment: without one it is an error.
pub fn needs_no_missing_environment(scene: &Scene, set: &[(Technique, u32)]) -> Result<()> {
    if set.iter().any(|(t, _)| *t == Technique::Env) && scene.environment.is_none() {
        bail!("the env technique needs an environment map (--env FILE); this scene has none");
    }
    Ok(())
}

/// The path flags (`render`, `view`, `compare`, `bench`, `info`):
/// `settings::PathDepth`.
#[derive(Args, Debug, Clone)]
pub struct PathArgs {
    /// Longest path in segments from the camera (Mitsuba 3's max_depth): 1 =
    /// emitters seen directly, 2 = direct illumination, -1 = unbounded with
    /// Russian roulette
    #[arg(long, default_value_t = 2, value_name = "D", allow_negative_numbers = true)]
    pub max_depth: i32,
    /// Russian roulette from this vertex on: survive with min(max(β), 0.95), β /= that
    #[arg(long, default_value_t = 5, value_name = "R")]
    pub rr_depth: u32,
    /// optimal estimators: one system A_k, b_k per vertex up to K; deeper vertices share the K-th
    #[arg(long, default_value_t = crate::settings::DEFAULT_OPTIMAL_VERTICES, value_name = "K")]
    pub optimal_vertices: u32,
}

impl Default for PathArgs {
    fn default() -> PathArgs {
        let d = PathDepth::default();
        PathArgs { max_depth: d.max_depth, rr_depth: d.rr_depth, optimal_vertices: d.vertices }
    }
}

impl PathArgs {
    /// The validated path settings.
    pub fn depth(&self) -> Result<PathDepth> {
        let d = PathDepth { max_depth: self.max_depth, rr_depth: self.rr_depth, vertices: self.optimal_vertices };
        d.validate()?;
        Ok(d)
    }
}

/// The allocation flags (`render`): `settings::Allocation`.
#[derive(Args, Debug, Clone)]
pub struct AllocationArgs {
    /// fixed: every camera sample draws the set's n_i; adaptive: a pilot, then per tile the counts of highest predicted efficiency (direct light)
    #[arg(long, default_value = "fixed", value_name = "fixed|adaptive")]
    pub allocation: String,
    /// adaptive: camera samples per pixel drawn with the set's n_i before the tiles choose
    #[arg(long, default_value_t = crate::settings::DEFAULT_PILOT_SPP, value_name = "P")]
    pub pilot_spp: u32,
    /// adaptive: tiles of T × T pixels choose their counts together
    #[arg(long, default_value_t = crate::settings::DEFAULT_ALLOCATION_TILE, value_name = "T")]
    pub allocation_tile: u32,
    /// adaptive: the cost of a camera sample and of each technique sample: rays (1 each), measured (timed on the device; the choice then varies by run) or C,C1,...,CN
    #[arg(long, default_value = "rays", value_name = "rays|measured|C,C1,...")]
    pub allocation_costs: String,
    /// adaptive: a choice predicting less than G times the set's counts' efficiency keeps the set's counts in every tile (0: take every choice)
    #[arg(long, default_value_t = crate::settings::DEFAULT_ALLOCATION_MIN_GAIN, value_name = "G")]
    pub allocation_min_gain: f64,
}

impl AllocationArgs {
    pub fn allocation(&self) -> Result<crate::settings::Allocation> {
        let costs = crate::settings::AllocationCosts::parse(&self.allocation_costs)?;
        crate::settings::Allocation::parse(&self.allocation, self.allocation_tile, self.pilot_spp, costs, self.allocation_min_gain)
    }
}

/// The environment flags (`render`, `view`, `compare`, `bench`, `info`).
#[derive(Args, Debug, Clone)]
pub struct EnvArgs {
    /// Environment map (.exr or .hdr, equirectangular, linear RGB), or `none`
    /// (default: none, except that a scene with no emitters and no punctual lights gets a uniform
    /// white environment of radiance 1)
    #[arg(long, value_name = "FILE|none")]
    pub env: Option<PathBuf>,
    /// Scale of the environment's radiance
    #[arg(long, default_value_t = 1.0, value_name = "S", allow_negative_numbers = true)]
    pub env_strength: f32,
    /// Rotation of the environment about +Y, in degrees
    #[arg(long, default_value_t = 0.0, value_name = "DEG", allow_negative_numbers = true)]
    pub env_rotation: f32,
}

impl Default for EnvArgs {
    fn default() -> EnvArgs {
        EnvArgs { env: None, env_strength: 1.0, env_rotation: 0.0 }
    }
}

impl EnvArgs {
    pub fn choice(&self) -> EnvChoice {
        EnvChoice { map: self.env.clone(), strength: self.env_strength, rotation: self.env_rotation }
    }
}

/// `Scene::load_lit` for a command: the warnings go to stderr.
pub fn load_scene(path: Option<&Path>, env: &EnvArgs) -> Result<Scene> {
    let (scene, warnings) = Scene::load_lit(path, &env.choice())?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    Ok(scene)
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

pub fn mib(b: u64) -> String {
    if b >= 1 << 20 {
        format!("{:.2} MiB", b as f64 / 1048576.0)
    } else {
        format!("{:.1} KiB", b as f64 / 1024.0)
    }
}

/// `WxH` of `--tile`.
pub fn parse_tile(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once('x').ok_or_else(|| format!("'{s}' is not WxH (e.g. 512x256)"))?;
    let n = |v: &str| v.trim().parse::<u32>().ok().filter(|&v| v > 0).ok_or_else(|| format!("'{s}' is not WxH with positive integers"));
    Ok((n(w)?, n(h)?))
}

/// `--method`'s help, naming the techniques from `Technique::ALL`.
pub fn method_help() -> String {
    format!("balance, power, optimal, optimal-progressive, or one technique alone ({})", crate::mis::Technique::known())
}

/// `--techniques`' help, naming the techniques from `Technique::ALL`.
pub fn techniques_help() -> String {
    format!(
        "Techniques to combine, e.g. bsdf,light-trained,light-uniform (default: bsdf,light-power for one emitter, bsdf,light-trained,light-uniform for up to {} emitters, bsdf,light-bvh-trained for more); {}",
        crate::settings::TRAINED_MAX_EMITTERS,
        crate::mis::Technique::known()
    )
}

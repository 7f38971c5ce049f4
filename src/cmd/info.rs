//! `omis info`: the scene, the kernel a render would use, buffer sizes and compile times.

use super::common::{load_scene, mib, EnvArgs, GpuOptions, PathArgs, TechniqueArgs};
use crate::gpu::plan;
use crate::gpu::{sample_pass_modules, AtomicMode, Pipelines, SceneArrays, Variant};
use crate::mis::light_select::LightSelection;
use crate::mis::training::train_default_parts;
use crate::render::Renderer;
use crate::settings::{Method, Settings};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct InfoArgs {
    pub scene: Option<PathBuf>,
    #[arg(long, default_value = "optimal")]
    pub method: String,
    #[command(flatten)]
    pub set: TechniqueArgs,
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub path: PathArgs,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    #[arg(long)]
    pub aov: bool,
    /// Do not open a GPU (no compile times).
    #[arg(long)]
    pub no_gpu: bool,
    /// Also build the general kernel (any scene, any technique set) and time
    /// its compile: 30-40 s on lavapipe
    #[arg(long)]
    pub general: bool,
    /// The tile size `omis render --tile` would be given (WxH).
    #[arg(long, value_name = "WxH", value_parser = super::common::parse_tile)]
    pub tile: Option<(u32, u32)>,
    /// List every adapter wgpu finds (backend, driver, the limits that
    /// matter, tracing paths, atomics) and exit.
    #[arg(long)]
    pub adapters: bool,
    /// Write the composed WGSL of the kernels the render would use into DIR
    /// (sample_pass.wgsl, solve.wgsl; with --general also sample_pass_general.wgsl).
    #[arg(long, value_name = "DIR")]
    pub wgsl: Option<PathBuf>,
}

/// `--adapters`: every adapter, one block each.
fn list_adapters() -> Result<()> {
    let adapters = crate::gpu::adapters(&crate::gpu::tuning::Tuning::from_env()?);
    if adapters.is_empty() {
        anyhow::bail!("no GPU adapter found");
    }
    for (k, a) in adapters.iter().enumerate() {
        if k > 0 {
            outln!();
        }
        for (name, value) in crate::gpu::adapter_report(a) {
            outln!("{name:<16} {value}");
        }
        // The known-answer self-test on this adapter (cached per driver).
        let info = a.get_info();
        let choice = crate::gpu::AdapterChoice { name: Some(info.name.clone()), limits: None, backend: Some(info.backend) };
        let verdict = crate::gpu::GpuContext::new(&choice).and_then(|g| crate::render::self_test::device_verdict(&g));
        outln!("{:<16} {}", "self-test", verdict.map_or_else(|e| format!("not run: {e:#}"), |v| v.summary()));
    }
    Ok(())
}

pub fn run(g: &GpuOptions, a: &InfoArgs) -> Result<()> {
    if a.adapters {
        return list_adapters();
    }
    if let Some(dir) = &a.wgsl {
        if a.no_gpu {
            anyhow::bail!("--wgsl writes the kernels of an adapter: it needs the GPU (leave out --no-gpu)");
        }
        // Created when missing, as --out creates its file; a path that is
        // something else than a directory is refused.
        if dir.exists() && !dir.is_dir() {
            anyhow::bail!("--wgsl: {} is not a directory", dir.display());
        }
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("--wgsl: cannot create {}: {e}", dir.display()))?;
    }
    let scene = load_scene(a.scene.as_deref(), &a.env)?;
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let samples = a.set.resolve(&scene)?;
    let settings = Settings {
        width,
        height,
        spp: 1,
        seed: 0,
        method: Method::parse(&a.method)?,
        samples,
        update_step: 1,
        aov: a.aov,
        path: a.path.depth()?,
        allocation: Default::default(),
    };
    settings.validate()?;
    let set = settings.technique_set()?;
    let (selection, training) =
        if set.uses_trained_selection() { train_default_parts(&scene, set.trains()) } else { (LightSelection::untrained(&scene), Default::default()) };
    let b = &scene.bvh;
    outln!("scene: {} ({:016x})", scene.name, scene.content_hash());
    outln!("  triangles: {}, materials: {}, textures: {}", scene.triangles.len(), scene.materials.len(), scene.textures.len());
    let wide = crate::gpu::compact_bvh::compact_nodes(b).map(|c| (c.len(), crate::gpu::compact_bvh::depth(&c))).unwrap_or((0, 0));
    outln!("  bvh: {} nodes (32 B), depth {}, SAH cost {:.2}; GPU: {} 4-wide entries (48 B), depth {}", b.nodes.len(), b.depth, b.sah_cost(), wide.0, wide.1);
    outln!(
        "  emitters: {} ({} emissive triangles), selection grid {:?} ({} distributions)",
        scene.emitters.len(),
        scene.emitters.triangle_count(),
        selection.grid.dims,
        selection.dists.len()
    );
    let lb = &selection.bvh;
    let lc = &selection.cut;
    outln!(
        "  light bvh: {} nodes (48 B), depth {}, built in {:.3} s; cut of {} nodes, grid {:?}",
        lb.nodes.len(),
        lb.depth(),
        lb.build_seconds,
        lc.nodes.len(),
        lc.grid.dims
    );
    if training.camera_rays() > 0 {
        let (tw, th) = training.image;
        outln!(
            "  training: {} camera rays ({tw}x{th}, one per pixel), {} shading points, {} shadow rays (one per emitter or cut node per point), {:.3} s",
            training.camera_rays(),
            training.points,
            training.shadow_rays,
            training.seconds
        );
    }
    for line in scene.light_summaries() {
        outln!("  {line}");
    }
    let smooth = scene.triangles.iter().filter(|t| t.normals.is_some()).count();
    let mapped = scene.triangles.iter().filter(|t| t.tangents.is_some()).count();
    outln!("  shading normals: {smooth} triangles with vertex normals, {mapped} normal-mapped; the rest flat");
    let cut = scene.materials.iter().filter(|m| m.alpha_cutoff.is_some()).count();
    outln!("  alpha cutouts: {cut} of {} materials", scene.materials.len());
    for (i, m) in scene.materials.iter().enumerate().filter(|(_, m)| m.transmits() || m.has_clearcoat() || m.has_specular_color()) {
        outln!("  material {i}: {}", crate::scene::gltf_material::describe(m));
    }
    let list: Vec<String> = set.techniques.iter().map(|(t, n)| format!("{t}={n}")).collect();
    outln!("render: {}x{}, method {}, techniques {}, estimator {:?}", width, height, settings.method.name(), list.join(","), settings.estimator());
    let p = settings.path;
    outln!(
        "  path: max depth {}, Russian roulette from vertex {}, optimal systems {} (one per vertex up to {}, deeper vertices share the last)",
        p.label(),
        p.rr_depth,
        if settings.estimator().keeps_systems() { p.systems() } else { 0 },
        p.vertices
    );
    let v = plan::features(&scene, &settings);
    outln!("kernel variant: {v}");
    let modules: Vec<&str> = sample_pass_modules(AtomicMode::Float, &v, None).into_iter().map(|m| m.0).collect();
    outln!("  composed modules (storage scene, BVH): {}", modules.join(", "));
    outln!("buffers:");
    let arrays = SceneArrays::new(&scene, &selection);
    for (label, bytes) in arrays.sizes() {
        outln!("  {label:<16} {}", mib(bytes));
    }
    let (sums, solved) = Renderer::per_pixel_bytes(&settings)?;
    outln!(
        "  {:<16} {} ({} floats per pixel){}",
        "sums",
        mib(sums),
        sums / 4 / (width as u64 * height as u64),
        if settings.estimator().keeps_systems() { "" } else { ", no A/b" }
    );
    outln!("  {:<16} {}", "solved", mib(solved));
    if !a.no_gpu {
        let gpu = g.open()?;
        let pl = Pipelines::new(&gpu)?;
        let r = Renderer::with_selection(&gpu, &pl, &scene, selection)?;
        let tiny = Settings { width: 1, height: 1, ..settings.clone() };
        let p = r.plan(&settings);
        let v = p.variant;
        outln!("adapter: {} ({:?}), driver: {}", gpu.info.name, gpu.info.backend, gpu.driver());
        outln!("on {}: kernel variant {v}, workgroup {}", gpu.info.name, p.workgroup);
        let tiles = r.tiles(&settings, a.tile)?;
        match tiles.as_slice() {
            [_] => outln!("tiling: none (the per-pixel buffers fit one {} binding)", mib(r.buffer_limit())),
            [t, ..] => outln!("tiling: {} tiles of up to {}x{} (bindings of at most {})", tiles.len(), t.width, t.height, mib(r.buffer_limit())),
            [] => {}
        }
        outln!("  composed modules: {}", p.modules.join(", "));
        let general = Variant { packed: r.buffers.memory.packed, ..Variant::GENERAL };
        if let Some(dir) = &a.wgsl {
            let baked = |v: &Variant| v.baked.and(r.buffers.baked.as_ref()).map(|b| b.wgsl.as_str());
            let mut files = vec![("sample_pass.wgsl", crate::gpu::sample_pass_wgsl(pl.sample.mode, &v, baked(&v)))];
            if a.general {
                files.push(("sample_pass_general.wgsl", crate::gpu::sample_pass_wgsl(pl.sample.mode, &general, None)));
            }
            files.push(("solve.wgsl", crate::gpu::solve_wgsl(pl.solve.f64)));
            for (name, src) in files {
                let path = dir.join(name);
                crate::util::atomic_file::write(&path, src.as_bytes())?;
                outln!("  wrote {}", path.display());
            }
        }
        // Backends such as lavapipe compile at the first dispatch: time both.
        let variants: &[Variant] = if a.general { &[v, general] } else { &[v] };
        let mut times = Vec::new();
        for &variant in variants {
            let (_, create) = pl.sample.pipeline_timed(&gpu, variant, &r.buffers)?;
            let t0 = std::time::Instant::now();
            let mut p = r.start_with_variant(&tiny, variant)?;
            p.step(1)?;
            times.push((create, t0.elapsed().as_secs_f64()));
        }
        let general = match times.get(1) {
            Some((create, first)) => format!("general kernel {create:.2} s + {first:.2} s"),
            None => "general kernel not built (--general)".to_string(),
        };
        outln!(
            "compile ({}): this variant {:.2} s create + {:.2} s first dispatch; {general}; wgpu pipeline cache {}",
            gpu.info.name,
            times[0].0,
            times[0].1,
            if gpu.features.contains(wgpu::Features::PIPELINE_CACHE) { "on" } else { "unsupported" }
        );
    }
    Ok(())
}

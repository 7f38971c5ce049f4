//! `Renderer`: one scene's GPU state (its buffers, light selection and the
//! device's shared pipelines), which starts render jobs and renders whole
//! images, in tiles when they do not fit; `RenderJob`: one render in
//! progress (its methods: `job.rs` dispatches, `readback.rs` reads back).

use super::tiles::{tiles, Tile};
use crate::gpu::features::Feature;
use crate::gpu::plan::{self, KernelPlan};
use crate::gpu::variant::FixedSet;
use crate::gpu::{params, AtomicMode, GpuContext, Pipelines, SceneBuffers, SolveParams, Variant};
use crate::gpu::{Params, PassTimer, SampleBindings, SolveBindings};
use crate::mis::light_select::LightSelection;
use crate::mis::training::{train_default_parts, TrainingStats};
use crate::mis::TechniqueSet;
use crate::mis::Trains;
use crate::pixel_layout::PixelLayout;
use crate::scene::Scene;
use crate::settings::{Allocation, Estimator, Settings};
use crate::util::image::Image;
use anyhow::{bail, Result};
use std::time::Instant;

/// GPU state for one scene: its buffers and the (shared) pipelines.
pub struct Renderer<'a> {
    pub gpu: &'a GpuContext,
    pub scene: &'a Scene,
    /// The light-selection distributions the light techniques draw from.
    pub selection: LightSelection,
    /// What training `selection` took.
    pub training: TrainingStats,
    pub buffers: SceneBuffers,
    pub pipelines: &'a Pipelines,
    /// Staging buffers of readbacks, one per size read, reused by later reads
    /// of this renderer's renders.
    pub(super) staging: std::sync::Mutex<Vec<wgpu::Buffer>>,
}

impl<'a> Renderer<'a> {
    /// The renderer of `scene` with its light selection trained from the
    /// camera (`mis::training`, the parts `default_training` names).
    pub fn new(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene) -> Result<Renderer<'a>> {
        Self::with_tuning(gpu, pipelines, scene, &gpu.tuning)
    }

    /// The renderer of `settings`' renders of `scene`: trained from the
    /// camera when a technique uses the trained selection, else untrained
    /// (no training time).
    pub fn for_settings(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, settings: &Settings) -> Result<Renderer<'a>> {
        let set = settings.technique_set()?;
        if set.uses_trained_selection() {
            Self::with_training(gpu, pipelines, scene, set.trains())
        } else {
            Self::with_selection(gpu, pipelines, scene, LightSelection::untrained(scene))
        }
    }

    /// The renderer of `scene` with the distributions `what` trained from
    /// the camera (the others untrained).
    pub fn with_training(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, what: Trains) -> Result<Renderer<'a>> {
        let (selection, training) = train_default_parts(scene, what);
        Self::build(gpu, pipelines, scene, selection, training, &gpu.tuning)
    }

    /// What `new` trains: the light BVH's cut, and the emitter tables up to
    /// `settings::TRAINED_MAX_EMITTERS` emitters (beyond, they outgrow
    /// their training and the device; ask `with_training` for them).
    pub fn default_training(scene: &Scene) -> Trains {
        Trains { emitters: scene.emitters.len() <= crate::settings::TRAINED_MAX_EMITTERS, cut: true }
    }

    /// The renderer of `scene` with a selection trained before and what its
    /// training took (`training_seconds` reports it): a caller that keeps
    /// `train_default_parts(scene, set.trains())` renders as `for_settings`.
    pub fn with_trained(
        gpu: &'a GpuContext,
        pipelines: &'a Pipelines,
        scene: &'a Scene,
        selection: LightSelection,
        training: TrainingStats,
    ) -> Result<Renderer<'a>> {
        Self::build(gpu, pipelines, scene, selection, training, &gpu.tuning)
    }

    /// The renderer of `scene` with a given selection (no training).
    pub fn with_selection(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, selection: LightSelection) -> Result<Renderer<'a>> {
        Self::build(gpu, pipelines, scene, selection, TrainingStats::default(), &gpu.tuning)
    }

    /// The renderer of `scene` with other overrides of its scene memory and
    /// tracing than the context's (`--tracing`, tests).
    pub fn with_tuning(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, tuning: &plan::Tuning) -> Result<Renderer<'a>> {
        let (selection, training) = train_default_parts(scene, Self::default_training(scene));
        Self::build(gpu, pipelines, scene, selection, training, tuning)
    }

    fn build(
        gpu: &'a GpuContext,
        pipelines: &'a Pipelines,
        scene: &'a Scene,
        selection: LightSelection,
        training: TrainingStats,
        tuning: &plan::Tuning,
    ) -> Result<Renderer<'a>> {
        let buffers = SceneBuffers::with_tuning(gpu, scene, &selection, tuning)?;
        crate::gpu::quirks::check(&gpu.info.name, buffers.memory.tracing, pipelines.sample.workgroup)?;
        Ok(Renderer { gpu, scene, selection, training, buffers, pipelines, staging: Default::default() })
    }

    /// Seconds the light-selection training took (0 for a given selection):
    /// part of the render time of methods that use a trained technique.
    pub fn training_seconds(&self, settings: &Settings) -> f64 {
        settings.technique_set().map_or(0.0, |set| if set.uses_trained_selection() { self.training.seconds_of(set.trains()) } else { 0.0 })
    }

    pub(super) fn storage(&self, label: &str, floats: u64) -> Result<wgpu::Buffer> {
        let bytes = (floats * 4).max(16);
        if bytes > self.gpu.limits.max_storage_buffer_binding_size || bytes > self.gpu.limits.max_buffer_size {
            bail!("{label} buffer of {:.1} MiB exceeds the device's storage binding limit (use a smaller image or fewer techniques)", bytes as f64 / 1048576.0);
        }
        Ok(self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }))
    }

    /// Bytes of the per-pixel buffers a render allocates: (sums, solved).
    /// Heuristic methods (and single techniques) keep only RGB + count per
    /// pixel: no A, b, ΣW and no solved buffer (a 16-byte placeholder binding).
    pub fn per_pixel_bytes(settings: &Settings) -> Result<(u64, u64)> {
        super::tiles::per_pixel_bytes(settings)
    }

    /// Start a render with the kernel specialised for it.
    pub fn start(&self, settings: &Settings) -> Result<RenderJob<'_, 'a>> {
        self.start_with_variant(settings, self.variant(settings))
    }

    /// The kernel plan of a render (`gpu::plan::choose`) on this renderer's
    /// device, pipelines and scene buffers.
    pub fn plan(&self, settings: &Settings) -> KernelPlan {
        let adapter = plan::Adapter { float_atomics: self.pipelines.sample.mode == AtomicMode::Float, ..self.gpu.plan_adapter() };
        plan::choose(&adapter, &self.buffers.memory, self.buffers.baked.as_ref().map(|b| b.key), self.scene, settings, &self.gpu.tuning)
    }

    /// The kernel variant `start` uses (`plan(settings).variant`).
    pub fn variant(&self, settings: &Settings) -> Variant {
        self.plan(settings).variant
    }

    /// Start a render: allocates the per-pixel buffers, no samples yet.
    /// `variant` must cover what the render needs (e.g. `Variant::GENERAL`);
    /// its `packed` is taken from the scene's buffers.
    pub fn start_with_variant(&self, settings: &Settings, variant: Variant) -> Result<RenderJob<'_, 'a>> {
        self.start_tile(settings, variant, Tile::whole(settings))
    }

    /// The largest per-pixel buffer a render may allocate on this device.
    pub fn buffer_limit(&self) -> u64 {
        self.gpu.limits.max_storage_buffer_binding_size.min(self.gpu.limits.max_buffer_size)
    }

    /// The tiles `render_tiled` uses (`tiles` with this device's limit).
    pub fn tiles(&self, settings: &Settings, forced: Option<(u32, u32)>) -> Result<Vec<Tile>> {
        tiles(settings, self.buffer_limit(), forced)
    }

    /// Start the render of one tile of `settings`' image: its buffers hold
    /// the tile's pixels; its camera rays and random numbers are the whole
    /// image's. The job's `settings` are the tile's size.
    pub fn start_tile(&self, settings: &Settings, variant: Variant, tile: Tile) -> Result<RenderJob<'_, 'a>> {
        settings.validate()?;
        if tile.width == 0 || tile.height == 0 || tile.x + tile.width > settings.width || tile.y + tile.height > settings.height {
            bail!("tile {tile:?} is not inside the {}x{} image", settings.width, settings.height);
        }
        let image = settings;
        let settings = &Settings { width: tile.width, height: tile.height, ..settings.clone() };
        // Packed arrays are a property of the scene's buffers, not of what the kernel computes.
        let variant = Variant { packed: self.buffers.memory.packed, ..variant };
        let set = settings.technique_set()?;
        let estimator = settings.estimator();
        if !variant.covers(&plan::features(self.scene, settings)) {
            bail!("kernel variant {variant} cannot run this render");
        }
        if variant.uniform.is_some() && variant.uniform != self.buffers.uniform() {
            bail!("kernel variant {variant} expects other uniform scene arrays than this scene's");
        }
        let n = set.len();
        let layout = PixelLayout::of(settings)?;
        let stride = layout.sums_stride();
        let (sums_bytes, solved_bytes) = Self::per_pixel_bytes(settings)?;
        let sums = self.storage("sums", sums_bytes / 4)?;
        let solved = self.storage("solved", solved_bytes / 4)?;
        // Adaptive allocation: the pilot's kernel sums the menu's moments,
        // the one after it reads each pixel's counts (src/render/allocation.rs).
        let (sample, allocation) = match &settings.allocation {
            Allocation::Fixed => (self.pipelines.sample.bindings(self.gpu, variant, &self.buffers, &sums, &solved)?, None),
            Allocation::Adaptive { tile, pilot_spp, costs, min_gain } => {
                // Both read each pixel's counts; the first also sums the moments
                // until the last choice (the pilot's counts: `mis::allocation::pilot_counts`).
                let free = Variant { techniques: variant.techniques.map(|f| FixedSet { counts: None, ..f }), ..variant };
                let pilot = self.pipelines.sample.bindings(self.gpu, free.with(Feature::Pilot, true), &self.buffers, &sums, &solved)?;
                let main = self.pipelines.sample.bindings(self.gpu, free, &self.buffers, &sums, &solved)?;
                // Every pixel starts with the pilot's counts (the set's, at least 2 each at vertex 1,
                // for its first `settings::pair_points` camera samples: `RenderJob::end_pairs`).
                let mut init = vec![0.0f32; settings.width as usize * settings.height as usize * layout.solved_stride()];
                // (Vertex 1's: the camera moments need its pairs; deeper vertices draw the set's.)
                let c = crate::mis::allocation::pilot_counts(&set.sample_counts());
                let word = crate::pixel_layout::vertex_counts_word(&c, &set.sample_counts());
                layout.put_counts(&mut init, |_| word);
                self.gpu.queue.write_buffer(&solved, 0, bytemuck::cast_slice(&init));
                (pilot, Some(AllocationState::new(*tile, *pilot_spp, costs.clone(), *min_gain, main)))
            }
        };
        let mut base = params(
            self.scene,
            &self.selection.grid,
            image.width,
            image.height,
            settings.seed,
            &set,
            settings.method.weighting(),
            &layout,
            self.buffers.n_emitters,
        );
        base.tile = [tile.x, tile.y, image.width, image.height];
        base.width = tile.width;
        base.height = tile.height;
        base.rows = tile.height;
        let sp = SolveParams {
            width: settings.width,
            height: settings.height,
            n: n as u32,
            stride: stride as u32,
            counts: base.count,
            path: [base.path[1], base.path[2], base.path[3], !settings.path.is_direct() as u32],
            solved_stride: base.solved_stride,
            alloc: layout.allocated_sums().unwrap_or(0) as u32,
            _pad: [0; 2],
        };
        let solve = self.pipelines.solve.bindings(self.gpu, sp, &sums, &solved)?;
        let spi = plan::spp_per_invocation(self.gpu.info.device_type);
        Ok(RenderJob {
            r: self,
            settings: settings.clone(),
            set,
            estimator,
            layout,
            sums,
            solved,
            sample,
            solve,
            solve_params: sp,
            base,
            spp_done: 0,
            wall_seconds: 0.0,
            timer: None,
            pass_seconds: 0.0,
            band_row: 0,
            spi,
            counts: DispatchCounts::default(),
            allocation,
        })
    }

    /// Staging buffers kept for readbacks (one per size read so far).
    pub fn readback_buffers(&self) -> usize {
        self.staging.lock().map_or(0, |k| k.len())
    }
}

impl Renderer<'_> {
    /// Render `settings.spp` samples and return the image and the seconds
    /// taken, in tiles when the image's buffers do not fit the device.
    pub fn render(&self, settings: &Settings, progress: &mut dyn FnMut(u32, u32)) -> Result<(Image, f64)> {
        self.render_tiled(settings, None, progress)
    }

    /// `render` in the tiles `tiles(settings, forced)` gives, one after the
    /// other; `progress` counts camera samples of every tile (done, total).
    pub fn render_tiled(&self, settings: &Settings, forced: Option<(u32, u32)>, progress: &mut dyn FnMut(u32, u32)) -> Result<(Image, f64)> {
        self.render_tiles(settings, forced, progress, &mut |_, _| Ok(()))
    }

    /// `render_tiled`, handing each tile's finished job to `visit` (its AOV
    /// layers, its sums) before the next tile starts; the seconds returned
    /// leave out the time `visit` takes.
    pub fn render_tiles(
        &self,
        settings: &Settings,
        forced: Option<(u32, u32)>,
        progress: &mut dyn FnMut(u32, u32),
        visit: &mut dyn FnMut(Tile, &RenderJob) -> Result<()>,
    ) -> Result<(Image, f64)> {
        let mut go_on = |d, t| {
            progress(d, t);
            Ok(())
        };
        self.render_tiles_until(settings, forced, &mut go_on, visit)
    }

    /// `render_tiles` for a time budget: camera samples in batches until
    /// `seconds` of sampling (after the warm-up) have passed or
    /// `settings.spp` are in: batches double (so the rate is measured on at
    /// least half the samples) up to what the rate so far fits in the time
    /// left; the image in one tile only. Stopped by the first error
    /// `progress` (seconds so far, spp so far) returns. The spp reached is the
    /// job's `spp_done` (what `visit` sees, what the image holds).
    pub fn render_seconds(
        &self,
        settings: &Settings,
        forced: Option<(u32, u32)>,
        seconds: f64,
        progress: &mut dyn FnMut(f64, u32) -> Result<()>,
        visit: &mut dyn FnMut(Tile, &RenderJob) -> Result<()>,
    ) -> Result<(Image, f64, u32)> {
        let tiles = self.tiles(settings, forced)?;
        if tiles != [Tile::whole(settings)] {
            bail!("--seconds renders the image as one tile; this one takes {} (give --spp instead, or a smaller image)", tiles.len());
        }
        self.render_whole(settings, visit, &mut |p, t0| {
            let mut elapsed = 0.0;
            while p.spp_done < settings.spp {
                let k = if p.spp_done == 0 {
                    1
                } else {
                    // What fits in the time left at the rate so far; none when less than a sample does.
                    let fits = (seconds - elapsed) * p.spp_done as f64 / elapsed.max(1e-9);
                    fits.floor().clamp(0.0, p.spp_done.min(p.batch_spp()) as f64) as u32
                };
                let k = k.min(settings.spp - p.spp_done);
                if k == 0 {
                    break;
                }
                p.step(k)?;
                elapsed = t0.elapsed().as_secs_f64();
                progress(elapsed, p.spp_done)?;
            }
            Ok(())
        })
    }

    /// The image as one tile: the job started and warmed up, `sample` run
    /// on it (with the time its sampling started), the image solved; the
    /// seconds from the warm-up's end to the image, and the spp done.
    fn render_whole(
        &self,
        settings: &Settings,
        visit: &mut dyn FnMut(Tile, &RenderJob) -> Result<()>,
        sample: &mut dyn FnMut(&mut RenderJob, Instant) -> Result<()>,
    ) -> Result<(Image, f64, u32)> {
        let mut p = self.start(settings)?;
        p.warm_up()?;
        let t0 = Instant::now();
        sample(&mut p, t0)?;
        let img = p.image()?;
        let secs = t0.elapsed().as_secs_f64();
        visit(Tile::whole(settings), &p)?;
        Ok((img, secs, p.spp_done))
    }

    /// `render_tiles`, stopped by the first error `progress` returns.
    pub fn render_tiles_until(
        &self,
        settings: &Settings,
        forced: Option<(u32, u32)>,
        progress: &mut dyn FnMut(u32, u32) -> Result<()>,
        visit: &mut dyn FnMut(Tile, &RenderJob) -> Result<()>,
    ) -> Result<(Image, f64)> {
        let tiles = self.tiles(settings, forced)?;
        if tiles == [Tile::whole(settings)] {
            let (img, secs, _) = self.render_whole(settings, visit, &mut |p, _| p.finish_until(progress))?;
            return Ok((img, secs));
        }
        let (w, n) = (settings.width as usize, tiles.len() as u32);
        let what = format!("the {}x{} image", settings.width, settings.height);
        let mut img =
            Image { width: settings.width, height: settings.height, pixels: crate::util::alloc::try_filled(w * settings.height as usize, [0.0; 3], &what)? };
        let mut secs = 0.0;
        for (k, t) in tiles.iter().enumerate() {
            let local = Settings { width: t.width, height: t.height, ..settings.clone() };
            let mut p = self.start_tile(settings, self.variant(&local), *t)?;
            p.warm_up()?;
            let t0 = Instant::now();
            let spp = settings.spp;
            p.finish_until(&mut |d, _| progress(k as u32 * spp + d, n * spp))?;
            let part = p.image()?;
            secs += t0.elapsed().as_secs_f64();
            t.blit(&mut img.pixels, settings.width, &part.pixels);
            visit(*t, &p)?;
        }
        Ok((img, secs))
    }
}

/// One render in progress.
pub struct RenderJob<'r, 'a> {
    pub(super) r: &'r Renderer<'a>,
    pub settings: Settings,
    pub set: TechniqueSet,
    pub estimator: Estimator,
    /// Strides and offsets of this render's buffers.
    pub layout: PixelLayout,
    pub(super) sums: wgpu::Buffer,
    pub(super) solved: wgpu::Buffer,
    pub(super) sample: SampleBindings,
    pub(super) solve: SolveBindings,
    pub(super) solve_params: SolveParams,
    pub(super) base: Params,
    pub spp_done: u32,
    /// Wall seconds of `step` (submit and wait).
    pub wall_seconds: f64,
    pub(super) timer: Option<PassTimer>,
    /// With GPU timing on: summed timestamp durations of every pass `step` ran.
    pub pass_seconds: f64,
    /// `step_band`: first row of the next band (0 between full samples).
    pub(super) band_row: u32,
    /// Camera samples one invocation takes when a dispatch has enough.
    pub(super) spi: u32,
    /// What `step` and `step_band` submitted so far (the speed guard of
    /// tests/suite/speed_guard.rs counts them).
    pub counts: DispatchCounts,
    /// Adaptive allocation's state (None: fixed; src/render/allocation.rs).
    pub(super) allocation: Option<AllocationState>,
}

/// An adaptive render's allocation: its plan, the kernel that runs after
/// the pilot, and what the tiles chose.
pub struct AllocationState {
    pub tile: u32,
    pub costs: crate::settings::AllocationCosts,
    /// The costs the choice used (measured or given): the camera sample's, each technique sample's.
    pub used_costs: Option<(f64, Vec<f64>)>,
    /// The least predicted gain a choice is taken at (`image_choice::choose_or_keep`).
    pub min_gain: f64,
    /// The last choice's predicted gain over the set's counts, and whether
    /// it kept them (`RenderJob::allocation_gain`).
    pub(super) last_gain: Option<(Option<f64>, bool)>,
    /// The kernel without the moments, taken at the last choice.
    pub(super) after_pilot: Option<crate::gpu::SampleBindings>,
    /// The camera samples per pixel after which the tiles choose, still to
    /// come (`settings::choice_points`: P, 4P).
    pub(super) choices_at: Vec<u32>,
    /// The camera sample from which the pilot draws the set's counts at
    /// vertex 1 instead of its pairs (`settings::pair_points`; None when
    /// the pairs last the whole pilot), and whether that switch is done.
    pub(super) pairs_until: Option<u32>,
    pub(super) pairs_ended: bool,
    /// Every choice so far: the camera sample it took effect from and each
    /// tile's counts, row-major over the tiles the job's pixels touch
    /// (`RenderJob::allocation_choices`: the last).
    pub(super) history: Vec<(u32, Vec<TileChoice>)>,
}

impl AllocationState {
    pub(super) fn new(
        tile: u32,
        pilot_spp: u32,
        costs: crate::settings::AllocationCosts,
        min_gain: f64,
        after_pilot: crate::gpu::SampleBindings,
    ) -> AllocationState {
        AllocationState {
            tile,
            costs,
            used_costs: None,
            min_gain,
            last_gain: None,
            after_pilot: Some(after_pilot),
            choices_at: crate::settings::choice_points(pilot_spp),
            pairs_until: Some(crate::settings::pair_points(pilot_spp)).filter(|&q| q < pilot_spp),
            pairs_ended: false,
            history: Vec::new(),
        }
    }

    /// The camera sample at which the pilot's pairs end, while they have not.
    pub(super) fn pairs_pending(&self) -> Option<u32> {
        self.pairs_until.filter(|_| !self.pairs_ended)
    }
}

/// One tile's choice.
#[derive(Clone, Debug, PartialEq)]
pub struct TileChoice {
    /// The tile's column and row in the image (tiles of `tile` pixels).
    pub tile: (u32, u32),
    /// Its counts at vertex 1 (the set's when no menu entry could be judged).
    pub counts: Vec<u32>,
    /// Paths: its deeper vertices' counts (empty for direct light).
    pub deeper: Vec<u32>,
}

impl TileChoice {
    /// The tile's counts at vertex k (1-based).
    pub fn at(&self, k: u32) -> &[u32] {
        if k <= 1 || self.deeper.is_empty() {
            &self.counts
        } else {
            &self.deeper
        }
    }

    /// The pixels' counts word (`pixel_layout::vertex_counts_word`).
    pub fn word(&self) -> u32 {
        crate::pixel_layout::vertex_counts_word(&self.counts, &self.deeper)
    }
}

/// Sample and solve dispatches, submits and waits of a render's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DispatchCounts {
    pub sample_dispatches: u32,
    pub solve_dispatches: u32,
    pub submits: u32,
    pub waits: u32,
}

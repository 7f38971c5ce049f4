//! The renderer: a scene's GPU state (`Renderer`) and its render jobs
//! (`RenderJob`): iterations add camera samples into per-pixel GPU sums; the
//! solve pass turns optimal-MIS sums into α and F; only `image()` reads back.
//! An image whose per-pixel buffers do not fit the device renders in tiles
//! (`tiles`), each a small render of its pixels with the whole image's
//! camera and random numbers, so the result is the untiled image.

use crate::gpu::layout::{solved_stride, sums_stride_aov, SUM_COUNT};
use crate::gpu::plan::{self, max_slices, KernelPlan, TARGET_INVOCATIONS};
use crate::gpu::{
    params, AtomicMode, GpuContext, Params, PassTimer, Pipelines, SampleBindings, SceneBuffers, SolveBindings, SolveParams, Variant, PARAM_SLOTS,
};
use crate::mis::selection::LightSelection;
use crate::mis::TechniqueSet;
use crate::reference::training::{train_default, TrainingStats};
use crate::scene::Scene;
use crate::settings::{Estimator, Settings};
use crate::util::image::Image;
use anyhow::{anyhow, bail, Result};
use std::time::Instant;

/// A rectangle of an image's pixels: first column and row, size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Tile {
    pub fn whole(settings: &Settings) -> Tile {
        Tile { x: 0, y: 0, width: settings.width, height: settings.height }
    }

    /// Copy the tile's row-major `part` into its place in `image`, an
    /// `image_width`-wide row-major array.
    pub fn blit<T: Copy>(&self, image: &mut [T], image_width: u32, part: &[T]) {
        let (w, tw) = (image_width as usize, self.width as usize);
        for row in 0..self.height as usize {
            let dst = (self.y as usize + row) * w + self.x as usize;
            image[dst..dst + tw].copy_from_slice(&part[row * tw..(row + 1) * tw]);
        }
    }
}

/// Bytes per pixel of a render's largest per-pixel buffer (sums, or the
/// solved buffer when it is more than its 16-byte placeholder): what one
/// binding must hold per pixel of a tile.
fn binding_bytes_per_pixel(settings: &Settings) -> Result<u64> {
    let one = Settings { width: 1, height: 1, ..settings.clone() };
    let (s1, v1) = Renderer::per_pixel_bytes(&one)?;
    Ok(s1.max(if v1 > 16 { v1 } else { 0 }).max(1))
}

/// The tiles of a render, row-major: `forced` (width × height, clipped at
/// the image's edges) or else the whole image when its per-pixel buffers
/// (each of `Renderer::per_pixel_bytes`) fit in `limit` bytes, else bands of
/// as many full rows as fit, else pieces of one row.
pub fn tiles(settings: &Settings, limit: u64, forced: Option<(u32, u32)>) -> Result<Vec<Tile>> {
    let (w, h) = (settings.width, settings.height);
    let per_pixel = binding_bytes_per_pixel(settings)?;
    let (tw, th) = match forced {
        Some((tw, th)) => {
            if tw == 0 || th == 0 {
                bail!("--tile {tw}x{th}: a tile needs at least one pixel");
            }
            if tw as u64 * th as u64 * per_pixel > limit {
                bail!(
                    "--tile {tw}x{th}: its buffers need {:.1} MiB, the device binds at most {:.1} MiB",
                    (tw as u64 * th as u64 * per_pixel) as f64 / 1048576.0,
                    limit as f64 / 1048576.0
                );
            }
            (tw.min(w), th.min(h))
        }
        None => {
            let fit = (limit / per_pixel).max(1);
            if fit >= w as u64 * h as u64 {
                (w, h)
            } else if fit >= w as u64 {
                (w, (fit / w as u64) as u32)
            } else {
                (fit as u32, 1)
            }
        }
    };
    let mut out = Vec::new();
    for y in (0..h).step_by(th as usize) {
        for x in (0..w).step_by(tw as usize) {
            out.push(Tile { x, y, width: tw.min(w - x), height: th.min(h - y) });
        }
    }
    Ok(out)
}

/// The largest image of `settings`' aspect whose per-pixel buffers fit
/// `limit` bytes in one piece (at least 1×1).
pub fn largest_untiled(settings: &Settings, limit: u64) -> Result<(u32, u32)> {
    let per_pixel = binding_bytes_per_pixel(settings)?;
    let (w, h) = (settings.width as f64, settings.height as f64);
    let scale = ((limit / per_pixel) as f64 / (w * h)).sqrt().min(1.0);
    let mut fit = (((w * scale) as u32).max(1), ((h * scale) as u32).max(1));
    while fit.0 as u64 * fit.1 as u64 * per_pixel > limit && fit.0.max(fit.1) > 1 {
        fit = ((fit.0 - 1).max(1), (fit.1 - 1).max(1));
    }
    Ok(fit)
}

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
    staging: std::sync::Mutex<Vec<wgpu::Buffer>>,
}

impl<'a> Renderer<'a> {
    /// The renderer of `scene` with its light selection trained from the
    /// camera (`reference::training::train_default`).
    pub fn new(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene) -> Result<Renderer<'a>> {
        Self::with_tuning(gpu, pipelines, scene, &gpu.tuning)
    }

    /// The renderer of `settings`' renders of `scene`: trained from the
    /// camera when a technique uses the trained selection, else untrained
    /// (no training time).
    pub fn for_settings(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, settings: &Settings) -> Result<Renderer<'a>> {
        if settings.technique_set()?.uses_trained_selection() {
            Self::new(gpu, pipelines, scene)
        } else {
            Self::with_selection(gpu, pipelines, scene, LightSelection::untrained(scene))
        }
    }

    /// The renderer of `scene` with a given selection (no training).
    pub fn with_selection(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, selection: LightSelection) -> Result<Renderer<'a>> {
        Self::build(gpu, pipelines, scene, selection, TrainingStats::default(), &gpu.tuning)
    }

    /// The renderer of `scene` with other overrides of its scene memory and
    /// tracing than the context's (`--tracing`, tests).
    pub fn with_tuning(gpu: &'a GpuContext, pipelines: &'a Pipelines, scene: &'a Scene, tuning: &plan::Tuning) -> Result<Renderer<'a>> {
        let (selection, training) = train_default(scene);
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
        Ok(Renderer { gpu, scene, selection, training, buffers, pipelines, staging: Default::default() })
    }

    /// Seconds the light-selection training took (0 for a given selection):
    /// part of the render time of methods that use a trained technique.
    pub fn training_seconds(&self, settings: &Settings) -> f64 {
        if settings.technique_set().is_ok_and(|set| set.uses_trained_selection()) {
            self.training.seconds
        } else {
            0.0
        }
    }

    fn storage(&self, label: &str, floats: u64) -> Result<wgpu::Buffer> {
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
        let set = settings.technique_set()?;
        let e = settings.estimator();
        let px = settings.width as u64 * settings.height as u64;
        let sums = px * sums_stride_aov(e, set.len(), settings.aov) as u64 * 4;
        let solved = if e == Estimator::Heuristic { 16 } else { px * solved_stride(set.len()) as u64 * 4 };
        Ok((sums, solved))
    }

    /// Start a render with the kernel specialised for it.
    pub fn start(&self, settings: &Settings) -> Result<RenderJob<'_, 'a>> {
        self.start_with_variant(settings, self.variant(settings))
    }

    /// The kernel plan of a render (`gpu::plan::choose`) on this renderer's
    /// device, pipelines and scene buffers.
    pub fn plan(&self, settings: &Settings) -> KernelPlan {
        let adapter = plan::Adapter { float_atomics: self.pipelines.sample.mode == AtomicMode::Float, ..self.gpu.plan_adapter() };
        let tracing = match (&self.buffers.baked, &self.buffers.ray_query) {
            (Some(_), _) => plan::Tracing::Kernel,
            (None, Some(_)) => plan::Tracing::RayQuery,
            (None, None) => plan::Tracing::Bvh,
        };
        let memory = plan::SceneMemory { uniform: self.buffers.uniform, tracing };
        plan::choose(&adapter, &memory, self.buffers.baked.as_ref().map(|b| b.key), self.scene, settings, &self.gpu.tuning)
    }

    /// The kernel variant `start` uses (`plan(settings).variant`).
    pub fn variant(&self, settings: &Settings) -> Variant {
        self.plan(settings).variant
    }

    /// Start a render: allocates the per-pixel buffers, no samples yet.
    /// `variant` must cover what the render needs (e.g. `Variant::GENERAL`).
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
        let set = settings.technique_set()?;
        let estimator = settings.estimator();
        if !variant.covers(&plan::features(self.scene, settings)) {
            bail!("kernel variant {variant} cannot run this render");
        }
        if variant.uniform.is_some() && variant.uniform != self.buffers.uniform {
            bail!("kernel variant {variant} expects other uniform scene arrays than this scene's");
        }
        let n = set.len();
        let stride = sums_stride_aov(estimator, n, settings.aov);
        let (sums_bytes, solved_bytes) = Self::per_pixel_bytes(settings)?;
        let sums = self.storage("sums", sums_bytes / 4)?;
        let solved = self.storage("solved", solved_bytes / 4)?;
        let sample = self.pipelines.sample.bindings(self.gpu, variant, &self.buffers, &sums, &solved)?;
        let mut base = params(
            self.scene,
            &self.selection.grid,
            image.width,
            image.height,
            settings.seed,
            &set,
            settings.method.weighting(),
            estimator,
            settings.aov,
            self.buffers.n_emitters,
        );
        base.tile = [tile.x, tile.y, image.width, image.height];
        base.width = tile.width;
        base.height = tile.height;
        base.rows = tile.height;
        let sp = SolveParams { width: settings.width, height: settings.height, n: n as u32, stride: stride as u32, counts: base.count };
        let solve = self.pipelines.solve.bindings(self.gpu, sp, &sums, &solved)?;
        let spi = plan::spp_per_invocation(self.gpu.info.device_type);
        Ok(RenderJob {
            r: self,
            settings: settings.clone(),
            set,
            estimator,
            sums,
            solved,
            sample,
            solve,
            base,
            spp_done: 0,
            solved_at: 0,
            wall_seconds: 0.0,
            timer: None,
            pass_seconds: 0.0,
            band_row: 0,
            spi,
        })
    }

    /// Staging buffers kept for readbacks (one per size read so far).
    pub fn readback_buffers(&self) -> usize {
        self.staging.lock().map_or(0, |k| k.len())
    }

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
        let tiles = self.tiles(settings, forced)?;
        let t0 = Instant::now();
        if tiles == [Tile::whole(settings)] {
            let mut p = self.start(settings)?;
            p.finish(progress)?;
            let img = p.image()?;
            let secs = t0.elapsed().as_secs_f64();
            visit(tiles[0], &p)?;
            return Ok((img, secs));
        }
        let (w, n) = (settings.width as usize, tiles.len() as u32);
        let mut img = Image { width: settings.width, height: settings.height, pixels: vec![[0.0; 3]; w * settings.height as usize] };
        let mut visiting = 0.0;
        for (k, t) in tiles.iter().enumerate() {
            let local = Settings { width: t.width, height: t.height, ..settings.clone() };
            let mut p = self.start_tile(settings, self.variant(&local), *t)?;
            let spp = settings.spp;
            p.finish(&mut |d, _| progress(k as u32 * spp + d, n * spp))?;
            let part = p.image()?;
            t.blit(&mut img.pixels, settings.width, &part.pixels);
            let v0 = Instant::now();
            visit(*t, &p)?;
            visiting += v0.elapsed().as_secs_f64();
        }
        Ok((img, t0.elapsed().as_secs_f64() - visiting))
    }
}

/// One render in progress.
pub struct RenderJob<'r, 'a> {
    r: &'r Renderer<'a>,
    pub settings: Settings,
    pub set: TechniqueSet,
    pub estimator: Estimator,
    sums: wgpu::Buffer,
    solved: wgpu::Buffer,
    sample: SampleBindings,
    solve: SolveBindings,
    base: Params,
    pub spp_done: u32,
    /// spp at the last solve.
    solved_at: u32,
    /// Wall seconds of `step` (submit and wait).
    pub wall_seconds: f64,
    timer: Option<PassTimer>,
    /// With GPU timing on: summed timestamp durations of every pass `step` ran.
    pub pass_seconds: f64,
    /// `step_band`: first row of the next band (0 between full samples).
    band_row: u32,
    /// Camera samples one invocation takes when a dispatch has enough.
    spi: u32,
}

impl RenderJob<'_, '_> {
    fn pixels(&self) -> u64 {
        self.settings.width as u64 * self.settings.height as u64
    }

    /// Override the camera samples per invocation (at least 1): a tuning
    /// and test knob (e.g. to split a pixel over several invocations, which
    /// the atomic sums allow).
    pub fn set_spp_per_invocation(&mut self, spp: u32) {
        self.spi = spp.max(1);
    }

    /// Camera samples per pixel in one dispatch (at most 64, or one
    /// invocation's samples when that is more).
    pub fn dispatch_spp(&self) -> u32 {
        ((TARGET_INVOCATIONS * self.spi as u64 / self.pixels().max(1)) as u32).clamp(1, self.spi.max(64))
    }

    /// Samples per submit (several dispatches batched).
    pub fn batch_spp(&self) -> u32 {
        self.dispatch_spp() * 8
    }

    /// Step in submit-sized batches until `settings.spp` samples are in,
    /// reporting (done, total) after each batch.
    pub fn finish(&mut self, progress: &mut dyn FnMut(u32, u32)) -> Result<()> {
        let total = self.settings.spp;
        while self.spp_done < total {
            let k = (total - self.spp_done).min(self.batch_spp());
            self.step(k)?;
            progress(self.spp_done, total);
        }
        Ok(())
    }

    /// Time every pass of `step` with timestamp queries (into `pass_seconds`).
    /// False when the adapter has no TIMESTAMP_QUERY (then only wall time).
    pub fn enable_gpu_timing(&mut self) -> bool {
        if self.timer.is_none() {
            self.timer = PassTimer::new(self.r.gpu, 2 * PARAM_SLOTS as u32);
        }
        self.timer.is_some()
    }

    /// Seconds of one solve pass (what the direct optimal estimator adds to
    /// produce an image): GPU timestamps when timing is on, else wall time.
    pub fn solve_seconds(&self) -> Result<f64> {
        if self.estimator == Estimator::Heuristic {
            return Ok(0.0);
        }
        match &self.timer {
            None => self.time_solve(),
            Some(t) => self.timed_solve(t),
        }
    }

    /// Add `spp` camera samples per pixel and wait for them. The progressive
    /// estimator re-solves α every `update_step` spp, between dispatches.
    pub fn step(&mut self, spp: u32) -> Result<()> {
        if self.band_row > 0 {
            bail!("step while a banded sample is incomplete");
        }
        let gpu = self.r.gpu;
        let pl = self.r.pipelines;
        let t0 = Instant::now();
        // Sums without atomics need one invocation per pixel.
        let max_slices = if self.sample.variant.owned_pixels { 1 } else { max_slices(self.pixels()) };
        let target = self.spp_done + spp;
        while self.spp_done < target {
            let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sample pass") });
            let mut slot = 0usize;
            while self.spp_done < target && (slot as u64) < PARAM_SLOTS && self.timer.as_ref().is_none_or(|t| t.has_room()) {
                let mut n = (target - self.spp_done).min(self.dispatch_spp());
                if self.estimator == Estimator::Progressive {
                    // Never let one dispatch span an α update.
                    let k = self.settings.update_step;
                    let next = (self.solved_at / k + 1) * k;
                    n = n.min(next - self.spp_done);
                }
                let slices = (n / self.spi).clamp(1, max_slices);
                let per = n / slices;
                let mut p = self.base;
                p.sample_base = self.spp_done;
                p.spp = per;
                p.slices = slices;
                pl.sample.write_params(gpu, &self.sample, slot, &p);
                pl.sample.encode(&mut enc, &self.sample, slot, &p, self.timer.as_ref().and_then(|t| t.writes()));
                slot += 1;
                self.spp_done += per * slices;
                if self.estimator == Estimator::Progressive && self.spp_done.is_multiple_of(self.settings.update_step) {
                    pl.solve.encode(&mut enc, &self.solve, self.timer.as_ref().and_then(|t| t.writes()));
                    self.solved_at = self.spp_done;
                }
            }
            if let Some(t) = &self.timer {
                t.resolve(&mut enc);
            }
            gpu.queue.submit([enc.finish()]);
            if let Some(t) = &self.timer {
                self.pass_seconds += t.collect(gpu)?;
            }
        }
        gpu.wait()?;
        self.wall_seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Render from another camera (before the first sample: the sums of one
    /// render must come from one camera).
    pub fn set_camera(&mut self, camera: &crate::scene::Camera) -> Result<()> {
        if self.spp_done > 0 || self.band_row > 0 {
            bail!("set_camera after samples were taken");
        }
        crate::gpu::set_camera(&mut self.base, camera);
        Ok(())
    }

    /// Add one camera sample to the next `rows` rows and wait: the viewer
    /// renders a big image in bands so a frame stays short. Returns true when
    /// the band completed a full sample of the image (`spp_done` grew).
    /// No band of a camera sample is pending (`step` may run).
    pub fn at_sample_boundary(&self) -> bool {
        self.band_row == 0
    }

    pub fn step_band(&mut self, rows: u32) -> Result<bool> {
        let gpu = self.r.gpu;
        let pl = self.r.pipelines;
        let t0 = Instant::now();
        let h = self.settings.height;
        let rows = rows.clamp(1, h - self.band_row);
        let mut p = self.base;
        p.sample_base = self.spp_done;
        p.spp = 1;
        p.slices = 1;
        p.row0 = self.band_row;
        p.rows = rows;
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sample band") });
        pl.sample.write_params(gpu, &self.sample, 0, &p);
        pl.sample.encode(&mut enc, &self.sample, 0, &p, None);
        self.band_row += rows;
        let full = self.band_row >= h;
        if full {
            self.band_row = 0;
            self.spp_done += 1;
            if self.estimator == Estimator::Progressive && self.spp_done.is_multiple_of(self.settings.update_step) {
                pl.solve.encode(&mut enc, &self.solve, None);
                self.solved_at = self.spp_done;
            }
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        self.wall_seconds += t0.elapsed().as_secs_f64();
        Ok(full)
    }

    /// Run the solve pass alone and wait: wall seconds (submit + wait).
    pub fn time_solve(&self) -> Result<f64> {
        let gpu = self.r.gpu;
        let t0 = Instant::now();
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("solve") });
        self.r.pipelines.solve.encode(&mut enc, &self.solve, None);
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        Ok(t0.elapsed().as_secs_f64())
    }

    /// GPU time (timestamp queries) of one sample dispatch of `spp` camera
    /// samples per pixel and of one solve pass, in milliseconds; None when
    /// the adapter has no TIMESTAMP_QUERY. The samples are added to the render.
    pub fn timed_passes(&mut self, spp: u32) -> Result<Option<(f64, f64)>> {
        let gpu = self.r.gpu;
        let Some(t) = PassTimer::new(gpu, 1).filter(|_| spp > 0) else { return Ok(None) };
        let pl = self.r.pipelines;
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("timed") });
        let mut p = self.base;
        p.sample_base = self.spp_done;
        p.spp = spp;
        p.slices = 1;
        pl.sample.write_params(gpu, &self.sample, 0, &p);
        pl.sample.encode(&mut enc, &self.sample, 0, &p, t.writes());
        t.resolve(&mut enc);
        gpu.queue.submit([enc.finish()]);
        let sample = t.collect(gpu)?;
        self.spp_done += spp;
        let solve = if self.estimator != Estimator::Heuristic { self.timed_solve(&t)? } else { 0.0 };
        Ok(Some((sample * 1e3, solve * 1e3)))
    }

    /// One solve pass timed by `t` (GPU seconds).
    fn timed_solve(&self, t: &PassTimer) -> Result<f64> {
        let gpu = self.r.gpu;
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("timed solve") });
        self.r.pipelines.solve.encode(&mut enc, &self.solve, t.writes());
        t.resolve(&mut enc);
        gpu.queue.submit([enc.finish()]);
        t.collect(gpu)
    }

    /// Read back a whole buffer as f32.
    fn read(&self, buf: &wgpu::Buffer, pre: Option<&dyn Fn(&mut wgpu::CommandEncoder)>) -> Result<Vec<f32>> {
        self.read_with(buf, pre, |v| v.to_vec())
    }

    /// Read back a whole buffer and hand its f32s to `f`, through a staging
    /// buffer the renderer keeps for later reads of that size: a fresh one
    /// costs its allocation and page faults every time (docs/performance.md, "omis
    /// against Mitsuba 3, and optimal against power").
    fn read_with<T>(&self, buf: &wgpu::Buffer, pre: Option<&dyn Fn(&mut wgpu::CommandEncoder)>, f: impl FnOnce(&[f32]) -> T) -> Result<T> {
        let gpu = self.r.gpu;
        let size = buf.size();
        let mut kept = self.r.staging.lock().map_err(|_| anyhow!("readback buffers poisoned"))?;
        let staging = match kept.iter().find(|b| b.size() == size) {
            Some(b) => b.clone(),
            None => {
                let b = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                // A few sizes (sums, solved, a resized viewer's): the oldest goes.
                if kept.len() >= 4 {
                    kept.remove(0);
                }
                kept.push(b.clone());
                b
            }
        };
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
        if let Some(f) = pre {
            f(&mut enc);
        }
        enc.copy_buffer_to_buffer(buf, 0, &staging, 0, size);
        gpu.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        gpu.wait()?;
        rx.recv().map_err(|_| anyhow!("readback lost"))?.map_err(|e| anyhow!("readback failed: {e}"))?;
        let view = staging.get_mapped_range(..).map_err(|e| anyhow!("readback failed: {e:?}"))?;
        let out = f(bytemuck::cast_slice::<u8, f32>(&view));
        drop(view);
        staging.unmap();
        Ok(out)
    }

    /// Overwrite the per-pixel sums (tests of the solve pass on chosen A, b).
    pub fn write_sums(&self, data: &[f32]) -> Result<()> {
        if (data.len() * 4) as u64 > self.sums.size() {
            bail!("{} sums for a buffer of {} bytes", data.len(), self.sums.size());
        }
        self.r.gpu.queue.write_buffer(&self.sums, 0, bytemuck::cast_slice(data));
        Ok(())
    }

    /// The per-pixel sums (layout in `gpu::layout`; `layout::optimal_sums`
    /// forms a pixel's Σ W and Σ f S).
    pub fn sums(&self) -> Result<Vec<f32>> {
        self.read(&self.sums, None)
    }

    /// Solve (optimal estimators) and read back [F.rgb, cond, α] per pixel.
    pub fn solved(&self) -> Result<Vec<f32>> {
        self.read_solved(true, |v| v.to_vec())
    }

    /// [F.rgb, cond, α] per pixel as the last solve left them (no new solve:
    /// for callers that just ran one, e.g. a timed `solve_seconds`).
    pub fn last_solved(&self) -> Result<Vec<f32>> {
        self.read_solved(false, |v| v.to_vec())
    }

    /// The solved buffer handed to `f`, after a new solve pass when `solve`.
    fn read_solved<T>(&self, solve: bool, f: impl FnOnce(&[f32]) -> T) -> Result<T> {
        let pl = self.r.pipelines;
        let pass = |enc: &mut wgpu::CommandEncoder| pl.solve.encode(enc, &self.solve, None);
        self.read_with(&self.solved, if solve { Some(&pass) } else { None }, f)
    }

    /// `--aov` layers (README "AOV channels"): alpha.<tech>.{R,G,B}, cond.Y,
    /// and with AOV sums technique.<tech>.{R,G,B} and weight.<tech>.Y.
    pub fn aov_layers(&self) -> Result<Vec<(String, Vec<f32>)>> {
        let sums = if self.aov_layers_read_sums() { self.sums()? } else { Vec::new() };
        self.aov_layers_with(&sums)
    }

    /// Whether `aov_layers_with` reads its `sums` (`--aov` sums of an
    /// optimal estimator; the heuristic estimator has no layers).
    pub fn aov_layers_read_sums(&self) -> bool {
        self.settings.aov && self.estimator != Estimator::Heuristic
    }

    /// `aov_layers` from the sums that `sums()` returned (ignored without
    /// `--aov` sums), so a caller that also writes them reads them once. The
    /// layers are formed from the f32 values as read back, the solved
    /// buffer's straight from its mapped view.
    pub fn aov_layers_with(&self, sums: &[f32]) -> Result<Vec<(String, Vec<f32>)>> {
        if self.estimator == Estimator::Heuristic {
            return Ok(Vec::new());
        }
        let px = (self.settings.width * self.settings.height) as usize;
        let st = sums_stride_aov(self.estimator, self.set.len(), true);
        let with_sums = self.settings.aov.then_some((sums, st));
        if let Some((s, st)) = with_sums {
            if s.len() != px * st {
                bail!("{} sums are not the {px} pixels of {st} values of this render", s.len());
            }
        }
        self.read_solved(true, |solved| crate::accum::aov_layers(&self.set, px, solved, with_sums))
    }

    /// The raw sums with the settings that produced them (`--accumulators`).
    pub fn accumulators(&self) -> Result<crate::accum::Accumulators> {
        let mut header = crate::accum::AccumHeader::new(self.r.scene, &self.settings, &self.set);
        header.spp = self.spp_done;
        Ok(crate::accum::Accumulators { header, data: self.sums()?.iter().map(|&v| v as f64).collect() })
    }

    /// The current estimate.
    pub fn image(&self) -> Result<Image> {
        self.image_with(true)
    }

    /// The current estimate; with `solve == false` the direct optimal
    /// estimator's image comes from the last solve (the caller just ran one).
    pub fn image_with(&self, solve: bool) -> Result<Image> {
        let (w, h) = (self.settings.width, self.settings.height);
        let fin = |v: f32| if v.is_finite() { v } else { 0.0 };
        let px = (w * h) as usize;
        let pixels = match self.estimator {
            Estimator::Optimal => {
                let st = solved_stride(self.set.len());
                self.read_solved(solve, |s| (0..px).map(|i| [fin(s[i * st]), fin(s[i * st + 1]), fin(s[i * st + 2])]).collect())?
            }
            e => {
                let st = sums_stride_aov(e, self.set.len(), self.settings.aov);
                let rgb = |s: &[f32]| {
                    (0..px)
                        .map(|i| {
                            let m = s[i * st + SUM_COUNT].max(1.0);
                            [fin(s[i * st] / m), fin(s[i * st + 1] / m), fin(s[i * st + 2] / m)]
                        })
                        .collect()
                };
                self.read_with(&self.sums, None, rgb)?
            }
        };
        Ok(Image { width: w, height: h, pixels })
    }
}

#[cfg(test)]
mod tests {
    use crate::gpu::plan::{max_slices, owned_pixels, TARGET_INVOCATIONS};
    use wgpu::DeviceType;

    /// CPU adapters always own their pixels; GPUs only when the image alone
    /// fills a dispatch (else several invocations share a pixel: atomics).
    #[test]
    fn pixels_are_owned_when_one_slice_suffices() {
        assert!(owned_pixels(DeviceType::Cpu, 1) && owned_pixels(DeviceType::Cpu, 1 << 20));
        assert!(!owned_pixels(DeviceType::DiscreteGpu, 64 * 64));
        assert_eq!(max_slices(TARGET_INVOCATIONS / 2), 2);
        assert!(!owned_pixels(DeviceType::DiscreteGpu, TARGET_INVOCATIONS / 2));
        assert!(owned_pixels(DeviceType::DiscreteGpu, TARGET_INVOCATIONS / 2 + 1) && owned_pixels(DeviceType::IntegratedGpu, 1920 * 1080));
    }
}

//! The progressive renderer used by the CLI (and later the viewer): iterations
//! add camera samples into per-pixel GPU sums; only `image()` reads back.

use crate::gpu::{params, GpuContext, Params, SampleBindings, SamplePass, SceneBuffers, PARAM_SLOTS};
use crate::mis::TechniqueSet;
use crate::scene::Scene;
use crate::settings::Settings;
use anyhow::{anyhow, Result};
use std::time::Instant;

/// A linear RGB image, first row = top.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

/// GPU state for one scene: its buffers and the (shared) pipelines.
pub struct Renderer<'a> {
    pub gpu: &'a GpuContext,
    pub scene: &'a Scene,
    pub buffers: SceneBuffers,
    pub pass: &'a SamplePass,
}

impl<'a> Renderer<'a> {
    pub fn new(gpu: &'a GpuContext, pass: &'a SamplePass, scene: &'a Scene) -> Result<Renderer<'a>> {
        Ok(Renderer { gpu, scene, buffers: SceneBuffers::new(gpu, scene)?, pass })
    }

    /// Start a render: allocates the accumulation buffer, no samples yet.
    pub fn start(&self, settings: &Settings) -> Result<Progressive<'_, 'a>> {
        settings.validate()?;
        let set = settings.technique_set()?;
        let n = settings.width as u64 * settings.height as u64;
        let bytes = n * 16;
        if bytes > self.gpu.limits.max_storage_buffer_binding_size as u64 {
            return Err(anyhow!("image of {}x{} exceeds the device's storage binding limit", settings.width, settings.height));
        }
        let accum = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("accum"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bindings = self.pass.bindings(self.gpu, &self.buffers, &accum);
        let base = params(self.scene, settings.width, settings.height, settings.seed, &set, settings.method.weighting(), self.buffers.n_emitters);
        Ok(Progressive { r: self, settings: settings.clone(), set, accum, bindings, base, spp_done: 0, gpu_seconds: 0.0 })
    }

    /// Render `settings.spp` samples and return the image.
    pub fn render(&self, settings: &Settings, progress: &mut dyn FnMut(u32, u32)) -> Result<(Image, f64)> {
        let mut p = self.start(settings)?;
        let t0 = Instant::now();
        while p.spp_done < settings.spp {
            let k = (settings.spp - p.spp_done).min(p.batch_spp());
            p.step(k)?;
            progress(p.spp_done, settings.spp);
        }
        let secs = t0.elapsed().as_secs_f64();
        Ok((p.image()?, secs))
    }
}

/// One render in progress.
pub struct Progressive<'r, 'a> {
    r: &'r Renderer<'a>,
    pub settings: Settings,
    pub set: TechniqueSet,
    accum: wgpu::Buffer,
    bindings: SampleBindings,
    base: Params,
    pub spp_done: u32,
    pub gpu_seconds: f64,
}

impl Progressive<'_, '_> {
    /// Camera samples per pixel in one dispatch (bounds a dispatch's run time).
    pub fn dispatch_spp(&self) -> u32 {
        let px = self.settings.width as u64 * self.settings.height as u64;
        // ~64k camera samples per dispatch at least, at most 16 spp.
        ((65536 / px.max(1)) as u32).clamp(1, 16)
    }

    /// Samples per submit (several dispatches batched).
    pub fn batch_spp(&self) -> u32 {
        self.dispatch_spp() * 8
    }

    /// Add `spp` camera samples per pixel and wait for them.
    pub fn step(&mut self, spp: u32) -> Result<()> {
        let mut left = spp;
        let per = self.dispatch_spp();
        let t0 = Instant::now();
        while left > 0 {
            let mut batch = Vec::new();
            while left > 0 && (batch.len() as u64) < PARAM_SLOTS {
                let k = left.min(per);
                let mut p = self.base;
                p.sample_base = self.spp_done;
                p.spp = k;
                batch.push(p);
                self.spp_done += k;
                left -= k;
            }
            self.r.pass.dispatch(self.r.gpu, &self.bindings, &batch);
        }
        self.r.gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| anyhow!("GPU wait failed: {e}"))?;
        self.gpu_seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Read back the running mean.
    pub fn image(&self) -> Result<Image> {
        let gpu = self.r.gpu;
        let size = self.accum.size();
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("accum readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
        enc.copy_buffer_to_buffer(&self.accum, 0, &staging, 0, size);
        gpu.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| anyhow!("GPU wait failed: {e}"))?;
        rx.recv().map_err(|_| anyhow!("readback lost"))?.map_err(|e| anyhow!("readback failed: {e}"))?;
        let view = staging.get_mapped_range(..).map_err(|e| anyhow!("readback failed: {e:?}"))?;
        let sums: &[[f32; 4]] = bytemuck::cast_slice(&view);
        let pixels = sums
            .iter()
            .map(|s| {
                let n = s[3].max(1.0);
                let v = [s[0] / n, s[1] / n, s[2] / n];
                // Never hand out a NaN pixel.
                v.map(|c| if c.is_finite() { c } else { 0.0 })
            })
            .collect();
        drop(view);
        staging.unmap();
        Ok(Image { width: self.settings.width, height: self.settings.height, pixels })
    }
}

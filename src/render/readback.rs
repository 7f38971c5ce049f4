//! Reading a render back: its sums, the solve, the image, AOV layers and
//! accumulators, through staging buffers the renderer keeps.

use super::renderer::RenderJob;
use super::tiles::Tile;
use crate::estimator::ImageFrom;
use crate::pixel_layout::SUM_COUNT;
use crate::util::image::Image;
use anyhow::{anyhow, bail, Result};

impl RenderJob<'_, '_> {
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

    /// The per-pixel sums (layout in `pixel_layout`; `layout::optimal_sums`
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
    /// and with AOV sums technique.<tech>.{R,G,B} and weight.<tech>.Y; an
    /// adaptive render adds alloc.<tech>.Y (with or without `--aov`).
    pub fn aov_layers(&self) -> Result<Vec<(String, Vec<f32>)>> {
        let sums = if self.aov_layers_read_sums() { self.sums()? } else { Vec::new() };
        self.aov_layers_with(&sums)
    }

    /// Whether `aov_layers_with` reads its `sums` (`--aov` sums of an
    /// optimal estimator; the heuristic estimator has no layers).
    pub fn aov_layers_read_sums(&self) -> bool {
        self.settings.aov && self.estimator.keeps_systems()
    }

    /// `aov_layers` from the sums that `sums()` returned (ignored without
    /// `--aov` sums), so a caller that also writes them reads them once. The
    /// layers are formed from the f32 values as read back, the solved
    /// buffer's straight from its mapped view.
    pub fn aov_layers_with(&self, sums: &[f32]) -> Result<Vec<(String, Vec<f32>)>> {
        // An adaptive render's allocation map (alloc.<tech>.Y), with or without --aov.
        let alloc = self.allocation_layers();
        if !self.settings.aov || !self.estimator.keeps_systems() {
            return Ok(alloc);
        }
        let px = (self.settings.width * self.settings.height) as usize;
        let st = self.layout.sums_stride();
        let with_sums = self.layout.has_aov().then_some((sums, st));
        if let Some((s, st)) = with_sums {
            if s.len() != px * st {
                bail!("{} sums are not the {px} pixels of {st} values of this render", s.len());
            }
        }
        let mut layers =
            self.read_solved(true, |solved| crate::accum::aov_layers(&self.set, &self.settings.path, self.layout.allocation, px, solved, with_sums))?;
        layers.extend(alloc);
        Ok(layers)
    }

    /// `aov_layers_with(sums)` put in their place `tile` of the whole
    /// image's layers (`image_width` × `image_height`; a layer is added at
    /// its first tile): a tiled render's full-size AOV layers. Nothing
    /// without `--aov`.
    pub fn blit_aov_layers(&self, tile: Tile, sums: &[f32], (image_width, image_height): (u32, u32), layers: &mut Vec<(String, Vec<f32>)>) -> Result<()> {
        if !self.settings.aov && !self.settings.allocation.is_adaptive() {
            return Ok(());
        }
        let px = image_width as usize * image_height as usize;
        for (k, (name, v)) in self.aov_layers_with(sums)?.into_iter().enumerate() {
            if k == layers.len() {
                layers.push((name, vec![0.0; px]));
            }
            tile.blit(&mut layers[k].1, image_width, &v);
        }
        Ok(())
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
        let pixels = match self.estimator.row().image {
            ImageFrom::Solve => {
                let st = self.layout.solved_stride();
                self.read_solved(solve, |s| (0..px).map(|i| [fin(s[i * st]), fin(s[i * st + 1]), fin(s[i * st + 2])]).collect())?
            }
            ImageFrom::MeanOfSamples => {
                let st = self.layout.sums_stride();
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

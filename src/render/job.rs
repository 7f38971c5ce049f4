//! A render in progress: its per-pixel buffers, bindings and dispatches;
//! `step` adds camera samples, the progressive estimator re-solves between
//! them.

use super::renderer::RenderJob;
use crate::gpu::plan::{max_slices, TARGET_INVOCATIONS};
use crate::gpu::{PassTimer, PARAM_SLOTS};
use anyhow::{bail, Result};
use std::time::Instant;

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
        self.finish_until(&mut |d, t| {
            progress(d, t);
            Ok(())
        })
    }

    /// `finish`, stopped by the first error `progress` returns (a caller's
    /// cancel: Ctrl-C in Python), which it returns.
    pub fn finish_until(&mut self, progress: &mut dyn FnMut(u32, u32) -> Result<()>) -> Result<()> {
        let total = self.settings.spp;
        while self.spp_done < total {
            let k = (total - self.spp_done).min(self.batch_spp());
            self.step(k)?;
            progress(self.spp_done, total)?;
        }
        Ok(())
    }

    /// Run this render's kernels once on nothing before its timed samples:
    /// drivers that compile a pipeline at its first dispatch (lavapipe:
    /// 1–55 s) do it here, in the set-up. The sample pass runs one
    /// workgroup of zero samples (it adds 0 to the sums), the solve one
    /// scratch pixel. Once per kernel and process; not in `counts`.
    pub fn warm_up(&mut self) -> Result<()> {
        let (gpu, pl) = (self.r.gpu, self.r.pipelines);
        // An adaptive render's kernel after its pilot too.
        let after = self.allocation.as_ref().and_then(|a| a.after_pilot.as_ref());
        let kernels: Vec<&crate::gpu::SampleBindings> = [Some(&self.sample), after].into_iter().flatten().filter(|b| pl.sample.first_run(b.variant)).collect();
        let solve = self.estimator.solves() && pl.solve.first_run(self.set.len() as u32);
        if kernels.is_empty() && !solve {
            return Ok(());
        }
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("warm-up") });
        for (slot, b) in kernels.into_iter().enumerate() {
            let mut p = self.base;
            (p.spp, p.slices, p.width, p.rows) = (0, 1, 1, 1);
            pl.sample.write_params(gpu, b, slot, &p);
            pl.sample.encode(&mut enc, b, slot, &p, None);
        }
        // The scratch buffers live until the wait below.
        let mut scratch = Vec::new();
        if solve {
            let one = crate::settings::Settings { width: 1, height: 1, ..self.settings.clone() };
            let (sums_bytes, solved_bytes) = super::Renderer::per_pixel_bytes(&one)?;
            let (sums, solved) = (self.r.storage("warm-up sums", sums_bytes / 4)?, self.r.storage("warm-up solved", solved_bytes / 4)?);
            let b = pl.solve.bindings(gpu, crate::gpu::SolveParams { width: 1, height: 1, ..self.solve_params }, &sums, &solved)?;
            pl.solve.encode(&mut enc, &b, None);
            scratch.push((sums, solved, b));
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        drop(scratch);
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
        if !self.estimator.solves() {
            return Ok(0.0);
        }
        match &self.timer {
            None => self.time_solve(),
            Some(t) => self.timed_solve(t),
        }
    }

    /// Add `spp` camera samples per pixel and wait for them. The progressive
    /// estimator re-solves α every `update_step` spp, between dispatches;
    /// an adaptive render's pilot ends its pairs and its tiles choose their
    /// counts at the pilot's points (`pilot_point`; no dispatch spans one).
    pub fn step(&mut self, spp: u32) -> Result<()> {
        if self.band_row > 0 {
            bail!("step while a banded sample is incomplete");
        }
        let target = self.spp_done + spp;
        while let Some(left) = self.pilot_left() {
            if self.spp_done >= target {
                return Ok(());
            }
            if left > 0 {
                self.step_samples(left.min(target - self.spp_done))?;
            }
            if self.pilot_left() == Some(0) {
                self.pilot_point()?;
            }
        }
        if self.spp_done < target {
            self.step_samples(target - self.spp_done)?;
        }
        Ok(())
    }

    fn step_samples(&mut self, spp: u32) -> Result<()> {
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
                // Never let one dispatch span an α update.
                if let Some(before) = self.estimator.samples_before_solve(self.spp_done, self.settings.update_step) {
                    n = n.min(before);
                }
                let slices = (n / self.spi).clamp(1, max_slices);
                let per = n / slices;
                let mut p = self.base;
                p.sample_base = self.spp_done;
                p.spp = per;
                p.slices = slices;
                pl.sample.write_params(gpu, &self.sample, slot, &p);
                pl.sample.encode(&mut enc, &self.sample, slot, &p, self.timer.as_ref().and_then(|t| t.writes()));
                self.counts.sample_dispatches += 1;
                slot += 1;
                self.spp_done += per * slices;
                if self.estimator.solve_due(self.spp_done, self.settings.update_step) {
                    pl.solve.encode(&mut enc, &self.solve, self.timer.as_ref().and_then(|t| t.writes()));
                    self.counts.solve_dispatches += 1;
                }
            }
            if let Some(t) = &self.timer {
                t.resolve(&mut enc);
            }
            gpu.queue.submit([enc.finish()]);
            self.counts.submits += 1;
            if let Some(t) = &self.timer {
                self.pass_seconds += t.collect(gpu)?;
            }
        }
        gpu.wait()?;
        self.counts.waits += 1;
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
        self.counts.sample_dispatches += 1;
        self.band_row += rows;
        let full = self.band_row >= h;
        if full {
            self.band_row = 0;
            self.spp_done += 1;
            if self.estimator.solve_due(self.spp_done, self.settings.update_step) {
                pl.solve.encode(&mut enc, &self.solve, None);
                self.counts.solve_dispatches += 1;
            }
        }
        gpu.queue.submit([enc.finish()]);
        self.counts.submits += 1;
        gpu.wait()?;
        self.counts.waits += 1;
        self.wall_seconds += t0.elapsed().as_secs_f64();
        // An adaptive render's pilot point (pairs' end or a choice) once its last band is in.
        if full && self.pilot_left() == Some(0) {
            self.pilot_point()?;
        }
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
        let solve = if self.estimator.solves() { self.timed_solve(&t)? } else { 0.0 };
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
}

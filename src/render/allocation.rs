//! Adaptive allocation on the GPU (`--allocation adaptive`, issue 47): the
//! render's pilot runs a kernel that sums every menu entry's moments per
//! pixel and its camera moments (`Feature::Pilot`, shaders/allocation.wgsl;
//! `mis::camera_share`); at its end the host pools them per tile, chooses
//! every tile's counts for the image (`mis::allocation::combinations`,
//! `mis::image_choice`, as the CPU reference `reference::allocation` does
//! from the same sums), writes each
//! pixel's counts word into its solved values and switches to the kernel
//! that reads it (the counts not fixed). Every camera sample's sums keep
//! the counts it was drawn under (`mis::allocated`), so the image stays
//! unbiased whatever the tiles choose.

use super::renderer::{RenderJob, TileChoice};
use crate::gpu::PassTimer;
use crate::mis::allocation::{combinations, menu, Combination, Costs, SystemMoments};
use crate::mis::image_choice;
use crate::mis::Technique;
use crate::pixel_layout::{vertex_counts_word, SUM_COUNT};
use crate::settings::AllocationCosts;
use anyhow::{bail, Result};
use std::time::Instant;

/// Camera samples a cost batch aims for (`measure_costs`).
pub const COST_BATCH_SAMPLES: u64 = 32768;
/// Times each cost batch is timed (its median is taken).
pub const COST_REPEATS: usize = 3;

/// The cost model of the choice: a camera sample's ray and each technique
/// sample's ray cost one each (to be measured per device: issue 47).
pub fn ray_costs(n: usize) -> (f64, Vec<f64>) {
    (1.0, vec![1.0; n])
}

impl RenderJob<'_, '_> {
    /// Camera samples per pixel left before the next choice (None: none
    /// pending; a choice point at or beyond the render's spp never comes).
    pub(super) fn pilot_left(&self) -> Option<u32> {
        let a = self.allocation.as_ref()?;
        let next = *a.choices_at.first()?;
        let next = a.pairs_pending().map_or(next, |q| q.min(next));
        (next < self.settings.spp || self.spp_done >= next).then(|| next.saturating_sub(self.spp_done))
    }

    /// What a point `pilot_left` counts down to does: the pilot's pairs
    /// end there, or the tiles choose.
    pub(super) fn pilot_point(&mut self) -> Result<()> {
        match self.allocation.as_mut() {
            Some(a) if a.pairs_pending().is_some_and(|q| self.spp_done >= q) => {
                a.pairs_ended = true;
                self.end_pairs()
            }
            _ => self.choose_allocation(),
        }
    }

    /// The pilot's pairs end (`settings::pair_points`): every pixel's
    /// counts word back to the set's counts for the rest of the pilot.
    fn end_pairs(&mut self) -> Result<()> {
        let set = self.set.sample_counts();
        let word = vertex_counts_word(&set, &set);
        let mut solved = self.last_solved()?;
        self.layout.put_counts(&mut solved, |_| word);
        self.r.gpu.queue.write_buffer(&self.solved, 0, bytemuck::cast_slice(&solved));
        Ok(())
    }

    /// The costs an adaptive render's choice used (None before its pilot ended).
    pub fn allocation_costs(&self) -> Option<&(f64, Vec<f64>)> {
        self.allocation.as_ref()?.used_costs.as_ref()
    }

    /// The last choice's predicted efficiency gain over the set's counts
    /// (None inside: not judged) and whether the render kept the set's
    /// counts for it (`image_choice::choose_or_keep`); None before the pilot ended.
    pub fn allocation_gain(&self) -> Option<(Option<f64>, bool)> {
        self.allocation.as_ref()?.last_gain
    }

    /// The device's cost of a camera sample and of each technique sample,
    /// relative to the camera sample's, timed (GPU timestamps where the
    /// adapter has them, else wall time) on batches of S camera samples per
    /// pixel of the whole image into scratch buffers (S the fewest giving
    /// `COST_BATCH_SAMPLES`, at most 4): one of no camera sample (the
    /// dispatch's own time t_z), one with the camera ray alone (t_c, before
    /// and after the others), one with one sample of each technique (t_k).
    /// The camera sample costs t_c − t_z, technique k (t_k − t_c) over that
    /// (at least 0.05: timing noise never makes a ray free). Rays' costs
    /// (1 each) when the camera-only batch is not measurably longer than
    /// the empty one.
    fn measure_costs(&self, variant: crate::gpu::Variant) -> Result<(f64, Vec<f64>)> {
        let (gpu, pl) = (self.r.gpu, self.r.pipelines);
        let (n, layout) = (self.set.len(), self.layout);
        let px = (self.settings.width * self.settings.height) as usize;
        let ss = layout.solved_stride();
        let sums = self.r.storage("cost sums", (px * layout.sums_stride()) as u64)?;
        let solved = self.r.storage("cost solved", (px * ss) as u64)?;
        let b = pl.sample.bindings(gpu, variant, &self.r.buffers, &sums, &solved)?;
        let timer = PassTimer::new(gpu, 1);
        let mut words = vec![0.0f32; px * ss];
        let spp = COST_BATCH_SAMPLES.div_ceil(px as u64).clamp(1, 4) as u32;
        let mut time = |counts: &[u32]| -> Result<f64> {
            let word = vertex_counts_word(counts, counts);
            layout.put_counts(&mut words, |_| word);
            gpu.queue.write_buffer(&solved, 0, bytemuck::cast_slice(&words));
            let mut p = self.base;
            (p.sample_base, p.spp, p.slices) = (self.spp_done, if counts.is_empty() { 0 } else { spp }, 1);
            pl.sample.write_params(gpu, &b, 0, &p);
            let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("allocation costs") });
            gpu.wait()?;
            let t0 = Instant::now();
            pl.sample.encode(&mut enc, &b, 0, &p, timer.as_ref().and_then(|t| t.writes()));
            if let Some(t) = &timer {
                t.resolve(&mut enc);
            }
            gpu.queue.submit([enc.finish()]);
            match &timer {
                Some(t) => t.collect(gpu),
                None => {
                    gpu.wait()?;
                    Ok(t0.elapsed().as_secs_f64())
                }
            }
        };
        let none = vec![0u32; n];
        // The sequence COST_REPEATS times, each repeat's costs from its own
        // batches (a shared machine's speed drifts between repeats), then
        // each cost's median.
        let mut costs: Vec<Vec<f64>> = vec![Vec::new(); n];
        for _ in 0..COST_REPEATS {
            let empty = time(&[])?;
            let before = time(&none)?;
            let mut each = Vec::with_capacity(n);
            for k in 0..n {
                let mut c = none.clone();
                c[k] = 1;
                each.push(time(&c)?);
            }
            let camera = 0.5 * (before + time(&none)?);
            let per_camera = camera - empty;
            if !(per_camera > 0.02 * camera) {
                return Ok(ray_costs(n));
            }
            for (c, t) in costs.iter_mut().zip(each) {
                c.push(((t - camera) / per_camera).max(0.05));
            }
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        Ok((1.0, costs.into_iter().map(median).collect()))
    }

    /// The tiles' choices of an adaptive render, as last chosen (empty
    /// before its pilot ended), row-major over the tiles its pixels touch.
    pub fn allocation_choices(&self) -> &[TileChoice] {
        self.allocation.as_ref().and_then(|a| a.history.last()).map_or(&[], |h| &h.1)
    }

    /// The allocation tiles this job's pixels touch, in image coordinates
    /// (its buffers hold a render tile at `base.tile`): the first tile's
    /// column and row, tiles per row and per column, and the index of the
    /// tile of the job's pixel (px, py) in their row-major order.
    fn tile_grid(&self, tile: u32) -> ((u32, u32), u32, u32, impl Fn(u32, u32) -> usize) {
        let (w, h) = (self.settings.width, self.settings.height);
        let (x0, y0) = (self.base.tile[0], self.base.tile[1]);
        let (tx0, ty0) = (x0 / tile, y0 / tile);
        let (tiles_x, tiles_y) = ((x0 + w - 1) / tile - tx0 + 1, (y0 + h - 1) / tile - ty0 + 1);
        ((tx0, ty0), tiles_x, tiles_y, move |px: u32, py: u32| (((y0 + py) / tile - ty0) * tiles_x + (x0 + px) / tile - tx0) as usize)
    }

    /// A choice point: pool the moments so far per tile, choose, write the
    /// counts; at the last one (or when the next is beyond the render's
    /// spp) switch to the kernel without the moments.
    fn choose_allocation(&mut self) -> Result<()> {
        let Some(mut a) = self.allocation.take() else { return Ok(()) };
        if a.choices_at.is_empty() {
            self.allocation = Some(a);
            return Ok(());
        }
        a.choices_at.remove(0);
        let last = a.choices_at.first().is_none_or(|&next| next >= self.settings.spp);
        let tile = a.tile;
        let layout = self.layout;
        let set = self.set.clone();
        if layout.moments().is_none() {
            bail!("an adaptive render without its allocation layout");
        }
        let n = set.len();
        let menu = menu(n);
        let drawn = set.sample_counts();
        // The costs once, at the first choice.
        let (camera, technique) = match (&a.used_costs, &a.costs) {
            (Some(c), _) => c.clone(),
            (None, AllocationCosts::Rays) => ray_costs(n),
            (None, AllocationCosts::Given(c)) => (c[0], c[1..].to_vec()),
            (None, AllocationCosts::Measured) => self.measure_costs(a.after_pilot.as_ref().map_or(self.sample.variant, |b| b.variant))?,
        };
        let sums = self.sums()?;
        let w = self.settings.width;
        let q = layout.allocation_systems();
        let ((tx0, ty0), tiles_x, tiles_y, tile_of) = self.tile_grid(tile);
        let optimal = self.settings.estimator().solves();
        let empty = SystemMoments { vertices: 0.0, entries: vec![Default::default(); menu.len()], optimal, ..Default::default() };
        let mut pooled = vec![(vec![empty; q], 0.0f64); (tiles_x * tiles_y) as usize];
        for (p, s) in sums.chunks_exact(layout.sums_stride()).enumerate() {
            let (m, count) = &mut pooled[tile_of(p as u32 % w, p as u32 / w)];
            *count += s[SUM_COUNT] as f64;
            for (sys, sm) in m.iter_mut().enumerate() {
                layout.add_system_moments(s, sys, sm);
            }
            layout.add_camera_moments(s, &mut m[0].camera);
        }
        let bsdf = set.techniques.iter().position(|t| t.0 == Technique::Bsdf);
        let costs = Costs { camera, technique: technique.clone(), continuation: (!self.settings.path.is_direct()).then_some((camera, bsdf)) };
        // The image's choice (`mis::image_choice`) over every tile's combinations.
        let options: Vec<(Vec<Combination>, f64)> = pooled.iter().map(|(m, count)| (combinations(m, &menu, &drawn, *count, &costs), *count)).collect();
        let set_entry = menu.iter().position(|m| *m == drawn);
        let image = image_choice::choose_or_keep(&options, q, set_entry, a.min_gain);
        // Too little predicted gain: the set's counts everywhere, and no more choices.
        let last = last || image.kept_set;
        let chosen: Vec<TileChoice> = image
            .entries
            .iter()
            .enumerate()
            .map(|(k, best)| {
                let pick = |e: &Option<usize>| e.map_or(drawn.clone(), |e| menu[e].clone());
                let deeper = if q > 1 { pick(&best[1]) } else { Vec::new() };
                TileChoice { tile: (tx0 + k as u32 % tiles_x, ty0 + k as u32 / tiles_x), counts: pick(&best[0]), deeper }
            })
            .collect();
        a.used_costs = Some((camera, technique));
        a.last_gain = Some((image.gain, image.kept_set));
        // The solved values as they are, each pixel's counts word replaced.
        let mut solved = self.last_solved()?;
        layout.put_counts(&mut solved, |p| chosen[tile_of(p as u32 % w, p as u32 / w)].word());
        a.history.push((self.spp_done, chosen));
        self.r.gpu.queue.write_buffer(&self.solved, 0, bytemuck::cast_slice(&solved));
        if last {
            a.choices_at.clear();
            if let Some(main) = a.after_pilot.take() {
                self.sample = main;
            }
        }
        self.allocation = Some(a);
        Ok(())
    }

    /// Each pixel's mean n_i over its camera samples so far (the pilot
    /// with its counts, `mis::allocation::pilot_counts`, then each choice's for its tile): the
    /// `alloc.<tech>.Y` layers (vertex 1), and for paths the deeper
    /// vertices' `alloc.deep.<tech>.Y`.
    pub fn allocation_layers(&self) -> Vec<(String, Vec<f32>)> {
        let Some(a) = &self.allocation else { return Vec::new() };
        let (w, h) = (self.settings.width, self.settings.height);
        let done = self.spp_done;
        let (_, _, _, tile_of) = self.tile_grid(a.tile);
        let vertices: &[(u32, &str)] = if self.layout.allocation_systems() > 1 { &[(1, "alloc"), (2, "alloc.deep")] } else { &[(1, "alloc")] };
        let mut out = Vec::new();
        for &(vertex, prefix) in vertices {
            let set = self.set.sample_counts();
            let pilot = if vertex == 1 { crate::mis::allocation::pilot_counts(&set) } else { set.clone() };
            for (i, (t, _)) in self.set.techniques.iter().enumerate() {
                let n = &pilot[i];
                let v = (0..h)
                    .flat_map(|py| (0..w).map(move |px| (px, py)))
                    .map(|(px, py)| {
                        let k = tile_of(px, py);
                        // Phases: [0, first choice) the pilot's counts (at vertex 1 its pairs',
                        // then from `pairs_until` the set's), then each choice until the next.
                        let mut start = 0u32;
                        let mut current = *n as f64;
                        let mut sum = 0.0;
                        let pairs = a.pairs_until.filter(|_| vertex == 1 && a.pairs_pending().is_none()).map(|q| (q, None));
                        for (from, counts) in pairs.into_iter().chain(a.history.iter().map(|(f, c)| (*f, Some(c)))) {
                            let from = from.min(done);
                            sum += (from - start) as f64 * current;
                            start = from;
                            current = match counts {
                                Some(c) => c.get(k).map_or(*n, |c| c.at(vertex)[i]),
                                None => set[i],
                            } as f64;
                        }
                        sum += (done - start) as f64 * current;
                        (sum / done.max(1) as f64) as f32
                    })
                    .collect();
                out.push((format!("{prefix}.{}.Y", t.name()), v));
            }
        }
        out
    }
}

/// One line on what the tiles chose: the tiles, each technique's mean n_i
/// over the image's camera samples (`mean_counts`: the `alloc.<tech>.Y`
/// layers' means; paths add the deeper vertices' as `deep_counts`), the
/// rays per camera sample at vertex 1 against the set's (camera ray
/// included) and the costs the choice used (the camera sample's, each
/// technique's: what `--allocation-costs` takes to repeat the choice;
/// last, to the line's end), before them the last choice's predicted gain
/// over the set's counts and whether the render kept them (`gains`, one
/// per render tile's job that chose: `predicted_gain=G kept_set=yes|no`,
/// with several a range and K/J).
pub fn allocation_summary(
    set: &crate::mis::TechniqueSet,
    tiles: usize,
    mean_counts: &[f64],
    costs: Option<&(f64, Vec<f64>)>,
    gains: &[(Option<f64>, bool)],
) -> String {
    let n = set.len();
    let fixed: f64 = set.techniques.iter().map(|t| t.1 as f64).sum();
    let rays = 1.0 + mean_counts[..n].iter().sum::<f64>();
    let list = |m: &[f64]| set.techniques.iter().zip(m).map(|(t, m)| format!("{}:{m:.3}", t.0.name())).collect::<Vec<_>>().join(",");
    let deep = if mean_counts.len() >= 2 * n { format!(" deep_counts={}", list(&mean_counts[n..2 * n])) } else { String::new() };
    let costs = costs.map_or("none".to_string(), |(c, t)| std::iter::once(c).chain(t).map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(","));
    let judged: Vec<f64> = gains.iter().filter_map(|g| g.0).collect();
    let (lo, hi) = judged.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &g| (a.min(g), b.max(g)));
    let gain = match judged.len() {
        0 => "none".to_string(),
        _ if hi - lo < 5e-4 => format!("{lo:.3}"),
        _ => format!("{lo:.3}-{hi:.3}"),
    };
    let kept = gains.iter().filter(|g| g.1).count();
    let kept = match gains.len() {
        0 | 1 => if kept > 0 { "yes" } else { "no" }.to_string(),
        j => format!("{kept}/{j}"),
    };
    format!(
        "allocation=adaptive tiles={tiles} mean_counts={}{deep} rays_per_camera_sample={rays:.3} fixed_rays_per_camera_sample={:.3} predicted_gain={gain} kept_set={kept} costs={costs}",
        list(&mean_counts[..n]),
        1.0 + fixed
    )
}

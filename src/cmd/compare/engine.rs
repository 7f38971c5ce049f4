//! The measurement behind `omis compare` (module `cmd::compare`).

use super::spec::MethodSpec;
use crate::cmd::common::Progress;
use crate::gpu::{GpuContext, Pipelines};
use crate::metrics::{errors, read_reference, Errors};
use crate::output::{read_exr, write_exr};
use crate::render::Renderer;
use crate::scene::Scene;
use crate::settings::{Method, Settings};
use crate::util::image::Image;
use anyhow::{bail, Context, Result};
use std::path::PathBuf;

/// What `omis compare` needs besides the scene.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    pub methods: Vec<MethodSpec>,
    pub width: u32,
    pub height: u32,
    /// Time budget per method and repeat, seconds.
    pub time: f64,
    /// Also render every method to this many spp (equal-sample comparison).
    pub spp: Option<u32>,
    pub reference: Option<PathBuf>,
    pub reference_spp: u32,
    pub repeats: u32,
    pub seed: u32,
    pub out: PathBuf,
    /// Techniques of the reference render (the default set).
    pub reference_samples: Vec<(crate::mis::Technique, u32)>,
    /// The path settings of every method and of the reference (`--max-depth`).
    pub path: crate::settings::PathDepth,
    /// The methods' allocation without `@fixed`/`@adaptive` (`--allocation`),
    /// and what `@adaptive` means (the flags' tile, pilot and costs).
    pub allocation: crate::settings::Allocation,
    pub adaptive: crate::settings::Allocation,
}

/// One iteration of one run (a row of errors.csv).
#[derive(Clone, Debug)]
pub struct Row {
    pub method: usize,
    pub repeat: u32,
    pub seed: u32,
    pub iteration: u32,
    pub spp: u32,
    pub seconds: f64,
    pub errors: Errors,
}

/// The reference image and where it came from.
pub struct Reference {
    pub image: Image,
    pub description: String,
    /// Estimated MSE of the reference itself (from its two half renders), when
    /// omis rendered it.
    pub noise_mse: Option<f64>,
    pub path: Option<PathBuf>,
}

/// Everything the report needs.
pub struct Comparison {
    pub scene: String,
    pub adapter: String,
    pub time_source: &'static str,
    pub options: CompareOptions,
    pub reference: Reference,
    pub rows: Vec<Row>,
    /// Final image of each method's first repeat.
    pub finals: Vec<Image>,
    /// The iteration schedule's spp where every run has a row (equal spp).
    pub equal_spp: u32,
}

/// spp targets of the iterations: round(2^(k/2)) = 1, 2, 3, 4, 6, 8, 11, 16, …
fn next_schedule_point(spp: u32) -> u32 {
    (0..80).map(|k| (2f64.powf(k as f64 / 2.0)).round() as u32).find(|&p| p > spp).unwrap_or(u32::MAX)
}

/// The spp of the next iteration of a run at (`spp`, `seconds`): the next
/// schedule point, or `--spp`, or — while under the time budget — the spp
/// predicted to land on the budget; a step never exceeds 1/16 of the budget's
/// samples, so the curve has enough points and the last one lands close to T.
fn next_target(spp: u32, seconds: f64, time: f64, spp_goal: Option<u32>) -> Option<u32> {
    let need_time = seconds < time;
    let need_spp = spp_goal.is_some_and(|n| spp < n);
    if !need_time && !need_spp {
        return None;
    }
    let mut next = next_schedule_point(spp);
    if let Some(n) = spp_goal.filter(|&n| spp < n) {
        next = next.min(n);
    }
    if need_time && spp > 0 && seconds > 0.0 {
        let rate = spp as f64 / seconds;
        let land = spp as f64 + ((time - seconds) * rate).ceil().max(1.0);
        let cap = spp as f64 + (rate * time / 16.0).max(1.0);
        next = next.min(land.min(cap).min(u32::MAX as f64) as u32);
    }
    Some(next.max(spp + 1))
}

/// Reference: the given EXR, a cached one in `out`, or a new GPU render (two
/// halves with their own seeds, averaged; their difference estimates its noise).
fn reference(o: &CompareOptions, scene: &Scene, r: &Renderer, progress: &mut Progress) -> Result<Reference> {
    if let Some(p) = &o.reference {
        let image = read_reference(p, o.width, o.height, "the comparison")?;
        return Ok(Reference { image, description: format!("{} (given)", p.display()), noise_mse: None, path: Some(p.clone()) });
    }
    // Direct light keeps the cache name it always had; paths name their settings.
    let depth = if o.path.is_direct() { String::new() } else { format!("-d{}-rr{}", o.path.label(), o.path.rr_depth) };
    let name = format!("reference-{:016x}-{}x{}-{}spp{depth}.exr", scene.content_hash(), o.width, o.height, o.reference_spp);
    let path = o.out.join(&name);
    if path.is_file() {
        let image = read_exr(&path)?;
        if (image.width, image.height) == (o.width, o.height) {
            return Ok(Reference {
                image,
                description: format!("{name} (cached; omis balance heuristic, {} spp{})", o.reference_spp, depth_note(&o.path)),
                noise_mse: None,
                path: Some(path),
            });
        }
    }
    let half = (o.reference_spp / 2).max(1);
    let mut halves = Vec::new();
    for k in 0..2u32 {
        // Seeds far from the methods' (seed + repeat) so the samples are independent.
        let s = Settings {
            seed: 0x5EED_0000 ^ (o.seed.wrapping_add(k)),
            samples: o.reference_samples.clone(),
            path: o.path,
            ..Settings::new(o.width, o.height, half, Method::Balance)
        };
        // In tiles when the image's sums do not fit the device in one piece.
        progress.set_label(&format!("reference {}/{}", k + 1, 2));
        halves.push(r.render(&s, &mut |d, t| progress.update(d, t))?.0);
    }
    let pixels: Vec<[f32; 3]> = halves[0].pixels.iter().zip(&halves[1].pixels).map(|(a, b)| std::array::from_fn(|c| 0.5 * (a[c] + b[c]))).collect();
    // E|A − B|² = 2σ²/half → MSE of the mean ≈ σ²/(2·half) = |A − B|²/4.
    let noise = errors(&halves[0], &halves[1]).mse / 4.0;
    let image = Image { width: o.width, height: o.height, pixels };
    write_exr(&image, &path)?;
    Ok(Reference {
        image,
        description: format!("{name} (omis balance heuristic, {} spp{}, rendered now)", half * 2, depth_note(&o.path)),
        noise_mse: Some(noise),
        path: Some(path),
    })
}

/// ", max depth D" for paths (nothing for direct light).
fn depth_note(p: &crate::settings::PathDepth) -> String {
    if p.is_direct() {
        String::new()
    } else {
        format!(", max depth {}", p.label())
    }
}

/// Run the comparison and write every output into `o.out`.
/// Run every method of `o` on `scene` (`report::write_all` writes the files).
pub fn compare(gpu: &GpuContext, scene: &Scene, o: CompareOptions) -> Result<Comparison> {
    if !(o.time > 0.0 && o.time.is_finite()) {
        bail!("--time must be a positive number of seconds");
    }
    if o.repeats == 0 {
        bail!("--repeats must be at least 1");
    }
    if o.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    std::fs::create_dir_all(&o.out).with_context(|| format!("cannot create {}", o.out.display()))?;
    let pl = Pipelines::new(gpu)?;
    // Trained what some method reads (each pays its parts' training time).
    let mut trains = crate::mis::Trains { emitters: false, cut: false };
    for m in &o.methods {
        let t = Settings { samples: m.samples.clone(), ..Settings::new(o.width, o.height, 1, m.method) }.technique_set().map(|s| s.trains());
        if let Ok(t) = t {
            trains = crate::mis::Trains { emitters: trains.emitters || t.emitters, cut: trains.cut || t.cut };
        }
    }
    let r = Renderer::with_training(gpu, &pl, scene, trains)?;
    for m in &o.methods {
        let s = Settings { samples: m.samples.clone(), update_step: m.update_step, path: o.path, ..Settings::new(o.width, o.height, 1, m.method) };
        s.validate().with_context(|| format!("method {}", m.label))?;
        // Error curves need one image per time step: a method runs untiled.
        let tiles = r.tiles(&s, None)?.len();
        if tiles > 1 {
            let (fw, fh) = crate::render::largest_untiled(&s, r.buffer_limit())?;
            bail!(
                "method {}: a {}x{} image needs {tiles} tiles on this device, and compare runs each method in one piece (its error curve needs every step's image); use at most {fw}x{fh}",
                m.label,
                o.width,
                o.height
            );
        }
    }
    let mut progress = Progress::new("reference");
    let reference = reference(&o, scene, &r, &mut progress)?;
    let mut rows = Vec::new();
    let mut time_source = "wall time around submit and wait";
    let runs = o.methods.len() as u32 * o.repeats;
    let settings = |m: &MethodSpec, seed| Settings {
        seed,
        samples: m.samples.clone(),
        update_step: m.update_step,
        path: o.path,
        allocation: match m.adaptive {
            Some(true) => o.adaptive.clone(),
            Some(false) => crate::settings::Allocation::Fixed,
            None => o.allocation.clone(),
        },
        ..Settings::new(o.width, o.height, u32::MAX, m.method)
    };
    // Warm-up: the first dispatch of a kernel compiles it on some drivers.
    for m in &o.methods {
        let mut w = r.start(&Settings { spp: 1, ..settings(m, o.seed) })?;
        w.step(1)?;
        w.image()?;
    }
    // Repeat-major order: the methods alternate, so a slow spell of the
    // machine does not land on one method only.
    let mut finals: Vec<Option<Image>> = vec![None; o.methods.len()];
    for repeat in 0..o.repeats {
        let seed = o.seed.wrapping_add(repeat);
        for (mi, m) in o.methods.iter().enumerate() {
            let mut p = r.start(&settings(m, seed))?;
            if p.enable_gpu_timing() {
                time_source = "GPU timestamp queries (sample and solve passes)";
            }
            let run_index = repeat * o.methods.len() as u32 + mi as u32;
            progress.set_label(&format!("[{}/{}] {} seed {}", run_index + 1, runs, m.label, seed));
            let (mut seconds, mut iteration, mut solve) = (0.0f64, 0u32, 0.0f64);
            while let Some(target) = next_target(p.spp_done, seconds, o.time, o.spp) {
                p.step(target - p.spp_done)?;
                // The direct estimator needs one solve for its image: charged the
                // longest solve measured so far in the run (solve times jitter;
                // the curve's time must not go back).
                if p.estimator.image_from_solve() {
                    solve = solve.max(p.solve_seconds()?);
                }
                let sampling = if p.pass_seconds > 0.0 { p.pass_seconds } else { p.wall_seconds };
                // Methods with a trained technique pay the selection's training.
                seconds = sampling + solve + r.training_seconds(&p.settings);
                iteration += 1;
                // solve_seconds just solved: read its result, do not solve again.
                let img = p.image_with(!p.estimator.image_from_solve())?;
                rows.push(Row { method: mi, repeat, seed, iteration, spp: p.spp_done, seconds, errors: errors(&img, &reference.image) });
                progress.update_time(seconds, o.time, p.spp_done);
                if iteration > 100_000 {
                    bail!("method {} did not reach the time budget in 100000 iterations", m.label);
                }
                if repeat == 0 && next_target(p.spp_done, seconds, o.time, o.spp).is_none() {
                    finals[mi] = Some(img);
                }
            }
            progress.finish_line(&format!("[{}/{}] {} seed {seed}: {} spp in {seconds:.3} s", run_index + 1, runs, m.label, p.spp_done));
        }
    }
    let finals: Vec<Image> = finals.into_iter().map(|f| f.expect("every method ran")).collect();
    // Equal spp: --spp, else the largest schedule point every run reached.
    let equal_spp = o.spp.unwrap_or_else(|| {
        let reached = (0..o.methods.len())
            .flat_map(|mi| (0..o.repeats).map(move |rp| (mi, rp)))
            .map(|(mi, rp)| rows.iter().filter(|r| r.method == mi && r.repeat == rp).map(|r| r.spp).max().unwrap_or(0))
            .min()
            .unwrap_or(0);
        let mut n = 1;
        while next_schedule_point(n) <= reached {
            n = next_schedule_point(n);
        }
        n
    });
    let c = Comparison {
        scene: scene.name.clone(),
        adapter: format!("{} ({:?})", gpu.info.name, gpu.info.backend),
        time_source,
        options: o,
        reference,
        rows,
        finals,
        equal_spp,
    };
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_and_landing() {
        let pts: Vec<u32> = std::iter::successors(Some(1), |&s| Some(next_schedule_point(s))).take(10).collect();
        assert_eq!(pts, [1, 2, 3, 4, 6, 8, 11, 16, 23, 32]);
        // Under budget: schedule point unless the landing/cap is nearer.
        assert_eq!(next_target(0, 0.0, 1.0, None), Some(1));
        assert_eq!(next_target(16, 0.5, 1.0, None), Some(18)); // cap: 32 spp/s · 1 s / 16 = 2
        assert_eq!(next_target(16, 0.99, 1.0, None), Some(17)); // land
        assert_eq!(next_target(16, 1.0, 1.0, None), None);
        // Past the budget but short of --spp: schedule points up to it.
        assert_eq!(next_target(16, 2.0, 1.0, Some(20)), Some(20));
        assert_eq!(next_target(20, 2.0, 1.0, Some(20)), None);
    }
}

//! The device's known-answer self-test (issue 43): before a device renders,
//! it renders a tiny fixed scene through what renders use — the scene
//! arrays in storage buffers, the BVH traversal, the per-pixel sums'
//! atomics and the solve pass — and the image is compared with the CPU
//! reference of the same random numbers. A driver that gets it wrong is
//! refused with one line naming it (Debian 12's own Mesa 22.3.6 GL renders
//! scenes in storage memory wrong with exit code 0). The verdict is kept
//! per adapter, backend, driver version and kernel source in the pipeline
//! cache's folder, so a device is tested once.

use super::Renderer;
use crate::gpu::plan::{Tracing, Tuning};
use crate::gpu::{GpuContext, Pipelines};
use crate::scene::Scene;
use crate::settings::{Method, Settings};
use anyhow::{bail, Result};
use std::hash::{Hash, Hasher};

/// The self-test's image: 16 × 16 px, 4 spp, optimal MIS of the Cornell
/// box's default set, seed 7.
const SIZE: u32 = 16;
const SPP: u32 = 4;
const SEED: u32 = 7;

/// What the self-test found.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// None: the image matched; else what was wrong.
    pub failure: Option<String>,
    /// Taken from the cache (no render).
    pub cached: bool,
    pub seconds: f64,
}

impl Verdict {
    /// One line for `info --adapters`.
    pub fn summary(&self) -> String {
        let how = if self.cached { "cached".to_string() } else { format!("{:.2} s", self.seconds) };
        match &self.failure {
            None => format!("passed ({how})"),
            Some(f) => format!("FAILED: {f} ({how})"),
        }
    }
}

/// Skip the self-test: env `OMIS_NO_SELF_TEST=1` (`Tuning::no_self_test`;
/// `--no-self-test` on the command line), for tests that measure drivers.
pub fn disabled(gpu: &GpuContext) -> bool {
    gpu.tuning.no_self_test
}

/// The settings and tuning of the self-test's render.
fn case() -> (Settings, Tuning) {
    let s = Settings { seed: SEED, ..Settings::new(SIZE, SIZE, SPP, Method::Optimal) };
    // The BVH in storage buffers, not the triangles in the kernel or in
    // uniform arrays: what large scenes use.
    let t = Tuning { tracing: Some(Tracing::Bvh), uniform_scene: Some(false), kernel_geometry: Some(false), ..Default::default() };
    (s, t)
}

fn cache_file(gpu: &GpuContext) -> Option<std::path::PathBuf> {
    let dir = gpu.tuning.pipeline_cache.as_ref()?;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let i = &gpu.info;
    (i.name.as_str(), format!("{:?}", i.backend), i.driver.as_str(), i.driver_info.as_str(), env!("CARGO_PKG_VERSION")).hash(&mut h);
    // WebGPU's limits pack the arrays: another kernel.
    gpu.limits.max_storage_buffers_per_shader_stage.hash(&mut h);
    // A new kernel source is tested anew.
    crate::gpu::compose::sample_pass_wgsl(crate::gpu::AtomicMode::best(gpu.features), &crate::gpu::Variant::GENERAL, None).hash(&mut h);
    Some(dir.join(format!("self-test-{:016x}", h.finish())))
}

/// The cached verdict of this device, if any.
pub fn cached(gpu: &GpuContext) -> Option<Verdict> {
    let text = std::fs::read_to_string(cache_file(gpu)?).ok()?;
    let failure = text.trim().strip_prefix("failed: ").map(str::to_string);
    (failure.is_some() || text.trim() == "passed").then_some(Verdict { failure, cached: true, seconds: 0.0 })
}

/// The self-test's verdict for this device: from the cache, else rendered
/// (and cached).
pub fn verdict(gpu: &GpuContext, pl: &Pipelines) -> Verdict {
    cached(gpu).unwrap_or_else(|| tested(gpu, pl))
}

/// The self-test rendered now, its verdict cached.
fn tested(gpu: &GpuContext, pl: &Pipelines) -> Verdict {
    let file = cache_file(gpu);
    let t0 = std::time::Instant::now();
    let failure = check(gpu, pl).err().map(|e| format!("{e:#}").replace('\n', " "));
    let v = Verdict { failure, cached: false, seconds: t0.elapsed().as_secs_f64() };
    if let Some(f) = file {
        let text = match &v.failure {
            None => "passed\n".to_string(),
            Some(e) => format!("failed: {e}\n"),
        };
        // A cache that cannot be written only costs the next run the test.
        let _ = f.parent().map(std::fs::create_dir_all);
        let tmp = f.with_extension("partial");
        if std::fs::write(&tmp, text).is_ok() {
            let _ = std::fs::rename(&tmp, &f);
        }
    }
    v
}

/// The verdict with pipelines of its own, built only when the cache has
/// no verdict (a device that has passed costs a file read).
pub fn device_verdict(gpu: &GpuContext) -> Result<Verdict> {
    if let Some(v) = cached(gpu) {
        return Ok(v);
    }
    Ok(tested(gpu, &Pipelines::new(gpu)?))
}

/// Refuse a device that fails the self-test, in one line naming it.
pub fn ensure(gpu: &GpuContext) -> Result<()> {
    if disabled(gpu) {
        return Ok(());
    }
    match device_verdict(gpu)?.failure {
        None => Ok(()),
        Some(f) => bail!(
            "{} ({:?}, {}) failed omis's self-test and renders wrong: {f} (pick another adapter with --adapter or WGPU_BACKEND, or skip the test with --no-self-test)",
            gpu.info.name,
            gpu.info.backend,
            gpu.driver()
        ),
    }
}

/// Render the fixed scene (uncached) and compare it with the CPU reference: every
/// 4 × 4 block's mean within 2 % + 0.002 of the reference's (the two draw
/// the same random numbers; f32 against f64 leaves a few tenths of a per
/// cent).
pub fn check(gpu: &GpuContext, pl: &Pipelines) -> Result<()> {
    let scene = Scene::cornell();
    let (s, tuning) = case();
    let r = Renderer::with_tuning(gpu, pl, &scene, &tuning)?;
    let (img, _) = r.render(&s, &mut |_, _| {})?;
    let cpu = crate::reference::render(&scene, &s)?;
    if img.pixels.iter().flatten().any(|c| !c.is_finite()) {
        bail!("non-finite pixels");
    }
    let (w, b) = (SIZE as usize, 4usize);
    let mut wrong = 0;
    let mut worst: f64 = 0.0;
    for by in (0..w).step_by(b) {
        for bx in (0..w).step_by(b) {
            let (mut g, mut c) = (0.0, 0.0);
            for y in by..by + b {
                for x in bx..bx + b {
                    let p = img.pixels[y * w + x];
                    g += (p[0] + p[1] + p[2]) as f64;
                    c += cpu.mean[y * w + x].element_sum();
                }
            }
            let gap = (g - c).abs() / (b * b) as f64;
            let tol = 0.02 * (c / (b * b) as f64).abs() + 0.002;
            worst = worst.max(gap / tol);
            if gap > tol {
                wrong += 1;
            }
        }
    }
    if wrong > 0 {
        bail!("{wrong} of {} blocks of a {SIZE}x{SIZE} Cornell box off the CPU reference (worst {worst:.1}x the tolerance)", (w / b) * (w / b));
    }
    Ok(())
}

//! Shared helpers for the integration tests: one GPU device and its pipelines
//! per test binary (lavapipe JIT-compiles a pipeline at first use), statistics.
#![allow(dead_code)]

use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use std::sync::OnceLock;

pub struct Gpu {
    pub ctx: GpuContext,
    /// Pipelines with the device's best atomics.
    pub pass: Pipelines,
}

/// The shared device. With CI=true a missing adapter is a failure, never a skip.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            let d = std::env::temp_dir().join("omis-xdg");
            let _ = std::fs::create_dir_all(&d);
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700));
            }
            // SAFETY: set before any other thread of this binary uses the environment for Vulkan.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &d) };
        }
        let ctx = GpuContext::new(&AdapterChoice::default()).unwrap_or_else(|e| panic!("GPU tests need an adapter: {e:#}"));
        let pass = Pipelines::new(&ctx).unwrap_or_else(|e| panic!("{e:#}"));
        Gpu { ctx, pass }
    })
}

/// Mean of a channel-summed block of pixels.
pub fn block_means(px: &[[f64; 3]], w: usize, h: usize, b: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for by in (0..h).step_by(b) {
        for bx in (0..w).step_by(b) {
            let mut s = 0.0;
            let mut n = 0.0;
            for y in by..(by + b).min(h) {
                for x in bx..(bx + b).min(w) {
                    let p = px[y * w + x];
                    s += p[0] + p[1] + p[2];
                    n += 1.0;
                }
            }
            out.push(s / n);
        }
    }
    out
}

/// Variance of block means from per-pixel variances of the mean (channel sum,
/// channels treated as fully correlated: conservative).
pub fn block_vars(var: &[[f64; 3]], w: usize, h: usize, b: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for by in (0..h).step_by(b) {
        for bx in (0..w).step_by(b) {
            let mut s = 0.0;
            let mut n = 0.0;
            for y in by..(by + b).min(h) {
                for x in bx..(bx + b).min(w) {
                    let v = var[y * w + x];
                    let sd = v[0].sqrt() + v[1].sqrt() + v[2].sqrt();
                    s += sd * sd;
                    n += 1.0;
                }
            }
            out.push(s / (n * n));
        }
    }
    out
}

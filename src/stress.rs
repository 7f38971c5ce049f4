//! The stress suite (`omis stress`): every stress scene × method on the GPU
//! against a CPU f64 reference: NaN/Inf count in the raw GPU buffers,
//! relMSE, the ratio of the image means, and the fraction of pixels whose
//! solve dropped eigenvalues or fell back to balance.

use crate::generate::stress::stress_scenes;
use crate::gpu::{GpuContext, Pipelines};
use crate::mis::{Selection, Technique};
use crate::pixel_layout::{PixelLayout, SOLVED_COND};
use crate::reference::Integrator;
use crate::render::Renderer;
use crate::scene::load_gltf_slice;
use crate::settings::{default_samples, Method, Settings};
use anyhow::Result;

#[derive(Clone, Debug)]
pub struct StressRow {
    pub scene: String,
    pub method: String,
    pub spp: u32,
    /// Non-finite values in the raw sums and solved buffers.
    pub nan: usize,
    pub rel_mse: f64,
    /// mean(image) / mean(reference).
    pub mean_ratio: f64,
    /// Pixels (that saw a surface) whose solve dropped eigenvalues or fell back.
    pub fallback: f64,
}

/// The method configurations of the suite: (label, method, techniques, spp factor).
/// (label, method, techniques, one camera sample only).
type Config = (String, Method, Vec<(Technique, u32)>, bool);

fn configs(n_emitters: usize) -> Vec<Config> {
    let set = default_samples(n_emitters);
    let dup = vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Power), 1), (Technique::Light(Selection::Power), 1)];
    vec![
        ("balance".into(), Method::Balance, set.clone(), false),
        ("power".into(), Method::Power, set.clone(), false),
        ("optimal".into(), Method::Optimal, set.clone(), false),
        ("optimal-progressive".into(), Method::OptimalProgressive, set.clone(), false),
        ("optimal, light-power twice".into(), Method::Optimal, dup, false),
        ("optimal, 1 spp".into(), Method::Optimal, set, true),
    ]
}

/// Every stress scene × method configuration, rendered and measured.
pub fn rows(gpu: &GpuContext, size: u32, spp: u32, ref_spp: u32) -> Result<Vec<StressRow>> {
    let pl = Pipelines::new(gpu)?;
    let mut rows = Vec::new();
    for (name, text) in stress_scenes() {
        let scene = load_gltf_slice(text.as_bytes(), name)?;
        let r = Renderer::new(gpu, &pl, &scene)?;
        let base = Settings { seed: 4242, samples: default_samples(scene.emitters.len()), ..Settings::new(size, size, ref_spp, Method::Balance) };
        let reference = Integrator::with_selection(&scene, r.selection.clone()).render(&base)?;
        let ref_mean: f64 = reference.mean.iter().map(|p| p.x + p.y + p.z).sum::<f64>() / reference.mean.len() as f64;
        for (label, method, samples, one) in configs(scene.emitters.len()) {
            let s = Settings { seed: 7, spp: if one { 1 } else { spp }, method, samples, ..base.clone() };
            let mut p = r.start(&s)?;
            p.step(s.spp)?;
            let sums = p.sums()?;
            let mut nan = sums.iter().filter(|v| !v.is_finite()).count();
            let mut fallback = 0.0;
            if s.estimator().solves() {
                let solved = p.solved()?;
                nan += solved.iter().filter(|v| !v.is_finite()).count();
                let st = PixelLayout::of(&s)?.solved_stride();
                let px = (size * size) as usize;
                fallback = (0..px).filter(|&i| solved[i * st + SOLVED_COND] >= 3.0e38 || solved[i * st + SOLVED_COND] < 0.0).count() as f64 / px as f64;
            }
            let img = p.image()?;
            let (mut rel, mut mean) = (0.0, 0.0);
            for (a, b) in img.pixels.iter().zip(&reference.mean) {
                for c in 0..3 {
                    let (x, y) = (a[c] as f64, b[c]);
                    rel += (x - y) * (x - y) / (y * y + 0.01);
                    mean += x;
                }
            }
            let n = img.pixels.len() as f64;
            rows.push(StressRow {
                scene: name.into(),
                method: label,
                spp: s.spp,
                nan,
                rel_mse: rel / (3.0 * n),
                mean_ratio: if ref_mean > 0.0 { mean / n / ref_mean } else { 1.0 },
                fallback,
            });
        }
    }
    Ok(rows)
}

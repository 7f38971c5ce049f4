//! Solving accumulated sums per pixel (f64): the estimates, the solutions
//! and the `--aov` layers.

use super::header::AccumHeader;
use crate::estimator::ImageFrom;
use crate::mis::optimal::Solution;
use crate::mis::{TechniqueSet, MAX_TECHNIQUES};
use crate::pixel_layout::{solved_alpha_index, system_sums, technique_image_index, weight_stats_index, PixelLayout, SOLVED_COND, SUM_COUNT};
use crate::settings::PathDepth;
use crate::util::color::LUMINANCE;
use anyhow::Result;
use glam::DVec3;

/// Solved pixels: the estimates and (optimal estimator) the solutions.
pub type SolvedPixels = (Vec<[f32; 3]>, Vec<Option<Solution>>);

/// Per pixel of `data` (whole pixels of `h.stride` values): the estimate,
/// and for the optimal estimator its solution (f64 solve).
pub fn solve_pixels(h: &AccumHeader, data: &[f64]) -> Result<SolvedPixels> {
    let set = h.technique_set()?;
    let est = h.estimator()?;
    let counts = set.counts();
    let layout = h.layout()?;
    let px = data.len() / h.stride;
    let mut pixels = Vec::with_capacity(px);
    let mut sols = Vec::with_capacity(px);
    for s in data.chunks_exact(h.stride) {
        let m = s[SUM_COUNT].max(1.0);
        let le = DVec3::new(s[0], s[1], s[2]) / m;
        let (v, sol) = match est.row().image {
            ImageFrom::Solve => {
                // Every vertex system's Eq. 16 (paths: with its vertex groups;
                // adaptive allocation: Σ f S, Σ W̃ and M_k as summed, mis::allocated).
                let mut v = le;
                let mut first = None;
                for sys in 0..layout.systems() {
                    let o = layout.system_sums_of(s, &counts, sys);
                    let sol = o.solve();
                    v += o.estimate(&sol.alpha);
                    first = first.or(Some(sol));
                }
                (v, first)
            }
            ImageFrom::MeanOfSamples => (le, None),
        };
        pixels.push(v.to_array().map(|c| if c.is_finite() { c as f32 } else { 0.0 }));
        sols.push(sol);
    }
    Ok((pixels, sols))
}

/// The `--aov` layers of the pixels of `data` and their solutions (none
/// when a pixel has no solution: the heuristic estimators).
pub fn aov_layers_of(h: &AccumHeader, data: &[f64], sols: &[Option<Solution>]) -> Result<Vec<(String, Vec<f32>)>> {
    let set = h.technique_set()?;
    let n = set.len();
    let px = sols.len();
    let layout = h.layout()?;
    let (systems, ss) = (layout.systems(), layout.solved_stride());
    let counts = set.counts();
    let mut solved = vec![0.0f64; px * ss];
    for (p, s) in sols.iter().enumerate() {
        let Some(s) = s else { return Ok(Vec::new()) };
        let o = &mut solved[p * ss..];
        o[SOLVED_COND] = if s.cond.is_finite() { s.cond } else { 3.0e38 };
        // Paths: the further systems' α (the estimate solved them too).
        let mut alphas = vec![s.alpha];
        for sys in 1..systems {
            alphas.push(system_sums(&data[p * h.stride..(p + 1) * h.stride], &counts, h.aov, sys).solve().alpha);
        }
        for (k, alpha) in alphas.iter().enumerate() {
            for j in 0..n {
                for c in 0..3 {
                    o[solved_alpha_index(j + k * n) + c] = alpha[j][c];
                }
            }
        }
    }
    let sums = if h.aov { Some((data, h.stride)) } else { None };
    Ok(aov_layers(&set, &h.path, h.allocated, px, &solved, sums))
}

/// AOV layers from per-pixel solved values [F, cond, α (per system)] and
/// optionally the AOV sums (README "AOV channels"); paths add, with the
/// sums, each vertex system's estimate and α (`path_layers`). `allocated`:
/// the solved values end with each pixel's counts (adaptive allocation).
pub fn aov_layers<T: Copy + Into<f64>>(
    set: &TechniqueSet,
    path: &PathDepth,
    allocated: bool,
    px: usize,
    solved: &[T],
    sums: Option<(&[T], usize)>,
) -> Vec<(String, Vec<f32>)> {
    let n = set.len();
    // The solved values' layout is the optimal estimator's.
    let layout = PixelLayout::new(crate::settings::Estimator::Optimal, n, sums.is_some(), *path, allocated);
    let ss = layout.solved_stride();
    let fin = |v: f64| if v.is_finite() { v as f32 } else { 0.0 };
    let sv = |i: usize| -> f64 { solved[i].into() };
    let mut out = Vec::new();
    for (i, (t, _)) in set.techniques.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            out.push((format!("alpha.{}.{ch}", t.name()), (0..px).map(|p| fin(sv(p * ss + solved_alpha_index(i) + c))).collect()));
        }
    }
    out.push(("cond.Y".to_string(), (0..px).map(|p| sv(p * ss + SOLVED_COND) as f32).collect()));
    let Some((sums, st)) = sums else { return out };
    let sm = |i: usize| -> f64 { sums[i].into() };
    let lum = LUMINANCE;
    let alpha_l = |p: usize, k: usize| (0..3).map(|c| lum[c] * sv(p * ss + solved_alpha_index(k) + c)).sum::<f64>();
    for (i, (t, _)) in set.techniques.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            let v = (0..px).map(|p| fin(sm(p * st + technique_image_index(n, i) + c) / sm(p * st + SUM_COUNT).max(1.0))).collect();
            out.push((format!("technique.{}.{ch}", t.name()), v));
        }
        let v = (0..px)
            .map(|p| {
                let w = p * st + weight_stats_index(n, i);
                if sm(w) <= 0.0 {
                    return 0.0;
                }
                // w_i = n_i p_i S + (α_i p_i − n_i p_i S α·p) / f  (luminance α)
                let mut m = sm(w + 1) + alpha_l(p, i) * sm(w + 2);
                for k in 0..n {
                    m -= alpha_l(p, k) * sm(w + 3 + k);
                }
                fin(m / sm(w))
            })
            .collect();
        out.push((format!("weight.{}.Y", t.name()), v));
    }
    if !path.is_direct() {
        out.extend(path_layers(set, &layout, px, solved, ss, sums, st));
    }
    out
}

/// Paths: per vertex system k = 1 … K its Eq. 16 estimate `direct.v<k>`
/// (the light its vertices' technique samples estimate, weighted by β; the
/// K-th holds every deeper vertex too) and its α, `alpha.v<k>.<tech>`.
fn path_layers<T: Copy + Into<f64>>(
    set: &TechniqueSet,
    layout: &PixelLayout,
    px: usize,
    solved: &[T],
    ss: usize,
    sums: &[T],
    st: usize,
) -> Vec<(String, Vec<f32>)> {
    let (n, systems) = (set.len(), layout.systems());
    let counts = set.counts();
    let fin = |v: f64| if v.is_finite() { v as f32 } else { 0.0 };
    let mut direct = vec![vec![[0.0f32; 3]; px]; systems];
    let mut pixel = vec![0.0f64; st];
    for p in 0..px {
        for (k, v) in pixel.iter_mut().enumerate() {
            *v = sums[p * st + k].into();
        }
        for (k, d) in direct.iter_mut().enumerate() {
            let mut alpha = [DVec3::ZERO; MAX_TECHNIQUES];
            for (j, a) in alpha.iter_mut().enumerate().take(n) {
                let i = p * ss + solved_alpha_index(j + k * n);
                *a = DVec3::new(solved[i].into(), solved[i + 1].into(), solved[i + 2].into());
            }
            // Adaptive allocation: the system's Σ f S, Σ W̃ and M_k as summed.
            let e = layout.system_sums_of(&pixel, &counts, k).estimate(&alpha);
            d[p] = e.to_array().map(fin);
        }
    }
    let mut out = Vec::new();
    for (k, d) in direct.iter().enumerate() {
        for (c, ch) in ["R", "G", "B"].iter().enumerate() {
            out.push((format!("direct.v{}.{ch}", k + 1), d.iter().map(|v| v[c]).collect()));
        }
        for (i, (t, _)) in set.techniques.iter().enumerate() {
            for (c, ch) in ["R", "G", "B"].iter().enumerate() {
                out.push((
                    format!("alpha.v{}.{}.{ch}", k + 1, t.name()),
                    (0..px).map(|p| fin(solved[p * ss + solved_alpha_index(i + k * n) + c].into())).collect(),
                ));
            }
        }
    }
    out
}

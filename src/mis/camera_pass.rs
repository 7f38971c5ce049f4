//! The camera pre-pass that trains light selections from what the camera
//! sees (the paper's "selection according to estimated light contribution,
//! shading point dependent"), shared by every trained distribution: the
//! training image, its points with their contributions, the grid over them.
//! Each selection's training sits beside it (`light_select_training.rs`,
//! `light_bvh_trained_training.rs`); `training.rs` runs the parts a render
//! needs.
//!
//! A pre-pass traces one camera ray per pixel of a training image (the
//! scene camera's aspect, `CameraTraining::points` pixels) through the
//! render's camera model. At every surface it finds, each emitter gets one
//! light sample (a point by the emitter's area table) with a shadow ray:
//! the luminance of f(wo, wi) · cos θ_i · Le · cos θ_l / d² / p_area, the
//! BSDF, both cosines, visibility and the emitter's radiance included. The
//! contributions summed per grid cell are the cells' distributions
//! (`LightSelection::from_points`, with a floor of the uniform distribution
//! so every emitter keeps a non-zero probability). The trained cut of the
//! light BVH (`mis::light_bvh_trained`) is trained the same way with one
//! sample per cut node instead of per emitter (a triangle by the BVH's
//! descent below the node, a uniform point on it): its cost does not grow
//! with the emitters. `train_parts` trains either or both (`Trains`). The
//! random numbers have a fixed key: the tables are a function of the scene
//! alone, so renders of any seed share them (and merge).

use super::light_select::{Fallback, Grid, LightSelection};
use super::shading::{camera_ray, first_hit, FirstHit, Shading};
use super::Trains;
use crate::scene::Scene;
use crate::util::color::luminance_f64;
use crate::util::rng::rand;
use glam::{DVec2, DVec3};

/// The random-number key of training (no render uses it).
pub const TRAINING_KEY: u32 = 0x7ca3_e1a5;

/// How the camera pre-pass trains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraTraining {
    /// Camera rays (one per pixel of the training image).
    pub points: usize,
    /// Fraction of the uniform distribution in every trained cell.
    pub floor: f64,
    /// Cells along the longest axis of the grid.
    pub grid_cells: u32,
    /// The grid spans the training points' bounds (else the scene's).
    pub visible_bounds: bool,
    /// What a cell no training point reached uses.
    pub empty: Fallback,
}

/// The default floor: 1 % of the uniform distribution in every cell
/// (docs/performance.md, "Trained selection from the camera": 5 % was
/// noisier on the corridor, no better on the staircase).
pub const FLOOR: f64 = 0.01;
/// The default grid: 8 cells along the longest axis of the scene's bounds.
/// 16 cells over the visible points' bounds were 8 % less noisy on the
/// corridor, but their tables push small scenes out of uniform memory:
/// 1.45× the render time there (docs/performance.md).
pub const GRID_CELLS: u32 = 8;

/// Shadow rays the default budget allows (camera rays × emitters): a
/// quarter and four times as many gave the same MSE on the corridor and
/// the staircase (docs/performance.md).
pub const TRAINING_SHADOW_RAYS: usize = 1 << 18;
/// Camera rays of the default budget: `TRAINING_SHADOW_RAYS` over the
/// emitters, between 32² and 128² rays.
pub fn default_points(emitters: usize) -> usize {
    (TRAINING_SHADOW_RAYS / emitters.max(1)).clamp(32 * 32, 128 * 128)
}

impl CameraTraining {
    pub fn for_scene(scene: &Scene) -> CameraTraining {
        CameraTraining { points: default_points(scene.emitters.len()), floor: FLOOR, grid_cells: GRID_CELLS, visible_bounds: false, empty: Fallback::Uniform }
    }
}

/// What a training pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainingStats {
    /// The training image (one camera ray per pixel; 0×0: no training).
    pub image: (u32, u32),
    /// Camera rays that found a surface to shade.
    pub points: usize,
    pub shadow_rays: usize,
    pub seconds: f64,
    /// Seconds of the two parts (`Trains`): the emitter tables and the cut.
    pub emitter_seconds: f64,
    pub cut_seconds: f64,
}

impl TrainingStats {
    pub fn camera_rays(&self) -> usize {
        self.image.0 as usize * self.image.1 as usize
    }
    /// Seconds the training of the parts `what` took (a render reading only
    /// those pays them; the light BVH's build is the scene's, not training).
    pub fn seconds_of(&self, what: Trains) -> f64 {
        self.emitter_seconds * what.emitters as u32 as f64 + self.cut_seconds * what.cut as u32 as f64
    }
}

/// The training image: the scene camera's aspect, about `points` pixels.
pub fn training_size(scene: &Scene, points: usize) -> (u32, u32) {
    let (w, h) = scene.camera.image_size(None, None);
    let aspect = w as f64 / h as f64;
    let th = ((points as f64 / aspect).sqrt().round() as u32).max(1);
    let tw = ((th as f64 * aspect).round() as u32).max(1);
    (tw, th)
}

/// A training point: where it is and its contribution per distribution entry.
pub type TrainingPoint = (DVec3, Vec<f64>);

/// The training points: one camera ray per pixel of the training image of
/// about `points` pixels, each surface it finds with `contributions` there
/// (from random numbers `r(dim)`, dims from 2 on free).
pub fn camera_points(
    scene: &Scene,
    none: &LightSelection,
    points: usize,
    key: u32,
    contributions: impl Fn(&Shading, &dyn Fn(u32) -> f32) -> Vec<f64> + Sync,
) -> ((u32, u32), Vec<TrainingPoint>) {
    let (tw, th) = training_size(scene, points);
    let rays = (tw * th) as usize;
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(1, 16);
    let chunk = rays.div_ceil(threads);
    let pixel = |i: usize| {
        let r = |d: u32| rand(key, i as u32, 0, d);
        let (o, d) = camera_ray(scene, tw, th, i as u32 % tw, i as u32 / tw, DVec2::new(r(0) as f64, r(1) as f64));
        let FirstHit::Surface(_, sh) = first_hit(scene, none, o, d) else { return None };
        Some((sh.x, contributions(&sh, &r)))
    };
    let work = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads).map(|k| s.spawn(move || (k * chunk..((k + 1) * chunk).min(rays)).filter_map(pixel).collect::<Vec<_>>())).collect();
        handles.into_iter().flat_map(|h| h.join().expect("training thread")).collect::<Vec<_>>()
    });
    ((tw, th), work)
}

/// The grid of `t` over the scene or over the training points.
pub fn training_grid(scene: &Scene, t: &CameraTraining, work: &[TrainingPoint]) -> Grid {
    let bounds = if t.visible_bounds && !work.is_empty() {
        let mut b = crate::util::geometry::Aabb::EMPTY;
        for (x, _) in work {
            b.grow(x.as_vec3());
        }
        b
    } else {
        scene.bounds()
    };
    Grid::over_with(&bounds, t.grid_cells)
}

/// The luminance of f(wo, wi) · cos θ_i · Le · |cos θ_l| / d² · V from the
/// point y of emitter triangle `tri` (normal n_l) at shading `sh` (divide by
/// the point's area density).
pub fn contribution(scene: &Scene, sh: &Shading, tri: usize, bary: DVec2, y: DVec3, n_l: DVec3) -> f64 {
    let dv = y - sh.x;
    let d2 = dv.length_squared();
    if d2 <= 0.0 {
        return 0.0;
    }
    let wi = dv / d2.sqrt();
    let cos_i = sh.n.dot(wi);
    if !sh.admits(wi) {
        return 0.0;
    }
    let cos_l = -n_l.dot(wi);
    let le = scene.emission(tri, bary.as_vec2(), cos_l > 0.0).as_dvec3();
    if le == DVec3::ZERO || sh.occluded_through(y - sh.origin(), 1.0 - 1e-3, tri) {
        return 0.0;
    }
    let f = sh.bsdf.eval(sh.n, sh.wo, wi) * le * cos_i;
    luminance_f64(f) * cos_l.abs() / d2
}

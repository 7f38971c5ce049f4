//! Light-selection training from what the camera sees (the paper's
//! "selection according to estimated light contribution, shading point
//! dependent").
//!
//! A pre-pass traces one camera ray per pixel of a training image (the
//! scene camera's aspect, `CameraTraining::points` pixels) through the
//! render's camera model. At every surface it finds, each emitter gets one
//! light sample (a point by the emitter's area table) with a shadow ray:
//! the luminance of f(wo, wi) · cos θ_i · Le · cos θ_l / d² / p_area, the
//! BSDF, both cosines, visibility and the emitter's radiance included. The
//! contributions summed per grid cell are the cells' distributions
//! (`LightSelection::from_points`, with a floor of the uniform distribution
//! so every emitter keeps a non-zero probability). The random numbers have
//! a fixed key: the tables are a function of the scene alone, so renders of
//! any seed share them (and merge).

use crate::mis::selection::{Fallback, Grid, LightSelection};
use crate::reference::shading::{camera_ray, first_hit, FirstHit};
use crate::scene::Scene;
use crate::util::color::luminance_f64;
use crate::util::rng::rand;
use glam::{DVec2, DVec3};
use std::time::Instant;

/// The random-number key of training (no render uses it).
const TRAINING_KEY: u32 = 0x7ca3_e1a5;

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
}

impl TrainingStats {
    pub fn camera_rays(&self) -> usize {
        self.image.0 as usize * self.image.1 as usize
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

/// `train` with the default budget, floor and grid.
pub fn train_default(scene: &Scene) -> (LightSelection, TrainingStats) {
    train(scene, &CameraTraining::for_scene(scene))
}

/// Train the light selection of `scene` from its camera (see the module
/// documentation). One emitter or none: the untrained selection.
pub fn train(scene: &Scene, t: &CameraTraining) -> (LightSelection, TrainingStats) {
    let t0 = Instant::now();
    let ne = scene.emitters.len();
    if ne <= 1 {
        return (LightSelection::untrained(scene), TrainingStats { seconds: t0.elapsed().as_secs_f64(), ..Default::default() });
    }
    let (tw, th) = training_size(scene, t.points);
    // The shading needs a selection; training samples each emitter itself.
    let none = LightSelection::untrained(scene);
    let rays = (tw * th) as usize;
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(1, 16);
    let chunk = rays.div_ceil(threads);
    let work: Vec<(DVec3, Vec<f64>)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                let none = &none;
                s.spawn(move || (k * chunk..((k + 1) * chunk).min(rays)).filter_map(|i| train_pixel(scene, none, tw, th, i as u32)).collect::<Vec<_>>())
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("training thread")).collect()
    });
    let bounds = if t.visible_bounds && !work.is_empty() {
        let mut b = crate::util::geometry::Aabb::EMPTY;
        for (x, _) in &work {
            b.grow(x.as_vec3());
        }
        b
    } else {
        scene.bounds()
    };
    let grid = Grid::over_with(&bounds, t.grid_cells);
    let stats = TrainingStats { image: (tw, th), points: work.len(), shadow_rays: work.len() * ne, seconds: 0.0 };
    let selection = LightSelection::from_points(scene, grid, work.into_iter().map(|(x, c)| (grid.cell(x.as_vec3()), c)), t.floor, t.empty, none.bvh.clone());
    (selection, TrainingStats { seconds: t0.elapsed().as_secs_f64(), ..stats })
}

/// One training pixel: the point its camera ray shades and every
/// emitter's estimated contribution there (None: no surface to shade).
fn train_pixel(scene: &Scene, none: &LightSelection, tw: u32, th: u32, pixel: u32) -> Option<(DVec3, Vec<f64>)> {
    let r = |d: u32| rand(TRAINING_KEY, pixel, 0, d);
    let (o, d) = camera_ray(scene, tw, th, pixel % tw, pixel / tw, DVec2::new(r(0) as f64, r(1) as f64));
    let FirstHit::Surface(_, sh) = first_hit(scene, none, o, d) else { return None };
    let mut c = vec![0.0; scene.emitters.len()];
    let origin = sh.x + sh.ng * sh.eps;
    for e in 0..scene.emitters.len() {
        let dim = 2 + 3 * e as u32;
        let lp = scene.emitters.point_on(&scene.triangles, e, r(dim), [r(dim + 1), r(dim + 2)]);
        let y = lp.y;
        let dv = y - sh.x;
        let d2 = dv.length_squared();
        if d2 <= 0.0 {
            continue;
        }
        let wi = dv / d2.sqrt();
        let cos_i = sh.n.dot(wi);
        if cos_i <= 0.0 || sh.ng.dot(wi) <= 0.0 {
            continue;
        }
        let cos_l = -lp.normal.dot(wi);
        let le = scene.emission(lp.tri, lp.bary.as_vec2(), cos_l > 0.0).as_dvec3();
        if le == DVec3::ZERO || scene.occluded(origin, y - origin, 1.0 - 1e-3) {
            continue;
        }
        let f = sh.bsdf.eval(sh.n, sh.wo, wi) * le * cos_i;
        c[e] = luminance_f64(f) * cos_l.abs() / d2 / lp.pdf_area;
    }
    Some((sh.x, c))
}

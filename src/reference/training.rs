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
//! so every emitter keeps a non-zero probability). The trained cut of the
//! light BVH (`mis::light_bvh_trained`) is trained the same way with one
//! sample per cut node instead of per emitter (a triangle by the BVH's
//! descent below the node, a uniform point on it): its cost does not grow
//! with the emitters. `train_parts` trains either or both (`Trains`). The
//! random numbers have a fixed key: the tables are a function of the scene
//! alone, so renders of any seed share them (and merge).

use crate::mis::light_bvh_trained::{self, TrainedCut};
use crate::mis::light_select::{Fallback, Grid, LightSelection};
use crate::mis::Trains;
use crate::reference::shading::{camera_ray, first_hit, FirstHit, Shading};
use crate::scene::Scene;
use crate::util::color::luminance_f64;
use crate::util::rng::rand;
use crate::util::sampling::uniform_triangle;
use glam::{DVec2, DVec3};
use std::sync::Arc;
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

/// `train` with the default budget, floor and grid.
pub fn train_default(scene: &Scene) -> (LightSelection, TrainingStats) {
    train(scene, &CameraTraining::for_scene(scene))
}

/// `train_parts` with the default budget, floor and grid.
pub fn train_default_parts(scene: &Scene, what: Trains) -> (LightSelection, TrainingStats) {
    train_parts(scene, &CameraTraining::for_scene(scene), what)
}

/// Train the light selection of `scene` from its camera (see the module
/// documentation): every trained distribution.
pub fn train(scene: &Scene, t: &CameraTraining) -> (LightSelection, TrainingStats) {
    train_parts(scene, t, Trains::ALL)
}

/// `train` of the distributions `what` names only (the others untrained):
/// the emitter tables cost a shadow ray per emitter and training point, the
/// cut's one per cut node.
pub fn train_parts(scene: &Scene, t: &CameraTraining, what: Trains) -> (LightSelection, TrainingStats) {
    let mut selection = LightSelection::untrained(scene);
    let mut stats = TrainingStats::default();
    if what.emitters && scene.emitters.len() > 1 {
        let t1 = Instant::now();
        let (s, st) = train_emitters(scene, t, &selection);
        (selection, stats) = (s, TrainingStats { emitter_seconds: t1.elapsed().as_secs_f64(), ..st });
    }
    if what.cut && !selection.bvh.is_empty() {
        let t1 = Instant::now();
        let (cut, st) = train_cut(scene, t, &selection);
        selection.cut = Arc::new(cut);
        let cut_seconds = t1.elapsed().as_secs_f64();
        stats = TrainingStats {
            image: st.image.max(stats.image),
            points: stats.points + st.points,
            shadow_rays: stats.shadow_rays + st.shadow_rays,
            cut_seconds,
            ..stats
        };
    }
    (selection, TrainingStats { seconds: stats.emitter_seconds + stats.cut_seconds, ..stats })
}

/// A training point: where it is and its contribution per distribution entry.
type TrainingPoint = (DVec3, Vec<f64>);

/// The training points: one camera ray per pixel of the training image of
/// about `points` pixels, each surface it finds with `contributions` there
/// (from random numbers `r(dim)`, dims from 2 on free).
fn camera_points(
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
fn training_grid(scene: &Scene, t: &CameraTraining, work: &[TrainingPoint]) -> Grid {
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

/// The per-cell distributions over emitters: each emitter gets one light
/// sample (a point by the emitter's area table) per training point.
fn train_emitters(scene: &Scene, t: &CameraTraining, none: &LightSelection) -> (LightSelection, TrainingStats) {
    let ne = scene.emitters.len();
    let (image, work) = camera_points(scene, none, t.points, TRAINING_KEY, |sh, r| {
        (0..ne)
            .map(|e| {
                let dim = 2 + 3 * e as u32;
                let lp = scene.emitters.point_on(&scene.triangles, e, r(dim), [r(dim + 1), r(dim + 2)]);
                contribution(scene, sh, lp.tri, lp.bary, lp.y, lp.normal) / lp.pdf_area
            })
            .collect()
    });
    let grid = training_grid(scene, t, &work);
    let stats = TrainingStats { image, points: work.len(), shadow_rays: work.len() * ne, ..Default::default() };
    let selection = LightSelection::from_points(scene, grid, work.into_iter().map(|(x, c)| (grid.cell(x.as_vec3()), c)), t.floor, t.empty, none.bvh.clone());
    (selection, stats)
}

/// The per-cell distributions over the light BVH's cut
/// (`mis::light_bvh_trained`): each cut node gets one sample per training
/// point (a triangle by the BVH's descent below it, a uniform point on it).
/// The training image has `default_points(cut nodes)` pixels; the floor
/// and grid are `t`'s.
fn train_cut(scene: &Scene, t: &CameraTraining, none: &LightSelection) -> (TrainedCut, TrainingStats) {
    let bvh = &none.bvh;
    let nodes = light_bvh_trained::cut(bvh, light_bvh_trained::CUT_SIZE);
    let points = default_points(nodes.len());
    let (image, work) = camera_points(scene, none, points, TRAINING_KEY ^ 0x5a5a, |sh, r| {
        nodes
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                let dim = 2 + 3 * k as u32;
                let Some((tri, q)) = bvh.sample_below(c as usize, sh.x, sh.n, r(dim)) else { return 0.0 };
                let g = &scene.triangles[tri];
                let bary = uniform_triangle(r(dim + 1) as f64, r(dim + 2) as f64);
                let p = g.p.map(|v| v.as_dvec3());
                let y = p[0] + (p[1] - p[0]) * bary.x + (p[2] - p[0]) * bary.y;
                let cr = (p[1] - p[0]).cross(p[2] - p[0]);
                let area = 0.5 * cr.length();
                contribution(scene, sh, tri, bary, y, cr / (2.0 * area)) * area / q
            })
            .collect()
    });
    let grid = training_grid(scene, t, &work);
    let stats = TrainingStats { image, points: work.len(), shadow_rays: work.len() * nodes.len(), ..Default::default() };
    let cut = TrainedCut::from_points(bvh, grid, nodes, work.into_iter().map(|(x, c)| (grid.cell(x.as_vec3()), c)), t.floor);
    (cut, stats)
}

/// The luminance of f(wo, wi) · cos θ_i · Le · |cos θ_l| / d² · V from the
/// point y of emitter triangle `tri` (normal n_l) at shading `sh` (divide by
/// the point's area density).
fn contribution(scene: &Scene, sh: &Shading, tri: usize, bary: DVec2, y: DVec3, n_l: DVec3) -> f64 {
    let dv = y - sh.x;
    let d2 = dv.length_squared();
    if d2 <= 0.0 {
        return 0.0;
    }
    let wi = dv / d2.sqrt();
    let cos_i = sh.n.dot(wi);
    if cos_i <= 0.0 || sh.ng.dot(wi) <= 0.0 {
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

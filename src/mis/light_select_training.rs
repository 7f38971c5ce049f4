//! Training of the emitter tables of `light_select.rs` (the `trained` and
//! `nomax` selections): per grid cell, a distribution over emitters from
//! the camera pre-pass (`camera_pass.rs`).

use super::camera_pass::{camera_points, contribution, training_grid, CameraTraining, TrainingStats, TRAINING_KEY};
use super::light_select::LightSelection;
use crate::scene::Scene;

/// The per-cell distributions over emitters: each emitter gets one light
/// sample (a point by the emitter's area table) per training point.
pub fn train_emitters(scene: &Scene, t: &CameraTraining, none: &LightSelection) -> (LightSelection, TrainingStats) {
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

//! Training of the light BVH's trained cut (`light_bvh_trained.rs`): per
//! grid cell, a distribution over the cut's nodes from the camera pre-pass
//! (`camera_pass.rs`).

use super::camera_pass::{camera_points, contribution, default_points, training_grid, CameraTraining, TrainingStats, TRAINING_KEY};
use super::light_bvh_trained::{self, TrainedCut};
use super::light_select::LightSelection;
use crate::scene::Scene;
use crate::util::sampling::uniform_triangle;

/// The per-cell distributions over the light BVH's cut
/// (`mis::light_bvh_trained`): each cut node gets one sample per training
/// point (a triangle by the BVH's descent below it, a uniform point on it).
/// The training image has `default_points(cut nodes)` pixels; the floor
/// and grid are `t`'s.
pub fn train_cut(scene: &Scene, t: &CameraTraining, none: &LightSelection) -> (TrainedCut, TrainingStats) {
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

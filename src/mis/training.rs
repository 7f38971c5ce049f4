//! Light-selection training: the parts a render's techniques read
//! (`Trains`, from the selections' rows), each by its selection's own
//! training (`light_select_training.rs`, `light_bvh_trained_training.rs`)
//! on the camera pre-pass (`camera_pass.rs`).

pub use super::camera_pass::{default_points, training_size, CameraTraining, TrainingStats, FLOOR, GRID_CELLS, TRAINING_SHADOW_RAYS};
use super::light_bvh_trained_training::train_cut;
use super::light_select::LightSelection;
use super::light_select_training::train_emitters;
use super::Trains;
use crate::scene::Scene;
use std::sync::Arc;
use std::time::Instant;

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

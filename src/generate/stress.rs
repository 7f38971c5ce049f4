//! The stress scenes of `assets/stress/` (regenerate with `omis gen-assets
//! assets`): pdf ratios of 1e4–1e8, near-mirror GGX, grazing views, an
//! emitter occluded from everything, 64 lights over four orders of magnitude
//! of power, pixels that see only background.

use super::cornell::{cornell_with, CornellOptions};
use super::many_lights::many_lights_with;

/// (file stem, glTF text) of every stress scene.
pub fn stress_scenes() -> Vec<(&'static str, String)> {
    let base = || CornellOptions::standard(false);
    let std_area = 0.5f32 * 0.4;
    let tiny = 0.005f32 * 0.004;
    let ceiling = 1.998f32 * 1.998;
    vec![
        // A light 1/100 of the Cornell light's side at the same power.
        ("tiny-light", cornell_with(&CornellOptions { light_half: [0.0025, 0.002], light_strength: 15.0 * std_area / tiny, ..base() })),
        // The whole ceiling, dim, at the same power.
        ("ceiling-light", cornell_with(&CornellOptions { light_half: [0.999, 0.999], light_strength: 15.0 * std_area / ceiling, ..base() })),
        // Near-mirror metal blocks (roughness 0.001 and 0.01) beside diffuse walls.
        ("near-mirror", cornell_with(&CornellOptions { glossy: Some((0.001, 0.01)), ..base() })),
        // The camera just above the floor: grazing views of it.
        ("grazing", cornell_with(&CornellOptions { camera: ([0.0, 0.03, 2.5], [0.0, 0.0, 0.0, 1.0], 0.5), ..base() })),
        // An extra emitter enclosed by the tall block.
        ("occluded-emitter", cornell_with(&CornellOptions { occluded_emitter: true, ..base() })),
        // A 100° field of view: the outer pixels see only background (f = 0).
        ("background", cornell_with(&CornellOptions { camera: ([0.0, 1.0, 3.9], [0.0, 0.0, 0.0, 1.0], 100f32.to_radians()), ..base() })),
        // 64 lamps, strengths 0.05 … 500.
        ("64-lights", many_lights_with(64)),
    ]
}

//! Glass test scenes with answers known exactly (issue 48; the Cornell box
//! with glass is `cornell::CornellOptions::glass`, the furnace with a glass
//! cube `furnace::furnace_with_glass`).

use super::cornell::{glass, Builder};
use serde_json::json;

/// A slab of glass 1 thick (ior 1.5, the volume's `attenuation` colour at
/// distance 1) across the view of a camera at the origin looking down −z
/// with a vertical field of view of 0.02 rad: 100 wide, so no camera ray
/// leaves through its sides. Under a white sky its radiance is
/// F + (1 − F)² a / (1 − F a), a the colour, F the Fresnel reflectance at
/// normal incidence: every internal bounce exits into the sky.
pub fn slab_gltf(attenuation: [f32; 3]) -> String {
    let mut b = Builder::new();
    let (l, h, z0, z1) = (-50.0f32, 50.0f32, -1.5f32, -0.5f32);
    let quads = [
        ([[l, l, z1], [h, l, z1], [h, h, z1], [l, h, z1]], [0.0, 0.0, 1.0]),
        ([[l, l, z0], [h, l, z0], [h, h, z0], [l, h, z0]], [0.0, 0.0, -1.0]),
        ([[l, l, z0], [h, l, z0], [h, l, z1], [l, l, z1]], [0.0, -1.0, 0.0]),
        ([[l, h, z0], [h, h, z0], [h, h, z1], [l, h, z1]], [0.0, 1.0, 0.0]),
        ([[l, l, z0], [l, h, z0], [l, h, z1], [l, l, z1]], [-1.0, 0.0, 0.0]),
        ([[h, l, z0], [h, h, z0], [h, h, z1], [h, l, z1]], [1.0, 0.0, 0.0]),
    ];
    let mesh = b.mesh("slab", &quads, 0);
    let nodes = vec![json!({ "mesh": mesh }), json!({ "camera": 0 })];
    b.document("omis glass slab (src/generate/glass.rs)", nodes, vec![glass("slab", [1.0; 3], 1.5, Some((attenuation, 1.0)))], 0.02, 1.0)
}

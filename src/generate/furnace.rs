//! The white furnace (`omis gen-scene furnace`): a closed cube whose six
//! inward-facing walls all emit radiance Le and reflect diffusely with
//! albedo ρ, the camera at its centre. Every pixel's radiance is known
//! exactly: Le · Σ_{j<D} ρ^j for `--max-depth D`, Le / (1 − ρ) unbounded —
//! the test of a path renderer's estimators (docs/gi-design.md).

use super::cornell::Builder;
use serde_json::json;

/// Emitted radiance of the shipped furnace.
pub const LE: f32 = 0.5;
/// Albedo of the shipped furnace.
pub const RHO: f32 = 0.5;

/// Exact radiance at every pixel for `max_depth` (−1: unbounded).
pub fn radiance(le: f64, rho: f64, max_depth: i32) -> f64 {
    if max_depth < 0 {
        le / (1.0 - rho)
    } else {
        (0..max_depth).map(|j| le * rho.powi(j)).sum()
    }
}

/// The glTF text of a furnace of radiance `le` and albedo `rho`.
pub fn furnace_gltf(le: f32, rho: f32) -> String {
    furnace_with_glass(le, rho, None)
}

/// The furnace with a lossless glass cube in front of the camera
/// (`Some((thin, roughness))`: thin-walled or a refracting volume of ior
/// 1.5, white): smooth glass neither emits nor absorbs, so unbounded paths
/// still find Le / (1 − ρ) at every pixel (issue 48's furnace per
/// material); rough glass loses what single scattering does.
pub fn furnace_with_glass(le: f32, rho: f32, glass: Option<(bool, f32)>) -> String {
    let mut b = Builder::new();
    let (l, h) = (-1.0f32, 1.0f32);
    let quads = [
        ([[l, l, l], [h, l, l], [h, l, h], [l, l, h]], [0.0, 1.0, 0.0]),
        ([[l, h, l], [h, h, l], [h, h, h], [l, h, h]], [0.0, -1.0, 0.0]),
        ([[l, l, l], [l, h, l], [l, h, h], [l, l, h]], [1.0, 0.0, 0.0]),
        ([[h, l, l], [h, h, l], [h, h, h], [h, l, h]], [-1.0, 0.0, 0.0]),
        ([[l, l, l], [h, l, l], [h, h, l], [l, h, l]], [0.0, 0.0, 1.0]),
        ([[l, l, h], [h, l, h], [h, h, h], [l, h, h]], [0.0, 0.0, -1.0]),
    ];
    let mesh = b.mesh("walls", &quads, 0);
    let material = json!({
        "name": "furnace",
        "pbrMetallicRoughness": { "baseColorFactor": [rho, rho, rho, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
        "emissiveFactor": [1.0, 1.0, 1.0],
        "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": le }, "KHR_materials_specular": { "specularFactor": 0.0 } }
    });
    let mut nodes = vec![json!({ "mesh": mesh }), json!({ "camera": 0, "translation": [0.0, 0.0, 0.0] })];
    let mut materials = vec![material];
    if let Some((thin, roughness)) = glass {
        materials.push(super::glass::rough_glass("glass", [1.0; 3], 1.5, roughness, (!thin).then_some(([1.0; 3], 1.0))));
        let mut cube = super::interior::Mesh::default();
        cube.cuboid([-0.3, -0.3, -0.8], [0.3, 0.3, -0.2]);
        nodes.push(json!({ "mesh": b.mesh_indexed("glass", &cube.pos, &cube.idx, 1) }));
    }
    b.document("omis gen-scene furnace", nodes, materials, 1.2, 1.0)
}

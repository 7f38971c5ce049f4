//! Glass scenes (issue 48): the Cornell box with a clear glass sphere and a
//! block of tinted rough glass (`omis gen-scene glass`), and a slab with an
//! answer known exactly (the furnace with a glass cube is
//! `furnace::furnace_with_glass`).

use super::cornell::{cornell_with, Builder, CornellOptions};
use super::interior::Mesh;
use serde_json::{json, Value};

/// The Cornell box with glass instead of its blocks.
pub fn cornell_glass_gltf() -> String {
    cornell_with(&CornellOptions { objects: Some(glass_objects), ..CornellOptions::standard(false) })
}

/// A smooth glass material: transmission 1, index `ior`, a volume with
/// `attenuation` (colour, distance) or none (thin-walled).
pub fn glass(name: &str, rgb: [f32; 3], ior: f32, volume: Option<([f32; 3], f32)>) -> Value {
    rough_glass(name, rgb, ior, 0.0, volume)
}

/// `glass` of glTF roughness `roughness` (GGX α = roughness²).
pub fn rough_glass(name: &str, rgb: [f32; 3], ior: f32, roughness: f32, volume: Option<([f32; 3], f32)>) -> Value {
    let mut ext = json!({ "KHR_materials_transmission": { "transmissionFactor": 1.0 }, "KHR_materials_ior": { "ior": ior } });
    if let Some((c, d)) = volume {
        ext["KHR_materials_volume"] = json!({ "thicknessFactor": 1.0, "attenuationColor": c, "attenuationDistance": d });
    }
    json!({
        "name": name,
        "pbrMetallicRoughness": { "baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0], "metallicFactor": 0.0, "roughnessFactor": roughness },
        "extensions": ext
    })
}

/// The glass box's objects: a clear smooth sphere on the floor and a
/// closed block of green-tinted rough glass (roughness 0.3; 0.8 of green
/// light left after 0.4 m).
fn glass_objects(b: &mut Builder, materials: &mut Vec<Value>) -> Vec<Value> {
    materials.push(glass("clear glass", [1.0, 1.0, 1.0], 1.5, Some(([1.0, 1.0, 1.0], 1.0))));
    materials.push(rough_glass("green rough glass", [1.0, 1.0, 1.0], 1.5, 0.3, Some(([0.35, 0.8, 0.5], 0.4))));
    let mut sphere = Mesh::default();
    sphere.sphere([0.4, 0.35, 0.3], 0.35, 48, 24);
    let s = b.mesh_indexed("glass-sphere", &sphere.pos, &sphere.idx, materials.len() - 2);
    let mut block = Mesh::default();
    block.cuboid([-0.25, 0.0, -0.25], [0.25, 1.0, 0.25]);
    let k = b.mesh_indexed("glass-block", &block.pos, &block.idx, materials.len() - 1);
    let a = 17f32.to_radians() * 0.5;
    vec![
        json!({ "name": "sphere", "mesh": s }),
        json!({ "name": "block", "mesh": k, "translation": [-0.35, 0.001, -0.3], "rotation": [0.0, a.sin(), 0.0, a.cos()] }),
    ]
}

/// A slab of glass 1 thick (ior 1.5, the volume's `attenuation` colour at
/// distance 1) across the view of a camera at the origin looking down −z
/// with a vertical field of view of 0.02 rad: 100 wide, so no camera ray
/// leaves through its sides. Under a white sky its radiance is
/// F + (1 − F)² a / (1 − F a), a the colour, F the Fresnel reflectance at
/// normal incidence: every internal bounce exits into the sky.
pub fn slab_gltf(attenuation: [f32; 3]) -> String {
    let mut b = Builder::new();
    let mut slab = Mesh::default();
    slab.cuboid([-50.0, -50.0, -1.5], [50.0, 50.0, -0.5]);
    let mesh = b.mesh_indexed("slab", &slab.pos, &slab.idx, 0);
    let nodes = vec![json!({ "mesh": mesh }), json!({ "camera": 0 })];
    b.document("omis glass slab (src/generate/glass.rs)", nodes, vec![glass("slab", [1.0; 3], 1.5, Some((attenuation, 1.0)))], 0.02, 1.0)
}

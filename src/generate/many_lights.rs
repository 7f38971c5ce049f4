//! Generator of `assets/many-lights.gltf`: a corridor of four rooms joined by
//! doorways (strong occlusion), lit by 24 small one-sided ceiling lamps whose
//! strengths span four orders of magnitude — the setting where trained light
//! selection matters. Regenerate with `omis gen-assets assets`.
//!
//! Hall: x ∈ [0, 12], y ∈ [0, 3], z ∈ [−1.5, 1.5]; partitions at x = 3, 6, 9
//! with a doorway z ∈ [−0.5, 0.5], y ∈ [0, 2.2]. The camera stands in the first
//! room looking down the corridor (+x).

use super::cornell::{lambert, Builder, V3};
use serde_json::json;

pub const LAMPS: usize = 24;

/// Strength of lamp k of n: 0.05 · 10^(4k/(n−1)), so 0.05 … 500.
pub fn lamp_strength(k: usize, n: usize) -> f32 {
    0.05 * 10f32.powf(4.0 * k as f32 / (n - 1) as f32)
}

pub fn many_lights_gltf() -> String {
    many_lights_with(LAMPS)
}

/// The corridor with `lamps` lamps (a multiple of 4: the same number per room).
pub fn many_lights_with(lamps: usize) -> String {
    let mut b = Builder::new();
    let mut materials = vec![
        lambert("wall", [0.7, 0.7, 0.68]),
        lambert("partition", [0.55, 0.5, 0.45]),
        json!({ "name": "glossy-floor", "pbrMetallicRoughness": { "baseColorFactor": [0.45, 0.42, 0.4, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.35 } }),
    ];
    let up = [0.0, 1.0, 0.0];
    let down = [0.0, -1.0, 0.0];
    let (x1, y1, z0, z1) = (12.0f32, 3.0f32, -1.5f32, 1.5f32);
    let q = |c: [V3; 4], n: V3| (c, n);
    let floor = b.mesh("floor", &[q([[0.0, 0.0, z0], [x1, 0.0, z0], [x1, 0.0, z1], [0.0, 0.0, z1]], up)], 2);
    let room = b.mesh(
        "hall",
        &[
            q([[0.0, y1, z0], [x1, y1, z0], [x1, y1, z1], [0.0, y1, z1]], down),
            q([[0.0, 0.0, z0], [x1, 0.0, z0], [x1, y1, z0], [0.0, y1, z0]], [0.0, 0.0, 1.0]),
            q([[0.0, 0.0, z1], [x1, 0.0, z1], [x1, y1, z1], [0.0, y1, z1]], [0.0, 0.0, -1.0]),
            q([[0.0, 0.0, z0], [0.0, 0.0, z1], [0.0, y1, z1], [0.0, y1, z0]], [1.0, 0.0, 0.0]),
            q([[x1, 0.0, z0], [x1, 0.0, z1], [x1, y1, z1], [x1, y1, z0]], [-1.0, 0.0, 0.0]),
        ],
        0,
    );
    // Partitions: double-sided walls with a doorway, as three quads each.
    let mut part_quads = Vec::new();
    for &x in &[3.0f32, 6.0, 9.0] {
        for n in [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]] {
            let xo = x + 0.05 * n[0];
            part_quads.push(q([[xo, 0.0, z0], [xo, 0.0, -0.5], [xo, y1, -0.5], [xo, y1, z0]], n));
            part_quads.push(q([[xo, 0.0, 0.5], [xo, 0.0, z1], [xo, y1, z1], [xo, y1, 0.5]], n));
            part_quads.push(q([[xo, 2.2, -0.5], [xo, 2.2, 0.5], [xo, y1, 0.5], [xo, y1, -0.5]], n));
        }
    }
    let partitions = b.mesh("partitions", &part_quads, 1);
    let mut nodes = vec![json!({ "mesh": floor }), json!({ "mesh": room }), json!({ "mesh": partitions })];
    // Lamps: 6 per room in two rows, strengths interleaved so every room
    // mixes bright and dim ones; one material and one primitive per lamp.
    let h = 0.09f32;
    let per = lamps / 4;
    let stride = (1..lamps).find(|s| gcd(*s, lamps) == 1 && *s >= 7).unwrap_or(1);
    for k in 0..lamps {
        let slot = (k * stride) % lamps;
        let (room, i) = (slot / per, slot % per);
        let x = room as f32 * 3.0 + 0.6 + (i / 2) as f32 * (1.8 / ((per / 2).max(2) - 1) as f32);
        let z = if i % 2 == 0 { -0.8 } else { 0.8 };
        let y = y1 - 0.02;
        let tint = [[1.0, 0.85, 0.6], [0.7, 0.8, 1.0], [1.0, 0.95, 0.9]][k % 3];
        materials.push(json!({
            "name": format!("lamp{k}"),
            "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
            "emissiveFactor": tint,
            "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": lamp_strength(k, lamps) }, "KHR_materials_specular": { "specularFactor": 0.0 } }
        }));
        let m = b.mesh(&format!("lamp{k}"), &[q([[x - h, y, z - h], [x + h, y, z - h], [x + h, y, z + h], [x - h, y, z + h]], down)], materials.len() - 1);
        nodes.push(json!({ "mesh": m }));
    }
    let a = (-90f32).to_radians() * 0.5;
    nodes.push(json!({ "name": "camera", "camera": 0, "translation": [0.35, 1.5, 0.0], "rotation": [0.0, a.sin(), 0.0, a.cos()] }));
    b.document("omis many-lights generator (src/generate/many_lights.rs)", nodes, materials, 1.0, 1.5)
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

//! The many-light hall (`omis gen-scene lights OUT.gltf --count N`): a
//! 40 m × 40 m × 4 m hall with diffuse floor, walls and ceiling, 7 × 7 square
//! pillars as occluders, and N small one-sided emissive squares under the
//! ceiling in a √N × √N grid, each its own node (so its own emitter), of
//! mixed sizes (0.3–1 of their share of the grid), six colours and four
//! strengths; the total power does not depend on N. `max_size` (metres)
//! replaces the largest light's edge (0.6 × the grid's pitch, at most
//! 0.4 m): above the pitch, neighbours overlap in their plane (issue 43's
//! overlapping hall). `near_field`: the
//! lights hang 1 cm under the ceiling and face it (they light the ceiling
//! from 1 cm away; issue 33's near-contact case), the camera looks up.
//!
//! Units are metres, +y is up.

use super::cornell::{lambert, Builder, V3};
use super::interior::{camera_node, emitter, Mesh};
use serde_json::{json, Value};

/// The hall's extent along x and z, and its height.
pub const SIZE: f32 = 40.0;
pub const HEIGHT: f32 = 4.0;
/// The near-field lights' gap under the ceiling.
pub const NEAR_GAP: f32 = 0.01;
const COLOURS: [V3; 6] = [[1.0, 0.85, 0.7], [0.75, 0.85, 1.0], [1.0, 1.0, 1.0], [1.0, 0.6, 0.35], [0.6, 1.0, 0.7], [1.0, 0.7, 0.9]];
const STRENGTHS: [f32; 4] = [0.5, 1.0, 2.0, 4.0];

/// A hash of i to [0, 1).
fn hash01(i: u32, salt: u32) -> f32 {
    let mut h = i.wrapping_mul(0x9e37_79b9) ^ salt.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// The hall with `count` lights: (glTF text, its .bin buffer).
pub fn hall(bin_uri: &str, count: usize, near_field: bool, max_size: Option<f32>) -> (String, Vec<u8>) {
    let mut b = Builder::new();
    let (s, h) = (SIZE, HEIGHT);
    let mut materials =
        vec![lambert("floor", [0.5, 0.48, 0.45]), lambert("walls", [0.7, 0.7, 0.7]), lambert("ceiling", [0.8, 0.8, 0.8]), lambert("pillars", [0.6, 0.55, 0.5])];
    let mut floor = Mesh::default();
    floor.quad([[0.0, 0.0, 0.0], [s, 0.0, 0.0], [s, 0.0, s], [0.0, 0.0, s]], [0.0, 1.0, 0.0]);
    let mut walls = Mesh::default();
    walls.quad([[0.0, 0.0, 0.0], [s, 0.0, 0.0], [s, h, 0.0], [0.0, h, 0.0]], [0.0, 0.0, 1.0]);
    walls.quad([[0.0, 0.0, s], [s, 0.0, s], [s, h, s], [0.0, h, s]], [0.0, 0.0, -1.0]);
    walls.quad([[0.0, 0.0, 0.0], [0.0, 0.0, s], [0.0, h, s], [0.0, h, 0.0]], [1.0, 0.0, 0.0]);
    walls.quad([[s, 0.0, 0.0], [s, 0.0, s], [s, h, s], [s, h, 0.0]], [-1.0, 0.0, 0.0]);
    let mut ceiling = Mesh::default();
    ceiling.quad([[0.0, h, 0.0], [s, h, 0.0], [s, h, s], [0.0, h, s]], [0.0, -1.0, 0.0]);
    let mut pillars = Mesh::default();
    for i in 0..7 {
        for j in 0..7 {
            let (x, z) = (5.0 * (i + 1) as f32, 5.0 * (j + 1) as f32);
            pillars.cuboid([x - 0.3, 0.0, z - 0.3], [x + 0.3, h, z + 0.3]);
        }
    }
    let mut nodes = Vec::new();
    for (k, (name, m)) in [("floor", floor), ("walls", walls), ("ceiling", ceiling), ("pillars", pillars)].into_iter().enumerate() {
        let id = b.mesh_indexed(name, &m.pos, &m.idx, k);
        nodes.push(json!({ "name": name, "mesh": id }));
    }
    // One unit square per colour × strength, facing down (or up, near-field),
    // centred at the origin; each light is a node scaling and placing one.
    let n_facing: V3 = if near_field { [0.0, 1.0, 0.0] } else { [0.0, -1.0, 0.0] };
    let mut unit = Mesh::default();
    unit.quad([[-0.5, 0.0, -0.5], [0.5, 0.0, -0.5], [0.5, 0.0, 0.5], [-0.5, 0.0, 0.5]], n_facing);
    let mut meshes = Vec::new();
    for (c, rgb) in COLOURS.iter().enumerate() {
        for (k, st) in STRENGTHS.iter().enumerate() {
            materials.push(emitter(&format!("light-{c}-{k}"), *rgb, *st));
            meshes.push(b.mesh_indexed(&format!("light-{c}-{k}"), &unit.pos, &unit.idx, materials.len() - 1));
        }
    }
    let per_side = (count as f64).sqrt().ceil().max(1.0) as usize;
    let pitch = (s - 2.0) / per_side as f32;
    let largest = max_size.unwrap_or((0.6 * pitch).min(0.4));
    // Radiance scale: total power ≈ that of 10,000 lights of 0.15 m at strength 1.
    let mean_area = {
        let mut a = 0.0f64;
        for i in 0..count {
            a += (light_size(i as u32, largest) as f64).powi(2) * STRENGTHS[(i * 7 + 3) % STRENGTHS.len()] as f64;
        }
        a / count.max(1) as f64
    };
    let scale = (1e4 * 0.15f64 * 0.15 / (count.max(1) as f64 * mean_area)) as f32;
    let y = if near_field { h - NEAR_GAP } else { h - 0.05 };
    for i in 0..count {
        let (gx, gz) = (i % per_side, i / per_side);
        let x = 1.0 + pitch * (gx as f32 + 0.5);
        let z = 1.0 + pitch * (gz as f32 + 0.5);
        let w = light_size(i as u32, largest);
        let m = meshes[(i * 5 + 1) % COLOURS.len() * STRENGTHS.len() + (i * 7 + 3) % STRENGTHS.len()];
        nodes.push(json!({ "mesh": m, "translation": [x, y, z], "scale": [w, 1.0, w] }));
    }
    scale_strengths(&mut materials[4..], scale);
    let (eye, at) = if near_field { ([12.5, 1.6, 12.5], [19.0, h, 17.5]) } else { ([2.5, 1.7, 2.5], [20.0, 1.0, 16.0]) };
    nodes.push(camera_node(eye, at));
    let what = if near_field { "near-field many-light hall" } else { "many-light hall" };
    // One line: a million nodes pretty-printed would be 250 MB.
    let (doc, bin) = b.document_value(&format!("omis {what} generator (src/generate/hall.rs), {count} lights"), nodes, materials, 1.0, 1.5, bin_uri);
    (serde_json::to_string(&doc).expect("json") + "\n", bin)
}

/// Edge of light i: 0.3–1 of the largest edge.
fn light_size(i: u32, largest: f32) -> f32 {
    largest * (0.3 + 0.7 * hash01(i, 0x51))
}

/// Scales the emissive strength of the light materials.
fn scale_strengths(materials: &mut [Value], scale: f32) {
    for m in materials {
        let st = &mut m["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"];
        *st = json!(st.as_f64().unwrap_or(1.0) * scale as f64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    /// N lights, each its own emitter of two triangles, facing down (or up
    /// 1 cm under the ceiling); total power independent of N.
    #[test]
    fn the_hall_has_count_emitters() {
        let dir = std::env::temp_dir().join(format!("omis-hall-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut powers = Vec::new();
        for (count, near) in [(10usize, false), (300, false), (300, true)] {
            let path = dir.join(format!("hall-{count}-{near}.gltf"));
            let (text, bin) = hall("hall.bin", count, near, None);
            std::fs::write(&path, text).unwrap();
            std::fs::write(dir.join("hall.bin"), bin).unwrap();
            let scene = Scene::load(Some(&path)).unwrap();
            assert_eq!(scene.emitters.len(), count);
            assert_eq!(scene.emitters.triangle_count(), 2 * count);
            let ys: Vec<f32> = scene.emitters.list.iter().flat_map(|e| e.triangles.iter().map(|&t| scene.triangles[t as usize].p[0].y)).collect();
            let want = if near { HEIGHT - NEAR_GAP } else { HEIGHT - 0.05 };
            assert!(ys.iter().all(|y| (y - want).abs() < 1e-5), "{near}: {ys:?}");
            let t = scene.emitters.list[0].triangles[0] as usize;
            let up = scene.triangles[t].cross().y > 0.0;
            assert_eq!(up, near);
            powers.push(scene.emitters.list.iter().map(|e| e.power).sum::<f64>());
        }
        assert!((powers[0] / powers[1] - 1.0).abs() < 0.3, "{powers:?}");
        std::fs::remove_dir_all(&dir).ok();
    }
}

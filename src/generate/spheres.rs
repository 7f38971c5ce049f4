//! The bundled outdoor scene (`assets/spheres.gltf`, `assets/sky.exr`;
//! regenerate with `omis gen-assets assets`): glossy and diffuse spheres on a
//! ground plane with no emitter, lit by an environment — a sky with a sun,
//! `sky_with_sun`, an analytic model (not a measured one).

use super::cornell::{lambert, Builder};
use super::interior::{camera_node, Mesh};
use crate::util::image::Image;
use serde_json::{json, Value};

fn pbr(name: &str, rgb: [f32; 3], metallic: f32, roughness: f32) -> Value {
    json!({
        "name": name,
        "pbrMetallicRoughness": { "baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0], "metallicFactor": metallic, "roughnessFactor": roughness }
    })
}

/// The glTF text (buffers as data URIs).
pub fn spheres_gltf() -> String {
    let mut b = Builder::new();
    let materials = vec![
        lambert("ground", [0.5, 0.5, 0.48]),
        lambert("diffuse red", [0.7, 0.12, 0.1]),
        pbr("rough plastic", [0.1, 0.3, 0.7], 0.0, 0.45),
        pbr("glossy gold", [1.0, 0.78, 0.34], 1.0, 0.2),
        pbr("near mirror", [0.95, 0.95, 0.95], 1.0, 0.05),
    ];
    let mut nodes = Vec::new();
    let mut ground = Mesh::default();
    ground.quad([[-6.0, 0.0, -6.0], [6.0, 0.0, -6.0], [6.0, 0.0, 6.0], [-6.0, 0.0, 6.0]], [0.0, 1.0, 0.0]);
    let id = b.mesh_indexed("ground", &ground.pos, &ground.idx, 0);
    nodes.push(json!({ "name": "ground", "mesh": id }));
    for (k, x) in [-2.4f32, -0.8, 0.8, 2.4].iter().enumerate() {
        let mut m = Mesh::default();
        m.sphere([*x, 0.7, 0.0], 0.7, 48, 24);
        let name = format!("sphere {k}");
        let id = b.mesh_indexed(&name, &m.pos, &m.idx, k + 1);
        nodes.push(json!({ "name": name, "mesh": id }));
    }
    nodes.push(camera_node([0.0, 2.2, 6.5], [0.0, 0.6, 0.0]));
    b.document("omis spheres generator (src/generate/spheres.rs)", nodes, materials, 0.6, 1.5)
}

/// The size of `assets/sky.exr`.
pub const SKY_SIZE: (u32, u32) = (256, 128);

/// An analytic sky with a sun, equirectangular (the convention of
/// `scene::Environment`), linear RGB: blue at the zenith paling toward the
/// horizon, a warm glow around the sun, a dark ground below the horizon,
/// and a sun disc of 2° angular radius (wider than the real one, so a
/// 256 × 128 map resolves it) at 35° elevation, of radiance 600.
pub fn sky_with_sun(width: u32, height: u32) -> Image {
    let (el, az) = (35f64.to_radians(), 40f64.to_radians());
    let sun = [el.cos() * az.sin(), el.sin(), -el.cos() * az.cos()];
    let radius = 2f64.to_radians();
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for j in 0..height {
        let th = std::f64::consts::PI * (j as f64 + 0.5) / height as f64;
        for i in 0..width {
            let ph = std::f64::consts::TAU * (i as f64 + 0.5) / width as f64;
            let d = [th.sin() * ph.sin(), th.cos(), -th.sin() * ph.cos()];
            let cos_sun = (d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2]).clamp(-1.0, 1.0);
            let up = d[1];
            let c = if cos_sun.acos() < radius {
                [600.0, 570.0, 520.0]
            } else if up > 0.0 {
                let h = (1.0 - up).powi(3);
                let glow = 0.6 * ((cos_sun - 1.0) * 8.0).exp();
                [0.25 + 0.55 * h + glow, 0.45 + 0.4 * h + 0.8 * glow, 0.95 + 0.1 * h + 0.5 * glow]
            } else {
                [0.12, 0.11, 0.1]
            };
            pixels.push(c.map(|x| x as f32));
        }
    }
    Image { width, height, pixels }
}

//! `omis gen-assets DIR` (hidden): regenerate the bundled scenes of `assets/`.

use crate::generate::cornell::cornell_gltf;
use crate::generate::many_lights::many_lights_gltf;
use crate::generate::spheres::{sky_with_sun, spheres_gltf, SKY_SIZE};
use crate::generate::stress::stress_scenes;
use anyhow::Result;
use std::path::Path;

pub fn run(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut files = vec![
        ("cornell.gltf".to_string(), cornell_gltf(false)),
        ("cornell-glossy.gltf".into(), cornell_gltf(true)),
        ("many-lights.gltf".into(), many_lights_gltf()),
        ("spheres.gltf".into(), spheres_gltf()),
    ];
    std::fs::create_dir_all(dir.join("stress"))?;
    for (name, text) in stress_scenes() {
        files.push((format!("stress/{name}.gltf"), text));
    }
    for (name, text) in files {
        let p = dir.join(name);
        crate::util::atomic_file::write(&p, text.as_bytes())?;
    }
    crate::output::write_exr(&sky_with_sun(SKY_SIZE.0, SKY_SIZE.1), &dir.join("sky.exr"))
}

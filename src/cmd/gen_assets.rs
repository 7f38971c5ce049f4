//! `omis gen-assets DIR` (hidden): regenerate the bundled scenes of `assets/`.

use crate::scene::cornell::cornell_gltf;
use crate::scene::many_lights::many_lights_gltf;
use crate::scene::stress::stress_scenes;
use anyhow::{Context, Result};
use std::path::Path;

pub fn run(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut files = vec![
        ("cornell.gltf".to_string(), cornell_gltf(false)),
        ("cornell-glossy.gltf".into(), cornell_gltf(true)),
        ("many-lights.gltf".into(), many_lights_gltf()),
    ];
    std::fs::create_dir_all(dir.join("stress"))?;
    for (name, text) in stress_scenes() {
        files.push((format!("stress/{name}.gltf"), text));
    }
    for (name, text) in files {
        let p = dir.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(())
}

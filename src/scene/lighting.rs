//! A scene as the commands load it: the file, then its environment
//! (`--env FILE|none`, `--env-strength`, `--env-rotation`), with a uniform
//! white environment for a scene that has no other light. The warnings come
//! back as lines; the caller prints them (stderr, Python's `warnings`).

use super::env::Environment;
use super::model::Scene;
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Where a scene's environment comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvChoice {
    /// An equirectangular map (.exr, .hdr), `none` for no environment, or
    /// `None` for the default: none, except a uniform white one of radiance 1
    /// for a scene with no emitters and no punctual lights.
    pub map: Option<PathBuf>,
    /// Scale of the environment's radiance.
    pub strength: f32,
    /// Rotation about +Y, in degrees.
    pub rotation: f32,
}

impl Default for EnvChoice {
    fn default() -> EnvChoice {
        EnvChoice { map: None, strength: 1.0, rotation: 0.0 }
    }
}

impl Scene {
    /// `Scene::load` under the environment `env` chooses: the scene and its
    /// warnings (the loader's, then the environment's).
    pub fn load_lit(path: Option<&Path>, env: &EnvChoice) -> Result<(Scene, Vec<String>)> {
        let scene = Scene::load(path)?;
        let env_file = env.map.clone().filter(|p| p != Path::new("none"));
        let mut warnings = scene.warnings.clone();
        let env = match env.map.as_deref() {
            Some(p) if p == Path::new("none") => None,
            Some(p) => {
                let (e, warning) = Environment::load(p, env.strength, env.rotation)?;
                warnings.extend(warning);
                Some(e)
            }
            None if !scene.has_lights() => {
                warnings.push(format!(
                    "no emitters{}, no punctual lights and no --env: lit by a uniform white environment of radiance 1 (--env none renders black)",
                    if scene.emitters.is_empty() { "" } else { " but textured glow" }
                ));
                Some(Environment::uniform_white(env.strength, env.rotation)?)
            }
            None => None,
        };
        let mut scene = match env {
            Some(e) => scene.with_environment(e),
            None => scene,
        };
        scene.sources.extend(env_file);
        if scene.is_unlit() {
            warnings.push("scene has no emitters, no punctual lights and no environment: direct illumination is black".into());
        }
        Ok((scene, warnings))
    }
}

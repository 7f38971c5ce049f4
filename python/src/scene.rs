//! `omis.Scene`: a scene loaded once (triangles, BVH, emitters, light BVH),
//! with the light selections trained for it kept for later renders.

use crate::errors::{as_py, guarded, must_exist, Kind};
use omis::mis::light_select::LightSelection;
use omis::mis::training::{train_default_parts, TrainingStats};
use omis::mis::Trains;
use omis::scene::EnvChoice;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ffi::CString;
use std::path::PathBuf;
use std::sync::Mutex;

/// A scene: a glTF/GLB file, loaded once.
///
/// Scene(path, env=None, env_strength=1.0, env_rotation=0.0)
///
/// env: an environment map (.exr or .hdr, equirectangular, linear RGB), or
///     "none" (default: none, except that a scene with no emitters and no
///     punctual lights gets a uniform white environment of radiance 1), as
///     `omis --env`.
/// env_strength: scale of the environment's radiance.
/// env_rotation: rotation of the environment about +Y, in degrees.
///
/// The loader's warnings become Python warnings (UserWarning). Raises
/// OSError (FileNotFoundError) for a file that cannot be read or parsed,
/// ValueError for a bad strength or rotation.
#[pyclass(frozen, module = "omis")]
pub struct Scene {
    pub scene: omis::scene::Scene,
    /// The selections trained so far, per set of trained parts.
    trained: Mutex<Vec<(Trains, LightSelection, TrainingStats)>>,
}

impl Scene {
    fn from_loaded(py: Python<'_>, (scene, warnings): (omis::scene::Scene, Vec<String>)) -> PyResult<Scene> {
        let category = py.get_type::<PyUserWarning>();
        for w in warnings {
            PyErr::warn(py, category.as_any(), &CString::new(w.replace('\0', " ")).unwrap_or_default(), 2)?;
        }
        Ok(Scene { scene, trained: Mutex::new(Vec::new()) })
    }

    /// The light selection `what` names, trained once (and what it took).
    pub fn trained(&self, what: Trains) -> (LightSelection, TrainingStats) {
        let mut cache = self.trained.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, s, t)) = cache.iter().find(|(w, _, _)| *w == what) {
            return (s.clone(), *t);
        }
        let (s, t) = train_default_parts(&self.scene, what);
        cache.push((what, s.clone(), t));
        (s, t)
    }
}

fn load(py: Python<'_>, path: Option<PathBuf>, env: EnvChoice) -> PyResult<Scene> {
    if let Some(p) = &path {
        must_exist(p)?;
    }
    if let Some(p) = env.map.as_deref().filter(|p| *p != std::path::Path::new("none")) {
        must_exist(p)?;
    }
    if !(env.strength.is_finite() && env.strength >= 0.0) {
        return Err(pyo3::exceptions::PyValueError::new_err(format!("env_strength must be finite and non-negative, not {}", env.strength)));
    }
    if !env.rotation.is_finite() {
        return Err(pyo3::exceptions::PyValueError::new_err(format!("env_rotation must be finite, not {}", env.rotation)));
    }
    let loaded = py.detach(|| guarded(|| omis::scene::Scene::load_lit(path.as_deref(), &env).map_err(as_py(Kind::File))))?;
    Scene::from_loaded(py, loaded)
}

#[pymethods]
impl Scene {
    #[new]
    #[pyo3(signature = (path, env=None, env_strength=1.0, env_rotation=0.0))]
    fn new(py: Python<'_>, path: PathBuf, env: Option<PathBuf>, env_strength: f32, env_rotation: f32) -> PyResult<Scene> {
        load(py, Some(path), EnvChoice { map: env, strength: env_strength, rotation: env_rotation })
    }

    /// The embedded Cornell box (what `omis render` renders without a scene).
    #[staticmethod]
    #[pyo3(signature = (env=None, env_strength=1.0, env_rotation=0.0))]
    fn cornell(py: Python<'_>, env: Option<PathBuf>, env_strength: f32, env_rotation: f32) -> PyResult<Scene> {
        load(py, None, EnvChoice { map: env, strength: env_strength, rotation: env_rotation })
    }

    /// The scene's name (the file's stem, or "cornell").
    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }

    /// A dict: name, triangles, emitters, emissive_triangles, punctual_lights,
    /// environment (bool), bounds ((min xyz), (max xyz)), camera (position,
    /// forward, up, yfov in radians, aspect or None), default_size (width,
    /// height of a render without width and height), content_hash (what
    /// accumulator files check).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.scene;
        let d = PyDict::new(py);
        let v3 = |v: glam::Vec3| (v.x, v.y, v.z);
        d.set_item("name", &s.name)?;
        d.set_item("triangles", s.triangles.len())?;
        d.set_item("emitters", s.emitters.len())?;
        d.set_item("emissive_triangles", s.emitters.triangle_count())?;
        d.set_item("punctual_lights", s.punctual.len())?;
        d.set_item("environment", s.environment.is_some())?;
        let b = s.bounds();
        d.set_item("bounds", (v3(b.min), v3(b.max)))?;
        let c = PyDict::new(py);
        c.set_item("position", v3(s.camera.position))?;
        c.set_item("forward", v3(s.camera.forward))?;
        c.set_item("up", v3(s.camera.up))?;
        c.set_item("yfov", s.camera.yfov)?;
        c.set_item("aspect", s.camera.aspect)?;
        d.set_item("camera", c)?;
        d.set_item("default_size", s.camera.image_size(None, None))?;
        d.set_item("content_hash", format!("{:016x}", s.content_hash()))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("omis.Scene('{}': {} triangles, {} emitters)", self.scene.name, self.scene.triangles.len(), self.scene.emitters.len())
    }
}

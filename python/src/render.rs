//! `Device.render` (what `omis render` does, into numpy arrays), `omis.Render`,
//! `omis.Accumulators` and `omis.merge`.

use crate::arrays::{image_array, layers_dict};
use crate::errors::{as_py, guarded, to_py, Kind};
use crate::scene::Scene;
use omis::accum::{AccumHeader, Accumulators as Sums};
use omis::gpu::{GpuContext, Pipelines};
use omis::mis::light_select::LightSelection;
use omis::render::Renderer;
use omis::settings::{resolve_techniques, spp_within_budget, Method, PathDepth, Settings};
use omis::util::image::Image;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// `Device.render`'s arguments, named as `omis render`'s flags.
pub struct RenderArgs {
    /// None: 64, or with `seconds` no limit.
    pub spp: Option<u32>,
    /// Sample until this many seconds have passed (`omis render --seconds`).
    pub seconds: Option<f64>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub method: String,
    pub techniques: Option<String>,
    pub samples: Option<String>,
    pub preset: Option<String>,
    pub update_step: u32,
    pub seed: u32,
    pub max_depth: i32,
    pub rr_depth: u32,
    pub optimal_vertices: u32,
    pub aov: bool,
    pub accumulators: bool,
    pub tile: Option<(u32, u32)>,
    /// `--allocation fixed|adaptive`, `--allocation-tile`, `--pilot-spp`.
    pub allocation: String,
    pub allocation_tile: u32,
    pub pilot_spp: u32,
    /// `--allocation-costs`: "measured", "rays" or "C,C1,...".
    pub allocation_costs: String,
    /// `--allocation-min-gain`.
    pub allocation_min_gain: f64,
}

/// A list argument as the CLI spells it: a string as is, a list or tuple of
/// names joined by commas, a dict {name: n} as "name=n,...".
pub fn list_arg(v: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return s.extract::<String>();
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut parts = Vec::new();
        for (k, n) in d.iter() {
            parts.push(format!("{}={}", k.extract::<String>()?, n.extract::<u32>()?));
        }
        return Ok(parts.join(","));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let names: Vec<String> = v.extract()?;
        return Ok(names.join(","));
    }
    Err(PyValueError::new_err(format!("{what}: a string, a list of names or a dict, not {}", v.get_type().name()?)))
}

/// The settings of `a` for `scene` (their validation's errors: ValueError).
fn settings(scene: &omis::scene::Scene, a: &RenderArgs) -> anyhow::Result<Settings> {
    let (width, height) = scene.camera.image_size(a.width, a.height);
    let method = Method::parse(&a.method)?;
    let samples = resolve_techniques(a.preset.as_deref(), a.techniques.as_deref(), a.samples.as_deref(), scene.emitters.len(), scene.environment.is_some())?;
    let path = PathDepth { max_depth: a.max_depth, rr_depth: a.rr_depth, vertices: a.optimal_vertices };
    path.validate()?;
    let spp = spp_within_budget(a.spp, a.seconds, "seconds")?;
    let costs = omis::settings::AllocationCosts::parse(&a.allocation_costs)?;
    let allocation = omis::settings::Allocation::parse(&a.allocation, a.allocation_tile, a.pilot_spp, costs, a.allocation_min_gain)?;
    let s = Settings { width, height, spp, seed: a.seed, method, samples, update_step: a.update_step, aov: a.aov, path, allocation };
    s.validate()?;
    Ok(s)
}

/// What a render hands back to Python.
struct Output {
    image: Image,
    layers: Vec<(String, Vec<f32>)>,
    sums: Option<Sums>,
    spp: u32,
    seconds: f64,
    setup_seconds: f64,
    training_seconds: f64,
    /// Each render tile's last choice (adaptive): its predicted gain and whether it kept the set.
    gains: Vec<(Option<f64>, bool)>,
}

/// Render on `dev` with the GIL released; `progress` (and Ctrl-C) checked
/// after each batch of samples, with the GIL taken back for it.
/// (The device's context and pipelines, not `Device`: this module is below
/// `device`, which calls it.)
pub fn run(py: Python<'_>, gpu: &GpuContext, pipelines: &Pipelines, scene: &Scene, a: &RenderArgs, progress: Option<Py<PyAny>>) -> PyResult<Render> {
    let settings = settings(&scene.scene, a).map_err(as_py(Kind::Settings))?;
    let set = settings.technique_set().map_err(as_py(Kind::Settings))?;
    let mut stopped: Option<PyErr> = None;
    let t0 = std::time::Instant::now();
    let out = py.detach(|| {
        guarded(|| {
            let (pl, sc) = (pipelines, &scene.scene);
            let renderer = if set.uses_trained_selection() {
                let (selection, training) = scene.trained(set.trains());
                Renderer::with_trained(gpu, pl, sc, selection, training)
            } else {
                Renderer::with_selection(gpu, pl, sc, LightSelection::untrained(sc))
            }
            .map_err(as_py(Kind::Gpu))?;
            let (width, height) = (settings.width, settings.height);
            let mut layers: Vec<(String, Vec<f32>)> = Vec::new();
            // With `seconds` the sums' header (its spp) is known once the samples are in.
            let header = |spp| AccumHeader::new(sc, &Settings { spp, ..settings.clone() }, &set);
            let mut sums: Option<Sums> = None;
            let mut gains = Vec::new();
            let mut on_batch = |done: u32, total: u32| -> anyhow::Result<()> {
                Python::attach(|py| -> PyResult<()> {
                    py.check_signals()?;
                    if let Some(cb) = &progress {
                        cb.call1(py, (done, total))?;
                    }
                    Ok(())
                })
                .map_err(|e| {
                    stopped = Some(e);
                    anyhow::anyhow!("render stopped")
                })
            };
            let mut visit = |tile: omis::render::Tile, job: &omis::render::RenderJob| -> anyhow::Result<()> {
                if a.accumulators && sums.is_none() {
                    sums = Some(Sums::zeros(header(job.spp_done)));
                }
                let raw = if job.aov_layers_read_sums() || sums.is_some() { job.sums()? } else { Vec::new() };
                job.blit_aov_layers(tile, &raw, (width, height), &mut layers)?;
                if let Some(s) = &mut sums {
                    s.put_rect(tile.x, tile.y, tile.width, &raw)?;
                }
                gains.extend(job.allocation_gain());
                Ok(())
            };
            let r = match a.seconds {
                // progress(done, 0): no total is known in advance.
                Some(budget) => renderer.render_seconds(&settings, a.tile, budget, &mut |_, done| on_batch(done, 0), &mut visit),
                None => renderer.render_tiles_until(&settings, a.tile, &mut on_batch, &mut visit).map(|(i, s)| (i, s, settings.spp)),
            };
            let (image, seconds, spp) = match r {
                Ok(v) => v,
                Err(_) if stopped.is_some() => return Ok(None),
                Err(e) => return Err(to_py(Kind::Gpu, e)),
            };
            let training_seconds = renderer.training_seconds(&settings);
            let setup_seconds = (t0.elapsed().as_secs_f64() - seconds).max(0.0);
            Ok(Some(Output { image, layers, sums, spp, seconds, setup_seconds, training_seconds, gains }))
        })
    })?;
    let Some(out) = out else {
        return Err(stopped.unwrap_or_else(|| PyValueError::new_err("render stopped")));
    };
    let samples = settings.width as f64 * settings.height as f64 * out.spp as f64;
    let techniques = set.techniques.iter().map(|(t, n)| format!("{t}={n}")).collect::<Vec<_>>().join(",");
    Ok(Render {
        image: image_array(py, &out.image)?,
        aov: layers_dict(py, &out.layers, out.image.width, out.image.height)?,
        seconds: out.seconds,
        setup_seconds: out.setup_seconds,
        training_seconds: out.training_seconds,
        msamples_per_s: samples / out.seconds.max(1e-12) / 1e6,
        spp: out.spp,
        width: settings.width,
        height: settings.height,
        seed: settings.seed,
        method: settings.method.name(),
        techniques,
        // The least over the render tiles (`omis render` prints their range).
        predicted_gain: out.gains.iter().filter_map(|g| g.0).reduce(f64::min),
        kept_set: (!out.gains.is_empty()).then(|| out.gains.iter().any(|g| g.1)),
        sums: out.sums,
    })
}

/// One finished render.
///
/// image: numpy float32 array (height, width, 3), linear RGB, first row = top.
/// aov: dict of numpy float32 arrays (height, width), named as the EXR's
///     channels of `omis render --aov` (alpha.<tech>.R, cond.Y, ...); empty
///     without aov=True, but for an adaptive render's alloc.<tech>.Y (each
///     pixel's mean n_i).
/// seconds: the sampling's wall time (dispatches, the solve, the image read
///     back), as `omis render`'s seconds=.
/// setup_seconds: the rest of the call: scene upload, the light selection's
///     training (training_seconds of it; 0 once the scene has trained), the
///     kernels' build and first run (0 once this device ran them).
/// msamples_per_s: width × height × spp / seconds / 1e6.
/// predicted_gain, kept_set: an adaptive render's last choice's predicted
///     efficiency over the set's counts and whether it kept them (below
///     allocation_min_gain), as `omis render`'s predicted_gain= and
///     kept_set=; None for a fixed render or before the pilot ended.
#[pyclass(frozen, module = "omis")]
pub struct Render {
    #[pyo3(get)]
    image: Py<PyAny>,
    #[pyo3(get)]
    aov: Py<PyDict>,
    #[pyo3(get)]
    seconds: f64,
    #[pyo3(get)]
    setup_seconds: f64,
    #[pyo3(get)]
    training_seconds: f64,
    #[pyo3(get)]
    msamples_per_s: f64,
    #[pyo3(get)]
    spp: u32,
    #[pyo3(get)]
    width: u32,
    #[pyo3(get)]
    height: u32,
    #[pyo3(get)]
    seed: u32,
    /// The method's name ("optimal", "power", ...).
    #[pyo3(get)]
    method: String,
    /// The technique set with samples per technique, "bsdf=1,light-power=1".
    #[pyo3(get)]
    techniques: String,
    #[pyo3(get)]
    predicted_gain: Option<f64>,
    #[pyo3(get)]
    kept_set: Option<bool>,
    sums: Option<Sums>,
}

#[pymethods]
impl Render {
    /// The per-pixel sums of the render (what `omis render --accumulators`
    /// writes): renders of distinct seeds merge with omis.merge. Needs
    /// accumulators=True in Device.render.
    fn accumulators(&self) -> PyResult<Accumulators> {
        match &self.sums {
            Some(s) => Ok(Accumulators { sums: s.clone() }),
            None => Err(PyValueError::new_err("this render kept no accumulators: render with accumulators=True")),
        }
    }

    fn __repr__(&self) -> String {
        format!("omis.Render({}x{}, {} spp, {} [{}], {:.3} s)", self.width, self.height, self.spp, self.method, self.techniques, self.seconds)
    }
}

/// The additive per-pixel sums of one or more renders and their settings
/// (the `.omisacc` files of `omis render --accumulators` and `omis merge`).
#[pyclass(frozen, module = "omis")]
pub struct Accumulators {
    pub sums: Sums,
}

#[pymethods]
impl Accumulators {
    /// Read an accumulator file (.omisacc).
    #[staticmethod]
    fn read(py: Python<'_>, path: PathBuf) -> PyResult<Accumulators> {
        crate::errors::must_exist(&path)?;
        let sums = py.detach(|| guarded(|| Sums::read(&path).map_err(as_py(Kind::File))))?;
        Ok(Accumulators { sums })
    }

    /// Write the sums to an accumulator file (`omis merge` reads it).
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| guarded(|| self.sums.write(&path).map_err(as_py(Kind::File))))
    }

    /// The estimate of the sums (optimal estimators: α solved per pixel in
    /// f64), numpy float32 (height, width, 3): what `omis merge` writes.
    #[getter]
    fn image(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let (img, _) = py.detach(|| guarded(|| self.sums.solve().map_err(as_py(Kind::Settings))))?;
        image_array(py, &img)
    }

    /// The AOV layers of the sums (`omis merge --aov`), a dict as Render.aov.
    #[getter]
    fn aov(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        let layers = py.detach(|| guarded(|| self.sums.solve().and_then(|(_, sols)| self.sums.aov_layers(&sols)).map_err(as_py(Kind::Settings))))?;
        layers_dict(py, &layers, self.sums.header.width, self.sums.header.height)
    }

    /// Camera samples per pixel summed.
    #[getter]
    fn spp(&self) -> u32 {
        self.sums.header.spp
    }

    /// The seeds of the renders summed.
    #[getter]
    fn seeds(&self) -> Vec<u32> {
        self.sums.header.seeds.clone()
    }

    /// How each render of `seeds` allocated, in the same order: "fixed" or
    /// "adaptive tile=T pilot_spp=P costs=C min_gain=G".
    #[getter]
    fn allocations(&self) -> Vec<String> {
        self.sums.header.allocations.clone()
    }

    /// The header as a dict (scene hash and name, size, method, techniques,
    /// spp, seeds, path depth, the per-pixel stride).
    #[getter]
    fn header<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (self.sums.header.to_json(),))
    }

    /// The raw sums, numpy float64 (height, width, stride) (layout in docs/ARCHITECTURE.md).
    #[getter]
    fn data(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let h = &self.sums.header;
        let a = numpy::ndarray::Array3::from_shape_vec((h.height as usize, h.width as usize, h.stride), self.sums.data.clone())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(numpy::IntoPyArray::into_pyarray(a, py).into_any().unbind())
    }

    fn __repr__(&self) -> String {
        let h = &self.sums.header;
        format!("omis.Accumulators({}x{}, {} spp, {} [{}], seeds {:?})", h.width, h.height, h.spp, h.method, h.techniques, h.seeds)
    }
}

/// Sum accumulators of the same scene, size, method and techniques with
/// distinct seeds (exactly, in f64): the sums of a render of all their
/// samples. Raises ValueError for accumulators that do not merge.
#[pyfunction]
pub fn merge(py: Python<'_>, parts: Vec<Py<Accumulators>>) -> PyResult<Accumulators> {
    let sums: Vec<Sums> = parts.iter().map(|p| p.get().sums.clone()).collect();
    let merged = py.detach(|| guarded(|| Sums::merge(sums).map_err(as_py(Kind::Settings))))?;
    Ok(Accumulators { sums: merged })
}

//! `omis.Device`: one wgpu device and its pipelines (`gpu::Pipelines`: each
//! kernel variant compiled on first use, then reused by every render on the
//! device), and `Device.render`.

use crate::errors::{as_py, guarded, to_py, Kind};
use crate::render::{self, Render, RenderArgs};
use crate::scene::Scene;
use omis::gpu::plan::Tracing;
use omis::gpu::{AdapterChoice, DeviceLimits, GpuContext, Pipelines};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One GPU device (wgpu adapter) and its compiled kernels, reused by every
/// render on it.
///
/// Device(adapter=None, tracing=None, limits=None)
///
/// adapter: substring of the adapter's name (case-insensitive; default: the
///     best adapter, or env OMIS_ADAPTER), as `omis --adapter`.
/// tracing: "ray-query", "bvh" or "kernel" (default: chosen per adapter and
///     scene), as `omis --tracing`.
/// limits: "adapter" (the adapter's own, the default) or "webgpu" (WebGPU's
///     default limits, no optional feature), as `omis --limits`.
///
/// Raises omis.GpuError when no adapter matches or the device cannot open,
/// ValueError for an unknown tracing or limits name.
#[pyclass(frozen, module = "omis")]
pub struct Device {
    pub gpu: GpuContext,
    pub pipelines: Pipelines,
}

#[pymethods]
impl Device {
    #[new]
    #[pyo3(signature = (adapter=None, tracing=None, limits=None, self_test=true))]
    fn new(py: Python<'_>, adapter: Option<String>, tracing: Option<String>, limits: Option<String>, self_test: bool) -> PyResult<Device> {
        let limits = limits.as_deref().map(DeviceLimits::parse).transpose().map_err(as_py(Kind::Settings))?;
        let tracing = tracing.as_deref().map(Tracing::parse).transpose().map_err(|e| to_py(Kind::Settings, e.context("tracing")))?;
        let choice = AdapterChoice { name: adapter, limits, backend: None };
        py.detach(|| {
            guarded(|| {
                let mut gpu = GpuContext::new(&choice).map_err(as_py(Kind::Gpu))?;
                if tracing.is_some() {
                    gpu.tuning.tracing = tracing;
                }
                if self_test {
                    omis::render::self_test::ensure(&gpu).map_err(as_py(Kind::Gpu))?;
                }
                let pipelines = Pipelines::new(&gpu).map_err(as_py(Kind::Gpu))?;
                Ok(Device { gpu, pipelines })
            })
        })
    }

    /// Every adapter wgpu finds: a list of dicts (the fields of `omis info
    /// --adapters`: adapter, backend, type, driver, storage buffers, ...).
    #[staticmethod]
    fn adapters(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
        let tuning = omis::gpu::tuning::Tuning::from_env().map_err(as_py(Kind::Settings))?;
        let reports: Vec<Vec<(&'static str, String)>> = py.detach(|| omis::gpu::adapters(&tuning).iter().map(omis::gpu::adapter_report).collect());
        reports
            .into_iter()
            .map(|r| {
                let d = PyDict::new(py);
                for (k, v) in r {
                    d.set_item(k, v)?;
                }
                Ok(d)
            })
            .collect()
    }

    /// The adapter's name.
    #[getter]
    fn name(&self) -> String {
        self.gpu.info.name.clone()
    }

    /// One line: adapter, backend, driver, limits, optional features in use
    /// (what `omis --verbose` prints).
    fn describe(&self) -> String {
        self.gpu.describe()
    }

    fn __repr__(&self) -> String {
        format!("omis.Device('{}', {:?})", self.gpu.info.name, self.gpu.info.backend)
    }

    /// Kernel variants compiled on this device so far (each once: a sweep
    /// compiles a variant at its first render only).
    #[getter]
    fn compiled_variants(&self) -> usize {
        self.pipelines.sample.compiled_variants()
    }

    /// Render `scene` as `omis render` does and return the Render.
    ///
    /// spp: camera samples per pixel (default 64; with seconds, at most
    ///     this many, default no limit).
    /// width, height: image size (default: 256 high at the camera's aspect;
    ///     one of them alone keeps the aspect).
    /// method: "balance", "power", "optimal", "optimal-progressive", or one
    ///     technique alone (e.g. "light-power"), as `--method`.
    /// techniques: the techniques to combine, "bsdf,light-trained,light-uniform"
    ///     or a list of names (default: chosen by the scene's emitter count),
    ///     as `--techniques`.
    /// samples: samples per technique per camera sample, "bsdf=1,light=2" or
    ///     a dict (default 1 each), as `--samples`.
    /// update_step: optimal-progressive re-solves α every K camera samples.
    /// seed: the random sequence (renders of distinct seeds merge).
    /// max_depth: longest path in segments (1 = emitters seen, 2 = direct
    ///     light, -1 = unbounded with Russian roulette), as `--max-depth`.
    /// aov: also return the AOV layers (`Render.aov`: alpha.<tech>.R, ...).
    /// progress: called as progress(done, total) with camera samples per
    ///     pixel after each batch; an exception it raises stops the render
    ///     and propagates, as does Ctrl-C (KeyboardInterrupt).
    /// preset: "defensive" or "nomax", as `--preset`.
    /// rr_depth: Russian roulette from this vertex on, as `--rr-depth`.
    /// optimal_vertices: one optimal system per vertex up to K.
    /// accumulators: keep the per-pixel sums (`Render.accumulators()`).
    /// tile: (width, height) of the tiles to render in (default: tiles only
    ///     when the image's buffers exceed the device's binding limit).
    /// seconds: sample until this many seconds have passed, as `--seconds`
    ///     (one tile only; `Render.spp` is the spp reached; progress is
    ///     called as progress(done, 0)).
    /// allocation: "fixed" or "adaptive" (`--allocation`: a pilot of
    ///     pilot_spp camera samples, then per allocation_tile² pixels the
    ///     technique counts of highest predicted efficiency; paths choose
    ///     vertex 1's and the deeper vertices' apart).
    /// allocation_costs: "rays" (default: 1 each), "measured" or a list of the
    ///     camera sample's and each technique sample's cost.
    /// allocation_min_gain: a choice predicting less than this times the
    ///     set's counts' efficiency keeps the set's counts (0: every choice).
    ///
    /// The GIL is released while the GPU works. `Render.seconds` is the
    /// sampling, `setup_seconds` the rest (training, kernels' first build
    /// and run); the scene keeps what it trained and the device its
    /// kernels, so later renders do not pay them again.
    /// Raises ValueError for bad settings, omis.GpuError for device failures.
    #[pyo3(signature = (scene, spp=None, width=None, height=None, method="optimal", techniques=None, samples=None, update_step=1, seed=0, max_depth=2, aov=false, progress=None, *, preset=None, rr_depth=5, optimal_vertices=omis::settings::DEFAULT_OPTIMAL_VERTICES, accumulators=false, tile=None, seconds=None, allocation="fixed", pilot_spp=omis::settings::DEFAULT_PILOT_SPP, allocation_tile=omis::settings::DEFAULT_ALLOCATION_TILE, allocation_costs=None, allocation_min_gain=omis::settings::DEFAULT_ALLOCATION_MIN_GAIN))]
    #[allow(clippy::too_many_arguments)]
    fn render(
        &self,
        py: Python<'_>,
        scene: Py<Scene>,
        spp: Option<u32>,
        width: Option<u32>,
        height: Option<u32>,
        method: &str,
        techniques: Option<Bound<'_, PyAny>>,
        samples: Option<Bound<'_, PyAny>>,
        update_step: u32,
        seed: u32,
        max_depth: i32,
        aov: bool,
        progress: Option<Py<PyAny>>,
        preset: Option<String>,
        rr_depth: u32,
        optimal_vertices: u32,
        accumulators: bool,
        tile: Option<(u32, u32)>,
        seconds: Option<f64>,
        allocation: &str,
        pilot_spp: u32,
        allocation_tile: u32,
        allocation_costs: Option<Bound<'_, PyAny>>,
        allocation_min_gain: f64,
    ) -> PyResult<Render> {
        let args = RenderArgs {
            spp,
            seconds,
            width,
            height,
            method: method.to_string(),
            techniques: techniques.map(|t| render::list_arg(&t, "techniques")).transpose()?,
            samples: samples.map(|s| render::list_arg(&s, "samples")).transpose()?,
            preset,
            update_step,
            seed,
            max_depth,
            rr_depth,
            optimal_vertices,
            aov,
            accumulators,
            tile,
            allocation: allocation.to_string(),
            allocation_tile,
            pilot_spp,
            allocation_costs: match allocation_costs {
                None => "rays".to_string(),
                Some(c) => costs_arg(&c)?,
            },
            allocation_min_gain,
        };
        render::run(py, &self.gpu, &self.pipelines, scene.get(), &args, progress)
    }
}

/// `allocation_costs`: a string as the CLI's, or a list of numbers.
fn costs_arg(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.extract::<String>() {
        return Ok(s);
    }
    let c: Vec<f64> = v.extract()?;
    Ok(c.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","))
}

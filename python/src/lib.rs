//! `omis._omis`: omis from Python. A thin layer over the library, as
//! `src/cmd` is over it for the command line: a `Device` (one wgpu device and
//! its compiled kernels, reused), a `Scene` (loaded once, its trained light
//! selection kept), `Device.render` into numpy arrays, the accumulators and
//! their merge, the metrics `compare` reports, and EXR files.
//!
//! Errors are Python exceptions carrying the command line's one-line
//! messages (`errors`); no panic reaches Python.

mod arrays;
mod device;
mod errors;
mod render;
mod scene;

use pyo3::prelude::*;

#[pymodule]
fn _omis(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GpuError", m.py().get_type::<errors::GpuError>())?;
    m.add_class::<device::Device>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<render::Render>()?;
    m.add_class::<render::Accumulators>()?;
    m.add_function(wrap_pyfunction!(render::merge, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::metrics, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::read_exr, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::write_exr, m)?)?;
    m.add("METHODS", vec!["balance", "power", "optimal", "optimal-progressive"])?;
    m.add("TECHNIQUES", omis::mis::Technique::ALL.iter().map(|t| t.to_string()).collect::<Vec<_>>())?;
    Ok(())
}

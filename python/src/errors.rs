//! The library's errors as Python exceptions, with the command line's
//! one-line message (`main.rs`: the error chain joined): `ValueError` for
//! bad settings, `OSError` for files, `omis.GpuError` for the device. A
//! panic inside a call becomes a `GpuError` too (`guarded`), never a
//! `PanicException`.

use pyo3::exceptions::{PyException, PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;

pyo3::create_exception!(omis, GpuError, PyException, "A failure of the GPU device: no adapter, a device limit, a kernel that did not build or run.");

/// What an error is about, which picks its exception.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// Bad arguments: `ValueError`.
    Settings,
    /// Reading or writing a file: `OSError`.
    File,
    /// The device: `omis.GpuError`.
    Gpu,
}

/// The command line's message of `e`: its chain joined on one line.
pub fn message(e: &anyhow::Error) -> String {
    format!("{e:#}").replace('\n', " ")
}

/// `e` as the exception of `kind`.
pub fn to_py(kind: Kind, e: anyhow::Error) -> PyErr {
    let msg = message(&e);
    match kind {
        Kind::Settings => PyValueError::new_err(msg),
        Kind::File => PyOSError::new_err(msg),
        Kind::Gpu => GpuError::new_err(msg),
    }
}

/// `to_py` as a closure for `map_err`.
pub fn as_py(kind: Kind) -> impl Fn(anyhow::Error) -> PyErr {
    move |e| to_py(kind, e)
}

/// A missing input file as `FileNotFoundError` (an `OSError`), before the
/// loader's own message.
pub fn must_exist(path: &Path) -> PyResult<()> {
    if path.exists() {
        Ok(())
    } else {
        Err(PyFileNotFoundError::new_err(format!("{} does not exist", path.display())))
    }
}

/// Run `f`, a panic inside it as a `GpuError` (wgpu reports some device
/// failures by panicking).
pub fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_else(|| "unknown".into());
            Err(GpuError::new_err(format!("internal error: {}", what.replace('\n', " "))))
        }
    }
}

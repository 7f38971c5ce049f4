//! numpy arrays of images, EXR files and the error metrics `compare` uses.

use crate::errors::{as_py, guarded, must_exist, Kind};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use omis::util::image::Image;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// An image as numpy float32 (height, width, 3).
pub fn image_array(py: Python<'_>, img: &Image) -> PyResult<Py<PyAny>> {
    let flat: Vec<f32> = img.pixels.iter().flatten().copied().collect();
    let a = Array3::from_shape_vec((img.height as usize, img.width as usize, 3), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

/// Named layers (one value per pixel) as a dict of float32 (height, width).
pub fn layers_dict(py: Python<'_>, layers: &[(String, Vec<f32>)], width: u32, height: u32) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    for (name, v) in layers {
        let a = Array2::from_shape_vec((height as usize, width as usize), v.clone()).map_err(|e| PyValueError::new_err(format!("layer {name}: {e}")))?;
        d.set_item(name, a.into_pyarray(py))?;
    }
    Ok(d.unbind())
}

/// A numpy array (height, width, C ≥ 3) of any float dtype as an Image of its
/// first three channels.
fn to_image(what: &str, a: &Bound<'_, PyAny>) -> PyResult<Image> {
    let np = a.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (a, "float32"))?;
    let arr: PyReadonlyArrayDyn<f32> = a.extract()?;
    let shape = arr.shape().to_vec();
    if shape.len() != 3 || shape[2] < 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(PyValueError::new_err(format!("{what}: an array (height, width, 3) expected, not of shape {shape:?}")));
    }
    let (h, w, c) = (shape[0], shape[1], shape[2]);
    let v = arr.as_slice().map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
    let pixels = v.chunks_exact(c).map(|p| [p[0], p[1], p[2]]).collect();
    Ok(Image { width: w as u32, height: h as u32, pixels })
}

/// The errors of `image` against `reference` (arrays (height, width, 3)),
/// as `omis compare` computes them: a dict of mse, mse_clamped (both images
/// clamped to 1) and relmse (mean (I − R)² / (R² + 0.01)).
#[pyfunction]
pub fn metrics<'py>(py: Python<'py>, image: &Bound<'py, PyAny>, reference: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let (i, r) = (to_image("image", image)?, to_image("reference", reference)?);
    if (i.width, i.height) != (r.width, r.height) {
        return Err(PyValueError::new_err(format!("image is {}x{}, reference {}x{}", i.width, i.height, r.width, r.height)));
    }
    let e = omis::metrics::errors(&i, &r);
    let d = PyDict::new(py);
    d.set_item("mse", e.mse)?;
    d.set_item("mse_clamped", e.mse_clamped)?;
    d.set_item("relmse", e.relmse)?;
    Ok(d)
}

/// Read an EXR's first layer: numpy float32 (height, width, C), the R, G, B
/// channels first, then the others in the file's (alphabetical) order; with
/// channels=True also the list of channel names.
#[pyfunction]
#[pyo3(signature = (path, channels=false))]
pub fn read_exr(py: Python<'_>, path: PathBuf, channels: bool) -> PyResult<Py<PyAny>> {
    must_exist(&path)?;
    let (width, height, mut list) = py.detach(|| guarded(|| omis::output::read_exr_sized(&path).map_err(as_py(Kind::File))))?;
    let rank = |n: &str| ["R", "G", "B"].iter().position(|c| *c == n).unwrap_or(3);
    list.sort_by_key(|(n, _)| rank(n));
    let (w, h, c) = (width as usize, height as usize, list.len());
    let mut flat = vec![0f32; w * h * c];
    for (k, (_, v)) in list.iter().enumerate() {
        for (p, x) in v.iter().enumerate() {
            flat[p * c + k] = *x;
        }
    }
    let a = Array3::from_shape_vec((h, w, c), flat).map_err(|e| PyValueError::new_err(e.to_string()))?.into_pyarray(py).into_any().unbind();
    if channels {
        let names: Vec<String> = list.into_iter().map(|(n, _)| n).collect();
        Ok((a, names).into_pyobject(py)?.into_any().unbind())
    } else {
        Ok(a)
    }
}

/// Write an image (numpy (height, width, 3)) as omis writes it: linear
/// float32 EXR, R, G, B, first row = top; `layers` (a dict of (height,
/// width) arrays) adds named channels, as `omis render --aov` does.
#[pyfunction]
#[pyo3(signature = (path, image, layers=None))]
pub fn write_exr(py: Python<'_>, path: PathBuf, image: &Bound<'_, PyAny>, layers: Option<Bound<'_, PyDict>>) -> PyResult<()> {
    let img = to_image("image", image)?;
    let mut extra = Vec::new();
    if let Some(d) = layers {
        let np = py.import("numpy")?;
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let a = np.call_method1("ascontiguousarray", (v, "float32"))?;
            let arr: PyReadonlyArrayDyn<f32> = a.extract()?;
            if arr.shape() != [img.height as usize, img.width as usize] {
                return Err(PyValueError::new_err(format!("layer {name}: shape {:?}, the image is ({}, {})", arr.shape(), img.height, img.width)));
            }
            extra.push((name, arr.as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?.to_vec()));
        }
    }
    py.detach(|| guarded(|| omis::output::write_exr_layers(&img, &extra, &path).map_err(as_py(Kind::File))))
}

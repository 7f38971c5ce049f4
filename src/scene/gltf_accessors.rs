//! A primitive's accessors checked before they are read, so that a bad
//! file gets a message naming what is wrong with it (a stride shorter than
//! an element, elements past the end of their buffer view, float indices)
//! instead of a dependency's assertion or "a primitive without POSITION".

use anyhow::{bail, Result};
use gltf::accessor::{DataType, Dimensions};

/// The accessor's elements lie inside its buffer view, and the view
/// inside its buffer; its stride is at least one element.
pub fn check_in_bounds(acc: &gltf::Accessor, buffers: &[gltf::buffer::Data]) -> Result<()> {
    let i = acc.index();
    let Some(view) = acc.view() else { return Ok(()) };
    let elem = acc.size() as u128;
    let stride = view.stride().map(|s| s as u128).unwrap_or(elem);
    if stride < elem {
        bail!("accessor {i}: byteStride {stride} is shorter than its {elem}-byte element");
    }
    let (v, buffer) = (view.index(), view.buffer().index());
    let have = buffers.get(buffer).map(|d| d.0.len() as u128).unwrap_or(0);
    let (view_start, view_len) = (view.offset() as u128, view.length() as u128);
    if view_start + view_len > have {
        bail!("buffer view {v}: bytes {view_start}..{} lie past the end of buffer {buffer} ({have} bytes)", view_start + view_len);
    }
    let count = acc.count() as u128;
    if count > 0 {
        let end = acc.offset() as u128 + (count - 1) * stride + elem;
        if end > view_len {
            bail!(
                "accessor {i}: {count} elements of {elem} bytes at stride {stride} from byte {} need {end} bytes of buffer view {v}, which has {view_len}",
                acc.offset()
            );
        }
    }
    Ok(())
}

/// POSITION: float VEC3.
pub fn check_positions(acc: &gltf::Accessor) -> Result<()> {
    if acc.data_type() != DataType::F32 || acc.dimensions() != Dimensions::Vec3 {
        bail!("accessor {} (POSITION) is {:?} {:?}, not float VEC3", acc.index(), acc.data_type(), acc.dimensions());
    }
    Ok(())
}

/// Indices: unsigned SCALAR, a whole number of triangles.
pub fn check_indices(acc: &gltf::Accessor) -> Result<()> {
    let i = acc.index();
    if !matches!(acc.data_type(), DataType::U8 | DataType::U16 | DataType::U32) || acc.dimensions() != Dimensions::Scalar {
        bail!("accessor {i} (indices) is {:?} {:?}, not an unsigned byte, short or int SCALAR", acc.data_type(), acc.dimensions());
    }
    if !acc.count().is_multiple_of(3) {
        bail!("accessor {i} (indices): {} indices are not a whole number of triangles", acc.count());
    }
    Ok(())
}

//! The neutral core: geometry, sampling warps, colour, hashing, random
//! numbers, the image type and files written whole or not at all (with the
//! checks a command makes on its paths before any work). Everything above
//! (`bvh`, `scene`, `mis`, `gpu`, …) may
//! use it; it uses nothing of the crate outside itself.

pub mod alloc;
pub mod atomic_file;
pub mod chi2;
pub mod color;
pub mod geometry;
pub mod hash;
pub mod image;
pub mod io_plan;
pub mod normals;
pub mod rng;
pub mod sampling;

//! The neutral core: geometry, sampling warps, colour, hashing, random numbers
//! and the image type. Everything above (`bvh`, `scene`, `mis`, `gpu`, …) may
//! use it; it uses nothing of the crate outside itself.

pub mod color;
pub mod geometry;
pub mod hash;
pub mod image;
pub mod rng;
pub mod sampling;

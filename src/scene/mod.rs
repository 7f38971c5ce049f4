//! Scene representation shared by the GPU renderer and the CPU reference.
//!
//! Everything is flattened to world-space triangles: glTF node hierarchies,
//! instancing and negative scales are resolved at load time so that both
//! integrators see exactly the same geometry. Winding is normalised so that the
//! counter-clockwise side (glTF's front face) is the side of
//! `cross(p1 - p0, p2 - p0)`.

mod alpha;
pub mod bundled;
mod camera;
pub mod emitter_overlap;
mod emitters;
pub mod env;
mod gltf_accessors;
mod gltf_files;
mod gltf_load;
pub mod gltf_material;
mod lighting;
pub mod material;
mod model;
pub mod punctual;
mod texture;

pub use camera::Camera;
pub use emitters::{Emitter, Emitters};
pub use env::Environment;
pub use gltf_load::{load_gltf_file, load_gltf_slice};
pub use lighting::EnvChoice;
pub use material::Material;
pub use model::Scene;
pub use punctual::{PunctualKind, PunctualLight};
pub use texture::Texture;

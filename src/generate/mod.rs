//! Scene generators: the glTF documents of assets/ (`omis gen-assets`), the
//! generated interiors (`omis gen-scene`) and the stress scenes. They write
//! glTF text; `scene` loads it and knows nothing of them.

pub mod cornell;
pub mod furnace;
pub mod glass;
pub mod hall;
pub mod interior;
pub mod many_lights;
pub mod spheres;
pub mod stress;
pub mod wall;

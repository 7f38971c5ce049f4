//! omis — a GPU-portable direct-illumination renderer implementing Optimal
//! Multiple Importance Sampling (Kondapaneni et al., SIGGRAPH 2019).
pub mod scene;
pub mod bvh;
pub mod mis;
pub mod reference;
pub mod rng;
pub mod settings;
pub mod gpu;
pub mod render;
pub mod output;
pub mod bench;
pub mod compare;
pub mod cli;
pub mod accum;
pub mod stress;
pub mod viewer;

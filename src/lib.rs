//! omis — a GPU-portable direct-illumination renderer implementing Optimal
//! Multiple Importance Sampling (Kondapaneni et al., SIGGRAPH 2019).
//!
//! Layers, bottom to top (docs/ARCHITECTURE.md): `util` → `bvh` → `scene` →
//! `mis` → `reference`, `settings` → `gpu` → `render`, `accum`, `output` →
//! `cmd` (the commands; only `main.rs` uses it). No module imports one that
//! imports it (tests/suite/layers.rs).
pub mod accum;
pub mod bvh;
pub mod cmd;
pub mod estimator;
pub mod generate;
pub mod gpu;
pub mod metrics;
pub mod mis;
pub mod output;
pub mod pixel_layout;
pub mod reference;
pub mod render;
pub mod scene;
pub mod settings;
pub mod stress;
pub mod util;

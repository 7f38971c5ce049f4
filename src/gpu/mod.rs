//! GPU side: context, scene buffers, the sample pass.
mod context;
mod sample_pass;
mod scene_buffers;

pub use context::{AdapterChoice, GpuContext, OPTIONAL_FEATURES};
pub use sample_pass::{params, sample_pass_wgsl, Params, SampleBindings, SamplePass, PARAM_SLOTS};
pub use scene_buffers::{MaterialGpu, SceneArrays, SceneBuffers};

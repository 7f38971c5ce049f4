//! GPU side: context, the kernel plan, WGSL composition, buffer layouts,
//! scene buffers, the sample and solve passes.
pub mod baked;
pub mod compact_bvh;
pub mod compose;
mod context;
pub mod feature_set;
pub mod features;
pub mod limits;
mod pipeline_cache;
pub mod plan;
pub mod quirks;
pub mod ray_query;
mod sample_pass;
mod scene_arrays;
mod scene_buffers;
mod scene_packs;
mod solve_pass;
pub mod specialize;
mod timer;
pub mod tracing;
pub mod tuning;
pub mod variant;
pub mod wgsl_prelude;
pub mod workgroup;

pub use compose::{sample_pass_modules, sample_pass_wgsl, solve_wgsl, AtomicMode};
pub use context::{adapter_report, adapters, choose_adapter, device_descriptor, AdapterChoice, GpuContext, OPTIONAL_FEATURES};
pub use limits::DeviceLimits;
pub use sample_pass::{params, set_camera, Params, SampleBindings, SamplePass, PARAM_SLOTS};
pub use scene_arrays::{MaterialGpu, SceneArrays, UniformScene, NONE};
pub use scene_buffers::SceneBuffers;
pub use solve_pass::{SolveBindings, SolveParams, SolvePass};
pub use timer::PassTimer;
pub use variant::Variant;

/// The pipelines of one device, built once and shared by every render.
pub struct Pipelines {
    pub sample: SamplePass,
    pub solve: SolvePass,
}

impl Pipelines {
    pub fn new(gpu: &GpuContext) -> anyhow::Result<Pipelines> {
        Self::with_mode(gpu, AtomicMode::best(gpu.features))
    }
    pub fn with_mode(gpu: &GpuContext, mode: AtomicMode) -> anyhow::Result<Pipelines> {
        Ok(Pipelines { sample: SamplePass::new(gpu, mode)?, solve: SolvePass::new(gpu)? })
    }
}

//! GPU side: context, buffer layouts, scene buffers, the sample and solve passes.
pub mod baked;
pub mod compact_bvh;
mod context;
pub mod layout;
mod pipeline_cache;
mod sample_pass;
mod scene_buffers;
mod solve_pass;
mod timer;
pub mod variant;
pub mod workgroup;

pub use context::{choose_adapter, device_descriptor, AdapterChoice, GpuContext, OPTIONAL_FEATURES};
pub use sample_pass::{params, sample_pass_wgsl, set_camera, AtomicMode, Params, SampleBindings, SamplePass, PARAM_SLOTS};
pub use scene_buffers::{MaterialGpu, SceneArrays, SceneBuffers, UniformScene};
pub use solve_pass::{solve_wgsl, SolveBindings, SolveParams, SolvePass};
pub use timer::PassTimer;
pub use variant::Variant;

/// The pipelines of one device, built once and shared by every render.
pub struct Pipelines {
    pub sample: SamplePass,
    pub solve: SolvePass,
}

impl Pipelines {
    pub fn new(gpu: &GpuContext) -> anyhow::Result<Pipelines> {
        Self::with_mode(gpu, AtomicMode::best(gpu))
    }
    pub fn with_mode(gpu: &GpuContext, mode: AtomicMode) -> anyhow::Result<Pipelines> {
        Ok(Pipelines { sample: SamplePass::new(gpu, mode)?, solve: SolvePass::new(gpu)? })
    }
}

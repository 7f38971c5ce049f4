//! The scene uploaded: the host arrays of `scene_arrays` in GPU buffers, one
//! per scene binding of `features` (storage, or on CPU adapters uniform),
//! and the baked geometry or acceleration structures if they apply.

use super::baked::BakedGeometry;
use super::context::GpuContext;
use super::features::scene_bindings;
use super::plan::{self, SceneMemory};
use super::ray_query::RayQueryScene;
use super::scene_arrays::{SceneArrays, UniformScene};
use crate::mis::selection::LightSelection;
use crate::scene::Scene;
use anyhow::Result;
use wgpu::util::DeviceExt;

pub struct SceneBuffers {
    /// The scene's memory and tracing (`plan::scene_memory`), decided when
    /// it was uploaded.
    pub memory: SceneMemory,
    /// Some: the triangles are also compiled into the kernel (`baked`;
    /// kernel variants with `baked` set trace them instead of the BVH).
    pub baked: Option<BakedGeometry>,
    /// One buffer per `features::scene_bindings()`, in its order.
    pub buffers: Vec<wgpu::Buffer>,
    pub n_emitters: u32,
    /// Some: the scene's acceleration structures (ray-query tracing).
    pub ray_query: Option<RayQueryScene>,
}

impl SceneBuffers {
    pub fn new(gpu: &GpuContext, scene: &Scene, selection: &LightSelection) -> Result<SceneBuffers> {
        Self::with_tuning(gpu, scene, selection, &gpu.tuning)
    }

    /// As `new`, with other overrides of the scene's memory and tracing than the context's.
    pub fn with_tuning(gpu: &GpuContext, scene: &Scene, selection: &LightSelection, tuning: &plan::Tuning) -> Result<SceneBuffers> {
        let a = SceneArrays::new(scene, selection);
        a.check_fits(scene, &gpu.limits)?;
        let memory = plan::scene_memory(&gpu.plan_adapter(), scene, &a, tuning);
        let baked = (memory.tracing == plan::Tracing::Kernel).then(|| BakedGeometry::new(&a.tris, &a.materials, &a.emitters, scene.has_lights_off_surfaces()));
        let ray_query = if memory.tracing == plan::Tracing::RayQuery { Some(RayQueryScene::new(gpu, scene)?) } else { None };
        let buffers = scene_bindings()
            .map(|(_, b)| {
                // Uniform arrays are fixed-size: padded to their length.
                let padded = memory.uniform.zip(b.uniform).map(|(u, len)| len(&u) as u64 * b.stride);
                let bytes = b.bytes(&a);
                // Storage bindings must not be empty.
                let size = (bytes.len() as u64).max(padded.unwrap_or(0)).max(16);
                let mut contents = bytes.to_vec();
                contents.resize(size as usize, 0);
                let usage = if padded.is_some() { wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM } else { wgpu::BufferUsages::STORAGE };
                gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(b.label), contents: &contents, usage })
            })
            .collect();
        Ok(SceneBuffers { memory, baked, buffers, n_emitters: scene.emitters.len() as u32, ray_query })
    }

    /// Some: the BVH, triangles, materials, emitters and selection tables are
    /// also bound as uniform buffers of these sizes (kernel variants with
    /// `uniform` set).
    pub fn uniform(&self) -> Option<UniformScene> {
        self.memory.uniform
    }
}

//! The scene uploaded: the host arrays of `scene_arrays` in GPU buffers, one
//! per scene binding of `features` (storage, or on CPU adapters uniform;
//! on devices with few storage bindings packed into `features::PACKS`),
//! and the baked geometry or acceleration structures if they apply.

use super::baked::BakedGeometry;
use super::context::GpuContext;
use super::features::{pass, scene_bindings, PACKS};
use super::plan::{self, SceneMemory};
use super::ray_query::RayQueryScene;
use super::scene_arrays::{SceneArrays, UniformScene};
use crate::mis::light_select::LightSelection;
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
    /// The sample pass's scene bindings: (slot, buffer), one per
    /// `features::scene_bindings()`, or with packed memory the uniform
    /// arrays, the packs of `features::PACKS` and their `scene_base`.
    pub buffers: Vec<(u32, wgpu::Buffer)>,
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
        let memory = plan::scene_memory(&gpu.plan_adapter(), scene, &a, tuning);
        a.check_fits(scene, &gpu.limits, memory.packed)?;
        let baked = plan::baked_geometry(&memory, scene, &a);
        let ray_query = if memory.tracing == plan::Tracing::RayQuery { Some(RayQueryScene::new(gpu, scene)?) } else { None };
        let make = |label: &str, mut contents: Vec<u8>, usage: wgpu::BufferUsages| {
            // Storage bindings must not be empty.
            contents.resize(contents.len().max(16), 0);
            gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: &contents, usage })
        };
        let mut buffers = Vec::new();
        for (_, b) in scene_bindings() {
            // Uniform arrays are fixed-size: padded to their length.
            let padded = memory.uniform.zip(b.uniform).map(|(u, len)| len(&u) as u64 * b.stride);
            if memory.packed && padded.is_none() {
                continue;
            }
            let mut contents = b.bytes(&a).to_vec();
            contents.resize(contents.len().max(padded.unwrap_or(0) as usize), 0);
            let usage = if padded.is_some() { wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM } else { wgpu::BufferUsages::STORAGE };
            buffers.push((b.slot, make(b.label, contents, usage)));
        }
        if memory.packed {
            let (base, packs) = a.packs();
            for (row, bytes) in PACKS.iter().zip(packs) {
                buffers.push((row.slot, make(row.label, bytes, wgpu::BufferUsages::STORAGE)));
            }
            buffers.push((pass::SCENE_BASE, make("scene base", bytemuck::cast_slice(&base).to_vec(), wgpu::BufferUsages::UNIFORM)));
        }
        Ok(SceneBuffers { memory, baked, buffers, n_emitters: scene.emitters.len() as u32, ray_query })
    }

    /// Some: the BVH, triangles, materials, emitters and selection tables are
    /// also bound as uniform buffers of these sizes (kernel variants with
    /// `uniform` set).
    pub fn uniform(&self) -> Option<UniformScene> {
        self.memory.uniform
    }
}

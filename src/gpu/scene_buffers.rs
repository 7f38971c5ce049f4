//! The scene uploaded: the host arrays of `scene_arrays` in GPU buffers,
//! storage or (on CPU adapters) uniform, and the baked geometry if it applies.

use super::baked::BakedGeometry;
use super::context::GpuContext;
use super::plan;
use super::ray_query::RayQueryScene;
use super::scene_arrays::{SceneArrays, UniformScene};
use crate::mis::selection::LightSelection;
use crate::scene::Scene;
use anyhow::Result;
use wgpu::util::DeviceExt;

pub struct SceneBuffers {
    /// Some: nodes, tris, materials and emitters are also bound as uniform
    /// buffers of these sizes (kernel variants with `uniform` set).
    pub uniform: Option<UniformScene>,
    /// Some: the triangles are also compiled into the kernel (`baked`;
    /// kernel variants with `baked` set trace them instead of the BVH).
    pub baked: Option<BakedGeometry>,
    pub nodes: wgpu::Buffer,
    pub tris: wgpu::Buffer,
    pub tri_uv: wgpu::Buffer,
    pub materials: wgpu::Buffer,
    pub emitters: wgpu::Buffer,
    pub selection: wgpu::Buffer,
    pub tex_info: wgpu::Buffer,
    pub texels: wgpu::Buffer,
    pub env: wgpu::Buffer,
    pub punctual: wgpu::Buffer,
    pub tri_n: wgpu::Buffer,
    pub tri_t: wgpu::Buffer,
    pub alpha_cutoff: wgpu::Buffer,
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
        let uniform = memory.uniform;
        let baked = (memory.tracing == plan::Tracing::Kernel)
            .then(|| BakedGeometry::new(&a.tris, &a.materials, &a.emitters, scene.environment.is_some() || !scene.punctual.is_empty()));
        let ray_query = if memory.tracing == plan::Tracing::RayQuery { Some(RayQueryScene::new(gpu, scene)?) } else { None };
        // `padded`: bytes the buffer must have (uniform arrays are fixed-size).
        let make_padded = |label: &str, bytes: &[u8], padded: Option<u64>| -> Result<wgpu::Buffer> {
            // Storage bindings must not be empty.
            let size = (bytes.len() as u64).max(padded.unwrap_or(0)).max(16);
            let mut contents = bytes.to_vec();
            contents.resize(size as usize, 0);
            let usage = if padded.is_some() { wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM } else { wgpu::BufferUsages::STORAGE };
            Ok(gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: &contents, usage }))
        };
        let u = uniform;
        let nodes = make_padded("bvh nodes", bytemuck::cast_slice(&a.nodes), u.map(|u| u.bytes()[0]))?;
        let tris = make_padded("triangles", bytemuck::cast_slice(&a.tris), u.map(|u| u.tris as u64 * 16))?;
        let materials = make_padded("materials", bytemuck::cast_slice(&a.materials), u.map(|u| u.materials as u64 * 64))?;
        let emitters = make_padded("emitters", bytemuck::cast_slice(&a.emitters), u.map(|u| u.emitters as u64 * 16))?;
        let selection = make_padded("light selection", bytemuck::cast_slice(&a.selection), u.map(|u| u.selection as u64 * 16))?;
        let make = |label: &str, bytes: &[u8]| make_padded(label, bytes, None);
        let tri_uv = make("triangle uvs", bytemuck::cast_slice(&a.tri_uv))?;
        let tex_info = make("texture info", bytemuck::cast_slice(&a.tex_info))?;
        let env = make("environment map", bytemuck::cast_slice(&a.env))?;
        let punctual = make("punctual lights", bytemuck::cast_slice(&a.punctual))?;
        let tri_n = make("vertex normals", bytemuck::cast_slice(&a.tri_n))?;
        let tri_t = make("vertex tangents", bytemuck::cast_slice(&a.tri_t))?;
        let alpha_cutoff = make("alpha cutoffs", bytemuck::cast_slice(&a.alpha_cutoff))?;
        let texels = make("texels", bytemuck::cast_slice(&a.texels))?;
        Ok(SceneBuffers {
            uniform,
            baked,
            nodes,
            tris,
            tri_uv,
            materials,
            emitters,
            selection,
            tex_info,
            env,
            punctual,
            tri_n,
            tri_t,
            alpha_cutoff,
            texels,
            n_emitters: scene.emitters.len() as u32,
            ray_query,
        })
    }
}

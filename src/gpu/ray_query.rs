//! Ray-query tracing (wgpu's `EXPERIMENTAL_RAY_QUERY`, Vulkan
//! `VK_KHR_ray_query`): the scene's triangles in one bottom-level
//! acceleration structure, in BVH order and world space (instancing and
//! transforms are resolved when the scene loads), under a top-level one with
//! a single identity instance. A hit's primitive index is then the scene's
//! triangle index, so shading and MIS read the same arrays as with the BVH
//! (`shaders/rq_trace.wgsl`). GPUs with ray-tracing hardware build and
//! traverse these in hardware; drivers without it (lavapipe) in software.

use super::context::GpuContext;
use crate::scene::Scene;
use anyhow::{anyhow, Result};
use wgpu::util::DeviceExt;

/// The acceleration structures of one scene.
pub struct RayQueryScene {
    pub tlas: wgpu::Tlas,
    /// Kept alive for the TLAS.
    _blas: wgpu::Blas,
}

impl RayQueryScene {
    pub fn new(gpu: &GpuContext, scene: &Scene) -> Result<RayQueryScene> {
        if !gpu.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
            return Err(anyhow!("ray-query tracing needs EXPERIMENTAL_RAY_QUERY, which '{}' lacks", gpu.info.name));
        }
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let vertices: Vec<[f32; 3]> = scene.triangles.iter().flat_map(|t| t.p.map(|p| p.to_array())).collect();
        let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ray-query vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::BLAS_INPUT,
        });
        let size = wgpu::BlasTriangleGeometrySizeDescriptor {
            vertex_format: wgpu::VertexFormat::Float32x3,
            vertex_count: vertices.len() as u32,
            index_format: None,
            index_count: None,
            // With alpha cutouts the shader confirms each candidate (shaders/rq_trace.wgsl).
            flags: if scene.materials.iter().any(|m| m.alpha_cutoff.is_some()) {
                wgpu::AccelerationStructureGeometryFlags::empty()
            } else {
                wgpu::AccelerationStructureGeometryFlags::OPAQUE
            },
        };
        let blas = device.create_blas(
            &wgpu::CreateBlasDescriptor {
                label: Some("scene triangles"),
                flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
                update_mode: wgpu::AccelerationStructureUpdateMode::Build,
            },
            wgpu::BlasGeometrySizeDescriptors::Triangles { descriptors: vec![size.clone()] },
        );
        let mut tlas = device.create_tlas(&wgpu::CreateTlasDescriptor {
            label: Some("scene"),
            max_instances: 1,
            flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
            update_mode: wgpu::AccelerationStructureUpdateMode::Build,
        });
        // Row-major 3×4 identity: the triangles are in world space already.
        tlas[0] = Some(wgpu::TlasInstance::new(&blas, [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0], 0, 0xff));
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("build acceleration structures") });
        encoder.build_acceleration_structures(
            std::iter::once(&wgpu::BlasBuildEntry {
                blas: &blas,
                geometry: wgpu::BlasGeometries::TriangleGeometries(vec![wgpu::BlasTriangleGeometry {
                    size: &size,
                    vertex_buffer: &vertex_buffer,
                    first_vertex: 0,
                    vertex_stride: 12,
                    index_buffer: None,
                    first_index: None,
                    transform_buffer: None,
                    transform_buffer_offset: None,
                }]),
            }),
            std::iter::once(&tlas),
        );
        gpu.queue.submit([encoder.finish()]);
        gpu.wait()?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(anyhow!("building the ray-query acceleration structures failed: {e}"));
        }
        Ok(RayQueryScene { tlas, _blas: blas })
    }
}

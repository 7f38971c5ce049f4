//! The α solve pass (`shaders/optimal.wgsl`): per pixel, A α = b from the sums
//! buffer into the solved buffer [F.rgb, cond, α].

use super::compose::solve_wgsl;
use super::context::GpuContext;
use anyhow::{anyhow, Result};
use std::collections::HashMap;
use std::sync::Mutex;

/// WGSL `SolveParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SolveParams {
    pub width: u32,
    pub height: u32,
    pub n: u32,
    pub stride: u32,
    /// Samples per technique n_k (Σ W and Σ f S are formed from A and b),
    /// as the sample pass's `Params::count`.
    pub counts: [u32; crate::mis::MAX_TECHNIQUES],
    /// Paths: (optimal systems, offset of the path block in a pixel's sums,
    /// floats per further system, 1 with paths) (`pixel_layout::groups_index`).
    pub path: [u32; 4],
    /// Floats per pixel in the solved buffer (`PixelLayout::solved_stride`).
    pub solved_stride: u32,
    /// Adaptive allocation: offset of [Σ f S (3), Σ W̃ (N), M_k (N)] in a
    /// pixel's sums, which Eq. 16 then reads (0: none; from A and b).
    pub alloc: u32,
    pub _pad: [u32; 2],
}

/// The solve pass of a device: one shader module, one pipeline per technique
/// count N (`override N_FIXED`, built on first use), plus the general one
/// (N read from the parameters) when specialisation is off.
pub struct SolvePass {
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    layout: wgpu::BindGroupLayout,
    /// Build one pipeline per N (the default); false: one general pipeline
    /// (tests compare the two).
    specialise: bool,
    /// The solve is in f64 (else f32).
    pub f64: bool,
    pipelines: Mutex<HashMap<u32, wgpu::ComputePipeline>>,
    /// N whose pipeline ran once (`first_run`).
    warmed: Mutex<std::collections::HashSet<u32>>,
}

/// Per-render state: its pipeline, parameters and the bind group.
pub struct SolveBindings {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    pixels: u32,
}

impl SolvePass {
    /// The portable f32 solve.
    pub fn new(gpu: &GpuContext) -> Result<SolvePass> {
        Self::with_precision(gpu, false)
    }

    /// `f64 = true` needs SHADER_F64 (tests compare both; f32 is the default).
    pub fn with_precision(gpu: &GpuContext, f64: bool) -> Result<SolvePass> {
        Self::with_options(gpu, f64, true)
    }

    /// `specialise = false`: every N runs the general pipeline.
    pub fn with_options(gpu: &GpuContext, f64: bool, specialise: bool) -> Result<SolvePass> {
        if f64 && !gpu.features.contains(wgpu::Features::SHADER_F64) {
            return Err(anyhow!("the f64 solve needs SHADER_F64, which '{}' lacks", gpu.info.name));
        }
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = gpu.shader_module("solve.wgsl", solve_wgsl(f64));
        let entry = |binding: u32, ty: wgpu::BufferBindingType| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("solve"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, wgpu::BufferBindingType::Storage { read_only: true }),
                entry(2, wgpu::BufferBindingType::Storage { read_only: false }),
            ],
        });
        let pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("solve"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(anyhow!("solve shader failed to build: {e}"));
        }
        // Pipelines are built on first use (`bindings`), one per N.
        Ok(SolvePass { module, pipeline_layout, layout, specialise, f64, pipelines: Mutex::new(HashMap::new()), warmed: Mutex::new(Default::default()) })
    }

    /// The pipeline for N techniques (0: the general one).
    fn pipeline(&self, gpu: &GpuContext, n: u32) -> Result<wgpu::ComputePipeline> {
        let n = if self.specialise { n } else { 0 };
        let mut map = self.pipelines.lock().map_err(|_| anyhow!("solve pipeline cache poisoned"))?;
        if let Some(p) = map.get(&n) {
            return Ok(p.clone());
        }
        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let constants = [("N_FIXED", n as f64)];
        let pipeline = gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("solve"),
            layout: Some(&self.pipeline_layout),
            module: &self.module,
            entry_point: Some("solve"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(anyhow!("solve pipeline for N = {n} failed to build: {e}"));
        }
        map.insert(n, pipeline.clone());
        Ok(pipeline)
    }

    /// True the first time it is asked for N techniques' pipeline.
    pub fn first_run(&self, n: u32) -> bool {
        let n = if self.specialise { n } else { 0 };
        self.warmed.lock().map(|mut w| w.insert(n)).unwrap_or(true)
    }

    pub fn bindings(&self, gpu: &GpuContext, p: SolveParams, sums: &wgpu::Buffer, solved: &wgpu::Buffer) -> Result<SolveBindings> {
        let pipeline = self.pipeline(gpu, p.n)?;
        use wgpu::util::DeviceExt;
        let params = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("solve params"),
            contents: bytemuck::bytes_of(&p),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("solve"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: sums.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: solved.as_entire_binding() },
            ],
        });
        Ok(SolveBindings { pipeline, bind_group, pixels: p.width * p.height })
    }

    /// Record the solve into `enc`.
    pub fn encode(&self, enc: &mut wgpu::CommandEncoder, b: &SolveBindings, ts: Option<wgpu::ComputePassTimestampWrites>) {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("solve"), timestamp_writes: ts });
        pass.set_pipeline(&b.pipeline);
        pass.set_bind_group(0, &b.bind_group, &[]);
        let groups = b.pixels.div_ceil(64);
        // Respect the per-dimension workgroup limit with a 2D grid.
        pass.dispatch_workgroups(groups.min(65535), groups.div_ceil(65535), 1);
    }
}

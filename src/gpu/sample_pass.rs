//! The sample pass (`shaders/sample_pass.wgsl`): its pipeline, bind group,
//! per-dispatch parameters and the per-pixel accumulation buffer.

use super::compose::{joined, sample_pass_modules, AtomicMode};
use super::context::GpuContext;
use super::features::{pass, scene_bindings, PACKS};
use super::scene_buffers::SceneBuffers;
use super::variant::Variant;
use super::workgroup::Workgroup;
use crate::mis::light_select::Grid;
use crate::mis::{TechniqueSet, Weighting, MAX_TECHNIQUES};
use crate::scene::Scene;
use crate::util::geometry::RAY_OFFSET_REL;
use anyhow::{anyhow, bail, Result};
use std::collections::{HashMap, HashSet};
use std::sync::Mutex;

/// WGSL `Params`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    pub width: u32,
    pub height: u32,
    pub seed: u32,
    pub sample_base: u32,
    pub spp: u32,
    pub n_techniques: u32,
    pub weighting: u32,
    pub n_emitters: u32,
    pub cam_pos: [f32; 3],
    /// Rays leaving a hit start this × max(|p0| + |e1| + |e2|) off its plane (`util::geometry::ray_offset`).
    pub ray_offset: f32,
    pub cam_fwd: [f32; 3],
    /// Σ n_i: technique samples per camera sample.
    pub n_samples: u32,
    pub cam_right: [f32; 3],
    /// `Estimator` tag.
    pub estimator: u32,
    pub cam_up: [f32; 3],
    /// Floats per pixel in the sums buffer.
    pub stride: u32,
    pub tech: [u32; MAX_TECHNIQUES],
    pub count: [u32; MAX_TECHNIQUES],
    /// Invocations per pixel (grid z); each draws `spp` camera samples.
    pub slices: u32,
    /// 1: accumulate the AOV sums.
    pub aov: u32,
    /// The dispatch covers rows [row0, row0 + rows).
    pub row0: u32,
    pub rows: u32,
    /// Light-selection grid (mis::light_select::Grid).
    pub grid_min: [f32; 3],
    pub grid_cells: u32,
    pub grid_inv_cell: [f32; 3],
    /// The last shading vertex D − 1 (`PathDepth::last_vertex`).
    pub last_vertex: u32,
    pub grid_dims: [u32; 4],
    /// The buffers' pixels are the tile at (x0, y0) of a W × H image:
    /// (x0, y0, W, H); random numbers and camera rays use image coordinates.
    pub tile: [u32; 4],
    /// Paths: (Russian roulette from this vertex, optimal systems per pixel,
    /// offset of the path block in a pixel's sums, floats per further system).
    pub path: [u32; 4],
    /// Floats per pixel in the solved buffer (`PixelLayout::solved_stride`).
    pub solved_stride: u32,
    pub _pad: [u32; 3],
    /// Adaptive allocation: (offset of [Σ f S, Σ W̃, M_k] in a pixel's sums
    /// (0: none), offset of the pilot's moments, menu entries E, index of
    /// the counts word in a pixel's solved values; `NONE`: no allocation).
    pub alloc: [u32; 4],
    /// The pilot's menu: E counts words (`allocation_word`).
    pub menu: [u32; 16],
}

/// How the sample pass adds floats to the per-pixel sums.
/// Uniform slots at the dynamic-offset alignment: one per dispatch of a submit.
pub const PARAM_SLOTS: u64 = 64;
/// `Params`' size rounded up to the dynamic-offset alignment (256 bytes).
const SLOT_STRIDE: u64 = (std::mem::size_of::<Params>() as u64).div_ceil(256) * 256;

/// The sample pass of a device: one pipeline per kernel variant (its
/// module specialised for it: `gpu::specialize`), each built once and
/// shared by every render.
pub struct SamplePass {
    /// Bind-group and pipeline layouts by `layout_index`.
    layouts: Vec<Option<(wgpu::BindGroupLayout, wgpu::PipelineLayout)>>,
    pub mode: AtomicMode,
    variants: Mutex<HashMap<Variant, (wgpu::ComputePipeline, f64)>>,
    /// Variants that ran once (`first_run`: drivers that compile at the
    /// first dispatch have compiled them).
    warmed: Mutex<HashSet<Variant>>,
    cache: Option<wgpu::PipelineCache>,
    /// The workgroup shape of this adapter class (`WG_X`, `WG_Y`).
    pub workgroup: Workgroup,
}

/// The per-render state of the sample pass: its pipeline (variant), its
/// parameter slots and the bind group over the scene and per-pixel buffers.
pub struct SampleBindings {
    pipeline: wgpu::ComputePipeline,
    pub variant: Variant,
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

fn buffer_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

/// The bind group layout of the sample pass (`features`): its own bindings
/// and every scene array (a kernel that declares fewer leaves the rest
/// unused), uniform where the scene memory is and the array may be; with
/// `packed` the storage arrays are the packs and their bases.
fn layout_entries(uniform_scene: bool, ray_query: bool, packed: bool) -> Vec<wgpu::BindGroupLayoutEntry> {
    use wgpu::BufferBindingType::{Storage, Uniform};
    let mut entries = vec![
        wgpu::BindGroupLayoutEntry {
            binding: pass::PARAMS,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Params>() as u64),
            },
            count: None,
        },
        buffer_entry(pass::SUMS, Storage { read_only: false }),
        buffer_entry(pass::SOLVED, Storage { read_only: true }),
    ];
    for (_, b) in scene_bindings() {
        let uniform = b.is_uniform(uniform_scene);
        if uniform || !packed {
            entries.push(buffer_entry(b.slot, if uniform { Uniform } else { Storage { read_only: true } }));
        }
    }
    if packed {
        entries.extend(PACKS.iter().map(|p| buffer_entry(p.slot, Storage { read_only: true })));
        entries.push(buffer_entry(pass::SCENE_BASE, Uniform));
    }
    if ray_query {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: pass::TLAS,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::AccelerationStructure { vertex_return: false },
            count: None,
        });
    }
    entries
}

/// The layouts' index: scene memory (uniform, packed) × tracing (ray queries).
fn layout_index(uniform: bool, ray_query: bool, packed: bool) -> usize {
    uniform as usize + 2 * ray_query as usize + 4 * packed as usize
}

impl SamplePass {
    pub fn new(gpu: &GpuContext, mode: AtomicMode) -> Result<SamplePass> {
        let workgroup = super::plan::workgroup(&gpu.plan_adapter(), &gpu.tuning)?;
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let make = |uniform_scene: bool, ray_query: bool, packed: bool| {
            let entries = layout_entries(uniform_scene, ray_query, packed);
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("sample pass"), entries: &entries });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("sample pass"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            (layout, pl)
        };
        // [storage, uniform] scene memory × [BVH or kernel, ray-query] tracing
        // (the latter only on devices with ray queries) × [one buffer per
        // array, packed]; only the layouts within the device's limits.
        let rq = gpu.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY);
        let limits = &gpu.limits;
        let mut layouts: Vec<Option<(wgpu::BindGroupLayout, wgpu::PipelineLayout)>> = (0..8).map(|_| None).collect();
        for k in 0..8 {
            let (u, r, p) = (k & 1 == 1, k & 2 == 2, k & 4 == 4);
            let fits = super::features::storage_buffers(u, p) <= limits.max_storage_buffers_per_shader_stage
                && super::features::uniform_buffers(u, p) <= limits.max_uniform_buffers_per_shader_stage;
            if (!r || rq) && fits {
                layouts[layout_index(u, r, p)] = Some(make(u, r, p));
            }
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(anyhow!("sample pass shader failed to build: {e}"));
        }
        let cache = super::pipeline_cache::open(gpu);
        // Variants are built on first use (a JIT compile on lavapipe).
        Ok(SamplePass { layouts, mode, variants: Mutex::new(HashMap::new()), warmed: Mutex::new(HashSet::new()), cache, workgroup })
    }

    /// The layouts of a variant's scene memory and tracing.
    fn layout(&self, v: &Variant) -> Result<&(wgpu::BindGroupLayout, wgpu::PipelineLayout)> {
        self.layouts[layout_index(v.uniform.is_some(), v.ray_query, v.packed)].as_ref().ok_or_else(|| {
            if v.ray_query {
                anyhow!("kernel variant {v} needs ray queries, which this device lacks")
            } else {
                anyhow!("kernel variant {v} binds more buffers than this device allows")
            }
        })
    }

    /// The pipeline of `variant` for `scene`, built on first use (and its build
    /// seconds). A variant with baked geometry takes its source from `scene`.
    pub fn pipeline_timed(&self, gpu: &GpuContext, variant: Variant, scene: &SceneBuffers) -> Result<(wgpu::ComputePipeline, f64)> {
        if let Some(p) = self.variants.lock().expect("variants").get(&variant) {
            return Ok(p.clone());
        }
        let baked = match (variant.baked, &scene.baked) {
            (None, _) => None,
            (Some(k), Some(b)) if b.key == k => Some(b.wgsl.as_str()),
            (Some(_), _) => bail!("kernel variant {variant} holds other geometry than this scene's"),
        };
        let t0 = std::time::Instant::now();
        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut named = variant.constants();
        named.extend(self.workgroup.constants());
        // The driver gets the kernel with its constants applied and their
        // dead branches cut (`gpu::specialize`): nothing left to override.
        let wgsl = joined(&sample_pass_modules(self.mode, &variant, baked));
        let module = gpu.shader_module_ir("sample_pass.wgsl", super::specialize::specialize(&wgsl, &named)?);
        let pipeline = gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("sample pass"),
            layout: Some(&self.layout(&variant)?.1),
            module: &module,
            entry_point: Some("sample_pass"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: self.cache.as_ref(),
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(anyhow!("sample pass variant {variant} failed to build: {e}"));
        }
        let secs = t0.elapsed().as_secs_f64();
        super::pipeline_cache::save(gpu, self.cache.as_ref());
        self.variants.lock().expect("variants").insert(variant, (pipeline.clone(), secs));
        Ok((pipeline, secs))
    }

    /// True the first time it is asked for `variant` (its first dispatch is
    /// then due: `RenderJob::warm_up`).
    pub fn first_run(&self, variant: Variant) -> bool {
        self.warmed.lock().map(|mut w| w.insert(variant)).unwrap_or(true)
    }

    /// Variants built so far (each once per pass).
    pub fn compiled_variants(&self) -> usize {
        self.variants.lock().map_or(0, |v| v.len())
    }

    pub fn pipeline(&self, gpu: &GpuContext, variant: Variant, scene: &SceneBuffers) -> Result<wgpu::ComputePipeline> {
        Ok(self.pipeline_timed(gpu, variant, scene)?.0)
    }

    pub fn bindings(&self, gpu: &GpuContext, variant: Variant, scene: &SceneBuffers, sums: &wgpu::Buffer, solved: &wgpu::Buffer) -> Result<SampleBindings> {
        if variant.packed != scene.memory.packed {
            bail!("kernel variant {variant} expects other scene memory than this scene's");
        }
        if variant.ray_query && scene.ray_query.is_none() {
            bail!("kernel variant {variant} traces ray queries, but this scene has no acceleration structures");
        }
        let pipeline = self.pipeline(gpu, variant, scene)?;
        let params = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sample pass params"),
            size: PARAM_SLOTS * SLOT_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // The scene's buffers of the variant's layout (a packed scene with
        // uniform arrays also serves variants that read them from the packs).
        let slots: Vec<u32> = layout_entries(variant.uniform.is_some(), variant.ray_query, variant.packed).iter().map(|e| e.binding).collect();
        let entries: Vec<wgpu::BindGroupEntry> = [
            wgpu::BindGroupEntry {
                binding: pass::PARAMS,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &params,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<Params>() as u64),
                }),
            },
            wgpu::BindGroupEntry { binding: pass::SUMS, resource: sums.as_entire_binding() },
            wgpu::BindGroupEntry { binding: pass::SOLVED, resource: solved.as_entire_binding() },
        ]
        .into_iter()
        .chain(
            scene
                .buffers
                .iter()
                .filter(|(slot, _)| slots.contains(slot))
                .map(|(slot, buf)| wgpu::BindGroupEntry { binding: *slot, resource: buf.as_entire_binding() }),
        )
        .chain(scene.ray_query.as_ref().filter(|_| variant.ray_query).map(|r| wgpu::BindGroupEntry { binding: pass::TLAS, resource: r.tlas.as_binding() }))
        .collect();
        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind_group =
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("sample pass"), layout: &self.layout(&variant)?.0, entries: &entries });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(anyhow!("kernel variant {variant} cannot bind this scene's buffers: {e}"));
        }
        Ok(SampleBindings { pipeline, variant, params, bind_group })
    }

    /// Write the parameters of dispatch `slot` (< PARAM_SLOTS) of the next submit.
    pub fn write_params(&self, gpu: &GpuContext, b: &SampleBindings, slot: usize, p: &Params) {
        assert!((slot as u64) < PARAM_SLOTS);
        gpu.queue.write_buffer(&b.params, slot as u64 * SLOT_STRIDE, bytemuck::bytes_of(p));
    }

    /// Record one dispatch that uses parameter slot `slot`.
    pub fn encode(&self, enc: &mut wgpu::CommandEncoder, b: &SampleBindings, slot: usize, p: &Params, ts: Option<wgpu::ComputePassTimestampWrites>) {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("sample pass"), timestamp_writes: ts });
        pass.set_pipeline(&b.pipeline);
        pass.set_bind_group(0, &b.bind_group, &[(slot as u64 * SLOT_STRIDE) as u32]);
        let (gx, gy) = self.workgroup.groups(p.width, p.rows);
        pass.dispatch_workgroups(gx, gy, p.slices);
    }
}

/// Parameters of one dispatch; strides and offsets from `layout`.
#[allow(clippy::too_many_arguments)]
pub fn params(
    scene: &Scene,
    grid: &Grid,
    width: u32,
    height: u32,
    seed: u32,
    set: &TechniqueSet,
    weighting: Weighting,
    layout: &crate::pixel_layout::PixelLayout,
    n_emitters: u32,
) -> Params {
    let (estimator, path) = (layout.estimator, &layout.path);
    let mut p = Params {
        width,
        height,
        rows: height,
        seed,
        n_techniques: set.len() as u32,
        n_samples: set.total_samples(),
        weighting: weighting as u32,
        estimator: estimator as u32,
        stride: layout.sums_stride() as u32,
        solved_stride: layout.solved_stride() as u32,
        last_vertex: path.last_vertex(),
        path: [path.rr_depth, layout.systems() as u32, layout.path_block() as u32, layout.system_floats() as u32],
        aov: layout.has_aov() as u32,
        grid_min: grid.min.to_array(),
        grid_cells: grid.cells() as u32,
        grid_inv_cell: grid.inv_cell.to_array(),
        // w: the scene's emitters overlap (HAS_COINCIDENT's rule applies; a
        // general kernel renders other scenes as their own kernels do).
        grid_dims: [grid.dims[0], grid.dims[1], grid.dims[2], (!scene.overlapping_emitters.is_empty()) as u32],
        slices: 1,
        n_emitters,
        ray_offset: RAY_OFFSET_REL as f32,
        tile: [0, 0, width, height],
        ..Default::default()
    };
    p.alloc = [0, 0, 0, super::scene_arrays::NONE];
    if layout.allocation {
        let menu = crate::mis::allocation::menu(set.len());
        p.alloc =
            [layout.allocated_sums().unwrap_or(0) as u32, layout.moments().unwrap_or(0) as u32, menu.len() as u32, layout.solved_counts().unwrap_or(0) as u32];
        for (w, m) in p.menu.iter_mut().zip(&menu) {
            *w = crate::pixel_layout::allocation_word(m);
        }
        // Each vertex's random dimensions leave room for the most any entry
        // draws (reference::VertexCounts::dim_samples): the kernels' counts
        // come from the pixel's word, never from n_samples.
        p.n_samples = crate::mis::allocation::dim_samples(&crate::mis::allocation::pilot_counts(&set.sample_counts()), &menu);
    }
    set_camera(&mut p, &scene.camera);
    for (k, (t, n)) in set.techniques.iter().enumerate() {
        p.tech[k] = t.tag();
        p.count[k] = *n;
    }
    p
}

/// The pinhole camera's fields of `p` (for its whole image, `p.tile`'s W × H).
pub fn set_camera(p: &mut Params, c: &crate::scene::Camera) {
    let tan = (0.5 * c.yfov as f64).tan();
    let aspect = p.tile[2] as f64 / p.tile[3] as f64;
    p.cam_pos = c.position.to_array();
    p.cam_fwd = c.forward.to_array();
    p.cam_right = (c.right().as_dvec3() * tan * aspect).as_vec3().to_array();
    p.cam_up = (c.up.as_dvec3() * tan).as_vec3().to_array();
}

#[cfg(test)]
mod tests {
    use super::Variant;
    use crate::gpu::features::Feature;

    /// The composed WGSL parses and validates with naga (no device needed).
    #[test]
    fn composed_wgsl_validates() {
        // A coat's lobe and rough glass are GGX: the `ggx` row is on for
        // every scene with either.
        let lean =
            Variant::GENERAL.with(Feature::Ggx, false).with(Feature::Clearcoat, false).with(Feature::Transmission, false).with(Feature::SelectionTables, false);
        let uniform = crate::gpu::UniformScene { nodes: 8, tris: 64, materials: 4, emitters: 4, selection: 1 };
        for (mode, caps, v) in [
            (super::AtomicMode::CompareExchange, naga::valid::Capabilities::empty(), Variant::GENERAL),
            (super::AtomicMode::Float, naga::valid::Capabilities::SHADER_FLOAT32_ATOMIC, Variant::GENERAL),
            (super::AtomicMode::Float, naga::valid::Capabilities::SHADER_FLOAT32_ATOMIC, lean),
            // Owned pixels: plain adds, no atomic capability needed.
            (super::AtomicMode::Float, naga::valid::Capabilities::empty(), Variant { owned_pixels: true, ..lean }),
            // Packed scene arrays (WebGPU's limits: no optional capability),
            // alone and beside the uniform ones.
            (super::AtomicMode::CompareExchange, naga::valid::Capabilities::empty(), Variant { packed: true, ..Variant::GENERAL }),
            (super::AtomicMode::CompareExchange, naga::valid::Capabilities::empty(), Variant { packed: true, uniform: Some(uniform), ..lean }),
            // Ray queries (the baked geometry, where given, replaces them).
            (
                super::AtomicMode::Float,
                naga::valid::Capabilities::SHADER_FLOAT32_ATOMIC | naga::valid::Capabilities::RAY_QUERY,
                Variant { ray_query: true, ..Variant::GENERAL },
            ),
        ] {
            let cornell = crate::scene::Scene::cornell();
            let baked = {
                let a = crate::gpu::SceneArrays::new(&cornell, &crate::mis::light_select::LightSelection::train(&cornell));
                crate::gpu::baked::BakedGeometry::new(&a.tris, &a.materials, &a.emitters, false)
            };
            for geometry in [None, Some(baked.wgsl.as_str())] {
                let src = crate::gpu::sample_pass_wgsl(mode, &v, geometry);
                let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).unwrap_or_else(|e| panic!("{mode:?}: {e:?}"));
                assert!(module.entry_points.iter().any(|e| e.name == "sample_pass"));
                // Exactly one `trace`: the BVH's, or the baked one in its place.
                assert!(module.functions.iter().filter(|(_, f)| f.name.as_deref() == Some("trace")).count() == 1);
                let names: Vec<&str> = crate::gpu::compose::sample_pass_modules(mode, &v, geometry).iter().map(|m| m.0).collect();
                assert_eq!(names.contains(&"bvh_trace.wgsl"), geometry.is_none() && !v.ray_query, "{names:?}");
                assert_eq!(names.contains(&"rq_trace.wgsl"), geometry.is_none() && v.ray_query, "{names:?}");
            }
        }
        for (f64, caps) in [(false, naga::valid::Capabilities::empty()), (true, naga::valid::Capabilities::FLOAT64)] {
            let src = crate::gpu::solve_wgsl(f64);
            let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).unwrap_or_else(|e| panic!("f64={f64}: {e:?}"));
        }
    }

    /// A diffuse-only, single-light scene's kernel has no GGX code and no
    /// light-selection table; a glossy many-light one has both.
    #[test]
    fn lean_variant_leaves_out_ggx_and_selection_tables() {
        use crate::scene::Scene;
        use crate::settings::{Method, Settings};
        let cornell = Scene::cornell();
        let v = crate::gpu::plan::features(&cornell, &Settings::new(8, 8, 1, Method::Power));
        assert!(
            !v.has(Feature::Ggx)
                && !v.has(Feature::SelectionTables)
                && !v.has(Feature::OptimalSums)
                && !v.has(Feature::Textures)
                && v.techniques.unwrap().n == 2,
            "{v}"
        );
        let src = crate::gpu::sample_pass_wgsl(super::AtomicMode::Float, &v, None);
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let names: Vec<String> = module.functions.iter().filter_map(|(_, f)| f.name.clone()).collect();
        for absent in ["ggx_d", "smith_v", "smith_g1", "grid_cell", "light_dist"] {
            assert!(!names.iter().any(|n| n == absent), "{absent} in the lean kernel");
        }
        assert!(!module.global_variables.iter().any(|(_, g)| g.name.as_deref() == Some("selection")), "no selection table binding");
        let glossy = Scene::many_lights();
        let v2 = crate::gpu::plan::features(&glossy, &Settings::new(8, 8, 1, Method::Optimal));
        assert!(v2.has(Feature::Ggx) && v2.has(Feature::SelectionTables) && v2.has(Feature::OptimalSums), "{v2}");
        let module = naga::front::wgsl::parse_str(&crate::gpu::sample_pass_wgsl(super::AtomicMode::Float, &v2, None)).unwrap();
        let names: Vec<String> = module.functions.iter().filter_map(|(_, f)| f.name.clone()).collect();
        assert!(["ggx_d", "grid_cell"].iter().all(|f| names.iter().any(|n| n == f)));
        // Delta lights: the generated sum calls a light type's function only when its feature is on.
        let wgsl = |v: &Variant| crate::gpu::sample_pass_wgsl(super::AtomicMode::Float, v, None);
        assert!(wgsl(&v).contains("const HAS_DELTA_LIGHTS: bool = false;") && wgsl(&v).contains("{ return vec3f(0.0); }"));
        let delta = crate::gpu::features::FEATURES.iter().find(|r| r.delta.is_some()).unwrap();
        let lit = wgsl(&v.with(delta.feature, true));
        assert!(lit.contains("const HAS_DELTA_LIGHTS: bool = true;") && lit.contains(&format!("{{ return {}(sh); }}", delta.delta.unwrap())), "{lit}");
    }

    /// A fixed technique set fixes the tags; solid-angle code is kept only
    /// when a technique uses it, and a variant covers only its own set.
    #[test]
    fn technique_tags_are_fixed_with_the_set() {
        use crate::mis::{Selection, Technique};
        use crate::scene::Scene;
        use crate::settings::{Method, Settings};
        let cornell = Scene::cornell();
        let c = |v: &Variant, k: &str| v.constants().into_iter().find(|(n, _)| n == k).map(|(_, x)| x);
        let area = crate::gpu::plan::features(&cornell, &Settings::new(8, 8, 1, Method::Power));
        assert_eq!(
            (c(&area, "HAS_SPHERICAL"), c(&area, "TECH_TAG_0"), c(&area, "TECH_TAG_1")),
            (Some(0.0), Some(0.0), Some(Technique::LIGHT_POWER.tag() as f64))
        );
        let s = Settings { samples: vec![(Technique::Bsdf, 1), (Technique::LightSolidAngle(Selection::Power), 1)], ..Settings::new(8, 8, 1, Method::Power) };
        let solid = crate::gpu::plan::features(&cornell, &s);
        assert_eq!(c(&solid, "HAS_SPHERICAL"), Some(1.0));
        assert!(!area.covers(&solid) && !solid.covers(&area) && area.covers(&area));
        assert!(Variant::GENERAL.covers(&solid) && c(&Variant::GENERAL, "TECH_TAG_0").is_none() && c(&Variant::GENERAL, "HAS_SPHERICAL") == Some(1.0));
        // The samples per technique are fixed too; a variant with counts read
        // from the parameters covers any counts.
        assert_eq!((c(&area, "TECH_COUNT_0"), c(&area, "TECH_COUNT_1"), c(&area, "TECH_COUNT_2")), (Some(1.0), Some(1.0), Some(0.0)));
        let s3 = Settings { samples: vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 3)], ..Settings::new(8, 8, 1, Method::Power) };
        let three = crate::gpu::plan::features(&cornell, &s3);
        assert_eq!(c(&three, "TECH_COUNT_1"), Some(3.0));
        assert!(three.to_string().contains("techniques=2 samples=1,3 "), "{three}");
        assert!(!area.covers(&three) && !three.covers(&area));
        // The pilot's menu words are constants with the technique count
        // (entry 3 of two techniques is (1, 1): word 1 | 1 << 3), none in
        // the general kernel.
        assert_eq!((c(&area, "MENU_LEN"), c(&area, "MENU_WORD_3"), c(&area, "MENU_WORD_8")), (Some(8.0), Some(9.0), None));
        assert_eq!(c(&Variant::GENERAL, "MENU_WORD_0"), None);
        let any_counts = Variant { techniques: area.techniques.map(|f| crate::gpu::variant::FixedSet { counts: None, ..f }), ..area };
        assert!(any_counts.covers(&three) && any_counts.covers(&area) && c(&any_counts, "TECH_COUNT_0").is_none());
        assert!(any_counts.to_string().contains("techniques=2 samples=any "), "{any_counts}");
    }

    /// Packed, every scene array is read through its accessor from a pack
    /// (no binding of its own), and the sample pass declares at most
    /// WebGPU's 8 storage buffers.
    #[test]
    fn packed_kernels_bind_only_the_packs() {
        let v = Variant { packed: true, ..Variant::GENERAL };
        let src = crate::gpu::sample_pass_wgsl(super::AtomicMode::CompareExchange, &v, None);
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let storage = module.global_variables.iter().filter(|(_, g)| matches!(g.space, naga::AddressSpace::Storage { .. })).count();
        assert!(storage as u32 <= wgpu::Limits::default().max_storage_buffers_per_shader_stage, "{storage} storage buffers");
        for (_, b) in crate::gpu::features::scene_bindings() {
            assert!(!module.global_variables.iter().any(|(_, g)| g.name.as_deref() == Some(b.name)), "{} is bound", b.name);
            assert!(module.functions.iter().any(|(_, f)| f.name.as_deref() == Some(&format!("{}_at", b.name))), "{}_at", b.name);
        }
        let plain = crate::gpu::sample_pass_wgsl(super::AtomicMode::CompareExchange, &Variant::GENERAL, None);
        assert!(!plain.contains("packed_geometry") && plain.contains("fn nodes_at(i: u32) -> BvhNode { return nodes[i]; }"));
    }

    #[test]
    fn params_twin_matches_wgsl_layout() {
        let src = crate::gpu::sample_pass_wgsl(super::AtomicMode::CompareExchange, &Variant::GENERAL, None);
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        for (h, ty) in module.types.iter() {
            let want = match ty.name.as_deref() {
                Some("Params") => std::mem::size_of::<super::Params>(),
                Some("Material") => std::mem::size_of::<crate::gpu::MaterialGpu>(),
                Some("BvhNode") => std::mem::size_of::<crate::gpu::compact_bvh::CompactNode>(),
                _ => continue,
            };
            assert_eq!(layouter[h].size as usize, want, "{:?}", ty.name);
        }
        let solve = naga::front::wgsl::parse_str(&crate::gpu::compose::solve_wgsl(false)).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(solve.to_ctx()).unwrap();
        let (h, _) = solve.types.iter().find(|(_, t)| t.name.as_deref() == Some("SolveParams")).unwrap();
        assert_eq!(layouter[h].size as usize, std::mem::size_of::<crate::gpu::SolveParams>());
    }
}

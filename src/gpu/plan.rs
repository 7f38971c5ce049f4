//! The kernel plan: every decision about which kernel a render runs, in one
//! place. `choose` returns, for an adapter, a scene, the render's settings and
//! the tuning overrides, the kernel variant (features, technique set,
//! estimator), the scene memory (storage or uniform arrays), whether the
//! geometry is compiled into the kernel, whether pixels are owned by one
//! invocation, the workgroup shape and the exact list of WGSL modules.
//!
//! The scene's part (`scene_memory`) is decided once per scene when its
//! buffers are uploaded (`SceneBuffers::new`), by the same rules.
//!
//! Environment overrides are read in one place (`tuning::Tuning::from_env`,
//! table in docs/ARCHITECTURE.md) and reach the plan as `Tuning`.

use super::baked::MAX_BAKED_TRIANGLES;
use super::compose::{sample_pass_modules, AtomicMode};
use super::feature_set::Features;
use super::scene_arrays::{SceneArrays, UniformScene};
pub use super::tracing::Tracing;
pub use super::tuning::Tuning;
use super::variant::{FixedSet, Variant, MAX_TAGS};
use super::workgroup::Workgroup;
use crate::scene::Scene;
use crate::settings::Settings;
use anyhow::Result;

/// What the plan reads of an adapter.
#[derive(Clone, Debug)]
pub struct Adapter {
    /// Its name (drivers with quirks: `gpu::quirks`).
    pub name: String,
    pub class: wgpu::DeviceType,
    /// Largest subgroup size (0 if unknown).
    pub simd: u32,
    pub limits: wgpu::Limits,
    /// SHADER_FLOAT32_ATOMIC.
    pub float_atomics: bool,
    /// EXPERIMENTAL_RAY_QUERY.
    pub ray_query: bool,
}

/// The scene's memory on an adapter: decided once per scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SceneMemory {
    /// Some: the BVH, triangles, materials, emitters and selection tables are
    /// (also) uniform arrays of these sizes, else storage buffers only.
    pub uniform: Option<UniformScene>,
    /// The storage arrays are packed into the buffers of `features::PACKS`
    /// (`packed`), else one storage buffer each.
    pub packed: bool,
    /// How rays are traced: the triangles compiled into the kernel, the BVH
    /// or ray queries.
    pub tracing: Tracing,
}

/// Whether the scene's storage arrays are packed (`OMIS_PACKED_SCENE`
/// forces it): when the device binds fewer storage buffers per stage than
/// one per array would need (WebGPU's default limit of 8, SwiftShader's 10).
pub fn packed(adapter: &Adapter, uniform: bool, tuning: &Tuning) -> bool {
    tuning.packed_scene.unwrap_or_else(|| super::features::needs_packing(&adapter.limits, uniform))
}

/// Uniform arrays: software rasterisers (lavapipe) load a storage buffer word
/// by word and lane by lane but a uniform buffer with one gather; on GPUs
/// divergent uniform reads serialise, so only CPU adapters use them, and only
/// when every padded array fits the uniform binding (at most 64 KiB).
/// Tracing (`OMIS_TRACING` or `--tracing` forces one): the geometry in the
/// kernel on CPU adapters for at most `MAX_BAKED_TRIANGLES` triangles; ray
/// queries on GPUs that have them (ray-tracing hardware; not measured here);
/// the BVH otherwise, also on lavapipe 25, where its ray queries traced no
/// faster than the BVH (docs/performance.md).
pub fn scene_memory(adapter: &Adapter, scene: &Scene, a: &SceneArrays, tuning: &Tuning) -> SceneMemory {
    let cpu = adapter.class == wgpu::DeviceType::Cpu;
    let uniform = tuning.uniform_scene.unwrap_or(cpu).then(|| UniformScene {
        nodes: (a.nodes.len() as u32).max(1).next_power_of_two(),
        tris: (a.tris.len() as u32).max(1).next_power_of_two(),
        materials: (a.materials.len() as u32).max(1).next_power_of_two(),
        emitters: (a.emitters.len() as u32).max(1).next_power_of_two(),
        selection: (a.selection.len() as u32).max(1).next_power_of_two(),
    });
    let limit = adapter.limits.max_uniform_buffer_binding_size.min(65536);
    let uniform = uniform.filter(|u| u.bytes().iter().all(|&b| b <= limit));
    let tracing = tuning.tracing.unwrap_or_else(|| {
        if kernel_geometry(adapter.class, scene.triangles.len(), tuning.kernel_geometry) {
            Tracing::Kernel
        } else if adapter.ray_query && !cpu {
            Tracing::RayQuery
        } else {
            Tracing::Bvh
        }
    });
    // The baked geometry has no alpha cutouts, glass, coats or specular colours; it and ray queries have no
    // tie-break for overlapping emitters (the BVH's HAS_COINCIDENT).
    let unbakeable = scene.materials.iter().any(|m| m.alpha_cutoff.is_some() || m.transmits() || m.has_clearcoat() || m.has_specular_color());
    let ties = !scene.overlapping_emitters.is_empty() && tuning.tracing.is_none();
    let tracing = if (tracing == Tracing::Kernel && (a.tris.is_empty() || unbakeable)) || ties { Tracing::Bvh } else { tracing };
    SceneMemory { uniform, packed: packed(adapter, uniform.is_some(), tuning), tracing }
}

/// The scene's triangles compiled into the kernel, when its memory traces them so.
pub fn baked_geometry(memory: &SceneMemory, scene: &Scene, a: &SceneArrays) -> Option<super::baked::BakedGeometry> {
    (memory.tracing == Tracing::Kernel).then(|| super::baked::BakedGeometry::new(&a.tris, &a.materials, &a.emitters, scene.has_lights_off_surfaces()))
}

fn kernel_geometry(class: wgpu::DeviceType, triangles: usize, force: Option<bool>) -> bool {
    force.unwrap_or(class == wgpu::DeviceType::Cpu && triangles <= MAX_BAKED_TRIANGLES)
}

/// The sample pass's workgroup: `OMIS_WORKGROUP`, else per adapter class
/// (CPU adapters: rows of the SIMD width), within the device's limits.
pub fn workgroup(adapter: &Adapter, tuning: &Tuning) -> Result<Workgroup> {
    let wg = workgroup_shape(adapter, tuning);
    wg.check(&adapter.limits)?;
    Ok(wg)
}

fn workgroup_shape(adapter: &Adapter, tuning: &Tuning) -> Workgroup {
    tuning.workgroup.or_else(|| super::quirks::workgroup(&adapter.name)).unwrap_or_else(|| Workgroup::for_class(adapter.class, adapter.simd))
}

/// Camera samples per dispatch we aim for (bounds one dispatch's run time
/// while keeping enough invocations in flight).
pub const TARGET_INVOCATIONS: u64 = 65536;

/// Invocations per pixel (grid z) a dispatch may use: enough to keep
/// `TARGET_INVOCATIONS` in flight on small images.
pub fn max_slices(pixels: u64) -> u32 {
    ((TARGET_INVOCATIONS / pixels.max(1)) as u32).max(1)
}

/// Whether a render keeps one invocation per pixel in every dispatch, so its
/// sums need no atomics: always on CPU adapters, whose few cores are kept
/// busy by any image's rows (an atomic add there is a locked compare-exchange
/// loop per lane); on GPUs when the image alone fills `TARGET_INVOCATIONS`.
pub fn owned_pixels(class: wgpu::DeviceType, pixels: u64) -> bool {
    class == wgpu::DeviceType::Cpu || max_slices(pixels) == 1
}

/// Camera samples one invocation takes when a dispatch has enough: its
/// optimal-MIS sums are reduced in registers and added to the pixel once.
/// GPUs want many invocations in flight; CPU adapters (lavapipe) have a few
/// cores and pay per sum flushed, so they take 64 (docs/performance.md).
pub fn spp_per_invocation(class: wgpu::DeviceType) -> u32 {
    if class == wgpu::DeviceType::Cpu {
        64
    } else {
        4
    }
}

/// The features `settings` on `scene` need, nothing more: code behind a
/// feature that is off folds away (GGX, textures, selection tables, the
/// optimal-MIS and AOV sums), the estimator and heuristic are constants, and
/// the technique set (tags and sample counts) is fixed.
pub fn features(scene: &Scene, settings: &Settings) -> Variant {
    let est = settings.estimator();
    let techniques = settings.technique_set().ok().map(|set| {
        let mut f = FixedSet { n: set.len() as u32, tags: [0; MAX_TAGS], counts: Some([0; MAX_TAGS]) };
        for (k, (t, n)) in set.techniques.iter().enumerate().take(MAX_TAGS) {
            f.tags[k] = t.tag();
            if let Some(c) = f.counts.as_mut() {
                c[k] = *n;
            }
        }
        f
    });
    Variant {
        features: Features::needed(scene, settings),
        estimator: Some(est),
        weighting: (!est.keeps_systems()).then(|| settings.method.weighting()),
        techniques,
        uniform: None,
        packed: false,
        baked: None,
        ray_query: false,
        owned_pixels: false,
    }
}

/// Everything a render's kernels need.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelPlan {
    /// Features, technique set, estimator, scene memory, geometry and pixel
    /// ownership: the pipeline's key.
    pub variant: Variant,
    pub workgroup: Workgroup,
    pub atomics: AtomicMode,
    /// Camera samples one invocation takes when a dispatch has enough.
    pub spp_per_invocation: u32,
    /// The WGSL modules composed, in order (files of shaders/ and generated text).
    pub modules: Vec<&'static str>,
}

/// The kernel of a render of `scene` with `settings` on `adapter`, whose
/// buffers were uploaded with `memory` (and `baked`, the key of its kernel
/// geometry when `memory.kernel_geometry`).
/// (The workgroup is checked against the device's limits when the sample
/// pass is built: `workgroup`.)
pub fn choose(
    adapter: &Adapter,
    memory: &SceneMemory,
    baked: Option<super::baked::BakedKey>,
    scene: &Scene,
    settings: &Settings,
    tuning: &Tuning,
) -> KernelPlan {
    let pixels = settings.width as u64 * settings.height as u64;
    let variant = Variant {
        uniform: memory.uniform,
        packed: memory.packed,
        baked: baked.filter(|_| memory.tracing == Tracing::Kernel),
        ray_query: memory.tracing == Tracing::RayQuery,
        owned_pixels: owned_pixels(adapter.class, pixels),
        ..features(scene, settings)
    };
    let atomics = if adapter.float_atomics { AtomicMode::Float } else { AtomicMode::CompareExchange };
    let modules = sample_pass_modules(atomics, &variant, variant.baked.map(|_| "")).into_iter().map(|m| m.0).collect();
    KernelPlan { variant, workgroup: workgroup_shape(adapter, tuning), atomics, spp_per_invocation: spp_per_invocation(adapter.class), modules }
}

/// A sample-pass kernel as a driver receives it: the composed WGSL and the
/// pipeline's override constants (`Variant::constants` and the workgroup).
pub struct ComposedKernel {
    pub variant: Variant,
    pub wgsl: String,
    pub constants: Vec<(String, f64)>,
}

/// The kernel a render of `scene` with `settings` would run on `adapter`,
/// composed without a device (the scene's memory and geometry decided as
/// `SceneBuffers::new` does; `omis info --wgsl` writes the same text).
pub fn compose_kernel(
    adapter: &Adapter,
    scene: &Scene,
    selection: &crate::mis::light_select::LightSelection,
    settings: &Settings,
    tuning: &Tuning,
) -> ComposedKernel {
    let a = SceneArrays::new(scene, selection);
    let memory = scene_memory(adapter, scene, &a, tuning);
    let baked = baked_geometry(&memory, scene, &a);
    let p = choose(adapter, &memory, baked.as_ref().map(|b| b.key), scene, settings, tuning);
    let wgsl = super::compose::sample_pass_wgsl(p.atomics, &p.variant, baked.as_ref().filter(|_| p.variant.baked.is_some()).map(|b| b.wgsl.as_str()));
    let mut constants = p.variant.constants();
    constants.extend(p.workgroup.constants());
    ComposedKernel { variant: p.variant, wgsl, constants }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::light_select::LightSelection;
    use crate::settings::Method;

    fn lavapipe() -> Adapter {
        let limits = wgpu::Limits { max_storage_buffers_per_shader_stage: 16, ..wgpu::Limits::default() };
        Adapter { name: "llvmpipe".into(), class: wgpu::DeviceType::Cpu, simd: 8, limits, float_atomics: true, ray_query: false }
    }

    /// Under WebGPU's default limits (8 storage buffers per stage) the scene's
    /// arrays are packed and the sample pass binds no more than 8; with room
    /// for one buffer per array they are not; `OMIS_PACKED_SCENE` forces it.
    #[test]
    fn webgpu_limits_pack_the_scene_arrays() {
        let s = Scene::cornell();
        let a = SceneArrays::new(&s, &LightSelection::untrained(&s));
        let webgpu = Adapter {
            name: "a GPU".into(),
            class: wgpu::DeviceType::DiscreteGpu,
            simd: 32,
            limits: wgpu::Limits::default(),
            float_atomics: false,
            ray_query: false,
        };
        let m = scene_memory(&webgpu, &s, &a, &Tuning::default());
        assert!(m.packed && m.uniform.is_none(), "{m:?}");
        let max = wgpu::Limits::default().max_storage_buffers_per_shader_stage;
        use crate::gpu::features::storage_buffers;
        assert!(storage_buffers(false, false) > max && storage_buffers(false, true) <= max && storage_buffers(true, true) <= max);
        let cpu = Adapter { class: wgpu::DeviceType::Cpu, ..webgpu.clone() };
        let m = scene_memory(&cpu, &s, &a, &Tuning::default());
        assert!(m.packed && m.uniform.is_some(), "{m:?}");
        assert!(!scene_memory(&lavapipe(), &s, &a, &Tuning::default()).packed);
        let forced = Tuning { packed_scene: Some(true), ..Tuning::default() };
        assert!(scene_memory(&lavapipe(), &s, &a, &forced).packed);
        let p = choose(&webgpu, &m, None, &s, &Settings::new(8, 8, 1, Method::Optimal), &Tuning::default());
        assert!(p.variant.packed && p.variant.to_string().contains("scene-memory=uniform(") && p.atomics == AtomicMode::CompareExchange, "{}", p.variant);
    }

    #[test]
    fn cpu_adapters_get_uniform_arrays_and_kernel_geometry_for_small_scenes() {
        let s = Scene::cornell();
        let a = SceneArrays::new(&s, &LightSelection::untrained(&s));
        let m = scene_memory(&lavapipe(), &s, &a, &Tuning::default());
        assert!(m.uniform.is_some() && m.tracing == Tracing::Kernel, "{m:?}");
        let gpu = Adapter { class: wgpu::DeviceType::DiscreteGpu, simd: 32, ..lavapipe() };
        assert_eq!(scene_memory(&gpu, &s, &a, &Tuning::default()), SceneMemory { uniform: None, packed: false, tracing: Tracing::Bvh });
        let rtx = Adapter { ray_query: true, ..gpu.clone() };
        assert_eq!(scene_memory(&rtx, &s, &a, &Tuning::default()).tracing, Tracing::RayQuery);
        let lavapipe25 = Adapter { ray_query: true, ..lavapipe() };
        let ml = Scene::many_lights();
        let aml = SceneArrays::new(&ml, &LightSelection::untrained(&ml));
        assert_eq!(scene_memory(&lavapipe25, &ml, &aml, &Tuning::default()).tracing, Tracing::Kernel);
        let no_kernel = Tuning { kernel_geometry: Some(false), ..Tuning::default() };
        assert_eq!(scene_memory(&lavapipe25, &ml, &aml, &no_kernel).tracing, Tracing::Bvh);
        let rq = Tuning { tracing: Some(Tracing::RayQuery), ..Tuning::default() };
        assert_eq!(scene_memory(&lavapipe25, &s, &a, &rq).tracing, Tracing::RayQuery);
        let forced = Tuning { uniform_scene: Some(false), kernel_geometry: Some(false), ..Tuning::default() };
        assert_eq!(scene_memory(&lavapipe(), &s, &a, &forced), SceneMemory { uniform: None, packed: false, tracing: Tracing::Bvh });
        let on = Tuning { uniform_scene: Some(true), kernel_geometry: Some(true), ..Tuning::default() };
        assert_eq!(scene_memory(&gpu, &s, &a, &on).tracing, Tracing::Kernel);
        assert!(s.triangles.len() <= MAX_BAKED_TRIANGLES);
        assert!(kernel_geometry(wgpu::DeviceType::Cpu, MAX_BAKED_TRIANGLES, None));
        assert!(!kernel_geometry(wgpu::DeviceType::Cpu, MAX_BAKED_TRIANGLES + 1, None));
        assert!(kernel_geometry(wgpu::DeviceType::Cpu, 100_000, Some(true)));
        assert!(!kernel_geometry(wgpu::DeviceType::IntegratedGpu, 8, None));
    }

    #[test]
    fn the_plan_lists_the_modules_it_composes() {
        let s = Scene::cornell();
        let st = Settings::new(64, 64, 1, Method::Optimal);
        let m = SceneMemory { uniform: None, packed: false, tracing: Tracing::Bvh };
        let p = choose(&lavapipe(), &m, None, &s, &st, &Tuning::default());
        assert!(p.variant.owned_pixels && p.workgroup == Workgroup { x: 8, y: 8 } && p.spp_per_invocation == 64);
        for f in ["common.wgsl", "bvh_trace.wgsl", "ggx_none.wgsl", "light_select_single.wgsl", "accum_owned.wgsl", "sample_pass.wgsl"] {
            assert!(p.modules.contains(&f), "{f} missing from {:?}", p.modules);
        }
        let gpu = Adapter { class: wgpu::DeviceType::DiscreteGpu, simd: 32, ..lavapipe() };
        let p = choose(&gpu, &m, None, &Scene::many_lights(), &Settings::new(64, 64, 1, Method::Power), &Tuning::default());
        assert!(!p.variant.owned_pixels && p.spp_per_invocation == 4);
        assert!(p.modules.contains(&"accum_float.wgsl") && p.modules.contains(&"light_select.wgsl") && p.modules.contains(&"ggx.wgsl"), "{:?}", p.modules);
        let bad = Tuning { workgroup: Some(Workgroup { x: 4096, y: 4096 }), ..Tuning::default() };
        assert!(workgroup(&gpu, &bad).is_err() && workgroup(&gpu, &Tuning::default()).is_ok());
    }
}

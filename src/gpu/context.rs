//! GPU context: adapter selection on any backend, device with the optional
//! features the kernels can use when present.

pub use super::limits::OPTIONAL_FEATURES;
use super::limits::{feature_names, DeviceLimits};
use super::plan;
use super::tuning::Tuning;
use anyhow::{anyhow, bail, Result};

pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub features: wgpu::Features,
    pub limits: wgpu::Limits,
    /// What the device was opened with: the adapter's limits and features, or WebGPU's.
    pub device_limits: DeviceLimits,
    /// The environment's overrides of the kernel plan, read when the context opened.
    pub tuning: Tuning,
}

/// How to choose an adapter.
#[derive(Clone, Debug, Default)]
pub struct AdapterChoice {
    /// Case-insensitive substring of the adapter name (`--adapter` / `OMIS_ADAPTER`).
    pub name: Option<String>,
    /// The device's limits and optional features (`--limits` / `OMIS_LIMITS`; default: the adapter's).
    pub limits: Option<DeviceLimits>,
    /// Only adapters of this backend (GL's llvmpipe and Vulkan's share a name).
    pub backend: Option<wgpu::Backend>,
}

impl AdapterChoice {
    /// This choice, or the environment's (`Tuning::adapter`) when it names none.
    pub fn or_env(&self) -> Result<AdapterChoice> {
        Ok(self.or(&Tuning::from_env()?))
    }

    /// This choice, or `tuning`'s adapter when it names none.
    pub fn or(&self, tuning: &Tuning) -> AdapterChoice {
        AdapterChoice {
            name: self.name.clone().filter(|s| !s.is_empty()).or_else(|| tuning.adapter.clone()),
            limits: self.limits.or(tuning.limits),
            backend: self.backend,
        }
    }

    /// The limits chosen (the adapter's unless WebGPU's are asked for).
    pub fn device_limits(&self) -> DeviceLimits {
        self.limits.unwrap_or_default()
    }
}

const NO_ADAPTER_HELP: &str = "no GPU adapter found (on headless Linux install a software Vulkan driver: `apt-get install mesa-vulkan-drivers libvulkan1`)";

/// Every adapter wgpu finds on the backends `tuning` searches.
pub fn adapters(tuning: &Tuning) -> Vec<wgpu::Adapter> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor { backends: tuning.backends(), ..wgpu::InstanceDescriptor::new_without_display_handle() });
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
}

/// What omis would get on an adapter: its identity, the limits that matter
/// to the kernels, the optional features, tracing paths and atomics (one
/// `name: value` pair per line of `omis info --adapters`).
pub fn adapter_report(adapter: &wgpu::Adapter) -> Vec<(&'static str, String)> {
    let i = adapter.get_info();
    let l = adapter.limits();
    let f = adapter.features();
    let has = |x: wgpu::Features| f.contains(x);
    let mib = |b: u64| format!("{:.0} MiB", b as f64 / 1048576.0);
    let packed = super::features::needs_packing(&l, false);
    let mut tracing = vec!["bvh", "kernel"];
    if has(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
        tracing.insert(0, "ray-query");
    }
    vec![
        ("adapter", i.name.clone()),
        ("backend", format!("{:?}", i.backend)),
        ("type", format!("{:?}", i.device_type)),
        ("driver", format!("{} {}", i.driver, i.driver_info).trim().to_string()),
        (
            "storage buffers",
            format!(
                "{} per stage (omis binds {}: scene arrays {})",
                l.max_storage_buffers_per_shader_stage,
                super::features::storage_buffers(false, packed),
                if packed { "packed" } else { "one buffer each" }
            ),
        ),
        ("storage binding", format!("{} (buffer {})", mib(l.max_storage_buffer_binding_size), mib(l.max_buffer_size))),
        ("uniform binding", format!("{} KiB, {} per stage", l.max_uniform_buffer_binding_size / 1024, l.max_uniform_buffers_per_shader_stage)),
        (
            "workgroup",
            format!(
                "{} invocations, {}x{}x{}",
                l.max_compute_invocations_per_workgroup, l.max_compute_workgroup_size_x, l.max_compute_workgroup_size_y, l.max_compute_workgroup_size_z
            ),
        ),
        ("features", feature_names(f)),
        ("tracing", tracing.join(", ")),
        ("atomics", if has(wgpu::Features::SHADER_FLOAT32_ATOMIC) { "float (atomicAdd on f32)" } else { "compare-exchange on u32" }.into()),
        ("solve", if has(wgpu::Features::SHADER_F64) { "f64" } else { "f32" }.into()),
        ("webgpu limits", DeviceLimits::WebGpu.shortfall(adapter).unwrap_or_else(|| "met (--limits webgpu opens)".into())),
    ]
}

impl GpuContext {
    pub fn new(choice: &AdapterChoice) -> Result<GpuContext> {
        let tuning = Tuning::from_env()?;
        let adapters = adapters(&tuning);
        let choice = choice.or(&tuning);
        let adapter = choose_adapter(adapters, &choice)?;
        let info = adapter.get_info();
        let limits = choice.device_limits();
        if let Some(why) = limits.shortfall(&adapter) {
            bail!("{why}");
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&device_descriptor(&adapter, limits)))
            .map_err(|e| anyhow!("cannot open device on '{}': {e}", info.name))?;
        Self::with_tuning(adapter, device, queue, tuning, limits)
    }

    /// A context on a device opened elsewhere (the viewer's, from eframe)
    /// with `device_descriptor(adapter, limits)`.
    pub fn from_parts(adapter: wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue, limits: DeviceLimits) -> Result<GpuContext> {
        Self::with_tuning(adapter, device, queue, Tuning::from_env()?, limits)
    }

    fn with_tuning(adapter: wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue, tuning: Tuning, device_limits: DeviceLimits) -> Result<GpuContext> {
        let info = adapter.get_info();
        if !adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
            bail!("adapter '{}' has no compute shaders", info.name);
        }
        let features = device.features() & OPTIONAL_FEATURES;
        let limits = device.limits();
        Ok(GpuContext { adapter, device, queue, info, features, limits, device_limits, tuning })
    }

    /// Wait until the device has finished all submitted work.
    pub fn wait(&self) -> Result<()> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| anyhow!("GPU wait failed: {e}"))
    }

    /// The adapter as the kernel plan reads it.
    pub fn plan_adapter(&self) -> plan::Adapter {
        plan::Adapter {
            name: self.info.name.clone(),
            class: self.info.device_type,
            simd: self.info.subgroup_max_size,
            limits: self.limits.clone(),
            float_atomics: self.features.contains(wgpu::Features::SHADER_FLOAT32_ATOMIC),
            ray_query: self.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY),
        }
    }

    /// A shader module of this crate's WGSL, compiled without the loop
    /// counter wgpu otherwise adds to every loop (`force_loop_bounding`: a
    /// 64-bit count kept in two u32s, tested each iteration; docs/performance.md, "No
    /// forced loop counter"). Bounds checks stay on.
    pub fn shader_module(&self, label: &str, wgsl: String) -> wgpu::ShaderModule {
        let checks = wgpu::ShaderRuntimeChecks { force_loop_bounding: false, ..wgpu::ShaderRuntimeChecks::checked() };
        let desc = wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Wgsl(wgsl.into()) };
        // SAFETY: only this crate's shaders come here, and each of their
        // loops ends: counted loops have constant or parameter bounds (camera
        // samples, technique samples, a leaf's triangles, techniques), the
        // BVH traversal only moves to a child (whose index follows its
        // parent's in the depth-first layout of src/bvh.rs) or pops its
        // bounded stack, the Jacobi sweeps are capped, and the
        // compare-exchange add retries only while another invocation's
        // exchange succeeded.
        unsafe { self.device.create_shader_module_trusted(desc, checks) }
    }

    /// `shader_module` of a module already in naga's IR (`gpu::specialize`).
    pub fn shader_module_ir(&self, label: &str, module: naga::Module) -> wgpu::ShaderModule {
        let checks = wgpu::ShaderRuntimeChecks { force_loop_bounding: false, ..wgpu::ShaderRuntimeChecks::checked() };
        let desc = wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)) };
        // SAFETY: as `shader_module`'s: the same loops, with constant branches cut.
        unsafe { self.device.create_shader_module_trusted(desc, checks) }
    }

    /// The driver and its version as the adapter reports them, e.g.
    /// "llvmpipe, Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)".
    pub fn driver(&self) -> String {
        match (self.info.driver.trim(), self.info.driver_info.trim()) {
            ("", "") => "unknown".into(),
            (d, "") => d.into(),
            ("", i) => i.into(),
            (d, i) => format!("{d}, {i}"),
        }
    }

    /// One line: adapter, backend, driver, optional features in use.
    pub fn describe(&self) -> String {
        format!(
            "adapter: {} ({:?}, {:?}), driver: {}, limits: {}, optional features: {}",
            self.info.name,
            self.info.backend,
            self.info.device_type,
            self.driver(),
            self.device_limits.name(),
            feature_names(self.features)
        )
    }
}

/// The adapter `choice` names, else the best: discrete > integrated >
/// virtual > CPU, Vulkan/Metal/DX12 over GL, then the one with more of
/// omis's optional features (lavapipe over SwiftShader).
pub fn choose_adapter(adapters: Vec<wgpu::Adapter>, choice: &AdapterChoice) -> Result<wgpu::Adapter> {
    let adapters: Vec<wgpu::Adapter> = adapters.into_iter().filter(|a| choice.backend.is_none_or(|b| a.get_info().backend == b)).collect();
    let name = choice.name.clone().filter(|s| !s.is_empty());
    match &name {
        Some(want) => {
            let w = want.to_lowercase();
            let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
            adapters
                .into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&w))
                .ok_or_else(|| anyhow!("no adapter matches '{want}' (available: {})", if names.is_empty() { "none".into() } else { names.join(", ") }))
        }
        None => {
            let rank = |a: &wgpu::Adapter| {
                let i = a.get_info();
                let t = match i.device_type {
                    wgpu::DeviceType::DiscreteGpu => 0,
                    wgpu::DeviceType::IntegratedGpu => 1,
                    wgpu::DeviceType::VirtualGpu => 2,
                    wgpu::DeviceType::Cpu => 3,
                    wgpu::DeviceType::Other => 4,
                };
                let missing = (OPTIONAL_FEATURES - a.features()).iter().count();
                (t, (i.backend == wgpu::Backend::Gl) as u32, missing)
            };
            adapters.into_iter().min_by_key(rank).ok_or_else(|| anyhow!(NO_ADAPTER_HELP))
        }
    }
}

/// The device the renderer needs: by default the optional features the
/// adapter has and its own limits (the kernels want large storage
/// bindings); with `DeviceLimits::WebGpu` WebGPU's defaults and none.
pub fn device_descriptor(adapter: &wgpu::Adapter, limits: DeviceLimits) -> wgpu::DeviceDescriptor<'static> {
    let features = limits.features(adapter.features());
    wgpu::DeviceDescriptor {
        label: Some("omis"),
        required_features: features,
        required_limits: limits.limits(adapter),
        experimental_features: if features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
            // SAFETY: wgpu's experimental ray queries are used only for
            // opaque triangle geometry built once per scene (gpu::ray_query)
            // and traced with the plain query loop; tests compare them with
            // the BVH path and the CPU reference.
            unsafe { wgpu::ExperimentalFeatures::enabled() }
        } else {
            wgpu::ExperimentalFeatures::disabled()
        },
        ..Default::default()
    }
}

//! GPU context: adapter selection on any backend, device with the optional
//! features the kernels can use when present.

use super::plan;
use super::tuning::Tuning;
use anyhow::{anyhow, bail, Result};

/// Optional features the renderer uses when the adapter has them.
pub const OPTIONAL_FEATURES: wgpu::Features = wgpu::Features::SHADER_FLOAT32_ATOMIC
    .union(wgpu::Features::TIMESTAMP_QUERY)
    .union(wgpu::Features::SUBGROUP)
    .union(wgpu::Features::PIPELINE_CACHE)
    .union(wgpu::Features::SHADER_F64)
    .union(wgpu::Features::EXPERIMENTAL_RAY_QUERY);

pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub features: wgpu::Features,
    pub limits: wgpu::Limits,
    /// The environment's overrides of the kernel plan, read when the context opened.
    pub tuning: Tuning,
}

/// How to choose an adapter.
#[derive(Clone, Debug, Default)]
pub struct AdapterChoice {
    /// Case-insensitive substring of the adapter name (`--adapter` / `OMIS_ADAPTER`).
    pub name: Option<String>,
}

impl AdapterChoice {
    /// This choice, or the environment's (`Tuning::adapter`) when it names none.
    pub fn or_env(&self) -> Result<AdapterChoice> {
        Ok(self.or(&Tuning::from_env()?))
    }

    /// This choice, or `tuning`'s adapter when it names none.
    pub fn or(&self, tuning: &Tuning) -> AdapterChoice {
        AdapterChoice { name: self.name.clone().filter(|s| !s.is_empty()).or_else(|| tuning.adapter.clone()) }
    }
}

const NO_ADAPTER_HELP: &str = "no GPU adapter found (on headless Linux install a software Vulkan driver: `apt-get install mesa-vulkan-drivers libvulkan1`)";

impl GpuContext {
    pub fn new(choice: &AdapterChoice) -> Result<GpuContext> {
        let tuning = Tuning::from_env()?;
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor { backends: tuning.backends(), ..wgpu::InstanceDescriptor::new_without_display_handle() });
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let adapter = choose_adapter(adapters, &choice.or(&tuning))?;
        let info = adapter.get_info();
        let (device, queue) =
            pollster::block_on(adapter.request_device(&device_descriptor(&adapter))).map_err(|e| anyhow!("cannot open device on '{}': {e}", info.name))?;
        Self::with_tuning(adapter, device, queue, tuning)
    }

    /// A context on a device opened elsewhere (the viewer's, from eframe)
    /// with `device_descriptor`.
    pub fn from_parts(adapter: wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue) -> Result<GpuContext> {
        Self::with_tuning(adapter, device, queue, Tuning::from_env()?)
    }

    fn with_tuning(adapter: wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue, tuning: Tuning) -> Result<GpuContext> {
        let info = adapter.get_info();
        if !adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
            bail!("adapter '{}' has no compute shaders", info.name);
        }
        let features = device.features() & OPTIONAL_FEATURES;
        let limits = device.limits();
        Ok(GpuContext { adapter, device, queue, info, features, limits, tuning })
    }

    /// Wait until the device has finished all submitted work.
    pub fn wait(&self) -> Result<()> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| anyhow!("GPU wait failed: {e}"))
    }

    /// The adapter as the kernel plan reads it.
    pub fn plan_adapter(&self) -> plan::Adapter {
        plan::Adapter {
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
        let mut f = Vec::new();
        for (flag, name) in [
            (wgpu::Features::SHADER_FLOAT32_ATOMIC, "float32-atomics"),
            (wgpu::Features::TIMESTAMP_QUERY, "timestamps"),
            (wgpu::Features::SUBGROUP, "subgroups"),
            (wgpu::Features::PIPELINE_CACHE, "pipeline-cache"),
            (wgpu::Features::SHADER_F64, "f64"),
            (wgpu::Features::EXPERIMENTAL_RAY_QUERY, "ray-query"),
        ] {
            if self.features.contains(flag) {
                f.push(name);
            }
        }
        format!(
            "adapter: {} ({:?}, {:?}), driver: {}, optional features: {}",
            self.info.name,
            self.info.backend,
            self.info.device_type,
            self.driver(),
            if f.is_empty() { "none".into() } else { f.join(", ") }
        )
    }
}

/// The adapter `choice` names, else the best: discrete > integrated >
/// virtual > CPU, Vulkan/Metal/DX12 over GL.
pub fn choose_adapter(adapters: Vec<wgpu::Adapter>, choice: &AdapterChoice) -> Result<wgpu::Adapter> {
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
                (t, (i.backend == wgpu::Backend::Gl) as u32)
            };
            adapters.into_iter().min_by_key(rank).ok_or_else(|| anyhow!(NO_ADAPTER_HELP))
        }
    }
}

/// The device the renderer needs: the optional features the adapter has and
/// its own limits (the kernels want large storage bindings).
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    let features = adapter.features() & OPTIONAL_FEATURES;
    wgpu::DeviceDescriptor {
        label: Some("omis"),
        required_features: features,
        required_limits: adapter.limits(),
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

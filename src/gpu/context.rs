//! GPU context: adapter selection on any backend, device with the optional
//! features the kernels can use when present.

use anyhow::{anyhow, bail, Result};

/// Optional features the renderer uses when the adapter has them.
pub const OPTIONAL_FEATURES: wgpu::Features = wgpu::Features::SHADER_FLOAT32_ATOMIC
    .union(wgpu::Features::TIMESTAMP_QUERY)
    .union(wgpu::Features::SUBGROUP)
    .union(wgpu::Features::PIPELINE_CACHE)
    .union(wgpu::Features::SHADER_F64);

pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub features: wgpu::Features,
    pub limits: wgpu::Limits,
}

/// How to choose an adapter.
#[derive(Clone, Debug, Default)]
pub struct AdapterChoice {
    /// Case-insensitive substring of the adapter name (`--adapter` / `OMIS_ADAPTER`).
    pub name: Option<String>,
}

const NO_ADAPTER_HELP: &str = "no GPU adapter found (on headless Linux install a software Vulkan driver: `apt-get install mesa-vulkan-drivers libvulkan1`)";

impl GpuContext {
    pub fn new(choice: &AdapterChoice) -> Result<GpuContext> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all()),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let name = choice.name.clone().or_else(|| std::env::var("OMIS_ADAPTER").ok()).filter(|s| !s.is_empty());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let adapter = match &name {
            Some(want) => {
                let w = want.to_lowercase();
                let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
                adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&w))
                    .ok_or_else(|| anyhow!("no adapter matches '{want}' (available: {})", if names.is_empty() { "none".into() } else { names.join(", ") }))?
            }
            None => {
                // Prefer discrete > integrated > virtual > CPU, Vulkan/Metal/DX12 over GL.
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
                adapters.into_iter().min_by_key(rank).ok_or_else(|| anyhow!(NO_ADAPTER_HELP))?
            }
        };
        let info = adapter.get_info();
        let features = adapter.features() & OPTIONAL_FEATURES;
        let alimits = adapter.limits();
        if !adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
            bail!("adapter '{}' has no compute shaders", info.name);
        }
        // The kernels need large storage bindings: take what the adapter offers.
        let limits = alimits;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("omis"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| anyhow!("cannot open device on '{}': {e}", info.name))?;
        Ok(GpuContext { adapter, device, queue, info, features, limits })
    }

    /// One line: adapter, backend, optional features in use.
    pub fn describe(&self) -> String {
        let mut f = Vec::new();
        for (flag, name) in [
            (wgpu::Features::SHADER_FLOAT32_ATOMIC, "float32-atomics"),
            (wgpu::Features::TIMESTAMP_QUERY, "timestamps"),
            (wgpu::Features::SUBGROUP, "subgroups"),
            (wgpu::Features::PIPELINE_CACHE, "pipeline-cache"),
            (wgpu::Features::SHADER_F64, "f64"),
        ] {
            if self.features.contains(flag) {
                f.push(name);
            }
        }
        format!(
            "adapter: {} ({:?}, {:?}), optional features: {}",
            self.info.name,
            self.info.backend,
            self.info.device_type,
            if f.is_empty() { "none".into() } else { f.join(", ") }
        )
    }
}

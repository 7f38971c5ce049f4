//! Which limits and optional features a device is opened with: the
//! adapter's own (the fast paths), or WebGPU's defaults and none, the
//! contract a browser or a small driver guarantees (`--limits webgpu`,
//! `OMIS_LIMITS`): at most 8 storage buffers per stage, 128 MiB per
//! binding, no float atomics, f64, timestamps or ray queries.

use anyhow::{bail, Result};

/// The optional features the renderer uses when the adapter has them, with
/// the names `-v` and `omis info --adapters` print.
pub const OPTIONAL_FEATURE_NAMES: [(wgpu::Features, &str); 6] = [
    (wgpu::Features::SHADER_FLOAT32_ATOMIC, "float32-atomics"),
    (wgpu::Features::TIMESTAMP_QUERY, "timestamps"),
    (wgpu::Features::SUBGROUP, "subgroups"),
    (wgpu::Features::PIPELINE_CACHE, "pipeline-cache"),
    (wgpu::Features::SHADER_F64, "f64"),
    (wgpu::Features::EXPERIMENTAL_RAY_QUERY, "ray-query"),
];

/// Every feature of `OPTIONAL_FEATURE_NAMES`.
pub const OPTIONAL_FEATURES: wgpu::Features = {
    let mut f = wgpu::Features::empty();
    let mut k = 0;
    while k < OPTIONAL_FEATURE_NAMES.len() {
        f = f.union(OPTIONAL_FEATURE_NAMES[k].0);
        k += 1;
    }
    f
};

/// The names of the optional features in `f`, in the table's order ("none" when there are none).
pub fn feature_names(f: wgpu::Features) -> String {
    let names: Vec<&str> = OPTIONAL_FEATURE_NAMES.iter().filter(|(x, _)| f.contains(*x)).map(|(_, n)| *n).collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DeviceLimits {
    /// The adapter's limits and every optional feature it has that omis uses.
    #[default]
    Adapter,
    /// `wgpu::Limits::default()` (WebGPU's defaults) and no optional feature.
    WebGpu,
}

impl DeviceLimits {
    pub fn parse(s: &str) -> Result<DeviceLimits> {
        match s {
            "adapter" => Ok(DeviceLimits::Adapter),
            "webgpu" => Ok(DeviceLimits::WebGpu),
            _ => bail!("unknown limits '{s}' (adapter or webgpu)"),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            DeviceLimits::Adapter => "adapter",
            DeviceLimits::WebGpu => "webgpu",
        }
    }

    /// The limits to request of `adapter`.
    pub fn limits(self, adapter: &wgpu::Adapter) -> wgpu::Limits {
        match self {
            DeviceLimits::Adapter => adapter.limits(),
            DeviceLimits::WebGpu => wgpu::Limits::default(),
        }
    }

    /// The optional features to request of an adapter that has `available`.
    pub fn features(self, available: wgpu::Features) -> wgpu::Features {
        match self {
            DeviceLimits::Adapter => available & OPTIONAL_FEATURES,
            DeviceLimits::WebGpu => wgpu::Features::empty(),
        }
    }

    /// Why `adapter` cannot open a device with these limits (WebGPU's
    /// defaults above what it has), if it cannot.
    pub fn shortfall(self, adapter: &wgpu::Adapter) -> Option<String> {
        let want = self.limits(adapter);
        let mut short = Vec::new();
        want.check_limits_with_fail_fn(&adapter.limits(), false, |name, want, have| short.push(format!("{name} {want} (it has {have})")));
        (!short.is_empty()).then(|| format!("adapter '{}' lacks WebGPU's default limits: {}", adapter.get_info().name, short.join(", ")))
    }
}

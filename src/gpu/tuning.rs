//! Environment overrides of the kernel plan, read in one place
//! (`Tuning::from_env`; the table is in docs/ARCHITECTURE.md).

use super::workgroup::Workgroup;
use anyhow::Result;
use std::path::PathBuf;

/// Overrides of the plan's choices, from the environment (or set by tests
/// and measurements). `None`: the plan decides.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tuning {
    /// `OMIS_ADAPTER`: a substring of the adapter name (`--adapter` wins).
    pub adapter: Option<String>,
    /// `OMIS_WORKGROUP=XxY`: the sample pass's workgroup shape.
    pub workgroup: Option<Workgroup>,
    /// `OMIS_UNIFORM_SCENE=0|1`: scene arrays in uniform buffers off / on.
    pub uniform_scene: Option<bool>,
    /// `OMIS_PACKED_SCENE=0|1`: scene arrays packed into a few storage buffers off / on.
    pub packed_scene: Option<bool>,
    /// `OMIS_LIMITS=adapter|webgpu` (`--limits` wins): the device's limits and optional features.
    pub limits: Option<super::limits::DeviceLimits>,
    /// `OMIS_KERNEL_GEOMETRY=0|1`: geometry in the kernel never / always.
    pub kernel_geometry: Option<bool>,
    /// `OMIS_TRACING=ray-query|bvh|kernel` (or `--tracing`): how rays are traced.
    pub tracing: Option<super::tracing::Tracing>,
    /// Where wgpu's pipeline cache persists: `$XDG_CACHE_HOME/omis`, else
    /// `$HOME/.cache/omis`; `None` with `OMIS_NO_PIPELINE_CACHE` set.
    pub pipeline_cache: Option<PathBuf>,
    /// `OMIS_NO_SELF_TEST=1`: skip the device's self-test (`render::self_test`).
    pub no_self_test: bool,
    /// `WGPU_BACKEND` (wgpu's own variable, e.g. `vulkan`, `gl`): the
    /// backends searched for adapters; all by default.
    pub backends: Option<wgpu::Backends>,
}

/// The environment variables `Tuning::from_env` reads: (name, meaning).
pub const ENVIRONMENT: [(&str, &str); 12] = [
    ("OMIS_ADAPTER", "adapter whose name contains this (case-insensitive); `--adapter` wins"),
    ("OMIS_WORKGROUP", "sample-pass workgroup shape XxY (default: 8x8, on CPU adapters SIMD width x 8)"),
    ("OMIS_UNIFORM_SCENE", "0|1: scene arrays in uniform buffers off/on (default: on for CPU adapters when they fit 64 KiB)"),
    (
        "OMIS_PACKED_SCENE",
        "0|1: scene arrays packed into a few storage buffers off/on (default: on when the device binds too few storage buffers for one per array)",
    ),
    ("OMIS_LIMITS", "adapter|webgpu: open the device with the adapter's limits and optional features (default) or WebGPU's defaults and none"),
    ("OMIS_KERNEL_GEOMETRY", "0|1: triangles compiled into the kernel never/always (default: CPU adapters, <= 192 triangles)"),
    (
        "OMIS_TRACING",
        "ray-query|bvh|kernel: how rays are traced (default: kernel for tiny scenes on CPU adapters, ray queries on GPUs that have them, else the BVH)",
    ),
    ("OMIS_NO_PIPELINE_CACHE", "set: no persistent pipeline cache"),
    ("OMIS_NO_SELF_TEST", "1: skip the device's known-answer self-test (`--no-self-test`)"),
    ("XDG_CACHE_HOME", "the pipeline cache lives in $XDG_CACHE_HOME/omis"),
    ("HOME", "else in $HOME/.cache/omis"),
    ("WGPU_BACKEND", "backends searched for adapters (wgpu's variable: vulkan, metal, dx12, gl)"),
];

fn flag(name: &str) -> Option<bool> {
    match std::env::var(name).as_deref() {
        Ok("0") => Some(false),
        Ok("1") => Some(true),
        _ => None,
    }
}

impl Tuning {
    /// The backends to search: `backends`, else all.
    pub fn backends(&self) -> wgpu::Backends {
        self.backends.unwrap_or(wgpu::Backends::all())
    }

    /// The overrides in the environment; a malformed `OMIS_WORKGROUP` is an error.
    pub fn from_env() -> Result<Tuning> {
        let workgroup = match std::env::var("OMIS_WORKGROUP") {
            Ok(s) => Some(Workgroup::parse(&s)?),
            Err(_) => None,
        };
        let cache_home = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")));
        Ok(Tuning {
            adapter: std::env::var("OMIS_ADAPTER").ok().filter(|s| !s.is_empty()),
            workgroup,
            uniform_scene: flag("OMIS_UNIFORM_SCENE"),
            packed_scene: flag("OMIS_PACKED_SCENE"),
            kernel_geometry: flag("OMIS_KERNEL_GEOMETRY"),
            tracing: match std::env::var("OMIS_TRACING") {
                Ok(s) if !s.is_empty() => Some(super::tracing::Tracing::parse(&s).map_err(|e| anyhow::anyhow!("OMIS_TRACING: {e}"))?),
                _ => None,
            },
            limits: match std::env::var("OMIS_LIMITS") {
                Ok(s) if !s.is_empty() => Some(super::limits::DeviceLimits::parse(&s).map_err(|e| anyhow::anyhow!("OMIS_LIMITS: {e}"))?),
                _ => None,
            },
            pipeline_cache: if std::env::var_os("OMIS_NO_PIPELINE_CACHE").is_some() { None } else { cache_home.map(|h| h.join("omis")) },
            no_self_test: flag("OMIS_NO_SELF_TEST") == Some(true),
            backends: wgpu::Backends::from_env(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::ENVIRONMENT;

    /// Every variable read here is in `ENVIRONMENT` and in the table of
    /// docs/ARCHITECTURE.md, and no other file of src/ reads the environment.
    #[test]
    fn every_override_is_listed_and_read_here_only() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let file = std::fs::read_to_string(root.join("src/gpu/tuning.rs")).unwrap();
        let here = file.split("#[cfg(test)]").next().unwrap();
        let doc = std::fs::read_to_string(root.join("docs/ARCHITECTURE.md")).unwrap();
        for (name, _) in ENVIRONMENT {
            assert!(doc.contains(&format!("`{name}")), "{name} is missing from docs/ARCHITECTURE.md");
        }
        // Every variable named in the code is listed, and every listed one is
        // read (by the code after the table).
        let table_end = here.find("pub const ENVIRONMENT").map(|i| i + here[i..].find("];").unwrap()).unwrap();
        let code = &here[table_end..];
        for lit in code.split('"').skip(1).step_by(2) {
            if lit.starts_with("OMIS_") && lit.chars().all(|c| c.is_ascii_uppercase() || c == '_') {
                assert!(ENVIRONMENT.iter().any(|(n, _)| *n == lit), "{lit} is read but not listed");
            }
        }
        for (name, _) in ENVIRONMENT {
            let read = code.contains(&format!("\"{name}\"")) || (name == "WGPU_BACKEND" && code.contains("Backends::from_env"));
            assert!(read, "{name} is listed but not read");
        }
        let mut stack = vec![root.join("src")];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("gpu/tuning.rs") {
                    let s = std::fs::read_to_string(&p).unwrap();
                    assert!(!s.contains("env::var") && !s.contains("Backends::from_env"), "{} reads the environment", p.display());
                }
            }
        }
    }
}

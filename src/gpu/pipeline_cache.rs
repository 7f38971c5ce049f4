//! wgpu's pipeline cache, persisted per adapter under $XDG_CACHE_HOME/omis
//! (or ~/.cache/omis) where the backend supports it (PIPELINE_CACHE);
//! `OMIS_NO_PIPELINE_CACHE=1` turns it off (`plan::Tuning`).

use super::context::GpuContext;
use std::path::PathBuf;

fn path(gpu: &GpuContext) -> Option<PathBuf> {
    let key = wgpu::util::pipeline_cache_key(&gpu.info)?;
    Some(gpu.tuning.pipeline_cache.as_ref()?.join(key))
}

pub fn open(gpu: &GpuContext) -> Option<wgpu::PipelineCache> {
    if !gpu.features.contains(wgpu::Features::PIPELINE_CACHE) {
        return None;
    }
    let data = path(gpu).and_then(|p| std::fs::read(p).ok());
    // SAFETY: the data is what this adapter's cache produced before (the file
    // name is wgpu's per-adapter key); `fallback` makes wgpu discard data it
    // cannot validate instead of failing.
    Some(unsafe { gpu.device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor { label: Some("omis"), data: data.as_deref(), fallback: true }) })
}

/// Best effort: a cache that cannot be written only costs compile time later.
pub fn save(gpu: &GpuContext, cache: Option<&wgpu::PipelineCache>) {
    let (Some(cache), Some(p)) = (cache, path(gpu)) else { return };
    if let Some(data) = cache.get_data() {
        if let Some(dir) = p.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let tmp = p.with_extension("tmp");
        if std::fs::write(&tmp, data).is_ok() {
            let _ = std::fs::rename(tmp, p);
        }
    }
}

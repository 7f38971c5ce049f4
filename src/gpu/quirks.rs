//! Drivers known to render some kernels wrongly: omis refuses those renders
//! with a one-line error instead of writing a wrong image.
//!
//! SwiftShader (Subzero; Chromium 156's, Debian 12): every scene traced
//! through the BVH comes out wrong — rays miss geometry they hit on lavapipe
//! and GL (docs/performance.md, "Portability"); the geometry compiled into
//! the kernel (scenes of at most `baked::MAX_BAKED_TRIANGLES` triangles)
//! renders lavapipe's image.

use super::plan::{SceneMemory, Tracing};
use anyhow::{bail, Result};

/// Whether `adapter` runs a kernel with the scene's `memory` correctly
/// (`Err`: the one-line reason).
pub fn check(adapter: &wgpu::AdapterInfo, memory: &SceneMemory, triangles: usize) -> Result<()> {
    let swiftshader = adapter.name.to_lowercase().contains("swiftshader");
    if swiftshader && memory.tracing == Tracing::Bvh {
        bail!(
            "SwiftShader traces omis's BVH wrongly (docs/performance.md, \"Portability\"): this scene's {triangles} triangles are over the {} it renders from the kernel; use lavapipe or WGPU_BACKEND=gl",
            super::baked::MAX_BAKED_TRIANGLES
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swiftshader_refuses_the_bvh_only() {
        let info = |name: &str| wgpu::AdapterInfo { name: name.into(), ..wgpu::AdapterInfo::new(wgpu::DeviceType::Cpu, wgpu::Backend::Vulkan) };
        let bvh = SceneMemory { uniform: None, packed: true, tracing: Tracing::Bvh };
        let kernel = SceneMemory { tracing: Tracing::Kernel, ..bvh };
        let e = check(&info("SwiftShader Device (Subzero)"), &bvh, 30000).unwrap_err().to_string();
        assert!(e.contains("SwiftShader") && e.contains("30000") && !e.contains('\n'), "{e}");
        assert!(check(&info("SwiftShader Device (Subzero)"), &kernel, 32).is_ok());
        assert!(check(&info("llvmpipe (LLVM 15.0.6, 256 bits)"), &bvh, 30000).is_ok());
    }
}

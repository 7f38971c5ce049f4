//! Drivers known to render some kernels wrongly, and what omis does about
//! it: a setting that makes them right, else a one-line refusal instead of
//! a wrong image.
//!
//! SwiftShader (Subzero; Chromium 156's, Debian 12): with more than one
//! invocation per workgroup, scenes traced through the BVH come out wrong —
//! rays miss geometry they hit on lavapipe and GL; with one invocation per
//! workgroup every scene renders lavapipe's image (docs/performance.md,
//! "Portability"). The cause inside SwiftShader is not isolated: the same
//! images came out with the traversal stack local or private, its pushes
//! unmasked, every struct store replaced by selects, and tracing under
//! uniform control flow.

use super::tracing::Tracing;
use super::workgroup::Workgroup;
use anyhow::{bail, Result};

fn swiftshader(adapter: &str) -> bool {
    adapter.to_lowercase().contains("swiftshader")
}

/// The sample pass's workgroup a driver needs, if it needs one.
pub fn workgroup(adapter: &str) -> Option<Workgroup> {
    swiftshader(adapter).then_some(Workgroup { x: 1, y: 1 })
}

/// Whether `adapter` runs a kernel that traces with `tracing` in workgroups
/// of `workgroup` correctly (`Err`: the one-line reason, e.g. a workgroup
/// forced by `OMIS_WORKGROUP`).
pub fn check(adapter: &str, tracing: Tracing, workgroup: Workgroup) -> Result<()> {
    if swiftshader(adapter) && tracing == Tracing::Bvh && workgroup.x * workgroup.y > 1 {
        bail!("SwiftShader traces omis's BVH wrongly in workgroups of more than one invocation ({workgroup}): leave OMIS_WORKGROUP unset (docs/performance.md, \"Portability\")");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swiftshader_runs_lone_invocations_and_refuses_more_with_the_bvh() {
        let ss = "SwiftShader Device (Subzero)";
        let one = Workgroup { x: 1, y: 1 };
        let many = Workgroup { x: 4, y: 8 };
        assert_eq!(workgroup(ss), Some(one));
        assert_eq!(workgroup("llvmpipe (LLVM 15.0.6, 256 bits)"), None);
        let e = check(ss, Tracing::Bvh, many).unwrap_err().to_string();
        assert!(e.contains("SwiftShader") && e.contains("4x8") && !e.contains('\n'), "{e}");
        assert!(check(ss, Tracing::Bvh, one).is_ok() && check(ss, Tracing::Kernel, many).is_ok());
        assert!(check("llvmpipe (LLVM 15.0.6, 256 bits)", Tracing::Bvh, many).is_ok());
    }
}

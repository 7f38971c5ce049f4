//! The sample pass's workgroup shape, chosen per adapter class
//! (`override WG_X, WG_Y` in shaders/sample_pass.wgsl; one invocation per pixel).
//!
//! - CPU adapters (lavapipe, llvmpipe): a workgroup runs on one thread, its
//!   invocations `subgroup_max_size` (the SIMD width, 8 with 256-bit vectors)
//!   at a time along x, so rows are a multiple of the SIMD width; SIMD × 8
//!   measured least on lavapipe (docs/performance.md).
//! - GPUs (discrete, integrated, virtual, other): 8 × 8 = 64 invocations, two
//!   NVIDIA warps, one AMD GCN wave64 or two RDNA wave32, square tiles for
//!   coherent camera rays. Not measured here (no GPU was available).
//!
//! The choice is the kernel plan's (`plan::workgroup`); `OMIS_WORKGROUP=XxY`
//! overrides it (for measurements).

use anyhow::{bail, Result};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Workgroup {
    pub x: u32,
    pub y: u32,
}

impl fmt::Display for Workgroup {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}x{}", self.x, self.y)
    }
}

impl Workgroup {
    /// The sample pass's override constants for this shape.
    pub fn constants(&self) -> [(String, f64); 2] {
        [("WG_X".to_string(), self.x as f64), ("WG_Y".to_string(), self.y as f64)]
    }

    /// The default shape of an adapter class (`simd`: the adapter's largest
    /// subgroup size, 0 if unknown).
    pub fn for_class(class: wgpu::DeviceType, simd: u32) -> Workgroup {
        match class {
            wgpu::DeviceType::Cpu => {
                let x = if simd.is_power_of_two() { simd.clamp(4, 64) } else { 8 };
                Workgroup { x, y: 8 }
            }
            _ => Workgroup { x: 8, y: 8 },
        }
    }

    /// "XxY", e.g. "8x8".
    pub fn parse(s: &str) -> Result<Workgroup> {
        let bad = || anyhow::anyhow!("OMIS_WORKGROUP must be XxY with positive integers (e.g. 8x8), got '{s}'");
        let (x, y) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let (x, y): (u32, u32) = (x.trim().parse().map_err(|_| bad())?, y.trim().parse().map_err(|_| bad())?);
        if x == 0 || y == 0 {
            return Err(bad());
        }
        Ok(Workgroup { x, y })
    }

    /// Within the device's compute limits.
    pub fn check(&self, l: &wgpu::Limits) -> Result<()> {
        if self.x > l.max_compute_workgroup_size_x || self.y > l.max_compute_workgroup_size_y || self.x * self.y > l.max_compute_invocations_per_workgroup {
            bail!(
                "workgroup {self} is over the device's limits ({}x{}, {} invocations)",
                l.max_compute_workgroup_size_x,
                l.max_compute_workgroup_size_y,
                l.max_compute_invocations_per_workgroup
            );
        }
        Ok(())
    }

    /// Workgroups covering `width × rows` pixels.
    pub fn groups(&self, width: u32, rows: u32) -> (u32, u32) {
        (width.div_ceil(self.x), rows.div_ceil(self.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_per_adapter_class() {
        // CPU: rows of the SIMD width (lavapipe: 8 lanes).
        assert_eq!(Workgroup::for_class(wgpu::DeviceType::Cpu, 8), Workgroup { x: 8, y: 8 });
        assert_eq!(Workgroup::for_class(wgpu::DeviceType::Cpu, 16), Workgroup { x: 16, y: 8 });
        assert_eq!(Workgroup::for_class(wgpu::DeviceType::Cpu, 0), Workgroup { x: 8, y: 8 });
        for c in [wgpu::DeviceType::DiscreteGpu, wgpu::DeviceType::IntegratedGpu, wgpu::DeviceType::VirtualGpu, wgpu::DeviceType::Other] {
            assert_eq!(Workgroup::for_class(c, 32), Workgroup { x: 8, y: 8 });
        }
    }

    #[test]
    fn parse_and_limits() {
        assert_eq!(Workgroup::parse("16x4").unwrap(), Workgroup { x: 16, y: 4 });
        for bad in ["", "8", "0x8", "ax8", "8x-1"] {
            assert!(Workgroup::parse(bad).is_err(), "{bad}");
        }
        let l = wgpu::Limits::default();
        assert!(Workgroup { x: 8, y: 8 }.check(&l).is_ok());
        assert!(Workgroup { x: 64, y: 64 }.check(&l).is_err());
        assert_eq!(Workgroup { x: 8, y: 4 }.groups(17, 8), (3, 2));
    }
}

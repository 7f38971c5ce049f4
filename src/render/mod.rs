//! The renderer: a scene's GPU state (`Renderer`) and its render jobs
//! (`RenderJob`): iterations add camera samples into per-pixel GPU sums; the
//! solve pass turns optimal-MIS sums into α and F; only `image()` reads back.
//! An image whose per-pixel buffers do not fit the device renders in tiles
//! (`tiles`), each a small render of its pixels with the whole image's
//! camera and random numbers, so the result is the untiled image.

mod allocation;
mod job;
mod readback;
mod renderer;
mod tiles;

pub mod self_test;
pub use allocation::{allocation_summary, ray_costs};
pub use renderer::{DispatchCounts, RenderJob, Renderer, TileChoice};
pub use tiles::{largest_untiled, tiles, Tile};

#[cfg(test)]
mod tests {
    use crate::gpu::plan::{max_slices, owned_pixels, TARGET_INVOCATIONS};
    use wgpu::DeviceType;

    /// CPU adapters always own their pixels; GPUs only when the image alone
    /// fills a dispatch (else several invocations share a pixel: atomics).
    #[test]
    fn pixels_are_owned_when_one_slice_suffices() {
        assert!(owned_pixels(DeviceType::Cpu, 1) && owned_pixels(DeviceType::Cpu, 1 << 20));
        assert!(!owned_pixels(DeviceType::DiscreteGpu, 64 * 64));
        assert_eq!(max_slices(TARGET_INVOCATIONS / 2), 2);
        assert!(!owned_pixels(DeviceType::DiscreteGpu, TARGET_INVOCATIONS / 2));
        assert!(owned_pixels(DeviceType::DiscreteGpu, TARGET_INVOCATIONS / 2 + 1) && owned_pixels(DeviceType::IntegratedGpu, 1920 * 1080));
    }
}

//! GPU pass timing with timestamp queries: every compute pass of a submit gets
//! a begin/end pair; after the submit completes, the pass durations are summed.

use super::context::GpuContext;
use anyhow::{anyhow, Result};
use std::cell::Cell;

/// Begin/end timestamp pairs for the passes of one submit.
pub struct PassTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    staging: wgpu::Buffer,
    capacity: u32,
    used: Cell<u32>,
    period_ns: f64,
}

impl PassTimer {
    /// None when the adapter has no TIMESTAMP_QUERY.
    pub fn new(gpu: &GpuContext, max_passes: u32) -> Option<PassTimer> {
        if !gpu.features.contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let count = 2 * max_passes;
        let bytes = count as u64 * 8;
        let buf = |label, usage| gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: bytes, usage, mapped_at_creation: false });
        Some(PassTimer {
            queries: gpu.device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("pass timer"), ty: wgpu::QueryType::Timestamp, count }),
            resolve: buf("pass timer resolve", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
            staging: buf("pass timer staging", wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST),
            capacity: max_passes,
            used: Cell::new(0),
            period_ns: gpu.queue.get_timestamp_period() as f64,
        })
    }

    /// Whether another pass can be timed in this submit.
    pub fn has_room(&self) -> bool {
        self.used.get() < self.capacity
    }

    /// Timestamp writes for the next pass (None when full: that pass goes untimed,
    /// so callers check `has_room` before encoding).
    pub fn writes(&self) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let i = self.used.get();
        if i >= self.capacity {
            return None;
        }
        self.used.set(i + 1);
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        })
    }

    /// Encode the resolve and the copy to the readable buffer (end of the submit).
    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        let n = 2 * self.used.get();
        if n > 0 {
            enc.resolve_query_set(&self.queries, 0..n, &self.resolve, 0);
            enc.copy_buffer_to_buffer(&self.resolve, 0, &self.staging, 0, n as u64 * 8);
        }
    }

    /// After the submit: the summed pass durations in seconds; resets the timer.
    pub fn collect(&self, gpu: &GpuContext) -> Result<f64> {
        let n = self.used.replace(0) as usize;
        if n == 0 {
            return Ok(0.0);
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let bytes = n as u64 * 16;
        self.staging.map_async(wgpu::MapMode::Read, 0..bytes, move |r| {
            let _ = tx.send(r);
        });
        gpu.wait()?;
        rx.recv().map_err(|_| anyhow!("timestamp readback lost"))?.map_err(|e| anyhow!("timestamp readback failed: {e}"))?;
        let ticks: u64 = {
            let view = self.staging.get_mapped_range(0..bytes).map_err(|e| anyhow!("timestamp readback failed: {e:?}"))?;
            let t: &[u64] = bytemuck::cast_slice(&view);
            (0..n).map(|i| t[2 * i + 1].saturating_sub(t[2 * i])).sum()
        };
        self.staging.unmap();
        Ok(ticks as f64 * self.period_ns * 1e-9)
    }
}

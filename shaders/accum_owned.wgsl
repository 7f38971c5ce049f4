// Per-pixel sums when each dispatch runs one invocation per pixel (grid
// z = 1, `Variant::owned_pixels`): no other invocation of the dispatch adds
// to this pixel, and dispatches are ordered by the barriers WebGPU puts
// between them, so a plain read-modify-write is exact — no atomic. On
// software rasterisers an atomic add is a locked compare-exchange loop per lane.
@group(0) @binding(8) var<storage, read_write> sums: array<f32>;

fn sum_add(i: u32, v: f32) {
    if (v != 0.0) { sums[i] += v; }
}

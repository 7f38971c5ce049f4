// Per-pixel sums when each dispatch runs one invocation per pixel (grid
// z = 1, `Variant::owned_pixels`): no other invocation of the dispatch adds
// to this pixel, and dispatches are ordered by the barriers WebGPU puts
// between them, so a plain read-modify-write is exact — no atomic. On
// software rasterisers an atomic add is a locked compare-exchange loop per lane.
// `sums: array<f32>` is a generated binding (src/gpu/features.rs).

fn sum_add(i: u32, v: f32) {
    if (v != 0.0) { sums[i] += v; }
}

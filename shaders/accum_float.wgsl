// Per-pixel sums with native float atomics (SHADER_FLOAT32_ATOMIC).
@group(0) @binding(8) var<storage, read_write> sums: array<atomic<f32>>;

fn sum_add(i: u32, v: f32) {
    if (v != 0.0) { atomicAdd(&sums[i], v); }
}

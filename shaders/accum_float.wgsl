// Per-pixel sums with native float atomics (SHADER_FLOAT32_ATOMIC).
// `sums: array<atomic<f32>>` is a generated binding (src/gpu/features.rs).

fn sum_add(i: u32, v: f32) {
    if (v != 0.0) { atomicAdd(&sums[i], v); }
}

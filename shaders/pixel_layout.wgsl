// Per-pixel sums layout, shared by the sample and solve passes (twin of
// src/pixel_layout.rs): estimate RGB, M, then for the optimal estimators
// A (upper triangle, N(N+1)/2, row-major) and b (3N). Σ W and Σ f S are
// formed from them (Σ W_j = Σ_k n_k A_jk, Σ f S = Σ_j n_j b_j).

// SUM_COUNT, SUM_A and SOLVED_COND: the generated prelude.

// Offset of A_jk (j ≤ k) for N = n techniques.
fn sums_a_index(n: u32, j: u32, k: u32) -> u32 {
    return SUM_A + j * n - (j * (j + 1u)) / 2u + k;
}

// Offset of b_k (RGB).
fn sums_b_index(n: u32, k: u32) -> u32 {
    return SUM_A + (n * (n + 1u)) / 2u + 3u * k;
}

// --aov, after b: technique i's own image (RGB), then each technique's
// weight statistics (N + 3 floats: pixel_layout::weight_stats_index).
fn sums_technique_image_index(n: u32, i: u32) -> u32 {
    return sums_b_index(n, 0u) + 3u * n + 3u * i;
}
fn sums_weight_stats_index(n: u32, i: u32) -> u32 {
    return sums_b_index(n, 0u) + 6u * n + i * (n + 3u);
}

// solved, per pixel: [F.rgb, cond, α (3N) per system]; its stride is the
// parameters' `solved_stride` (PixelLayout::solved_stride).
// Offset of α_j (RGB) of system `sys` in a pixel's solved values.
fn solved_alpha_index(n: u32, sys: u32, j: u32) -> u32 {
    return SOLVED_COND + 1u + 3u * (j + sys * n);
}

// Paths: the block after a pixel's first system and AOV sums at `block`
// holds G_1, then [G, A, b] per further system of `floats` floats. The
// vertex groups G of system `sys` (0-based) of the pixel at `pixel`:
fn sums_groups_index(pixel: u32, block: u32, floats: u32, sys: u32) -> u32 {
    if (sys == 0u) { return pixel + block; }
    return pixel + block + 1u + (sys - 1u) * floats;
}

// The base of system `sys`: its A_jk at this + sums_a_index(n, j, k), its
// b_k at this + sums_b_index(n, k) (the first system is the pixel's own).
fn sums_system_base(pixel: u32, block: u32, floats: u32, sys: u32) -> u32 {
    if (sys == 0u) { return pixel; }
    return sums_groups_index(pixel, block, floats, sys) + 1u - SUM_A;
}

// Adaptive allocation (PixelLayout::allocated_sums, ::moments): optimal
// system `sys`'s [Σ f S (3), Σ W̃ (N), M_k (N)] in the block at `block`,
fn sums_allocated_index(block: u32, n: u32, sys: u32) -> u32 {
    return block + sys * (3u + 2u * n);
}
// and allocation system `sys`'s moments [vertices, then N + 2 floats per
// menu entry] in the block at `block`.
fn sums_moments_index(block: u32, n: u32, entries: u32, sys: u32) -> u32 {
    return block + sys * (1u + entries * (n + 2u));
}
// The pilot's camera moments [Σ G, Σ G², Σ Le (Le + 2 F̂), (Σ L̂_A L̂_B,
// camera samples) per technique] after the moments of `systems` allocation systems
// (PixelLayout::camera_moments).
fn sums_camera_index(block: u32, n: u32, entries: u32, systems: u32) -> u32 {
    return sums_moments_index(block, n, entries, systems);
}
// Menu entry e's first float within an allocation system's moments (as
// PixelLayout::add_system_moments reads them).
fn moments_entry_index(n: u32, e: u32) -> u32 {
    return 1u + e * (n + 2u);
}
// A's off-diagonal sums per menu entry (mis::optimal_gain::cross_floats):
// the pairs i < j of N ≤ MAX_CROSS_TECHNIQUES techniques, else none.
fn cross_floats(n: u32) -> u32 {
    return select(0u, n * (n - 1u) / 2u, n >= 2u && n <= MAX_CROSS_TECHNIQUES);
}
// The pair i < j's index among n techniques' (optimal_gain::cross_index).
fn cross_pair_index(n: u32, i: u32, j: u32) -> u32 {
    return i * (2u * n - i - 1u) / 2u + (j - i - 1u);
}
// Allocation system `sys`'s cross moments [cross_floats per menu entry],
// after the camera moments of a pixel with `systems` allocation systems
// (PixelLayout::cross_moments).
fn sums_cross_index(block: u32, n: u32, entries: u32, systems: u32, sys: u32) -> u32 {
    return sums_camera_index(block, n, entries, systems) + 3u + 2u * n + sys * entries * cross_floats(n);
}

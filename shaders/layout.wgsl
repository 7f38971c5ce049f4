// Per-pixel sums layout, shared by the sample and solve passes (twin of
// src/gpu/layout.rs): estimate RGB, M, then for the optimal estimators
// Σ f S (3), Σ W (N), A (upper triangle, N(N+1)/2, row-major), b (3N).

// SUM_COUNT, SUM_FS, SUM_W and SOLVED_COND: the generated prelude.

// Offset of A_jk (j ≤ k) for N = n techniques.
fn sums_a_index(n: u32, j: u32, k: u32) -> u32 {
    return SUM_W + n + j * n - (j * (j + 1u)) / 2u + k;
}

// Offset of b_k (RGB).
fn sums_b_index(n: u32, k: u32) -> u32 {
    return SUM_W + n + (n * (n + 1u)) / 2u + 3u * k;
}

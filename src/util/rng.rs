//! Counter-based random numbers keyed by (seed, pixel, sample index, dimension):
//! an image is a pure function of its settings whatever the dispatch shape.
//! `shaders/rng.wgsl` has the same `pcg` and `rand`.

/// PCG-RXS-M-XS 32-bit output permutation used as an integer hash.
#[inline]
pub fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// Uniform number in [0, 1) with 24 bits.
#[inline]
pub fn rand(seed: u32, pixel: u32, sample: u32, dim: u32) -> f32 {
    let h = pcg(pcg(pcg(pcg(seed) ^ pixel) ^ sample) ^ dim);
    (h >> 8) as f32 * (1.0 / 16777216.0)
}

/// Dimension layout of one camera sample: 2 for the pixel jitter, then per
/// path vertex `DIMS_PER_TECHNIQUE_SAMPLE` for every technique sample in
/// order (`technique_sample_dim`), then 3 for a continuation of its own (a
/// set without BSDF sampling) and 1 for Russian roulette
/// (`continuation_dim`). Vertex 1 starts at 2, so a direct-light render
/// draws what it drew before paths.
pub const DIM_PIXEL: u32 = 0;
pub const DIMS_PER_TECHNIQUE_SAMPLE: u32 = 4;

/// The first dimension of path vertex k (1-based) with `n_samples`
/// technique samples per vertex.
pub fn vertex_dim(k: u32, n_samples: u32) -> u32 {
    2 + (k - 1).wrapping_mul(DIMS_PER_TECHNIQUE_SAMPLE * (n_samples + 1))
}
/// The dimensions of technique sample `slot` at vertex k.
pub fn technique_sample_dim(k: u32, n_samples: u32, slot: u32) -> u32 {
    vertex_dim(k, n_samples) + DIMS_PER_TECHNIQUE_SAMPLE * slot
}
/// The continuation's 3 dimensions after a vertex's technique samples, then Russian roulette's.
pub fn continuation_dim(k: u32, n_samples: u32) -> u32 {
    vertex_dim(k, n_samples) + DIMS_PER_TECHNIQUE_SAMPLE * n_samples
}

/// The 2 dimensions of path vertex k's transmitting interface (is the
/// vertex the interface, then reflect or pass), apart from every vertex's
/// own (`vertex_dim` stays below 2³¹ for any vertex a path reaches), so
/// that scenes without transmission draw what they drew before.
pub fn interface_dim(k: u32) -> u32 {
    INTERFACE_DIMS | (k - 1).wrapping_mul(2)
}
/// The first of the interfaces' dimensions (`interface_dim`).
pub const INTERFACE_DIMS: u32 = 0x8000_0000;

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn uniform_mean_and_decorrelated_keys() {
        let n = 100_000;
        let mut s = 0.0f64;
        let mut s_xy = 0.0f64;
        for i in 0..n {
            let a = rand(1, i, 0, 0) as f64;
            let b = rand(1, i, 0, 1) as f64;
            assert!((0.0..1.0).contains(&a));
            s += a;
            s_xy += (a - 0.5) * (b - 0.5);
        }
        assert!((s / n as f64 - 0.5).abs() < 0.005);
        assert!((s_xy / n as f64).abs() < 0.002);
        assert_ne!(rand(1, 0, 0, 0), rand(2, 0, 0, 0));
    }
}

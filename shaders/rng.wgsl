// Counter-based random numbers keyed by (seed, pixel, sample index,
// dimension); twin of src/util/rng.rs (which also lays out the dimensions).

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn rand(seed: u32, pixel: u32, smp: u32, dim: u32) -> f32 {
    let h = pcg(pcg(pcg(pcg(seed) ^ pixel) ^ smp) ^ dim);
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

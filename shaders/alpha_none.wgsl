// No alpha cutouts in the scene: every hit counts (the variant's `alpha` is
// off; twin of shaders/alpha.wgsl).

const HAS_ALPHA: bool = false;

fn alpha_passes(tri: u32, bary: vec2f) -> bool { return true; }

// Shared declarations of the sample pass: parameters and scene records, as
// the Rust structs of src/gpu/scene_arrays.rs and src/gpu/sample_pass.rs
// lay them out (the bindings: src/gpu/features.rs); the random numbers are
// shaders/rng.wgsl.

const PI: f32 = 3.14159265358979;

// Scene/method specialisation (src/gpu/variant.rs): code a scene or method
// does not need folds away.
override HAS_GGX: bool = true;
override HAS_TEXTURES: bool = true;
override HAS_OPTIMAL: bool = true;
override HAS_AOV: bool = true;
// Paths longer than direct light (`--max-depth` ≠ 2): the vertex loop.
override HAS_PATHS: bool = true;
// Emitters overlap in one plane: light samples count where their emitter is
// the first surface toward them, coincident hits go to the lower triangle
// index (src/scene/emitter_overlap.rs, Bvh::intersect_ties).
override HAS_COINCIDENT: bool = true;
// Adaptive allocation (src/settings.rs `Allocation`): the optimal sums add
// [Σ f S, Σ W̃, M_k]; with the counts not fixed they are the pixel's counts
// word, read from its solved values once per invocation (`alloc_word`).
override HAS_ALLOCATION: bool = true;
// The pilot of an adaptive render: its records' moments per menu entry.
override HAS_PILOT: bool = true;
// Its menu's entries (mis::allocation::menu_len of N_TECHNIQUES; 0: any
// set, params.alloc.z read at run time: shaders/allocation.wgsl).
override MENU_LEN: u32 = 0u;
// Its entries' counts words with MENU_LEN > 0 (the menu is a function of
// N: mis::allocation::menu), so each entry's counts are constants.
override MENU_WORD_0: u32 = 0u;
override MENU_WORD_1: u32 = 0u;
override MENU_WORD_2: u32 = 0u;
override MENU_WORD_3: u32 = 0u;
override MENU_WORD_4: u32 = 0u;
override MENU_WORD_5: u32 = 0u;
override MENU_WORD_6: u32 = 0u;
override MENU_WORD_7: u32 = 0u;
override MENU_WORD_8: u32 = 0u;
override MENU_WORD_9: u32 = 0u;
override MENU_WORD_10: u32 = 0u;
override MENU_WORD_11: u32 = 0u;
override MENU_WORD_12: u32 = 0u;
override MENU_WORD_13: u32 = 0u;
override MENU_WORD_14: u32 = 0u;
// Estimator fixed at pipeline build (EST_*), or ANY: read the parameters.
override FIXED_ESTIMATOR: u32 = ANY;
fn estimator() -> u32 { return select(params.estimator, FIXED_ESTIMATOR, FIXED_ESTIMATOR != ANY); }
// The heuristic (WEIGHT_*) fixed at pipeline build, or ANY: read the parameters.
override FIXED_WEIGHTING: u32 = ANY;
fn weighting() -> u32 { return select(params.weighting, FIXED_WEIGHTING, FIXED_WEIGHTING != ANY); }
// `optimal_sums()` (the systems are accumulated) and `progressive()` (new
// samples are weighted with the last solve's α) are generated from the
// estimators' rows (src/estimator.rs, src/gpu/wgsl_prelude.rs).
// A path render (`--max-depth` ≠ 2, the only one whose last vertex is not
// 1): a kernel with the vertex loop (the general one) runs direct light as
// a kernel without it.
fn paths() -> bool { return HAS_PATHS && params.last_vertex != 1u; }
// Number of techniques when fixed at pipeline build (loops unroll), 0 = any.
override N_TECHNIQUES: u32 = 0u;
// MAX_TECHNIQUES, NONE, ANY, the light technique tags (LIGHT_TAGS + SEL_*,
// + SELECTIONS from SOLID_ANGLE_TAGS on), WEIGHT_*, EST_* and the technique
// families' dispatch (`technique_draw`, `technique_landing`,
// `technique_pdf`) come from the generated prelude (src/gpu/wgsl_prelude.rs,
// from src/mis/mod.rs).

struct Params {
    width: u32,
    height: u32,
    seed: u32,
    // Index of the first camera sample of this dispatch.
    sample_base: u32,
    // Camera samples per pixel in this dispatch.
    spp: u32,
    n_techniques: u32,
    weighting: u32,
    n_emitters: u32,
    cam_pos: vec3f,
    // Ray queries: rays leaving a hit start this × max(|p0| + |e1| + |e2|)
    // off its plane (util::geometry::RAY_OFFSET_REL).
    ray_offset: f32,
    cam_fwd: vec3f,
    // Σ n_i: technique samples per camera sample.
    n_samples: u32,
    // right · tan(yfov/2) · aspect
    cam_right: vec3f,
    estimator: u32,
    // up · tan(yfov/2)
    cam_up: vec3f,
    // Floats per pixel in the sums buffer.
    stride: u32,
    // Technique tags and sample counts n_i, 8 lanes each.
    tech: array<vec4u, 2>,
    count: array<vec4u, 2>,
    // Invocations per pixel (grid z); each draws `spp` camera samples.
    slices: u32,
    // 1: accumulate the AOV sums (technique images, weight statistics).
    aov: u32,
    // This dispatch covers rows [row0, row0 + rows) (the viewer renders in bands).
    row0: u32,
    rows: u32,
    // Light-selection grid (src/mis/selection.rs).
    grid_min: vec3f,
    grid_cells: u32,
    grid_inv_cell: vec3f,
    // The last shading vertex D − 1 (src/settings.rs `PathDepth`).
    last_vertex: u32,
    // xyz: the grid's cells per axis; w: 1 when the scene's emitters overlap
    // in a plane (the HAS_COINCIDENT rule applies).
    grid_dims: vec4u,
    // The buffers' pixels are the tile at (x0, y0) of a W × H image:
    // (x0, y0, W, H). Random numbers and camera rays use image coordinates,
    // so a tiled render draws what the whole image would (src/render/tiles.rs).
    tile: vec4u,
    // Paths: (Russian roulette from this vertex, optimal systems per pixel,
    // offset of the path block in a pixel's sums, floats per further system).
    path: vec4u,
    // Floats per pixel in the solved buffer (PixelLayout::solved_stride).
    solved_stride: u32,
    // Adaptive allocation (src/pixel_layout.rs): (offset of [Σ f S, Σ W̃,
    // M_k] in a pixel's sums, offset of the pilot's moments, menu entries E,
    // index of the counts word in a pixel's solved values).
    alloc: vec4u,
    // The pilot's menu: E counts words (3 bits per technique), 4 per vec4u.
    menu: array<vec4u, 4>,
}

// A BVH entry (src/gpu/compact_bvh.rs): a.x the first child (interior; the
// children are consecutive entries) or first triangle (leaf), a.yzw the box
// minimum o, b.x the per-axis scale exponents (bytes 0–2) and the leaf's
// triangle count (byte 3, 0 = interior), b.yzw and c.xyz the children's 8-bit
// planes (6 bytes each), c.w the number of children.
struct BvhNode {
    a: vec4u,
    b: vec4u,
    c: vec4u,
}

struct Material {
    base_color: vec4f,
    // metallic, roughness, specularFactor, doubleSided (0/1)
    mrsd: vec4f,
    emissive: vec4f,
    // baseColor, metallicRoughness, emissive, normal texture ids (NONE = absent)
    tex: vec4u,
}

// `params`, the sums, the last solve and the scene's arrays (storage, or
// uniform arrays on CPU adapters) are declared by the generated bindings
// (src/gpu/features.rs, composed by src/gpu/compose.rs).

fn n_tech() -> u32 { return select(params.n_techniques, N_TECHNIQUES, N_TECHNIQUES > 0u); }
// Technique tags fixed at pipeline build with N_TECHNIQUES (ANY: read the
// parameters): technique_tag(k) of a loop constant k is a constant.
override TECH_TAG_0: u32 = ANY;
override TECH_TAG_1: u32 = ANY;
override TECH_TAG_2: u32 = ANY;
override TECH_TAG_3: u32 = ANY;
override TECH_TAG_4: u32 = ANY;
override TECH_TAG_5: u32 = ANY;
override TECH_TAG_6: u32 = ANY;
override TECH_TAG_7: u32 = ANY;
// Some technique samples points by solid angle (else that code folds away).
override HAS_SPHERICAL: bool = true;
// Slot i of eight constants, by selects (a private array indexed by a
// variable would live in per-lane scratch memory on software rasterisers).
fn slot8(i: u32, c0: u32, c1: u32, c2: u32, c3: u32, c4: u32, c5: u32, c6: u32, c7: u32) -> u32 {
    let lo = select(select(c2, c3, i == 3u), select(c0, c1, i == 1u), i < 2u);
    let hi = select(select(c6, c7, i == 7u), select(c4, c5, i == 5u), i < 6u);
    return select(hi, lo, i < 4u);
}
fn technique_tag(i: u32) -> u32 {
    if (N_TECHNIQUES == 0u || TECH_TAG_0 == ANY) { return params.tech[i / 4u][i % 4u]; }
    return slot8(i, TECH_TAG_0, TECH_TAG_1, TECH_TAG_2, TECH_TAG_3, TECH_TAG_4, TECH_TAG_5, TECH_TAG_6, TECH_TAG_7);
}
// Samples per technique (n_k) fixed with the tags (0: read the parameters).
override TECH_COUNT_0: u32 = 0u;
override TECH_COUNT_1: u32 = 0u;
override TECH_COUNT_2: u32 = 0u;
override TECH_COUNT_3: u32 = 0u;
override TECH_COUNT_4: u32 = 0u;
override TECH_COUNT_5: u32 = 0u;
override TECH_COUNT_6: u32 = 0u;
override TECH_COUNT_7: u32 = 0u;
fn counts_fixed() -> bool { return N_TECHNIQUES > 0u && TECH_COUNT_0 != 0u; }
// The invocation's pixel's counts word with adaptive allocation (vertex
// 1's counts in its low 12 bits, a path's deeper vertices' above:
// pixel_layout::vertex_counts_word), and the current vertex's counts.
var<private> alloc_word: u32;
var<private> alloc_counts: u32;
fn vertex_counts(k: u32) -> u32 { return (alloc_word >> select(0u, 12u, k >= 2u)) & 0xfffu; }
// n_i of a counts word (3 bits per technique: pixel_layout::allocation_word).
fn word_count(word: u32, i: u32) -> u32 { return (word >> (3u * i)) & 7u; }
fn counts_allocated() -> bool { return HAS_ALLOCATION && !counts_fixed() && params.alloc.w != NONE; }
fn technique_count(i: u32) -> u32 {
    if (!counts_fixed()) {
        if (HAS_ALLOCATION) {
            if (counts_allocated()) { return word_count(alloc_counts, i); }
        }
        return params.count[i / 4u][i % 4u];
    }
    return slot8(i, TECH_COUNT_0, TECH_COUNT_1, TECH_COUNT_2, TECH_COUNT_3, TECH_COUNT_4, TECH_COUNT_5, TECH_COUNT_6, TECH_COUNT_7);
}
// Σ n_i: technique samples per camera sample.
fn samples_per_camera_sample() -> u32 {
    if (!counts_allocated()) { return params.n_samples; }
    var t = 0u;
    for (var k = 0u; k < n_tech(); k++) { t += technique_count(k); }
    return t;
}

// Triangle accessors.
fn tri_p0(t: u32) -> vec3f { return tris_at(3u * t).xyz; }
fn tri_e1(t: u32) -> vec3f { return tris_at(3u * t + 1u).xyz; }
fn tri_e2(t: u32) -> vec3f { return tris_at(3u * t + 2u).xyz; }
// A triangle's three records read at once: on software rasterisers each word
// read by a per-lane index is a gather (~20 instructions per 8 lanes) that
// the compiler does not merge with an earlier read of the same word, so a
// triangle used several times is read once (words never used are dropped).
struct Tri {
    p0: vec3f,
    e1: vec3f,
    e2: vec3f,
    material: u32,
    pmf_in_emitter: f32,
    emitter: u32,
}
fn tri_at(t: u32) -> Tri {
    let a = tris_at(3u * t);
    let b = tris_at(3u * t + 1u);
    let c = tris_at(3u * t + 2u);
    return Tri(a.xyz, b.xyz, c.xyz, bitcast<u32>(a.w), b.w, bitcast<u32>(c.w));
}
fn surface_uv(t: u32, b: vec2f) -> vec2f {
    let a = tri_uv_at(2u * t);
    let c = tri_uv_at(2u * t + 1u);
    return a.xy * (1.0 - b.x - b.y) + a.zw * b.x + c.xy * b.y;
}

//! The per-pixel layout of a render's buffers: `PixelLayout`, built once
//! per render (from its settings, or an accumulator file's header), is what
//! the renderer, its tiles and read-back, the accumulator files, the viewer,
//! the stress suite and the kernels' parameters take their strides and byte
//! counts from; the free functions below are its arithmetic, the WGSL's
//! fixed offsets (`SUM_*`) come from the generated prelude.
//!
//! sums, per pixel: [0..3) estimate sum RGB (heuristics: Le + weighted
//! contributions; optimal: Le; progressive: Le + Eq. 16 terms), [3] camera
//! samples M; optimal estimators add A as the packed upper triangle
//! (N(N+1)/2, row-major) and b (3N, RGB per technique). Σ W and Σ f S of
//! Eq. 16 are not stored: every record's weights have Σ_k n_k W_k =
//! S Σ_k n_k p_k = 1, so Σ W_j = Σ_k n_k A_jk and Σ f S = Σ_j n_j b_j
//! (`optimal_sums`; the solve pass forms them the same way).
//! Paths (`--max-depth` ≠ 2) with an optimal estimator append, after the
//! AOV sums, the first system's vertex groups G_1, then one block per
//! further system k = 2 … K: [G_k, A, b] in the first system's packing
//! (every system counts its groups: the last one, shared by the deeper
//! vertices, holds more than M; with K = 1 that is the first).
//! solved, per pixel: [F.rgb, cond, α (3N)], α repeated per system.
//! Adaptive allocation (`--allocation adaptive`) appends to the sums, for
//! the optimal estimators, per optimal system [Σ f S (3), Σ W̃ (N), M_k
//! (N)] (counts that change between camera samples: Σ W and Σ f S no
//! longer follow from A and b; `mis::allocated`; paths: M_k counts the
//! system's groups that drew k), then for every estimator the pilot's
//! moments per allocation system (vertex 1, and the deeper vertices of a
//! path): [shaded vertices, then N + 2 floats per menu entry ([refused,
//! second, first (N)]: `mis::allocation::EntryMoments`)], then the camera
//! moments [Σ G, Σ G², Σ Le (Le + 2 F̂), (Σ L̂_A L̂_B, camera samples) per
//! technique] (`mis::camera_share`), then per allocation system and menu
//! entry A's off-diagonal sums (`mis::optimal_gain`); and to the
//! solved values one word, the pixel's counts (3 bits per technique, as
//! an exact f32; the deeper vertices' from bit 12).

use crate::settings::{Estimator, PathDepth, Settings};

/// The layout of one render's per-pixel sums and solved values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelLayout {
    /// What the sums hold: RGB + M only (heuristics, one technique) or A and b too.
    pub estimator: Estimator,
    /// Techniques N.
    pub n: usize,
    /// The AOV sums (technique images, weight statistics) after b.
    pub aov: bool,
    /// Paths with an optimal estimator add one system per vertex up to K.
    pub path: PathDepth,
    /// Adaptive allocation's blocks (per optimal system and allocation system).
    pub allocation: bool,
}

impl PixelLayout {
    pub fn new(estimator: Estimator, n: usize, aov: bool, path: PathDepth, allocation: bool) -> PixelLayout {
        PixelLayout { estimator, n, aov, path, allocation }
    }

    /// Direct light without the AOV sums (as tests build by hand).
    pub fn direct(estimator: Estimator, n: usize) -> PixelLayout {
        PixelLayout::new(estimator, n, false, PathDepth::default(), false)
    }

    /// The layout of a render with `settings`.
    pub fn of(settings: &Settings) -> anyhow::Result<PixelLayout> {
        let allocation = settings.allocation.is_adaptive();
        Ok(PixelLayout::new(settings.estimator(), settings.technique_set()?.len(), settings.aov, settings.path, allocation))
    }

    /// Offset of [Σ f S (3), Σ W̃ (N), M_k (N)] of the first optimal system
    /// (adaptive allocation with A and b; system k's `allocated_floats`
    /// further on per system).
    pub fn allocated_sums(&self) -> Option<usize> {
        (self.allocation && self.has_ab()).then(|| sums_stride_path(self.estimator, self.n, self.aov, &self.path))
    }

    /// Floats of one optimal system's allocation block [Σ f S, Σ W̃, M_k].
    pub fn allocated_floats(&self) -> usize {
        3 + 2 * self.n
    }

    /// Offset of the pilot's moments (adaptive allocation): per allocation
    /// system (`PathDepth::allocation_systems`) `moment_system_floats`.
    pub fn moments(&self) -> Option<usize> {
        self.allocation.then(|| match self.allocated_sums() {
            Some(a) => a + self.systems() * self.allocated_floats(),
            None => sums_stride_path(self.estimator, self.n, self.aov, &self.path),
        })
    }

    /// Allocation systems of the pilot's moments.
    pub fn allocation_systems(&self) -> usize {
        self.path.allocation_systems() as usize
    }

    /// Floats of one allocation system's moments: [vertices, then per menu
    /// entry `moment_floats`].
    pub fn moment_system_floats(&self) -> usize {
        1 + self.menu_entries() * self.moment_floats()
    }

    /// Menu entries of the pilot's moments (`mis::allocation::menu`).
    pub fn menu_entries(&self) -> usize {
        crate::mis::allocation::menu_size(self.n)
    }

    /// Floats of one menu entry's moments: [refused, second, first (N)].
    pub fn moment_floats(&self) -> usize {
        self.n + 2
    }

    /// Offset of the pilot's camera moments (adaptive allocation; the last
    /// block): [Σ G, Σ G², Σ Le (Le + 2 F̂), then per technique Σ L̂_A L̂_B
    /// and its camera samples], G = Le + F̂ the camera sample's emission
    /// seen and vertex 1's balance estimate (`mis::camera_share`;
    /// shaders/allocation.wgsl).
    pub fn camera_moments(&self) -> Option<usize> {
        self.moments().map(|m| m + self.allocation_systems() * self.moment_system_floats())
    }

    /// Floats of the pilot's camera moments.
    pub fn camera_floats(&self) -> usize {
        3 + 2 * self.n
    }

    /// Offset of the pilot's cross moments (adaptive allocation; after the
    /// camera moments): per allocation system, per menu entry
    /// `mis::optimal_gain::cross_floats` sums Σ p_i p_j S / m (version 7;
    /// `EntryMoments::cross`).
    pub fn cross_moments(&self) -> Option<usize> {
        self.camera_moments().map(|c| c + self.camera_floats())
    }

    /// Floats of the pilot's cross moments, all systems'.
    pub fn cross_block_floats(&self) -> usize {
        self.allocation_systems() * self.menu_entries() * crate::mis::optimal_gain::cross_floats(self.n)
    }

    /// Add one pixel's camera moments (`pixel`, this layout) to `c`; nothing without allocation.
    pub fn add_camera_moments(&self, pixel: &[f32], c: &mut crate::mis::camera_share::CameraMoments) {
        let Some(o) = self.camera_moments() else { return };
        c.add_pixel(pixel[o] as f64, pixel[o + 1] as f64, pixel[o + 2] as f64, pixel[SUM_COUNT] as f64);
        for k in 0..self.n {
            c.add_pairs(k, pixel[o + 3 + 2 * k] as f64, pixel[o + 4 + 2 * k] as f64);
        }
    }

    /// Index of the pixel's counts word in its solved values (adaptive allocation).
    pub fn solved_counts(&self) -> Option<usize> {
        self.allocation.then(|| if self.has_ab() { solved_stride_systems(self.n, self.systems()) } else { 0 })
    }

    /// The sums hold A and b (optimal estimators with two or more techniques).
    pub fn has_ab(&self) -> bool {
        self.estimator.keeps_systems()
    }

    /// The AOV sums are there (`--aov` with A and b).
    pub fn has_aov(&self) -> bool {
        self.aov && self.has_ab()
    }

    /// Optimal systems per pixel (1 for direct light).
    pub fn systems(&self) -> usize {
        self.path.systems() as usize
    }

    /// Floats per pixel of the sums.
    pub fn sums_stride(&self) -> usize {
        match self.cross_moments() {
            Some(c) => c + self.cross_block_floats(),
            None => sums_stride_path(self.estimator, self.n, self.aov, &self.path),
        }
    }

    /// Offset of the path block (after the first system and the AOV sums).
    pub fn path_block(&self) -> usize {
        sums_stride_aov(self.estimator, self.n, self.aov)
    }

    /// Floats of each system after the first.
    pub fn system_floats(&self) -> usize {
        system_floats(self.n)
    }

    /// Floats per pixel of the solved values [F.rgb, cond, α per system].
    pub fn solved_stride(&self) -> usize {
        match self.solved_counts() {
            Some(c) => c + 1,
            None => solved_stride_systems(self.n, self.systems()),
        }
    }

    /// Bytes of the per-pixel buffers for `pixels`: (sums, solved). Without
    /// A and b or allocation there is no solved buffer: a 16-byte placeholder binding.
    pub fn bytes(&self, pixels: u64) -> (u64, u64) {
        let solved = if self.has_ab() || self.allocation { (pixels * self.solved_stride() as u64 * 4).max(16) } else { 16 };
        (pixels * self.sums_stride() as u64 * 4, solved)
    }
}

/// A count vector as the kernels' word (`technique_count` in
/// shaders/common.wgsl): 3 bits per technique, an exact f32 in the solved
/// values (at most `settings::MAX_ALLOCATED_COUNT` each).
pub fn allocation_word(counts: &[u32]) -> u32 {
    counts.iter().enumerate().map(|(k, &c)| c.min(7) << (3 * k)).sum()
}

/// Bits of a pixel's counts word the deeper vertices' counts start at
/// (paths): vertex 1's in the 12 below, so both fit an exact f32 (24 bits).
pub const DEEPER_COUNTS_SHIFT: u32 = 12;

/// The counts word of a pixel whose vertex 1 draws `first` and deeper
/// vertices `deeper` (direct light: `first` only).
pub fn vertex_counts_word(first: &[u32], deeper: &[u32]) -> u32 {
    allocation_word(first) | allocation_word(deeper) << DEEPER_COUNTS_SHIFT
}

impl PixelLayout {
    /// Set every pixel's counts word in `solved` (its values, this
    /// layout's stride) to `word(pixel)` (adaptive allocation; else nothing).
    pub fn put_counts(&self, solved: &mut [f32], word: impl Fn(usize) -> u32) {
        let (Some(c), ss) = (self.solved_counts(), self.solved_stride()) else { return };
        for (p, v) in solved.chunks_exact_mut(ss).enumerate() {
            v[c] = word(p) as f32;
        }
    }

    /// The sums of optimal system `sys` of one pixel (`pixel`, this layout)
    /// under counts that change (`mis::allocated`): A and b (paths: the
    /// system's), then Σ f S, Σ W̃ and M_k (the groups that drew k) from
    /// the allocation's block; None without it.
    pub fn allocated_sums_of(&self, pixel: &[f64], counts: &[f64], sys: usize) -> Option<crate::mis::allocated::AllocatedSums> {
        let a = self.allocated_sums()? + sys * self.allocated_floats();
        let n = self.n;
        let mut o = crate::mis::allocated::AllocatedSums::new(n);
        o.sums = self.fixed_sums_of(pixel, counts, sys);
        o.sums.extra_groups = 0.0;
        o.sums.sum_fs = glam::DVec3::new(pixel[a], pixel[a + 1], pixel[a + 2]);
        for j in 0..n {
            o.sums.sum_w[j] = pixel[a + 3 + j];
            o.drawn[j] = pixel[a + 3 + n + j];
        }
        Some(o)
    }

    /// The sums of optimal system `sys` of one pixel (`pixel`, this
    /// layout): allocated where the layout has the allocation's block,
    /// else as a fixed render keeps them.
    pub fn system_sums_of(&self, pixel: &[f64], counts: &[f64], sys: usize) -> crate::mis::allocated::SystemSums {
        use crate::mis::allocated::SystemSums;
        self.allocated_sums_of(pixel, counts, sys).map_or_else(|| SystemSums::Fixed(self.fixed_sums_of(pixel, counts, sys)), SystemSums::Allocated)
    }

    /// The sums of optimal system `sys` of one pixel as a fixed render
    /// keeps them (Σ W and Σ f S from A and b; paths: the system's block
    /// and its groups).
    pub fn fixed_sums_of(&self, pixel: &[f64], counts: &[f64], sys: usize) -> crate::mis::optimal::OptimalSums {
        if self.path.is_direct() {
            optimal_sums(pixel, counts)
        } else {
            system_sums(pixel, counts, self.aov, sys)
        }
    }

    /// Write optimal system `sys`'s allocation block of `out` (this layout)
    /// from the sums of a render whose every group drew every technique:
    /// Σ f S, Σ W as summed, M_k = the system's groups.
    pub fn put_fixed_allocated_sums(&self, out: &mut [f64], sums: &crate::mis::optimal::OptimalSums, sys: usize) {
        let Some(a) = self.allocated_sums() else { return };
        let a = a + sys * self.allocated_floats();
        let n = self.n;
        out[a..a + 3].copy_from_slice(&sums.sum_fs.to_array());
        for j in 0..n {
            out[a + 3 + j] = sums.sum_w[j];
            out[a + 3 + n + j] = sums.count + sums.extra_groups;
        }
    }

    /// Add the pilot's moments of allocation system `sys` in one pixel's
    /// sums (`pixel`, this layout) to `m` (its menu's entries): its shaded
    /// vertices and every entry's moments; nothing without allocation.
    pub fn add_system_moments(&self, pixel: &[f32], sys: usize, m: &mut crate::mis::allocation::SystemMoments) {
        let Some(base) = self.moments() else { return };
        let base = base + sys * self.moment_system_floats();
        m.vertices += pixel[base] as f64;
        for (k, em) in m.entries.iter_mut().enumerate().take(self.menu_entries()) {
            let o = base + 1 + k * self.moment_floats();
            em.refused += pixel[o] as f64;
            em.second += pixel[o + 1] as f64;
            for (i, f) in em.first.iter_mut().enumerate().take(self.n) {
                *f += pixel[o + 2 + i] as f64;
            }
        }
        let (Some(cross), cf) = (self.cross_moments(), crate::mis::optimal_gain::cross_floats(self.n)) else { return };
        let base = cross + sys * self.menu_entries() * cf;
        for (k, em) in m.entries.iter_mut().enumerate().take(self.menu_entries()) {
            for (j, c) in em.cross.iter_mut().enumerate().take(cf) {
                *c += pixel[base + k * cf + j] as f64;
            }
        }
    }
}

/// sums: camera samples M of the pixel (after the estimate's RGB).
pub const SUM_COUNT: usize = 3;
/// sums: offset of A (the packed upper triangle), after M.
pub const SUM_A: usize = 4;
/// solved: the condition estimate (after F's RGB).
pub const SOLVED_COND: usize = 3;

/// solved: offset of α_i (RGB).
pub fn solved_alpha_index(i: usize) -> usize {
    SOLVED_COND + 1 + 3 * i
}

/// Floats per pixel in the sums buffer (without AOV sums).
fn sums_stride(e: Estimator, n: usize) -> usize {
    if e.keeps_systems() {
        aov_base(n)
    } else {
        4
    }
}

/// Floats per pixel with `--aov`: after b, each technique's own image
/// (Σ f / (n_i p_i) over its samples, RGB) and its weight statistics
/// [samples with f_L > 0, Σ n_i p_i S, Σ p_i / f_L, Σ_k n_i p_i S p_k / f_L (N)].
fn sums_stride_aov(e: Estimator, n: usize, aov: bool) -> usize {
    if aov && e.keeps_systems() {
        aov_base(n) + 3 * n + n * (n + 3)
    } else {
        sums_stride(e, n)
    }
}

/// Offset of the AOV sums.
pub fn aov_base(n: usize) -> usize {
    SUM_A + n * (n + 1) / 2 + 3 * n
}

/// Offset of technique i's own image (RGB).
pub fn technique_image_index(n: usize, i: usize) -> usize {
    aov_base(n) + 3 * i
}

/// Offset of technique i's weight statistics (N + 3 floats).
pub fn weight_stats_index(n: usize, i: usize) -> usize {
    aov_base(n) + 3 * n + i * (n + 3)
}

/// Offset of A_jk (j ≤ k) within a pixel.
pub fn a_index(n: usize, j: usize, k: usize) -> usize {
    let (j, k) = if j <= k { (j, k) } else { (k, j) };
    SUM_A + j * n - j * (j + 1) / 2 + k
}

/// Offset of b_k (RGB) within a pixel.
pub fn b_index(n: usize, k: usize) -> usize {
    SUM_A + n * (n + 1) / 2 + 3 * k
}

/// The optimal-MIS sums of one pixel's values (`pixel` starts at the
/// pixel; `counts`: n_k), with Σ W_j = Σ_k n_k A_jk and Σ f S = Σ_j n_j b_j
/// formed in f64 (sums of non-negative terms: no cancellation).
pub fn optimal_sums(pixel: &[f64], counts: &[f64]) -> crate::mis::optimal::OptimalSums {
    optimal_sums_at(pixel, 0, counts)
}

/// `optimal_sums` of the system whose A and b are at `base` plus
/// `a_index`/`b_index` (M from the pixel's own slot).
fn optimal_sums_at(pixel: &[f64], base: usize, counts: &[f64]) -> crate::mis::optimal::OptimalSums {
    use glam::DVec3;
    let s = pixel;
    let n = counts.len();
    let mut o = crate::mis::optimal::OptimalSums::new(n);
    o.count = s[SUM_COUNT];
    for j in 0..n {
        let b = base + b_index(n, j);
        o.b[j] = DVec3::new(s[b], s[b + 1], s[b + 2]);
        for k in 0..n {
            o.a[j][k] = s[base + a_index(n, j, k)];
        }
    }
    for j in 0..n {
        o.sum_w[j] = (0..n).map(|k| counts[k] * o.a[j][k]).sum();
        o.sum_fs += counts[j] * o.b[j];
    }
    o
}

/// Floats per pixel in the solved buffer with `systems` optimal systems.
fn solved_stride_systems(n: usize, systems: usize) -> usize {
    solved_alpha_index(n * systems.max(1))
}

/// Floats of each optimal system after the first: [G, A, b].
fn system_floats(n: usize) -> usize {
    1 + n * (n + 1) / 2 + 3 * n
}

/// Whether a render's sums have the path systems' block (paths with an
/// optimal estimator).
fn has_systems(e: Estimator, path: &PathDepth) -> bool {
    e.keeps_systems() && !path.is_direct()
}

/// Floats per pixel in the sums buffer of a render with `path` (the
/// first system where it always was, the path block after the AOV sums).
fn sums_stride_path(e: Estimator, n: usize, aov: bool, path: &PathDepth) -> usize {
    if has_systems(e, path) {
        sums_stride_aov(e, n, aov) + 1 + (path.systems() as usize - 1) * system_floats(n)
    } else {
        sums_stride_aov(e, n, aov)
    }
}

/// Offset of system `sys` (0-based) such that its A_jk is at this plus
/// `a_index(n, j, k)` and its b_k at this plus `b_index(n, k)` (paths).
pub fn system_base(n: usize, aov: bool, sys: usize) -> usize {
    if sys == 0 {
        0
    } else {
        groups_index(n, aov, sys) + 1 - SUM_A
    }
}

/// Offset of system `sys`'s vertex groups G (paths).
pub fn groups_index(n: usize, aov: bool, sys: usize) -> usize {
    let path_block = sums_stride_aov(Estimator::Optimal, n, aov);
    if sys == 0 {
        path_block
    } else {
        path_block + 1 + (sys - 1) * system_floats(n)
    }
}

/// The optimal sums of system `sys` of one pixel of a path render
/// (`optimal_sums` of the system's block, with M from the pixel and
/// G − M as `extra_groups`).
pub fn system_sums(pixel: &[f64], counts: &[f64], aov: bool, sys: usize) -> crate::mis::optimal::OptimalSums {
    let n = counts.len();
    let mut o = optimal_sums_at(pixel, system_base(n, aov, sys), counts);
    o.extra_groups = pixel[groups_index(n, aov, sys)] - pixel[SUM_COUNT];
    o
}

#[cfg(test)]
mod tests {
    /// Σ W_j = Σ_k n_k A_jk and Σ f S = Σ_j n_j b_j, for every pixel, from
    /// records whose weights have Σ_k n_k W_k = 1.
    #[test]
    fn derived_sums_equal_the_record_sums() {
        use super::*;
        let counts = [1.0, 3.0];
        let n = counts.len();
        let stride = sums_stride(Estimator::Optimal, n);
        let mut sums = vec![0.0f64; 2 * stride];
        let (mut want_w, mut want_fs) = (vec![[0.0f64; 2]; 2], vec![[0.0f64; 3]; 2]);
        for (px, recs) in [[(0.3, 1.0), (0.9, 0.5)], [(0.1, 2.0), (1.0, 0.0)]].iter().enumerate() {
            let s = &mut sums[px * stride..(px + 1) * stride];
            for &(w0, f) in recs {
                // n_0 W_0 + n_1 W_1 = 1, f S = f.
                let w = [w0, (1.0 - w0) / 3.0];
                for j in 0..n {
                    for k in j..n {
                        s[a_index(n, j, k)] += w[j] * w[k];
                    }
                    for c in 0..3 {
                        s[b_index(n, j) + c] += f * (c + 1) as f64 * w[j];
                    }
                    want_w[px][j] += w[j];
                }
                for c in 0..3 {
                    want_fs[px][c] += f * (c + 1) as f64;
                }
            }
        }
        for px in 0..2 {
            let o = optimal_sums(&sums[px * stride..], &counts);
            for j in 0..n {
                assert!((o.sum_w[j] - want_w[px][j]).abs() < 1e-12, "pixel {px} W_{j}: {} vs {}", o.sum_w[j], want_w[px][j]);
            }
            for c in 0..3 {
                assert!((o.sum_fs[c] - want_fs[px][c]).abs() < 1e-12, "pixel {px} fS[{c}]: {} vs {}", o.sum_fs[c], want_fs[px][c]);
            }
        }
    }

    use super::*;
    #[test]
    fn packed_triangle_is_dense_and_disjoint() {
        for n in 1..=8 {
            let mut seen = vec![false; sums_stride(Estimator::Optimal, n)];
            for j in 0..n {
                for k in j..n {
                    let i = a_index(n, j, k);
                    assert!(!seen[i]);
                    seen[i] = true;
                }
                for c in 0..3 {
                    assert!(!seen[b_index(n, j) + c]);
                    seen[b_index(n, j) + c] = true;
                }
            }
            assert!(seen[SUM_A..].iter().all(|&s| s), "n = {n}");
        }
    }

    /// Layout arithmetic lives here and in its WGSL twin only: no other
    /// file spells out the sizes of A (N(N+1)/2), the solved values (3N per
    /// system after F and cond) or the AOV blocks, or calls a stride
    /// function (those are private here; `PixelLayout` is the way in); the
    /// kernels read both strides from their parameters (`Params::stride`,
    /// `solved_stride`), so the WGSL twin has index functions only.
    #[test]
    fn no_other_file_derives_the_layout() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let patterns = [
            "(n + 1) / 2",
            "(n + 1u)) / 2u",
            "n * (n + 3",
            "3u * n * systems",
            "SOLVED_COND + 1u + 3u",
            "b_index(0u) + 3u * n",
            "b_index(0u) + 6u * n",
            "sums_stride_path(",
            "solved_stride_systems(",
            "sums_stride_aov(",
            "solved_stride_of(",
        ];
        let mut files = Vec::new();
        for dir in ["src", "shaders", "python/src"] {
            let mut stack = vec![root.join(dir)];
            while let Some(d) = stack.pop() {
                for e in std::fs::read_dir(&d).unwrap() {
                    let p = e.unwrap().path();
                    if p.is_dir() {
                        stack.push(p);
                    } else if p.extension().is_some_and(|x| x == "rs" || x == "wgsl") {
                        files.push(p);
                    }
                }
            }
        }
        let own = [root.join("src/pixel_layout.rs"), root.join("shaders/pixel_layout.wgsl")];
        let mut found = Vec::new();
        for f in files.iter().filter(|f| !own.contains(f)) {
            let text = std::fs::read_to_string(f).unwrap();
            for (k, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                for p in patterns {
                    if code.contains(p) {
                        found.push(format!("{}:{}: {}", f.strip_prefix(root).unwrap().display(), k + 1, line.trim()));
                    }
                }
            }
        }
        let twin = std::fs::read_to_string(&own[1]).unwrap();
        assert!(!twin.lines().any(|l| l.starts_with("fn ") && l.contains("stride")), "shaders/pixel_layout.wgsl derives a stride");
        assert!(files.len() > 50, "{} files", files.len());
        assert!(found.is_empty(), "layout arithmetic outside src/pixel_layout.rs and shaders/pixel_layout.wgsl:\n{}", found.join("\n"));
    }
}

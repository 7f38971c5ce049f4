//! `light-bvh` selection: an emitter triangle chosen by a stochastic descent
//! of a BVH over the scene's emissive triangles (Conty Estevez & Kulla 2018,
//! as pbrt-v4's `BVHLightSampler`). Every node bounds its triangles' points
//! (a box), their power φ and their emission directions (a cone: axis,
//! cos θ_o around it, cos θ_e beyond it); its *importance* at a shading point
//! (x, n) bounds φ · cos θ' / d² · cos θ'_i from those bounds. From the root,
//! the descent picks a child ∝ its importance, so
//!   P(t | x, n) = Π over the path to t's leaf of I(chosen) / (I(left) + I(right)),
//! which `pmf` recomputes exactly for any triangle by walking to its leaf
//! (depth-first layout: the left child follows its parent, a node's right
//! child index splits the leaf indices of its two subtrees). A triangle of
//! zero importance at x is never chosen there and has P = 0.
//!
//! The tree is built by `build` (binned split by pbrt's surface-area-orientation
//! cost), flattened into the words the GPU reads (`nodes`, 12 u32 per node),
//! and the sampling below reads those same words in f64: this is the CPU twin
//! of shaders/light_bvh.wgsl.

mod build;

use glam::DVec3;

/// u32 words per node: (min, φ), (max, child | first triangle), (axis
/// (octahedral, 2 × 16 bits), second triangle, P(first | leaf), cos θ_o |
/// cos θ_e | two-sided | leaf).
pub const NODE_WORDS: usize = 12;
/// Triangles per leaf at most (chosen inside it ∝ power).
pub const LEAF_SIZE: usize = 2;
/// `leaf_of` of a triangle that is not in the tree (`gpu::scene_arrays::NONE`).
pub const NO_LEAF: u32 = u32::MAX;
const ONE_MINUS_EPSILON: f64 = 1.0 - f32::EPSILON as f64 / 2.0;

fn dequantise_cos(q: u32) -> f64 {
    q as f64 / 32767.0 * 2.0 - 1.0
}

/// One node as the sampling reads it (decoded from its words).
#[derive(Clone, Copy, Debug)]
pub struct Node {
    pub min: DVec3,
    pub max: DVec3,
    pub phi: f64,
    /// Interior: the right child's index; leaf: its first scene triangle.
    pub child: u32,
    /// Leaf: its second triangle (`NO_LEAF`: none) and P(first | leaf).
    pub second: u32,
    pub split: f64,
    pub axis: DVec3,
    pub cos_o: f64,
    pub cos_e: f64,
    pub two_sided: bool,
    pub leaf: bool,
}

/// The light BVH of a scene's emitter triangles, flattened.
#[derive(Clone, Debug, Default)]
pub struct LightBvh {
    /// Depth-first nodes, `NODE_WORDS` words each (the GPU's `light_tree`).
    pub nodes: Vec<[u32; NODE_WORDS]>,
    /// Per scene triangle: its leaf node, `NO_LEAF` when it is no emitter (the GPU's leaf table).
    pub leaf_of: Vec<u32>,
    /// Seconds `build` took.
    pub build_seconds: f64,
}

impl LightBvh {
    /// Node `i`, decoded.
    pub fn node(&self, i: usize) -> Node {
        let w = &self.nodes[i];
        let f = |k: usize| f32::from_bits(w[k]) as f64;
        let bits = w[11];
        Node {
            min: DVec3::new(f(0), f(1), f(2)),
            phi: f(3),
            max: DVec3::new(f(4), f(5), f(6)),
            child: w[7],
            second: w[9],
            split: f(10),
            axis: oct_decode(w[8]),
            cos_o: dequantise_cos(bits & 0x7fff),
            cos_e: dequantise_cos((bits >> 15) & 0x7fff),
            two_sided: bits & (1 << 30) != 0,
            leaf: bits & (1 << 31) != 0,
        }
    }

    /// A triangle from uniform `u` at shading point `x` with normal `n` (zero:
    /// no normal), with its probability; None when no triangle has importance.
    pub fn sample(&self, x: DVec3, n: DVec3, u: f32) -> Option<(usize, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        self.sample_below(0, x, n, u)
    }

    /// As `sample`, descending from node `start` (its triangles only): the
    /// probability is conditional on `start`. A leaf `start` needs importance.
    pub fn sample_below(&self, start: usize, x: DVec3, n: DVec3, u: f32) -> Option<(usize, f64)> {
        let mut u = u as f64;
        let (mut i, mut pmf) = (start, 1.0);
        loop {
            let nd = self.node(i);
            if nd.leaf {
                if !(i != start || importance(&nd, x, n) > 0.0) {
                    return None;
                }
                if nd.second == NO_LEAF || u < nd.split {
                    return Some((nd.child as usize, pmf * if nd.second == NO_LEAF { 1.0 } else { nd.split }));
                }
                return Some((nd.second as usize, pmf * (1.0 - nd.split)));
            }
            let (il, ir) = (importance(&self.node(i + 1), x, n), importance(&self.node(nd.child as usize), x, n));
            if il + ir <= 0.0 {
                return None;
            }
            let pl = il / (il + ir);
            if u < pl {
                u = (u / pl).min(ONE_MINUS_EPSILON);
                pmf *= pl;
                i += 1;
            } else {
                u = ((u - pl) / (1.0 - pl)).min(ONE_MINUS_EPSILON);
                pmf *= 1.0 - pl;
                i = nd.child as usize;
            }
        }
    }

    /// P(t | x, n): the probability `sample` picks scene triangle `tri`.
    pub fn pmf(&self, x: DVec3, n: DVec3, tri: usize) -> f64 {
        match self.leaf(tri) {
            Some(leaf) => self.pmf_below(0, leaf, x, n, tri),
            None => 0.0,
        }
    }

    /// The leaf node of scene triangle `tri` (None: no emitter).
    pub fn leaf(&self, tri: usize) -> Option<u32> {
        self.leaf_of.get(tri).copied().filter(|&l| l != NO_LEAF)
    }

    /// P(t | start, x, n): the probability `sample_below(start)` picks
    /// triangle `tri` of leaf `leaf` (a leaf under `start`).
    pub fn pmf_below(&self, start: usize, leaf: u32, x: DVec3, n: DVec3, tri: usize) -> f64 {
        let (mut i, mut pmf) = (start, 1.0);
        loop {
            let nd = self.node(i);
            if nd.leaf {
                if !(i != start || importance(&nd, x, n) > 0.0) {
                    return 0.0;
                }
                return if nd.second == NO_LEAF {
                    pmf
                } else if tri as u32 == nd.child {
                    pmf * nd.split
                } else {
                    pmf * (1.0 - nd.split)
                };
            }
            let (il, ir) = (importance(&self.node(i + 1), x, n), importance(&self.node(nd.child as usize), x, n));
            let right = leaf >= nd.child;
            let chosen = if right { ir } else { il };
            if chosen <= 0.0 {
                return 0.0;
            }
            pmf *= chosen / (il + ir);
            i = if right { nd.child as usize } else { i + 1 };
        }
    }

    /// Depth of the tree (a leaf alone: 0).
    pub fn depth(&self) -> usize {
        fn d(b: &LightBvh, i: usize) -> usize {
            let nd = b.node(i);
            if nd.leaf {
                0
            } else {
                1 + d(b, i + 1).max(d(b, nd.child as usize))
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            d(self, 0)
        }
    }
}

/// The unit vector of `oct_encode` (twin: `oct_decode` in shaders/light_bvh.wgsl).
fn oct_decode(w: u32) -> DVec3 {
    let sign = |c: f64| if c >= 0.0 { 1.0 } else { -1.0 };
    let (mut x, mut y) = ((w & 0xffff) as f64 / 65535.0 * 2.0 - 1.0, (w >> 16) as f64 / 65535.0 * 2.0 - 1.0);
    let z = 1.0 - x.abs() - y.abs();
    if z < 0.0 {
        (x, y) = ((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y));
    }
    DVec3::new(x, y, z).normalize()
}

/// cos(θ_a − θ_b), 1 when θ_a < θ_b.
fn cos_sub_clamped(sin_a: f64, cos_a: f64, sin_b: f64, cos_b: f64) -> f64 {
    if cos_a > cos_b {
        1.0
    } else {
        cos_a * cos_b + sin_a * sin_b
    }
}
/// sin(θ_a − θ_b), 0 when θ_a < θ_b.
fn sin_sub_clamped(sin_a: f64, cos_a: f64, sin_b: f64, cos_b: f64) -> f64 {
    if cos_a > cos_b {
        0.0
    } else {
        sin_a * cos_b - cos_a * sin_b
    }
}

/// A node's importance at x with normal n (zero: none): φ cos θ' / d² ×
/// cos θ'_i, where θ' is the smallest angle between an emission direction of
/// the cone and the direction to x allowed by the box, 0 past θ_e; d² is
/// clamped below by the box's half diagonal squared; θ'_i is the smallest
/// angle between n and a direction into the box (0 past 90°: one-sided
/// shading).
pub fn importance(nd: &Node, x: DVec3, n: DVec3) -> f64 {
    let pc = 0.5 * (nd.min + nd.max);
    let r2 = 0.25 * (nd.max - nd.min).length_squared();
    let dc = x - pc;
    let dc2 = dc.length_squared();
    let d2 = dc2.max(r2);
    let wi = if dc2 > 0.0 { dc / dc2.sqrt() } else { nd.axis };
    let mut cos_w = nd.axis.dot(wi);
    if nd.two_sided {
        cos_w = cos_w.abs();
    }
    let sin_w = (1.0 - cos_w * cos_w).max(0.0).sqrt();
    // The cone of directions from x into the box's bounding sphere.
    let cos_b = if dc2 < r2 { -1.0 } else { (1.0 - r2 / dc2).max(0.0).sqrt() };
    let sin_b = (1.0 - cos_b * cos_b).max(0.0).sqrt();
    let sin_o = (1.0 - nd.cos_o * nd.cos_o).max(0.0).sqrt();
    let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, nd.cos_o);
    let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, nd.cos_o);
    let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
    if cos_p <= nd.cos_e {
        return 0.0;
    }
    let mut imp = nd.phi * cos_p / d2;
    if n != DVec3::ZERO {
        let cos_i = -wi.dot(n);
        let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
        imp *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b).max(0.0);
    }
    imp.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use crate::util::rng::rand;
    use glam::Vec3;

    /// The tree holds every emitter triangle once; at any point the pmf over
    /// the triangles sums to 1 without a normal (at most 1 with one: the
    /// rest is the failure probability) and matches the frequency of the
    /// samples; a sample's pmf is `pmf`'s.
    #[test]
    fn pmf_sums_to_one_and_matches_sample_frequencies() {
        let scene = Scene::many_lights();
        let bvh = LightBvh::build(&scene);
        let tris: Vec<usize> = (0..scene.triangles.len()).filter(|&t| bvh.leaf_of[t] != NO_LEAF).collect();
        assert_eq!(tris.len(), scene.emitters.triangle_count());
        assert!(bvh.nodes.len() < 2 * tris.len() && bvh.nodes.len() >= tris.len() - 1, "{} nodes for {} triangles", bvh.nodes.len(), tris.len());
        let b = scene.bounds();
        for (k, n) in [DVec3::ZERO, DVec3::Y, DVec3::new(0.3, -0.5, 0.8).normalize()].into_iter().enumerate() {
            let x = (b.min + b.extent() * Vec3::new(0.3 + 0.2 * k as f32, 0.4, 0.5)).as_dvec3();
            let p: Vec<f64> = tris.iter().map(|&t| bvh.pmf(x, n, t)).collect();
            let sum: f64 = p.iter().sum();
            // Without a normal nothing is cut away; with one, a descent may
            // reach two children of no importance (the sample fails there).
            if n == DVec3::ZERO {
                assert!((sum - 1.0).abs() < 1e-9, "Σ pmf = {sum} at {x}");
            }
            assert!(sum > 0.0 && sum < 1.0 + 1e-9, "Σ pmf = {sum} at {x} n {n}");
            let m = 200_000;
            let mut count = vec![0u32; scene.triangles.len()];
            let mut failed = 0;
            for i in 0..m {
                let Some((t, q)) = bvh.sample(x, n, rand(0x1b, i, k as u32, 0)) else {
                    failed += 1;
                    continue;
                };
                assert!((q - bvh.pmf(x, n, t)).abs() <= 1e-9 * q, "sample pmf {q} vs {}", bvh.pmf(x, n, t));
                count[t] += 1;
            }
            let f = failed as f64 / m as f64;
            assert!((f - (1.0 - sum)).abs() <= 5.0 * (sum * (1.0 - sum).max(0.0) / m as f64).sqrt() + 1e-5, "failed {f} vs 1 − Σ pmf {}", 1.0 - sum);
            for (j, &t) in tris.iter().enumerate() {
                let f = count[t] as f64 / m as f64;
                let sigma = (p[j] * (1.0 - p[j]) / m as f64).sqrt();
                assert!((f - p[j]).abs() <= 5.0 * sigma + 1e-5, "triangle {t}: frequency {f} vs pmf {}", p[j]);
            }
        }
    }

    /// Triangles behind the shading normal get no probability; a one-sided
    /// light facing away from x has none either.
    #[test]
    fn importance_is_zero_behind_the_normal_and_the_emission() {
        let nd = Node {
            min: DVec3::new(-0.5, 1.0, -0.5),
            max: DVec3::new(0.5, 1.0, 0.5),
            phi: 1.0,
            child: 0,
            second: NO_LEAF,
            split: 1.0,
            axis: -DVec3::Y,
            cos_o: 1.0,
            cos_e: 0.0,
            two_sided: false,
            leaf: true,
        };
        assert!(importance(&nd, DVec3::ZERO, DVec3::Y) > 0.0);
        assert_eq!(importance(&nd, DVec3::ZERO, -DVec3::Y), 0.0);
        assert_eq!(importance(&nd, DVec3::new(0.0, 2.0, 0.0), DVec3::ZERO), 0.0);
        assert!(importance(&Node { two_sided: true, ..nd }, DVec3::new(0.0, 2.0, 0.0), DVec3::ZERO) > 0.0);
    }
}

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
//! The tree is built here (binned split by pbrt's surface-area-orientation
//! cost), flattened into the words the GPU reads (`nodes`, 12 u32 per node),
//! and the sampling below reads those same words in f64: this is the CPU twin
//! of shaders/light_bvh.wgsl.

use crate::scene::Scene;
use crate::util::geometry::Aabb;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// u32 words per node: (min, φ), (max, child | first triangle), (axis
/// (octahedral, 2 × 16 bits), second triangle, P(first | leaf), cos θ_o |
/// cos θ_e | two-sided | leaf).
pub const NODE_WORDS: usize = 12;
/// Triangles per leaf at most (chosen inside it ∝ power).
pub const LEAF_SIZE: usize = 2;
/// Radians the stored cone is widened by, beyond the octahedral axis's error.
const AXIS_SLACK: f64 = 1e-3;
/// `leaf_of` of a triangle that is not in the tree (`gpu::scene_arrays::NONE`).
pub const NO_LEAF: u32 = u32::MAX;
/// Split buckets per axis.
const BUCKETS: usize = 12;
/// Below this depth splits are by the cost; deeper ones at the median (a
/// bounded depth whatever the triangles).
const COST_DEPTH: u32 = 40;
const ONE_MINUS_EPSILON: f64 = 1.0 - f32::EPSILON as f64 / 2.0;

/// The bounds of a set of emitter triangles.
#[derive(Clone, Copy, Debug)]
struct LightBounds {
    bounds: Aabb,
    phi: f64,
    axis: DVec3,
    cos_o: f64,
    cos_e: f64,
    two_sided: bool,
}

impl LightBounds {
    const NONE: LightBounds = LightBounds { bounds: Aabb::EMPTY, phi: 0.0, axis: DVec3::Z, cos_o: 1.0, cos_e: 1.0, two_sided: false };

    fn union(&self, b: &LightBounds) -> LightBounds {
        if self.phi == 0.0 {
            return *b;
        }
        if b.phi == 0.0 {
            return *self;
        }
        let (axis, cos_o) = cone_union(self.axis, self.cos_o, b.axis, b.cos_o);
        LightBounds {
            bounds: self.bounds.union(&b.bounds),
            phi: self.phi + b.phi,
            axis,
            cos_o,
            cos_e: self.cos_e.min(b.cos_e),
            two_sided: self.two_sided || b.two_sided,
        }
    }

    /// pbrt-v4's split cost: φ × the cone's solid-angle measure × the box's
    /// area, times the parent's aspect along the split axis.
    fn cost(&self, parent: &Aabb, dim: usize) -> f64 {
        if self.phi == 0.0 {
            return 0.0;
        }
        let theta_o = self.cos_o.clamp(-1.0, 1.0).acos();
        let theta_e = self.cos_e.clamp(-1.0, 1.0).acos();
        let theta_w = (theta_o + theta_e).min(PI);
        let sin_o = (1.0 - self.cos_o * self.cos_o).max(0.0).sqrt();
        let m_omega = 2.0 * PI * (1.0 - self.cos_o) + PI / 2.0 * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o + self.cos_o);
        let e = parent.extent().as_dvec3();
        let kr = if e[dim] > 0.0 { e.max_element() / e[dim] } else { 1.0 };
        let b = self.bounds.extent().as_dvec3();
        self.phi * m_omega * kr * 2.0 * (b.x * b.y + b.y * b.z + b.z * b.x)
    }
}

/// The smallest cone of pbrt-v4's `DirectionCone::Union` around two cones.
fn cone_union(a: DVec3, cos_a: f64, b: DVec3, cos_b: f64) -> (DVec3, f64) {
    if a == b {
        // One axis (emitters facing one way, the common case): no trigonometry.
        return (a, cos_a.min(cos_b));
    }
    let theta_a = cos_a.clamp(-1.0, 1.0).acos();
    let theta_b = cos_b.clamp(-1.0, 1.0).acos();
    let theta_d = a.angle_between(b);
    if (theta_d + theta_b).min(PI) <= theta_a {
        return (a, cos_a);
    }
    if (theta_d + theta_a).min(PI) <= theta_b {
        return (b, cos_b);
    }
    let theta_o = (theta_a + theta_d + theta_b) / 2.0;
    if theta_o >= PI {
        return (a, -1.0);
    }
    let theta_r = theta_o - theta_a;
    let k = a.cross(b);
    if k.length_squared() == 0.0 {
        return (a, -1.0);
    }
    let k = k.normalize();
    // Rotate a by θ_r about k (k ⟂ a).
    let w = (a * theta_r.cos() + k.cross(a) * theta_r.sin()).normalize();
    (w, theta_o.cos())
}

/// cos θ quantised down to 15 bits (a wider cone: conservative).
fn quantise_cos(c: f64) -> u32 {
    (((c.clamp(-1.0, 1.0) + 1.0) / 2.0 * 32767.0).floor() as u32).min(32767)
}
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

/// A leaf under construction.
#[derive(Clone, Copy)]
struct Item {
    tri: u32,
    centroid: Vec3,
    b: LightBounds,
}

impl LightBvh {
    /// The tree over every emitter triangle of `scene` (power φ: its share of
    /// its emitter's power, `Emitters::build`).
    pub fn build(scene: &Scene) -> LightBvh {
        let t0 = std::time::Instant::now();
        let mut items = Vec::with_capacity(scene.emitters.triangle_count());
        for em in &scene.emitters.list {
            for (k, &t) in em.triangles.iter().enumerate() {
                let tri = &scene.triangles[t as usize];
                let phi = em.power * em.table.pmf[k] as f64;
                let c = tri.cross().as_dvec3();
                if !(phi > 0.0) || c.length_squared() == 0.0 {
                    continue;
                }
                let mut bounds = Aabb::EMPTY;
                for p in tri.p {
                    bounds.grow(p);
                }
                let two_sided = scene.materials[tri.material as usize].double_sided;
                let b = LightBounds { bounds, phi, axis: c.normalize(), cos_o: 1.0, cos_e: 0.0, two_sided };
                items.push(Item { tri: t, centroid: tri.centroid(), b });
            }
        }
        let mut bvh = LightBvh { nodes: Vec::with_capacity(2 * items.len()), leaf_of: vec![NO_LEAF; scene.triangles.len()], build_seconds: 0.0 };
        if !items.is_empty() {
            bvh.build_range(&mut items, 0);
        }
        bvh.build_seconds = t0.elapsed().as_secs_f64();
        bvh
    }

    /// Appends the subtree over `items` at the end of `nodes` and returns its bounds.
    fn build_range(&mut self, items: &mut [Item], depth: u32) -> LightBounds {
        let at = self.nodes.len();
        self.nodes.push([0; NODE_WORDS]);
        if items.len() <= LEAF_SIZE {
            let b = items.iter().fold(LightBounds::NONE, |b, it| b.union(&it.b));
            for it in items.iter() {
                self.leaf_of[it.tri as usize] = at as u32;
            }
            let (second, split) = if items.len() == 2 { (items[1].tri, items[0].b.phi / b.phi) } else { (NO_LEAF, 1.0) };
            self.nodes[at] = encode(&b, items[0].tri, true);
            self.nodes[at][9] = second;
            self.nodes[at][10] = (split as f32).to_bits();
            return b;
        }
        let mid = split(items, depth);
        let (l, r) = items.split_at_mut(mid);
        let lb = self.build_range(l, depth + 1);
        let right = self.nodes.len() as u32;
        let rb = self.build_range(r, depth + 1);
        let b = lb.union(&rb);
        self.nodes[at] = encode(&b, right, false);
        b
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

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
        let mut u = u as f64;
        let (mut i, mut pmf) = (0usize, 1.0);
        loop {
            let nd = self.node(i);
            if nd.leaf {
                if !(i > 0 || importance(&nd, x, n) > 0.0) {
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
        let leaf = self.leaf_of.get(tri).copied().unwrap_or(NO_LEAF);
        if leaf == NO_LEAF {
            return 0.0;
        }
        let (mut i, mut pmf) = (0usize, 1.0);
        loop {
            let nd = self.node(i);
            if nd.leaf {
                if !(i > 0 || importance(&nd, x, n) > 0.0) {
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

fn encode(b: &LightBounds, child: u32, leaf: bool) -> [u32; NODE_WORDS] {
    let f = |x: f32| x.to_bits();
    // The cone widened by the octahedral axis's error (and then some).
    let cos_o = (b.cos_o.clamp(-1.0, 1.0).acos() + AXIS_SLACK).min(PI).cos();
    let bits = quantise_cos(cos_o) | quantise_cos(b.cos_e) << 15 | (b.two_sided as u32) << 30 | (leaf as u32) << 31;
    let (lo, hi) = (b.bounds.min, b.bounds.max);
    [f(lo.x), f(lo.y), f(lo.z), f(b.phi as f32), f(hi.x), f(hi.y), f(hi.z), child, oct_encode(b.axis), 0, 0, bits]
}

/// A unit vector in 2 × 16 bits (octahedral map).
fn oct_encode(v: DVec3) -> u32 {
    let sign = |c: f64| if c >= 0.0 { 1.0 } else { -1.0 };
    let l1 = v.x.abs() + v.y.abs() + v.z.abs();
    let (mut x, mut y) = (v.x / l1, v.y / l1);
    if v.z < 0.0 {
        (x, y) = ((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y));
    }
    let q = |c: f64| ((c.clamp(-1.0, 1.0) * 0.5 + 0.5) * 65535.0).round() as u32;
    q(x) | q(y) << 16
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

/// Partitions `items` for two children and returns the first right one.
fn split(items: &mut [Item], depth: u32) -> usize {
    let mut cb = Aabb::EMPTY;
    let mut bounds = Aabb::EMPTY;
    for it in items.iter() {
        cb.grow(it.centroid);
        bounds = bounds.union(&it.b.bounds);
    }
    let e = cb.extent();
    let median = |items: &mut [Item]| {
        let dim = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| a.centroid[dim].total_cmp(&b.centroid[dim]));
        mid
    };
    if depth >= COST_DEPTH || e.max_element() <= 0.0 {
        return median(items);
    }
    let mut best: Option<(f64, usize, usize)> = None; // (cost, dim, last left bucket)
    for dim in 0..3 {
        if e[dim] <= 0.0 {
            continue;
        }
        let bucket = |c: Vec3| (((c[dim] - cb.min[dim]) / e[dim] * BUCKETS as f32) as usize).min(BUCKETS - 1);
        let mut bs = [LightBounds::NONE; BUCKETS];
        for it in items.iter() {
            let k = bucket(it.centroid);
            bs[k] = bs[k].union(&it.b);
        }
        let mut below = [LightBounds::NONE; BUCKETS];
        let mut acc = LightBounds::NONE;
        for k in 0..BUCKETS {
            acc = acc.union(&bs[k]);
            below[k] = acc;
        }
        let mut above = LightBounds::NONE;
        for k in (0..BUCKETS - 1).rev() {
            above = above.union(&bs[k + 1]);
            if below[k].phi == 0.0 || above.phi == 0.0 {
                continue;
            }
            let c = below[k].cost(&bounds, dim) + above.cost(&bounds, dim);
            if best.is_none_or(|b| c < b.0) {
                best = Some((c, dim, k));
            }
        }
    }
    let Some((_, dim, k)) = best else {
        return median(items);
    };
    let threshold = |c: Vec3| (((c[dim] - cb.min[dim]) / e[dim] * BUCKETS as f32) as usize).min(BUCKETS - 1) <= k;
    let mut mid = 0;
    for j in 0..items.len() {
        if threshold(items[j].centroid) {
            items.swap(j, mid);
            mid += 1;
        }
    }
    if mid == 0 || mid == items.len() {
        return median(items);
    }
    mid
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
    use crate::util::rng::rand;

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

    #[test]
    fn cones_union_to_cover_both() {
        let (w, c) = cone_union(DVec3::X, 1.0, DVec3::Y, 1.0);
        assert!((c - (PI / 4.0).cos()).abs() < 1e-12);
        assert!((w - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-12);
        assert_eq!(cone_union(DVec3::X, 1.0, -DVec3::X, 1.0).1, -1.0);
        assert_eq!(cone_union(DVec3::Y, 1.0, DVec3::Y, 0.5), (DVec3::Y, 0.5));
        assert_eq!(quantise_cos(1.0), 32767);
        assert!(dequantise_cos(quantise_cos(0.3)) <= 0.3);
        for v in [DVec3::X, -DVec3::Y, DVec3::new(0.3, -0.5, -0.8).normalize(), DVec3::new(-0.6, 0.1, 0.79).normalize()] {
            assert!(oct_decode(oct_encode(v)).angle_between(v) < AXIS_SLACK / 4.0, "{v}");
        }
    }
}

//! The BVH as the sample pass reads it: the binary tree of `crate::bvh`
//! collapsed to at most 4 children per node (Wald et al. 2008; Ylitie et al.
//! 2017 go to 8), with the children's boxes quantised to 8 bits per plane
//! relative to the node's own box (Mahovsky 2005; Ylitie et al. quantise the
//! same way). Its WGSL twin, which decodes the nodes: shaders/bvh.wgsl.
//!
//! On CPU adapters every read statement costs per lane (its mask test, the
//! buffer's base and size) on top of ~7 instructions per word and lane, and
//! the traversal step is most of the kernel: a 4-wide step reads 12 words in
//! 3 statements where two binary steps read 16 in 4, and the loop's
//! per-iteration bookkeeping is paid half as often (docs/performance.md).
//!
//! Entries (48 bytes, twin of `BvhNode` in shaders/common.wgsl). An interior
//! node's children are the consecutive entries `a.x .. a.x + c.w`; the root
//! is entry 0.
//! - `a.x`: interior: its first child; leaf: its first triangle;
//! - `a.yzw`: interior: the node box's minimum corner `o` (f32 bits);
//! - `b.x`: biased exponents `e_x | e_y << 8 | e_z << 16` of the per-axis
//!   scale `s = 2^(e − 127)`, and the leaf's triangle count `<< 24` (0: interior);
//! - `b.yzw`, `c.xyz`: 24 bytes, 6 per child k (bytes 6k .. 6k + 5): its min
//!   xyz, then its max xyz; a plane is `o + q · s`, computed in f32 exactly
//!   as the shader does (q · s is exact, so a fused multiply-add rounds the
//!   same), and never inside the child's exact box (min planes round down,
//!   max planes up);
//! - `c.w`: interior: the number of children, 2 to 4.

use crate::bvh::Bvh;
use anyhow::{bail, Result};

/// One entry as the shader reads it (`BvhNode` in shaders/common.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CompactNode {
    pub a: [u32; 4],
    pub b: [u32; 4],
    pub c: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<CompactNode>() == 48);

/// Most children of one node.
pub const WIDTH: usize = 4;

/// Most triangles in one leaf (the count's 8 bits).
pub const MAX_LEAF_COUNT: u32 = 255;

/// The per-axis scale `2^(e − 127)` of a biased exponent byte, as WGSL's
/// `bitcast<f32>(e << 23)`.
pub fn scale(e: u32) -> f32 {
    f32::from_bits(e << 23)
}

/// A plane `o + q · s` in f32, as the shader computes it.
pub fn plane(o: f32, q: u32, s: f32) -> f32 {
    o + q as f32 * s
}

/// The smallest biased exponent whose 255 steps reach from `lo` to `hi` (in f32).
fn exponent(lo: f32, hi: f32) -> u32 {
    let ext = hi - lo;
    let mut e = if ext > 0.0 { ((ext / 255.0).log2().ceil() as i32 + 127).clamp(1, 254) as u32 } else { 1 };
    while e > 1 && plane(lo, 255, scale(e - 1)) >= hi {
        e -= 1;
    }
    while e < 254 && plane(lo, 255, scale(e)) < hi {
        e += 1;
    }
    e
}

/// Quantised min and max planes of `[cmin, cmax]` in the frame (o, s):
/// the largest q with o + q·s ≤ cmin and the smallest with o + q·s ≥ cmax.
fn quantise(o: f32, s: f32, cmin: f32, cmax: f32) -> (u32, u32) {
    let mut lo = (((cmin - o) / s).floor().max(0.0) as u32).min(255);
    while lo > 0 && plane(o, lo, s) > cmin {
        lo -= 1;
    }
    let mut hi = (((cmax - o) / s).ceil().max(0.0) as u32).min(255);
    while hi < 255 && plane(o, hi, s) < cmax {
        hi += 1;
    }
    (lo, hi)
}

impl CompactNode {
    pub fn is_leaf(&self) -> bool {
        self.b[0] >> 24 > 0
    }
    /// Interior: the number of children; leaf: 0.
    pub fn children(&self) -> usize {
        if self.is_leaf() {
            0
        } else {
            self.c[3] as usize
        }
    }
    /// Plane byte k (0 .. 24) of an interior node.
    fn byte(&self, k: usize) -> u32 {
        let w = [self.b[1], self.b[2], self.b[3], self.c[0], self.c[1], self.c[2]];
        (w[k / 4] >> (8 * (k % 4))) & 255
    }
    /// Child k's box as the shader dequantises it: (min, max).
    pub fn child_box(&self, k: usize) -> ([f32; 3], [f32; 3]) {
        let o = [f32::from_bits(self.a[1]), f32::from_bits(self.a[2]), f32::from_bits(self.a[3])];
        let s = [scale(self.b[0] & 255), scale((self.b[0] >> 8) & 255), scale((self.b[0] >> 16) & 255)];
        let corner = |c: usize| std::array::from_fn(|axis| plane(o[axis], self.byte(6 * k + 3 * c + axis), s[axis]));
        (corner(0), corner(1))
    }
}

/// Whether every leaf's count fits the layout's 8 bits.
pub fn check_leaves(bvh: &Bvh) -> Result<()> {
    if let Some(n) = bvh.nodes.iter().find(|n| n.count > MAX_LEAF_COUNT) {
        bail!("scene over device limits: a BVH leaf holds {} triangles, the GPU layout at most {MAX_LEAF_COUNT}", n.count);
    }
    Ok(())
}

/// The binary children of binary node `i` collapsed into at most `WIDTH`:
/// the interior child of largest surface area is replaced by its two
/// children while there is room (Wald et al. 2008).
fn collapse(bvh: &Bvh, i: usize) -> Vec<usize> {
    let nodes = &bvh.nodes;
    let area = |j: usize| {
        let e = [nodes[j].max[0] - nodes[j].min[0], nodes[j].max[1] - nodes[j].min[1], nodes[j].max[2] - nodes[j].min[2]];
        e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
    };
    let mut kids = vec![i + 1, nodes[i].left_first as usize];
    while kids.len() < WIDTH {
        let Some(k) = (0..kids.len()).filter(|&k| !nodes[kids[k]].is_leaf()).max_by(|&a, &b| area(kids[a]).total_cmp(&area(kids[b]))) else { break };
        let j = kids[k];
        kids.splice(k..=k, [j + 1, nodes[j].left_first as usize]);
    }
    kids
}

/// The compact entries of `bvh`: the root at 0, each node's children
/// consecutive, subtrees depth-first after them.
pub fn compact_nodes(bvh: &Bvh) -> Result<Vec<CompactNode>> {
    check_leaves(bvh)?;
    let nodes = &bvh.nodes;
    let mut out = vec![CompactNode::default()];
    if nodes.len() < 3 && !nodes.first().is_some_and(|n| n.is_leaf()) {
        // No triangles: a root without children.
        return Ok(out);
    }
    // (entry, binary node) pairs whose entry is still to be written.
    let mut todo = vec![(0usize, 0usize)];
    while let Some((w, i)) = todo.pop() {
        let n = &nodes[i];
        if n.is_leaf() {
            out[w] = CompactNode { a: [n.left_first, 0, 0, 0], b: [n.count << 24, 0, 0, 0], c: [0; 4] };
            continue;
        }
        let kids = collapse(bvh, i);
        let first = out.len();
        out.resize(first + kids.len(), CompactNode::default());
        let mut e = [0u32; 3];
        let mut bytes = [0u32; 24];
        for axis in 0..3 {
            e[axis] = exponent(n.min[axis], n.max[axis]);
            let s = scale(e[axis]);
            for (k, &j) in kids.iter().enumerate() {
                let (qlo, qhi) = quantise(n.min[axis], s, nodes[j].min[axis], nodes[j].max[axis]);
                bytes[6 * k + axis] = qlo;
                bytes[6 * k + 3 + axis] = qhi;
            }
        }
        let word = |k: usize| bytes[4 * k] | bytes[4 * k + 1] << 8 | bytes[4 * k + 2] << 16 | bytes[4 * k + 3] << 24;
        out[w] = CompactNode {
            a: [first as u32, n.min[0].to_bits(), n.min[1].to_bits(), n.min[2].to_bits()],
            b: [e[0] | e[1] << 8 | e[2] << 16, word(0), word(1), word(2)],
            c: [word(3), word(4), word(5), kids.len() as u32],
        };
        // Reversed: the first child's subtree is laid out first.
        todo.extend(kids.iter().enumerate().rev().map(|(k, &j)| (first + k, j)));
    }
    Ok(out)
}

/// Depth of the compact tree (the root alone: 1); the traversal stack holds
/// at most `(WIDTH − 1) ·` depth entries.
pub fn depth(nodes: &[CompactNode]) -> usize {
    let mut best = 0;
    let mut todo = vec![(0usize, 1usize)];
    while let Some((w, d)) = todo.pop() {
        best = best.max(d);
        let n = &nodes[w];
        todo.extend((0..n.children()).map(|k| (n.a[0] as usize + k, d + 1)));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::BvhNode;
    use crate::scene::Scene;

    /// Whether the dequantised box (min, max) contains the exact box `b`.
    fn contains(min: [f32; 3], max: [f32; 3], b: &BvhNode) -> bool {
        (0..3).all(|k| min[k] <= b.min[k] && max[k] >= b.max[k])
    }

    /// Every child box contains its subtree's exact box and is at most one
    /// step per side larger; every triangle lies in exactly one leaf.
    fn check(bvh: &Bvh) {
        let c = compact_nodes(bvh).unwrap();
        let tris = bvh.nodes.iter().filter(|n| n.is_leaf()).map(|n| n.count as usize).sum::<usize>();
        let mut seen = vec![0u32; tris];
        // (entry, binary node) pairs: the collapse again, checked entry by entry.
        let mut todo = vec![(0usize, 0usize)];
        while let Some((w, i)) = todo.pop() {
            let (q, n) = (&c[w], &bvh.nodes[i]);
            if n.is_leaf() {
                assert_eq!((q.a[0], q.b[0] >> 24, q.is_leaf()), (n.left_first, n.count, true));
                for t in n.left_first..n.left_first + n.count {
                    seen[t as usize] += 1;
                }
                continue;
            }
            let kids = collapse(bvh, i);
            assert!(q.children() == kids.len() && (2..=WIDTH).contains(&kids.len()), "entry {w}");
            for (k, &j) in kids.iter().enumerate() {
                let (min, max) = q.child_box(k);
                let b = &bvh.nodes[j];
                assert!(contains(min, max, b), "entry {w} child {k}: {min:?} {max:?} ⊉ {b:?}");
                // Tight: a quantised box is at most one step per side larger
                // than the exact box, and each step is ≤ 1/255 of the node
                // (up to the exponent's power-of-two rounding: 2/255).
                for axis in 0..3 {
                    let step = scale((q.b[0] >> (8 * axis)) & 255);
                    let ext = n.max[axis] - n.min[axis];
                    assert!(step <= (2.0 * ext / 255.0).max(f32::MIN_POSITIVE * 2.0), "axis {axis}: step {step} for extent {ext}");
                    assert!(b.min[axis] - min[axis] <= step * 1.001 && max[axis] - b.max[axis] <= step * 1.001);
                }
                todo.push((q.a[0] as usize + k, j));
            }
        }
        assert!(seen.iter().all(|&k| k == 1), "every triangle in exactly one leaf");
        let d = depth(&c);
        assert!(d <= bvh.depth && (crate::gpu::wgsl_prelude::STACK_SIZE > (WIDTH - 1) * d), "depth {d}");
    }

    fn xorshift(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed.wrapping_mul(0x9e3779b97f4a7c15) | 1;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn random_triangles(n: usize) -> Vec<crate::util::geometry::Triangle> {
        let mut r = xorshift(3);
        let mut v = || glam::Vec3::new(r() as f32, r() as f32, r() as f32);
        (0..n)
            .map(|_| {
                let c = v() * 10.0;
                crate::util::geometry::Triangle {
                    p: [c, c + v() * 0.3, c + v() * 0.3],
                    uv: [glam::Vec2::ZERO; 3],
                    material: 0,
                    prim: 0,
                    normals: None,
                    tangents: None,
                }
            })
            .collect()
    }

    /// Closest hit through the compact tree (f32 slabs on the dequantised
    /// boxes, f64 triangle tests): the same hit as the binary tree's.
    fn closest(c: &[CompactNode], tris: &[crate::util::geometry::Triangle], o: glam::DVec3, d: glam::DVec3) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        let mut stack = vec![0usize];
        while let Some(w) = stack.pop() {
            let n = &c[w];
            if n.is_leaf() {
                for t in n.a[0]..n.a[0] + (n.b[0] >> 24) {
                    if let Some((h, _, _)) = crate::util::geometry::intersect_triangle(&tris[t as usize], o, d, best.map_or(f64::INFINITY, |b| b.0)) {
                        best = Some((h, t as usize));
                    }
                }
                continue;
            }
            for k in 0..n.children() {
                let (min, max) = n.child_box(k);
                let (lo, hi) = ((glam::DVec3::from(min.map(f64::from)) - o) / d, (glam::DVec3::from(max.map(f64::from)) - o) / d);
                let (t0, t1) = (lo.min(hi).max_element().max(0.0), lo.max(hi).min_element().min(best.map_or(f64::INFINITY, |b| b.0)));
                if t0 <= t1 {
                    stack.push(n.a[0] as usize + k);
                }
            }
        }
        best
    }

    #[test]
    fn the_compact_tree_finds_the_binary_trees_hits() {
        let scene = Scene::many_lights();
        let c = compact_nodes(&scene.bvh).unwrap();
        let tris = &scene.triangles;
        let b = crate::util::geometry::bounds_of(tris);
        let mut rnd = xorshift(7);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = glam::DVec3::new(rnd(), rnd(), rnd()) * (b.max - b.min).as_dvec3() + b.min.as_dvec3();
            let d = glam::DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
            let want = scene.bvh.intersect(tris, o, d, f64::INFINITY).map(|h| (h.t, h.tri));
            assert_eq!(closest(&c, tris, o, d).map(|h| h.1), want.map(|h| h.1));
            hits += want.is_some() as u32;
        }
        assert!(hits > 1000, "{hits} hits");
    }

    #[test]
    fn quantised_child_boxes_are_conservative_and_tight() {
        for scene in [Scene::cornell(), Scene::many_lights(), Scene::cornell_glossy()] {
            check(&scene.bvh);
        }
        // A deeper tree: 5000 random small triangles.
        let (bvh, _) = Bvh::build(&random_triangles(5000));
        check(&bvh);
    }

    #[test]
    fn a_leaf_over_the_count_limit_is_an_error() {
        let leaf = |count| Bvh { nodes: vec![BvhNode { count, ..Default::default() }], ..Default::default() };
        assert!(check_leaves(&leaf(MAX_LEAF_COUNT)).is_ok() && compact_nodes(&leaf(MAX_LEAF_COUNT)).is_ok());
        let e = compact_nodes(&leaf(MAX_LEAF_COUNT + 1)).unwrap_err().to_string();
        assert!(e.contains("scene over device limits") && check_leaves(&leaf(MAX_LEAF_COUNT + 1)).is_err(), "{e}");
    }

    #[test]
    fn quantisation_survives_far_offsets_and_flat_boxes() {
        // Boxes far from the origin (f32 rounding of o + q·s matters), flat
        // along an axis (zero extent), and tiny.
        for (o, ext) in [(1.0e6f32, 1.0f32), (-3.7e4, 1.0e-3), (0.1, 0.0), (12345.678, 1.0e-2)] {
            for axis in 0..3 {
                let lo = o;
                let hi = o + if axis == 1 { 0.0 } else { ext };
                let e = exponent(lo, hi);
                let s = scale(e);
                assert!(plane(lo, 255, s) >= hi);
                for (cmin, cmax) in [(lo, hi), (lo + (hi - lo) * 0.3, lo + (hi - lo) * 0.7), (hi, hi)] {
                    let (qlo, qhi) = quantise(lo, s, cmin, cmax);
                    assert!(plane(lo, qlo, s) <= cmin && plane(lo, qhi, s) >= cmax, "{lo} {hi}: [{cmin}, {cmax}] → q {qlo} {qhi}");
                }
            }
        }
    }
}

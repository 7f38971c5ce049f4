//! The BVH as the sample pass reads it: 32-byte nodes whose two child boxes
//! are quantised to 8 bits per plane relative to the node's own box (Mahovsky
//! 2005; Ylitie et al. 2017 quantise the same way, for wide BVHs).
//!
//! A traversal step at an interior node then reads 8 words (its counts, its
//! frame, both children's boxes) instead of 14 (its counts and two 24-byte
//! child boxes): on CPU adapters every word read by a per-lane index costs
//! ~22 instructions per 8 lanes, and this step is most of the kernel.
//!
//! Words (twin of `BvhNode` in shaders/common.wgsl):
//! - `a.x`: interior: index of the right child (the left child is the next
//!   node); leaf: first triangle;
//! - `a.yzw`: the node box's minimum corner `o` (f32 bits);
//! - `b.x`: biased exponents `e_x | e_y << 8 | e_z << 16` of the per-axis
//!   scale `s = 2^(e − 127)`, and the leaf's triangle count `<< 24` (0: interior);
//! - `b.yzw`: 12 bytes: left child min xyz, max xyz, then the right child's;
//!   a plane is `o + q · s`, computed in f32 exactly as the shader does, and
//!   never inside the child's exact box (min planes round down, max planes up).

use crate::bvh::Bvh;
use anyhow::{bail, Result};

/// One node as the shader reads it (`BvhNode` in shaders/common.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CompactNode {
    pub a: [u32; 4],
    pub b: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<CompactNode>() == 32);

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

/// The child boxes of compact node `n` as the shader dequantises them:
/// (left min, left max, right min, right max).
pub fn child_boxes(n: &CompactNode) -> [[f32; 3]; 4] {
    let o = [f32::from_bits(n.a[1]), f32::from_bits(n.a[2]), f32::from_bits(n.a[3])];
    let s = [scale(n.b[0] & 255), scale((n.b[0] >> 8) & 255), scale((n.b[0] >> 16) & 255)];
    let byte = |k: usize| (n.b[1 + k / 4] >> (8 * (k % 4))) & 255;
    let mut out = [[0.0; 3]; 4];
    for (c, corner) in out.iter_mut().enumerate() {
        for axis in 0..3 {
            corner[axis] = plane(o[axis], byte(3 * c + axis), s[axis]);
        }
    }
    out
}

/// Whether every leaf's count fits the layout's 8 bits.
pub fn check_leaves(bvh: &Bvh) -> Result<()> {
    if let Some(n) = bvh.nodes.iter().find(|n| n.count > MAX_LEAF_COUNT) {
        bail!("scene over device limits: a BVH leaf holds {} triangles, the GPU layout at most {MAX_LEAF_COUNT}", n.count);
    }
    Ok(())
}

/// The compact nodes of `bvh`, in its order.
pub fn compact_nodes(bvh: &Bvh) -> Result<Vec<CompactNode>> {
    check_leaves(bvh)?;
    let nodes = &bvh.nodes;
    let mut out = Vec::with_capacity(nodes.len());
    for (i, n) in nodes.iter().enumerate() {
        if n.is_leaf() {
            out.push(CompactNode { a: [n.left_first, 0, 0, 0], b: [n.count << 24, 0, 0, 0] });
            continue;
        }
        let (l, r) = (&nodes[i + 1], &nodes[n.left_first as usize]);
        let mut e = [0u32; 3];
        let mut bytes = [0u32; 12];
        for axis in 0..3 {
            e[axis] = exponent(n.min[axis], n.max[axis]);
            let s = scale(e[axis]);
            for (c, child) in [l, r].iter().enumerate() {
                let (qlo, qhi) = quantise(n.min[axis], s, child.min[axis], child.max[axis]);
                bytes[6 * c + axis] = qlo;
                bytes[6 * c + 3 + axis] = qhi;
            }
        }
        let word = |k: usize| bytes[4 * k] | bytes[4 * k + 1] << 8 | bytes[4 * k + 2] << 16 | bytes[4 * k + 3] << 24;
        out.push(CompactNode {
            a: [n.left_first, n.min[0].to_bits(), n.min[1].to_bits(), n.min[2].to_bits()],
            b: [e[0] | e[1] << 8 | e[2] << 16, word(0), word(1), word(2)],
        });
    }
    Ok(out)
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

    fn check(bvh: &Bvh) {
        let c = compact_nodes(bvh).unwrap();
        assert_eq!(c.len(), bvh.nodes.len());
        for (i, (n, q)) in bvh.nodes.iter().zip(&c).enumerate() {
            if n.is_leaf() {
                assert_eq!((q.a[0], q.b[0] >> 24), (n.left_first, n.count));
                continue;
            }
            assert_eq!((q.a[0], q.b[0] >> 24), (n.left_first, 0));
            let [lmin, lmax, rmin, rmax] = child_boxes(q);
            let (l, r) = (&bvh.nodes[i + 1], &bvh.nodes[n.left_first as usize]);
            assert!(contains(lmin, lmax, l) && contains(rmin, rmax, r), "node {i}: {lmin:?} {lmax:?} ⊉ {l:?}");
            // Tight: a quantised box is at most one step per side larger
            // than the exact box, and each step is ≤ 1/255 of the node
            // (up to the exponent's power-of-two rounding: 2/255).
            for axis in 0..3 {
                let step = scale((q.b[0] >> (8 * axis)) & 255);
                let ext = n.max[axis] - n.min[axis];
                assert!(step <= (2.0 * ext / 255.0).max(f32::MIN_POSITIVE * 2.0), "axis {axis}: step {step} for extent {ext}");
                assert!(l.min[axis] - lmin[axis] <= step * 1.001 && lmax[axis] - l.max[axis] <= step * 1.001);
            }
        }
    }

    #[test]
    fn quantised_child_boxes_are_conservative_and_tight() {
        for scene in [Scene::cornell(), Scene::many_lights(), Scene::cornell_glossy()] {
            check(&scene.bvh);
        }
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

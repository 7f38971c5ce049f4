//! Bounding volume hierarchy: binned-SAH build on the CPU, flattened depth-first
//! into 32-byte nodes (tinybvh's canonical layout), plus a CPU traversal (f64
//! ray–triangle tests) that the WGSL traversal in `shaders/bvh.wgsl` mirrors
//! (on the same tree collapsed 4-wide, with child boxes quantised outward:
//! `gpu::compact_bvh`).
//!
//! Layout: node 0 is the root; an interior node's left child is the next node
//! and its right child is `left_first`; a leaf (`count > 0`) holds triangles
//! `left_first .. left_first + count` of the BVH-ordered triangle array.

use crate::util::geometry::{intersect_triangle, Aabb, Triangle};
use glam::{DVec3, Vec3};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

/// One 32-byte node (the GPU reads the tree 4-wide with quantised child boxes:
/// `gpu::compact_bvh`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BvhNode {
    pub min: [f32; 3],
    /// Interior: index of the right child. Leaf: first triangle.
    pub left_first: u32,
    pub max: [f32; 3],
    /// 0 for interior nodes, else the number of triangles in the leaf.
    pub count: u32,
}
const _: () = assert!(std::mem::size_of::<BvhNode>() == 32);

impl BvhNode {
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
    fn aabb(&self) -> Aabb {
        Aabb { min: Vec3::from(self.min), max: Vec3::from(self.max) }
    }
}

/// Traversal cost relative to one ray–triangle test, for the SAH.
pub const TRAVERSAL_COST: f32 = 1.0;
const BINS: usize = 16;
const MAX_LEAF: usize = 8;
/// Depth bound; WGSL's traversal stack is sized from it.
pub const MAX_DEPTH: usize = 48;

/// Hits whose t differ by less than this × t are one surface seen twice
/// (coincident or coplanar overlapping emitters): the lower triangle index
/// is the one hit (`Bvh::intersect_ties`, HAS_COINCIDENT in WGSL).
pub const TIE: f64 = 1e-5;

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    pub depth: usize,
}

/// A ray hit: distance, triangle (BVH order) and barycentrics of p1, p2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub tri: usize,
    pub u: f64,
    pub v: f64,
}

impl Bvh {
    /// Build over `tris` and return the BVH with the triangle permutation
    /// (`order[i]` is the input index of BVH triangle `i`).
    pub fn build(tris: &[Triangle]) -> (Bvh, Vec<u32>) {
        let bounds: Vec<Aabb> = tris
            .iter()
            .map(|t| {
                let mut b = Aabb::EMPTY;
                for p in t.p {
                    b.grow(p);
                }
                b
            })
            .collect();
        Bvh::build_over(&bounds)
    }

    /// Build over items given by their boxes (binned on the boxes' centres)
    /// and return the BVH with the item permutation, as `build` does.
    pub fn build_over(bounds: &[Aabb]) -> (Bvh, Vec<u32>) {
        let n = bounds.len();
        let centroids: Vec<Vec3> = bounds.iter().map(|b| b.center()).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut b = Builder { bounds, centroids: &centroids, nodes: Vec::with_capacity(2 * n / MAX_LEAF.max(1) + 1), depth: 0 };
        b.node(&mut order, 0, 0);
        let depth = b.depth;
        (Bvh { nodes: b.nodes, depth }, order)
    }

    /// SAH cost of the tree (expected ray–triangle tests + traversal steps
    /// for a random ray through the root box).
    pub fn sah_cost(&self) -> f32 {
        let root = self.nodes[0].aabb().half_area().max(1e-30);
        self.nodes
            .iter()
            .map(|n| {
                let a = n.aabb().half_area() / root;
                if n.is_leaf() {
                    a * n.count as f32
                } else {
                    a * TRAVERSAL_COST
                }
            })
            .sum()
    }

    /// Closest hit along `o + t d`, t ∈ (0, tmax).
    pub fn intersect(&self, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64) -> Option<Hit> {
        self.intersect_where(tris, o, d, tmax, &|_, _, _| true)
    }

    /// Any hit along `o + t d`, t ∈ (0, tmax): shadow rays exit early.
    pub fn occluded(&self, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64) -> bool {
        self.occluded_where(tris, o, d, tmax, &|_, _, _| true)
    }

    /// `intersect` counting only hits (triangle, u, v) that `accept` keeps (alpha cutouts).
    pub fn intersect_where(&self, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64, accept: &dyn Fn(usize, f64, f64) -> bool) -> Option<Hit> {
        count_ray(0);
        self.traverse(tris, o, d, tmax, Query::Closest, accept)
    }

    /// `intersect_where` with coincident hits decided by the lower triangle
    /// index: a hit within `TIE` × t of the best so far replaces it when its
    /// index is lower (scenes with overlapping emitters; twin of
    /// shaders/bvh_trace.wgsl with HAS_COINCIDENT).
    pub fn intersect_ties(&self, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64, accept: &dyn Fn(usize, f64, f64) -> bool) -> Option<Hit> {
        count_ray(0);
        self.traverse(tris, o, d, tmax, Query::Ties, accept)
    }

    /// `occluded` counting only hits that `accept` keeps.
    pub fn occluded_where(&self, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64, accept: &dyn Fn(usize, f64, f64) -> bool) -> bool {
        count_ray(1);
        self.traverse(tris, o, d, tmax, Query::Any, accept).is_some()
    }

    fn traverse(&self, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64, query: Query, accept: &dyn Fn(usize, f64, f64) -> bool) -> Option<Hit> {
        let inv = DVec3::ONE / d;
        let mut best: Option<Hit> = None;
        // The nearest t so far; with ties, hits up to TIE × it beyond still count.
        let mut t_best = tmax;
        let mut stack = [0u32; MAX_DEPTH + 2];
        let mut sp = 0usize;
        let mut node = 0u32;
        loop {
            let n = &self.nodes[node as usize];
            let reach = |t_best: f64| if query == Query::Ties { t_best * (1.0 + TIE) } else { t_best };
            if n.is_leaf() {
                for i in n.left_first..n.left_first + n.count {
                    if let Some((t, u, v)) = intersect_triangle(&tris[i as usize], o, d, reach(t_best)).filter(|h| accept(i as usize, h.1, h.2)) {
                        let wins = match (query, best) {
                            (Query::Ties, None) => t < tmax,
                            (Query::Ties, Some(b)) => t < b.t * (1.0 - TIE) || (i as usize) < b.tri,
                            _ => true,
                        };
                        if wins {
                            t_best = t.min(t_best);
                            best = Some(Hit { t, tri: i as usize, u, v });
                        }
                        if query == Query::Any && best.is_some() {
                            return best;
                        }
                    }
                }
            } else {
                let (l, r) = (node + 1, n.left_first);
                let tl = slab(&self.nodes[l as usize], o, inv, reach(t_best));
                let tr = slab(&self.nodes[r as usize], o, inv, reach(t_best));
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b { (l, r) } else { (r, l) };
                        stack[sp] = far;
                        sp += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            if sp == 0 {
                return best;
            }
            sp -= 1;
            node = stack[sp];
        }
    }
}

/// What a traversal looks for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Query {
    Closest,
    /// Any hit: shadow rays exit early.
    Any,
    /// The closest hit, hits within `TIE` of it decided by the lower index.
    Ties,
}

/// Entry distance of the ray into the node's box, if it enters before `tmax`.
fn slab(n: &BvhNode, o: DVec3, inv: DVec3, tmax: f64) -> Option<f64> {
    let lo = (Vec3::from(n.min).as_dvec3() - o) * inv;
    let hi = (Vec3::from(n.max).as_dvec3() - o) * inv;
    let t0 = lo.min(hi).max_element().max(0.0);
    let t1 = lo.max(hi).min_element().min(tmax);
    // NaN (0 · ∞ on a box face) compares false: treat as a hit to stay conservative.
    if t0 <= t1 * (1.0 + 1e-9) || t0.is_nan() || t1.is_nan() {
        Some(t0)
    } else {
        None
    }
}

static CLOSEST_RAYS: AtomicU64 = AtomicU64::new(0);
static SHADOW_RAYS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// This thread's (closest-hit, shadow) rays not yet in the totals: a plain
    /// cell on the hot path, no shared cache line between threads.
    static RAYS: Cell<[u64; 2]> = const { Cell::new([0, 0]) };
}

fn count_ray(kind: usize) {
    RAYS.with(|c| {
        let mut v = c.get();
        v[kind] += 1;
        c.set(v);
    });
}

/// Add this thread's ray counts to the process totals (worker threads call it
/// when they finish).
pub fn flush_ray_counts() {
    let v = RAYS.with(|c| c.replace([0, 0]));
    CLOSEST_RAYS.fetch_add(v[0], Ordering::Relaxed);
    SHADOW_RAYS.fetch_add(v[1], Ordering::Relaxed);
}

/// Rays traced by the CPU traversal (closest-hit, shadow), over the threads
/// that flushed and this one: `omis bench` counts the rays per sample of the
/// CPU reference.
pub fn ray_counters() -> (u64, u64) {
    flush_ray_counts();
    (CLOSEST_RAYS.load(Ordering::Relaxed), SHADOW_RAYS.load(Ordering::Relaxed))
}

struct Builder<'a> {
    bounds: &'a [Aabb],
    centroids: &'a [Vec3],
    nodes: Vec<BvhNode>,
    depth: usize,
}

impl Builder<'_> {
    /// Emit the node for `items` (a slice of `order` starting at `first`) and
    /// its subtree, depth-first.
    fn node(&mut self, items: &mut [u32], first: u32, depth: usize) {
        self.depth = self.depth.max(depth + 1);
        let mut bb = Aabb::EMPTY;
        let mut cb = Aabb::EMPTY;
        for &i in items.iter() {
            bb = bb.union(&self.bounds[i as usize]);
            cb.grow(self.centroids[i as usize]);
        }
        let me = self.nodes.len();
        self.nodes.push(BvhNode { min: bb.min.to_array(), left_first: first, max: bb.max.to_array(), count: items.len() as u32 });
        if items.len() <= 2 || depth + 1 >= MAX_DEPTH {
            return;
        }
        let leaf_cost = items.len() as f32;
        let split = self.best_split(items, &cb, bb.half_area());
        let (axis, pos, cost) = match split {
            Some(s) => s,
            None => return self.median_split_if_big(items, first, depth, me, &cb),
        };
        if cost >= leaf_cost && items.len() <= MAX_LEAF {
            return;
        }
        let mid = partition(items, |i| self.centroids[i as usize][axis] < pos);
        if mid == 0 || mid == items.len() {
            return self.median_split_if_big(items, first, depth, me, &cb);
        }
        self.children(items, first, depth, me, mid);
    }

    fn children(&mut self, items: &mut [u32], first: u32, depth: usize, me: usize, mid: usize) {
        self.nodes[me].count = 0;
        let (l, r) = items.split_at_mut(mid);
        self.node(l, first, depth + 1);
        self.nodes[me].left_first = self.nodes.len() as u32;
        self.node(r, first + mid as u32, depth + 1);
    }

    /// Leaves stay small even when the SAH finds no useful split (all centroids
    /// equal): split by index.
    fn median_split_if_big(&mut self, items: &mut [u32], first: u32, depth: usize, me: usize, cb: &Aabb) {
        if items.len() <= MAX_LEAF || depth + 1 >= MAX_DEPTH {
            return;
        }
        let axis = cb.extent().max_position();
        items.sort_unstable_by(|&a, &b| self.centroids[a as usize][axis].total_cmp(&self.centroids[b as usize][axis]));
        let mid = items.len() / 2;
        self.children(items, first, depth, me, mid);
    }

    /// Binned SAH: (axis, split position, cost in units of triangle tests).
    fn best_split(&self, items: &[u32], cb: &Aabb, parent_area: f32) -> Option<(usize, f32, f32)> {
        let mut best: Option<(usize, f32, f32)> = None;
        let ext = cb.extent();
        for axis in 0..3 {
            if ext[axis] <= 0.0 {
                continue;
            }
            let lo = cb.min[axis];
            let scale = BINS as f32 / ext[axis];
            let mut bins = [(Aabb::EMPTY, 0u32); BINS];
            for &i in items {
                let b = (((self.centroids[i as usize][axis] - lo) * scale) as usize).min(BINS - 1);
                bins[b].0 = bins[b].0.union(&self.bounds[i as usize]);
                bins[b].1 += 1;
            }
            // Sweep: area × count left and right of each of the BINS−1 planes.
            let mut left = [(0f32, 0u32); BINS - 1];
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for k in 0..BINS - 1 {
                acc = acc.union(&bins[k].0);
                cnt += bins[k].1;
                left[k] = (if cnt > 0 { acc.half_area() } else { 0.0 }, cnt);
            }
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for k in (1..BINS).rev() {
                acc = acc.union(&bins[k].0);
                cnt += bins[k].1;
                let (la, lc) = left[k - 1];
                if lc == 0 || cnt == 0 {
                    continue;
                }
                let cost = TRAVERSAL_COST + (la * lc as f32 + acc.half_area() * cnt as f32) / parent_area.max(1e-30);
                if best.is_none_or(|b| cost < b.2) {
                    best = Some((axis, lo + k as f32 / scale, cost));
                }
            }
        }
        best
    }
}

/// In-place partition; returns the number of items for which `pred` holds.
fn partition(items: &mut [u32], pred: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..items.len() {
        if pred(items[j]) {
            items.swap(i, j);
            i += 1;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn random_tris(n: usize, seed: u32) -> Vec<Triangle> {
        let mut s = seed;
        let mut r = || {
            s = s.wrapping_mul(747796405).wrapping_add(2891336453);
            ((s >> 8) as f32) / (1u32 << 24) as f32
        };
        (0..n)
            .map(|_| {
                let c = Vec3::new(r(), r(), r()) * 10.0;
                let p = [c, c + Vec3::new(r(), r(), r()) - 0.5, c + Vec3::new(r(), r(), r()) - 0.5];
                Triangle { p, uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: None, tangents: None }
            })
            .collect()
    }

    fn brute(tris: &[Triangle], o: DVec3, d: DVec3) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        for (i, t) in tris.iter().enumerate() {
            if let Some((t, _, _)) = intersect_triangle(t, o, d, best.map_or(f64::INFINITY, |b| b.0)) {
                best = Some((t, i));
            }
        }
        best
    }

    #[test]
    fn traversal_matches_brute_force_and_nodes_are_consistent() {
        let tris = random_tris(3000, 7);
        let (bvh, order) = Bvh::build(&tris);
        let sorted: Vec<Triangle> = order.iter().map(|&i| tris[i as usize]).collect();
        // Every triangle sits in exactly one leaf and inside its box.
        let mut seen = vec![0; tris.len()];
        for n in &bvh.nodes {
            if n.is_leaf() {
                for i in n.left_first..n.left_first + n.count {
                    seen[i as usize] += 1;
                    for p in sorted[i as usize].p {
                        assert!(p.cmpge(Vec3::from(n.min)).all() && p.cmple(Vec3::from(n.max)).all());
                    }
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        assert!(bvh.depth <= MAX_DEPTH);
        let mut hits = 0;
        for k in 0..500 {
            let o = DVec3::new(-5.0, (k % 23) as f64 * 0.5, (k % 17) as f64 * 0.6);
            let d = DVec3::new(1.0, ((k % 7) as f64 - 3.0) * 0.05, ((k % 5) as f64 - 2.0) * 0.07).normalize();
            let a = bvh.intersect(&sorted, o, d, f64::INFINITY).map(|h| (h.t, order[h.tri] as usize));
            let b = brute(&tris, o, d);
            assert_eq!(a.map(|x| x.1), b.map(|x| x.1), "ray {k}");
            assert_eq!(bvh.occluded(&sorted, o, d, f64::INFINITY), b.is_some());
            hits += a.is_some() as usize;
        }
        assert!(hits > 50, "test rays should hit something ({hits})");
    }

    #[test]
    fn sah_beats_a_single_leaf_by_far() {
        let tris = random_tris(4000, 3);
        let (bvh, _) = Bvh::build(&tris);
        assert!(bvh.sah_cost() < 0.05 * tris.len() as f32, "SAH cost {}", bvh.sah_cost());
    }

    #[test]
    fn identical_centroids_still_give_small_leaves() {
        let t = Triangle { p: [Vec3::ZERO, Vec3::X, Vec3::Y], uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: None, tangents: None };
        let (bvh, _) = Bvh::build(&vec![t; 1000]);
        assert!(bvh.nodes.iter().filter(|n| n.is_leaf()).all(|n| n.count as usize <= MAX_LEAF));
    }
}

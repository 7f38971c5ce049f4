//! `light-bvh-trained` selection: per grid cell a trained distribution over
//! a *cut* of the light BVH — `CUT_SIZE` nodes whose subtrees hold every
//! emitter triangle once — refined inside the chosen node by the BVH's own
//! importance descent (`LightBvh::sample_below`). Learning over the clusters
//! of a light hierarchy instead of over single lights is Vévoda, Kondapaneni
//! & Křivánek 2018's design; here the cut is fixed and the clusters'
//! distributions are trained from the camera like `light-trained`'s
//! (`mis::light_bvh_trained_training::train_cut`: one shadow ray per cut node and
//! training point, not one per emitter). Memory is cells × `CUT_SIZE`
//! entries whatever the emitter count.
//!   P(t | x, n) = P_cell(x)(c) · P(t | c, x, n),
//! c the cut node above t's leaf: a depth-first subtree is a contiguous range
//! of node indices, so c is the last cut node (ascending) at or before the leaf.
//! CPU (f64) twin of shaders/light_bvh_trained.wgsl.

use super::grid::Grid;
use super::light_bvh::LightBvh;
use crate::util::sampling::AliasTable;
use glam::{DVec3, Vec3};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Nodes in the cut at most (fewer when the tree has fewer leaves). On the
/// hall of 10,000 lights (96×64, 64 spp, the default training budget) 16–64
/// nodes were 8 % less noisy than light-bvh alone, 128 no better, 256 25 %
/// worse: the budget's shadow rays spread over more nodes train each less
/// (docs/performance.md).
pub const CUT_SIZE: usize = 64;

/// The cut of a light BVH and a distribution over it per grid cell.
#[derive(Clone, Debug)]
pub struct TrainedCut {
    pub grid: Grid,
    /// The cut's nodes, ascending (depth-first indices into the light BVH).
    pub nodes: Vec<u32>,
    /// Per cell of `grid` a distribution over `nodes`.
    pub tables: Vec<AliasTable>,
}

/// A node waiting in the cut's heap, by its score.
struct Open(f64, u32);
impl PartialEq for Open {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

/// The cut of `size` nodes (or every leaf): from the root, the node of
/// largest φ × box diagonal is replaced by its children until the cut has
/// `size` nodes, so bright and large clusters are split first.
pub fn cut(bvh: &LightBvh, size: usize) -> Vec<u32> {
    if bvh.is_empty() {
        return Vec::new();
    }
    let score = |i: u32| {
        let nd = bvh.node(i as usize);
        nd.phi * (nd.max - nd.min).length()
    };
    let (mut open, mut done) = (BinaryHeap::from([Open(score(0), 0)]), Vec::new());
    while let Some(Open(_, i)) = open.pop() {
        let nd = bvh.node(i as usize);
        if nd.leaf {
            done.push(i);
            continue;
        }
        if open.len() + done.len() + 2 > size.max(1) {
            done.push(i);
            done.extend(open.drain().map(|o| o.1));
            break;
        }
        for c in [i + 1, nd.child] {
            open.push(Open(score(c), c));
        }
    }
    done.sort_unstable();
    done
}

impl TrainedCut {
    /// One cell whose distribution is the cut's power.
    pub fn untrained(bvh: &LightBvh) -> TrainedCut {
        let nodes = cut(bvh, CUT_SIZE);
        let grid = Grid { min: Vec3::ZERO, inv_cell: Vec3::ZERO, dims: [1, 1, 1] };
        let tables = if nodes.is_empty() { Vec::new() } else { vec![power(bvh, &nodes)] };
        TrainedCut { grid, nodes, tables }
    }

    /// The distributions of summed training contributions: each point gives
    /// its cell and every cut node's contribution there (in `nodes`' order).
    /// A cell's distribution is its mean mixed with `floor` of the cut's
    /// power; a cell without points (or light) has the power alone.
    pub fn from_points(bvh: &LightBvh, grid: Grid, nodes: Vec<u32>, points: impl Iterator<Item = (usize, Vec<f64>)>, floor: f64) -> TrainedCut {
        let k = nodes.len();
        if k == 0 {
            return TrainedCut { grid, nodes, tables: Vec::new() };
        }
        let mut sums = vec![0.0f64; grid.cells() * k];
        for (cell, c) in points {
            for (s, c) in sums[cell * k..(cell + 1) * k].iter_mut().zip(c) {
                *s += c;
            }
        }
        let p = power(bvh, &nodes);
        let tables = sums
            .chunks(k)
            .map(|w| {
                let total: f64 = w.iter().sum();
                if !(total > 0.0) {
                    return p.clone();
                }
                AliasTable::new(&w.iter().zip(&p.pmf).map(|(x, &q)| (1.0 - floor) * x / total + floor * q as f64).collect::<Vec<f64>>())
            })
            .collect();
        TrainedCut { grid, nodes, tables }
    }

    /// The position in `nodes` of the cut node above `leaf`.
    pub fn position(&self, leaf: u32) -> usize {
        self.nodes.partition_point(|&c| c <= leaf) - 1
    }

    fn table(&self, x: DVec3) -> &AliasTable {
        &self.tables[self.grid.cell(x.as_vec3())]
    }

    /// A triangle from uniforms `u` (cut node, descent) at x with normal n,
    /// with its probability; None when the cell gives the node no
    /// probability or nothing below it has importance.
    pub fn sample(&self, bvh: &LightBvh, x: DVec3, n: DVec3, u: [f32; 2]) -> Option<(usize, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let d = self.table(x);
        let k = d.sample(u[0]);
        if d.pmf[k] <= 0.0 {
            return None;
        }
        bvh.sample_below(self.nodes[k] as usize, x, n, u[1]).map(|(t, p)| (t, p * d.pmf[k] as f64))
    }

    /// P(t | x, n): the probability `sample` picks scene triangle `tri`.
    pub fn pmf(&self, bvh: &LightBvh, x: DVec3, n: DVec3, tri: usize) -> f64 {
        let Some(leaf) = bvh.leaf(tri) else { return 0.0 };
        if self.nodes.is_empty() {
            return 0.0;
        }
        let k = self.position(leaf);
        let p = self.table(x).pmf[k] as f64;
        if p <= 0.0 {
            return 0.0;
        }
        p * bvh.pmf_below(self.nodes[k] as usize, leaf, x, n, tri)
    }
}

/// The cut nodes' power distribution.
fn power(bvh: &LightBvh, nodes: &[u32]) -> AliasTable {
    AliasTable::new(&nodes.iter().map(|&i| bvh.node(i as usize).phi).collect::<Vec<f64>>())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::light_bvh::NO_LEAF;
    use crate::scene::Scene;
    use crate::util::rng::rand;

    /// Every emitter triangle's leaf lies under exactly one cut node, the
    /// one `position` finds; the cut has `size` nodes while the tree has them.
    #[test]
    fn the_cut_covers_every_leaf_once() {
        let scene = Scene::many_lights();
        let bvh = LightBvh::build(&scene);
        let leaves = bvh.nodes.len().div_ceil(2);
        for size in [1, 2, 7, 64, 100_000] {
            let c = cut(&bvh, size);
            assert_eq!(c.len(), size.min(leaves), "size {size}");
            let t = TrainedCut { grid: Grid { min: Vec3::ZERO, inv_cell: Vec3::ZERO, dims: [1, 1, 1] }, tables: vec![], nodes: c.clone() };
            // The subtree of cut node k spans [c_k, end): count leaves under each.
            let mut under = vec![0usize; c.len()];
            for tri in 0..scene.triangles.len() {
                let leaf = bvh.leaf_of[tri];
                if leaf == NO_LEAF {
                    continue;
                }
                let k = t.position(leaf);
                let (mut i, mut found) = (c[k] as usize, false);
                // Walk down from the cut node toward the leaf: it must be reached.
                loop {
                    if i as u32 == leaf {
                        found = true;
                        break;
                    }
                    let nd = bvh.node(i);
                    if nd.leaf {
                        break;
                    }
                    i = if leaf >= nd.child { nd.child as usize } else { i + 1 };
                }
                assert!(found, "leaf {leaf} not under cut node {}", c[k]);
                under[k] += 1;
            }
            assert!(under.iter().all(|&u| u > 0), "a cut node without triangles");
        }
    }

    /// The pmf over the emitter triangles sums to 1 without a normal (a
    /// trained table of random weights) and matches the samples' frequencies.
    #[test]
    fn pmf_sums_to_one_and_matches_sample_frequencies() {
        let scene = Scene::many_lights();
        let bvh = LightBvh::build(&scene);
        let nodes = cut(&bvh, 5);
        let b = scene.bounds();
        let grid = Grid::over_with(&b, 2);
        let k = nodes.len();
        let points = (0..grid.cells()).map(move |c| (c, (0..k).map(|k| if k == 1 { 0.0 } else { rand(3, c as u32, k as u32, 0) as f64 }).collect()));
        let t = TrainedCut::from_points(&bvh, grid, nodes, points, 0.01);
        let tris: Vec<usize> = (0..scene.triangles.len()).filter(|&t| bvh.leaf_of[t] != NO_LEAF).collect();
        for (j, n) in [DVec3::ZERO, DVec3::Y].into_iter().enumerate() {
            let x = (b.min + b.extent() * Vec3::new(0.3 + 0.3 * j as f32, 0.4, 0.5)).as_dvec3();
            let p: Vec<f64> = tris.iter().map(|&tri| t.pmf(&bvh, x, n, tri)).collect();
            let sum: f64 = p.iter().sum();
            if n == DVec3::ZERO {
                assert!((sum - 1.0).abs() < 1e-6, "Σ pmf = {sum}");
            }
            assert!(sum > 0.0 && sum < 1.0 + 1e-6, "Σ pmf = {sum}");
            let m = 200_000;
            let mut count = vec![0u32; scene.triangles.len()];
            for i in 0..m {
                let u = [rand(0x2c, i, j as u32, 0), rand(0x2c, i, j as u32, 1)];
                if let Some((tri, q)) = t.sample(&bvh, x, n, u) {
                    assert!((q - t.pmf(&bvh, x, n, tri)).abs() <= 1e-6 * q, "sample pmf {q} vs {}", t.pmf(&bvh, x, n, tri));
                    count[tri] += 1;
                }
            }
            for (k, &tri) in tris.iter().enumerate() {
                let f = count[tri] as f64 / m as f64;
                let sigma = (p[k] * (1.0 - p[k]) / m as f64).sqrt();
                assert!((f - p[k]).abs() <= 5.0 * sigma + 1e-5, "triangle {tri}: frequency {f} vs pmf {}", p[k]);
            }
        }
    }
}

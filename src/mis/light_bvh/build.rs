//! Building the light BVH (`LightBvh::build`): binned splits by pbrt-v4's
//! surface-area-orientation cost over the emitter triangles, each node's
//! bounds (box, power, orientation cone) from its children's, flattened
//! depth-first into the words of `NODE_WORDS`; the two halves of the top
//! levels built on two threads (the same nodes as a serial build).

use super::{LightBvh, LEAF_SIZE, NODE_WORDS, NO_LEAF};
use crate::scene::Scene;
use crate::util::geometry::Aabb;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// Radians the stored cone is widened by, beyond the octahedral axis's error.
const AXIS_SLACK: f64 = 1e-3;
/// Split buckets per axis.
const BUCKETS: usize = 12;
/// Below this depth splits are by the cost; deeper ones at the median (a
/// bounded depth whatever the triangles).
const COST_DEPTH: u32 = 40;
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

    /// This ∪ one triangle (`union` with `it.bounds()`, cheaper).
    fn add(&mut self, it: &Item) {
        if self.phi == 0.0 {
            *self = it.bounds();
            return;
        }
        self.bounds = Aabb { min: self.bounds.min.min(it.lo), max: self.bounds.max.max(it.hi) };
        self.phi += it.phi as f64;
        let a = it.axis.as_dvec3();
        if a != self.axis {
            (self.axis, self.cos_o) = cone_union(self.axis, self.cos_o, a, 1.0);
        }
        self.cos_e = self.cos_e.min(0.0);
        self.two_sided |= it.two_sided;
    }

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
        let m_omega = if self.cos_o >= 1.0 {
            // θ_o = 0 (one emission axis, the common case): π sin²θ_e, no trigonometry.
            PI * (1.0 - self.cos_e * self.cos_e).max(0.0)
        } else {
            let theta_o = self.cos_o.clamp(-1.0, 1.0).acos();
            let theta_e = self.cos_e.clamp(-1.0, 1.0).acos();
            let theta_w = (theta_o + theta_e).min(PI);
            let sin_o = (1.0 - self.cos_o * self.cos_o).max(0.0).sqrt();
            2.0 * PI * (1.0 - self.cos_o) + PI / 2.0 * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o + self.cos_o)
        };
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
/// A triangle under construction (its cone is its normal: cos θ_o = 1,
/// cos θ_e = 0), compact because the build moves it at every level.
#[derive(Clone, Copy)]
struct Item {
    tri: u32,
    centroid: Vec3,
    lo: Vec3,
    hi: Vec3,
    axis: Vec3,
    phi: f32,
    two_sided: bool,
}

impl Item {
    fn bounds(&self) -> LightBounds {
        LightBounds {
            bounds: Aabb { min: self.lo, max: self.hi },
            phi: self.phi as f64,
            axis: self.axis.as_dvec3(),
            cos_o: 1.0,
            cos_e: 0.0,
            two_sided: self.two_sided,
        }
    }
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
                items.push(Item {
                    tri: t,
                    centroid: tri.centroid(),
                    lo: bounds.min,
                    hi: bounds.max,
                    axis: c.normalize().as_vec3(),
                    phi: phi as f32,
                    two_sided,
                });
            }
        }
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
        // Subtrees built in parallel down to this depth (4 tasks per thread
        // balance uneven splits).
        let par_depth = if threads > 1 { (threads * 4).ilog2() } else { 0 };
        let nodes = if items.is_empty() { Vec::new() } else { build_parallel(&mut items, 0, par_depth).0 };
        let mut leaf_of = vec![NO_LEAF; scene.triangles.len()];
        for (i, w) in nodes.iter().enumerate() {
            if w[11] >> 31 != 0 {
                leaf_of[w[7] as usize] = i as u32;
                if w[9] != NO_LEAF {
                    leaf_of[w[9] as usize] = i as u32;
                }
            }
        }
        LightBvh { nodes, leaf_of, build_seconds: t0.elapsed().as_secs_f64() }
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Appends the subtree over `items` to `nodes` (child indices relative to
/// `nodes`' start) and returns its bounds.
fn build_into(nodes: &mut Vec<[u32; NODE_WORDS]>, items: &mut [Item], depth: u32) -> LightBounds {
    let at = nodes.len();
    nodes.push([0; NODE_WORDS]);
    if items.len() <= LEAF_SIZE {
        let b = items.iter().fold(LightBounds::NONE, |b, it| b.union(&it.bounds()));
        let (second, split) = if items.len() == 2 { (items[1].tri, items[0].phi as f64 / b.phi) } else { (NO_LEAF, 1.0) };
        nodes[at] = encode(&b, items[0].tri, true);
        nodes[at][9] = second;
        nodes[at][10] = (split as f32).to_bits();
        return b;
    }
    let mid = split(items, depth);
    let (l, r) = items.split_at_mut(mid);
    let lb = build_into(nodes, l, depth + 1);
    let right = nodes.len() as u32;
    let rb = build_into(nodes, r, depth + 1);
    let b = lb.union(&rb);
    nodes[at] = encode(&b, right, false);
    b
}

/// The subtree over `items` (child indices relative to its root), its two
/// halves built on two threads down to `par_depth` levels: the same nodes
/// as `build_into`.
fn build_parallel(items: &mut [Item], depth: u32, par_depth: u32) -> (Vec<[u32; NODE_WORDS]>, LightBounds) {
    if depth >= par_depth || items.len() < 4096 {
        let mut nodes = Vec::with_capacity(2 * items.len());
        let b = build_into(&mut nodes, items, depth);
        return (nodes, b);
    }
    let mid = split(items, depth);
    let (l, r) = items.split_at_mut(mid);
    let ((ln, lb), (rn, rb)) = std::thread::scope(|s| {
        let left = s.spawn(|| build_parallel(l, depth + 1, par_depth));
        let right = build_parallel(r, depth + 1, par_depth);
        (left.join().expect("light bvh thread"), right)
    });
    let b = lb.union(&rb);
    let right = 1 + ln.len() as u32;
    let mut nodes = Vec::with_capacity(1 + ln.len() + rn.len());
    nodes.push(encode(&b, right, false));
    for (sub, offset) in [(ln, 1), (rn, right)] {
        nodes.extend(sub.into_iter().map(|mut w| {
            if w[11] >> 31 == 0 {
                w[7] += offset;
            }
            w
        }));
    }
    (nodes, b)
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

/// Partitions `items` for two children and returns the first right one.
fn split(items: &mut [Item], depth: u32) -> usize {
    let mut cb = Aabb::EMPTY;
    let mut bounds = Aabb::EMPTY;
    for it in items.iter() {
        cb.grow(it.centroid);
        bounds = bounds.union(&Aabb { min: it.lo, max: it.hi });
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
                                                      // The buckets of every axis in one pass over the items.
    let bucket = |c: Vec3, dim: usize| (((c[dim] - cb.min[dim]) / e[dim] * BUCKETS as f32) as usize).min(BUCKETS - 1);
    let mut buckets = [[LightBounds::NONE; BUCKETS]; 3];
    for it in items.iter() {
        for (dim, bs) in buckets.iter_mut().enumerate() {
            if e[dim] > 0.0 {
                bs[bucket(it.centroid, dim)].add(it);
            }
        }
    }
    for (dim, bs) in buckets.iter().enumerate() {
        if e[dim] <= 0.0 {
            continue;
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

#[cfg(test)]
mod tests {
    use super::super::{dequantise_cos, oct_decode};
    use super::*;
    use crate::util::rng::rand;

    /// The parallel build gives the serial build's nodes, word for word.
    #[test]
    fn the_parallel_build_is_the_serial_build() {
        let items: Vec<Item> = (0..9000u32)
            .map(|i| {
                let r = |d: u32| rand(0x77, i, 0, d);
                let c = Vec3::new(r(0) * 40.0, r(1) * 4.0, r(2) * 40.0);
                let axis = DVec3::new(r(3) as f64 - 0.5, -1.0, r(4) as f64 - 0.5).normalize().as_vec3();
                Item { tri: i, centroid: c, lo: c - 0.1, hi: c + 0.1, axis, phi: 0.1 + r(5), two_sided: i % 7 == 0 }
            })
            .collect();
        let (mut a, mut b) = (items.clone(), items);
        let mut serial = Vec::new();
        build_into(&mut serial, &mut a, 0);
        let (parallel, _) = build_parallel(&mut b, 0, 3);
        assert_eq!(serial.len(), parallel.len());
        assert!(serial == parallel, "the parallel build differs");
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

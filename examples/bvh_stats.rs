//! Traversal statistics of a scene's BVH, binary (src/bvh.rs) and as the
//! sample pass reads it (4-wide, src/gpu/compact_bvh.rs; the order of
//! shaders/bvh.wgsl): interior steps and triangle tests per ray for camera
//! rays, cosine BSDF rays and shadow rays to a uniformly chosen emitter, and
//! the SIMD utilisation when 8 neighbouring pixels of a row share one loop
//! (llvmpipe). With SPLIT > 0 also the trees over triangle references
//! pre-split (early split clipping, Ernst & Greiner 2007): a reference is
//! halved at the middle of its box's longest axis, the triangle clipped to
//! each half, while that axis is longer than the scene's longest / SPLIT.
//! usage: bvh_stats SCENE.gltf [SIZE] [SPLIT]
use glam::{DVec3, Vec3};
use omis::bvh::Bvh;
use omis::gpu::compact_bvh::{compact_nodes, CompactNode};
use omis::scene::Scene;
use omis::util::geometry::{intersect_triangle, Aabb, Triangle};

/// The part of the polygon `poly` on one side of the plane x[axis] = pos
/// (below: x ≤ pos), Sutherland–Hodgman.
fn clip(poly: &[DVec3], axis: usize, pos: f64, below: bool) -> Vec<DVec3> {
    let inside = |p: DVec3| if below { p[axis] <= pos } else { p[axis] >= pos };
    let mut out = Vec::new();
    for (k, &a) in poly.iter().enumerate() {
        let b = poly[(k + 1) % poly.len()];
        if inside(a) {
            out.push(a);
        }
        if inside(a) != inside(b) {
            let t = (pos - a[axis]) / (b[axis] - a[axis]);
            out.push(a + (b - a) * t);
        }
    }
    out
}

fn bounds_of(poly: &[DVec3]) -> Aabb {
    let mut b = Aabb::EMPTY;
    for p in poly {
        b.grow(p.as_vec3());
    }
    b
}

/// Triangle references (triangle, clipped box), each box's longest axis at
/// most `max_len` (or not split further once the box is degenerate).
fn pre_split(tris: &[Triangle], max_len: f32) -> Vec<(usize, Aabb)> {
    let mut refs = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        let mut todo = vec![t.p.iter().map(|p| p.as_dvec3()).collect::<Vec<_>>()];
        while let Some(poly) = todo.pop() {
            let b = bounds_of(&poly);
            let ext = b.extent();
            let axis = ext.max_position();
            if ext[axis] <= max_len || poly.len() < 3 {
                refs.push((i, b));
                continue;
            }
            let mid = 0.5 * (b.min[axis] + b.max[axis]) as f64;
            for below in [true, false] {
                let part = clip(&poly, axis, mid, below);
                if part.len() >= 3 {
                    todo.push(part);
                }
            }
        }
    }
    refs
}

#[derive(Default, Clone, Copy)]
struct Count {
    steps: u64,
    tris: u64,
}

fn slab(min: [f32; 3], max: [f32; 3], o: DVec3, inv: DVec3, tmax: f64) -> Option<f64> {
    let lo = (Vec3::from(min).as_dvec3() - o) * inv;
    let hi = (Vec3::from(max).as_dvec3() - o) * inv;
    let t0 = lo.min(hi).max_element().max(0.0);
    let t1 = lo.max(hi).min_element().min(tmax);
    (t0 <= t1).then_some(t0)
}

fn trace(bvh: &Bvh, tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64, any: bool, c: &mut Count) -> Option<(f64, usize)> {
    let inv = DVec3::ONE / d;
    let mut best = None;
    let mut t_best = tmax;
    let mut stack = vec![];
    let mut node = 0usize;
    loop {
        let n = &bvh.nodes[node];
        if n.is_leaf() {
            for i in n.left_first..n.left_first + n.count {
                c.tris += 1;
                if let Some((t, _, _)) = intersect_triangle(&tris[i as usize], o, d, t_best) {
                    t_best = t;
                    best = Some((t, i as usize));
                    if any {
                        return best;
                    }
                }
            }
        } else {
            c.steps += 1;
            let (l, r) = (node + 1, n.left_first as usize);
            let tl = slab(bvh.nodes[l].min, bvh.nodes[l].max, o, inv, t_best);
            let tr = slab(bvh.nodes[r].min, bvh.nodes[r].max, o, inv, t_best);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a <= b { (l, r) } else { (r, l) };
                    stack.push(far);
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
                _ => {}
            }
        }
        match stack.pop() {
            Some(n) => node = n,
            None => return best,
        }
    }
}

/// The 4-wide traversal of shaders/bvh.wgsl: hit children near to far.
fn trace_wide(c: &[CompactNode], tris: &[Triangle], o: DVec3, d: DVec3, tmax: f64, any: bool, cnt: &mut Count) -> Option<(f64, usize)> {
    let inv = DVec3::ONE / d;
    let mut best = None;
    let mut t_best = tmax;
    let mut stack = vec![0usize];
    while let Some(w) = stack.pop() {
        let n = &c[w];
        if n.is_leaf() {
            for i in n.a[0]..n.a[0] + (n.b[0] >> 24) {
                cnt.tris += 1;
                if let Some((t, _, _)) = intersect_triangle(&tris[i as usize], o, d, t_best) {
                    t_best = t;
                    best = Some((t, i as usize));
                    if any {
                        return best;
                    }
                }
            }
            continue;
        }
        cnt.steps += 1;
        let mut hits: Vec<(f64, usize)> = (0..n.children())
            .filter_map(|k| {
                let (lo, hi) = n.child_box(k);
                slab(lo, hi, o, inv, t_best).map(|t| (t, n.a[0] as usize + k))
            })
            .collect();
        hits.sort_by(|a, b| b.0.total_cmp(&a.0));
        stack.extend(hits.iter().map(|h| h.1));
    }
    best
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let scene = Scene::load(Some(std::path::Path::new(&a[1])))?;
    let size: usize = a.get(2).map(|s| s.parse()).transpose()?.unwrap_or(64);
    let tris = &scene.triangles;
    let bvh = &scene.bvh;
    let cam = scene.camera;
    let right = cam.right();
    let th = (0.5 * cam.yfov as f64).tan();
    let emissive: Vec<usize> = (0..tris.len()).filter(|&i| scene.emitters.of_triangle[i].is_some()).collect();
    let wide = compact_nodes(bvh)?;
    println!("{} triangles, {} binary nodes (SAH {:.1}), {} 4-wide entries; {size}² camera rays", tris.len(), bvh.nodes.len(), bvh.sah_cost(), wide.len());
    let split: f32 = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0.0);
    // The pre-split trees: references' triangles copied in BVH order.
    let (bvh_s, wide_s, tris_s) = if split > 0.0 {
        let refs = pre_split(tris, scene.bounds().extent().max_element() / split);
        let (b, order) = Bvh::build_over(&refs.iter().map(|r| r.1).collect::<Vec<_>>());
        let t: Vec<Triangle> = order.iter().map(|&k| tris[refs[k as usize].0]).collect();
        println!("pre-split at 1/{split} of the scene: {} references, {} binary nodes (SAH {:.1})", refs.len(), b.nodes.len(), b.sah_cost());
        let w = compact_nodes(&b)?;
        (b, w, t)
    } else {
        (Bvh::default(), Vec::new(), Vec::new())
    };
    let trees: &[&str] = if split > 0.0 { &["binary", "4-wide", "binary, pre-split", "4-wide, pre-split"] } else { &["binary", "4-wide"] };
    for &tree in trees {
        let tris = if tree.ends_with("pre-split") { &tris_s } else { tris };
        let tr = |o: DVec3, d: DVec3, tmax: f64, any: bool, c: &mut Count| match tree {
            "binary" => trace(bvh, tris, o, d, tmax, any, c),
            "4-wide" => trace_wide(&wide, tris, o, d, tmax, any, c),
            "binary, pre-split" => trace(&bvh_s, tris, o, d, tmax, any, c),
            _ => trace_wide(&wide_s, tris, o, d, tmax, any, c),
        };
        let mut rng = 0x9e3779b9u64;
        let mut rnd = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        // [kind][pixel]
        let mut per = vec![vec![Count::default(); size * size]; 4];
        let eps = omis::util::geometry::ray_epsilon(&scene.bounds());
        for py in 0..size {
            for px in 0..size {
                let sx = ((px as f64 + 0.5) / size as f64) * 2.0 - 1.0;
                let sy = 1.0 - ((py as f64 + 0.5) / size as f64) * 2.0;
                let d = (cam.forward.as_dvec3() + right.as_dvec3() * sx * th + cam.up.as_dvec3() * sy * th).normalize();
                let o = cam.position.as_dvec3();
                let i = py * size + px;
                let Some((t, tri)) = tr(o, d, f64::INFINITY, false, &mut per[0][i]) else { continue };
                // The same ray with tmax already at its hit (as a test of
                // the previous sample's triangle would give it first).
                tr(o, d, t * (1.0 + 1e-6), false, &mut per[3][i]);
                let tt = &tris[tri];
                let mut n = tt.cross().as_dvec3().normalize();
                if n.dot(d) > 0.0 {
                    n = -n;
                }
                let x = o + d * t + n * eps;
                // Cosine direction about n.
                let (u1, u2) = (rnd(), rnd());
                let (r, phi) = (u1.sqrt(), 2.0 * std::f64::consts::PI * u2);
                let tng = if n.x.abs() > 0.5 { DVec3::Y.cross(n).normalize() } else { DVec3::X.cross(n).normalize() };
                let btg = n.cross(tng);
                let wi = tng * r * phi.cos() + btg * r * phi.sin() + n * (1.0 - u1).max(0.0).sqrt();
                tr(x, wi, f64::INFINITY, false, &mut per[1][i]);
                if !emissive.is_empty() {
                    let e = &scene.triangles[emissive[((rnd() * emissive.len() as f64) as usize).min(emissive.len() - 1)]];
                    let (mut b1, mut b2) = (rnd(), rnd());
                    if b1 + b2 > 1.0 {
                        (b1, b2) = (1.0 - b1, 1.0 - b2);
                    }
                    let y = e.p[0].as_dvec3() + (e.p[1] - e.p[0]).as_dvec3() * b1 + (e.p[2] - e.p[0]).as_dvec3() * b2;
                    if (y - x).dot(n) > 0.0 {
                        tr(x, y - x, 1.0 - 1e-3, true, &mut per[2][i]);
                    }
                }
            }
        }
        println!("{tree}:");
        for (k, name) in ["camera", "bsdf", "shadow", "camera, tmax at its hit"].iter().enumerate() {
            let v = &per[k];
            let (s, t): (u64, u64) = v.iter().fold((0, 0), |a, c| (a.0 + c.steps, a.1 + c.tris));
            // Rows of 8 lanes: the loop runs as long as its longest lane.
            let (mut ms, mut mt) = (0u64, 0u64);
            for row in v.chunks(8) {
                ms += row.iter().map(|c| c.steps).max().unwrap_or(0) * row.len() as u64;
                mt += row.iter().map(|c| c.tris).max().unwrap_or(0) * row.len() as u64;
            }
            let n = v.len() as f64;
            println!(
                "{name:>7}: {:.1} steps, {:.1} triangles per ray; 8 lanes busy {:.0} % (steps), {:.0} % (triangles)",
                s as f64 / n,
                t as f64 / n,
                100.0 * s as f64 / ms.max(1) as f64,
                100.0 * t as f64 / mt.max(1) as f64
            );
        }
        // The BSDF and shadow rays of a lane traced one after the other in
        // one loop: it runs as long as the lane with the most steps of both.
        let (mut apart, mut fused, mut work) = (0u64, 0u64, 0u64);
        for (b, l) in per[1].chunks(8).zip(per[2].chunks(8)) {
            apart += (b.iter().map(|c| c.steps).max().unwrap_or(0) + l.iter().map(|c| c.steps).max().unwrap_or(0)) * b.len() as u64;
            fused += b.iter().zip(l).map(|(x, y)| x.steps + y.steps).max().unwrap_or(0) * b.len() as u64;
            work += b.iter().zip(l).map(|(x, y)| x.steps + y.steps).sum::<u64>();
        }
        println!(
            "bsdf+shadow: loop steps per lane {:.1} apart, {:.1} in one loop; busy {:.0} % → {:.0} %",
            apart as f64 / per[1].len() as f64,
            fused as f64 / per[1].len() as f64,
            100.0 * work as f64 / apart.max(1) as f64,
            100.0 * work as f64 / fused.max(1) as f64
        );
    }
    Ok(())
}

//! Emitter triangles that overlap in one plane (issue 43): a lamp modelled
//! twice, z-fighting panels, an emissive decal on an emissive wall. Where
//! two emitters coincide, light sampling adds both (a shadow ray toward a
//! point of one never tests the other, which lies in the same plane) while
//! a BSDF ray sees the first surface it hits: the techniques estimate
//! different integrals there and the image depends on the method. The
//! loader finds such pairs and warns, naming them; such a scene renders
//! with the tie-break rule (the `coincident` kernel feature: every
//! technique sees the lower triangle index, traced through the BVH).
//!
//! Coplanar: normals alike (either orientation) and every vertex of one
//! within 1e-6 × (1 + |p|) of the other's plane. Overlapping: the
//! two triangles' interiors share area in that plane (touching along an
//! edge or at a corner does not count). Emissive triangles are grouped by
//! plane, then hashed into a 2D grid of their bounding boxes in it, so a
//! hall of a million lights on one ceiling costs a sort and a sweep.

use super::emitters::Emitters;
use crate::util::geometry::Triangle;
use glam::{DVec2, DVec3};
use std::collections::{BTreeSet, HashMap};

/// Pairs (a, b), a ≤ b, of emitters (indices into `Emitters::list`) with
/// coplanar triangles whose interiors overlap; a = b when one emitter's own
/// triangles overlap.
pub fn coplanar_overlaps(tris: &[Triangle], emitters: &Emitters) -> Vec<(u32, u32)> {
    // (plane key, emitter, triangle, unit normal, offset)
    let mut items: Vec<([i64; 3], u32, usize, DVec3, f64)> = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        let Some(e) = emitters.of_triangle.get(i).copied().flatten() else { continue };
        let n = t.cross().as_dvec3().normalize_or_zero();
        if n == DVec3::ZERO {
            continue;
        }
        // One orientation per plane: the first non-zero component positive.
        let n = if n.x < -1e-9 || (n.x.abs() <= 1e-9 && (n.y < -1e-9 || (n.y.abs() <= 1e-9 && n.z < 0.0))) { -n } else { n };
        let key = [(n.x * 1e3).round() as i64, (n.y * 1e3).round() as i64, (n.z * 1e3).round() as i64];
        items.push((key, e, i, n, n.dot(t.p[0].as_dvec3())));
    }
    items.sort_by(|a, b| a.0.cmp(&b.0).then(a.4.total_cmp(&b.4)));
    let mut pairs = BTreeSet::new();
    let mut start = 0;
    while start < items.len() {
        // A run of one normal key whose offsets stay within the tolerance of
        // their neighbours: one plane (candidates; each pair is tested exactly).
        let mut end = start + 1;
        while end < items.len() && items[end].0 == items[start].0 && (items[end].4 - items[end - 1].4).abs() <= tolerance(items[end].4) {
            end += 1;
        }
        if end - start > 1 {
            overlaps_in_plane(tris, &items[start..end], &mut pairs);
        }
        start = end;
    }
    pairs.into_iter().collect()
}

/// How far off a plane a point still lies in it: about 8 f32 ulps of its
/// coordinates (what f32 cannot tell apart; 3 µm at 2 m, 1 mm at 1 km).
fn tolerance(offset: f64) -> f64 {
    1e-6 * (1.0 + offset.abs())
}

/// The overlapping pairs among triangles of one plane, by a 2D grid.
fn overlaps_in_plane(tris: &[Triangle], items: &[([i64; 3], u32, usize, DVec3, f64)], pairs: &mut BTreeSet<(u32, u32)>) {
    let n = items[0].3;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let flat: Vec<[DVec2; 3]> = items.iter().map(|it| tris[it.2].p.map(|p| DVec2::new(p.as_dvec3().dot(u), p.as_dvec3().dot(v)))).collect();
    let boxes: Vec<(DVec2, DVec2)> = flat.iter().map(|f| (f[0].min(f[1]).min(f[2]), f[0].max(f[1]).max(f[2]))).collect();
    // Cells about the size of the largest triangle's box (a few per cell).
    let size = boxes.iter().map(|b| (b.1 - b.0).max_element()).fold(0.0, f64::max).max(1e-9);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, b) in boxes.iter().enumerate() {
        let (x0, y0) = ((b.0.x / size).floor() as i64, (b.0.y / size).floor() as i64);
        let (x1, y1) = ((b.1.x / size).floor() as i64, (b.1.y / size).floor() as i64);
        for x in x0..=x1 {
            for y in y0..=y1 {
                grid.entry((x, y)).or_default().push(k);
            }
        }
    }
    for cell in grid.values() {
        for (a, &i) in cell.iter().enumerate() {
            for &j in &cell[a + 1..] {
                let (ei, ej) = (items[i].1, items[j].1);
                let pair = (ei.min(ej), ei.max(ej));
                if pairs.contains(&pair) || !coplanar(tris, items[i].2, items[j].2) {
                    continue;
                }
                let (bi, bj) = (boxes[i], boxes[j]);
                if bi.1.x <= bj.0.x || bj.1.x <= bi.0.x || bi.1.y <= bj.0.y || bj.1.y <= bi.0.y {
                    continue;
                }
                if interiors_overlap(&flat[i], &flat[j]) {
                    pairs.insert(pair);
                }
            }
        }
    }
}

/// Every vertex of each triangle within the tolerance of the other's plane.
fn coplanar(tris: &[Triangle], a: usize, b: usize) -> bool {
    let on = |t: &Triangle, o: &Triangle| {
        let n = t.cross().as_dvec3().normalize();
        let p0 = t.p[0].as_dvec3();
        o.p.iter().all(|p| {
            let p = p.as_dvec3();
            (p - p0).dot(n).abs() <= tolerance(p.length())
        })
    };
    on(&tris[a], &tris[b]) && on(&tris[b], &tris[a])
}

/// Whether two 2D triangles share area: no edge normal of either separates
/// them, with a margin of 1e-9 of their size so that touching is not overlap.
fn interiors_overlap(a: &[DVec2; 3], b: &[DVec2; 3]) -> bool {
    let scale = a.iter().chain(b.iter()).map(|p| p.abs().max_element()).fold(0.0, f64::max).max(1e-30);
    let margin = 1e-9 * scale;
    let separates = |t: &[DVec2; 3], o: &[DVec2; 3]| {
        (0..3).any(|k| {
            let e = t[(k + 1) % 3] - t[k];
            let axis = DVec2::new(-e.y, e.x);
            let proj = |p: &DVec2| p.dot(axis);
            let (t0, t1) = t.iter().map(proj).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
            let (o0, o1) = o.iter().map(proj).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
            let m = margin * axis.length();
            t1 <= o0 + m || o1 <= t0 + m
        })
    };
    !separates(a, b) && !separates(b, a)
}

/// The loader's warning for `pairs` (None when there are none).
pub fn warning(pairs: &[(u32, u32)]) -> Option<String> {
    let first = pairs.first()?;
    let named = |(a, b): (u32, u32)| if a == b { format!("emitter {a} with itself") } else { format!("emitters {a} and {b}") };
    let more = if pairs.len() > 1 { format!(" (and {} more pair(s))", pairs.len() - 1) } else { String::new() };
    Some(format!(
        "{}{more} overlap in one plane: where they overlap every technique sees the lower triangle index, traced through the BVH (a forced --tracing kernel or ray-query has no such rule: there light sampling adds both, BSDF sampling sees one)",
        named(*first)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Material, Scene};
    use glam::{Vec2, Vec3, Vec4};

    fn square(c: Vec3, half: f32, prim: u32, material: u32) -> Vec<Triangle> {
        let p = |dx: f32, dz: f32| c + Vec3::new(dx * half, 0.0, dz * half);
        let (a, b, cc, d) = (p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0));
        let t = |p: [Vec3; 3]| Triangle { p, uv: [Vec2::ZERO; 3], material, prim, normals: None, tangents: None };
        vec![t([a, cc, b]), t([a, d, cc])]
    }

    fn pairs_of(squares: &[(Vec3, f32)]) -> Vec<(u32, u32)> {
        let floor = Material { base_color: Vec4::splat(0.5), ..Material::default() };
        let light = Material { base_color: Vec4::ZERO, emissive: Vec3::ONE, ..Material::default() };
        let mut tris = square(Vec3::ZERO, 5.0, 0, 0);
        for (k, (c, h)) in squares.iter().enumerate() {
            tris.extend(square(*c, *h, 1 + k as u32, 1));
        }
        let s = Scene::new("overlap".into(), tris, vec![floor, light], vec![], None, vec![]).unwrap();
        coplanar_overlaps(&s.triangles, &s.emitters)
    }

    #[test]
    fn finds_coplanar_overlaps_and_nothing_else() {
        let y = Vec3::new(0.0, 2.0, 0.0);
        // An exact duplicate, a half overlap, a small one inside a big one.
        assert_eq!(pairs_of(&[(y, 0.1), (y, 0.1)]).len(), 1);
        assert_eq!(pairs_of(&[(y, 0.1), (y + Vec3::new(0.1, 0.0, 0.0), 0.1)]).len(), 1);
        assert_eq!(pairs_of(&[(y, 0.5), (y + Vec3::new(0.1, 0.0, 0.1), 0.05)]).len(), 1);
        // Far from the origin too.
        let far = Vec3::new(1000.0, 1000.0, 1000.0);
        assert_eq!(pairs_of(&[(far, 0.1), (far + Vec3::new(0.05, 0.0, 0.0), 0.1)]).len(), 1);
        // Touching along an edge, 1 mm apart, side by side: none.
        assert!(pairs_of(&[(y, 0.1), (y + Vec3::new(0.2, 0.0, 0.0), 0.1)]).is_empty());
        assert!(pairs_of(&[(y, 0.1), (y + Vec3::new(0.0, 0.001, 0.0), 0.1)]).is_empty());
        assert!(pairs_of(&[(y, 0.1), (y + Vec3::new(0.5, 0.0, 0.0), 0.1)]).is_empty());
        // One emitter's two triangles share an edge: no overlap with itself.
        assert!(pairs_of(&[(y, 0.1)]).is_empty());
        assert!(coplanar_overlaps(&Scene::cornell().triangles, &Scene::cornell().emitters).is_empty());
        let w = warning(&[(0, 1), (2, 3)]).unwrap();
        assert!(w.starts_with("emitters 0 and 1 (and 1 more pair(s)) overlap in one plane"), "{w}");
    }
}

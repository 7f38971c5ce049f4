//! Shading normals: the interpolated (and normal-mapped) vertex normal at a
//! hit. Twin of shaders/normals.wgsl.

use super::geometry::{Triangle, POINT_ERROR_REL};
use glam::{DVec3, Vec2, Vec3};

/// The shading normal at barycentric `bary` of `t`, seen from `wo` on the
/// side of `ng` (the geometric normal turned toward `wo`). The
/// interpolated vertex normal N — with a
/// normal map (`map`: the texel's RGB and the material's `scale`), the
/// tangent-space normal m = (2·rgb − 1) × (scale, scale, 1) in the frame
/// (T, B = w N × T, N), T the interpolated tangent made orthogonal to N —
/// turned to ng's side; the geometric normal where there are no vertex
/// normals, where the interpolation vanishes, or where `wo` lies below the
/// shading hemisphere (silhouettes of coarse meshes: shading there with the
/// vertex normal would be black). Directions below the geometric surface
/// are failed samples whatever the shading normal says
/// (`reference::Shading`): no light passes through surfaces.
pub fn shading_normal(t: &Triangle, bary: Vec2, ng: DVec3, wo: DVec3, map: Option<(Vec3, f32)>) -> DVec3 {
    let Some(n) = t.normals else { return ng };
    let b = bary.as_dvec2();
    let w = [1.0 - b.x - b.y, b.x, b.y];
    let mut ns = n[0].as_dvec3() * w[0] + n[1].as_dvec3() * w[1] + n[2].as_dvec3() * w[2];
    if let (Some(tg), Some((rgb, scale))) = (t.tangents, map) {
        let nn = ns.normalize_or_zero();
        let tt = tg[0].truncate().as_dvec3() * w[0] + tg[1].truncate().as_dvec3() * w[1] + tg[2].truncate().as_dvec3() * w[2];
        let tt = (tt - nn * nn.dot(tt)).normalize_or_zero();
        let bb = nn.cross(tt) * tg[0].w as f64;
        let m = (rgb.as_dvec3() * 2.0 - DVec3::ONE) * DVec3::new(scale as f64, scale as f64, 1.0);
        if tt != DVec3::ZERO {
            ns = tt * m.x + bb * m.y + nn * m.z;
        }
    }
    let len = ns.length();
    if !(len > 1e-12) || !len.is_finite() {
        return ng;
    }
    let ns = if ns.dot(ng) < 0.0 { -ns / len } else { ns / len };
    if ns.dot(wo) <= 0.0 {
        ng
    } else {
        ns
    }
}

/// Hanika's shadow-terminator offset ("Hacking the shadow terminator", Ray
/// Tracing Gems II, 2021) of the point at barycentric `bary` of `t`: the
/// point projected up onto each vertex's tangent plane (where it lies below
/// it; never down), the projections interpolated — Σ wᵢ max(0, (pᵢ − x)·nᵢ) nᵢ,
/// the vertex normals turned to `ng`'s side as the shading normal is. On a
/// coarse convex mesh the point moves toward the smooth surface the normals
/// describe, so rays toward light the shading normal sees clear the facet
/// and its neighbours; zero on flat triangles and in concave corners.
/// pᵢ − x from the edges (no cancellation far from the origin). Twin of
/// `terminator_lift` in shaders/normals.wgsl.
pub fn terminator_lift(t: &Triangle, bary: Vec2, ng: DVec3) -> DVec3 {
    let Some(n) = t.normals else { return DVec3::ZERO };
    let (u, v) = (bary.x as f64, bary.y as f64);
    let (e1, e2) = ((t.p[1] - t.p[0]).as_dvec3(), (t.p[2] - t.p[0]).as_dvec3());
    let w = [1.0 - u - v, u, v];
    let to_vertex = [-(e1 * u + e2 * v), e1 * (1.0 - u) - e2 * v, e2 * (1.0 - v) - e1 * u];
    let n = n.map(|n| n.as_dvec3());
    let side = if (n[0] * w[0] + n[1] * w[1] + n[2] * w[2]).dot(ng) < 0.0 { -1.0 } else { 1.0 };
    (0..3).map(|i| n[i] * (side * w[i] * (side * to_vertex[i].dot(n[i])).max(0.0))).sum()
}

/// The lift below which a point is not lifted: twice the float error of
/// `terminator_lift` along `ng` (relative to the edges it is computed
/// from), so that vertex normals equal to the face normal up to rounding
/// change nothing. Twin of `shading_at`'s floor in shaders/sample_pass.wgsl.
pub fn lift_floor(t: &Triangle, ng: DVec3) -> f64 {
    let (e1, e2) = ((t.p[1] - t.p[0]).abs().as_dvec3(), (t.p[2] - t.p[0]).abs().as_dvec3());
    2.0 * POINT_ERROR_REL * ng.abs().dot(e1 + e2)
}

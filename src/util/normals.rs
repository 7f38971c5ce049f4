//! Shading normals: the interpolated (and normal-mapped) vertex normal at a
//! hit. Twin of shaders/normals.wgsl.

use super::geometry::Triangle;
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

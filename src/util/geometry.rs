//! Geometry: world-space triangles, axis-aligned boxes, the ray offset and the
//! ray–triangle test both integrators share (`shaders/common.wgsl` and
//! `shaders/bvh.wgsl` are its WGSL twins).

use glam::{DVec3, Vec2, Vec3, Vec4};

/// One world-space triangle. `p` is counter-clockwise seen from the front.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
    pub uv: [Vec2; 3],
    pub material: u32,
    /// The mesh primitive instance it came from: an emitter is the group of
    /// emissive triangles of one primitive instance.
    pub prim: u32,
    /// Unit world-space vertex normals (glTF `NORMAL`) for shading; `None`:
    /// flat, the geometric normal.
    pub normals: Option<[Vec3; 3]>,
    /// Unit world-space vertex tangents and their handedness w = ±1 (glTF
    /// `TANGENT`, or generated), where the material has a normal map.
    pub tangents: Option<[Vec4; 3]>,
}

impl Triangle {
    /// Unnormalised geometric normal; its length is twice the area.
    pub fn cross(&self) -> Vec3 {
        (self.p[1] - self.p[0]).cross(self.p[2] - self.p[0])
    }
    pub fn area(&self) -> f32 {
        0.5 * self.cross().length()
    }
    pub fn centroid(&self) -> Vec3 {
        (self.p[0] + self.p[1] + self.p[2]) / 3.0
    }
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }
    pub fn extent(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
    /// Half the surface area (the SAH only needs ratios).
    pub fn half_area(&self) -> f32 {
        let e = self.extent();
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

pub fn interpolate_uv(t: &Triangle, bary: Vec2) -> Vec2 {
    t.uv[0] * (1.0 - bary.x - bary.y) + t.uv[1] * bary.x + t.uv[2] * bary.y
}

pub fn bounds_of(tris: &[Triangle]) -> Aabb {
    let mut b = Aabb::EMPTY;
    for t in tris {
        for p in t.p {
            b.grow(p);
        }
    }
    b
}

/// The offset of rays traced by ray queries (shaders/sample_pass.wgsl's
/// `shading_at`), whose intersection test (the driver's) neither skips the
/// triangle a ray leaves nor has a known error: this × the largest
/// component of |p0| + |e1| + |e2| (after Wächter & Binder, Ray Tracing Gems
/// ch. 6), which bounds the error of a Möller–Trumbore t for a ray starting
/// on the plane.
pub const RAY_OFFSET_REL: f64 = 16.0 * f32::EPSILON as f64;

/// The float error of a hit point, relative: the point p0 + e1·u + e2·v
/// (u, v in [0, 1], f32 on the GPU) takes at most four roundings, each at
/// most half an f32 epsilon of a partial sum no larger than |p0| + |e1| +
/// |e2|; twice that for margin (`point_error`).
pub const POINT_ERROR_REL: f64 = 4.0 * f32::EPSILON as f64;

/// A bound on the float error of each coordinate of a point of triangle
/// `t` computed as p0 + e1·u + e2·v in f32 (`POINT_ERROR_REL` × |p0| +
/// |e1| + |e2|), exactly 0 where both edges have a zero component: then the
/// coordinate is p0's, with no rounding at all (x + 0·u = x), so a point of
/// a plane parallel to two axes lies exactly on it, however far from the
/// origin (twin of `shading_at` in shaders/sample_pass.wgsl).
pub fn point_error(t: &Triangle) -> DVec3 {
    let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
    let m = (t.p[0].abs() + e1.abs() + e2.abs()).as_dvec3() * POINT_ERROR_REL;
    DVec3::select(e1.cmpne(Vec3::ZERO) | e2.cmpne(Vec3::ZERO), m, DVec3::ZERO)
}

/// How far a ray leaving a point of triangle `t` starts off its plane,
/// along its unit geometric normal `ng`: the point's float error
/// (`point_error`) projected on the normal (pbrt-v4's `OffsetRayOrigin`),
/// so that the origin is on ng's side of the plane. It depends on the
/// coordinates, not on the triangle's size: a BSDF ray from a 40 m ceiling
/// starts where a light sample's f is computed, and light a millimetre
/// away is seen from there (issue 43: an offset of 16 ε × (|p0| + |e1| +
/// |e2|), 0.24 mm on a 40 m triangle, made the BSDF technique 2.7 % dark
/// at 1 cm). The triangle a ray leaves is never hit by it (traces skip
/// it: a plane is crossed once), so the intersection test's own error,
/// which grows with the triangle's size, needs no offset.
pub fn ray_offset(t: &Triangle, ng: DVec3) -> f64 {
    ng.abs().dot(point_error(t))
}

/// Ray offset of the scene-wide tests, relative to the scene's size (the
/// area training of `LightSelection::train`).
pub fn ray_epsilon(bounds: &Aabb) -> f64 {
    let b = bounds;
    1e-4 * (b.min.abs().max(b.max.abs()).max_element() as f64).max(b.extent().max_element() as f64).max(1e-3)
}

/// Möller–Trumbore, two-sided. Returns (t, u, v) with t ∈ (0, tmax).
pub fn intersect_triangle(tri: &Triangle, o: DVec3, d: DVec3, tmax: f64) -> Option<(f64, f64, f64)> {
    let p0 = tri.p[0].as_dvec3();
    let e1 = tri.p[1].as_dvec3() - p0;
    let e2 = tri.p[2].as_dvec3() - p0;
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let tv = o - p0;
    let u = tv.dot(pv) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv_det;
    if t > 0.0 && t < tmax {
        Some((t, u, v))
    } else {
        None
    }
}

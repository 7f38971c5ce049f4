//! Pinhole camera with glTF conventions: looks down its local −Z, +Y is up.

use crate::util::geometry::Aabb;
use glam::{Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    /// Unit viewing direction.
    pub forward: Vec3,
    /// Unit up vector, orthogonal to `forward`.
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub yfov: f32,
    /// The camera's own aspect ratio (width / height), when the file gives one.
    pub aspect: Option<f32>,
}

impl Camera {
    /// A camera from a glTF node's world matrix.
    pub fn from_world(world: Mat4, yfov: f32, aspect: Option<f32>) -> Camera {
        let position = world.transform_point3(Vec3::ZERO);
        let forward = world.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z);
        let up0 = world.transform_vector3(Vec3::Y);
        let right = forward.cross(up0).normalize_or(Vec3::X);
        let up = right.cross(forward).normalize_or(Vec3::Y);
        Camera { position, forward, up, yfov, aspect }
    }

    /// Frames `bounds` from the +Z side, slightly above, like a glTF viewer.
    pub fn framing(bounds: &Aabb) -> Camera {
        let c = bounds.center();
        let radius = (0.5 * bounds.extent().length()).max(1e-3);
        let yfov = 45f32.to_radians();
        let dist = radius / (0.5 * yfov).sin() * 1.05;
        let dir = Vec3::new(0.0, 0.25, 1.0).normalize();
        let position = c + dir * dist;
        let forward = (c - position).normalize();
        let right = forward.cross(Vec3::Y).normalize();
        let up = right.cross(forward).normalize();
        Camera { position, forward, up, yfov, aspect: None }
    }

    pub fn right(&self) -> Vec3 {
        self.forward.cross(self.up).normalize()
    }

    /// Image size for a requested height: the camera's aspect, height 256 by default.
    pub fn image_size(&self, width: Option<u32>, height: Option<u32>) -> (u32, u32) {
        let aspect = self.aspect.unwrap_or(1.0).clamp(0.05, 20.0);
        match (width, height) {
            (Some(w), Some(h)) => (w, h),
            (Some(w), None) => (w, ((w as f32 / aspect).round() as u32).max(1)),
            (None, Some(h)) => (((h as f32 * aspect).round() as u32).max(1), h),
            (None, None) => (((256.0 * aspect).round() as u32).max(1), 256),
        }
    }
}

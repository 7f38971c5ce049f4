//! The viewer's orbit camera.

use crate::scene::{Camera, Scene};
use glam::{Quat, Vec3};

/// Orbit camera: yaw/pitch about the initial camera's up/right, a target and a distance.
#[derive(Clone, Copy, Debug)]
pub struct Orbit {
    pub initial: Camera,
    pub target: Vec3,
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
}

impl Orbit {
    pub fn new(c: Camera, scene: &Scene) -> Orbit {
        let b = scene.bounds();
        let d = (b.center() - c.position).dot(c.forward).max(1e-3);
        Orbit { initial: c, target: c.position + c.forward * d, distance: d, yaw: 0.0, pitch: 0.0 }
    }
    pub fn camera(&self) -> Camera {
        let c = self.initial;
        let q = Quat::from_axis_angle(c.up, self.yaw) * Quat::from_axis_angle(c.right(), self.pitch);
        let forward = (q * c.forward).normalize();
        let up = (q * c.up).normalize();
        Camera { position: self.target - forward * self.distance, forward, up, ..c }
    }
    pub fn moved(&self) -> bool {
        self.camera() != self.initial
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_keeps_the_target_and_distance() {
        let scene = Scene::cornell();
        let mut o = Orbit::new(scene.camera, &scene);
        assert!(!o.moved());
        let c0 = o.camera();
        assert!((c0.position - scene.camera.position).length() < 1e-4);
        o.yaw = 0.7;
        o.pitch = -0.3;
        let c = o.camera();
        assert!(o.moved());
        // Still looking at the target from the same distance, with an orthonormal frame.
        assert!(((o.target - c.position).length() - o.distance).abs() < 1e-3 * o.distance);
        assert!((c.forward - (o.target - c.position).normalize()).length() < 1e-4);
        assert!(c.forward.dot(c.up).abs() < 1e-5 && (c.up.length() - 1.0).abs() < 1e-5);
        // Yaw turns about the initial up: the height along it is unchanged at pitch 0.
        o.pitch = 0.0;
        let c = o.camera();
        assert!((c.position.dot(c0.up) - c0.position.dot(c0.up)).abs() < 1e-3);
    }
}

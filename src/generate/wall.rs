//! The wall scene of the allocation tests (issue 47): a floor under a white
//! sky, lit also by a small bright light that a wall at x = 0 hides from
//! the floor's x < 0 half, so light sampling is useless in half the image
//! and BSDF sampling alone serves the uniform sky.

use crate::scene::{Camera, Environment, Material, Scene};

/// A floor lit by a white sky everywhere and by a small bright light
/// that a wall at x = 0 hides from the floor's x < 0 half.
pub fn scene() -> Scene {
    use crate::util::geometry::Triangle;
    use glam::{Vec2, Vec3, Vec4};
    let tri = |p: [Vec3; 3], material: u32, prim: u32, front: Vec3| {
        let flip = (p[1] - p[0]).cross(p[2] - p[0]).dot(front) < 0.0;
        let p = if flip { [p[0], p[2], p[1]] } else { p };
        Triangle { p, uv: [Vec2::ZERO; 3], material, prim, normals: None, tangents: None }
    };
    let quad = |a: Vec3, b: Vec3, c: Vec3, d: Vec3, material: u32, prim: u32, front: Vec3| {
        [tri([a, b, c], material, prim, front), tri([a, c, d], material, prim, front)]
    };
    let v = Vec3::new;
    let mut tris = Vec::new();
    tris.extend(quad(v(-2.0, 0.0, -2.0), v(2.0, 0.0, -2.0), v(2.0, 0.0, 2.0), v(-2.0, 0.0, 2.0), 0, 0, Vec3::Y));
    // The wall, both sides, up to y = 1.
    tris.extend(quad(v(0.0, 0.0, -2.0), v(0.0, 1.0, -2.0), v(0.0, 1.0, 2.0), v(0.0, 0.0, 2.0), 1, 1, Vec3::X));
    tris.extend(quad(v(0.0, 0.0, -2.0), v(0.0, 1.0, -2.0), v(0.0, 1.0, 2.0), v(0.0, 0.0, 2.0), 1, 2, -Vec3::X));
    // The light at x = 0.6, 0.3 up, facing the floor.
    tris.extend(quad(v(0.5, 0.3, -0.1), v(0.7, 0.3, -0.1), v(0.7, 0.3, 0.1), v(0.5, 0.3, 0.1), 2, 3, -Vec3::Y));
    let diffuse = Material { base_color: Vec4::new(0.8, 0.8, 0.8, 1.0), metallic: 0.0, specular: 0.0, ..Material::default() };
    let light = Material { emissive: Vec3::splat(40.0), ..diffuse };
    let eye = v(0.0, 4.0, 3.0);
    let forward = (v(0.0, 0.0, 0.0) - eye).normalize();
    let up = forward.cross(Vec3::Y).normalize().cross(forward);
    let camera = Camera { position: eye, forward, up, yfov: 0.9, aspect: None };
    let scene = Scene::new("wall".into(), tris, vec![diffuse, diffuse, light], vec![], Some(camera), vec![]).unwrap();
    scene.with_environment(Environment::uniform_white(1.0, 0.0).unwrap())
}

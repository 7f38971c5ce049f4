//! Scene representation shared by the GPU renderer and the CPU reference.
//!
//! Everything is flattened to world-space triangles: glTF node hierarchies,
//! instancing and negative scales are resolved at load time so that both
//! integrators see exactly the same geometry. Winding is normalised so that the
//! counter-clockwise side (glTF's front face) is the side of
//! `cross(p1 - p0, p2 - p0)`.

mod camera;
pub mod cornell;
pub mod many_lights;
mod emitters;
mod gltf_load;
pub mod selection;
pub mod stress;
pub mod material;
mod texture;

pub use camera::Camera;
pub use emitters::{AliasTable, Emitter, Emitters, NO_EMITTER};
pub use selection::{Grid, LightSelection};
pub use gltf_load::{load_gltf_file, load_gltf_slice};
pub use material::Material;
pub use texture::Texture;

use crate::bvh::Bvh;
use anyhow::{bail, Result};
use glam::{Vec2, Vec3};

/// One world-space triangle. `p` is counter-clockwise seen from the front.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
    pub uv: [Vec2; 3],
    pub material: u32,
    /// The mesh primitive instance it came from: an emitter is the group of
    /// emissive triangles of one primitive instance.
    pub prim: u32,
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
        if self.is_empty() { Vec3::ZERO } else { self.max - self.min }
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

/// A loaded scene: triangles, materials, textures, camera and the emitter table.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Triangles in BVH order.
    pub triangles: Vec<Triangle>,
    pub bvh: Bvh,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub camera: Camera,
    pub emitters: Emitters,
    /// Emitter-selection distributions (power, uniform, trained, NoMax).
    pub selection: LightSelection,
    /// Non-fatal problems found while loading (unsupported extensions, ...).
    pub warnings: Vec<String>,
    /// A short name for reports ("cornell", file stem, ...).
    pub name: String,
}

impl Scene {
    /// Assemble a scene, dropping degenerate triangles and rejecting non-finite
    /// input. `camera` of `None` frames the scene's bounds.
    pub fn new(
        name: String,
        mut triangles: Vec<Triangle>,
        materials: Vec<Material>,
        textures: Vec<Texture>,
        camera: Option<Camera>,
        mut warnings: Vec<String>,
    ) -> Result<Scene> {
        if materials.is_empty() {
            bail!("scene has no materials");
        }
        for (i, t) in triangles.iter().enumerate() {
            if !t.p.iter().all(|p| p.is_finite()) {
                bail!("triangle {i} has a non-finite (NaN or Inf) vertex position");
            }
            if !t.uv.iter().all(|p| p.is_finite()) {
                bail!("triangle {i} has a non-finite texture coordinate");
            }
            if t.material as usize >= materials.len() {
                bail!("triangle {i} refers to material {} of {}", t.material, materials.len());
            }
        }
        let before = triangles.len();
        triangles.retain(|t| {
            let c = t.cross();
            c.length_squared() > 0.0 && c.is_finite()
        });
        let dropped = before - triangles.len();
        if dropped > 0 {
            warnings.push(format!("dropped {dropped} degenerate (zero-area) triangle(s)"));
        }
        if triangles.is_empty() {
            bail!("scene has no (non-degenerate) triangles");
        }
        let (bvh, order) = Bvh::build(&triangles);
        let triangles: Vec<Triangle> = order.iter().map(|&i| triangles[i as usize]).collect();
        let bounds = bounds_of(&triangles);
        let camera = camera.unwrap_or_else(|| Camera::framing(&bounds));
        let emitters = Emitters::build(&triangles, &materials, &textures);
        if emitters.is_empty() {
            warnings.push("scene has no emitters: direct illumination is black".into());
        }
        let selection = LightSelection { grid: Grid::over(&bounds), dists: Vec::new() };
        let mut scene = Scene { triangles, bvh, materials, textures, camera, emitters, selection, warnings, name };
        scene.selection = LightSelection::train(&scene);
        Ok(scene)
    }

    /// FNV-1a 64 of everything that determines an image: geometry, materials,
    /// textures, camera (accumulator files refuse to merge across scenes).
    pub fn content_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf29ce484222325;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h ^= b as u64;
                h = h.wrapping_mul(0x100000001b3);
            }
        };
        for t in &self.triangles {
            for p in t.p {
                eat(bytemuck::bytes_of(&p.to_array()));
            }
            for u in t.uv {
                eat(bytemuck::bytes_of(&u.to_array()));
            }
            eat(&t.material.to_le_bytes());
        }
        for m in &self.materials {
            eat(bytemuck::bytes_of(&m.base_color.to_array()));
            eat(bytemuck::bytes_of(&[m.metallic, m.roughness, m.specular]));
            eat(bytemuck::bytes_of(&m.emissive.to_array()));
            eat(&[m.double_sided as u8]);
            for t in [m.base_color_tex, m.metallic_roughness_tex, m.emissive_tex] {
                eat(&t.map_or(u32::MAX, |x| x).to_le_bytes());
            }
        }
        for t in &self.textures {
            eat(&t.width.to_le_bytes());
            eat(&t.height.to_le_bytes());
            eat(&[t.srgb as u8]);
            eat(bytemuck::cast_slice(&t.texels));
        }
        let c = &self.camera;
        eat(bytemuck::bytes_of(&[c.position.to_array(), c.forward.to_array(), c.up.to_array()]));
        eat(&c.yfov.to_le_bytes());
        h
    }

    pub fn bounds(&self) -> Aabb {
        bounds_of(&self.triangles)
    }

    /// The bundled many-light corridor (assets/many-lights.gltf).
    pub fn many_lights() -> Scene {
        load_gltf_slice(cornell::MANY_LIGHTS_GLTF.as_bytes(), "many-lights").expect("embedded many-light scene loads")
    }

    /// The glossy Cornell box (assets/cornell-glossy.gltf).
    pub fn cornell_glossy() -> Scene {
        load_gltf_slice(cornell::CORNELL_GLOSSY_GLTF.as_bytes(), "cornell-glossy").expect("embedded glossy Cornell box loads")
    }

    /// The embedded Cornell box (assets/cornell.gltf).
    pub fn cornell() -> Scene {
        load_gltf_slice(cornell::CORNELL_GLTF.as_bytes(), "cornell").expect("embedded Cornell box loads")
    }

    /// Emitted radiance of triangle `tri` at barycentric `uv`, seen from its
    /// front (`front == true`) or back.
    pub fn emission(&self, tri: usize, bary: Vec2, front: bool) -> Vec3 {
        let t = &self.triangles[tri];
        let m = &self.materials[t.material as usize];
        if m.emissive == Vec3::ZERO || !(front || m.double_sided) {
            return Vec3::ZERO;
        }
        let uv = interpolate_uv(t, bary);
        m.emission(uv, &self.textures)
    }
}

pub fn interpolate_uv(t: &Triangle, bary: Vec2) -> Vec2 {
    t.uv[0] * (1.0 - bary.x - bary.y) + t.uv[1] * bary.x + t.uv[2] * bary.y
}

fn bounds_of(tris: &[Triangle]) -> Aabb {
    let mut b = Aabb::EMPTY;
    for t in tris {
        for p in t.p {
            b.grow(p);
        }
    }
    b
}

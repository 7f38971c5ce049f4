//! The scene every integrator reads: world-space triangles in BVH order,
//! materials, textures, the camera and the emitter table.

use super::camera::Camera;
use super::emitters::Emitters;
use super::env::Environment;
use super::material::Material;
use super::punctual::{PunctualKind, PunctualLight};
use super::texture::Texture;
use crate::bvh::Bvh;
use crate::util::geometry::{bounds_of, interpolate_uv, Aabb, Triangle};
use crate::util::hash::Fnv1a;
use anyhow::{bail, Result};
use glam::{Vec2, Vec3};

/// A loaded scene: triangles, materials, textures, camera, the emitter table
/// and optionally an environment map.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Triangles in BVH order.
    pub triangles: Vec<Triangle>,
    pub bvh: Bvh,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub camera: Camera,
    pub emitters: Emitters,
    /// Non-fatal problems found while loading (unsupported extensions, ...).
    pub warnings: Vec<String>,
    /// A short name for reports ("cornell", file stem, ...).
    pub name: String,
    /// Radiance from infinitely far away, where rays leave the scene.
    pub environment: Option<Environment>,
    /// Point, spot and directional lights (glTF `KHR_lights_punctual`).
    pub punctual: Vec<PunctualLight>,
    /// Pairs of emitters that overlap in one plane (`emitter_overlap`):
    /// then a light sample counts only where its emitter is the first
    /// surface toward it, coincident surfaces decided by the lower
    /// triangle index, as BSDF rays decide them (the `coincident` feature).
    pub overlapping_emitters: Vec<(u32, u32)>,
    /// The files the scene was read from (the glTF, its external buffers
    /// and images, the environment map): what a command must not write over.
    pub sources: Vec<std::path::PathBuf>,
}

/// Radiance above which the GPU's f32 sums may overflow (a warning).
const MAX_SAFE_RADIANCE: f32 = 1e30;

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
        // f32 sums: b = Σ f S W holds f times a pdf's inverse, so radiance
        // near f32's range overflows to ±inf, and such pixels come out 0.
        if let Some((i, m)) = materials.iter().enumerate().find(|(_, m)| m.emissive.max_element() > MAX_SAFE_RADIANCE) {
            warnings.push(format!(
                "material {i}'s emission {:.3e} is beyond {MAX_SAFE_RADIANCE:.0e}: the f32 sums overflow where it is seen or sampled, and those pixels come out 0 (scale the scene's radiance down)",
                m.emissive.max_element()
            ));
        }
        let overlapping_emitters = super::emitter_overlap::coplanar_overlaps(&triangles, &emitters);
        warnings.extend(super::emitter_overlap::warning(&overlapping_emitters));
        Ok(Scene {
            triangles,
            bvh,
            materials,
            textures,
            camera,
            emitters,
            warnings,
            name,
            environment: None,
            punctual: Vec::new(),
            overlapping_emitters,
            sources: Vec::new(),
        })
    }

    /// The scene with these punctual lights (replacing any it had).
    pub fn with_punctual(mut self, lights: Vec<PunctualLight>) -> Scene {
        self.punctual = lights;
        self
    }

    /// Whether the scene brings its own light: a punctual light, or an
    /// emitter whose material has no emissive texture. Emission through a
    /// texture alone is taken as glowing decals (the lamps of glTF's
    /// DamagedHelmet), not as the scene's lighting: the commands add the
    /// default environment to scenes without lights (`cmd::common::load_scene`).
    pub fn has_lights(&self) -> bool {
        !self.punctual.is_empty()
            || self
                .emitters
                .list
                .iter()
                .any(|e| e.triangles.first().is_some_and(|&t| self.materials[self.triangles[t as usize].material as usize].emissive_tex.is_none()))
    }

    /// Light arrives from outside the scene's surfaces (an environment) or
    /// from points off them (punctual lights): shadow rays may leave the
    /// scene's hull, so it is no occluder.
    pub fn has_lights_off_surfaces(&self) -> bool {
        self.environment.is_some() || !self.punctual.is_empty()
    }

    /// One line per light type other than the emitters (`omis info`).
    pub fn light_summaries(&self) -> Vec<String> {
        vec![Environment::summary(self.environment.as_ref()), super::punctual::summary(&self.punctual)]
    }

    /// No emitter, no punctual light and no environment: every pixel is black.
    pub fn is_unlit(&self) -> bool {
        self.emitters.is_empty() && self.punctual.is_empty() && self.environment.is_none()
    }

    /// The scene under an environment map.
    pub fn with_environment(mut self, env: Environment) -> Scene {
        self.environment = Some(env);
        self
    }

    /// FNV-1a 64 of everything that determines an image: geometry, materials,
    /// textures, camera (accumulator files refuse to merge across scenes).
    pub fn content_hash(&self) -> u64 {
        let mut h = Fnv1a::new();
        let mut eat = |bytes: &[u8]| h.eat(bytes);
        for t in &self.triangles {
            for p in t.p {
                eat(bytemuck::bytes_of(&p.to_array()));
            }
            for u in t.uv {
                eat(bytemuck::bytes_of(&u.to_array()));
            }
            eat(&t.material.to_le_bytes());
            // Flat triangles hash as before (file compatibility).
            if let Some(n) = t.normals {
                eat(bytemuck::cast_slice(&n.map(|v| v.to_array())));
            }
            if let Some(tg) = t.tangents {
                eat(bytemuck::cast_slice(&tg.map(|v| v.to_array())));
            }
        }
        for m in &self.materials {
            eat(bytemuck::bytes_of(&m.base_color.to_array()));
            eat(bytemuck::bytes_of(&[m.metallic, m.roughness, m.specular]));
            eat(bytemuck::bytes_of(&m.emissive.to_array()));
            eat(&[m.double_sided as u8]);
            if let Some(c) = m.alpha_cutoff {
                eat(b"mask");
                eat(&c.to_le_bytes());
            }
            for t in [m.base_color_tex, m.metallic_roughness_tex, m.emissive_tex] {
                // An absent texture hashes as index u32::MAX (file compatibility).
                eat(&t.unwrap_or(u32::MAX).to_le_bytes());
            }
            if let Some(t) = m.normal_tex {
                eat(&t.to_le_bytes());
                eat(&m.normal_scale.to_le_bytes());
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
        // Scenes without an environment hash as before (file compatibility).
        if let Some(e) = &self.environment {
            eat(b"environment");
            eat(&[e.width, e.height, e.rotation.to_bits()].map(u32::to_le_bytes).concat());
            for t in &e.texels {
                eat(bytemuck::bytes_of(&t.to_array()));
            }
        }
        for l in &self.punctual {
            let (inner, outer) = match l.kind {
                PunctualKind::Spot { inner_cone, outer_cone } => (inner_cone, outer_cone),
                _ => (0.0, 0.0),
            };
            eat(l.kind_name().as_bytes());
            eat(bytemuck::cast_slice(&[l.position.to_array(), l.direction.to_array(), l.intensity.to_array()]));
            eat(bytemuck::bytes_of(&[inner, outer, l.range.unwrap_or(0.0)]));
        }
        h.finish()
    }

    /// Closest hit along `o + t d`, t ∈ (0, tmax), through alpha cutouts.
    pub fn intersect(&self, o: glam::DVec3, d: glam::DVec3, tmax: f64) -> Option<crate::bvh::Hit> {
        self.bvh.intersect_where(&self.triangles, o, d, tmax, &|i, u, v| self.alpha_passes(i, u, v))
    }

    /// Any hit along `o + t d`, t ∈ (0, tmax), through alpha cutouts.
    pub fn occluded(&self, o: glam::DVec3, d: glam::DVec3, tmax: f64) -> bool {
        self.bvh.occluded_where(&self.triangles, o, d, tmax, &|i, u, v| self.alpha_passes(i, u, v))
    }

    /// `intersect` of a ray leaving triangle `skip` (usize::MAX: none),
    /// which it never hits (`util::geometry::ray_offset`). With overlapping
    /// emitters, hits within `crate::bvh::TIE` of each other go to the
    /// lower triangle index (twin of the `coincident` feature's trace).
    pub fn intersect_skipping(&self, o: glam::DVec3, d: glam::DVec3, tmax: f64, skip: usize) -> Option<crate::bvh::Hit> {
        let accept = |i: usize, u: f64, v: f64| i != skip && self.alpha_passes(i, u, v);
        if self.overlapping_emitters.is_empty() {
            self.bvh.intersect_where(&self.triangles, o, d, tmax, &accept)
        } else {
            self.bvh.intersect_ties(&self.triangles, o, d, tmax, &accept)
        }
    }

    /// `occluded` of a ray leaving triangle `skip` toward a point of
    /// triangle `skip2` (usize::MAX: none), which never occlude it.
    pub fn occluded_skipping(&self, o: glam::DVec3, d: glam::DVec3, tmax: f64, skip: usize, skip2: usize) -> bool {
        self.bvh.occluded_where(&self.triangles, o, d, tmax, &|i, u, v| i != skip && i != skip2 && self.alpha_passes(i, u, v))
    }

    pub fn bounds(&self) -> Aabb {
        bounds_of(&self.triangles)
    }

    /// The bundled many-light corridor (assets/many-lights.gltf).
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

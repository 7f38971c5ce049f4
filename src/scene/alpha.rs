//! Alpha cutouts (glTF alphaMode MASK): whether a surface exists where a ray
//! meets it. Twin of shaders/alpha.wgsl.

use super::material::Material;
use super::model::Scene;
use super::texture::Texture;
use crate::util::geometry::interpolate_uv;
use glam::Vec2;

impl Material {
    /// Whether the surface exists at `uv`: base colour alpha × the base
    /// texture's alpha ≥ the cutoff (always when opaque).
    pub fn alpha_passes(&self, uv: Vec2, textures: &[Texture]) -> bool {
        let Some(cutoff) = self.alpha_cutoff else { return true };
        let mut a = self.base_color.w;
        if let Some(t) = self.base_color_tex {
            a *= textures[t as usize].sample(uv).w;
        }
        a >= cutoff
    }
}

impl Scene {
    /// Whether the surface of triangle `tri` exists at barycentric (u, v).
    pub fn alpha_passes(&self, tri: usize, u: f64, v: f64) -> bool {
        let t = &self.triangles[tri];
        let m = &self.materials[t.material as usize];
        m.alpha_cutoff.is_none() || m.alpha_passes(interpolate_uv(t, Vec2::new(u as f32, v as f32)), &self.textures)
    }
}

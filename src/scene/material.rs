//! glTF metallic-roughness materials (+ KHR_materials_specular,
//! KHR_materials_emissive_strength, KHR_materials_transmission, _ior,
//! _volume and _clearcoat). The BRDF itself is in `mis::bsdf` (its coat in
//! `mis::clearcoat`), the transmitting interface in `mis::transmission`.

use super::texture::Texture;
use glam::{Vec2, Vec3, Vec4};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// baseColorFactor (linear RGBA).
    pub base_color: Vec4,
    pub metallic: f32,
    pub roughness: f32,
    /// KHR_materials_specular specularFactor; 0 means pure Lambert, 1 when
    /// absent. Its texture's A multiplies it.
    pub specular: f32,
    pub specular_tex: Option<u32>,
    /// KHR_materials_specular specularColorFactor (may exceed 1) and its
    /// texture (RGB, sRGB): the dielectric f0 is min(((ior − 1)/(ior + 1))²
    /// × colour, 1) (`specular_f0`; `mis::specular_color`).
    pub specular_color: Vec3,
    pub specular_color_tex: Option<u32>,
    /// emissiveFactor × emissive_strength: emitted radiance (before the texture).
    pub emissive: Vec3,
    pub double_sided: bool,
    pub base_color_tex: Option<u32>,
    /// glTF packs roughness in G and metalness in B.
    pub metallic_roughness_tex: Option<u32>,
    pub emissive_tex: Option<u32>,
    /// glTF normalTexture (tangent space, linear RGB) and its `scale`.
    pub normal_tex: Option<u32>,
    pub normal_scale: f32,
    /// glTF alphaMode MASK: the surface exists where base colour alpha ×
    /// the base texture's alpha ≥ this cutoff (`None`: opaque).
    pub alpha_cutoff: Option<f32>,
    /// KHR_materials_transmission transmissionFactor (0: opaque) and its
    /// texture (factor × R).
    pub transmission: f32,
    pub transmission_tex: Option<u32>,
    /// KHR_materials_ior (1.5 when absent): the refraction of a
    /// transmitting material, the dielectric f0 of any.
    pub ior: f32,
    /// KHR_materials_volume thicknessFactor: 0 (or no volume) is
    /// thin-walled, light passes without bending; > 0 a closed volume the
    /// surface bounds, refracting, its back faces its inside.
    pub thickness: f32,
    /// KHR_materials_volume attenuationColor and attenuationDistance
    /// (Beer–Lambert inside the volume; infinite: none).
    pub attenuation_color: Vec3,
    pub attenuation_distance: f32,
    /// KHR_materials_clearcoat: the coat's clearcoatFactor (× its
    /// texture's R) and clearcoatRoughnessFactor (× its texture's G).
    pub clearcoat: f32,
    pub clearcoat_tex: Option<u32>,
    pub clearcoat_roughness: f32,
    pub clearcoat_roughness_tex: Option<u32>,
    /// KHR_materials_clearcoat clearcoatNormalTexture (tangent space) and
    /// its scale: the coat's normal. Without it the coat's normal is the
    /// vertex normal, also under a normal-mapped base (`coat_normal`).
    pub clearcoat_normal_tex: Option<u32>,
    pub clearcoat_normal_scale: f32,
}

impl Default for Material {
    fn default() -> Self {
        // glTF's default material.
        Material {
            base_color: Vec4::ONE,
            metallic: 1.0,
            roughness: 1.0,
            specular: 1.0,
            specular_tex: None,
            specular_color: Vec3::ONE,
            specular_color_tex: None,
            emissive: Vec3::ZERO,
            double_sided: false,
            base_color_tex: None,
            metallic_roughness_tex: None,
            emissive_tex: None,
            normal_tex: None,
            normal_scale: 1.0,
            alpha_cutoff: None,
            transmission: 0.0,
            transmission_tex: None,
            ior: 1.5,
            thickness: 0.0,
            attenuation_color: Vec3::ONE,
            attenuation_distance: f32::INFINITY,
            clearcoat: 0.0,
            clearcoat_tex: None,
            clearcoat_roughness: 0.0,
            clearcoat_roughness_tex: None,
            clearcoat_normal_tex: None,
            clearcoat_normal_scale: 1.0,
        }
    }
}

/// A material resolved at one surface point (textures applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    pub base_color: Vec3,
    pub metallic: f32,
    pub roughness: f32,
    pub specular: f32,
    /// The dielectric's Fresnel at normal incidence (per channel, ≤ 1;
    /// `Material::specular_f0` with its texture); None: glTF's 0.04.
    pub specular_f0: Option<Vec3>,
    /// The transmission factor, its texture applied (0: opaque).
    pub transmission: f32,
    /// The clearcoat's factor (0: none) and roughness, textures applied.
    pub clearcoat: f32,
    pub clearcoat_roughness: f32,
}

impl Material {
    /// Whether it transmits light (KHR_materials_transmission).
    pub fn transmits(&self) -> bool {
        self.transmission > 0.0 || self.transmission_tex.is_some()
    }

    /// Whether it bounds a volume (transmission with thicknessFactor > 0):
    /// its back faces are its inside. (Every transmitting surface is shaded
    /// from both sides, double-sided or not.)
    pub fn has_volume(&self) -> bool {
        self.transmits() && self.thickness > 0.0
    }

    /// The volume's attenuation coefficient σ (per unit length; 0: none):
    /// a path inside travels exp(−σ t) through length t, so that white
    /// light is attenuationColor after attenuationDistance.
    pub fn sigma(&self) -> Vec3 {
        if !self.has_volume() || !(self.attenuation_distance < f32::INFINITY) {
            return Vec3::ZERO;
        }
        let c = self.attenuation_color.clamp(Vec3::splat(1e-6), Vec3::ONE);
        -Vec3::new(c.x.ln(), c.y.ln(), c.z.ln()) / self.attenuation_distance
    }

    /// Whether a texture of it is read when shading (a coat's only under a coat).
    pub fn textured(&self) -> bool {
        let coat = self.has_clearcoat() && (self.clearcoat_tex.is_some() || self.clearcoat_roughness_tex.is_some() || self.clearcoat_normal_tex.is_some());
        let specular = self.has_specular_color() && (self.specular_tex.is_some() || self.specular_color_tex.is_some());
        [self.base_color_tex, self.metallic_roughness_tex, self.emissive_tex, self.normal_tex, self.transmission_tex].iter().any(|t| t.is_some())
            || coat
            || specular
    }

    /// The dielectric's f0 before the colour texture and the clamp to 1:
    /// ((ior − 1)/(ior + 1))² × specularColorFactor (0.04 by default).
    pub fn specular_f0(&self) -> Vec3 {
        let r = (self.ior - 1.0) / (self.ior + 1.0);
        self.specular_color * (r * r)
    }

    /// Whether its dielectric Fresnel is not glTF's default (f0 = 0.04,
    /// grey, untextured): a specular colour or texture, or an ior (on
    /// opaque materials; a transmitting one refracts by it).
    pub fn has_specular_color(&self) -> bool {
        !self.transmits() && (self.specular_color != Vec3::ONE || self.ior != 1.5 || self.specular_tex.is_some() || self.specular_color_tex.is_some())
    }

    /// Whether its coat's normal differs from the base's: a coat normal
    /// map, or a normal-mapped base (whose coat keeps the vertex normal).
    pub fn has_coat_normal(&self) -> bool {
        self.has_clearcoat() && (self.clearcoat_normal_tex.is_some() || self.normal_tex.is_some())
    }

    /// Whether it has a clear coat (KHR_materials_clearcoat).
    pub fn has_clearcoat(&self) -> bool {
        self.clearcoat > 0.0
    }

    pub fn is_emissive(&self) -> bool {
        self.emissive.max_element() > 0.0
    }

    pub fn emission(&self, uv: Vec2, textures: &[Texture]) -> Vec3 {
        let mut e = self.emissive;
        if let Some(t) = self.emissive_tex {
            e *= textures[t as usize].sample(uv).truncate();
        }
        e
    }

    pub fn resolve(&self, uv: Vec2, textures: &[Texture]) -> SurfaceParams {
        let mut base = self.base_color.truncate();
        if let Some(t) = self.base_color_tex {
            base *= textures[t as usize].sample(uv).truncate();
        }
        let (mut metallic, mut roughness) = (self.metallic, self.roughness);
        if let Some(t) = self.metallic_roughness_tex {
            let mr = textures[t as usize].sample(uv);
            roughness *= mr.y;
            metallic *= mr.z;
        }
        let mut transmission = self.transmission;
        if let Some(t) = self.transmission_tex {
            transmission *= textures[t as usize].sample(uv).x;
        }
        let (mut clearcoat, mut clearcoat_roughness) = (self.clearcoat, self.clearcoat_roughness);
        if clearcoat > 0.0 {
            if let Some(t) = self.clearcoat_tex {
                clearcoat *= textures[t as usize].sample(uv).x;
            }
            if let Some(t) = self.clearcoat_roughness_tex {
                clearcoat_roughness *= textures[t as usize].sample(uv).y;
            }
        }
        let (mut specular, mut f0) = (self.specular, None);
        if self.has_specular_color() {
            let mut c = self.specular_f0();
            if let Some(t) = self.specular_tex {
                specular *= textures[t as usize].sample(uv).w;
            }
            if let Some(t) = self.specular_color_tex {
                c *= textures[t as usize].sample(uv).truncate();
            }
            f0 = Some(c.clamp(Vec3::ZERO, Vec3::ONE));
        }
        SurfaceParams {
            base_color: base.clamp(Vec3::ZERO, Vec3::ONE),
            metallic: metallic.clamp(0.0, 1.0),
            roughness: roughness.clamp(0.0, 1.0),
            specular: specular.clamp(0.0, 1.0),
            specular_f0: f0,
            transmission: transmission.clamp(0.0, 1.0),
            clearcoat: clearcoat.clamp(0.0, 1.0),
            clearcoat_roughness: clearcoat_roughness.clamp(0.0, 1.0),
        }
    }
}

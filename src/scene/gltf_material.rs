//! A glTF material's transmission (KHR_materials_transmission, _ior,
//! _volume; issue 48) read into `Material`: the interface itself is in
//! `mis::transmission`.

use super::material::Material;
use anyhow::{bail, Result};
use glam::Vec3;
use std::collections::BTreeSet;

/// A texture by its glTF info and colour space (sRGB or not), decoded once.
pub type TextureOf<'a, 'b> = dyn FnMut(Option<gltf::texture::Info<'a>>, bool, &mut BTreeSet<String>) -> Result<Option<u32>> + 'b;

/// `mat` with glTF material `m`'s transmission, index of refraction and
/// volume; what omis renders otherwise goes to `unsupported`.
pub fn transmission<'a>(m: &gltf::Material<'a>, mut mat: Material, texture: &mut TextureOf<'a, '_>, unsupported: &mut BTreeSet<String>) -> Result<Material> {
    let index = m.index().unwrap_or(0);
    let Some(t) = m.transmission() else { return Ok(mat) };
    mat.transmission = t.transmission_factor();
    mat.transmission_tex = texture(t.transmission_texture(), false, unsupported)?;
    if !(0.0..=1.0).contains(&mat.transmission) {
        bail!("material {index}: transmissionFactor {} is outside [0, 1]", mat.transmission);
    }
    if let Some(ior) = m.ior() {
        if !(ior >= 1.0 && ior.is_finite()) {
            bail!("material {index}: ior {ior} is not a finite number ≥ 1");
        }
        mat.ior = ior;
    }
    if let Some(v) = m.volume() {
        mat.thickness = v.thickness_factor();
        mat.attenuation_color = Vec3::from(v.attenuation_color());
        mat.attenuation_distance = v.attenuation_distance();
        if !(mat.thickness >= 0.0 && mat.thickness.is_finite()) {
            bail!("material {index}: thicknessFactor {} is not a finite number ≥ 0", mat.thickness);
        }
        if !(mat.attenuation_distance > 0.0) {
            bail!("material {index}: attenuationDistance {} is not > 0", mat.attenuation_distance);
        }
        if !mat.attenuation_color.to_array().iter().all(|c| (0.0..=1.0).contains(c)) {
            bail!("material {index}: attenuationColor {:?} is outside [0, 1]", mat.attenuation_color);
        }
    }
    if mat.transmits() && (mat.roughness > 0.0 || mat.metallic_roughness_tex.is_some()) && mat.metallic < 1.0 {
        unsupported.insert("rough transmission (KHR_materials_transmission with roughness > 0: rendered smooth)".into());
    }
    Ok(mat)
}

/// What `mat` transmits (KHR_materials_transmission, _ior, _volume), for
/// `omis info` (empty: nothing).
pub fn describe(mat: &Material) -> String {
    if !mat.transmits() {
        return String::new();
    }
    let mut s = format!("transmission {}", mat.transmission);
    if mat.transmission_tex.is_some() {
        s += " (textured)";
    }
    s += &format!(", ior {}", mat.ior);
    if mat.has_volume() {
        s += &format!(", volume (thickness {})", mat.thickness);
        if mat.sigma() != Vec3::ZERO {
            let c = mat.attenuation_color;
            s += &format!(", attenuation ({:.3}, {:.3}, {:.3}) at {}", c.x, c.y, c.z, mat.attenuation_distance);
        }
    } else {
        s += ", thin-walled";
    }
    s
}

//! A glTF material's transmission (KHR_materials_transmission, _ior,
//! _volume), coat (_clearcoat) and dielectric f0 (_specular, _ior; issue 48)
//! read into `Material`: the interface itself is in `mis::transmission`.

use super::material::Material;
use anyhow::{bail, Result};
use glam::Vec3;
use std::collections::BTreeSet;

/// A texture by its glTF info and colour space (sRGB or not), decoded once.
pub type TextureOf<'a, 'b> = dyn FnMut(Option<gltf::texture::Info<'a>>, bool, &mut BTreeSet<String>) -> Result<Option<u32>> + 'b;

/// `mat` (its KHR_materials_specular read) checked, with glTF material
/// `m`'s index of refraction: the dielectric f0 of every material, the
/// refraction of a transmitting one.
pub fn specular(m: &gltf::Material, mut mat: Material, unsupported: &mut BTreeSet<String>) -> Result<Material> {
    let index = m.index().unwrap_or(0);
    if let Some(ior) = m.ior() {
        if !(ior >= 1.0 && ior.is_finite()) {
            bail!("material {index}: ior {ior} is not a finite number ≥ 1");
        }
        mat.ior = ior;
    }
    if !(0.0..=1.0).contains(&mat.specular) {
        bail!("material {index}: specularFactor {} is outside [0, 1]", mat.specular);
    }
    if !mat.specular_color.to_array().iter().all(|c| *c >= 0.0 && c.is_finite()) {
        bail!("material {index}: specularColorFactor {:?} is not finite and ≥ 0", mat.specular_color);
    }
    let coloured = mat.specular_color != Vec3::ONE || mat.specular_tex.is_some() || mat.specular_color_tex.is_some();
    if mat.transmits() && coloured {
        unsupported.insert("KHR_materials_specular on transmitting materials (their Fresnel is the exact dielectric's for the ior)".into());
    }
    Ok(mat)
}

/// `mat` with glTF material `m`'s transmission and volume; what omis
/// renders otherwise goes to `unsupported`.
pub fn transmission<'a>(m: &gltf::Material<'a>, mut mat: Material, texture: &mut TextureOf<'a, '_>, unsupported: &mut BTreeSet<String>) -> Result<Material> {
    let index = m.index().unwrap_or(0);
    let Some(t) = m.transmission() else { return Ok(mat) };
    mat.transmission = t.transmission_factor();
    mat.transmission_tex = texture(t.transmission_texture(), false, unsupported)?;
    if !(0.0..=1.0).contains(&mat.transmission) {
        bail!("material {index}: transmissionFactor {} is outside [0, 1]", mat.transmission);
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
    Ok(mat)
}

/// A texture by (image, texCoord set) and colour space, as the loader decodes it.
pub type TextureAt<'b> = dyn FnMut(Option<(usize, u32)>, bool, &mut BTreeSet<String>) -> Result<Option<u32>> + 'b;

/// `mat` with glTF material `m`'s KHR_materials_clearcoat (factor ×
/// texture R, roughness × texture G; read from the extension's JSON, which
/// the gltf crate does not parse); what omis renders otherwise goes to
/// `unsupported`.
pub fn clearcoat(doc: &gltf::Document, m: &gltf::Material, mut mat: Material, texture: &mut TextureAt, unsupported: &mut BTreeSet<String>) -> Result<Material> {
    let index = m.index().unwrap_or(0);
    let Some(ext) = m.extension_value("KHR_materials_clearcoat") else { return Ok(mat) };
    let factor = |key: &str| -> Result<f32> {
        match ext.get(key) {
            None => Ok(0.0),
            Some(v) => match v.as_f64() {
                Some(x) if (0.0..=1.0).contains(&x) => Ok(x as f32),
                _ => bail!("material {index}: KHR_materials_clearcoat {key} {v} is not a number in [0, 1]"),
            },
        }
    };
    mat.clearcoat = factor("clearcoatFactor")?;
    mat.clearcoat_roughness = factor("clearcoatRoughnessFactor")?;
    let mut tex = |key: &str, unsupported: &mut BTreeSet<String>| -> Result<Option<u32>> {
        let Some(info) = ext.get(key) else { return Ok(None) };
        let t = info.get("index").and_then(|i| i.as_u64()).and_then(|i| doc.textures().nth(i as usize));
        let Some(t) = t else { bail!("material {index}: KHR_materials_clearcoat {key} names no texture") };
        let tex_coord = info.get("texCoord").and_then(|c| c.as_u64()).unwrap_or(0) as u32;
        texture(Some((t.source().index(), tex_coord)), false, unsupported)
    };
    if mat.clearcoat > 0.0 {
        mat.clearcoat_tex = tex("clearcoatTexture", unsupported)?;
        mat.clearcoat_roughness_tex = tex("clearcoatRoughnessTexture", unsupported)?;
        mat.clearcoat_normal_tex = tex("clearcoatNormalTexture", unsupported)?;
        if let Some(scale) = ext.get("clearcoatNormalTexture").and_then(|t| t.get("scale")) {
            match scale.as_f64() {
                Some(s) if s.is_finite() => mat.clearcoat_normal_scale = s as f32,
                _ => bail!("material {index}: KHR_materials_clearcoat clearcoatNormalTexture scale {scale} is not a finite number"),
            }
        }
        if mat.transmits() {
            unsupported.insert("clearcoat on transmitting materials (the glass is not coated)".into());
        }
    }
    Ok(mat)
}

/// What `mat` transmits (KHR_materials_transmission, _ior, _volume), for
/// `omis info` (empty: nothing).
pub fn describe(mat: &Material) -> String {
    let coat = if mat.has_clearcoat() {
        let tex = if mat.clearcoat_tex.is_some() || mat.clearcoat_roughness_tex.is_some() { " (textured)" } else { "" };
        let normal = if mat.clearcoat_normal_tex.is_some() {
            ", its own normal map"
        } else if mat.normal_tex.is_some() {
            ", the vertex normal"
        } else {
            ""
        };
        format!("clearcoat {}, roughness {}{tex}{normal}", mat.clearcoat, mat.clearcoat_roughness)
    } else {
        String::new()
    };
    if !mat.transmits() {
        let mut s = coat;
        if mat.has_specular_color() {
            let f0 = mat.specular_f0().min(Vec3::ONE);
            let tex = if mat.specular_tex.is_some() || mat.specular_color_tex.is_some() { " (textured)" } else { "" };
            let f0 = format!("specular f0 ({:.3}, {:.3}, {:.3}), ior {}{tex}", f0.x, f0.y, f0.z, mat.ior);
            s = if s.is_empty() { f0 } else { format!("{s}; {f0}") };
        }
        return s;
    }
    let mut s = format!("transmission {}", mat.transmission);
    if mat.transmission_tex.is_some() {
        s += " (textured)";
    }
    s += &format!(", ior {}", mat.ior);
    if mat.metallic_roughness_tex.is_some() {
        s += ", roughness textured";
    } else if mat.roughness > 0.01 {
        // α = r² past mis::bsdf::ALPHA_MIN: the rough interface (mis::transmission).
        s += &format!(", rough (roughness {}, GGX)", mat.roughness);
    } else {
        s += ", smooth";
    }
    if mat.has_volume() {
        s += &format!(", volume (thickness {})", mat.thickness);
        if mat.sigma() != Vec3::ZERO {
            let c = mat.attenuation_color;
            s += &format!(", attenuation ({:.3}, {:.3}, {:.3}) at {}", c.x, c.y, c.z, mat.attenuation_distance);
        }
    } else {
        s += ", thin-walled";
    }
    if !coat.is_empty() {
        s += &format!("; {coat}");
    }
    s
}

//! glTF 2.0 → flattened world-space triangles.
//!
//! Supported: .gltf (external or data-URI buffers) and .glb; every TRIANGLES
//! primitive of the default scene's node hierarchy; TRS and matrix transforms;
//! negative scale (winding flips); EXT_mesh_gpu_instancing; metallic-roughness
//! materials with KHR_materials_specular and KHR_materials_emissive_strength;
//! KHR_lights_punctual (`scene::punctual`); vertex normals, normal maps and
//! alpha cutouts (MASK; BLEND as MASK at 0.5); the first perspective camera.
//! Anything else is listed in one warning.

use super::camera::Camera;
use super::material::Material;
use super::model::Scene;
use super::punctual::{PunctualKind, PunctualLight};
use super::texture::Texture;
use crate::util::geometry::Triangle;
use anyhow::{anyhow, bail, Context, Result};
use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use std::collections::BTreeSet;
use std::path::Path;

/// Load a glTF or GLB file.
pub fn load_gltf_file(path: &Path) -> Result<Scene> {
    if !path.exists() {
        bail!("scene file not found: {}", path.display());
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    let path = path.to_path_buf();
    guard(move || {
        let i = super::gltf_files::import(&path).map_err(|e| anyhow!("cannot load glTF {}: {}", path.display(), one_line(&e)))?;
        let mut scene = build(name, i.document, i.buffers, i.images)?;
        scene.sources = i.files;
        Ok(scene)
    })
}

/// Load glTF/GLB bytes (buffers must be embedded: data URIs or the GLB chunk).
pub fn load_gltf_slice(bytes: &[u8], name: &str) -> Result<Scene> {
    let bytes = bytes.to_vec();
    let name = name.to_string();
    guard(move || {
        let (doc, buffers, images) = gltf::import_slice(&bytes).map_err(|e| anyhow!("cannot load glTF: {}", one_line(&e)))?;
        build(name, doc, buffers, images)
    })
}

fn one_line(e: &dyn std::fmt::Display) -> String {
    e.to_string().replace('\n', " ")
}

/// Run a loader, turning a panic deep inside a dependency into an error.
fn guard<F: FnOnce() -> Result<Scene> + std::panic::UnwindSafe>(f: F) -> Result<Scene> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = std::panic::catch_unwind(f);
    std::panic::set_hook(hook);
    match r {
        Ok(r) => r,
        Err(p) => {
            let msg = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_else(|| "unknown error".into());
            bail!("malformed glTF: {}", msg.replace('\n', " "))
        }
    }
}

struct Ctx<'a> {
    doc: &'a gltf::Document,
    buffers: &'a [gltf::buffer::Data],
    triangles: Vec<Triangle>,
    unsupported: BTreeSet<String>,
    camera: Option<Camera>,
    lights: Vec<PunctualLight>,
    default_material: Option<u32>,
    n_materials: u32,
    /// Per material: it has a normal map (its primitives need tangents).
    normal_mapped: Vec<bool>,
    /// Primitive instances so far (the next one's id).
    prims: u32,
}

fn build(name: String, doc: gltf::Document, buffers: Vec<gltf::buffer::Data>, images: Vec<gltf::image::Data>) -> Result<Scene> {
    let mut unsupported = BTreeSet::new();
    for ext in doc.extensions_used() {
        match ext {
            "KHR_materials_emissive_strength" | "KHR_materials_specular" | "EXT_mesh_gpu_instancing" => {}
            "KHR_materials_transmission" | "KHR_materials_ior" | "KHR_materials_volume" | "KHR_materials_clearcoat" => {}
            // Reported where they are used, with what omis does instead.
            "KHR_lights_punctual" => {}
            other => {
                unsupported.insert(other.to_string());
            }
        }
    }
    for b in doc.buffers() {
        let got = buffers.get(b.index()).map(|d| d.len()).unwrap_or(0);
        if got < b.length() {
            bail!("buffer {} is truncated: {} of {} bytes", b.index(), got, b.length());
        }
    }

    // Textures: decode images to RGBA8 once per (image, colour space).
    let mut textures = Vec::new();
    let mut tex_map = std::collections::HashMap::new();
    // A texture by (image, texCoord set), decoded once per colour space.
    let mut texture = |tex: Option<(usize, u32)>, srgb: bool, unsupported: &mut BTreeSet<String>| -> Result<Option<u32>> {
        let Some((img, tex_coord)) = tex else { return Ok(None) };
        if tex_coord != 0 {
            unsupported.insert("texCoord sets other than 0".into());
            return Ok(None);
        }
        if let Some(&t) = tex_map.get(&(img, srgb)) {
            return Ok(Some(t));
        }
        let data = images.get(img).ok_or_else(|| anyhow!("texture refers to missing image {img}"))?;
        let t = to_rgba8(data, srgb).with_context(|| format!("image {img}"))?;
        textures.push(t);
        let id = textures.len() as u32 - 1;
        tex_map.insert((img, srgb), id);
        Ok(Some(id))
    };

    let info = |i: Option<gltf::texture::Info>| i.map(|i| (i.texture().source().index(), i.tex_coord()));
    let mut materials = Vec::new();
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let strength = m.emissive_strength().unwrap_or(1.0);
        let factor = m.emissive_factor();
        // The spec bounds emissiveFactor to [0, 1] and the strength to ≥ 0:
        // a negative one would emit negative radiance (negative pixels).
        if !factor.iter().all(|c| (0.0..=1.0).contains(c)) {
            bail!("material {}: emissiveFactor {factor:?} is outside [0, 1] (brighter emitters: KHR_materials_emissive_strength)", m.index().unwrap_or(0));
        }
        if !(strength >= 0.0 && strength.is_finite()) {
            bail!("material {}: emissiveStrength {strength} is not a finite number ≥ 0", m.index().unwrap_or(0));
        }
        let e = Vec3::from(factor) * strength;
        // MASK cuts the surface out where alpha < alphaCutoff; BLEND is
        // rendered as MASK at 0.5. An emitter stays opaque: light sampling
        // picks points by area, so a cut-out emitter would emit from its holes.
        let alpha_cutoff = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => None,
            _ if e.max_element() > 0.0 => {
                unsupported.insert("alpha cutouts on emissive materials (rendered opaque)".into());
                None
            }
            gltf::material::AlphaMode::Mask => Some(m.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => {
                unsupported.insert("alphaMode BLEND (rendered as MASK at 0.5)".into());
                Some(0.5)
            }
        };
        if alpha_cutoff.is_some_and(|c| !c.is_finite()) {
            bail!("material {}: alphaCutoff is not finite", m.index().unwrap_or(0));
        }
        let specular = m.specular().map(|s| s.specular_factor()).unwrap_or(1.0);
        let mut mat = Material {
            base_color: Vec4::from(pbr.base_color_factor()),
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            specular,
            emissive: e,
            double_sided: m.double_sided(),
            base_color_tex: texture(info(pbr.base_color_texture()), true, &mut unsupported)?,
            metallic_roughness_tex: texture(info(pbr.metallic_roughness_texture()), false, &mut unsupported)?,
            emissive_tex: if e.max_element() > 0.0 { texture(info(m.emissive_texture()), true, &mut unsupported)? } else { None },
            normal_tex: texture(m.normal_texture().map(|n| (n.texture().source().index(), n.tex_coord())), false, &mut unsupported)?,
            normal_scale: m.normal_texture().map_or(1.0, |n| n.scale()),
            alpha_cutoff,
            ..Material::default()
        };
        if let Some(sp) = m.specular() {
            mat.specular_color = Vec3::from(sp.specular_color_factor());
            mat.specular_tex = texture(info(sp.specular_texture()), false, &mut unsupported)?;
            mat.specular_color_tex = texture(info(sp.specular_color_texture()), true, &mut unsupported)?;
        }
        let mat = super::gltf_material::specular(&m, mat, &mut unsupported)?;
        let mat = super::gltf_material::transmission(&m, mat, &mut |i, srgb, u| texture(info(i), srgb, u), &mut unsupported)?;
        let mat = super::gltf_material::clearcoat(&doc, &m, mat, &mut texture, &mut unsupported)?;
        if !mat.normal_scale.is_finite() {
            bail!("material {}: normalTexture scale {} is not finite", m.index().unwrap_or(0), mat.normal_scale);
        }
        for v in [mat.base_color.to_array().as_slice(), &[mat.metallic, mat.roughness, mat.specular], &mat.emissive.to_array()] {
            if !v.iter().all(|x| x.is_finite()) {
                bail!("material {} has a non-finite factor", m.index().unwrap_or(0));
            }
        }
        materials.push(mat);
    }

    let mut ctx = Ctx {
        doc: &doc,
        buffers: &buffers,
        triangles: Vec::new(),
        unsupported,
        camera: None,
        lights: Vec::new(),
        default_material: None,
        n_materials: materials.len() as u32,
        normal_mapped: materials.iter().map(|m| m.normal_tex.is_some()).collect(),
        prims: 0,
    };
    let scene = doc.default_scene().or_else(|| doc.scenes().next()).ok_or_else(|| anyhow!("glTF has no scene"))?;
    for node in scene.nodes() {
        visit(&mut ctx, &node, Mat4::IDENTITY, 0)?;
    }
    if ctx.default_material.is_some() {
        materials.push(Material::default());
    }
    let mut warnings = Vec::new();
    if !ctx.unsupported.is_empty() {
        warnings.push(format!("ignoring unsupported glTF features: {}", ctx.unsupported.iter().cloned().collect::<Vec<_>>().join(", ")));
    }
    let lights = std::mem::take(&mut ctx.lights);
    Ok(Scene::new(name, ctx.triangles, materials, textures, ctx.camera, warnings)?.with_punctual(lights))
}

fn to_rgba8(d: &gltf::image::Data, srgb: bool) -> Result<Texture> {
    use gltf::image::Format::*;
    let n = (d.width * d.height) as usize;
    let px = &d.pixels;
    let texels: Vec<[u8; 4]> = match d.format {
        R8 => (0..n).map(|i| [px[i], px[i], px[i], 255]).collect(),
        R8G8 => (0..n).map(|i| [px[2 * i], px[2 * i + 1], 0, 255]).collect(),
        R8G8B8 => (0..n).map(|i| [px[3 * i], px[3 * i + 1], px[3 * i + 2], 255]).collect(),
        R8G8B8A8 => (0..n).map(|i| [px[4 * i], px[4 * i + 1], px[4 * i + 2], px[4 * i + 3]]).collect(),
        R16G16B16 => (0..n).map(|i| [px[6 * i + 1], px[6 * i + 3], px[6 * i + 5], 255]).collect(),
        R16G16B16A16 => (0..n).map(|i| [px[8 * i + 1], px[8 * i + 3], px[8 * i + 5], px[8 * i + 7]]).collect(),
        other => bail!("unsupported image format {other:?}"),
    };
    if texels.len() != n || n == 0 {
        bail!("image data is truncated");
    }
    Ok(Texture { width: d.width, height: d.height, texels, srgb })
}

fn local_matrix(node: &gltf::Node) -> Mat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            Mat4::from_scale_rotation_translation(Vec3::from(scale), Quat::from_array(rotation).normalize(), Vec3::from(translation))
        }
    }
}

fn visit(ctx: &mut Ctx, node: &gltf::Node, parent: Mat4, depth: u32) -> Result<()> {
    if depth > 256 {
        bail!("node hierarchy deeper than 256 (a cycle?)");
    }
    let world = parent * local_matrix(node);
    if let Some(cam) = node.camera() {
        match cam.projection() {
            gltf::camera::Projection::Perspective(p) if ctx.camera.is_none() => {
                let (f, u) = (world.transform_vector3(-Vec3::Z), world.transform_vector3(Vec3::Y));
                if !(f.is_finite() && u.is_finite()) || f.cross(u).length() <= 1e-6 * f.length() * u.length() {
                    bail!("camera {}: its node's transform is degenerate (a zero scale or rotation quaternion, a singular matrix)", cam.index());
                }
                let yfov = p.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    bail!("camera {}: yfov {yfov} is not an angle in (0, π)", cam.index());
                }
                if p.aspect_ratio().is_some_and(|a| !(a.is_finite() && a > 0.0)) {
                    bail!("camera {}: aspectRatio {} is not a positive number", cam.index(), p.aspect_ratio().unwrap_or(0.0));
                }
                ctx.camera = Some(Camera::from_world(world, yfov, p.aspect_ratio()));
            }
            gltf::camera::Projection::Orthographic(_) => {
                ctx.unsupported.insert("orthographic cameras".into());
            }
            _ => {}
        }
    }
    if let Some(light) = node.light() {
        if let Some(l) = punctual_light(&light, world).with_context(|| format!("node {}: light {}", node.index(), light.index()))? {
            ctx.lights.push(l);
        }
    }
    if let Some(mesh) = node.mesh() {
        let instances = instance_matrices(ctx, node)?;
        for inst in instances {
            add_mesh(ctx, &mesh, world * inst)?;
        }
    }
    for child in node.children() {
        visit(ctx, &child, world, depth + 1)?;
    }
    Ok(())
}

/// A `KHR_lights_punctual` light placed by its node's world matrix (`None`
/// when it emits nothing). The spec's bounds are enforced: colour in
/// [0, 1], intensity ≥ 0, range > 0, 0 ≤ inner < outer ≤ π/2 (inner =
/// outer is accepted: a hard-edged cone).
fn punctual_light(light: &gltf::khr_lights_punctual::Light, world: Mat4) -> Result<Option<PunctualLight>> {
    use gltf::khr_lights_punctual::Kind;
    let color = light.color();
    if !color.iter().all(|c| (0.0..=1.0).contains(c)) {
        bail!("color {color:?} is outside [0, 1]");
    }
    let intensity = light.intensity();
    if !(intensity >= 0.0 && intensity.is_finite()) {
        bail!("intensity {intensity} is not a finite number ≥ 0");
    }
    let range = light.range();
    if let Some(r) = range {
        if !(r > 0.0 && r.is_finite()) {
            bail!("range {r} is not a finite number > 0");
        }
    }
    let kind = match light.kind() {
        Kind::Point => PunctualKind::Point,
        Kind::Directional => PunctualKind::Directional,
        Kind::Spot { inner_cone_angle: inner, outer_cone_angle: outer } => {
            let half_pi = std::f32::consts::FRAC_PI_2;
            if !(outer > 0.0 && outer <= half_pi && inner >= 0.0 && inner <= outer) {
                bail!("spot cone angles inner {inner}, outer {outer}: need 0 ≤ inner ≤ outer ≤ π/2 and outer > 0");
            }
            PunctualKind::Spot { inner_cone: inner, outer_cone: outer }
        }
    };
    let position = world.transform_point3(Vec3::ZERO);
    let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    if !position.is_finite() || (kind != PunctualKind::Point && direction == Vec3::ZERO) {
        bail!("the node's transform places or orients it nowhere (zero scale or non-finite)");
    }
    let intensity = Vec3::from(color) * intensity;
    if intensity == Vec3::ZERO {
        return Ok(None);
    }
    Ok(Some(PunctualLight { kind, position, direction, intensity, range }))
}

/// EXT_mesh_gpu_instancing: one matrix per instance (identity when absent).
fn instance_matrices(ctx: &mut Ctx, node: &gltf::Node) -> Result<Vec<Mat4>> {
    let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else { return Ok(vec![Mat4::IDENTITY]) };
    let attrs = ext.get("attributes").and_then(|a| a.as_object()).ok_or_else(|| anyhow!("EXT_mesh_gpu_instancing without attributes"))?;
    let doc_accessor = |name: &str| -> Option<usize> { attrs.get(name).and_then(|v| v.as_u64()).map(|v| v as usize) };
    let read = |ctx: &Ctx, idx: usize, comps: usize| -> Result<Vec<f32>> { read_floats(ctx, idx, comps) };
    let t = doc_accessor("TRANSLATION").map(|i| read(ctx, i, 3)).transpose()?;
    let r = doc_accessor("ROTATION").map(|i| read(ctx, i, 4)).transpose()?;
    let s = doc_accessor("SCALE").map(|i| read(ctx, i, 3)).transpose()?;
    let n = [t.as_ref().map(|v| v.len() / 3), r.as_ref().map(|v| v.len() / 4), s.as_ref().map(|v| v.len() / 3)].into_iter().flatten().min().unwrap_or(0);
    Ok((0..n)
        .map(|i| {
            let tr = t.as_ref().map(|v| Vec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])).unwrap_or(Vec3::ZERO);
            let ro = r.as_ref().map(|v| Quat::from_xyzw(v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]).normalize()).unwrap_or(Quat::IDENTITY);
            let sc = s.as_ref().map(|v| Vec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])).unwrap_or(Vec3::ONE);
            Mat4::from_scale_rotation_translation(sc, ro, tr)
        })
        .collect())
}

/// Read an f32 accessor of `comps` components as a flat list.
fn read_floats(ctx: &Ctx, idx: usize, comps: usize) -> Result<Vec<f32>> {
    use gltf::accessor::{DataType, Dimensions};
    let acc = ctx.doc.accessors().nth(idx).ok_or_else(|| anyhow!("instancing refers to missing accessor {idx}"))?;
    super::gltf_accessors::check_in_bounds(&acc, ctx.buffers)?;
    let dims_ok = matches!((acc.dimensions(), comps), (Dimensions::Vec3, 3) | (Dimensions::Vec4, 4));
    if acc.data_type() != DataType::F32 || !dims_ok {
        bail!("EXT_mesh_gpu_instancing accessor {idx}: only float VEC3/VEC4 is supported");
    }
    let buffers = ctx.buffers;
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    let out: Option<Vec<f32>> = if comps == 3 {
        gltf::accessor::Iter::<[f32; 3]>::new(acc, get).map(|it| it.flatten().collect())
    } else {
        gltf::accessor::Iter::<[f32; 4]>::new(acc, get).map(|it| it.flatten().collect())
    };
    out.ok_or_else(|| anyhow!("cannot read instancing accessor {idx}"))
}

fn add_mesh(ctx: &mut Ctx, mesh: &gltf::Mesh, world: Mat4) -> Result<()> {
    let flip = world.determinant() < 0.0;
    for prim in mesh.primitives() {
        if prim.mode() != gltf::mesh::Mode::Triangles {
            ctx.unsupported.insert(format!("primitive mode {:?}", prim.mode()));
            continue;
        }
        let prim_id = ctx.prims;
        ctx.prims += 1;
        let material = match prim.material().index() {
            Some(i) => i as u32,
            None => *ctx.default_material.get_or_insert(ctx.n_materials),
        };
        let buffers = ctx.buffers;
        for (_, acc) in prim.attributes() {
            super::gltf_accessors::check_in_bounds(&acc, buffers).map_err(|e| anyhow!("mesh {}: {e}", mesh.index()))?;
        }
        if let Some(acc) = prim.get(&gltf::Semantic::Positions) {
            super::gltf_accessors::check_positions(&acc).map_err(|e| anyhow!("mesh {}: {e}", mesh.index()))?;
        }
        if let Some(acc) = prim.indices() {
            super::gltf_accessors::check_indices(&acc).map_err(|e| anyhow!("mesh {}: {e}", mesh.index()))?;
            super::gltf_accessors::check_in_bounds(&acc, buffers).map_err(|e| anyhow!("mesh {}: {e}", mesh.index()))?;
        } else if prim.get(&gltf::Semantic::Positions).is_some_and(|p| !p.count().is_multiple_of(3)) {
            bail!("mesh {}: a primitive without indices has a vertex count that is not a whole number of triangles", mesh.index());
        }
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let positions: Vec<Vec3> = match reader.read_positions() {
            Some(p) => p.map(|p| world.transform_point3(Vec3::from(p))).collect(),
            None => bail!("mesh {} has a primitive without POSITION", mesh.index()),
        };
        let uvs: Vec<Vec2> = match reader.read_tex_coords(0) {
            Some(t) => t.into_f32().map(Vec2::from).collect(),
            None => vec![Vec2::ZERO; positions.len()],
        };
        if uvs.len() != positions.len() {
            bail!("mesh {}: TEXCOORD_0 count differs from POSITION count", mesh.index());
        }
        // Normals transform by the inverse transpose; a vertex normal that is
        // zero or not finite there makes its triangles flat.
        let normal_matrix = glam::Mat3::from_mat4(world).inverse().transpose();
        let normals: Option<Vec<Vec3>> = reader.read_normals().map(|n| n.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero()).collect());
        if normals.as_ref().is_some_and(|n| n.len() != positions.len()) {
            bail!("mesh {}: NORMAL count differs from POSITION count", mesh.index());
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..positions.len() as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            bail!("mesh {}: index {} out of range ({} vertices)", mesh.index(), bad, positions.len());
        }
        // A normal map needs a frame per vertex: the file's TANGENTs (w = ±1,
        // the handedness, flips with a mirroring transform) or generated ones.
        let normal_mapped = ctx.normal_mapped.get(material as usize).copied().unwrap_or(false);
        let mut tangents: Option<Vec<Vec4>> = None;
        if normal_mapped {
            let world3 = glam::Mat3::from_mat4(world);
            let sign = if flip { -1.0 } else { 1.0 };
            tangents = match reader.read_tangents() {
                Some(t) => Some(t.map(|t| (world3 * Vec3::new(t[0], t[1], t[2])).normalize_or_zero().extend(if t[3] < 0.0 { -sign } else { sign })).collect()),
                None if normals.is_some() => Some(generate_tangents(&positions, &uvs, normals.as_deref().unwrap_or_default(), &indices)),
                None => None,
            };
            if tangents.as_ref().is_some_and(|t| t.len() != positions.len()) {
                bail!("mesh {}: TANGENT count differs from POSITION count", mesh.index());
            }
            if normals.is_none() {
                ctx.unsupported.insert("normal maps on primitives without NORMAL (shaded flat)".into());
            }
        }
        for tri in indices.chunks_exact(3) {
            let mut id = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
            if flip {
                id.swap(1, 2);
            }
            ctx.triangles.push(Triangle {
                p: [positions[id[0]], positions[id[1]], positions[id[2]]],
                uv: [uvs[id[0]], uvs[id[1]], uvs[id[2]]],
                material,
                prim: prim_id,
                normals: normals.as_ref().map(|n| id.map(|i| n[i])).filter(|n| n.iter().all(|v| v.is_finite() && *v != Vec3::ZERO)),
                tangents: tangents.as_ref().map(|t| id.map(|i| t[i])).filter(|t| t.iter().all(|v| v.is_finite() && v.truncate() != Vec3::ZERO)),
            });
        }
    }
    Ok(())
}

/// Per-vertex tangents from the texture coordinates (Lengyel 2001, the
/// construction MikkTSpace refines): each triangle's ∂p/∂u and ∂p/∂v summed
/// at its vertices, T made orthogonal to the vertex normal, w = ±1 the
/// handedness of (T, N × T) against ∂p/∂v. Not bit-identical to MikkTSpace
/// where tangents differ across a vertex's triangles. A vertex without a
/// usable UV gradient gets any unit tangent orthogonal to its normal.
fn generate_tangents(positions: &[Vec3], uvs: &[Vec2], normals: &[Vec3], indices: &[u32]) -> Vec<Vec4> {
    let mut t = vec![Vec3::ZERO; positions.len()];
    let mut b = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let [i0, i1, i2] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let (e1, e2) = (positions[i1] - positions[i0], positions[i2] - positions[i0]);
        let (d1, d2) = (uvs[i1] - uvs[i0], uvs[i2] - uvs[i0]);
        let det = d1.x * d2.y - d2.x * d1.y;
        if det == 0.0 || !det.is_finite() {
            continue;
        }
        let (tu, tv) = ((e1 * d2.y - e2 * d1.y) / det, (e2 * d1.x - e1 * d2.x) / det);
        for i in [i0, i1, i2] {
            t[i] += tu;
            b[i] += tv;
        }
    }
    (0..positions.len())
        .map(|i| {
            let n = normals[i];
            let tt = (t[i] - n * n.dot(t[i])).normalize_or_zero();
            let tt = if tt == Vec3::ZERO { n.any_orthonormal_vector() } else { tt };
            let w = if n.cross(tt).dot(b[i]) < 0.0 { -1.0 } else { 1.0 };
            tt.extend(w)
        })
        .collect()
}

//! The scene as host arrays in the GPU's layout (twins of the declarations
//! in `shaders/common.wgsl`), before upload; also read by `omis info` and
//! the kernel generator for baked geometry.

use super::compact_bvh::{compact_nodes, CompactNode};
use crate::mis::selection::LightSelection;
use crate::scene::Scene;

/// Element counts of the scene arrays a kernel reads through uniform buffers
/// (BVH nodes, triangle vec4s, materials, emitter and selection vec4s; each
/// padded to a power of two so similar scenes share a shader). When they are
/// used: `plan::scene_memory`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct UniformScene {
    pub nodes: u32,
    pub tris: u32,
    pub materials: u32,
    pub emitters: u32,
    /// Light-selection table vec4s.
    pub selection: u32,
}

/// WGSL `Material`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialGpu {
    pub base_color: [f32; 4],
    /// metallic, roughness, specularFactor, doubleSided (0/1)
    pub mrsd: [f32; 4],
    /// emitted radiance, normal-map scale
    pub emissive: [f32; 4],
    /// baseColor, metallicRoughness, emissive, normal texture ids (u32::MAX = none)
    pub tex: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<MaterialGpu>() == 64);

pub const NONE: u32 = u32::MAX;

/// Host-side arrays before upload (also used by `omis info` and tests).
pub struct SceneArrays {
    /// The BVH with quantised child boxes (`compact_bvh`); empty when a leaf
    /// is over the layout's limit (`check_fits` reports it).
    pub nodes: Vec<CompactNode>,
    pub tris: Vec<[f32; 4]>,
    pub tri_uv: Vec<[f32; 4]>,
    pub materials: Vec<MaterialGpu>,
    pub emitters: Vec<[f32; 4]>,
    pub selection: Vec<[f32; 4]>,
    pub tex_info: Vec<[u32; 4]>,
    pub texels: Vec<u32>,
    /// The records of the bindings a light type's scene file packs
    /// (`features::Source::Scene`), by slot.
    pub packed: Vec<(u32, Vec<[f32; 4]>)>,
    /// Per triangle (n0, 1 | 0 = flat), (n1, 0), (n2, 0) when some triangle
    /// has vertex normals (shaders/normals.wgsl); else one zero vec4.
    pub tri_n: Vec<[f32; 4]>,
    /// Per triangle its vertex tangents (t, w = ±1; w = 0: none) when some
    /// triangle has them (normal maps, shaders/normals.wgsl); else one zero vec4.
    pub tri_t: Vec<[f32; 4]>,
    /// Per material its alpha cutoff, −1 when opaque (shaders/alpha.wgsl).
    pub alpha_cutoff: Vec<f32>,
    /// The light BVH (`mis::light_bvh`, shaders/light_bvh.wgsl): a header
    /// (leaf table base, nodes), 3 vec4u per node, then per scene triangle its
    /// leaf (`NONE`: no emitter), 4 to a vec4u; the header alone without emitters.
    pub light_tree: Vec<[u32; 4]>,
}

impl SceneArrays {
    /// The arrays of this file's layouts; `packed` is filled by
    /// `SceneArrays::new` (src/gpu/features.rs) from the binding rows.
    pub(super) fn core(scene: &Scene, selection: &LightSelection) -> SceneArrays {
        let mut tris = Vec::with_capacity(scene.triangles.len() * 3);
        let mut tri_uv = Vec::with_capacity(scene.triangles.len() * 2);
        for (i, t) in scene.triangles.iter().enumerate() {
            let e1 = t.p[1] - t.p[0];
            let e2 = t.p[2] - t.p[0];
            tris.push([t.p[0].x, t.p[0].y, t.p[0].z, f32::from_bits(t.material)]);
            tris.push([e1.x, e1.y, e1.z, scene.emitters.pmf_in_emitter[i]]);
            tris.push([e2.x, e2.y, e2.z, f32::from_bits(scene.emitters.of_triangle[i].unwrap_or(NONE))]);
            tri_uv.push([t.uv[0].x, t.uv[0].y, t.uv[1].x, t.uv[1].y]);
            tri_uv.push([t.uv[2].x, t.uv[2].y, 0.0, 0.0]);
        }
        let tex_id = |t: Option<u32>| t.unwrap_or(NONE);
        let materials = scene
            .materials
            .iter()
            .map(|m| MaterialGpu {
                base_color: m.base_color.to_array(),
                mrsd: [m.metallic, m.roughness, m.specular, m.double_sided as u32 as f32],
                emissive: [m.emissive.x, m.emissive.y, m.emissive.z, m.normal_scale],
                tex: [tex_id(m.base_color_tex), tex_id(m.metallic_roughness_tex), tex_id(m.emissive_tex), tex_id(m.normal_tex)],
            })
            .collect();
        // Emitters: E headers (first entry, triangle count), then per emitter its
        // triangle alias table entries (q, alias (local), triangle, pmf).
        let e = &scene.emitters;
        let mut emitters: Vec<[f32; 4]> = Vec::with_capacity(e.len() + e.triangle_count());
        let mut first = e.len() as u32;
        for em in &e.list {
            emitters.push([f32::from_bits(first), f32::from_bits(em.triangles.len() as u32), 0.0, 0.0]);
            first += em.triangles.len() as u32;
        }
        for em in &e.list {
            for k in 0..em.triangles.len() {
                emitters.push([em.table.q[k], f32::from_bits(em.table.alias[k]), f32::from_bits(em.triangles[k]), em.table.pmf[k]]);
            }
        }
        // Selection distributions over emitters, E entries each: (q, alias, pmf, -).
        let bvh = selection.bvh.clone();
        let dists = &selection.dists;
        let mut selection = Vec::with_capacity(dists.len() * e.len());
        for d in dists {
            for k in 0..d.len() {
                selection.push([d.q[k], f32::from_bits(d.alias[k]), d.pmf[k], 0.0]);
            }
        }
        let mut tex_info = Vec::new();
        let mut texels = Vec::new();
        for t in &scene.textures {
            tex_info.push([texels.len() as u32, t.width, t.height, t.srgb as u32]);
            texels.extend(t.texels.iter().map(|c| u32::from_le_bytes(*c)));
        }
        let nodes = compact_nodes(&scene.bvh).unwrap_or_default();
        let mut tri_n = vec![[0.0; 4]];
        if scene.triangles.iter().any(|t| t.normals.is_some()) {
            tri_n = Vec::with_capacity(3 * scene.triangles.len());
            for t in &scene.triangles {
                let (n, has) = t.normals.map_or(([glam::Vec3::ZERO; 3], 0.0), |n| (n, 1.0));
                tri_n.push([n[0].x, n[0].y, n[0].z, has]);
                tri_n.push([n[1].x, n[1].y, n[1].z, 0.0]);
                tri_n.push([n[2].x, n[2].y, n[2].z, 0.0]);
            }
        }
        let mut tri_t = vec![[0.0; 4]];
        if scene.triangles.iter().any(|t| t.tangents.is_some()) {
            tri_t = scene.triangles.iter().flat_map(|t| t.tangents.map_or([[0.0; 4]; 3], |v| v.map(|v| v.to_array()))).collect();
        }
        let alpha_cutoff = scene.materials.iter().map(|m| m.alpha_cutoff.unwrap_or(-1.0)).collect();
        // The light BVH: a header (leaf table base, nodes), 3 vec4u per node,
        // then the per-triangle leaf table, 4 to a vec4u.
        let base = 1 + 3 * bvh.nodes.len() as u32;
        let mut light_tree: Vec<[u32; 4]> = vec![[base, bvh.nodes.len() as u32, 0, 0]];
        light_tree.extend_from_slice(bytemuck::cast_slice::<[u32; 12], [u32; 4]>(&bvh.nodes));
        if !bvh.is_empty() {
            light_tree.extend(bvh.leaf_of.chunks(4).map(|c| [0, 1, 2, 3].map(|k| c.get(k).copied().unwrap_or(NONE))));
        }
        SceneArrays { nodes, tris, tri_uv, materials, emitters, selection, tex_info, texels, packed: Vec::new(), tri_n, tri_t, alpha_cutoff, light_tree }
    }
}

//! The scene as host arrays in the GPU's layout (twins of the declarations
//! in `shaders/common.wgsl`), before upload; also read by `omis info` and
//! the kernel generator for baked geometry.

use super::compact_bvh::{compact_nodes, CompactNode};
use crate::mis::light_bvh::LightBvh;
use crate::mis::light_bvh_trained::TrainedCut;
use crate::mis::light_select::LightSelection;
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

/// Words per material in `SceneArrays::material_words`.
pub const MATERIAL_WORDS: usize = 19;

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
    /// Per material `MATERIAL_WORDS` words: its alpha cutoff, −1 when
    /// opaque (shaders/alpha.wgsl); its transmission, ior, 1 with a volume,
    /// transmission texture id and σ (shaders/transmission.wgsl); its
    /// clearcoat factor, roughness and their texture ids (shaders/clearcoat.wgsl);
    /// its dielectric f0 before its texture, the specular and specular
    /// colour texture ids (shaders/specular_color.wgsl); the coat's normal
    /// map id and scale (shaders/clearcoat.wgsl).
    pub material_words: Vec<f32>,
    /// The light BVH (`mis::light_bvh`, shaders/light_bvh.wgsl) and its
    /// trained cut (`mis::light_bvh_trained`): `light_tree`'s layout.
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
        let (bvh, cut) = (selection.bvh.clone(), selection.cut.clone());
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
        let material_words = scene
            .materials
            .iter()
            .flat_map(|m| {
                let s = m.sigma();
                let tex = f32::from_bits(tex_id(m.transmission_tex));
                let (ct, crt) = (f32::from_bits(tex_id(m.clearcoat_tex)), f32::from_bits(tex_id(m.clearcoat_roughness_tex)));
                let glass = [m.alpha_cutoff.unwrap_or(-1.0), m.transmission, m.ior, m.has_volume() as u32 as f32, tex, s.x, s.y, s.z];
                let coat = [m.clearcoat, m.clearcoat_roughness, ct, crt];
                let f0 = m.specular_f0();
                let specular = [f0.x, f0.y, f0.z, f32::from_bits(tex_id(m.specular_tex)), f32::from_bits(tex_id(m.specular_color_tex))];
                let coat_normal = [f32::from_bits(tex_id(m.clearcoat_normal_tex)), m.clearcoat_normal_scale];
                glass.into_iter().chain(coat).chain(specular).chain(coat_normal)
            })
            .collect();
        let light_tree = light_tree(&bvh, &cut);
        SceneArrays { nodes, tris, tri_uv, materials, emitters, selection, tex_info, texels, packed: Vec::new(), tri_n, tri_t, material_words, light_tree }
    }
}

/// vec4u words of the light tree's header.
pub const LIGHT_TREE_HEADER: u32 = 4;

/// The light BVH and its cut as the GPU reads them: a header of
/// `LIGHT_TREE_HEADER` vec4u — (leaf table base, nodes, cut base, cut
/// nodes), (grid min, cells), (grid cells per unit, tables base), (grid
/// dims, 0) — then 3 vec4u per node, the per-scene-triangle leaf table (its
/// leaf, `NONE`: no emitter; 4 to a vec4u), the cut's nodes (4 to a vec4u)
/// and per grid cell a distribution over them: (q, alias, pmf, 0) per node.
/// The header alone without emitters.
fn light_tree(bvh: &LightBvh, cut: &TrainedCut) -> Vec<[u32; 4]> {
    let f = |x: f32| x.to_bits();
    let nodes = bvh.nodes.len() as u32;
    let leaves = if bvh.is_empty() { 0 } else { bvh.leaf_of.len().div_ceil(4) as u32 };
    let k = cut.nodes.len() as u32;
    let leaf_base = LIGHT_TREE_HEADER + 3 * nodes;
    let cut_base = leaf_base + leaves;
    let tables_base = cut_base + k.div_ceil(4);
    let g = &cut.grid;
    let mut w: Vec<[u32; 4]> = vec![
        [leaf_base, nodes, cut_base, k],
        [f(g.min.x), f(g.min.y), f(g.min.z), g.cells() as u32],
        [f(g.inv_cell.x), f(g.inv_cell.y), f(g.inv_cell.z), tables_base],
        [g.dims[0], g.dims[1], g.dims[2], 0],
    ];
    w.extend_from_slice(bytemuck::cast_slice::<[u32; 12], [u32; 4]>(&bvh.nodes));
    if !bvh.is_empty() {
        w.extend(bvh.leaf_of.chunks(4).map(|c| [0, 1, 2, 3].map(|k| c.get(k).copied().unwrap_or(NONE))));
    }
    w.extend(cut.nodes.chunks(4).map(|c| [0, 1, 2, 3].map(|k| c.get(k).copied().unwrap_or(NONE))));
    for t in &cut.tables {
        w.extend((0..t.len()).map(|i| [f(t.q[i]), t.alias[i], f(t.pmf[i]), 0]));
    }
    w
}

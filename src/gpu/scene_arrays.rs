//! The scene as host arrays in the GPU's layout (twins of the declarations
//! in `shaders/common.wgsl`), before upload; also read by `omis info` and
//! the kernel generator for baked geometry.

use super::compact_bvh::{check_leaves, compact_nodes, CompactNode};
use crate::mis::selection::LightSelection;
use crate::scene::Scene;
use anyhow::{bail, Result};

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

impl UniformScene {
    /// Bytes of each padded array: nodes, triangles, materials, emitters, selection.
    pub fn bytes(&self) -> [u64; 5] {
        [self.nodes as u64 * 48, self.tris as u64 * 16, self.materials as u64 * 64, self.emitters as u64 * 16, self.selection as u64 * 16]
    }
}

/// WGSL `Material`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialGpu {
    pub base_color: [f32; 4],
    /// metallic, roughness, specularFactor, doubleSided (0/1)
    pub mrsd: [f32; 4],
    /// emitted radiance (w unused)
    pub emissive: [f32; 4],
    /// baseColor, metallicRoughness, emissive texture ids (u32::MAX = none), unused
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
    /// The environment map (shaders/env.wgsl): (W, H, cos ρ, sin ρ), then per
    /// texel (r, g, b, pmf), row-major, then its CDFs four floats per vec4:
    /// over rows (H + 1), then per row over columns (W + 1 each). One zero
    /// vec4 without a map.
    pub env: Vec<[f32; 4]>,
}

impl SceneArrays {
    pub fn new(scene: &Scene, selection: &LightSelection) -> SceneArrays {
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
                emissive: [m.emissive.x, m.emissive.y, m.emissive.z, 0.0],
                tex: [tex_id(m.base_color_tex), tex_id(m.metallic_roughness_tex), tex_id(m.emissive_tex), 0],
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
        let mut env = vec![[0.0; 4]];
        if let Some(e) = &scene.environment {
            env = vec![[e.width as f32, e.height as f32, e.rotation.cos(), e.rotation.sin()]];
            env.extend(e.texels.iter().zip(&e.pmf).map(|(t, p)| [t.x, t.y, t.z, *p]));
            let cdf: Vec<f32> = e.row_cdf.iter().chain(&e.col_cdf).copied().collect();
            env.extend(cdf.chunks(4).map(|c| std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0))));
        }
        SceneArrays { nodes, tris, tri_uv, materials, emitters, selection, tex_info, texels, env }
    }
}

impl SceneArrays {
    /// Byte sizes of the storage buffers, by label.
    pub fn sizes(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("bvh nodes", std::mem::size_of_val(&self.nodes[..]) as u64),
            ("triangles", std::mem::size_of_val(&self.tris[..]) as u64),
            ("triangle uvs", std::mem::size_of_val(&self.tri_uv[..]) as u64),
            ("materials", std::mem::size_of_val(&self.materials[..]) as u64),
            ("emitters", std::mem::size_of_val(&self.emitters[..]) as u64),
            ("light selection", std::mem::size_of_val(&self.selection[..]) as u64),
            ("texture info", std::mem::size_of_val(&self.tex_info[..]) as u64),
            ("texels", std::mem::size_of_val(&self.texels[..]) as u64),
            ("environment map", std::mem::size_of_val(&self.env[..]) as u64),
        ]
    }

    /// Every buffer must fit one storage binding of the device.
    pub fn check_fits(&self, scene: &Scene, limits: &wgpu::Limits) -> Result<()> {
        check_leaves(&scene.bvh)?;
        let limit = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        for (label, len) in self.sizes() {
            if len > limit {
                bail!(
                    "scene over device limits: {label} need {:.1} MiB, the adapter binds at most {:.1} MiB per buffer",
                    len as f64 / 1048576.0,
                    limit as f64 / 1048576.0
                );
            }
        }
        Ok(())
    }
}

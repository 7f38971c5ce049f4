//! The scene arrays as the sample pass binds them: each scene binding's
//! bytes (`features::scene_bindings`), sizes and packs, checked against the
//! device's limits.

use super::compact_bvh::check_leaves;
use super::features::{scene_base_words, scene_bindings, Source, PACKS};
use super::scene_arrays::{SceneArrays, UniformScene};
use crate::mis::light_select::LightSelection;
use crate::scene::Scene;
use anyhow::{bail, Result};

/// The scene arrays' sizes, from their bindings.
impl SceneArrays {
    /// The host arrays of every scene binding of `scene`.
    pub fn new(scene: &Scene, selection: &LightSelection) -> SceneArrays {
        let mut a = SceneArrays::core(scene, selection);
        a.packed = scene_bindings().filter_map(|(_, b)| if let Source::Scene(pack) = b.source { Some((b.slot, pack(scene))) } else { None }).collect();
        a
    }

    /// Byte sizes of the storage buffers, by label (`scene_bindings`).
    pub fn sizes(&self) -> Vec<(&'static str, u64)> {
        scene_bindings().map(|(_, b)| (b.label, b.bytes(self).len() as u64)).collect()
    }

    /// Each scene binding's base word (16 bytes) in its pack and the packs'
    /// bytes, in `PACKS`' order. Every array is in its pack, also those a
    /// scene with uniform arrays binds as uniforms (at most 64 KiB each), so
    /// a variant without uniform arrays can read the same buffers.
    pub fn packs(&self) -> (Vec<u32>, Vec<Vec<u8>>) {
        let mut packs: Vec<Vec<u8>> = PACKS.iter().map(|_| Vec::new()).collect();
        let mut base = vec![0u32; 4 * scene_base_words()];
        for (k, (_, b)) in scene_bindings().enumerate() {
            let p = &mut packs[b.pack as usize];
            base[k] = (p.len() / 16) as u32;
            p.extend_from_slice(b.bytes(self));
            p.resize(p.len().next_multiple_of(16), 0);
        }
        (base, packs)
    }

    /// Every buffer must fit one storage binding of the device (`packed`:
    /// every pack).
    pub fn check_fits(&self, scene: &Scene, limits: &wgpu::Limits, packed: bool) -> Result<()> {
        check_leaves(&scene.bvh)?;
        let limit = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let sizes: Vec<(&str, u64)> = if packed {
            let (_, packs) = self.packs();
            PACKS.iter().zip(packs).map(|(r, p)| (r.label, p.len() as u64)).collect()
        } else {
            self.sizes()
        };
        for (label, len) in sizes {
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

impl UniformScene {
    /// Bytes of each padded array (the scene bindings that may be uniform).
    pub fn bytes(&self) -> Vec<u64> {
        scene_bindings().filter_map(|(_, b)| b.uniform.map(|len| len(self) as u64 * b.stride)).collect()
    }
}

//! The kernel features and the sample pass's bindings: one row each, and
//! the only place binding numbers are written. `Variant` (its flags,
//! `GENERAL`, `covers`, `Display`, override constants), the composed module
//! list (`compose`), the generated binding declarations, the bind group
//! layouts and bind groups (`sample_pass`) and the scene's buffers
//! (`scene_buffers`) are all derived from these tables.
//!
//! Adding a kernel feature: one `Feature` variant and one `FEATURES` row
//! (its WGSL module and `_none` twin, the scene arrays it binds, the
//! override constant it sets, when a render needs it), plus its arrays in
//! `SceneArrays` — or, for a light type, packed by its scene file
//! (`Source::Scene`).

use super::scene_arrays::{SceneArrays, UniformScene};
use crate::scene::{punctual, Environment, Scene};
use crate::settings::Settings;

/// A kernel feature: code and bindings a render has only when its scene or
/// method needs them (software rasterisers run both sides of every branch,
/// so code that is not there is run time saved).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Feature {
    /// Some material has a specular lobe (metallic > 0 or specularFactor > 0).
    Ggx,
    /// Some material has a texture.
    Textures,
    /// More than one emitter: the light-selection tables.
    SelectionTables,
    /// A technique selects triangles by the light BVH (`light-bvh`, or
    /// below a node of its trained cut).
    LightBvh,
    /// A technique selects a node of the light BVH's trained cut (`light-bvh-trained`).
    LightBvhTrained,
    /// The scene has an environment map or a technique samples one: rays
    /// that leave the scene read it.
    Environment,
    /// The scene has punctual lights.
    Punctual,
    /// Some triangle has vertex normals.
    Normals,
    /// Some material has an alpha cutout.
    Alpha,
    /// Some material transmits (KHR_materials_transmission): glass.
    Transmission,
    /// Some material has a clear coat (KHR_materials_clearcoat).
    Clearcoat,
    /// Some opaque material has a dielectric f0 of its own
    /// (KHR_materials_specular colour or textures, KHR_materials_ior).
    SpecularColor,
    /// The optimal-MIS sums (A, b) are accumulated.
    OptimalSums,
    /// The AOV sums are accumulated.
    AovSums,
    /// Paths beyond direct light (`--max-depth` ≠ 2): the vertex loop.
    Paths,
    /// Emitters overlap in one plane (`Scene::overlapping_emitters`): light
    /// samples count where their emitter is the first surface, ties to the
    /// lower triangle index in every closest hit.
    Coincident,
    /// Adaptive allocation (`--allocation adaptive`): the sums under counts
    /// that change, and (with the counts not fixed) each pixel's counts.
    Allocation,
    /// The pilot of an adaptive render: the moments of every menu entry
    /// (turned on by the render for its pilot, never by the plan).
    Pilot,
}

/// A WGSL file of shaders/: its name and text.
pub type Shader = (&'static str, &'static str);

macro_rules! shader {
    ($name:literal) => {
        ($name, include_str!(concat!("../../shaders/", $name)))
    };
}

/// A scene array bound to the sample pass (read-only).
pub struct SceneBinding {
    pub slot: u32,
    /// The WGSL variable.
    pub name: &'static str,
    /// The WGSL element type.
    pub ty: &'static str,
    /// The buffer's label, also in `omis info` and the over-limit error.
    pub label: &'static str,
    /// A comment on the layout, written above the declaration.
    pub doc: &'static str,
    /// Some: on CPU adapters it may be a fixed-size uniform array of this
    /// many elements (`UniformScene`), else it is always a storage buffer.
    pub uniform: Option<fn(&UniformScene) -> u32>,
    /// Bytes per element (uniform arrays are padded to their length).
    pub stride: u64,
    /// Its host array.
    pub source: Source,
    /// A core binding read only by these features' modules: declared only
    /// when one of them is on (empty: always, or with its row's feature).
    pub read_by: &'static [Feature],
    /// The storage buffer that holds it when the scene's arrays are packed
    /// (`plan::SceneMemory::packed`).
    pub pack: Pack,
}

/// A storage buffer holding several scene arrays, each at a base (in
/// 16-byte words) read from the uniform `scene_base`: the scene's arrays
/// when the device binds too few storage buffers for one each (WebGPU's
/// default limit is 8 per stage; `plan::SceneMemory::packed`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pack {
    /// The BVH and the triangles' positions, normals and tangents.
    Geometry,
    /// Materials, uvs, the materials' words and texture headers.
    Shading,
    /// The textures' texels.
    Texels,
    /// Emitters, selection tables, the environment map, punctual lights.
    Lights,
}

/// One packed buffer: its slot, WGSL variable and label.
pub struct PackRow {
    pub pack: Pack,
    pub slot: u32,
    pub name: &'static str,
    pub label: &'static str,
}

/// Every packed buffer, in `Pack`'s order.
pub const PACKS: &[PackRow] = &[
    PackRow { pack: Pack::Geometry, slot: 17, name: "packed_geometry", label: "packed geometry" },
    PackRow { pack: Pack::Shading, slot: 18, name: "packed_shading", label: "packed shading" },
    PackRow { pack: Pack::Texels, slot: 19, name: "packed_texels", label: "packed texels" },
    PackRow { pack: Pack::Lights, slot: 20, name: "packed_lights", label: "packed lights" },
];

/// Where a scene binding's data comes from.
pub enum Source {
    /// An array of `SceneArrays` (src/gpu/scene_arrays.rs).
    Arrays(fn(&SceneArrays) -> &[u8]),
    /// Records a light type's scene file packs in the layout its WGSL
    /// module reads (kept in `SceneArrays::packed`).
    Scene(fn(&Scene) -> Vec<[f32; 4]>),
}

impl SceneBinding {
    /// Whether it is a uniform array when the scene's memory has uniform arrays (`uniform_scene`).
    pub fn is_uniform(&self, uniform_scene: bool) -> bool {
        uniform_scene && self.uniform.is_some()
    }

    /// The row of the pack that holds it when the arrays are packed.
    pub fn pack_row(&self) -> &'static PackRow {
        &PACKS[self.pack as usize]
    }

    /// Its data in `a`.
    pub fn bytes<'a>(&self, a: &'a SceneArrays) -> &'a [u8] {
        match self.source {
            Source::Arrays(f) => f(a),
            Source::Scene(_) => a.packed.iter().find(|(slot, _)| *slot == self.slot).map_or(&[], |(_, v)| cast(v)),
        }
    }
}

/// One kernel feature's row.
pub struct FeatureRow {
    pub feature: Feature,
    /// Its name in `Variant`'s display (`name=on|off`).
    pub name: &'static str,
    /// The pipeline-overridable boolean (shaders/common.wgsl) that carries it.
    pub constant: Option<&'static str>,
    /// The module composed when it is on and its `_none` twin when it is off.
    pub modules: Option<(Shader, Shader)>,
    /// The scene arrays it binds (declared only when on).
    pub bindings: &'static [SceneBinding],
    /// A light type no technique samples (delta lights): the function of
    /// its module that adds its light at a shading point, outside the MIS
    /// combination (`fn f(sh: Shading) -> vec3f`), called through the
    /// generated `delta_lights` (`compose`).
    pub delta: Option<&'static str>,
    /// Whether a render of `scene` with `settings` needs it.
    pub needed: fn(&Scene, &Settings) -> bool,
}

/// The kernel feature whose row composes WGSL module `stem` (`shaders/{stem}.wgsl`).
pub fn feature_module(stem: &str) -> Option<&'static FeatureRow> {
    FEATURES.iter().find(|r| r.modules.is_some_and(|(on, _)| on.0.strip_suffix(".wgsl") == Some(stem)))
}

fn cast<T: bytemuck::Pod>(v: &[T]) -> &[u8] {
    bytemuck::cast_slice(v)
}

/// The scene arrays every kernel binds.
pub const CORE_BINDINGS: &[SceneBinding] = &[
    SceneBinding {
        slot: 1,
        name: "nodes",
        pack: Pack::Geometry,
        ty: "BvhNode",
        label: "bvh nodes",
        doc: "",
        uniform: Some(|u| u.nodes),
        stride: 48,
        source: Source::Arrays(|a| cast(&a.nodes)),
        read_by: &[],
    },
    SceneBinding {
        slot: 2,
        name: "tris",
        pack: Pack::Geometry,
        ty: "vec4f",
        label: "triangles",
        doc: "Per triangle 3 × vec4: (p0, material), (e1, pmf in its emitter), (e2, emitter).",
        uniform: Some(|u| u.tris),
        stride: 16,
        source: Source::Arrays(|a| cast(&a.tris)),
        read_by: &[],
    },
    SceneBinding {
        slot: 3,
        name: "tri_uv",
        pack: Pack::Shading,
        ty: "vec4f",
        label: "triangle uvs",
        doc: "Per triangle 2 × vec4: (uv0, uv1), (uv2, -, -).",
        uniform: None,
        stride: 16,
        source: Source::Arrays(|a| cast(&a.tri_uv)),
        read_by: &[],
    },
    SceneBinding {
        slot: 4,
        name: "materials",
        pack: Pack::Shading,
        ty: "Material",
        label: "materials",
        doc: "",
        uniform: Some(|u| u.materials),
        stride: 64,
        source: Source::Arrays(|a| cast(&a.materials)),
        read_by: &[],
    },
    SceneBinding {
        slot: 5,
        name: "emitters",
        pack: Pack::Lights,
        ty: "vec4f",
        label: "emitters",
        doc: "E headers (first entry, triangle count), then per emitter its triangles'\n// alias table (q, alias (local), triangle, pmf in emitter).",
        uniform: Some(|u| u.emitters),
        stride: 16,
        source: Source::Arrays(|a| cast(&a.emitters)),
        read_by: &[],
    },
    SceneBinding {
        slot: 6,
        name: "tex_info",
        pack: Pack::Shading,
        ty: "vec4u",
        label: "texture info",
        doc: "(texel offset, width, height, srgb) per texture.",
        uniform: None,
        stride: 16,
        source: Source::Arrays(|a| cast(&a.tex_info)),
        read_by: &[],
    },
    SceneBinding {
        slot: 7,
        name: "texels",
        pack: Pack::Texels,
        ty: "u32",
        label: "texels",
        doc: "",
        uniform: None,
        stride: 4,
        source: Source::Arrays(|a| cast(&a.texels)),
        read_by: &[],
    },
    // One binding for the words of the material features (a binding each
    // would count against every device's storage-buffer limit for every
    // scene: the sample pass's layouts hold every binding).
    SceneBinding {
        slot: 16,
        name: "material_words",
        pack: Pack::Shading,
        ty: "f32",
        label: "material words",
        doc: "Per material 19 words: the alpha cutoff (< 0: opaque; shaders/alpha.wgsl), transmission, ior, 1 with a volume,\n// the transmission texture id, σ (shaders/transmission.wgsl), the clearcoat factor, roughness and their texture ids\n// (shaders/clearcoat.wgsl), the dielectric f0 and the specular and specular colour texture ids (shaders/specular_color.wgsl),\n// the coat's normal map id and scale (shaders/clearcoat.wgsl).",
        uniform: None,
        stride: 4,
        source: Source::Arrays(|a| cast(&a.material_words)),
        read_by: &[Feature::Alpha, Feature::Transmission, Feature::Clearcoat, Feature::SpecularColor],
    },
];

/// Every kernel feature, in `Variant`'s display order.
pub const FEATURES: &[FeatureRow] = &[
    FeatureRow {
        feature: Feature::Ggx,
        name: "ggx",
        constant: Some("HAS_GGX"),
        modules: Some((shader!("ggx.wgsl"), shader!("ggx_none.wgsl"))),
        bindings: &[],
        delta: None,
        // The clear coat's lobe and rough glass are GGX too.
        needed: |scene, _| scene.materials.iter().any(|m| m.metallic > 0.0 || m.specular > 0.0 || m.has_clearcoat() || m.transmits()),
    },
    FeatureRow {
        feature: Feature::Textures,
        name: "textures",
        constant: Some("HAS_TEXTURES"),
        modules: None,
        bindings: &[],
        delta: None,
        needed: |scene, _| scene.materials.iter().any(|m| m.textured()),
    },
    FeatureRow {
        feature: Feature::SelectionTables,
        name: "selection-tables",
        constant: None,
        modules: Some((shader!("light_select.wgsl"), shader!("light_select_single.wgsl"))),
        bindings: &[SceneBinding {
            slot: 10,
            name: "selection",
            pack: Pack::Lights,
            ty: "vec4f",
            label: "light selection",
            doc: "Selection distributions over emitters, E entries each: (q, alias, pmf, -).",
            uniform: Some(|u| u.selection),
            stride: 16,
            source: Source::Arrays(|a| cast(&a.selection)),
            read_by: &[],
        }],
        delta: None,
        needed: |scene, _| scene.emitters.len() > 1,
    },
    FeatureRow {
        feature: Feature::LightBvh,
        name: "light-bvh",
        constant: None,
        modules: Some((shader!("light_bvh.wgsl"), shader!("light_bvh_none.wgsl"))),
        bindings: &[SceneBinding {
            slot: 22,
            name: "light_tree",
            pack: Pack::Lights,
            ty: "vec4u",
            label: "light bvh",
            doc: "The light BVH and its trained cut: a header, 3 × vec4u per node, per triangle its leaf, the cut's nodes, its tables (`light_tree` in src/gpu/scene_arrays.rs).",
            uniform: None,
            stride: 16,
            source: Source::Arrays(|a| cast(&a.light_tree)),
            read_by: &[],
        }],
        delta: None,
        needed: |scene, settings| !scene.emitters.is_empty() && settings.selections_need("light-bvh"),
    },
    FeatureRow {
        feature: Feature::LightBvhTrained,
        name: "light-bvh-trained",
        constant: None,
        modules: Some((shader!("light_bvh_trained.wgsl"), shader!("light_bvh_trained_none.wgsl"))),
        // It reads the light-bvh row's `light_tree`.
        bindings: &[],
        delta: None,
        needed: |scene, settings| !scene.emitters.is_empty() && settings.selections_need("light-bvh-trained"),
    },
    FeatureRow {
        feature: Feature::Environment,
        name: "environment",
        constant: None,
        modules: Some((shader!("env.wgsl"), shader!("env_none.wgsl"))),
        bindings: &[SceneBinding {
            slot: 12,
            name: "env_map",
            pack: Pack::Lights,
            ty: "vec4f",
            label: "environment map",
            doc: "The environment map: (W, H, cos ρ, sin ρ), per texel (r, g, b, pmf), then its CDFs (src/scene/env.rs).",
            uniform: None,
            stride: 16,
            source: Source::Scene(|s| Environment::records(s.environment.as_ref())),
            read_by: &[],
        }],
        delta: None,
        needed: |scene, settings| scene.environment.is_some() || settings.samples_environment(),
    },
    FeatureRow {
        feature: Feature::Punctual,
        name: "punctual",
        constant: None,
        modules: Some((shader!("punctual.wgsl"), shader!("punctual_none.wgsl"))),
        bindings: &[SceneBinding {
            slot: 13,
            name: "punctual",
            pack: Pack::Lights,
            ty: "vec4f",
            label: "punctual lights",
            doc: "Punctual lights: (count, -, -, -), then 4 × vec4 per light (shaders/punctual.wgsl).",
            uniform: None,
            stride: 16,
            source: Source::Scene(|s| punctual::records(&s.punctual)),
            read_by: &[],
        }],
        delta: Some("punctual_direct"),
        needed: |scene, _| !scene.punctual.is_empty(),
    },
    FeatureRow {
        feature: Feature::Normals,
        name: "normals",
        constant: None,
        modules: Some((shader!("normals.wgsl"), shader!("normals_none.wgsl"))),
        bindings: &[
            SceneBinding {
                slot: 14,
                name: "tri_n",
                pack: Pack::Geometry,
                ty: "vec4f",
                label: "vertex normals",
                doc: "Per triangle 3 × vec4: (n0, 1 | 0 = flat), (n1, -), (n2, -) (shaders/normals.wgsl).",
                uniform: None,
                stride: 16,
                source: Source::Arrays(|a| cast(&a.tri_n)),
                read_by: &[],
            },
            SceneBinding {
                slot: 15,
                name: "tri_t",
                pack: Pack::Geometry,
                ty: "vec4f",
                label: "vertex tangents",
                doc: "Per triangle 3 × vec4: vertex tangents (t, w = ±1; 0: none) (shaders/normals.wgsl).",
                uniform: None,
                stride: 16,
                source: Source::Arrays(|a| cast(&a.tri_t)),
                read_by: &[],
            },
        ],
        delta: None,
        needed: |scene, _| scene.triangles.iter().any(|t| t.normals.is_some()),
    },
    FeatureRow {
        feature: Feature::Alpha,
        name: "alpha",
        constant: None,
        modules: Some((shader!("alpha.wgsl"), shader!("alpha_none.wgsl"))),
        // It reads the core `material_words`.
        bindings: &[],
        delta: None,
        needed: |scene, _| scene.materials.iter().any(|m| m.alpha_cutoff.is_some()),
    },
    FeatureRow {
        feature: Feature::Transmission,
        name: "transmission",
        constant: None,
        modules: Some((shader!("transmission.wgsl"), shader!("transmission_none.wgsl"))),
        // It reads the core `material_words`.
        bindings: &[],
        delta: None,
        needed: |scene, _| scene.materials.iter().any(|m| m.transmits()),
    },
    FeatureRow {
        feature: Feature::Clearcoat,
        name: "clearcoat",
        constant: None,
        modules: Some((shader!("clearcoat.wgsl"), shader!("clearcoat_none.wgsl"))),
        // It reads the core `material_words`.
        bindings: &[],
        delta: None,
        needed: |scene, _| scene.materials.iter().any(|m| m.has_clearcoat()),
    },
    FeatureRow {
        feature: Feature::SpecularColor,
        name: "specular-color",
        constant: None,
        modules: Some((shader!("specular_color.wgsl"), shader!("specular_color_none.wgsl"))),
        // It reads the core `material_words`.
        bindings: &[],
        delta: None,
        needed: |scene, _| scene.materials.iter().any(|m| m.has_specular_color()),
    },
    FeatureRow {
        feature: Feature::OptimalSums,
        name: "optimal-sums",
        constant: Some("HAS_OPTIMAL"),
        modules: None,
        bindings: &[],
        delta: None,
        needed: |_, settings| settings.estimator().keeps_systems(),
    },
    FeatureRow {
        feature: Feature::AovSums,
        name: "aov-sums",
        constant: Some("HAS_AOV"),
        modules: None,
        bindings: &[],
        delta: None,
        needed: |_, settings| settings.aov && settings.estimator().keeps_systems(),
    },
    FeatureRow {
        feature: Feature::Paths,
        name: "paths",
        constant: Some("HAS_PATHS"),
        modules: Some((shader!("paths.wgsl"), shader!("paths_none.wgsl"))),
        bindings: &[],
        delta: None,
        needed: |_, settings| !settings.path.is_direct(),
    },
    FeatureRow {
        feature: Feature::Coincident,
        name: "coincident",
        constant: Some("HAS_COINCIDENT"),
        modules: None,
        bindings: &[],
        delta: None,
        needed: |scene, _| !scene.overlapping_emitters.is_empty(),
    },
    FeatureRow {
        feature: Feature::Allocation,
        name: "allocation",
        constant: Some("HAS_ALLOCATION"),
        modules: None,
        bindings: &[],
        delta: None,
        needed: |_, settings| settings.allocation.is_adaptive(),
    },
    FeatureRow {
        feature: Feature::Pilot,
        name: "pilot",
        constant: Some("HAS_PILOT"),
        modules: Some((shader!("allocation.wgsl"), shader!("allocation_none.wgsl"))),
        bindings: &[],
        delta: None,
        needed: |_, _| false,
    },
];

/// Every scene binding with the feature that declares it (`None`: every
/// kernel), in declaration order; `SceneBuffers` holds one buffer for each,
/// in this order.
pub fn scene_bindings() -> impl Iterator<Item = (Option<Feature>, &'static SceneBinding)> {
    CORE_BINDINGS.iter().map(|b| (None, b)).chain(FEATURES.iter().flat_map(|r| r.bindings.iter().map(|b| (Some(r.feature), b))))
}

/// Storage buffers the sample pass binds: its sums and last solve, then one
/// per scene array that is not uniform, or the packs.
pub fn storage_buffers(uniform: bool, packed: bool) -> u32 {
    let own = scene_bindings().filter(|(_, b)| !b.is_uniform(uniform)).count();
    2 + if packed { PACKS.len() } else { own } as u32
}

/// Uniform buffers the sample pass binds: its parameters, the uniform
/// scene arrays, and with `packed` the packs' bases.
pub fn uniform_buffers(uniform: bool, packed: bool) -> u32 {
    1 + packed as u32 + scene_bindings().filter(|(_, b)| b.is_uniform(uniform)).count() as u32
}

/// Whether a device with `limits` binds too few storage buffers per stage
/// for one per scene array (beside the uniform ones when `uniform`): the
/// arrays are then packed (`plan::packed`).
pub fn needs_packing(limits: &wgpu::Limits, uniform: bool) -> bool {
    storage_buffers(uniform, false) > limits.max_storage_buffers_per_shader_stage
}

/// vec4u words of `scene_base`: one u32 per scene binding.
pub fn scene_base_words() -> usize {
    scene_bindings().count().div_ceil(4)
}

/// The sample pass's own bindings (not scene arrays).
pub mod pass {
    /// `params: Params`, a uniform with a dynamic offset (one slot per dispatch).
    pub const PARAMS: u32 = 0;
    /// The per-pixel sums, read-write (its element type by the accumulation mode).
    pub const SUMS: u32 = 8;
    /// The last solve's [F, cond, α] per pixel, read-only (optimal-progressive).
    pub const SOLVED: u32 = 9;
    /// The scene's TLAS (ray-query tracing only).
    pub const TLAS: u32 = 11;
    /// Packed scene arrays: each scene binding's base in its pack, in
    /// 16-byte words (`array<vec4u, _>`, binding k at [k / 4][k % 4]).
    pub const SCENE_BASE: u32 = 21;
}

//! WGSL composition: a kernel's source as a list of whole modules — the
//! generated prelude and scene bindings, then files of shaders/ chosen for
//! the kernel variant. No text of a file is patched.

use super::features::{feature_module, scene_bindings, FEATURES};
use super::variant::Variant;
use crate::mis::selection::Selection;
use std::borrow::Cow;

/// How the sample pass adds to shared per-pixel sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtomicMode {
    /// Native `atomicAdd` on `atomic<f32>` (SHADER_FLOAT32_ATOMIC).
    Float,
    /// Portable compare-exchange loop on the u32 bits.
    CompareExchange,
}

impl AtomicMode {
    /// The fast path when the device has it.
    pub fn best(features: wgpu::Features) -> AtomicMode {
        if features.contains(wgpu::Features::SHADER_FLOAT32_ATOMIC) {
            AtomicMode::Float
        } else {
            AtomicMode::CompareExchange
        }
    }
}

/// One WGSL module of a composition: its file name (or the name of the
/// generated text) and its source.
pub type WgslModule = (&'static str, Cow<'static, str>);

/// The modules of the sample pass for a kernel variant, in order: the
/// generated prelude and bindings, then whole files of shaders/ (code a
/// variant does not need is not in its source: each feature of
/// `features::FEATURES` that is off composes its `_none` twin, the BVH's
/// `trace` is left out when the geometry is baked; the rest folds away
/// through override constants). `baked`: the scene's `fn trace`
/// (`BakedGeometry`).
pub fn sample_pass_modules(mode: AtomicMode, variant: &Variant, baked: Option<&str>) -> Vec<WgslModule> {
    use Cow::{Borrowed, Owned};
    macro_rules! shader {
        ($name:literal) => {
            ($name, Borrowed(include_str!(concat!("../../shaders/", $name))))
        };
    }
    let mut m: Vec<WgslModule> = Vec::new();
    if variant.ray_query && baked.is_none() {
        // An enable directive comes before every declaration.
        m.push(("enable wgpu_ray_query (generated)", Borrowed("enable wgpu_ray_query;\n")));
    }
    let accum = match mode {
        _ if variant.owned_pixels => Accumulation::Owned,
        AtomicMode::Float => Accumulation::Float,
        AtomicMode::CompareExchange => Accumulation::CompareExchange,
    };
    m.extend([
        ("prelude (generated)", Owned(super::wgsl_prelude::sample_prelude())),
        shader!("common.wgsl"),
        shader!("rng.wgsl"),
        ("bindings (generated)", Owned(bindings_wgsl(variant, accum, baked.is_none()))),
        shader!("pixel_layout.wgsl"),
        match accum {
            Accumulation::Owned => shader!("accum_owned.wgsl"),
            Accumulation::Float => shader!("accum_float.wgsl"),
            Accumulation::CompareExchange => shader!("accum_cas.wgsl"),
        },
        shader!("texture.wgsl"),
        shader!("bvh.wgsl"),
    ]);
    if baked.is_none() {
        m.push(if variant.ray_query { shader!("rq_trace.wgsl") } else { shader!("bvh_trace.wgsl") });
        m.extend([
            shader!("ray_origin.wgsl"),
            ("emitter_tri.wgsl", Borrowed(super::baked::EMITTER_ARRAYS_WGSL)),
            ("material_arrays.wgsl", Borrowed(super::baked::MATERIAL_ARRAYS_WGSL)),
        ]);
    }
    m.push(shader!("bsdf.wgsl"));
    m.push(shader!("light.wgsl"));
    for r in FEATURES {
        if let Some((on, off)) = r.modules {
            let (name, src) = if variant.has(r.feature) { on } else { off };
            m.push((name, Borrowed(src)));
        }
    }
    // A light selection's module that no feature composes (`mis::Selection::TABLE`),
    // once however many rows share it.
    for r in Selection::TABLE.iter().filter(|r| feature_module(r.module).is_none()) {
        if !m.iter().any(|(name, _)| *name == r.module) {
            m.push((r.module, Borrowed(r.wgsl)));
        }
    }
    m.push(("delta lights (generated)", Owned(delta_lights_wgsl(variant))));
    m.push(shader!("sample_pass.wgsl"));
    if let Some(b) = baked {
        m.push(("baked geometry (generated)", Owned(b.to_string())));
    }
    m
}

/// How the per-pixel sums are added (shaders/accum_*.wgsl).
#[derive(Clone, Copy)]
enum Accumulation {
    /// One invocation per pixel: plain read-modify-write.
    Owned,
    Float,
    CompareExchange,
}

/// The WGSL of the sample pass: `sample_pass_modules` joined.
pub fn sample_pass_wgsl(mode: AtomicMode, variant: &Variant, baked: Option<&str>) -> String {
    joined(&sample_pass_modules(mode, variant, baked))
}

/// The source of a composition: its modules' texts in order.
pub fn joined(modules: &[WgslModule]) -> String {
    modules.iter().map(|(_, src)| src.as_ref()).collect::<Vec<_>>().join("\n")
}

/// The sample pass's bindings (`features`): its parameters, sums and last
/// solve, the TLAS with ray queries, and the scene arrays of the core and
/// of every feature that is on, each read through its generated accessor
/// `fn <name>_at(i: u32) -> <type>`: from its own storage buffer, on CPU
/// adapters from a fixed-size uniform array (`UniformScene`), or, when the
/// variant's scene arrays are packed, from its pack at its base in
/// `scene_base`. The code reading them is the same.
fn bindings_wgsl(variant: &Variant, accum: Accumulation, traced: bool) -> String {
    use super::features::{pass, PACKS};
    let mut s = String::from("// Bindings (generated by src/gpu/compose.rs from src/gpu/features.rs).\n");
    let sums = match accum {
        Accumulation::Owned => "f32",
        Accumulation::Float => "atomic<f32>",
        Accumulation::CompareExchange => "atomic<u32>",
    };
    s += &format!("@group(0) @binding({}) var<uniform> params: Params;\n", pass::PARAMS);
    s += &format!("@group(0) @binding({}) var<storage, read_write> sums: array<{sums}>;\n", pass::SUMS);
    s += "// Per pixel [F.rgb, cond, α (3N)] of the last solve (optimal-progressive).\n";
    s += &format!("@group(0) @binding({}) var<storage, read> solved: array<f32>;\n", pass::SOLVED);
    if variant.ray_query && traced {
        s += &format!("@group(0) @binding({}) var tlas: acceleration_structure;\n", pass::TLAS);
    }
    if variant.packed {
        s += "// The scene arrays packed into a few storage buffers (16-byte words); each array's base word, by its index in the binding table.\n";
        s += &format!("@group(0) @binding({}) var<uniform> scene_base: array<vec4u, {}>;\n", pass::SCENE_BASE, super::features::scene_base_words());
        for p in PACKS {
            s += &format!("@group(0) @binding({}) var<storage, read> {}: array<vec4u>;\n", p.slot, p.name);
        }
    }
    for (k, (feature, b)) in scene_bindings().enumerate() {
        if feature.is_some_and(|f| !variant.has(f)) || (!b.read_by.is_empty() && !b.read_by.iter().any(|&f| variant.has(f))) {
            continue;
        }
        if !b.doc.is_empty() {
            s += &format!("// {}\n", b.doc);
        }
        let (name, ty) = (b.name, b.ty);
        let own = match (b.uniform, variant.uniform) {
            (Some(len), Some(u)) => format!("var<uniform> {name}: array<{ty}, {}>", len(&u)),
            _ if variant.packed => {
                let read = packed_element(ty, b.pack_row().name).unwrap_or_else(|| panic!("{name}: no packed read for {ty}"));
                s += &format!("fn {name}_at(i: u32) -> {ty} {{ let k = scene_base[{}u][{}u]; {read} }}\n", k / 4, k % 4);
                continue;
            }
            _ => format!("var<storage, read> {name}: array<{ty}>"),
        };
        s += &format!("@group(0) @binding({}) {own};\nfn {name}_at(i: u32) -> {ty} {{ return {name}[i]; }}\n", b.slot);
    }
    s
}

/// The body of a packed accessor: element `i` of an array of `ty` whose
/// first word is `k` in the pack `words` (the host's bytes, in place: 16-byte
/// types one or more words each, 4-byte ones four to a word).
fn packed_element(ty: &str, words: &str) -> Option<String> {
    let w = |j: u32, f: bool| {
        let at = if j == 0 { format!("{words}[e]") } else { format!("{words}[e + {j}u]") };
        if f {
            format!("bitcast<vec4f>({at})")
        } else {
            at
        }
    };
    Some(match ty {
        "vec4f" => format!("return bitcast<vec4f>({words}[k + i]);"),
        "vec4u" => format!("return {words}[k + i];"),
        "u32" => format!("return {words}[k + i / 4u][i % 4u];"),
        "f32" => format!("return bitcast<f32>({words}[k + i / 4u][i % 4u]);"),
        "BvhNode" => format!("let e = k + 3u * i; return BvhNode({}, {}, {});", w(0, false), w(1, false), w(2, false)),
        "Material" => format!("let e = k + 4u * i; return Material({}, {}, {}, {});", w(0, true), w(1, true), w(2, true), w(3, false)),
        _ => return None,
    })
}

/// `delta_lights`: the light types no technique samples that the variant
/// has on (`FeatureRow::delta`), each adding its light at a shading point.
fn delta_lights_wgsl(variant: &Variant) -> String {
    let calls: Vec<String> = FEATURES.iter().filter(|r| variant.has(r.feature)).filter_map(|r| r.delta).map(|f| format!("{f}(sh)")).collect();
    let mut s = String::from(
        "// The light types no technique samples, added outside the MIS combination (generated by src/gpu/compose.rs from src/gpu/features.rs).\n",
    );
    s += &format!("const HAS_DELTA_LIGHTS: bool = {};\n", !calls.is_empty());
    let sum = if calls.is_empty() { "vec3f(0.0)".to_string() } else { calls.join(" + ") };
    s += &format!("fn delta_lights(sh: Shading) -> vec3f {{ return {sum}; }}\n");
    s
}

/// The solve's WGSL in f32 (portable) or f64: the generated prelude (the
/// float type `real` and the constants of `mis::optimal`), then
/// shaders/pixel_layout.wgsl and shaders/optimal.wgsl.
pub fn solve_wgsl(f64: bool) -> String {
    [super::wgsl_prelude::solve_prelude(f64).as_str(), include_str!("../../shaders/pixel_layout.wgsl"), include_str!("../../shaders/optimal.wgsl")].join("\n")
}

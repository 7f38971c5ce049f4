//! Every shader file and its CPU twin, in one list (issue 46): the twin is
//! the Rust file that computes the same thing in f64 (what the tests
//! compare the GPU against), or the feature file a `_none` file stands in
//! for, or nothing because the file is how the GPU does it (atomics,
//! hardware ray queries, data access). A pair names each other: the shader
//! names its twin's path (from src/ on), the twin names `X.wgsl`. A new
//! shader file fails here until it is listed.

use std::path::Path;

enum Twin {
    /// The Rust file (from the repository root) that mirrors it.
    Cpu(&'static str),
    /// The `_none` stand-in of the feature file `shaders/{0}.wgsl`.
    StandsInFor(&'static str),
    /// GPU only, and why.
    GpuOnly(&'static str),
}
use Twin::*;

#[rustfmt::skip]
const TWINS: &[(&str, Twin)] = &[
    ("accum_cas", GpuOnly("how the sums are added: compare-exchange atomics (the CPU adds in f64)")),
    ("accum_float", GpuOnly("how the sums are added: float atomics")),
    ("accum_owned", GpuOnly("how the sums are added: one invocation per pixel")),
    ("alpha", Cpu("src/scene/model.rs")),
    ("alpha_none", StandsInFor("alpha")),
    ("bsdf", Cpu("src/mis/bsdf.rs")),
    ("bvh", Cpu("src/gpu/compact_bvh.rs")),
    ("bvh_trace", Cpu("src/bvh.rs")),
    ("common", Cpu("src/gpu/scene_arrays.rs")),
    ("emitter_tri", Cpu("src/gpu/baked.rs")),
    ("env", Cpu("src/scene/environment.rs")),
    ("env_none", StandsInFor("env")),
    ("ggx", Cpu("src/mis/bsdf.rs")),
    ("ggx_none", StandsInFor("ggx")),
    ("layout", Cpu("src/pixel_layout.rs")),
    ("light", Cpu("src/mis/light.rs")),
    ("light_bvh", Cpu("src/mis/light_bvh.rs")),
    ("light_bvh_none", StandsInFor("light_bvh")),
    ("light_bvh_trained", Cpu("src/mis/light_bvh_trained.rs")),
    ("light_bvh_trained_none", StandsInFor("light_bvh_trained")),
    ("light_select", Cpu("src/mis/light_select.rs")),
    ("light_select_single", Cpu("src/mis/light_select.rs")),
    ("material_arrays", Cpu("src/gpu/baked.rs")),
    ("normals", Cpu("src/util/geometry.rs")),
    ("normals_none", StandsInFor("normals")),
    ("paths", Cpu("src/reference/path.rs")),
    ("paths_none", StandsInFor("paths")),
    ("punctual", Cpu("src/scene/punctual.rs")),
    ("punctual_none", StandsInFor("punctual")),
    ("ray_origin", GpuOnly("what rays sharing an origin share: a cache the CPU does not need")),
    ("rq_trace", GpuOnly("hardware ray queries (the CPU traces by src/bvh.rs)")),
    ("sample_pass", Cpu("src/reference/sample.rs")),
    ("solve", Cpu("src/mis/optimal.rs")),
    ("texture", Cpu("src/scene/texture.rs")),
];

#[test]
fn every_shader_is_listed_with_its_twin_and_they_name_each_other() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut shaders: Vec<String> = std::fs::read_dir(root.join("shaders"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    shaders.sort();
    let listed: Vec<&str> = TWINS.iter().map(|(s, _)| *s).collect();
    assert_eq!(shaders, listed, "shaders/ and TWINS (sorted) differ");
    let mut bad = Vec::new();
    for (s, twin) in TWINS {
        let wgsl = std::fs::read_to_string(root.join(format!("shaders/{s}.wgsl"))).unwrap();
        match twin {
            Cpu(path) => {
                let rust = std::fs::read_to_string(root.join(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
                if !wgsl.contains(path.trim_start_matches("src/")) {
                    bad.push(format!("shaders/{s}.wgsl does not name its twin {path}"));
                }
                if !rust.contains(&format!("{s}.wgsl")) {
                    bad.push(format!("{path} does not name its twin shaders/{s}.wgsl"));
                }
            }
            StandsInFor(of) => {
                assert!(root.join(format!("shaders/{of}.wgsl")).is_file(), "{s}: no shaders/{of}.wgsl");
                if !wgsl.contains(&format!("{of}.wgsl")) {
                    bad.push(format!("shaders/{s}.wgsl does not name shaders/{of}.wgsl, which it stands in for"));
                }
            }
            GpuOnly(why) => assert!(why.len() > 10, "{s}: say why it has no twin"),
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

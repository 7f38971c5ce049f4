//! Every shader file and its CPU twin, in one list, by one name rule (issue
//! 46): the CPU twin of `shaders/X.wgsl` is `X.rs`, in the layer of `src/`
//! that owns what it computes: the f64 code the tests compare the GPU
//! against (`src/mis/bsdf.rs` for the BRDF, `src/scene/env.rs` for
//! the map) and, for a technique family, its CPU unit by the same name in
//! `src/reference/` (`src/reference/bsdf.rs`). `src/gpu/` (the host side of
//! the shaders: their buffers and pipelines) and `src/cmd/` are not twins.
//! The test finds the twins by that name; each names `X.wgsl`, and the
//! shader names each of them. The other entries say what they are: a
//! `_none`/`_single` stand-in for a feature file, a part of another file's
//! twin, or GPU only (atomics, hardware ray queries, data access) and why.
//! A new shader file fails here until it is listed.

use std::path::{Path, PathBuf};

enum Twin {
    /// `src/**/X.rs` (outside src/gpu and src/cmd), found by the name.
    Cpu,
    /// The stand-in of the feature file `shaders/{0}.wgsl` (its `_none` or
    /// one-emitter alternative): no code of its own to mirror.
    StandsInFor(&'static str),
    /// A part of `shaders/{0}.wgsl`'s computation, composed apart (why).
    PartOf(&'static str, &'static str),
    /// GPU only, and why.
    GpuOnly(&'static str),
}
use Twin::*;

#[rustfmt::skip]
const TWINS: &[(&str, Twin)] = &[
    ("accum_cas", GpuOnly("how the sums are added: compare-exchange atomics (the CPU adds in f64)")),
    ("accum_float", GpuOnly("how the sums are added: float atomics")),
    ("accum_owned", GpuOnly("how the sums are added: one invocation per pixel")),
    ("allocation", Cpu),
    ("allocation_none", StandsInFor("allocation")),
    ("alpha", Cpu),
    ("alpha_none", StandsInFor("alpha")),
    ("bsdf", Cpu),
    ("bvh", Cpu),
    ("bvh_trace", PartOf("bvh", "the traversal loop, composed only where the BVH traces (rq_trace.wgsl or baked geometry otherwise)")),
    ("clearcoat", Cpu),
    ("clearcoat_none", StandsInFor("clearcoat")),
    ("common", GpuOnly("declarations: the parameters and scene records as src/gpu/ lays them out")),
    ("emitter_tri", GpuOnly("data access: an emitter triangle's records read from the scene arrays (baked kernels: src/gpu/baked.rs)")),
    ("env", Cpu),
    ("env_none", StandsInFor("env")),
    ("ggx", Cpu),
    ("ggx_none", StandsInFor("ggx")),
    ("light", Cpu),
    ("light_bvh", Cpu),
    ("light_bvh_none", StandsInFor("light_bvh")),
    ("light_bvh_trained", Cpu),
    ("light_bvh_trained_none", StandsInFor("light_bvh_trained")),
    ("light_select", Cpu),
    ("light_select_single", StandsInFor("light_select")),
    ("material_arrays", GpuOnly("data access: a material's fields read one at a time from the scene arrays")),
    ("normals", Cpu),
    ("normals_none", StandsInFor("normals")),
    ("optimal", Cpu),
    ("paths", Cpu),
    ("paths_none", StandsInFor("paths")),
    ("pixel_layout", Cpu),
    ("punctual", Cpu),
    ("punctual_none", StandsInFor("punctual")),
    ("ray_origin", GpuOnly("what rays sharing an origin share: a cache the CPU does not need")),
    ("rng", Cpu),
    ("rq_trace", GpuOnly("hardware ray queries (the CPU traces by src/bvh.rs)")),
    ("sample_pass", Cpu),
    ("specular_color", Cpu),
    ("specular_color_none", StandsInFor("specular_color")),
    ("texture", Cpu),
    ("transmission", Cpu),
    ("transmission_none", StandsInFor("transmission")),
];

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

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
    let mut sources = Vec::new();
    rust_files(&root.join("src"), &mut sources);
    let host = [root.join("src/gpu"), root.join("src/cmd")];
    let twins_of = |s: &str| -> Vec<String> {
        let mut t: Vec<String> = sources
            .iter()
            .filter(|p| !host.iter().any(|h| p.starts_with(h)) && p.file_stem().is_some_and(|x| x == s))
            .map(|p| p.strip_prefix(root).unwrap().to_string_lossy().into_owned())
            .collect();
        t.sort();
        t
    };
    let mut bad = Vec::new();
    for (s, twin) in TWINS {
        let wgsl = std::fs::read_to_string(root.join(format!("shaders/{s}.wgsl"))).unwrap();
        let found = twins_of(s);
        match twin {
            Cpu => {
                if found.is_empty() {
                    bad.push(format!("shaders/{s}.wgsl has no twin src/**/{s}.rs"));
                }
                for path in &found {
                    let rust = std::fs::read_to_string(root.join(path)).unwrap();
                    if !wgsl.contains(path.trim_start_matches("src/")) {
                        bad.push(format!("shaders/{s}.wgsl does not name its twin {path}"));
                    }
                    if !rust.contains(&format!("{s}.wgsl")) {
                        bad.push(format!("{path} does not name its twin shaders/{s}.wgsl"));
                    }
                }
            }
            StandsInFor(of) | PartOf(of, _) => {
                assert!(root.join(format!("shaders/{of}.wgsl")).is_file(), "{s}: no shaders/{of}.wgsl");
                if !wgsl.contains(&format!("{of}.wgsl")) {
                    bad.push(format!("shaders/{s}.wgsl does not name shaders/{of}.wgsl (the file whose twin it shares)"));
                }
                if let PartOf(_, why) = twin {
                    assert!(why.len() > 10, "{s}: say why it is composed apart");
                }
            }
            GpuOnly(why) => assert!(why.len() > 10, "{s}: say why it has no twin"),
        }
        // A file named like a shader is its twin: a GPU-only file or a
        // stand-in has no namesake outside the host side.
        if !matches!(twin, Cpu) && !found.is_empty() {
            bad.push(format!("shaders/{s}.wgsl is not mirrored, yet {found:?} is named like it"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

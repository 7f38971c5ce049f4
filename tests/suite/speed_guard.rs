//! A deterministic guard of what made renders slow before (issue 43): the
//! size of the kernels lavapipe compiles and the dispatches, submits and
//! waits a render makes, each against tests/baselines/speed_guard.txt.
//!
//! From 2de08a5 to 9bc06b5 a render of the Cornell box took 1.1 s more to
//! start (pipeline creation, 0.7 → 1.8 s) without any test noticing: the
//! direct-light kernel had grown the path loop's second inlined copy of
//! every technique's code, dead behind HAS_PATHS but compiled by lavapipe
//! all the same. Timings are too noisy for a test; the SPIR-V a kernel
//! becomes is not. A change that moves a number must update the baseline
//! file in the same commit and say why in its message
//! (`OMIS_WRITE_BASELINE=1 cargo test --release speed_guard` rewrites it).

use crate::common::{self, gpu};
use omis::gpu::plan::Adapter;
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, PathDepth, Settings};

const BASELINE: &str = "tests/baselines/speed_guard.txt";

/// The SPIR-V words of a specialised kernel (`gpu::specialize`: what the
/// driver is given).
fn spirv_words(m: &naga::Module) -> usize {
    use naga::back::spv;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all()).validate(m).unwrap();
    let po = spv::PipelineOptions { shader_stage: naga::ShaderStage::Compute, entry_point: "sample_pass".into() };
    spv::write_vec(m, &info, &spv::Options::default(), Some(&po)).unwrap().len()
}

fn power(w: u32, h: u32, spp: u32) -> Settings {
    let mut s = Settings::new(w, h, spp, Method::Power);
    s.samples = vec![(omis::mis::Technique::Bsdf, 1), (omis::mis::Technique::Light(omis::mis::Selection::Uniform), 1)];
    s
}

/// (name, value) of every guarded figure, measured now.
fn measure() -> Vec<(String, u64)> {
    let lavapipe =
        Adapter { name: "llvmpipe".into(), class: wgpu::DeviceType::Cpu, simd: 8, limits: wgpu::Limits::default(), float_atomics: true, ray_query: false };
    let lavapipe = Adapter { limits: wgpu::Limits { max_storage_buffers_per_shader_stage: 16, ..lavapipe.limits.clone() }, ..lavapipe };
    let cornell = Scene::cornell();
    let staircase = common::staircase();
    let mut path5 = power(64, 64, 4);
    path5.path = PathDepth { max_depth: 5, ..PathDepth::default() };
    let kernels: [(&str, &Scene, Settings); 5] = [
        ("cornell power", &cornell, power(256, 256, 64)),
        ("cornell optimal", &cornell, Settings::new(256, 256, 64, Method::Optimal)),
        ("staircase power", staircase, power(96, 96, 16)),
        ("staircase optimal", staircase, Settings::new(96, 96, 16, Method::Optimal)),
        ("staircase power paths D=5", staircase, path5),
    ];
    let mut out = Vec::new();
    for (name, scene, s) in &kernels {
        let selection = omis::mis::light_select::LightSelection::untrained(scene);
        let k = omis::gpu::plan::compose_kernel(&lavapipe, scene, &selection, s, &omis::gpu::plan::Tuning::default());
        let m = omis::gpu::specialize::specialize(&k.wgsl, &k.constants).unwrap();
        let uncut = naga::front::wgsl::parse_str(&omis::gpu::specialize::with_constants(&k.wgsl, &k.constants).unwrap()).unwrap();
        let (before, after) = (omis::gpu::specialize::inlined_size(&uncut, "sample_pass"), omis::gpu::specialize::inlined_size(&m, "sample_pass"));
        eprintln!("{name}: inlined size {before} with the constant branches, {after} cut");
        out.push((format!("inlined_size {name}"), after));
        out.push((format!("spirv_words {name}"), spirv_words(&m) as u64));
    }
    // A render's dispatches on the suite's device.
    let g = gpu();
    let r = Renderer::new(&g.ctx, &g.pass, &cornell).unwrap();
    for (name, s) in [("cornell power 256x256 64spp", power(256, 256, 64)), ("cornell optimal 64x64 256spp", Settings::new(64, 64, 256, Method::Optimal))] {
        let mut job = r.start(&s).unwrap();
        job.finish(&mut |_, _| {}).unwrap();
        let c = job.counts;
        out.push((format!("sample_dispatches {name}"), c.sample_dispatches as u64));
        out.push((format!("solve_dispatches {name}"), c.solve_dispatches as u64));
        out.push((format!("submits {name}"), c.submits as u64));
        out.push((format!("waits {name}"), c.waits as u64));
    }
    out
}

fn read_baseline(path: &std::path::Path) -> Vec<(String, u64)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (k, v) = l.rsplit_once('=').unwrap_or_else(|| panic!("{}: bad line {l}", path.display()));
            (k.trim().to_string(), v.trim().parse().unwrap_or_else(|_| panic!("{}: bad value in {l}", path.display())))
        })
        .collect()
}

/// Every figure equals its baseline: counts exactly, SPIR-V sizes within
/// +1 % / −5 % (naga's output may move a little between versions; a kernel
/// that shrank a lot should lower its baseline so the guard stays tight).
#[test]
fn kernel_sizes_and_dispatch_counts_match_their_baseline() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(BASELINE);
    let now = measure();
    if std::env::var_os("OMIS_WRITE_BASELINE").is_some() {
        let mut s = String::from(
            "# tests/suite/speed_guard.rs: figures that made renders slow before (issue 43).\n\
             # Change a line only on purpose, and say why in the commit message.\n",
        );
        for (k, v) in &now {
            s += &format!("{k} = {v}\n");
        }
        std::fs::write(&path, s).unwrap();
        return;
    }
    let base = read_baseline(&path);
    let mut bad = Vec::new();
    for (k, v) in &now {
        let Some((_, b)) = base.iter().find(|(bk, _)| bk == k) else {
            bad.push(format!("{k} = {v}: not in the baseline"));
            continue;
        };
        let ok = if k.starts_with("spirv_words") || k.starts_with("inlined_size") {
            (*v as f64) <= *b as f64 * 1.01 && (*v as f64) >= *b as f64 * 0.95
        } else {
            v == b
        };
        eprintln!("{k} = {v} (baseline {b})");
        if !ok {
            bad.push(format!("{k} = {v}, baseline {b}"));
        }
    }
    for (k, _) in &base {
        if !now.iter().any(|(n, _)| n == k) {
            bad.push(format!("{k}: in the baseline, no longer measured"));
        }
    }
    assert!(bad.is_empty(), "against {BASELINE} (update it on purpose, with the reason in the commit message):\n{}", bad.join("\n"));
}

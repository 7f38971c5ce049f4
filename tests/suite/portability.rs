//! Portability: WebGPU's default limits (`--limits webgpu`: 8 storage
//! buffers per stage, no optional feature), where the scene arrays are
//! packed into a few buffers; the same random numbers give the same pixels
//! as the adapter's own limits.

use crate::common::{self, gpu, worst_and_peak};
use omis::gpu::plan::{Adapter, ComposedKernel};
use omis::gpu::{AdapterChoice, DeviceLimits, GpuContext, Pipelines};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};
use std::sync::OnceLock;

/// A second device on the suite's adapter, opened with WebGPU's limits.
fn webgpu() -> &'static (GpuContext, Pipelines) {
    static W: OnceLock<(GpuContext, Pipelines)> = OnceLock::new();
    W.get_or_init(|| {
        let _ = gpu();
        let ctx = GpuContext::new(&AdapterChoice { limits: Some(DeviceLimits::WebGpu), ..Default::default() }).unwrap_or_else(|e| panic!("{e:#}"));
        let pass = Pipelines::new(&ctx).unwrap_or_else(|e| panic!("{e:#}"));
        (ctx, pass)
    })
}

const ALL_METHODS: [&str; 6] = ["balance", "power", "optimal", "optimal-progressive", "bsdf", "light"];

/// Render `scene` on both devices with every method in `methods` and
/// compare: equal up to float rounding (the kernels differ only in where
/// they read the scene's arrays from, and the default solve is f32).
fn same_image_under_webgpu_limits(scene: &Scene, methods: &[&str], base: Settings) {
    let (wctx, wpass) = webgpu();
    let g = gpu();
    let a = Renderer::new(&g.ctx, &g.pass, scene).unwrap();
    let w = Renderer::new(wctx, wpass, scene).unwrap();
    assert!(w.buffers.memory.packed && !a.buffers.memory.packed, "{}: packed only under WebGPU's limits", scene.name);
    for m in methods {
        let s = Settings { method: Method::parse(m).unwrap(), ..base.clone() };
        let (ia, _) = a.render(&s, &mut |_, _| {}).unwrap();
        let (iw, _) = w.render(&s, &mut |_, _| {}).unwrap();
        let (worst, peak) = worst_and_peak(&ia, &iw);
        assert!(peak > 0.0 && worst <= 1e-5 * peak.max(1.0), "{} {m}: WebGPU limits differ by {worst} (peak {peak})", scene.name);
        assert!(iw.pixels.iter().flatten().all(|v| v.is_finite()));
    }
}

#[test]
fn webgpu_limits_open_a_device_without_optional_features() {
    let (ctx, _) = webgpu();
    assert!(ctx.features.is_empty(), "{:?}", ctx.features);
    assert_eq!(ctx.limits.max_storage_buffers_per_shader_stage, wgpu::Limits::default().max_storage_buffers_per_shader_stage);
    assert!(ctx.describe().contains("limits: webgpu") && ctx.describe().contains("optional features: none"), "{}", ctx.describe());
}

/// Every method on the staircase: BVH, triangles, materials, emitters and
/// selection tables all read from the packs.
#[test]
fn webgpu_limits_render_the_staircase_like_the_adapter() {
    same_image_under_webgpu_limits(common::staircase(), &ALL_METHODS, Settings { seed: 5, ..Settings::new(16, 12, 4, Method::Power) });
}

/// Textures, a normal map, a punctual light and the environment (with its
/// technique), an alpha cutout, the Cornell box, paths.
#[test]
fn webgpu_limits_render_every_feature_like_the_adapter() {
    use omis::mis::Technique;
    let samples = vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1), (Technique::Env, 1)];
    let base = Settings { seed: 7, ..Settings::new(16, 16, 4, Method::Power) };
    same_image_under_webgpu_limits(&common::everything(), &["power", "optimal"], Settings { samples, ..base.clone() });
    same_image_under_webgpu_limits(&crate::alpha::scene(), &["power", "optimal"], base.clone());
    same_image_under_webgpu_limits(
        &Scene::cornell(),
        &["optimal"],
        Settings { path: omis::settings::PathDepth { max_depth: 4, ..Default::default() }, ..base },
    );
}

/// A packed scene with uniform arrays (a CPU adapter under WebGPU's limits)
/// also serves a variant that reads every array from the packs (as the
/// general kernel of `omis info --general` does): the adapter's image.
#[test]
fn webgpu_limits_serve_a_variant_without_uniform_arrays() {
    let (wctx, wpass) = webgpu();
    let g = gpu();
    let scene = common::everything();
    let w = Renderer::new(wctx, wpass, &scene).unwrap();
    let s = Settings { seed: 8, ..Settings::new(12, 12, 4, Method::Power) };
    let v = w.variant(&s);
    assert!(v.packed && v.uniform.is_some(), "{v}");
    let mut job = w.start_with_variant(&s, omis::gpu::Variant { uniform: None, ..v }).unwrap();
    job.finish(&mut |_, _| {}).unwrap();
    let (b, _) = Renderer::new(&g.ctx, &g.pass, &scene).unwrap().render(&s, &mut |_, _| {}).unwrap();
    let (worst, peak) = worst_and_peak(&job.image().unwrap(), &b);
    assert!(peak > 0.0 && worst <= 1e-5 * peak.max(1.0), "{worst} (peak {peak})");
}

/// `--limits webgpu` on the command line: the same EXR as the adapter's
/// limits, `-v` says so, and a bad value is refused.
#[test]
fn limits_flag_renders_the_same_file() {
    let out = |n: &str| common::tmp(n).to_string_lossy().into_owned();
    let args = |exr: &str| {
        vec![
            "render".to_string(),
            "--width".into(),
            "12".into(),
            "--height".into(),
            "12".into(),
            "--spp".into(),
            "2".into(),
            "--out".into(),
            out(exr),
            "--png".into(),
            out("l.png"),
            "-v".into(),
        ]
    };
    let run = |extra: &[&str], exr: &str| {
        let mut a = args(exr);
        a.extend(extra.iter().map(|s| s.to_string()));
        common::omis(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let (c1, _, e1) = run(&[], "adapter.exr");
    let (c2, _, e2) = run(&["--limits", "webgpu"], "webgpu.exr");
    assert!(c1 == 0 && c2 == 0, "{e1}\n{e2}");
    assert!(e2.contains("limits: webgpu") && e1.contains("limits: adapter"), "{e2}");
    assert_eq!(std::fs::read(out("adapter.exr")).unwrap(), std::fs::read(out("webgpu.exr")).unwrap());
    let (c3, _, e3) = common::omis_env(&args("env.exr").iter().map(String::as_str).collect::<Vec<_>>(), &[("OMIS_LIMITS", "webgpu")]);
    assert!(c3 == 0 && e3.contains("limits: webgpu"), "{e3}");
    let (c4, _, e4) = run(&["--limits", "tiny"], "bad.exr");
    assert!(c4 != 0 && e4.lines().count() <= 4, "{e4}");
    let (c5, _, e5) = common::omis_env(&args("bad2.exr").iter().map(String::as_str).collect::<Vec<_>>(), &[("OMIS_LIMITS", "tiny")]);
    assert!(c5 != 0 && e5.contains("OMIS_LIMITS"), "{e5}");
}

/// One composed module through naga's other back ends: validated with the
/// capabilities it needs, its overrides resolved, then written as SPIR-V,
/// MSL (2.4, 3.0 with float atomics or ray queries; none with f64, which
/// Metal lacks) and, where Direct3D 12 can run it (no float atomics, no ray
/// queries in wgpu's DX12), HLSL SM 6.0.
fn translate(name: &str, wgsl: &str, entry: &str, constants: &[(String, f64)], caps: naga::valid::Capabilities) {
    use naga::back::{hlsl, msl, spv};
    use naga::valid::Capabilities as C;
    let module = naga::front::wgsl::parse_str(wgsl).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(wgsl)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let mut pc = naga::back::PipelineConstants::default();
    for (k, v) in constants {
        pc.insert(k.clone(), *v);
    }
    let stage = naga::ShaderStage::Compute;
    let (module, info) =
        naga::back::pipeline_constants::process_overrides(&module, &info, Some((stage, entry)), &pc).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let words = spv::write_vec(&module, &info, &spv::Options::default(), Some(&spv::PipelineOptions { shader_stage: stage, entry_point: entry.into() }))
        .unwrap_or_else(|e| panic!("{name}: SPIR-V: {e:?}"));
    assert!(words.len() > 100 && words[0] == 0x0723_0203, "{name}: not SPIR-V");
    if !caps.contains(C::FLOAT64) {
        let metal3 = caps.intersects(C::SHADER_FLOAT32_ATOMIC | C::RAY_QUERY);
        let mo = msl::Options { lang_version: if metal3 { (3, 0) } else { (2, 4) }, ..Default::default() };
        let (src, _) = msl::write_string(&module, &info, &mo, &msl::PipelineOptions { entry_point: Some((stage, entry.into())), ..Default::default() })
            .unwrap_or_else(|e| panic!("{name}: MSL: {e:?}"));
        assert!(src.contains("kernel void"), "{name}: MSL without a kernel");
    }
    if !caps.intersects(C::SHADER_FLOAT32_ATOMIC | C::RAY_QUERY) {
        let ho = hlsl::Options { shader_model: hlsl::ShaderModel::V6_0, ..Default::default() };
        let po = hlsl::PipelineOptions { entry_point: Some((stage, entry.into())) };
        let mut out = String::new();
        hlsl::Writer::new(&mut out, &ho, &po).write(&module, &info, None).unwrap_or_else(|e| panic!("{name}: HLSL: {e:?}"));
        assert!(out.contains("[numthreads("), "{name}: HLSL without a kernel");
    }
}

/// The distinct sample-pass kernels (text and override constants) the plan
/// composes for each (adapter, scenes, settings) case, with a name for each.
fn distinct_kernels(cases: &[(&Adapter, &[Scene], &[Settings])]) -> Vec<(String, ComposedKernel)> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for (adapter, scenes, settings) in cases {
        for scene in *scenes {
            let selection = omis::mis::light_select::LightSelection::untrained(scene);
            for s in *settings {
                let k = omis::gpu::plan::compose_kernel(adapter, scene, &selection, s, &omis::gpu::plan::Tuning::default());
                if seen.insert((k.wgsl.clone(), format!("{:?}", k.constants))) {
                    out.push((format!("{} {} on {:?} {} ({})", scene.name, s.method.name(), adapter.class, adapter.name, k.variant), k));
                }
            }
        }
    }
    out
}

/// Every kernel the plan composes for the test scenes and methods on five
/// kinds of adapter (lavapipe, WebGPU's limits on a GPU and on a CPU
/// adapter, a GPU with float atomics, one with ray queries), and the solve
/// (f32; f64 for SPIR-V and HLSL, Metal has no f64), translate with naga to
/// SPIR-V, MSL and HLSL.
#[test]
fn every_composed_kernel_translates_to_spirv_msl_and_hlsl() {
    use naga::valid::Capabilities as C;
    use omis::settings::PathDepth;
    let big = wgpu::Limits { max_storage_buffers_per_shader_stage: 16, ..wgpu::Limits::default() };
    let adapters = [
        Adapter { name: String::new(), class: wgpu::DeviceType::Cpu, simd: 8, limits: big.clone(), float_atomics: true, ray_query: false },
        Adapter {
            name: String::new(),
            class: wgpu::DeviceType::DiscreteGpu,
            simd: 32,
            limits: wgpu::Limits::default(),
            float_atomics: false,
            ray_query: false,
        },
        Adapter { name: String::new(), class: wgpu::DeviceType::Cpu, simd: 4, limits: wgpu::Limits::default(), float_atomics: false, ray_query: false },
        Adapter { name: String::new(), class: wgpu::DeviceType::DiscreteGpu, simd: 32, limits: big.clone(), float_atomics: true, ray_query: false },
        Adapter { name: String::new(), class: wgpu::DeviceType::DiscreteGpu, simd: 32, limits: big, float_atomics: true, ray_query: true },
    ];
    let scenes = [Scene::cornell(), common::everything(), crate::alpha::scene(), common::staircase().clone(), Scene::many_lights()];
    let base = Settings::new(64, 64, 4, Method::Power);
    let settings = [
        base.clone(),
        Settings { method: Method::Optimal, aov: true, ..base.clone() },
        Settings { method: Method::OptimalProgressive, ..base.clone() },
        Settings { method: Method::parse("bsdf").unwrap(), ..base.clone() },
        Settings { method: Method::Optimal, path: PathDepth { max_depth: 4, ..Default::default() }, ..base.clone() },
    ];
    let cases: Vec<_> = adapters.iter().map(|a| (a, &scenes[..], &settings[..])).collect();
    let kernels = distinct_kernels(&cases);
    for (name, k) in &kernels {
        let mut caps = C::empty();
        if k.wgsl.contains("atomic<f32>") {
            caps |= C::SHADER_FLOAT32_ATOMIC;
        }
        if k.variant.ray_query {
            caps |= C::RAY_QUERY;
        }
        translate(name, &k.wgsl, "sample_pass", &k.constants, caps);
    }
    assert!(kernels.len() >= 20, "{} kernels", kernels.len());
    for n in [2.0, 3.0] {
        let c = [("N_FIXED".to_string(), n)];
        translate("solve f32", &omis::gpu::solve_wgsl(false), "solve", &c, C::empty());
        // f64: SPIR-V and HLSL (MSL has none: the f32 solve is the one Metal runs).
        translate("solve f64", &omis::gpu::solve_wgsl(true), "solve", &c, C::FLOAT64);
    }
}

/// `omis info --adapters` lists the suite's adapter with the fields other
/// tools read; `info --wgsl DIR` writes the kernels the render would run,
/// which naga accepts, and under `--limits webgpu` they read the packs.
#[test]
fn info_lists_adapters_and_writes_the_kernels_wgsl() {
    let (code, out, err) = common::omis(&["info", "--adapters"]);
    assert_eq!(code, 0, "{err}");
    let name = &gpu().ctx.info.name;
    assert!(out.contains(name.as_str()), "{name} in:\n{out}");
    for field in ["adapter", "backend", "driver", "storage buffers", "storage binding", "features", "tracing", "atomics", "solve", "webgpu limits"] {
        assert!(out.lines().any(|l| l.starts_with(field)), "'{field}' in:\n{out}");
    }
    for (limits, packed) in [("adapter", false), ("webgpu", true)] {
        // A directory that does not exist yet (two levels): info creates it.
        let dir = common::tmp(&format!("wgsl-{limits}")).join("new");
        let _ = std::fs::remove_dir_all(dir.parent().unwrap());
        let d = dir.to_string_lossy().into_owned();
        let scene = common::tmp("wgsl-staircase.gltf");
        let (gltf, bin) = omis::generate::interior::staircase("wgsl-staircase.bin");
        std::fs::write(&scene, gltf).unwrap();
        std::fs::write(scene.with_file_name("wgsl-staircase.bin"), bin).unwrap();
        let (code, out, err) = common::omis(&["info", &scene.to_string_lossy(), "--method", "power", "--limits", limits, "--wgsl", &d]);
        assert_eq!(code, 0, "{err}");
        for f in ["sample_pass.wgsl", "solve.wgsl"] {
            let src = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}\n{out}"));
            let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{f}: {}", e.emit_to_string(&src)));
            assert!(!module.entry_points.is_empty(), "{f}");
            if f == "sample_pass.wgsl" {
                assert_eq!(src.contains("packed_geometry"), packed, "{limits}: packed arrays");
                assert!(src.contains("fn nodes_at(") && src.contains("fn trace("), "the BVH kernel");
            }
        }
        assert!(out.contains("wrote ") && out.contains("sample_pass.wgsl"), "{out}");
    }
    let file = common::tmp("wgsl-a-file");
    std::fs::write(&file, "x").unwrap();
    let (code, _, err) = common::omis(&["info", "--wgsl", &file.to_string_lossy()]);
    assert!(code != 0 && err.contains("not a directory") && err.lines().count() == 1, "{err}");
    let (code, _, err) = common::omis(&["info", "--wgsl", "/proc/omis-cannot-create"]);
    assert!(code != 0 && err.contains("cannot create") && err.lines().count() == 1, "{err}");
}

/// Every kernel omis composes under WebGPU's limits (no optional feature:
/// packed scene arrays, compare-exchange sums or owned pixels, the f32
/// solve), for the test scenes and methods on a GPU and on a CPU adapter,
/// is accepted by a second WGSL compiler: headless Chromium's WebGPU (Tint)
/// compiles each module with no message and builds its compute pipeline
/// with the kernel's override constants (tests/webgpu/check.mjs). Needs
/// Debian's chromium and `npm ci` in tests/webgpu (`.ci/run` does both);
/// skipped elsewhere, a failure with CI=true.
#[test]
fn chromium_webgpu_accepts_every_kernel_composed_under_webgpu_limits() {
    use omis::settings::PathDepth;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/webgpu");
    let ci = std::env::var("CI").as_deref() == Ok("true");
    let ready = root.join("node_modules/puppeteer-core").is_dir() && std::path::Path::new("/usr/bin/chromium").exists();
    if !ready {
        assert!(!ci, "the WebGPU check needs /usr/bin/chromium and `npm ci` in tests/webgpu");
        eprintln!("chromium or tests/webgpu/node_modules missing: the WebGPU check is skipped");
        return;
    }
    let dir = common::tmp("webgpu-kernels");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let limits = wgpu::Limits::default();
    let adapters = [
        Adapter { name: "webgpu".into(), class: wgpu::DeviceType::DiscreteGpu, simd: 32, limits: limits.clone(), float_atomics: false, ray_query: false },
        Adapter { name: "webgpu-cpu".into(), class: wgpu::DeviceType::Cpu, simd: 4, limits, float_atomics: false, ray_query: false },
    ];
    // Each pipeline build is a JIT compile on Chromium's SwiftShader (~4 s):
    // the set covers every module and override of the WebGPU plan — every
    // feature (the everything box, the alpha panel, the staircase's
    // selection tables), the three estimators, AOVs, paths, packed and
    // uniform arrays, baked and BVH geometry, shared and owned pixels.
    let base = Settings::new(64, 64, 4, Method::Power);
    let paths = PathDepth { max_depth: 4, ..Default::default() };
    let gpu_settings = [
        base.clone(),
        Settings { method: Method::Optimal, aov: true, ..base.clone() },
        Settings { method: Method::OptimalProgressive, path: paths, ..base.clone() },
    ];
    let cpu_settings = [Settings { method: Method::Balance, ..base.clone() }, Settings { method: Method::Optimal, path: paths, ..base.clone() }];
    let mut written = 0;
    let mut write = |name: String, wgsl: String, entry: &str, constants: &[(String, f64)]| {
        let c: serde_json::Map<String, serde_json::Value> = constants.iter().map(|(k, v)| (k.clone(), serde_json::json!(v))).collect();
        let j = serde_json::json!({ "name": name, "wgsl": wgsl, "entry": entry, "constants": c });
        written += 1;
        std::fs::write(dir.join(format!("{written:03}.json")), j.to_string()).unwrap();
    };
    let gpu_scenes = [common::everything(), crate::alpha::scene(), common::staircase().clone()];
    let cpu_scenes = [Scene::cornell(), common::everything()];
    for (name, k) in distinct_kernels(&[(&adapters[0], &gpu_scenes[..], &gpu_settings[..]), (&adapters[1], &cpu_scenes[..], &cpu_settings[..])]) {
        assert!(k.variant.packed || k.variant.uniform.is_some(), "{name}");
        assert!(!k.wgsl.contains("atomic<f32>") && !k.wgsl.contains("enable "), "{name}: an optional feature");
        write(name, k.wgsl, "sample_pass", &k.constants);
    }
    for n in [2.0, 3.0, 4.0] {
        write(format!("solve f32, N = {n}"), omis::gpu::solve_wgsl(false), "solve", &[("N_FIXED".to_string(), n)]);
    }
    let count = std::fs::read_dir(&dir).unwrap().count();
    assert!(count >= 12, "{count} kernels");
    let out = std::process::Command::new("node").arg(root.join("check.mjs")).arg(&dir).env("XDG_RUNTIME_DIR", common::xdg_runtime_dir()).output();
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            assert!(!ci, "node: {e}");
            eprintln!("node not found: the WebGPU check is skipped");
            return;
        }
    };
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "Chromium's WebGPU refused a kernel:\n{stdout}\n{stderr}");
    assert!(stdout.contains(&format!("{count} of {count} kernels accepted")), "{stdout}\n{stderr}");
}

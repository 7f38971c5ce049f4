//! The device's known-answer self-test (`render::self_test`, issue 43):
//! it passes on the suite's adapter, its verdict is cached, and Debian 12's
//! own Mesa 22.3.6 GL, which renders scenes in storage memory wrong with
//! exit code 0, is refused in one line (its libraries unpacked by .ci/run
//! into target/mesa22; `--no-self-test` renders anyway, and wrong).

use crate::common::{self, gpu};
use omis::render::self_test;

/// Passes here; the time it adds to a first render.
#[test]
fn the_suites_adapter_passes_the_self_test() {
    let g = gpu();
    let t0 = std::time::Instant::now();
    self_test::check(&g.ctx, &g.pass).unwrap_or_else(|e| panic!("{e:#}"));
    eprintln!("self-test on {}: {:.2} s", g.ctx.info.name, t0.elapsed().as_secs_f64());
    // The verdict is cached per driver: the second one reads it.
    let first = self_test::verdict(&g.ctx, &g.pass);
    assert_eq!(first.failure, None, "{first:?}");
    let second = self_test::verdict(&g.ctx, &g.pass);
    assert!(second.cached && second.failure.is_none() && second.seconds == 0.0, "{second:?}");
    let (code, out, err) = common::omis(&["info", "--adapters"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.lines().any(|l| l.starts_with("self-test") && l.contains("passed")), "{out}");
}

/// Debian's Mesa 22.3.6 GL (llvmpipe through EGL): the self-test refuses it
/// with one line naming the driver; skipping the test renders an image that
/// differs from Vulkan's.
#[test]
fn mesa_22_gl_is_refused() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/mesa22");
    let lib = root.join("usr/lib/x86_64-linux-gnu");
    if !lib.join("libEGL_mesa.so.0").exists() {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "the Mesa 22 GL test needs its libraries in {} (.ci/run unpacks them)", root.display());
        eprintln!("no Mesa 22.3.6 GL in {}: skipped", root.display());
        return;
    }
    let cache = common::tmp("mesa22-cache");
    let dri = lib.join("dri");
    let vendor = root.join("usr/share/glvnd/egl_vendor.d/50_mesa.json");
    let env = [
        ("WGPU_BACKEND", "gl"),
        ("LD_LIBRARY_PATH", lib.to_str().unwrap()),
        ("LIBGL_DRIVERS_PATH", dri.to_str().unwrap()),
        ("__EGL_VENDOR_LIBRARY_FILENAMES", vendor.to_str().unwrap()),
        ("XDG_CACHE_HOME", cache.to_str().unwrap()),
    ];
    let scene = common::tmp("mesa22-staircase.gltf");
    let (gltf, bin) = omis::generate::interior::staircase("mesa22-staircase.bin");
    std::fs::write(&scene, gltf).unwrap();
    std::fs::write(scene.with_file_name("mesa22-staircase.bin"), bin).unwrap();
    let out = common::tmp("mesa22.exr");
    let png = common::tmp("mesa22.png");
    let args = |extra: &[&'static str]| {
        let mut a: Vec<String> =
            ["render", scene.to_str().unwrap(), "--method", "power", "--width", "48", "--height", "48", "--spp", "4"].map(String::from).to_vec();
        a.extend(["--out".to_string(), out.to_string_lossy().into_owned(), "--png".to_string(), png.to_string_lossy().into_owned()]);
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: &[String], env: &[(&str, &str)]| common::omis_env(&a.iter().map(String::as_str).collect::<Vec<_>>(), env);
    let (code, _, err) = run(&args(&[]), &env);
    assert_eq!(code, 1, "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
    assert!(lines.len() == 1 && lines[0].contains("self-test") && lines[0].contains("22.3.6"), "{err}");
    assert!(!out.exists(), "no image from a refused driver");
    // Cached: refused again without a render.
    let (code, _, err) = run(&args(&[]), &env);
    assert!(code == 1 && err.contains("self-test"), "{err}");
    // Skipped, the driver renders, and its image is not Vulkan's.
    let (code, _, err) = run(&args(&["--no-self-test"]), &env);
    assert_eq!(code, 0, "{err}");
    let gl = omis::util::image::read_exr(&out).unwrap();
    let vk_out = common::tmp("mesa22-vk.exr");
    let mut a = args(&[]);
    let k = a.iter().position(|s| s == "--out").unwrap();
    a[k + 1] = vk_out.to_string_lossy().into_owned();
    let (code, _, err) = run(&a, &[]);
    assert_eq!(code, 0, "{err}");
    let vk = omis::util::image::read_exr(&vk_out).unwrap();
    let (worst, peak) = common::worst_and_peak(&vk, &gl);
    assert!(worst > 0.1 * peak, "Mesa 22 GL's image now matches Vulkan's (worst {worst}, peak {peak}): its refusal may be stale");
}

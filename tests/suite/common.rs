//! Shared helpers for the integration tests: one GPU device and its pipelines
//! for the whole suite (lavapipe JIT-compiles a pipeline at first use), statistics.
#![allow(dead_code)]

use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use std::sync::OnceLock;

/// A 0700 runtime directory for Mesa (it warns about a missing or shared one).
pub fn xdg_runtime_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join("omis-xdg");
    let _ = std::fs::create_dir_all(&d);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700));
    }
    d
}

/// Run the `omis` binary: (exit code, stdout, stderr).
pub fn omis(args: &[&str]) -> (i32, String, String) {
    omis_env(args, &[])
}

/// Run the `omis` binary with extra environment variables.
pub fn omis_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_omis"))
        .args(args)
        .env("XDG_RUNTIME_DIR", xdg_runtime_dir())
        .envs(env.iter().copied())
        .output()
        .expect("run omis");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// A path in this test binary's own temporary directory.
pub fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("omis-{}-{}", env!("CARGO_CRATE_NAME"), std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// SwiftShader's Vulkan driver manifest in Debian's `chromium` package.
pub const SWIFTSHADER_ICD: &str = "/usr/lib/chromium/vk_swiftshader_icd.json";

pub struct Gpu {
    pub ctx: GpuContext,
    /// Pipelines with the device's best atomics.
    pub pass: Pipelines,
}

/// The shared device. With CI=true a missing adapter is a failure, never a skip.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            let d = xdg_runtime_dir();
            // SAFETY: set before any other thread of this binary uses the environment for Vulkan.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &d) };
        }
        // SwiftShader (Debian's chromium) beside the other Vulkan drivers, for
        // the drivers tests; the suite's own device stays the adapter with the
        // most of omis's features (lavapipe).
        if std::env::var_os("VK_ADD_DRIVER_FILES").is_none() && std::path::Path::new(SWIFTSHADER_ICD).exists() {
            // SAFETY: as above, before the first Vulkan instance.
            unsafe { std::env::set_var("VK_ADD_DRIVER_FILES", SWIFTSHADER_ICD) };
        }
        let ctx = GpuContext::new(&AdapterChoice::default()).unwrap_or_else(|e| panic!("GPU tests need an adapter: {e:#}"));
        let pass = Pipelines::new(&ctx).unwrap_or_else(|e| panic!("{e:#}"));
        Gpu { ctx, pass }
    })
}

/// Per b×b block: (Σ g(pixel), pixel count).
fn blocks(w: usize, h: usize, b: usize, g: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for by in (0..h).step_by(b) {
        for bx in (0..w).step_by(b) {
            let (mut s, mut n) = (0.0, 0.0);
            for y in by..(by + b).min(h) {
                for x in bx..(bx + b).min(w) {
                    s += g(y * w + x);
                    n += 1.0;
                }
            }
            out.push((s, n));
        }
    }
    out
}

/// 4×4-block agreement of a GPU image with the CPU reference of the same
/// settings: the worst |GPU − CPU| block mean in units of
/// `rel`·|CPU| + `noise`·σ_CPU + 1e-4 (≤ 1: they agree), and the CPU's
/// block means.
pub fn block_gap(img: &omis::util::image::Image, cpu: &omis::reference::ReferenceImage, rel: f64, noise: f64) -> (f64, Vec<f64>) {
    let (w, h) = (img.width as usize, img.height as usize);
    let gpx: Vec<[f64; 3]> = img.pixels.iter().map(|p| p.map(|c| c as f64)).collect();
    let gm = block_means(&gpx, w, h, 4);
    let cm = block_means(&cpu.mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), w, h, 4);
    let cv = block_vars(&cpu.var_of_mean.iter().map(|v| v.to_array()).collect::<Vec<_>>(), w, h, 4);
    let worst = (0..gm.len()).map(|k| (gm[k] - cm[k]).abs() / (rel * cm[k].abs() + noise * cv[k].sqrt() + 1e-4)).fold(0.0, f64::max);
    (worst, cm)
}

/// (largest |a − b| over every channel of every pixel, largest value of `a`):
/// two renders that should agree up to float rounding.
pub fn worst_and_peak(a: &omis::util::image::Image, b: &omis::util::image::Image) -> (f32, f32) {
    let peak = a.pixels.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
    let worst = a.pixels.iter().flatten().zip(b.pixels.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    (worst, peak)
}

/// Mean of a channel-summed block of pixels.
pub fn block_means(px: &[[f64; 3]], w: usize, h: usize, b: usize) -> Vec<f64> {
    blocks(w, h, b, |i| px[i][0] + px[i][1] + px[i][2]).into_iter().map(|(s, n)| s / n).collect()
}

/// Variance of block means from per-pixel variances of the mean (channel sum,
/// channels treated as fully correlated: conservative).
pub fn block_vars(var: &[[f64; 3]], w: usize, h: usize, b: usize) -> Vec<f64> {
    blocks(w, h, b, |i| (var[i][0].sqrt() + var[i][1].sqrt() + var[i][2].sqrt()).powi(2)).into_iter().map(|(s, n)| s / (n * n)).collect()
}

/// `s` with a double-sided emitter of radiance `le` added above it (for the
/// glTF test models that carry no light).
pub fn with_light(s: omis::scene::Scene, le: f32) -> omis::scene::Scene {
    use glam::{Vec2, Vec3, Vec4};
    use omis::scene::Material;
    use omis::util::geometry::Triangle;
    let mut mats = s.materials.clone();
    mats.push(Material { base_color: Vec4::ZERO, emissive: Vec3::splat(le), double_sided: true, ..Material::default() });
    let b = s.bounds();
    let (c, e) = (b.center(), b.extent().max_element());
    let y = b.max.y + 0.5 * e;
    let mut tris = s.triangles.clone();
    tris.push(Triangle {
        p: [c + Vec3::new(-e, 0.0, -e), c + Vec3::new(e, 0.0, -e), c + Vec3::new(0.0, 0.0, e)].map(|p| Vec3::new(p.x, y, p.z)),
        uv: [Vec2::ZERO; 3],
        material: mats.len() as u32 - 1,
        prim: u32::MAX,
        normals: None,
        tangents: None,
    });
    omis::scene::Scene::new(s.name.clone(), tris, mats, s.textures.clone(), Some(s.camera), vec![]).unwrap()
}

/// The Cornell box with everything a vertex can meet: a base-colour texture
/// and a normal map on the white walls, a point light inside, and a sky
/// through the open front.
pub fn everything() -> omis::scene::Scene {
    use glam::Vec3;
    use omis::scene::Scene;
    use omis::scene::{Environment, PunctualKind, PunctualLight, Texture};
    let s = Scene::cornell();
    let checker: Vec<[u8; 4]> = (0..64).map(|k| if (k % 8 + k / 8) % 2 == 0 { [230, 230, 230, 255] } else { [90, 140, 200, 255] }).collect();
    let bumps: Vec<[u8; 4]> = (0..64)
        .map(|k| {
            let (x, y) = (0.4 * ((k % 8) as f32 * 0.9).sin(), 0.4 * ((k / 8) as f32 * 1.3).cos());
            let z = (1.0 - x * x - y * y).sqrt();
            let c = [x, y, z].map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8);
            [c[0], c[1], c[2], 255]
        })
        .collect();
    let textures = vec![Texture { width: 8, height: 8, texels: checker, srgb: true }, Texture { width: 8, height: 8, texels: bumps, srgb: false }];
    let mut materials = s.materials.clone();
    materials[0].base_color_tex = Some(0);
    materials[0].normal_tex = Some(1);
    materials[0].normal_scale = 0.8;
    let light =
        PunctualLight { kind: PunctualKind::Point, position: Vec3::new(-0.5, 1.2, 0.4), direction: Vec3::NEG_Z, intensity: Vec3::splat(1.5), range: None };
    Scene::new("cornell-everything".into(), s.triangles.clone(), materials, textures, Some(s.camera), vec![])
        .unwrap()
        .with_punctual(vec![light])
        .with_environment(Environment::uniform_white(0.4, 0.0).unwrap())
}

/// The generated staircase interior (`omis gen-scene staircase`: ≈ 30k
/// triangles, 14 emitters), loaded once per test run.
pub fn staircase() -> &'static omis::scene::Scene {
    static S: OnceLock<omis::scene::Scene> = OnceLock::new();
    S.get_or_init(|| {
        let (gltf, bin) = omis::generate::interior::staircase("staircase.bin");
        let p = tmp("staircase.gltf");
        std::fs::write(&p, gltf).unwrap();
        std::fs::write(p.with_file_name("staircase.bin"), bin).unwrap();
        omis::scene::load_gltf_file(&p).unwrap()
    })
}

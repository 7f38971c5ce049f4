//! `omis view` under Xvfb on the test machine's adapter (lavapipe in CI): the
//! screenshot shows the rendered Cornell box and spp grows with the frames.
//! Needs `xvfb-run` (.ci/run installs it); a missing one fails, never skips.
use crate::common;
use common::{omis, tmp, xdg_runtime_dir};

/// One viewer at a time: parallel windows would share the two CPU cores with
/// lavapipe and starve each other's frame budgets.
static ONE_WINDOW: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn view(frames: u32, shot: &std::path::Path, extra: &[&str]) -> (u32, String) {
    let _one = ONE_WINDOW.lock().unwrap_or_else(|e| e.into_inner());
    let bin = env!("CARGO_BIN_EXE_omis");
    let f = frames.to_string();
    let mut args = vec![
        "-a",
        "-s",
        "-screen 0 1280x800x24",
        bin,
        "view",
        "--frames",
        &f,
        "--screenshot",
        shot.to_str().unwrap(),
        "--window-width",
        "900",
        "--window-height",
        "560",
    ];
    args.extend_from_slice(extra);
    let out = std::process::Command::new("xvfb-run")
        .args(&args)
        .env("XDG_RUNTIME_DIR", xdg_runtime_dir())
        .output()
        .unwrap_or_else(|e| panic!("the viewer test needs xvfb-run (apt-get install xvfb): {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "omis view failed: {}\nstdout: {stdout}\nstderr: {stderr}", out.status);
    let line = stdout.lines().find(|l| l.starts_with("screenshot ")).unwrap_or_else(|| panic!("no screenshot line in: {stdout}\nstderr: {stderr}"));
    let spp = line.split_whitespace().find_map(|w| w.strip_prefix("spp=")).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("no spp in '{line}'"));
    (spp, line.to_string())
}

/// Pixels that are clearly the red and the green wall of the Cornell box
/// (the egui theme is grey: only the rendered image has them).
fn wall_pixels(img: &image::RgbaImage) -> (usize, usize) {
    let mut red = 0;
    let mut green = 0;
    for p in img.pixels() {
        let [r, g, b, _] = p.0.map(|c| c as i32);
        if r > 50 && r > 2 * g && r > 2 * b {
            red += 1;
        }
        if g > 40 && g > r * 3 / 2 && g > b * 3 / 2 {
            green += 1;
        }
    }
    (red, green)
}

#[test]
fn screenshots_show_the_render_and_spp_grows() {
    let a = tmp("view-a.png");
    let b = tmp("view-b.png");
    // 128²: one full sample takes a few frames' budgets on lavapipe.
    let small = ["--width", "128", "--height", "128"];
    let (spp_a, line_a) = view(15, &a, &small);
    let (spp_b, line_b) = view(80, &b, &small);
    assert!(spp_b > spp_a, "spp did not grow: {line_a} / {line_b}");
    assert!(spp_b >= 2, "{line_b}");
    for p in [&a, &b] {
        let img = image::open(p).unwrap().to_rgba8();
        assert!(img.width() >= 800 && img.height() >= 500, "screenshot {}x{}", img.width(), img.height());
        let (red, green) = wall_pixels(&img);
        assert!(red > 1000 && green > 1000, "{}: no rendered image (red {red}, green {green} wall pixels)", p.display());
        let distinct: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
        assert!(distinct.len() > 500, "{}: only {} colours", p.display(), distinct.len());
    }
    let (ia, ib) = (image::open(&a).unwrap().to_rgba8(), image::open(&b).unwrap().to_rgba8());
    assert_eq!(ia.dimensions(), ib.dimensions());
    assert!(ia.pixels().zip(ib.pixels()).filter(|(x, y)| x != y).count() > 1000, "the two screenshots are the same");
}

#[test]
fn view_rejects_bad_input_before_opening_a_window() {
    let small = tmp("ref-8.exr");
    omis::output::write_exr(&omis::util::image::Image { width: 8, height: 8, pixels: vec![[0.5; 3]; 64] }, &small).unwrap();
    let (code, _, err) = omis(&["view", "--reference", small.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("is 8x8 but the view renders 256x256"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let (code, _, err) = omis(&["view", "/nonexistent/scene.gltf"]);
    assert_ne!(code, 0);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let (code, _, err) = omis(&["view", "--frames", "3"]);
    assert_ne!(code, 0);
    assert!(err.contains("--screenshot and --frames go together"), "{err}");
}

/// `--mode alpha:1` shows α of the light technique through the diverging
/// map, here of a path render's camera vertex (`--max-depth 3`).
#[test]
fn alpha_display_uses_the_diverging_map() {
    let shot = tmp("view-alpha.png");
    let (_, line) = view(12, &shot, &["--mode", "alpha:1", "--width", "128", "--height", "128", "--max-depth", "3"]);
    assert!(line.contains("max-depth=3"), "the status line names the depth: {line}");
    let img = image::open(&shot).unwrap().to_rgba8();
    let on_map = |p: [u8; 4]| {
        let p = p.map(|c| c as f32);
        (0..=40).any(|k| {
            let c = omis::util::color::diverging(k as f64 / 20.0 - 1.0).map(|c| c as f32);
            (0..3).all(|i| (p[i] - c[i]).abs() < 8.0)
        })
    };
    let n = img.pixels().filter(|p| on_map(p.0)).count();
    assert!(n > 20_000, "{n} pixels on the diverging map ({line})");
}

/// An image whose sums do not fit the device in one piece (`--max-buffer 1`
/// makes 256² too big) is rendered at the largest size of its aspect that
/// fits, shown scaled up, and the status line says so.
#[test]
fn too_big_an_image_renders_smaller_and_says_so() {
    let shot = tmp("view-small.png");
    let (spp, line) = view(20, &shot, &["--width", "256", "--height", "256", "--max-buffer", "1"]);
    assert!(spp >= 1, "{line}");
    let size = line.split(" · ").find(|p| p.contains("(of 256x256")).unwrap_or_else(|| panic!("no reduced size in '{line}'"));
    let (w, h) = size.split_whitespace().next().and_then(|s| s.split_once('x')).map(|(w, h)| (w.parse::<u32>().unwrap(), h.parse::<u32>().unwrap())).unwrap();
    assert!(w == h && w > 32 && w < 256, "{size}");
    let img = image::open(&shot).unwrap().to_rgba8();
    let (red, green) = wall_pixels(&img);
    assert!(red > 1000 && green > 1000, "no rendered image (red {red}, green {green} wall pixels)");
}

/// `view --allocation adaptive --mode alloc:0`: once the pilot is in, the
/// map shows where BSDF sampling dropped below the set's one sample (blue:
/// on the Cornell box most tiles choose light sampling over it).
#[test]
fn the_viewer_shows_the_allocation_map() {
    let shot = tmp("view-alloc.png");
    let (spp, line) = view(40, &shot, &["--width", "64", "--height", "64", "--allocation", "adaptive", "--pilot-spp", "1", "--mode", "alloc:0"]);
    assert!(spp >= 2, "{line}");
    let img = image::open(&shot).unwrap().to_rgba8();
    let blue = img.pixels().filter(|p| p.0[2] as i32 > p.0[0] as i32 + 60 && p.0[2] as i32 > p.0[1] as i32 + 20).count();
    assert!(blue > 2000, "no tile's BSDF count below the set's in the map ({blue} blue pixels): {line}");
}

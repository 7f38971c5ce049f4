//! Tiled rendering: an image whose per-pixel buffers do not fit the device
//! renders in tiles, each with the whole image's camera and random numbers,
//! so the tiled image is the untiled one (small tiles forced here).

use omis::mis::Technique;
use omis::render::{tiles, Tile};
use omis::scene::Scene;
use omis::settings::{Method, Settings};

mod common;

#[test]
fn tiles_cover_the_image_once_and_fit_the_limit() {
    let s = Settings::new(37, 23, 1, Method::Optimal);
    let (per, _) = omis::render::Renderer::per_pixel_bytes(&Settings { width: 1, height: 1, ..s.clone() }).unwrap();
    assert_eq!(tiles(&s, u64::MAX, None).unwrap(), vec![Tile::whole(&s)]);
    for (limit, forced) in [(per * 37 * 5 + 3, None), (per * 10, None), (u64::MAX, Some((8, 6))), (u64::MAX, Some((100, 100)))] {
        let t = tiles(&s, limit, forced).unwrap();
        let mut seen = vec![0u32; 37 * 23];
        for t in &t {
            assert!(t.width as u64 * t.height as u64 * per <= limit, "{t:?}");
            for y in t.y..t.y + t.height {
                for x in t.x..t.x + t.width {
                    seen[(y * 37 + x) as usize] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "limit {limit}, forced {forced:?}: {t:?}");
    }
    assert_eq!(tiles(&s, per * 37 * 5 + 3, None).unwrap().len(), 5, "bands of 5 full rows");
    let e = tiles(&s, per * 4, Some((8, 6))).unwrap_err().to_string();
    assert!(e.contains("--tile 8x6") && !e.contains('\n'), "{e}");
}

/// The same render in 7×5 tiles (edges not a multiple) and whole: the same
/// pixels up to float rounding, for a heuristic and both optimal estimators.
#[test]
fn a_tiled_render_equals_the_untiled_one() {
    let g = common::gpu();
    let scene = Scene::cornell();
    let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    for m in [Method::Power, Method::Optimal, Method::OptimalProgressive] {
        let s = Settings { seed: 5, samples: vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1)], update_step: 4, ..Settings::new(24, 20, 16, m) };
        let (whole, _) = r.render(&s, &mut |_, _| {}).unwrap();
        let mut last = (0, 0);
        let (tiled, _) = r.render_tiled(&s, Some((7, 5)), &mut |d, t| last = (d, t)).unwrap();
        assert_eq!(last, (16 * 16, 16 * 16), "progress counts every tile's samples");
        let peak = whole.pixels.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
        let worst = whole.pixels.iter().flatten().zip(tiled.pixels.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(peak > 0.1 && worst <= 1e-5 * peak, "{}: tiled and whole differ by {worst} (peak {peak})", m.name());
    }
}

/// `omis render --tile` writes the untiled image; `--aov` with tiles is a
/// one-line error; `omis info --tile` reports the tiling.
#[test]
fn commands_take_a_tile_size() {
    let exr = |n: &str| common::tmp(n);
    let base = ["render", "--width", "20", "--height", "12", "--spp", "4", "--seed", "3"];
    let (c, _, e) = common::omis(&[&base[..], &["--out", exr("whole.exr").to_str().unwrap(), "--png", exr("whole.png").to_str().unwrap()]].concat());
    assert_eq!(c, 0, "{e}");
    let (c, out, e) =
        common::omis(&[&base[..], &["--tile", "8x5", "--out", exr("tiled.exr").to_str().unwrap(), "--png", exr("tiled.png").to_str().unwrap()]].concat());
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("tiles=9"), "{out}");
    let (a, b) = (omis::output::read_exr(&exr("whole.exr")).unwrap(), omis::output::read_exr(&exr("tiled.exr")).unwrap());
    let worst = a.pixels.iter().flatten().zip(b.pixels.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "{worst}");
    let (c, _, e) = common::omis(&[&base[..], &["--tile", "8x5", "--aov", "--out", exr("aov.exr").to_str().unwrap()]].concat());
    assert!(c != 0 && e.contains("not tiled yet") && e.trim().lines().count() == 1, "{e}");
    let (c, _, e) = common::omis(&[&base[..], &["--tile", "8", "--out", exr("bad.exr").to_str().unwrap()]].concat());
    assert!(c != 0 && e.contains("WxH"), "{e}");
    let (c, out, e) = common::omis(&["info", "--width", "20", "--height", "12", "--tile", "8x5"]);
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("tiling: 9 tiles of up to 8x5"), "{out}");
}

//! Tiled rendering: an image whose per-pixel buffers do not fit the device
//! renders in tiles, each with the whole image's camera and random numbers,
//! so the tiled image is the untiled one (small tiles forced here).

use omis::mis::Technique;
use omis::render::{tiles, Tile};
use omis::scene::Scene;
use omis::settings::{Method, Settings};

use crate::common;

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
        let (worst, peak) = common::worst_and_peak(&whole, &tiled);
        assert!(peak > 0.1 && worst <= 1e-5 * peak, "{}: tiled and whole differ by {worst} (peak {peak})", m.name());
    }
}

/// `omis render --tile` writes the untiled image and AOV layers; `omis
/// info --tile` reports the tiling.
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
    // --aov: the tiled layers are the untiled ones.
    for (name, tile) in [("aov_whole", None), ("aov_tiled", Some("8x5"))] {
        let mut args = base.to_vec();
        args.extend(tile.map(|t| ["--tile", t]).iter().flatten());
        let (o, p) = (exr(&format!("{name}.exr")), exr(&format!("{name}.png")));
        let (c, _, e) = common::omis(&[&args[..], &["--aov", "--out", o.to_str().unwrap(), "--png", p.to_str().unwrap()]].concat());
        assert_eq!(c, 0, "{e}");
    }
    let (a, b) = (omis::output::read_exr_channels(&exr("aov_whole.exr")).unwrap(), omis::output::read_exr_channels(&exr("aov_tiled.exr")).unwrap());
    assert_eq!(a.iter().map(|c| &c.0).collect::<Vec<_>>(), b.iter().map(|c| &c.0).collect::<Vec<_>>());
    assert!(a.iter().any(|c| c.0 == "alpha.bsdf.R") && a.iter().any(|c| c.0.starts_with("weight.")), "{:?}", a.iter().map(|c| &c.0).collect::<Vec<_>>());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        let peak = x.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
        let worst = x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0f32, f32::max);
        // α of an ill-conditioned pixel moves with the last bits of its sums.
        let tol = if name.starts_with("cond") { 1e-2 * peak } else { 2e-3 * peak };
        assert!(worst <= tol, "layer {name}: tiled and whole differ by {worst} (peak {peak})");
    }
    let (c, _, e) = common::omis(&[&base[..], &["--tile", "8", "--out", exr("bad.exr").to_str().unwrap()]].concat());
    assert!(c != 0 && e.contains("WxH"), "{e}");
    let (c, out, e) = common::omis(&["info", "--width", "20", "--height", "12", "--tile", "8x5"]);
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("tiling: 9 tiles of up to 8x5"), "{out}");
    // Without --general only the render's own kernel is compiled.
    assert!(out.contains("general kernel not built (--general)"), "{out}");
}

/// A tiled `--accumulators` file (tiles out of file order: 8x5 tiles of a
/// 20-wide image) is the untiled render's sums, and merges with an untiled
/// file of another seed; the merge in bands of one row equals the whole.
#[test]
fn tiled_accumulators_merge_with_untiled_ones() {
    use omis::accum::{merge_files_in_bands, Accumulators};
    let f = |n: &str| common::tmp(n).to_str().unwrap().to_string();
    let render = |name: &str, seed: &str, tile: Option<&str>| {
        let mut args = vec!["render", "--width", "20", "--height", "12", "--spp", "4", "--seed", seed, "--aov"];
        args.extend(tile.map(|t| ["--tile", t]).iter().flatten());
        let (acc, o, p) = (f(&format!("{name}.omisacc")), f(&format!("{name}.exr")), f(&format!("{name}.png")));
        let (c, _, e) = common::omis(&[&args[..], &["--accumulators", &acc, "--out", &o, "--png", &p]].concat());
        assert_eq!(c, 0, "{e}");
        std::path::PathBuf::from(acc)
    };
    let tiled = render("acc_tiled", "3", Some("8x5"));
    let whole = render("acc_whole", "3", None);
    let other = render("acc_other", "4", None);
    let (a, b) = (Accumulators::read(&tiled).unwrap(), Accumulators::read(&whole).unwrap());
    assert_eq!(a.header, b.header);
    let worst = a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs() / (x.abs() + y.abs() + 1e-6)).fold(0.0f64, f64::max);
    assert!(worst < 1e-4, "tiled and untiled sums differ by {worst:.2e} (relative)");
    let merged = f("acc_merged.exr");
    let (c, out, e) = common::omis(&["merge", tiled.to_str().unwrap(), other.to_str().unwrap(), "--out", &merged, "--aov"]);
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("spp=8") && out.contains("[3, 4]"), "{out}");
    let (c, _, e) = common::omis(&["merge", whole.to_str().unwrap(), other.to_str().unwrap(), "--out", &f("acc_merged_whole.exr")]);
    assert_eq!(c, 0, "{e}");
    let (x, y) = (omis::output::read_exr(std::path::Path::new(&merged)).unwrap(), omis::output::read_exr(&common::tmp("acc_merged_whole.exr")).unwrap());
    let (worst, peak) = common::worst_and_peak(&y, &x);
    assert!(peak > 0.1 && worst <= 1e-4 * peak, "merges of the tiled and the untiled file differ by {worst} (peak {peak})");
    // Bands of one row (and a merged file written band by band) = one band.
    let paths = [tiled.clone(), other.clone()];
    let out1 = common::tmp("acc_banded.omisacc");
    let banded = merge_files_in_bands(&paths, true, Some(&out1), 1).unwrap();
    let one = merge_files_in_bands(&paths, true, None, usize::MAX).unwrap();
    assert_eq!(banded.image.pixels, one.image.pixels);
    assert_eq!(banded.layers, one.layers);
    let in_memory = Accumulators::merge(vec![Accumulators::read(&tiled).unwrap(), Accumulators::read(&other).unwrap()]).unwrap();
    let written = Accumulators::read(&out1).unwrap();
    assert_eq!((written.header, written.data), (in_memory.header, in_memory.data));
}

/// The largest untiled image of an aspect fits the limit and fills most of it.
#[test]
fn the_largest_untiled_size_fits_the_limit() {
    use omis::render::largest_untiled;
    for (w, h, m) in [(1920, 1080, Method::Optimal), (640, 2000, Method::Power), (16, 16, Method::Optimal)] {
        let s = Settings::new(w, h, 1, m);
        let (per, solved) = omis::render::Renderer::per_pixel_bytes(&Settings { width: 1, height: 1, ..s.clone() }).unwrap();
        let per = per.max(if solved > 16 { solved } else { 0 });
        for limit in [1u64 << 20, 128 << 20] {
            let (fw, fh) = largest_untiled(&s, limit).unwrap();
            let bytes = fw as u64 * fh as u64 * per;
            assert!(bytes <= limit, "{w}x{h} at {limit}: {fw}x{fh} needs {bytes}");
            assert!(fw <= w && fh <= h);
            if (fw, fh) != (w, h) {
                assert!(bytes as f64 > 0.97 * limit as f64, "{w}x{h} at {limit}: {fw}x{fh} uses {bytes}");
                assert!(tiles(&Settings { width: fw, height: fh, ..s.clone() }, limit, None).unwrap().len() == 1);
            }
        }
    }
}

/// `compare` runs its methods untiled: too big an image for them is a
/// one-line error naming the size that fits (`--max-buffer` lowers the limit).
#[test]
fn compare_names_the_size_that_fits() {
    let out = common::tmp("cmp_big");
    let (c, _, e) = common::omis(&[
        "compare",
        "--max-buffer",
        "1",
        "--width",
        "200",
        "--height",
        "200",
        "--time",
        "0.1",
        "--reference-spp",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(c != 0 && e.contains("use at most") && e.trim().lines().count() == 1 && !e.contains("panicked"), "{e}");
}

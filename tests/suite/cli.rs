//! The `omis` binary on good and bad input: one-line errors, non-zero exit,
//! never a panic, never a NaN pixel.

use crate::common;

use common::{omis, omis_env, tmp};
use std::path::Path;

/// A one-mesh glTF with the given positions and indices (and an emissive material).
fn mesh_gltf(pos: &[[f32; 3]], idx: &[u16], emissive: bool) -> String {
    let mut bin: Vec<u8> = pos.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    let ioff = bin.len();
    bin.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let em = if emissive { r#","emissiveFactor":[1,1,1]"# } else { "" };
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"material":0}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"metallicFactor":0}}{em}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3","min":[0,0,0],"max":[2,1,0]}},{{"bufferView":1,"componentType":5123,"count":{},"type":"SCALAR"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{}}},{{"buffer":0,"byteOffset":{},"byteLength":{}}}],
"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
        pos.len(),
        idx.len(),
        ioff,
        ioff,
        idx.len() * 2,
        bin.len(),
        omis::generate::cornell::base64(&bin)
    )
}

pub fn assert_one_line_error(code: i32, err: &str, needle: &str) {
    assert_ne!(code, 0, "must fail: {err}");
    assert!(!err.contains("panicked"), "no panic: {err}");
    let lines: Vec<_> = err.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "one error line: {err}");
    assert!(lines[0].to_lowercase().contains(needle), "'{needle}' in: {err}");
}

fn render_file(scene: &Path, extra: &[&str]) -> (i32, String, String) {
    let exr = tmp("o.exr");
    let png = tmp("o.png");
    let mut args = vec!["render", scene.to_str().unwrap(), "--spp", "2", "--width", "16", "--height", "16"];
    args.extend_from_slice(extra);
    let (e, p) = (exr.to_str().unwrap().to_string(), png.to_str().unwrap().to_string());
    args.extend(["--out", &e, "--png", &p]);
    omis(&args)
}

#[test]
fn missing_file() {
    let (c, _, e) = render_file(Path::new("/nonexistent/scene.gltf"), &[]);
    assert_one_line_error(c, &e, "not found");
}

#[test]
fn not_gltf() {
    let p = tmp("junk.gltf");
    std::fs::write(&p, "this is not json").unwrap();
    let (c, _, e) = render_file(&p, &[]);
    assert_one_line_error(c, &e, "gltf");
    let p = tmp("junk.glb");
    std::fs::write(&p, [0x67, 0x6c, 0x54, 0x46, 2, 0, 0, 0, 99, 0, 0, 0]).unwrap();
    let (c, _, e) = render_file(&p, &[]);
    assert_one_line_error(c, &e, "gltf");
}

#[test]
fn truncated_bin() {
    let dir = tmp("trunc");
    std::fs::create_dir_all(&dir).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/Box/glTF");
    std::fs::copy(src.join("Box.gltf"), dir.join("Box.gltf")).unwrap();
    let bin = std::fs::read(src.join("Box0.bin")).unwrap();
    std::fs::write(dir.join("Box0.bin"), &bin[..bin.len() / 2]).unwrap();
    let (c, _, e) = render_file(&dir.join("Box.gltf"), &[]);
    assert_one_line_error(c, &e, "");
    assert!(e.to_lowercase().contains("buffer") || e.to_lowercase().contains("truncated"), "{e}");
}

#[test]
fn out_of_range_indices() {
    let p = tmp("oob.gltf");
    std::fs::write(&p, mesh_gltf(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[0, 1, 7], true)).unwrap();
    let (c, _, e) = render_file(&p, &[]);
    assert_one_line_error(c, &e, "out of range");
}

#[test]
fn nan_and_inf_positions() {
    for bad in [f32::NAN, f32::INFINITY] {
        let p = tmp("nan.gltf");
        std::fs::write(&p, mesh_gltf(&[[0.0, 0.0, 0.0], [1.0, bad, 0.0], [0.0, 1.0, 0.0]], &[0, 1, 2], true)).unwrap();
        let (c, _, e) = render_file(&p, &[]);
        assert_one_line_error(c, &e, "non-finite");
    }
}

#[test]
fn only_degenerate_triangles() {
    let p = tmp("degen.gltf");
    std::fs::write(&p, mesh_gltf(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], &[0, 1, 2, 0, 0, 1], true)).unwrap();
    let (c, _, e) = render_file(&p, &[]);
    assert_one_line_error(c, &e, "degenerate");
}

#[test]
fn bad_flags() {
    let (c, _, e) = omis(&["render", "--method", "nonsense", "--spp", "1"]);
    assert_one_line_error(c, &e, "unknown method");
    let (c, _, e) = omis(&["render", "--samples", "bsdf=x"]);
    assert_one_line_error(c, &e, "samples");
    let (c, _, e) = omis(&["render", "--spp", "0"]);
    assert_one_line_error(c, &e, "spp");
    let (c, _, e) = omis(&[
        "render",
        "--adapter",
        "no-such-adapter-xyz",
        "--spp",
        "1",
        "--width",
        "4",
        "--height",
        "4",
        "--out",
        tmp("a.exr").to_str().unwrap(),
        "--png",
        tmp("a.png").to_str().unwrap(),
    ]);
    assert_one_line_error(c, &e, "no adapter matches");
}

/// Degenerate triangles among good ones and a scene without emitters render
/// (warnings): documented behaviour, exit 0, finite pixels; black with
/// `--env none`, else under the built-in white environment.
#[test]
fn renders_with_warnings_and_finite_pixels() {
    let p = tmp("mixed.gltf");
    let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
    std::fs::write(&p, mesh_gltf(&pos, &[0, 1, 2, 0, 1, 3], false)).unwrap();
    let exr = tmp("mixed.exr");
    let png = tmp("mixed.png");
    let args = ["render", p.to_str().unwrap(), "--spp", "2", "--width", "16", "--height", "16", "--out", exr.to_str().unwrap(), "--png", png.to_str().unwrap()];
    let (c, out, e) = omis(&[&args[..], &["--env", "none"]].concat());
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("degenerate") && e.contains("no emitters"), "{e}");
    assert!(out.contains("spp=2 seconds="), "{out}");
    let img = omis::output::read_exr(&exr).unwrap();
    assert_eq!((img.width, img.height), (16, 16));
    assert!(img.pixels.iter().flatten().all(|&v| v == 0.0), "no emitters, --env none: black");
    assert!(png.exists());
    let (c, _, e) = omis(&args);
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("uniform white environment"), "{e}");
    let img = omis::output::read_exr(&exr).unwrap();
    // The background sees radiance 1; the triangles are lit by it.
    assert!(img.pixels.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
    assert!(img.pixels.iter().filter(|p| (p[0] - 1.0).abs() < 1e-6).count() > 16, "background of radiance 1");
    assert!(img.pixels.iter().any(|p| p[0] > 0.0 && (p[0] - 1.0).abs() > 1e-3), "lit surfaces");
}

/// `--env` with a file that is missing, not an image or of another kind.
#[test]
fn bad_environment_maps_are_one_line_errors() {
    let junk = tmp("junk.exr");
    std::fs::write(&junk, b"not an exr").unwrap();
    let txt = tmp("sky.txt");
    std::fs::write(&txt, b"x").unwrap();
    for (file, want) in [("/nonexistent/sky.hdr", "does not exist"), (junk.to_str().unwrap(), "cannot read"), (txt.to_str().unwrap(), ".exr or .hdr")] {
        let (c, _, e) = omis(&["render", "--env", file, "--spp", "1", "--width", "8", "--height", "8"]);
        assert_one_line_error(c, &e, want);
    }
    let sky = tmp("cli-sky.exr");
    omis::output::write_exr(&omis::util::image::Image { width: 4, height: 2, pixels: vec![[1.0, 2.0, 3.0]; 8] }, &sky).unwrap();
    let (c, _, e) = omis(&["render", "--env", sky.to_str().unwrap(), "--env-strength", "-1", "--spp", "1", "--width", "8", "--height", "8"]);
    assert_one_line_error(c, &e, "--env-strength -1");
    let out = tmp("cli-sky-out.exr");
    let (c, _, e) = omis(&[
        "render",
        "--env",
        sky.to_str().unwrap(),
        "--env-rotation",
        "-90",
        "--spp",
        "1",
        "--width",
        "8",
        "--height",
        "8",
        "--out",
        out.to_str().unwrap(),
        "--png",
        tmp("cli-sky-out.png").to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let (c, _, e) = omis(&["info", "--no-gpu", "--techniques", "bsdf,env"]);
    assert_eq!(c, 0, "{e}");
}

/// The default render: summary line, EXR with the light in the top rows
/// (first row = top of the image), PNG written.
#[test]
fn default_scene_renders_top_row_first() {
    let exr = tmp("cb.exr");
    let png = tmp("cb.png");
    let (c, out, e) = omis(&["render", "--spp", "4", "--width", "32", "--height", "32", "--out", exr.to_str().unwrap(), "--png", png.to_str().unwrap(), "-v"]);
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("adapter:"), "-v prints the adapter: {e}");
    let line = out.lines().last().unwrap();
    assert!(line.starts_with("spp=4 seconds=") && line.contains("msamples_per_s="), "{line}");
    let img = omis::output::read_exr(&exr).unwrap();
    let (mut best, mut at) = (0.0, 0);
    for (i, p) in img.pixels.iter().enumerate() {
        assert!(p.iter().all(|v| v.is_finite()));
        if p[0] > best {
            best = p[0];
            at = i;
        }
    }
    assert!(best > 5.0, "the light is seen directly");
    assert!(at / 32 < 8, "the light is in the top rows (row {})", at / 32);
    assert!(image::open(&png).is_ok());
}

/// The workgroup shape (chosen per adapter class, `OMIS_WORKGROUP` to
/// override) changes only how pixels are grouped: a 21×13 image (not a
/// multiple of either shape) renders the same; a malformed shape is a
/// one-line error.
#[test]
fn workgroup_shape_leaves_the_image_unchanged() {
    let a = tmp("wg-default.exr");
    let b = tmp("wg-16x2.exr");
    let run = |o: &Path, env: &[(&str, &str)]| omis_env(&["render", "--spp", "2", "--width", "21", "--height", "13", "--out", o.to_str().unwrap()], env);
    let (c, _, e) = run(&a, &[]);
    assert_eq!(c, 0, "{e}");
    let (c, _, e) = run(&b, &[("OMIS_WORKGROUP", "16x2")]);
    assert_eq!(c, 0, "{e}");
    let (ia, ib) = (omis::output::read_exr(&a).unwrap(), omis::output::read_exr(&b).unwrap());
    assert_eq!(ia.pixels.len(), 21 * 13);
    let lit = ia.pixels.iter().filter(|p| p[0] > 0.0).count();
    assert!(lit > 100, "the image is not empty ({lit} lit pixels)");
    for (i, (p, q)) in ia.pixels.iter().zip(&ib.pixels).enumerate() {
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() <= 1e-5 * p[k].abs().max(1.0), "pixel {i}: {p:?} vs {q:?}");
        }
    }
    let (c, _, e) = run(&b, &[("OMIS_WORKGROUP", "0x8")]);
    assert_one_line_error(c, &e, "omis_workgroup");
}

/// `--aov` writes the documented layers; the techniques' own images and the
/// optimal image estimate the same thing; the condition estimate is ≥ 1 where
/// defined (−1 marks a fallback); the weight layers are finite and not all 0.
#[test]
fn aov_layers_are_written_and_consistent() {
    let exr = tmp("aov.exr");
    let png = tmp("aov.png");
    let (c, _, e) =
        omis(&["render", "--aov", "--spp", "64", "--width", "16", "--height", "16", "--out", exr.to_str().unwrap(), "--png", png.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let ch = omis::output::read_exr_channels(&exr).unwrap();
    let get = |n: &str| ch.iter().find(|c| c.0 == n).unwrap_or_else(|| panic!("layer {n} in {:?}", ch.iter().map(|c| &c.0).collect::<Vec<_>>())).1.clone();
    for t in ["bsdf", "light-power"] {
        for c in ["R", "G", "B"] {
            for l in ["alpha", "technique"] {
                assert!(get(&format!("{l}.{t}.{c}")).iter().all(|v| v.is_finite()));
            }
        }
    }
    let cond = get("cond.Y");
    assert!(cond.iter().all(|&c| c >= 1.0 - 1e-3 || c == -1.0), "cond ≥ 1 or −1 (fallback)");
    let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let (img, tb, tl) = (mean(&get("R")), mean(&get("technique.bsdf.R")), mean(&get("technique.light-power.R")));
    assert!((tb - tl).abs() < 0.2 * tl && tl < img * 1.01, "technique images {tb} {tl} vs image {img} (+ emission)");
    let (wb, wl) = (get("weight.bsdf.Y"), get("weight.light-power.Y"));
    assert!(wb.iter().chain(&wl).all(|v| v.is_finite()));
    assert!(wl.iter().any(|&w| w != 0.0));
    let (c2, _, e2) = omis(&["render", "--aov", "--method", "power", "--spp", "1"]);
    assert_ne!(c2, 0);
    assert!(e2.contains("--aov needs"), "{e2}");
}

/// `omis bench --json` measures every method on both embedded boxes, with
/// GPU timestamps where the adapter has them.
#[test]
fn bench_json_lists_every_method() {
    let (c, out, e) = omis(&["bench", "--size", "16", "--spp", "2", "--pairs", "1", "--json"]);
    assert_eq!(c, 0, "{e}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|err| panic!("{err}: {out}"));
    assert_eq!(v["max_depth"], 2, "direct light unless --max-depth");
    assert!(v["adapter"].as_str().is_some_and(|a| !a.is_empty()));
    // The workgroup chosen for the adapter class (lavapipe: 8 SIMD lanes × 8 rows).
    let wg: Vec<u64> = v["workgroup"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    assert!(wg.len() == 2 && wg[0] * wg[1] >= 8 && wg[0].is_multiple_of(4), "{wg:?}");
    let rows = v["results"].as_array().unwrap();
    let scenes = v["scenes"].as_array().unwrap();
    let cornell = scenes.iter().find(|s| s["name"] == "cornell").unwrap();
    assert!(cornell["sah_cost"].as_f64().unwrap() > 0.0 && cornell["bvh_nodes"].as_u64().unwrap() > 1, "{cornell}");
    for m in ["bsdf", "light-power", "balance", "power", "optimal", "optimal-progressive"] {
        for sc in ["cornell", "cornell-glossy"] {
            let r = rows.iter().find(|r| r["method"] == m && r["scene"] == sc).unwrap_or_else(|| panic!("{sc} {m}"));
            let ms = r["msamples_per_s"].as_f64().unwrap();
            assert!(ms > 0.0);
            let (cam, shd, bsdf) =
                (r["camera_mrays_per_s"].as_f64().unwrap(), r["shadow_mrays_per_s"].as_f64().unwrap(), r["bsdf_mrays_per_s"].as_f64().unwrap());
            assert!((cam - ms).abs() < 1e-9 * ms.max(1.0), "{r}");
            // BSDF sampling traces no shadow rays, light sampling no BSDF rays;
            // every technique sample traces at most one ray.
            assert_eq!(m == "bsdf", shd == 0.0, "{r}");
            assert_eq!(m == "light-power", bsdf == 0.0, "{r}");
            assert!(shd <= cam && bsdf <= cam, "{r}");
            assert!((r["mrays_per_s"].as_f64().unwrap() - (cam + shd + bsdf)).abs() < 1e-6 * cam.max(1.0));
            if m.starts_with("optimal") {
                assert!(r["solve_ms"].as_f64().unwrap() > 0.0);
            }
        }
    }
    let ov = v["optimal_overhead"].as_array().unwrap();
    for sc in ["cornell", "cornell-glossy", "many-lights"] {
        let o = ov.iter().find(|o| o["scene"] == sc).unwrap_or_else(|| panic!("overhead of {sc}: {ov:?}"));
        assert_eq!(o["pairs"], 1);
        let (b, op, s) = (o["balance_sample_s"].as_f64().unwrap(), o["optimal_sample_s"].as_f64().unwrap(), o["solve_ms"].as_f64().unwrap());
        assert!(b > 0.0 && op > 0.0 && s > 0.0, "{o}");
        let pct = o["overhead_percent_median"].as_f64().unwrap();
        assert!((((op + s * 1e-3) / b - 1.0) * 100.0 - pct).abs() < 1e-6 * pct.abs().max(1.0), "{o}");
    }
}

/// `--techniques`, `--preset`, `--samples` and technique names as methods;
/// the default set depends on the number of emitters.
#[test]
fn technique_sets_presets_and_defaults() {
    let out = |name: &str| (tmp(&format!("{name}.exr")), tmp(&format!("{name}.png")));
    let run = |extra: &[&str], name: &str| {
        let (e, p) = out(name);
        let mut args = vec!["render", "-v", "--spp", "1", "--width", "8", "--height", "8", "--out", e.to_str().unwrap(), "--png", p.to_str().unwrap()];
        args.extend_from_slice(extra);
        omis(&args)
    };
    let ml = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/many-lights.gltf");
    let ml = ml.to_str().unwrap();
    let (c, _, e) = run(&[ml], "ml-default");
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("techniques: bsdf=1,light-trained=1,light-uniform=1"), "{e}");
    let (c, _, e) = run(&[], "cb-default");
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("techniques: bsdf=1,light-power=1"), "{e}");
    let (c, _, e) = run(&[ml, "--preset", "nomax", "--samples", "light-nomax=2"], "ml-nomax");
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("techniques: light-trained=1,light-nomax=2"), "{e}");
    let (c, _, e) = run(&[ml, "--techniques", "light-trained,light-uniform", "--method", "power"], "ml-def");
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("method: power, techniques: light-trained=1,light-uniform=1"), "{e}");
    let (c, _, e) = run(&[ml, "--method", "light-uniform"], "ml-uni");
    assert_eq!(c, 0, "{e}");
    assert!(e.contains("techniques: light-uniform=1"), "{e}");
    let (c, _, e) = run(&["--techniques", "bsdf,light-magic"], "bad1");
    assert_one_line_error(c, &e, "unknown technique");
    let (c, _, e) = run(&["--preset", "fancy"], "bad2");
    assert_one_line_error(c, &e, "unknown preset");
    let (c, _, e) = run(&["--techniques", "bsdf", "--samples", "light=1"], "bad3");
    assert_one_line_error(c, &e, "not among the techniques");
}

/// `render` is the default command, flags and scene included; usage
/// errors exit 2 with one `error:` line (and clap's usage hint), input
/// errors 1; seconds= is the sampling, the set-up printed apart, and a
/// finished render's rate is never 0.00.
#[test]
fn the_default_command_and_the_error_contract() {
    let (exr, png) = (tmp("default-cmd.exr"), tmp("default-cmd.png"));
    let (code, out, err) = omis(&["--width", "8", "--height", "8", "--spp", "1", "--out", exr.to_str().unwrap(), "--png", png.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let line = out.lines().find(|l| l.starts_with("spp=1 seconds=")).unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains(" setup_seconds=") && line.contains(" training_seconds="), "{line}");
    let rate: f64 = line.split("msamples_per_s=").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap();
    assert!(rate > 0.0, "{line}");
    let scene = tmp("default-cmd.gltf");
    let (code, _, err) = omis(&["gen-scene", "furnace", scene.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = omis(&[scene.to_str().unwrap(), "--width", "8", "--spp", "1", "--out", exr.to_str().unwrap(), "--png", png.to_str().unwrap()]);
    assert_eq!(code, 0, "a scene without a command renders: {err}");
    for args in [&["--widht", "8"][..], &["render", "--spp", "abc"], &["render", "--tile", "0x0"], &["info", "--bogus"]] {
        let (code, _, err) = omis(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "{args:?}: {err}");
    }
    let (code, _, err) = omis(&["render", "no-such-scene.gltf"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// `render --seconds S` samples until S seconds have passed (after the
/// set-up), prints the spp reached, and its accumulators record that spp;
/// `--spp` caps it; a bad budget and a tiled image are one-line errors.
#[test]
fn render_for_seconds_stops_at_the_budget_and_records_its_spp() {
    let field = |out: &str, key: &str| -> f64 {
        let v = out.split_whitespace().find_map(|w| w.strip_prefix(key)).unwrap_or_else(|| panic!("no {key} in {out}"));
        v.parse().unwrap_or_else(|_| panic!("{key}{v}"))
    };
    let (exr, png, acc, merged) = (tmp("sec.exr"), tmp("sec.png"), tmp("sec.omisacc"), tmp("sec-m.exr"));
    let files = ["--out", exr.to_str().unwrap(), "--png", png.to_str().unwrap()];
    let mut args = vec!["render", "--seconds", "0.4", "--width", "16", "--height", "16", "--accumulators", acc.to_str().unwrap()];
    args.extend(files);
    let (c, out, e) = omis(&args);
    assert_eq!(c, 0, "{e}");
    let (spp, secs) = (field(&out, "spp="), field(&out, "seconds="));
    // It stops once less than a sample's time is left: at least half the budget passed.
    assert!(spp >= 1.0 && secs >= 0.2, "{out}");
    let mpng = tmp("sec-m.png");
    let (c, out, e) = omis(&["merge", acc.to_str().unwrap(), "--out", merged.to_str().unwrap(), "--png", mpng.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    assert_eq!(field(&out, "spp="), spp, "{out}");
    // --spp caps the samples long before 100 s.
    let mut args = vec!["render", "--seconds", "100", "--spp", "3", "--width", "16", "--height", "16"];
    args.extend(files);
    let (c, out, e) = omis(&args);
    assert_eq!(c, 0, "{e}");
    assert_eq!(field(&out, "spp="), 3.0, "{out}");
    for (budget, extra, needle) in [("0", None, "--seconds"), ("nan", None, "--seconds"), ("1e9", None, "--seconds"), ("1", Some("8x8"), "one tile")] {
        let mut args = vec!["render", "--seconds", budget, "--width", "16", "--height", "16"];
        if let Some(t) = extra {
            args.extend(["--tile", t]);
        }
        args.extend(files);
        let (c, _, e) = omis(&args);
        assert_one_line_error(c, &e, needle);
    }
}

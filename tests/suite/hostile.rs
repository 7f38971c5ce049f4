//! Issue 44: hostile input gets one `error:` line and a non-zero exit code,
//! outputs are atomic and never clobber inputs. Each case asserts the exit
//! code, the single error line and the bytes of every file that existed
//! before (rows of the issue's table in the comments).

use crate::cli::assert_one_line_error;
use crate::common::{omis, tmp, xdg_runtime_dir};
use std::path::{Path, PathBuf};

const TINY: &[&str] = &["--width", "8", "--height", "8", "--spp", "1"];

/// A fresh directory of this test's own.
fn dir(name: &str) -> PathBuf {
    let d = tmp(&format!("hostile-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file in `d` with its bytes (hidden temporary files included).
fn snapshot(d: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| std::fs::symlink_metadata(p).unwrap().is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    v.sort();
    v
}

/// Run omis in `d` with `args`: it must fail with one error line holding
/// `needle`, and leave every file in `d` as it was (nothing added).
fn refused(d: &Path, args: &[&str], needle: &str) {
    let before = snapshot(d);
    let (code, _, err) = omis(args);
    assert_one_line_error(code, &err, needle);
    assert_eq!(snapshot(d), before, "{args:?} changed files");
}

/// A scene, an environment map and one render's outputs to protect.
fn setup(d: &Path) -> (PathBuf, PathBuf) {
    let scene = d.join("f.gltf");
    let (code, _, err) = omis(&["gen-scene", "furnace", s(&scene)]);
    assert_eq!(code, 0, "{err}");
    let env = d.join("sky.exr");
    let mut args = vec!["render", "--out", s(&env), "--png"];
    let png = d.join("first.png");
    args.push(s(&png));
    args.extend_from_slice(TINY);
    let (code, _, err) = omis(&args);
    assert_eq!(code, 0, "{err}");
    (scene, env)
}

/// Rows 6, 7, 11, 12: inputs never written over, two outputs never on one
/// file, extensions and directories checked before any work.
#[test]
fn outputs_never_clobber_inputs_or_each_other() {
    let d = dir("clobber");
    let (scene, env) = setup(&d);
    let p = |n: &str| d.join(n);
    let render = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = vec!["render".into(), s(&scene).into()];
        v.extend(TINY.iter().map(|x| x.to_string()));
        v.extend(extra.iter().map(|x| x.to_string()));
        v
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (render(&["--out", s(&scene)]), "expected a .exr file"),
        (render(&["--out", s(&p("o.exr")), "--png", s(&p("o.png")), "--accumulators", s(&scene)]), "refusing to overwrite an input"),
        (render(&["--out", s(&p("./f.gltf")), "--png", s(&p("o.png"))]), "expected a .exr file"),
        (render(&["--env", s(&env), "--out", s(&env), "--png", s(&p("o.png"))]), "is the environment map"),
        (render(&["--out", s(&p("k.exr")), "--png", s(&p("k.exr"))]), "expected a .png file"),
        (render(&["--out", s(&p("k.exr")), "--png", s(&p("x.bmpx"))]), "expected a .png file"),
        (render(&["--out", s(&p("k.exr")), "--png", s(&p("k.png")), "--accumulators", s(&d)]), "is a directory"),
        (render(&["--out", s(&p("k.exr")), "--png", s(&p("k.png")), "--accumulators", s(&p("./k.exr"))]), "are the same file"),
        (render(&["--out", s(&p("k.exr")), "--png", s(&p("k.png")), "--accumulators", s(&p("k.png"))]), "are the same file"),
        (render(&["--out", s(&p("nowhere/k.exr")), "--png", s(&p("k.png"))]), "does not exist"),
    ];
    for (args, needle) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&d, &a, needle);
    }
    // Through a symlink: the link names the scene.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&scene, p("link.exr")).unwrap();
        let a = render(&["--out", s(&p("link.exr")), "--png", s(&p("o.png"))]);
        refused(&d, &a.iter().map(String::as_str).collect::<Vec<_>>(), "refusing to overwrite an input");
        std::fs::remove_file(p("link.exr")).unwrap();
    }
    // Merge: its inputs, and its outputs on each other.
    let acc = p("a.acc");
    let a = render(&["--out", s(&p("a.exr")), "--png", s(&p("a.png")), "--accumulators", s(&acc)]);
    let (code, _, err) = omis(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    refused(&d, &["merge", s(&acc), "--out", s(&acc)], "expected a .exr file");
    refused(&d, &["merge", s(&acc), "--out", s(&p("m.exr")), "--accumulators", s(&acc)], "is an input of the merge");
    refused(&d, &["merge", s(&acc), "--out", s(&p("m.exr")), "--png", s(&p("m.png")), "--accumulators", s(&p("m.png"))], "are the same file");
    // compare: a --reference that is one of its own outputs.
    let cmp = p("cmp");
    let (code, _, err) = omis(&["compare", "--width", "8", "--height", "8", "--time", "0.05", "--reference-spp", "16", "--methods", "power", "--out", s(&cmp)]);
    assert_eq!(code, 0, "{err}");
    let before = snapshot(&cmp);
    let (code, _, err) =
        omis(&["compare", "--width", "8", "--height", "8", "--time", "0.05", "--methods", "power", "--reference", s(&cmp.join("power.exr")), "--out", s(&cmp)]);
    assert_one_line_error(code, &err, "is the reference");
    assert_eq!(snapshot(&cmp), before, "compare changed its reference");
    // gen-scene creates its directory (the manual's `big/staircase.gltf`).
    let (code, _, err) = omis(&["gen-scene", "furnace", s(&p("new/dir/f.gltf"))]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_dir_all(&d).ok();
}

/// Rows 8, 9, 10: a write that fails (the file-size limit, as a full disk
/// would) is an error and leaves the old file and no temporary one; a
/// write killed half-way leaves the old file whole; a device is never
/// written over or unlinked. (`merge` writes through the same code as
/// `render` and needs no device: lavapipe's memory is a memfd, which the
/// file-size limit breaks.)
#[cfg(unix)]
#[test]
fn failed_and_interrupted_writes_leave_old_files() {
    let d = dir("writes");
    let (scene, _) = setup(&d);
    let (old, png, acc) = (d.join("old.exr"), d.join("old.png"), d.join("old.acc"));
    let args = ["render", s(&scene), "--out", s(&old), "--png", s(&png), "--accumulators", s(&acc), "--width", "64", "--height", "64", "--spp", "1"];
    let (code, _, err) = omis(&args);
    assert_eq!(code, 0, "{err}");
    let before = snapshot(&d);
    assert!(before.iter().find(|(n, _)| n == "old.exr").unwrap().1.len() > 16384);
    // sh: SIGXFSZ ignored, so writes past 8 KiB fail with EFBIG (a full
    // disk's ENOSPC takes the same path); then SIGXFSZ's default, which
    // kills omis mid-write.
    for (trap, killed) in [("trap '' XFSZ;", false), ("", true)] {
        let out = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("{trap} ulimit -f 16; exec '{}' merge '{}' --out '{}' --png '{}'", env!("CARGO_BIN_EXE_omis"), s(&acc), s(&old), s(&png)))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        if killed {
            assert_ne!(out.status.code(), Some(0), "{err}");
            // Killed: the old files are whole; a hidden temporary file may remain.
            let after: Vec<_> = snapshot(&d).into_iter().filter(|(n, _)| !n.ends_with(".omis-tmp")).collect();
            assert_eq!(after, before, "an interrupted write changed files");
        } else {
            assert_one_line_error(out.status.code().unwrap_or(-1), &err, "cannot write");
            assert_eq!(out.status.code(), Some(1), "{err}");
            assert_eq!(snapshot(&d), before, "a failed write changed files");
        }
    }
    // A device is refused, not written, not unlinked.
    let (code, _, err) = omis(&["merge", s(&acc), "--out", s(&old), "--png", "/dev/full"]);
    assert_one_line_error(code, &err, "not a regular file");
    assert!(std::fs::metadata("/dev/full").is_ok_and(|m| !m.is_file()));
    std::fs::remove_dir_all(&d).ok();
}

/// Rows 1–5: sizes bounded before allocating, devices and FIFOs refused.
#[test]
fn sizes_bounded_and_devices_refused() {
    let d = dir("bounds");
    refused(&d, &["bench", "--size", "0", "--spp", "1", "--pairs", "1"], "out of range");
    refused(&d, &["bench", "--size", "100000", "--spp", "1", "--pairs", "1"], "out of range");
    // An accumulator file of width 0 with a valid checksum.
    let acc = d.join("z.acc");
    let mut args = vec!["render", "--out"];
    let (exr, png) = (d.join("z.exr"), d.join("z.png"));
    args.extend_from_slice(&[s(&exr), "--png", s(&png), "--accumulators", s(&acc)]);
    args.extend_from_slice(TINY);
    let (code, _, err) = omis(&args);
    assert_eq!(code, 0, "{err}");
    for (field, bad) in [("width", serde_json::json!(0)), ("spp", serde_json::json!(-1))] {
        let bad_acc = d.join("bad.acc");
        std::fs::write(&bad_acc, with_header_field(&std::fs::read(&acc).unwrap(), field, bad)).unwrap();
        refused(&d, &["merge", s(&bad_acc), "--out", s(&d.join("m.exr"))], "not a whole number in 1..=");
    }
    #[cfg(unix)]
    {
        // A buffer that is a device; a scene and a buffer that are FIFOs.
        let gltf = |uri: &str| format!(r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"{uri}","byteLength":64}}]}}"#);
        let scene = d.join("zero.gltf");
        std::fs::write(&scene, gltf("/dev/zero")).unwrap();
        refused(&d, &["render", s(&scene), "--out", s(&d.join("o.exr")), "--png", s(&d.join("o.png"))], "/dev/zero is not a regular file");
        let fifo = d.join("fifo.bin");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        std::fs::write(&scene, gltf("fifo.bin")).unwrap();
        refused(&d, &["render", s(&scene), "--out", s(&d.join("o.exr")), "--png", s(&d.join("o.png"))], "fifo.bin is not a regular file");
        refused(&d, &["render", s(&fifo), "--out", s(&d.join("o.exr")), "--png", s(&d.join("o.png"))], "not a regular file");
        refused(&d, &["merge", s(&fifo), "--out", s(&d.join("m.exr"))], "not a regular file");
        refused(&d, &["render", "--env", s(&fifo), "--out", s(&d.join("o.exr")), "--png", s(&d.join("o.png"))], "not a regular file");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// An accumulator file with one header field set to `v`, its checksum
/// made valid again.
fn with_header_field(bytes: &[u8], field: &str, v: serde_json::Value) -> Vec<u8> {
    let hl = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[16..16 + hl]).unwrap();
    json[field] = v;
    let json = json.to_string();
    let mut out = bytes[..8].to_vec();
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(json.as_bytes());
    out.extend_from_slice(&bytes[16 + hl..bytes.len() - 8]);
    let mut h = omis::util::hash::Fnv1a::new();
    h.eat(&out[8..]);
    out.extend_from_slice(&h.finish().to_le_bytes());
    out
}

/// Every header field of an accumulator file set to hostile values (valid
/// checksums): reading and merging it fails with a message or succeeds,
/// never panics.
#[test]
fn hostile_accumulator_headers_never_panic() {
    let d = dir("headers");
    let acc = d.join("a.acc");
    let mut args = vec!["render", "--method", "optimal", "--max-depth", "3", "--out"];
    let (exr, png) = (d.join("a.exr"), d.join("a.png"));
    args.extend_from_slice(&[s(&exr), "--png", s(&png), "--accumulators", s(&acc)]);
    args.extend_from_slice(TINY);
    let (code, _, err) = omis(&args);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&acc).unwrap();
    let hl = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[16..16 + hl]).unwrap();
    let fields: Vec<String> = header.as_object().unwrap().keys().cloned().collect();
    assert!(fields.len() >= 12, "{fields:?}");
    let values = [
        serde_json::json!(0),
        serde_json::json!(1),
        serde_json::json!(-1),
        serde_json::json!(1u64 << 32),
        serde_json::json!(u64::MAX),
        serde_json::json!(1.5),
        serde_json::json!("x"),
        serde_json::json!("bsdf=1,bsdf=1"),
        serde_json::Value::Null,
        serde_json::json!([]),
        serde_json::json!([4294967296u64, -1]),
        serde_json::json!({}),
    ];
    let (mut ok, mut refused, bad) = (0, 0, d.join("bad.acc"));
    for f in &fields {
        for v in &values {
            std::fs::write(&bad, with_header_field(&bytes, f, v.clone())).unwrap();
            let r = std::panic::catch_unwind(|| {
                omis::accum::Accumulators::read(&bad)?;
                omis::accum::merge_files(std::slice::from_ref(&bad), true, None)
            });
            match r {
                Err(_) => panic!("header field {f} = {v}: panicked"),
                Ok(Ok(_)) => ok += 1,
                Ok(Err(e)) => {
                    assert!(!e.to_string().is_empty());
                    refused += 1
                }
            }
        }
    }
    println!("{} cases: {ok} merged, {refused} refused", fields.len() * values.len());
    assert!(refused > ok, "{ok} merged, {refused} refused");
    std::fs::remove_dir_all(&d).ok();
}

/// Row 3: an image that does not fit in the process's memory is an error
/// naming what it needed, not an abort.
#[cfg(unix)]
#[test]
fn an_image_too_large_for_memory_is_an_error() {
    let d = dir("memory");
    let (exr, png) = (d.join("big.exr"), d.join("big.png"));
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 4000000; exec '{}' render --width 16384 --height 16384 --spp 1 --out '{}' --png '{}'",
            env!("CARGO_BIN_EXE_omis"),
            s(&exr),
            s(&png)
        ))
        .env("XDG_RUNTIME_DIR", xdg_runtime_dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_one_line_error(out.status.code().unwrap_or(-1), &err, "gib of memory");
    assert!(snapshot(&d).is_empty());
    std::fs::remove_dir_all(&d).ok();
}

/// A one-triangle glTF (positions, u16 indices, an emissive material, a
/// camera 2 m in front) as JSON, to be broken one field at a time.
fn triangle_doc() -> serde_json::Value {
    let pos: [[f32; 3]; 3] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    let mut bin: Vec<u8> = pos.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend([0u8; 2]);
    serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.0, 0.0, 2.0]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "materials": [{"emissiveFactor": [1.0, 1.0, 1.0]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", omis::generate::cornell::base64(&bin))}]
    })
}

/// Rows 13 and 14: a broken or useless input is refused (or, where legal,
/// warned about) in one line that names the real problem.
#[test]
fn messages_name_the_real_problem() {
    let d = dir("messages");
    let scene = d.join("t.gltf");
    let (exr, png) = (d.join("o.exr"), d.join("o.png"));
    let render = |extra: &[&str]| {
        let mut v = vec!["render", s(&scene), "--out", s(&exr), "--png", s(&png), "--width", "8", "--height", "8", "--spp", "1"];
        v.extend_from_slice(extra);
        omis(&v)
    };
    let base = triangle_doc();
    std::fs::write(&scene, base.to_string()).unwrap();
    let (code, _, err) = render(&[]);
    assert_eq!(code, 0, "the unbroken triangle renders: {err}");
    std::fs::remove_file(&exr).unwrap();
    std::fs::remove_file(&png).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let cases: Vec<(&str, Edit, &str)> = vec![
        ("byteStride 4", |v| v["bufferViews"][0]["byteStride"] = 4.into(), "bytestride 4 is shorter than its 12-byte element"),
        ("float indices", |v| v["accessors"][1]["componentType"] = 5126.into(), "not an unsigned byte, short or int"),
        ("count 10^9", |v| v["accessors"][0]["count"] = 1_000_000_000u64.into(), "bytes of buffer view 0"),
        ("byteOffset 2^63", |v| v["accessors"][0]["byteOffset"] = (1u64 << 63).into(), "bytes of buffer view 0"),
        ("view past its buffer", |v| v["bufferViews"][1]["byteOffset"] = 400.into(), "past the end of buffer 0"),
        ("5 indices", |v| v["accessors"][1]["count"] = 5.into(), "not a whole number of triangles"),
        ("yfov 0", |v| v["cameras"][0]["perspective"]["yfov"] = 0.0.into(), "yfov 0 is not an angle"),
        ("yfov π", |v| v["cameras"][0]["perspective"]["yfov"] = std::f64::consts::PI.into(), "is not an angle"),
        ("zero quaternion", |v| v["nodes"][1]["rotation"] = serde_json::json!([0.0, 0.0, 0.0, 0.0]), "degenerate"),
        ("zero matrix", |v| v["nodes"][1] = serde_json::json!({"camera": 0, "matrix": vec![0.0; 16]}), "degenerate"),
        ("passwd", |v| v["buffers"][0]["uri"] = "../../../../../../../../etc/passwd".into(), "fewer than its bytelength"),
    ];
    for (what, edit, needle) in cases {
        let mut v = base.clone();
        edit(&mut v);
        if what == "passwd" {
            v["buffers"][0]["byteLength"] = 100_000_000.into();
        }
        std::fs::write(&scene, v.to_string()).unwrap();
        let before = snapshot(&d);
        let (code, _, err) = render(&[]);
        assert!(!err.contains("without POSITION") && !err.contains("unreachable") && !err.contains("assertion"), "{what}: {err}");
        eprintln!("{what}: {}", err.trim());
        assert_one_line_error(code, &err, needle);
        assert_eq!(snapshot(&d), before, "{what}");
    }
    // Legal but useless: a warning, and the render goes on.
    std::fs::write(&scene, base.to_string()).unwrap();
    let (code, _, err) = render(&["--techniques", "bsdf,bsdf"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("warning:") && l.contains("named twice")).count(), 1, "{err}");
    let mut v = base.clone();
    v["materials"][0]["emissiveFactor"] = serde_json::json!([1.0, 1.0, 1.0]);
    v["materials"][0]["extensions"] = serde_json::json!({"KHR_materials_emissive_strength": {"emissiveStrength": 3.4e38}});
    v["extensionsUsed"] = serde_json::json!(["KHR_materials_emissive_strength"]);
    std::fs::write(&scene, v.to_string()).unwrap();
    let (code, _, err) = render(&[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("warning:") && l.contains("overflow")).count(), 1, "{err}");
    // Refused: an env technique without an environment; a directory as the map.
    std::fs::write(&scene, base.to_string()).unwrap();
    let (code, _, err) = render(&["--method", "env"]);
    assert_one_line_error(code, &err, "needs an environment map");
    let (code, _, err) = render(&["--techniques", "bsdf,env"]);
    assert_one_line_error(code, &err, "needs an environment map");
    let (code, _, err) = render(&["--env", s(&d)]);
    assert_one_line_error(code, &err, "is a directory");
    std::fs::remove_dir_all(&d).ok();
}

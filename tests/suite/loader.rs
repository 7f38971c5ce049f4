//! glTF loading: transforms, negative scale, instancing, materials, emission,
//! unsupported extensions, the shipped assets, large meshes.

use crate::common;
use glam::Vec3;
use omis::generate::cornell;
use omis::scene::{bundled, load_gltf_file, load_gltf_slice, Scene};
use std::path::Path;

fn data(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
}

#[test]
fn shipped_cornell_boxes_equal_their_generator() {
    assert_eq!(bundled::CORNELL_GLTF, cornell::cornell_gltf(false), "run `omis gen-assets assets`");
    assert_eq!(bundled::CORNELL_GLOSSY_GLTF, cornell::cornell_gltf(true), "run `omis gen-assets assets`");
    assert_eq!(bundled::MANY_LIGHTS_GLTF, omis::generate::many_lights::many_lights_gltf(), "run `omis gen-assets assets`");
    let s = Scene::many_lights();
    assert_eq!(s.emitters.len(), omis::generate::many_lights::LAMPS);
    let p: Vec<f64> = s.emitters.list.iter().map(|e| e.power).collect();
    let (lo, hi) = (p.iter().cloned().fold(f64::INFINITY, f64::min), p.iter().cloned().fold(0.0, f64::max));
    assert!(hi / lo > 1e3, "powers span orders of magnitude: {lo}..{hi}");
}

#[test]
fn cornell_box_geometry_faces_inwards_and_has_one_light() {
    let s = Scene::cornell();
    assert_eq!(s.triangles.len(), 2 * (5 + 1 + 10));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.emitters.len(), 1, "one emitter: the light primitive");
    assert_eq!(s.emitters.triangle_count(), 2);
    let c = s.bounds().center();
    for t in &s.triangles {
        let m = &s.materials[t.material as usize];
        let n = t.cross().normalize();
        if m.is_emissive() {
            assert!(n.y < -0.99, "light faces down");
        }
        // Walls of the room face its centre.
        let room = t.p.iter().all(|p| p.x.abs() > 0.999) || t.p.iter().all(|p| p.y < 1e-4 || p.y > 1.999) || t.p.iter().all(|p| p.z < -0.999);
        if room && !m.is_emissive() {
            assert!(n.dot(c - t.centroid()) > 0.0, "wall faces inwards");
        }
    }
    // Camera: glTF node at (0, 1, 3.9) looking down −Z.
    assert!((s.camera.position - Vec3::new(0.0, 1.0, 3.9)).length() < 1e-6);
    assert!((s.camera.forward - Vec3::NEG_Z).length() < 1e-6);
    assert_eq!(s.camera.image_size(None, None), (256, 256));
}

#[test]
fn gltf_with_external_buffers_and_glb_agree() {
    let a = load_gltf_file(&data("Box/glTF/Box.gltf")).unwrap();
    let b = load_gltf_file(&data("Box/Box.glb")).unwrap();
    assert_eq!(a.triangles.len(), 12);
    assert_eq!(a.triangles, b.triangles);
    assert!(a.is_unlit() && a.warnings.is_empty(), "{:?}", a.warnings);
}

#[test]
fn negative_scale_flips_winding_so_faces_stay_outward() {
    let s = load_gltf_file(&data("NegativeScaleTest/NegativeScaleTest.glb")).unwrap();
    assert!(s.triangles.len() > 1000);
    // For closed meshes the signed volume Σ p0·(p1×p2)/6 is positive when
    // every face points outwards, mirrored instances included.
    let vol: f64 = s.triangles.iter().map(|t| t.p[0].as_dvec3().dot(t.p[1].as_dvec3().cross(t.p[2].as_dvec3())) / 6.0).sum();
    assert!(vol > 0.0, "signed volume {vol}");
}

#[test]
fn gpu_instancing_expands_instances() {
    let s = load_gltf_file(&data("SimpleInstancing/SimpleInstancing.glb")).unwrap();
    // One 12-triangle box instanced 125 times.
    assert_eq!(s.triangles.len(), 12 * 125);
    let b = s.bounds();
    assert!(b.extent().min_element() > 5.0, "instances are spread out: {:?}", b);
}

#[test]
fn emissive_strength_scales_emission() {
    let s = load_gltf_file(&data("EmissiveStrengthTest/EmissiveStrengthTest.glb")).unwrap();
    let mut e: Vec<f32> = s.materials.iter().map(|m| m.emissive.max_element()).filter(|&x| x > 0.0).collect();
    e.sort_by(f32::total_cmp);
    e.dedup();
    // emissiveFactor (0.1, 0.5, 0.9) × strength 1, 2, 4, 8, 16.
    assert_eq!(e.len(), 5, "{e:?}");
    for (k, want) in [1.0f32, 2.0, 4.0, 8.0, 16.0].iter().enumerate() {
        assert!((e[k] - 0.9 * want).abs() < 1e-4, "strength {want} in {e:?}");
    }
    assert!(!s.emitters.is_empty());
}

#[test]
fn emission_outside_the_specs_bounds_is_refused() {
    for (key, value, want) in [
        ("emissiveFactor", serde_json::json!([-1.0, 0.0, 0.0]), "emissiveFactor"),
        ("emissiveFactor", serde_json::json!([2.0, 0.5, 0.5]), "outside [0, 1]"),
        ("extensions", serde_json::json!({"KHR_materials_emissive_strength": {"emissiveStrength": -3.0}}), "emissiveStrength -3"),
    ] {
        let mut doc: serde_json::Value = serde_json::from_str(bundled::CORNELL_GLTF).unwrap();
        doc["materials"][0][key] = value;
        if key == "extensions" {
            doc["materials"][0]["emissiveFactor"] = serde_json::json!([1.0, 1.0, 1.0]);
        }
        let e = load_gltf_slice(doc.to_string().as_bytes(), "x").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("material 0") && !e.contains('\n'), "{e}");
    }
}

#[test]
fn materials_textures_and_double_sided_are_read() {
    let s = load_gltf_file(&data("TwoSidedPlane/TwoSidedPlane.gltf")).unwrap();
    assert!(s.materials[0].double_sided);
    assert!(s.materials[0].base_color_tex.is_some() && s.materials[0].metallic_roughness_tex.is_some());
    let t = &s.textures[s.materials[0].base_color_tex.unwrap() as usize];
    assert!(t.srgb && t.width > 0);
    let spec = load_gltf_file(&data("SpecularTest/SpecularTest.glb")).unwrap();
    let mut f: Vec<f32> = spec.materials.iter().map(|m| m.specular).collect();
    f.sort_by(f32::total_cmp);
    assert!(f[0] < 0.01 && *f.last().unwrap() > 0.99, "specularFactor range {f:?}");
}

#[test]
fn unsupported_extensions_warn_once_without_failing() {
    let mut doc: serde_json::Value = serde_json::from_str(bundled::CORNELL_GLTF).unwrap();
    doc["extensionsUsed"].as_array_mut().unwrap().extend([serde_json::json!("KHR_lights_punctual"), serde_json::json!("KHR_draco_mesh_compression")]);
    doc["extensions"] = serde_json::json!({"KHR_lights_punctual": {"lights": [{"type": "point"}]}});
    doc["nodes"][0]["extensions"] = serde_json::json!({"KHR_lights_punctual": {"light": 0}});
    let s = load_gltf_slice(doc.to_string().as_bytes(), "x").unwrap();
    let w: Vec<_> = s.warnings.iter().filter(|w| w.contains("unsupported")).collect();
    assert_eq!(w.len(), 1, "{:?}", s.warnings);
    // Punctual lights are supported now (tests/punctual.rs).
    assert!(!w[0].contains("KHR_lights_punctual") && w[0].contains("KHR_draco_mesh_compression"), "{}", w[0]);
    assert_eq!(s.punctual.len(), 1);
}

#[test]
fn a_million_triangles_build_within_node_limits() {
    let s = load_gltf_file(&data("MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb")).unwrap();
    assert!(s.triangles.len() > 1_000_000);
    assert!(s.bvh.depth <= omis::bvh::MAX_DEPTH);
    // 32-byte nodes; fewer nodes than 2 per triangle.
    assert!(s.bvh.nodes.len() < 2 * s.triangles.len());
}

#[test]
fn environment_maps_load_from_exr_and_hdr() {
    use omis::scene::Environment;
    let (w, h) = (8u32, 4u32);
    let pixels: Vec<[f32; 3]> = (0..w * h).map(|k| [0.25 + k as f32, 0.5, 2.0]).collect();
    let img = omis::util::image::Image { width: w, height: h, pixels: pixels.clone() };
    let exr = common::tmp("env.exr");
    omis::output::write_exr(&img, &exr).unwrap();
    let (e, warning) = Environment::load(&exr, 2.0, 0.0).unwrap();
    assert!(warning.is_none() && (e.width, e.height) == (w, h));
    assert!(e.texels.iter().zip(&pixels).all(|(t, p)| (*t - glam::Vec3::from(*p) * 2.0).abs().max_element() < 1e-6));
    // RGBE keeps 8 bits of mantissa per channel.
    let hdr = common::tmp("env.hdr");
    let rgb: Vec<image::Rgb<f32>> = pixels.iter().map(|p| image::Rgb(*p)).collect();
    image::codecs::hdr::HdrEncoder::new(std::fs::File::create(&hdr).unwrap()).encode(&rgb, w as usize, h as usize).unwrap();
    let (e, _) = Environment::load(&hdr, 1.0, 0.0).unwrap();
    assert!(e.texels.iter().zip(&pixels).all(|(t, p)| ((*t - glam::Vec3::from(*p)) / glam::Vec3::from(*p)).abs().max_element() < 0.02));
}

#[test]
fn shipped_spheres_and_sky_equal_their_generator() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("assets/spheres.gltf")).unwrap();
    assert_eq!(text, omis::generate::spheres::spheres_gltf(), "regenerate with: omis gen-assets assets");
    let s = load_gltf_slice(text.as_bytes(), "spheres").unwrap();
    assert!(s.emitters.is_empty() && s.warnings.iter().all(|w| !w.contains("degenerate")), "{:?}", s.warnings);
    let (w, h) = omis::generate::spheres::SKY_SIZE;
    let sky = omis::output::read_exr(&root.join("assets/sky.exr")).unwrap();
    let want = omis::generate::spheres::sky_with_sun(w, h);
    assert_eq!((sky.width, sky.height), (w, h));
    assert!(sky.pixels == want.pixels, "regenerate with: omis gen-assets assets");
    // The sun is a few texels far brighter than the sky, above the horizon.
    let (env, _) = omis::scene::Environment::load(&root.join("assets/sky.exr"), 1.0, 0.0).unwrap();
    let sun = env.texels.iter().position(|t| t.x > 100.0).unwrap() as u32;
    assert!(sun / w < h / 2, "the sun is in the upper half");
}

/// 200 deterministic mutations of a GLB (bytes of its JSON and binary
/// chunks replaced, numbers in its JSON changed to other numbers, negative
/// or huge ones, truncations) load or fail with an error, never panic, and
/// what loads has finite triangles.
#[test]
fn mutated_files_never_panic() {
    let original = std::fs::read(data("Box/Box.glb")).unwrap();
    let json_end = 20 + u32::from_le_bytes(original[12..16].try_into().unwrap()) as usize;
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let digits: Vec<usize> = (20..json_end).filter(|&i| original[i].is_ascii_digit()).collect();
    let (mut loaded, mut refused) = (0, 0);
    for case in 0..200u32 {
        let mut b = original.clone();
        match case % 4 {
            0 => {
                for _ in 0..1 + next() % 4 {
                    let i = (next() as usize) % b.len();
                    b[i] = next() as u8;
                }
            }
            1 => {
                let i = digits[(next() as usize) % digits.len()];
                b[i] = b"0123456789-"[(next() % 11) as usize];
            }
            2 => {
                // A number made huge or tiny without changing the chunk length.
                let i = digits[(next() as usize) % digits.len()];
                if i + 3 < json_end {
                    b[i..i + 3].copy_from_slice(if next() % 2 == 0 { b"9e9" } else { b"1e-" });
                }
            }
            _ => b.truncate((next() as usize) % b.len()),
        }
        match outcome(&b, case) {
            true => loaded += 1,
            false => refused += 1,
        }
    }
    println!("{loaded} loaded, {refused} refused");
    assert!(loaded > 0 && refused > 0, "{loaded} loaded, {refused} refused");
}

/// Load `bytes`: true when it loaded (with finite triangles), false when
/// refused with a message; a panic, also one the loader's guard caught
/// inside a dependency ("malformed glTF: …"), fails the test.
fn outcome(bytes: &[u8], case: impl std::fmt::Debug) -> bool {
    match std::panic::catch_unwind(|| load_gltf_slice(bytes, "fuzz")) {
        Err(_) => panic!("case {case:?}: the loader panicked"),
        Ok(Ok(s)) => {
            assert!(s.triangles.iter().all(|t| t.p.iter().all(|p| p.is_finite())), "case {case:?}: non-finite triangle");
            true
        }
        Ok(Err(e)) => {
            let e = e.to_string();
            assert!(!e.is_empty());
            assert!(!e.contains("malformed glTF"), "case {case:?}: a dependency panicked (caught): {e}");
            false
        }
    }
}

/// The hostile classes of issue 44 on every accessor and buffer view of a
/// glTF: strides, counts, offsets, lengths and component types set to 0,
/// 1, 4, 255, 2^31, 2^63 and beyond, −1, and float where integers belong.
#[test]
fn hostile_accessors_and_views_never_panic() {
    let mut original: serde_json::Value = serde_json::from_slice(&std::fs::read(data("Cube/Cube.gltf")).unwrap()).unwrap();
    let bin = std::fs::read(data("Cube/Cube.bin")).unwrap();
    // Self-contained: the buffer inline, the textures dropped.
    original["buffers"][0]["uri"] = format!("data:application/octet-stream;base64,{}", cornell::base64(&bin)).into();
    original["materials"] = serde_json::json!([{"emissiveFactor": [1.0, 1.0, 1.0]}]);
    for k in ["images", "textures", "samplers"] {
        original.as_object_mut().unwrap().remove(k);
    }
    assert!(outcome(original.to_string().as_bytes(), "unchanged"), "the unchanged cube loads");
    let values: Vec<serde_json::Value> = [
        serde_json::json!(0),
        serde_json::json!(1),
        serde_json::json!(4),
        serde_json::json!(255),
        serde_json::json!(1u64 << 31),
        serde_json::json!(1u64 << 63),
        serde_json::json!(u64::MAX),
        serde_json::json!(-1),
        serde_json::json!(1.5),
    ]
    .to_vec();
    let fields: [(&str, &[&str]); 2] =
        [("accessors", &["byteOffset", "count", "componentType"]), ("bufferViews", &["byteOffset", "byteLength", "byteStride", "buffer"])];
    let (mut loaded, mut refused, mut cases) = (0, 0, 0);
    for (array, keys) in fields {
        let n = original[array].as_array().map(|a| a.len()).unwrap_or(0);
        for i in 0..n {
            for key in keys {
                for v in &values {
                    let mut doc = original.clone();
                    doc[array][i][*key] = v.clone();
                    cases += 1;
                    match outcome(doc.to_string().as_bytes(), (array, i, key, v)) {
                        true => loaded += 1,
                        false => refused += 1,
                    }
                }
            }
        }
    }
    println!("{cases} cases: {loaded} loaded, {refused} refused");
    assert!(cases > 100 && refused > loaded, "{cases} cases: {loaded} loaded, {refused} refused");
}

//! KHR_materials_specular's colour and textures and KHR_materials_ior on
//! opaque materials (issue 48, Deliver 3): the dielectric's f0 =
//! min(((ior − 1)/(ior + 1))² × colour, 1), F = f0 + (1 − f0)(1 − v·h)⁵,
//! (1 − s max F) ρ/π + s F V D (`mis::specular_color`).

use omis::scene::{load_gltf_slice, Environment, Material};
use omis::settings::PathDepth;

/// A black mirror (roughness 0: GGX at the smallest α, albedo 1 but for
/// 1e-4 scale losses) reflects the white sky at normal incidence by F =
/// f0: on a pane whose specular colour texture is R = 1 on its left half
/// and 0 on its right, f0 on the left and 0 on the right, exactly. With
/// the default ior a colour factor of 10 gives f0 = 0.4; ior 3 (opaque:
/// KHR_materials_ior's f0 (2/4)² = 0.25) with a specular factor of 0.5
/// gives 0.125; a colour of 100 clamps f0 to 1 (a mirror). CPU (balance,
/// optimal) and GPU.
#[test]
fn a_black_mirror_reflects_the_sky_by_its_specular_colour() {
    let mirror = |color: f32, ior: f32, specular: f32| Material {
        base_color: glam::Vec4::new(0.0, 0.0, 0.0, 1.0),
        metallic: 0.0,
        roughness: 0.0,
        specular,
        specular_color: glam::Vec3::splat(color),
        specular_color_tex: Some(0),
        ior,
        ..Material::default()
    };
    super::glass::pane_halves_match(mirror(10.0, 1.5, 1.0), (0.4, 0.0));
    super::glass::pane_halves_match(mirror(1.0, 3.0, 0.5), (0.125, 0.0));
    super::glass::pane_halves_match(mirror(100.0, 1.5, 1.0), (1.0, 0.0));
}

/// GPU = CPU (same seeds, per 4×4 block) on Khronos' SpecularTest (its
/// specular factors, colours above 1 and textures) under a white sky:
/// direct light and D = 4.
#[test]
fn gpu_matches_the_cpu_on_the_specular_test_model() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/SpecularTest/SpecularTest.glb");
    let scene = omis::scene::load_gltf_file(&path).unwrap().with_environment(Environment::uniform_white(1.0, 0.0).unwrap());
    assert!(scene.materials.iter().filter(|m| m.has_specular_color()).count() >= 15);
    assert!(scene.materials.iter().any(|m| m.specular_tex.is_some()) && scene.materials.iter().any(|m| m.specular_color_tex.is_some()));
    let d4 = PathDepth { max_depth: 4, ..PathDepth::default() };
    super::path::gpu_matches_cpu_per_block(&scene, [("optimal", PathDepth::default()), ("balance", d4)]);
}

/// The loader reads the extension (factor, colour, both textures; the
/// colour texture as sRGB) and the ior of opaque materials, `omis info`
/// lists their f0, no warning names them; bad values are one-line errors.
#[test]
fn the_loader_reads_specular_colour_and_ior() {
    let json = |ext: serde_json::Value, ior: Option<f64>| {
        let mut g: serde_json::Value = serde_json::from_str(omis::scene::bundled::CORNELL_GLTF).unwrap();
        g["materials"][0]["extensions"] = serde_json::json!({ "KHR_materials_specular": ext });
        if let Some(ior) = ior {
            g["materials"][0]["extensions"]["KHR_materials_ior"] = serde_json::json!({ "ior": ior });
        }
        g["extensionsUsed"] = serde_json::json!(["KHR_materials_specular", "KHR_materials_ior"]);
        g.to_string()
    };
    let doc = json(serde_json::json!({ "specularFactor": 0.5, "specularColorFactor": [2.0, 1.0, 0.5] }), Some(2.0));
    let scene = load_gltf_slice(doc.as_bytes(), "coloured").unwrap();
    let m = &scene.materials[0];
    assert!(m.specular == 0.5 && m.specular_color == glam::Vec3::new(2.0, 1.0, 0.5) && m.ior == 2.0 && m.has_specular_color());
    assert!((m.specular_f0() - glam::Vec3::new(2.0, 1.0, 0.5) / 9.0).abs().max_element() < 1e-6);
    assert!(scene.materials.iter().skip(1).all(|m| !m.has_specular_color()));
    let out = super::common::tmp("coloured.gltf");
    std::fs::write(&out, &doc).unwrap();
    let (code, info, err) = super::common::omis(&["info", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(info.contains("material 0: specular f0 (0.222, 0.111, 0.056), ior 2"), "{info}");
    assert!(!err.contains("KHR_materials_specular") && !err.contains("KHR_materials_ior"), "no warning for what is rendered: {err}");
    let spec = omis::scene::load_gltf_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/SpecularTest/SpecularTest.glb")).unwrap();
    let colour = spec.materials.iter().find_map(|m| m.specular_color_tex).unwrap();
    assert!(spec.textures[colour as usize].srgb, "specularColorTexture is sRGB");
    let factor = spec.materials.iter().find_map(|m| m.specular_tex).unwrap();
    assert!(!spec.textures[factor as usize].srgb, "specularTexture (A) is linear");
    for (bad, what) in [
        (json(serde_json::json!({ "specularFactor": 1.5 }), None), "specularFactor"),
        (json(serde_json::json!({ "specularColorFactor": [1.0, -1.0, 1.0] }), None), "specularColorFactor"),
        (json(serde_json::json!({}), Some(0.5)), "ior"),
    ] {
        let e = load_gltf_slice(bad.as_bytes(), "bad").err().unwrap_or_else(|| panic!("{what} loaded"));
        let e = format!("{e:#}");
        assert!(e.contains(what) && !e.contains('\n'), "{what}: {e}");
    }
}

//! KHR_materials_clearcoat (issue 48): a coated plane under a white sky
//! at an answer known exactly, CPU and GPU; GPU = CPU on a coated Cornell
//! box, direct light and paths; the loader reads the extension, lists it
//! and refuses bad values.

use omis::generate::cornell::cornell_gltf;
use omis::scene::load_gltf_slice;
use omis::settings::PathDepth;

/// The glossy Cornell box as JSON with a clear coat on its material `k`.
fn coated_json(k: usize, coat: serde_json::Value) -> String {
    let mut g: serde_json::Value = serde_json::from_str(&cornell_gltf(true)).unwrap();
    g["materials"][k]["extensions"]["KHR_materials_clearcoat"] = coat;
    g["extensionsUsed"] = serde_json::json!(["KHR_materials_clearcoat"]);
    g.to_string()
}

/// A pane seen head-on under a white sky: white-sky Lambert of albedo 0.5
/// (no specular layer) under a smooth coat whose factor texture is 1 on the
/// left half and 0 on the right. At normal incidence the coat's share is
/// w = c · 0.04 and its lobe a mirror of the sky (albedo 1): left
/// (1 − 0.04) · 0.5 + 0.04 = 0.52, right 0.5, exactly. CPU (balance,
/// optimal) and GPU.
#[test]
fn a_smooth_coat_over_lambert_under_a_white_sky_is_exact() {
    let pane = omis::scene::Material {
        base_color: glam::Vec4::new(0.5, 0.5, 0.5, 1.0),
        metallic: 0.0,
        specular: 0.0,
        clearcoat: 1.0,
        clearcoat_tex: Some(0),
        clearcoat_roughness: 0.0,
        ..omis::scene::Material::default()
    };
    super::glass::pane_halves_match(pane, (0.96 * 0.5 + 0.04, 0.5));
}

/// GPU = CPU (same seeds, per 4×4 block) on the glossy Cornell box with a
/// rough coat on its white walls and a smooth one on its metal: direct
/// light and D = 5, heuristic and optimal estimators.
#[test]
fn gpu_matches_the_cpu_on_a_coated_box() {
    let mut scene = load_gltf_slice(cornell_gltf(true).as_bytes(), "glossy box").unwrap();
    for (k, m) in scene.materials.iter_mut().enumerate() {
        m.clearcoat = if k % 2 == 0 { 1.0 } else { 0.6 };
        m.clearcoat_roughness = if m.metallic > 0.0 { 0.0 } else { 0.4 };
    }
    let d5 = PathDepth { max_depth: 5, ..PathDepth::default() };
    super::path::gpu_matches_cpu_per_block(&scene, [("optimal", PathDepth::default()), ("power", PathDepth::default()), ("balance", d5), ("optimal", d5)]);
}

/// The loader reads the extension (factors; a texture by its index), `omis
/// info` lists the coat, no warning names it; a factor outside [0, 1] is a
/// one-line error.
#[test]
fn the_loader_reads_clearcoat_and_refuses_bad_values() {
    let json = coated_json(1, serde_json::json!({ "clearcoatFactor": 0.7, "clearcoatRoughnessFactor": 0.25 }));
    let scene = load_gltf_slice(json.as_bytes(), "coated").unwrap();
    let m = &scene.materials[1];
    assert!(m.clearcoat == 0.7 && m.clearcoat_roughness == 0.25 && m.clearcoat_tex.is_none());
    assert!(scene.materials.iter().enumerate().all(|(k, m)| k == 1 || !m.has_clearcoat()));
    let out = super::common::tmp("coated.gltf");
    std::fs::write(&out, &json).unwrap();
    let (code, info, err) = super::common::omis(&["info", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(info.contains("material 1: clearcoat 0.7, roughness 0.25"), "{info}");
    assert!(!err.to_lowercase().contains("clearcoat"), "no warning for what is rendered: {err}");
    for bad in
        [serde_json::json!({ "clearcoatFactor": 1.5 }), serde_json::json!({ "clearcoatRoughnessFactor": -0.1 }), serde_json::json!({ "clearcoatFactor": "x" })]
    {
        let e = load_gltf_slice(coated_json(1, bad.clone()).as_bytes(), "bad coat").err().unwrap_or_else(|| panic!("{bad} loaded"));
        let e = format!("{e:#}");
        assert!(e.contains("KHR_materials_clearcoat") && !e.contains('\n'), "{bad}: {e}");
    }
    let e = load_gltf_slice(coated_json(1, serde_json::json!({ "clearcoatFactor": 1.0, "clearcoatTexture": { "index": 99 } })).as_bytes(), "bad texture")
        .err()
        .unwrap();
    assert!(format!("{e:#}").contains("names no texture"), "{e:#}");
}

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
    // clearcoatNormalTexture and its scale (a data-URI image: read from a file).
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([128, 128, 255, 255])).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let with_normal = |scale: serde_json::Value| {
        let coat = serde_json::json!({ "clearcoatFactor": 1.0, "clearcoatNormalTexture": { "index": 0, "scale": scale } });
        let mut g: serde_json::Value = serde_json::from_str(&coated_json(1, coat)).unwrap();
        g["textures"] = serde_json::json!([{ "source": 0 }]);
        g["images"] = serde_json::json!([{ "uri": format!("data:image/png;base64,{}", omis::generate::cornell::base64(&png)) }]);
        let path = super::common::tmp("coat-normal.gltf");
        std::fs::write(&path, g.to_string()).unwrap();
        path
    };
    let path = with_normal(serde_json::json!(0.5));
    let m = omis::scene::load_gltf_file(&path).unwrap().materials[1];
    assert!(m.clearcoat_normal_tex.is_some() && m.clearcoat_normal_scale == 0.5 && m.has_coat_normal());
    let (code, info, err) = super::common::omis(&["info", path.to_str().unwrap()]);
    assert!(code == 0 && info.contains("its own normal map") && !err.to_lowercase().contains("clearcoat"), "{info}\n{err}");
    let e = omis::scene::load_gltf_file(&with_normal(serde_json::json!("x"))).err().unwrap();
    assert!(format!("{e:#}").contains("scale"), "{e:#}");
}

/// The coat's own normal, known exactly: a black pane (no base lobe) under
/// a smooth coat and a white sky, seen 60° off its normal, reflects the sky
/// by the coat's Fresnel F_c(n_c·v) = 0.04 + 0.96 (1 − n_c·v)⁵. Its base
/// is normal-mapped 20° toward the viewer: without a clearcoatNormalTexture
/// the coat keeps the vertex normal (n_c·v = 0.5: 0.07), with that map as
/// its clearcoatNormalTexture it takes the mapped normal (n_c·v ≈ 0.77:
/// 0.0407), the shading normal computed by `util::normals::shading_normal`
/// from the texel. CPU (balance, optimal) and GPU.
#[test]
fn the_coat_keeps_its_own_normal() {
    use glam::{DVec3, Vec2, Vec3, Vec4};
    use omis::scene::{Camera, Environment, Scene, Texture};
    use omis::settings::{Method, Settings};
    use omis::util::geometry::Triangle;
    let t = 20f32.to_radians();
    let texel = [((t.sin() + 1.0) * 127.5).round() as u8, 128, ((t.cos() + 1.0) * 127.5).round() as u8, 255];
    let tex = Texture { width: 2, height: 2, texels: vec![texel; 4], srgb: false };
    let c = [Vec3::new(-3.0, -3.0, 0.0), Vec3::new(3.0, -3.0, 0.0), Vec3::new(3.0, 3.0, 0.0), Vec3::new(-3.0, 3.0, 0.0)];
    let uv = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
    let tri = |k: [usize; 3]| Triangle {
        p: k.map(|i| c[i]),
        uv: k.map(|i| uv[i]),
        material: 0,
        prim: 0,
        normals: Some([Vec3::Z; 3]),
        tangents: Some([Vec4::new(1.0, 0.0, 0.0, 1.0); 3]),
    };
    let v = DVec3::new(60f64.to_radians().sin(), 0.0, 60f64.to_radians().cos());
    let camera = Camera { position: (v * 100.0).as_vec3(), forward: -v.as_vec3(), up: Vec3::Y, yfov: 0.01, aspect: None };
    let mapped = omis::util::normals::shading_normal(&tri([0, 1, 2]), Vec2::new(0.3, 0.3), DVec3::Z, v, Some((tex.sample(Vec2::splat(0.5)).truncate(), 1.0)));
    assert!((mapped.dot(v) - 40f64.to_radians().cos()).abs() < 0.01, "{mapped}");
    let fresnel = |c: f64| 0.04 + 0.96 * (1.0 - c).powi(5);
    let g = super::common::gpu();
    for (own, want) in [(false, fresnel(0.5)), (true, fresnel(mapped.dot(v)))] {
        let pane = omis::scene::Material {
            base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            metallic: 0.0,
            specular: 0.0,
            normal_tex: Some(0),
            clearcoat: 1.0,
            clearcoat_roughness: 0.0,
            clearcoat_normal_tex: own.then_some(0),
            ..omis::scene::Material::default()
        };
        let scene = Scene::new("coated pane".into(), vec![tri([0, 1, 2]), tri([0, 2, 3])], vec![pane], vec![tex.clone()], Some(camera), vec![])
            .unwrap()
            .with_environment(Environment::uniform_white(1.0, 0.0).unwrap());
        let rend = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        for m in ["balance", "optimal"] {
            let s = Settings { seed: 5, ..Settings::new(8, 8, 256, Method::parse(m).unwrap()) };
            let cpu = omis::reference::render(&scene, &s).unwrap();
            let n = cpu.mean.len() as f64;
            let mean = cpu.mean.iter().map(|p| p.x).sum::<f64>() / n;
            let sigma = (cpu.var_of_mean.iter().map(|p| p.x).sum::<f64>() / n / n).sqrt();
            assert!((mean - want).abs() <= 5.0 * sigma + 1e-3, "own normal map {own}, {m}: CPU {mean:.4} against {want:.4}");
            let (img, _) = rend.render(&s, &mut |_, _| {}).unwrap();
            let gpu = img.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / n;
            assert!((gpu - want).abs() <= 5.0 * sigma + 1e-3, "own normal map {own}, {m}: GPU {gpu:.4} against {want:.4}");
        }
    }
}

//! Alpha cutouts (glTF alphaMode MASK; BLEND as MASK at 0.5): rays pass
//! where base colour alpha × the texture's alpha is below the cutoff, in the
//! CPU reference and in every GPU tracing path.

use glam::{DVec3, Vec2, Vec3, Vec4};
use omis::mis::Technique;
use omis::scene::{load_gltf_slice, Camera, Material, PunctualKind, PunctualLight, Scene, Texture};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;
use serde_json::json;

use crate::common;

/// A ground quad under a checkerboard-cut panel (4 × 4 cells over
/// x, z ∈ [−1, 1] at y = 1, alpha 1 and 0.2 alternating, cutoff 0.5), lit by
/// a point light and an area emitter above, seen from an angle.
pub fn scene() -> Scene {
    let quad = |c: [Vec3; 4], uv: [Vec2; 4], material: u32| {
        [[0, 1, 2], [0, 2, 3]].map(|k| Triangle { p: k.map(|i| c[i]), uv: k.map(|i| uv[i]), material, prim: material, normals: None, tangents: None })
    };
    let mut tris = Vec::new();
    let g = [Vec3::new(-3.0, 0.0, -3.0), Vec3::new(-3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, -3.0)];
    tris.extend(quad(g, [Vec2::ZERO; 4], 0));
    let p = [Vec3::new(-1.0, 1.0, -1.0), Vec3::new(-1.0, 1.0, 1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(1.0, 1.0, -1.0)];
    tris.extend(quad(p, [Vec2::new(0.0, 0.0), Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0)], 1));
    let texels = (0..16).map(|k| [200, 180, 60, if (k % 4 + k / 4) % 2 == 0 { 255 } else { 51 }]).collect();
    let tex = Texture { width: 4, height: 4, texels, srgb: true };
    let ground = Material { base_color: Vec4::new(0.6, 0.6, 0.6, 1.0), metallic: 0.0, ..Material::default() };
    let panel = Material {
        base_color: Vec4::ONE,
        metallic: 0.0,
        roughness: 0.6,
        double_sided: true,
        base_color_tex: Some(0),
        alpha_cutoff: Some(0.5),
        ..Material::default()
    };
    let pos = Vec3::new(0.5, 3.5, 3.0);
    let forward = (Vec3::new(0.0, 0.3, 0.0) - pos).normalize();
    let up = forward.cross(Vec3::Y).cross(forward).normalize();
    let camera = Camera { position: pos, forward, up: if up.y < 0.0 { -up } else { up }, yfov: 0.8, aspect: None };
    let light =
        PunctualLight { kind: PunctualKind::Point, position: Vec3::new(0.2, 2.5, -0.3), direction: Vec3::NEG_Z, intensity: Vec3::splat(4.0), range: None };
    let s = Scene::new("cutout".into(), tris, vec![ground, panel], vec![tex], Some(camera), vec![]).unwrap();
    common::with_light(s, 1.0).with_punctual(vec![light])
}

/// A ray through a cut-out cell reaches the ground; one through a solid
/// cell stops on the panel; shadow rays likewise.
#[test]
fn rays_pass_through_the_cutouts_on_the_cpu() {
    let s = scene();
    let down = DVec3::NEG_Y;
    // Cell (0, 0) (u, v ∈ [0, 0.25)) is solid, cell (1, 0) is cut out.
    let solid = DVec3::new(-0.75, 2.0, -0.75);
    let hole = DVec3::new(-0.25, 2.0, -0.75);
    let t = |o: DVec3| s.intersect(o, down, f64::INFINITY).map(|h| h.t);
    assert!((t(solid).unwrap() - 1.0).abs() < 1e-6, "{:?}", t(solid));
    assert!((t(hole).unwrap() - 2.0).abs() < 1e-6, "{:?}", t(hole));
    assert!(s.occluded(solid, down, 1.5) && !s.occluded(hole, down, 1.5));
    // The BVH alone sees the whole panel.
    assert!(s.bvh.occluded(&s.triangles, hole, down, 1.5));
}

#[test]
fn alpha_modes_load_as_cutoffs() {
    let mut doc: serde_json::Value = serde_json::from_str(omis::scene::bundled::CORNELL_GLTF).unwrap();
    let mats = doc["materials"].as_array_mut().unwrap();
    mats[0]["alphaMode"] = json!("MASK");
    mats[0]["alphaCutoff"] = json!(0.3);
    mats[1]["alphaMode"] = json!("BLEND");
    let emissive = mats.iter().position(|m| m.get("emissiveFactor").is_some()).unwrap();
    mats[emissive]["alphaMode"] = json!("MASK");
    let s = load_gltf_slice(doc.to_string().as_bytes(), "alpha").unwrap();
    assert_eq!((s.materials[0].alpha_cutoff, s.materials[1].alpha_cutoff, s.materials[emissive].alpha_cutoff), (Some(0.3), Some(0.5), None));
    let w = s.warnings.join("\n");
    assert!(w.contains("BLEND (rendered as MASK at 0.5)") && w.contains("emissive materials (rendered opaque)"), "{w}");
}

/// With the same seed the GPU and the CPU reference agree per 4×4 block in
/// every tracing path (the adapter's default, the BVH, ray queries where
/// the adapter has them), and the holes let light and sight through.
#[test]
fn gpu_matches_the_cpu_reference_through_cutouts() {
    let g = common::gpu();
    let s0 = scene();
    let mut tracings = vec![None, Some(omis::gpu::plan::Tracing::Bvh)];
    if g.ctx.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
        tracings.push(Some(omis::gpu::plan::Tracing::RayQuery));
    }
    let samples = vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1)];
    for (k, tracing) in tracings.into_iter().enumerate() {
        let r = omis::render::Renderer::with_tuning(&g.ctx, &g.pass, &s0, &omis::gpu::plan::Tuning { tracing, ..Default::default() }).unwrap();
        assert!(r.variant(&Settings::new(8, 8, 1, Method::Optimal)).baked.is_none(), "no baked geometry with cutouts");
        let m = [Method::Optimal, Method::Power, Method::OptimalProgressive][k.min(2)];
        let s = Settings { seed: 4, samples: samples.clone(), ..Settings::new(32, 32, 8, m) };
        let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
        let cpu = omis::reference::render(&s0, &s).unwrap();
        let (worst, _) = common::block_gap(&img, &cpu, 0.02, 0.5);
        assert!(worst <= 1.0, "{} ({tracing:?}): GPU and CPU differ by {worst:.2}× the tolerance", m.name());
        assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
    }
    // Without the cutout the image differs (the holes matter).
    let mut solid = s0.clone();
    solid.materials[1].alpha_cutoff = None;
    let s = Settings { seed: 4, samples, ..Settings::new(16, 16, 4, Method::Optimal) };
    let (a, b) = (omis::reference::render(&s0, &s).unwrap(), omis::reference::render(&solid, &s).unwrap());
    let diff: f64 = a.mean.iter().zip(&b.mean).map(|(x, y)| (*x - *y).abs().element_sum()).sum();
    assert!(diff > 0.05 * b.mean.iter().map(|x| x.element_sum()).sum::<f64>(), "{diff}");
}

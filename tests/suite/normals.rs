//! Shading normals: glTF `NORMAL`s transformed by the inverse transpose,
//! the one rule for the shading frame (`util::geometry::shading_normal`),
//! no light through surfaces, and the GPU against the CPU reference.

use glam::{DVec3, Vec2, Vec3, Vec4};
use omis::mis::bsdf::Bsdf;
use omis::mis::Technique;
use omis::reference::{Integrator, Shading};
use omis::scene::{load_gltf_slice, Camera, Material, PunctualKind, PunctualLight, Scene};
use omis::settings::{Method, Settings};
use omis::util::geometry::Triangle;
use omis::util::normals::shading_normal;
use serde_json::json;

use crate::common;

/// A coarse UV sphere (`seg` × `rings`) with its exact normals as vertex normals.
pub(crate) fn sphere(c: Vec3, r: f32, seg: usize, rings: usize, material: u32) -> Vec<Triangle> {
    let at = |i: usize, j: usize| {
        let (th, ph) = (std::f32::consts::PI * j as f32 / rings as f32, std::f32::consts::TAU * i as f32 / seg as f32);
        Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin())
    };
    let mut tris = Vec::new();
    for j in 0..rings {
        for i in 0..seg {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            for n in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                tris.push(Triangle { p: n.map(|n| c + n * r), uv: [Vec2::ZERO; 3], material, prim: material, normals: Some(n), tangents: None });
            }
        }
    }
    // Outward winding (counter-clockwise seen from outside).
    for t in &mut tris {
        if t.cross().dot(t.centroid() - c) < 0.0 {
            t.p.swap(1, 2);
            t.normals = t.normals.map(|mut n| {
                n.swap(1, 2);
                n
            });
        }
    }
    tris
}

/// Two coarse spheres (diffuse and glossy) on a flat floor, lit by a point
/// light, a directional light and a dim sky.
fn scene() -> Scene {
    let mut tris = Vec::new();
    tris.extend(sphere(Vec3::new(-0.6, 0.5, 0.0), 0.5, 8, 5, 1));
    tris.extend(sphere(Vec3::new(0.6, 0.5, 0.0), 0.5, 10, 6, 2));
    let floor = [Vec3::new(-3.0, 0.0, -3.0), Vec3::new(-3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, -3.0)];
    for p in [[floor[0], floor[1], floor[2]], [floor[0], floor[2], floor[3]]] {
        tris.push(Triangle { p, uv: [Vec2::ZERO; 3], material: 0, prim: 9, normals: None, tangents: None });
    }
    let m = |rgb: [f32; 3], metallic: f32, roughness: f32| Material {
        base_color: Vec4::new(rgb[0], rgb[1], rgb[2], 1.0),
        metallic,
        roughness,
        ..Material::default()
    };
    let materials = vec![m([0.5, 0.5, 0.5], 0.0, 1.0), m([0.7, 0.2, 0.1], 0.0, 1.0), m([0.9, 0.8, 0.5], 1.0, 0.3)];
    let pos = Vec3::new(0.0, 1.6, 3.0);
    let forward = (Vec3::new(0.0, 0.4, 0.0) - pos).normalize();
    let up = forward.cross(Vec3::Y).cross(forward).normalize();
    let camera = Camera { position: pos, forward, up: if up.y < 0.0 { -up } else { up }, yfov: 0.7, aspect: None };
    let lights = vec![
        PunctualLight { kind: PunctualKind::Point, position: Vec3::new(1.5, 2.5, 1.5), direction: Vec3::NEG_Z, intensity: Vec3::splat(6.0), range: None },
        PunctualLight {
            kind: PunctualKind::Directional,
            position: Vec3::ZERO,
            direction: Vec3::new(0.6, -0.5, -0.6).normalize(),
            intensity: Vec3::splat(0.8),
            range: None,
        },
    ];
    let sky = omis::scene::Environment::uniform_white(0.3, 0.0).unwrap();
    Scene::new("smooth".into(), tris, materials, vec![], Some(camera), vec![]).unwrap().with_punctual(lights).with_environment(sky)
}

#[test]
fn the_shading_normal_rule() {
    let n = [Vec3::new(-0.6, 0.8, 0.0), Vec3::new(0.6, 0.8, 0.0), Vec3::Y];
    let t = Triangle { p: [Vec3::ZERO, Vec3::X, Vec3::Z], uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: Some(n), tangents: None };
    let ng = DVec3::Y;
    // Interpolated and normalised: halfway between n0 and n1 is +Y.
    let ns = shading_normal(&t, Vec2::new(0.5, 0.0), ng, DVec3::Y, None);
    assert!((ns - DVec3::Y).length() < 1e-6, "{ns}");
    let ns = shading_normal(&t, Vec2::ZERO, ng, DVec3::Y, None);
    assert!((ns - n[0].as_dvec3()).length() < 1e-6, "{ns}");
    // Seen from the back (a double-sided surface): turned to ng's side.
    let ns = shading_normal(&t, Vec2::ZERO, -ng, -DVec3::Y, None);
    assert!((ns + n[0].as_dvec3()).length() < 1e-6, "{ns}");
    // wo below the shading hemisphere but above the surface: ng.
    let wo = DVec3::new(0.9, 0.1, 0.0).normalize();
    assert_eq!(shading_normal(&t, Vec2::ZERO, ng, wo, None), ng);
    // Flat triangles and vanishing interpolations: ng.
    assert_eq!(shading_normal(&Triangle { normals: None, ..t }, Vec2::ZERO, ng, DVec3::Y, None), ng);
    let opposite = Triangle { normals: Some([Vec3::X, Vec3::NEG_X, Vec3::X]), ..t };
    assert_eq!(shading_normal(&opposite, Vec2::new(0.5, 0.0), ng, DVec3::Y, None), ng);
}

/// Light from above the shading hemisphere but below the geometric surface
/// does not pass through it; light above both is shaded with the shading
/// normal's cosine.
#[test]
fn no_light_through_surfaces() {
    let s = scene();
    let it = Integrator::new(&s);
    let params = s.materials[0].resolve(Vec2::ZERO, &[]);
    let tilted = DVec3::new(0.8, 0.6, 0.0);
    let with_light = |direction: Vec3| {
        let lights = vec![PunctualLight { kind: PunctualKind::Directional, position: Vec3::ZERO, direction, intensity: Vec3::ONE, range: None }];
        let s = Scene { punctual: lights, ..s.clone() };
        let sh = Shading {
            scene: &s,
            selection: &it.selection,
            x: DVec3::new(2.5, 0.0, 2.5),
            n: tilted,
            ng: DVec3::Y,
            wo: DVec3::Y,
            bsdf: Bsdf::new(&params),
            eps: omis::util::geometry::ray_epsilon(&s.bounds()),
            tri: usize::MAX,
            lifted: false,
            interface: None,
            glass: None,
        };
        sh.punctual()
    };
    // Arriving from (1, -0.1, 0): above the tilted normal, below the floor.
    assert_eq!(with_light(Vec3::new(-1.0, 0.1, 0.0).normalize()), DVec3::ZERO);
    let wi = DVec3::new(1.0, 1.0, 0.0).normalize();
    let got = with_light(-wi.as_vec3());
    let want = Bsdf::new(&params).eval(tilted, DVec3::Y, wi) * tilted.dot(wi);
    assert!((got - want).length() < 1e-5 * want.length() && got.x > 0.0, "{got} against {want}");
}

/// NORMAL is read, transformed by the inverse transpose of a non-uniform
/// scale and normalised; a primitive without NORMAL is flat.
#[test]
fn gltf_normals_follow_the_inverse_transpose() {
    let pos: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let nrm: [[f32; 3]; 3] = [[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, 0.6, 0.8]];
    let bytes: Vec<u8> = pos.iter().chain(&nrm).flatten().flat_map(|v| v.to_le_bytes()).collect();
    let doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1] }],
        "nodes": [{ "mesh": 0, "scale": [2.0, 1.0, 1.0] }, { "mesh": 1, "translation": [0.0, 0.0, -1.0] }],
        "meshes": [
            { "primitives": [{ "attributes": { "POSITION": 0, "NORMAL": 1 } }] },
            { "primitives": [{ "attributes": { "POSITION": 0 } }] }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] },
            { "bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3, "type": "VEC3" }
        ],
        "bufferViews": [{ "buffer": 0, "byteLength": bytes.len() }],
        "buffers": [{ "byteLength": bytes.len(), "uri": format!("data:application/octet-stream;base64,{}", omis::generate::cornell::base64(&bytes)) }],
    });
    let s = load_gltf_slice(doc.to_string().as_bytes(), "normals").unwrap();
    let smooth: Vec<_> = s.triangles.iter().filter(|t| t.normals.is_some()).collect();
    assert_eq!((smooth.len(), s.triangles.len()), (1, 2));
    let n = smooth[0].normals.unwrap();
    let want = Vec3::new(0.3, 0.0, 0.8).normalize();
    assert!(n.iter().any(|v| (*v - want).length() < 1e-6), "{n:?}");
    assert!(n.iter().all(|v| (v.length() - 1.0).abs() < 1e-6));
}

/// With the same seed the GPU and the CPU reference agree per 4×4 block on
/// the smooth spheres, in every tracing path the adapter offers; and the
/// vertex normals change the image (they are read at all).
#[test]
fn gpu_matches_the_cpu_reference_with_shading_normals() {
    let g = common::gpu();
    let smooth = scene();
    let mut tracings = vec![None, Some(omis::gpu::plan::Tracing::Bvh)];
    if g.ctx.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
        tracings.push(Some(omis::gpu::plan::Tracing::RayQuery));
    }
    let set = vec![(Technique::Bsdf, 1), (Technique::Env, 1)];
    for (k, tracing) in tracings.into_iter().enumerate() {
        let r = omis::render::Renderer::with_tuning(&g.ctx, &g.pass, &smooth, &omis::gpu::plan::Tuning { tracing, ..Default::default() }).unwrap();
        // One method per path (each is a pipeline compile on lavapipe).
        let methods = [vec![Method::Optimal], vec![Method::Power, Method::Single(Technique::Bsdf)], vec![Method::OptimalProgressive]][k.min(2)].clone();
        for m in methods {
            let s = Settings { seed: 9, samples: set.clone(), ..Settings::new(32, 32, 8, m) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            let cpu = omis::reference::render(&smooth, &s).unwrap();
            let (worst, _) = common::block_gap(&img, &cpu, 0.02, 0.5);
            assert!(worst <= 1.0, "{} ({tracing:?}): GPU and CPU differ by {worst:.2}× the tolerance", m.name());
            assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
        }
    }
    let flat = Scene { triangles: smooth.triangles.iter().map(|t| Triangle { normals: None, ..*t }).collect(), ..smooth.clone() };
    let s = Settings { seed: 9, samples: set, ..Settings::new(32, 32, 8, Method::Optimal) };
    let (a, b) = (omis::reference::render(&smooth, &s).unwrap(), omis::reference::render(&flat, &s).unwrap());
    let diff: f64 = a.mean.iter().zip(&b.mean).map(|(x, y)| (*x - *y).abs().element_sum()).sum();
    let total: f64 = a.mean.iter().map(|x| x.element_sum()).sum();
    assert!(diff > 0.02 * total, "vertex normals change the shading: {diff} of {total}");
}

/// A ground quad (normal +Y, u along +x, v along +z) with `normal_tex` 0, a
/// tangent-space normal map of 8 × 8 bumps, under a point light.
fn mapped_scene(tangents: bool) -> Scene {
    let texels: Vec<[u8; 4]> = (0..64)
        .map(|k| {
            let (i, j) = (k % 8, k / 8);
            let (x, y) = (0.5 * ((i as f32 * 0.9).sin()), 0.5 * ((j as f32 * 1.3).cos()));
            let z = (1.0 - x * x - y * y).sqrt();
            [x, y, z].map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8).into_iter().chain([255]).collect::<Vec<u8>>().try_into().unwrap()
        })
        .collect();
    let tex = omis::scene::Texture { width: 8, height: 8, texels, srgb: false };
    let c = [Vec3::new(-2.0, 0.0, -2.0), Vec3::new(-2.0, 0.0, 2.0), Vec3::new(2.0, 0.0, 2.0), Vec3::new(2.0, 0.0, -2.0)];
    let uv = |p: Vec3| Vec2::new(p.x * 0.5 + 1.0, p.z * 0.5 + 1.0);
    let t = Vec4::new(1.0, 0.0, 0.0, -1.0);
    let tris = [[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
        .map(|p| Triangle { p, uv: p.map(uv), material: 0, prim: 0, normals: Some([Vec3::Y; 3]), tangents: tangents.then_some([t; 3]) })
        .to_vec();
    let mat =
        Material { base_color: Vec4::new(0.8, 0.8, 0.8, 1.0), metallic: 0.0, roughness: 0.5, normal_tex: Some(0), normal_scale: 0.8, ..Material::default() };
    let pos = Vec3::new(0.0, 3.0, 2.0);
    let forward = (Vec3::ZERO - pos).normalize();
    let up = forward.cross(Vec3::Y).cross(forward).normalize();
    let camera = Camera { position: pos, forward, up: if up.y < 0.0 { -up } else { up }, yfov: 1.0, aspect: None };
    let light =
        PunctualLight { kind: PunctualKind::Point, position: Vec3::new(0.5, 1.5, 0.3), direction: Vec3::NEG_Z, intensity: Vec3::splat(3.0), range: None };
    Scene::new("bumps".into(), tris, vec![mat], vec![tex], Some(camera), vec![]).unwrap().with_punctual(vec![light])
}

/// Load a one-mesh glTF of `bytes` (a data URI) with material 0 normal-mapped
/// by a flat 1×1 PNG: `layout` gives `nodes` and `scenes`, the primitive's
/// `attributes` and `accessors` index `bytes`, `normal_texture` is the
/// material's normalTexture. Written to a file: images as data URIs need
/// the file importer.
fn load_normal_mapped(
    name: &str,
    bytes: &[u8],
    layout: serde_json::Value,
    attributes: serde_json::Value,
    normal_texture: serde_json::Value,
    accessors: serde_json::Value,
) -> Scene {
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([128, 128, 255, 255])).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let b64 = omis::generate::cornell::base64;
    let mut doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "meshes": [{ "primitives": [{ "attributes": attributes, "material": 0 }] }],
        "materials": [{ "normalTexture": normal_texture }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": format!("data:image/png;base64,{}", b64(&png)) }],
        "accessors": accessors,
        "bufferViews": [{ "buffer": 0, "byteLength": bytes.len() }],
        "buffers": [{ "byteLength": bytes.len(), "uri": format!("data:application/octet-stream;base64,{}", b64(bytes)) }],
    });
    doc["nodes"] = layout["nodes"].clone();
    doc["scenes"] = layout["scenes"].clone();
    let path = common::tmp(&format!("{name}.gltf"));
    std::fs::write(&path, doc.to_string()).unwrap();
    omis::scene::load_gltf_file(&path).unwrap()
}

/// The tangent-space normal in the frame (T, w N × T, N), with `scale` on
/// x and y; a flat texel gives N.
#[test]
fn normal_maps_tilt_the_shading_normal_in_the_tangent_frame() {
    let t = Triangle {
        p: [Vec3::ZERO, Vec3::Z, Vec3::X],
        uv: [Vec2::ZERO; 3],
        material: 0,
        prim: 0,
        normals: Some([Vec3::Y; 3]),
        tangents: Some([Vec4::new(1.0, 0.0, 0.0, -1.0); 3]),
    };
    let at = |rgb: Vec3, scale: f32| shading_normal(&t, Vec2::new(0.2, 0.3), DVec3::Y, DVec3::Y, Some((rgb, scale)));
    assert!((at(Vec3::new(0.5, 0.5, 1.0), 1.0) - DVec3::Y).length() < 1e-6);
    // m = (0.5, 0, 0.866): 30° toward T = +x; halved by scale 0.5.
    let rgb = Vec3::new(0.75, 0.5, 0.933);
    let n = at(rgb, 1.0);
    assert!((n.x.atan2(n.y).to_degrees() - 30.0).abs() < 0.1 && n.z.abs() < 1e-6, "{n}");
    let n = at(rgb, 0.5);
    assert!((n.x.atan2(n.y) - (0.25f64).atan2(0.866)).abs() < 1e-3, "{n}");
    // Toward B = w N × T = −(Y × X) = +Z.
    let n = at(Vec3::new(0.5, 0.75, 0.933), 1.0);
    assert!(n.z > 0.49 && n.x.abs() < 1e-6, "{n}");
}

/// Generated tangents: T along ∂p/∂u, w from the orientation of ∂p/∂v; and
/// the GPU shades the normal-mapped ground like the CPU reference.
#[test]
fn generated_tangents_and_the_gpu_agree_on_normal_maps() {
    let pos: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]];
    let nrm: [[f32; 3]; 3] = [[0.0, 1.0, 0.0]; 3];
    let uv: [[f32; 2]; 3] = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]];
    let mut bytes: Vec<u8> = pos.iter().chain(&nrm).flatten().flat_map(|v| v.to_le_bytes()).collect();
    bytes.extend(uv.iter().flatten().flat_map(|v| v.to_le_bytes()));
    // The normal map: a flat 1×1 PNG as a data URI.
    let s = load_normal_mapped(
        "mapped",
        &bytes,
        json!({ "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }] }),
        json!({ "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 }),
        json!({ "index": 0, "scale": 0.7 }),
        json!([
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0] },
            { "bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3, "type": "VEC3" },
            { "bufferView": 0, "byteOffset": 72, "componentType": 5126, "count": 3, "type": "VEC2" }
        ]),
    );
    assert_eq!((s.materials[0].normal_tex, s.materials[0].normal_scale), (Some(0), 0.7));
    assert!(!s.textures[0].srgb, "normal maps are linear");
    let t = s.triangles[0].tangents.expect("generated tangents");
    for v in t {
        assert!((v - Vec4::new(1.0, 0.0, 0.0, -1.0)).length() < 1e-6, "{v}");
    }

    let g = common::gpu();
    for scene in [mapped_scene(true), mapped_scene(false)] {
        let r = omis::render::Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
        let s = Settings { seed: 2, samples: vec![(Technique::Bsdf, 1)], ..Settings::new(32, 32, 4, Method::Optimal) };
        let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
        let cpu = omis::reference::render(&scene, &s).unwrap();
        let (worst, cm) = common::block_gap(&img, &cpu, 0.01, 0.0);
        assert!(worst <= 1.0, "GPU and CPU differ by {worst:.2}× the tolerance");
        let spread = cm.iter().cloned().fold(0.0, f64::max) / cm.iter().cloned().fold(f64::MAX, f64::min).max(1e-9);
        assert!(spread > 1.5, "a lit ground with or without bumps: {spread}");
    }
    // The map changes the shading (it is read at all).
    let s = Settings { seed: 2, samples: vec![(Technique::Bsdf, 1)], ..Settings::new(16, 16, 2, Method::Optimal) };
    let (a, b) = (omis::reference::render(&mapped_scene(true), &s).unwrap(), omis::reference::render(&mapped_scene(false), &s).unwrap());
    let diff: f64 = a.mean.iter().zip(&b.mean).map(|(x, y)| (*x - *y).abs().element_sum()).sum();
    assert!(diff > 0.05 * b.mean.iter().map(|x| x.element_sum()).sum::<f64>(), "{diff}");
}

/// A file's TANGENTs are used as given, turned by the node's matrix; a
/// mirroring transform flips their handedness w.
#[test]
fn file_tangents_follow_the_node_and_mirrors_flip_their_handedness() {
    let pos: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]];
    let nrm: [[f32; 3]; 3] = [[0.0, 1.0, 0.0]; 3];
    let tan: [[f32; 4]; 3] = [[0.0, 0.0, 2.0, 1.0]; 3];
    let uv: [[f32; 2]; 3] = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]];
    let mut bytes: Vec<u8> = pos.iter().chain(&nrm).flatten().flat_map(|v| v.to_le_bytes()).collect();
    bytes.extend(tan.iter().flatten().flat_map(|v| v.to_le_bytes()));
    bytes.extend(uv.iter().flatten().flat_map(|v| v.to_le_bytes()));
    let s = load_normal_mapped(
        "tangents",
        &bytes,
        json!({ "nodes": [{ "mesh": 0 }, { "mesh": 0, "scale": [-1.0, 1.0, 1.0], "translation": [0.0, 0.0, 3.0] }], "scenes": [{ "nodes": [0, 1] }] }),
        json!({ "POSITION": 0, "NORMAL": 1, "TANGENT": 2, "TEXCOORD_0": 3 }),
        json!({ "index": 0 }),
        json!([
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0] },
            { "bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3, "type": "VEC3" },
            { "bufferView": 0, "byteOffset": 72, "componentType": 5126, "count": 3, "type": "VEC4" },
            { "bufferView": 0, "byteOffset": 120, "componentType": 5126, "count": 3, "type": "VEC2" }
        ]),
    );
    assert_eq!(s.triangles.len(), 2);
    for t in &s.triangles {
        let mirrored = t.p.iter().all(|p| p.z >= 2.0);
        let want = if mirrored { Vec4::new(0.0, 0.0, 1.0, -1.0) } else { Vec4::new(0.0, 0.0, 1.0, 1.0) };
        for v in t.tangents.expect("the file's tangents") {
            assert!((v - want).length() < 1e-6, "mirrored {mirrored}: {v}");
        }
        // The normals stay +Y under the mirror (inverse transpose).
        assert!(t.normals.unwrap().iter().all(|n| (*n - Vec3::Y).length() < 1e-6));
    }
}

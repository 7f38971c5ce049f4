//! Punctual lights (glTF `KHR_lights_punctual`): loading, the CPU
//! reference against hand-computed irradiance and shadows, and the GPU
//! against the CPU reference in every tracing path.

use glam::{DVec3, Vec2, Vec3};
use omis::mis::bsdf::Bsdf;
use omis::mis::Technique;
use omis::reference::{Integrator, Shading};
use omis::scene::{load_gltf_slice, PunctualKind, Scene};
use omis::settings::{Method, Settings};
use serde_json::{json, Value};

use crate::common;

/// A ground quad (diffuse 0.6, y = 0, |x|, |z| ≤ 4) and an occluder quad at
/// y = 1 over x ∈ [0.5, 1.5], z ∈ [−0.5, 0.5], seen from above; `lights`
/// are the `KHR_lights_punctual` entries, placed by `light_nodes`.
fn gltf(lights: Value, light_nodes: Vec<Value>) -> String {
    let quad = |x0: f32, x1: f32, z0: f32, z1: f32, y: f32| [[x0, y, z0], [x0, y, z1], [x1, y, z1], [x0, y, z0], [x1, y, z1], [x1, y, z0]];
    let pos: Vec<[f32; 3]> = quad(-4.0, 4.0, -4.0, 4.0, 0.0).into_iter().chain(quad(0.5, 1.5, -0.5, 0.5, 1.0)).collect();
    let bytes: Vec<u8> = pos.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let down = [-std::f32::consts::FRAC_1_SQRT_2, 0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2];
    let mut nodes = vec![json!({ "mesh": 0 }), json!({ "mesh": 1 }), json!({ "camera": 0, "translation": [0.0, 6.0, 0.0], "rotation": down })];
    nodes.extend(light_nodes);
    let accessor = |offset: usize, lo: [f32; 3], hi: [f32; 3]| json!({ "bufferView": 0, "byteOffset": offset, "componentType": 5126, "count": 6, "type": "VEC3", "min": lo, "max": hi });
    json!({
        "asset": { "version": "2.0" },
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": { "KHR_lights_punctual": { "lights": lights } },
        "scene": 0,
        "scenes": [{ "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
        "nodes": nodes,
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 1.2, "aspectRatio": 1.0, "znear": 0.01 } }],
        "meshes": [
            { "primitives": [{ "attributes": { "POSITION": 0 }, "material": 0 }] },
            { "primitives": [{ "attributes": { "POSITION": 1 }, "material": 1 }] }
        ],
        "materials": [
            { "pbrMetallicRoughness": { "baseColorFactor": [0.6, 0.6, 0.6, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 } },
            { "pbrMetallicRoughness": { "baseColorFactor": [0.3, 0.4, 0.5, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.4 }, "doubleSided": true }
        ],
        "accessors": [accessor(0, [-4.0, 0.0, -4.0], [4.0, 0.0, 4.0]), accessor(72, [0.5, 1.0, -0.5], [1.5, 1.0, 0.5])],
        "bufferViews": [{ "buffer": 0, "byteLength": bytes.len() }],
        "buffers": [{ "byteLength": bytes.len(), "uri": format!("data:application/octet-stream;base64,{}", omis::generate::cornell::base64(&bytes)) }],
    })
    .to_string()
}

/// A point light under a scaled, translated parent, a spot pointing down
/// and a directional light travelling down and toward −z at 60° from the
/// horizontal.
fn three_lights() -> String {
    let down = [-std::f32::consts::FRAC_1_SQRT_2, 0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2];
    let (s, c) = (-60f32.to_radians() / 2.0).sin_cos();
    let lights = json!([
        { "type": "point", "color": [1.0, 0.9, 0.8], "intensity": 6.0, "range": 20.0 },
        { "type": "spot", "intensity": 10.0, "spot": { "innerConeAngle": 0.3, "outerConeAngle": 0.6 } },
        { "type": "directional", "intensity": 0.4 }
    ]);
    let nodes = vec![
        json!({ "translation": [0.5, 0.0, 0.0], "scale": [2.0, 2.0, 2.0], "children": [4] }),
        json!({ "translation": [0.25, 1.25, 0.0], "extensions": { "KHR_lights_punctual": { "light": 0 } } }),
        json!({ "translation": [-1.5, 2.0, 0.0], "rotation": down, "extensions": { "KHR_lights_punctual": { "light": 1 } } }),
        json!({ "rotation": [s, 0.0, 0.0, c], "extensions": { "KHR_lights_punctual": { "light": 2 } } }),
    ];
    // Node 3 is the parent; only root nodes are listed in the scene.
    let mut doc: Value = serde_json::from_str(&gltf(lights, nodes)).unwrap();
    doc["scenes"][0]["nodes"] = json!([0, 1, 2, 3, 5, 6]);
    doc.to_string()
}

fn scene() -> Scene {
    load_gltf_slice(three_lights().as_bytes(), "punctual").unwrap()
}

#[test]
fn lights_load_with_their_node_transforms() {
    let s = scene();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.punctual.len(), 3);
    let p = &s.punctual[0];
    assert_eq!(p.kind, PunctualKind::Point);
    assert!((p.position - Vec3::new(1.0, 2.5, 0.0)).length() < 1e-5, "{}", p.position);
    assert!((p.intensity - Vec3::new(6.0, 5.4, 4.8)).length() < 1e-5 && p.range == Some(20.0));
    let spot = &s.punctual[1];
    assert_eq!(spot.kind, PunctualKind::Spot { inner_cone: 0.3, outer_cone: 0.6 });
    assert!((spot.direction - Vec3::NEG_Y).length() < 1e-5, "{}", spot.direction);
    let d = &s.punctual[2];
    assert_eq!(d.kind, PunctualKind::Directional);
    assert!((d.direction - Vec3::new(0.0, -0.866_025_4, -0.5)).length() < 1e-5, "{}", d.direction);
    assert!(!s.is_unlit() && s.emitters.is_empty());
}

#[test]
fn lights_outside_the_spec_are_one_line_errors() {
    for (light, want) in [
        (json!({ "type": "point", "color": [1.5, 1.0, 1.0] }), "color"),
        (json!({ "type": "point", "intensity": -1.0 }), "intensity"),
        (json!({ "type": "point", "range": 0.0 }), "range"),
        (json!({ "type": "spot", "spot": { "innerConeAngle": 0.5, "outerConeAngle": 0.4 } }), "cone"),
        (json!({ "type": "spot", "spot": { "outerConeAngle": 2.0 } }), "cone"),
    ] {
        let doc = gltf(json!([light]), vec![json!({ "extensions": { "KHR_lights_punctual": { "light": 0 } } })]);
        let e = format!("{:#}", load_gltf_slice(doc.as_bytes(), "bad").map(|_| ()).unwrap_err());
        assert!(e.contains(want) && !e.contains('\n'), "{light}: {e}");
    }
    // A light of zero intensity is dropped: nothing to trace.
    let doc = gltf(json!([{ "type": "point", "intensity": 0.0 }]), vec![json!({ "extensions": { "KHR_lights_punctual": { "light": 0 } } })]);
    assert!(load_gltf_slice(doc.as_bytes(), "dark").unwrap().punctual.is_empty());
}

/// Irradiance by hand on the diffuse ground (albedo 0.6): at the origin
/// the point and directional lights arrive and the spot's cone misses; at
/// (1, 0, 0) the occluder hides the point light.
#[test]
fn cpu_reference_adds_each_light_once_with_its_shadow() {
    let s = scene();
    let it = Integrator::new(&s);
    let ground = s.materials[0].resolve(Vec2::ZERO, &s.textures);
    let bsdf = Bsdf::new(&ground);
    let at = |x: DVec3| {
        Shading {
            scene: &s,
            selection: &it.selection,
            x,
            n: DVec3::Y,
            ng: DVec3::Y,
            wo: DVec3::Y,
            bsdf,
            eps: omis::util::geometry::ray_epsilon(&s.bounds()),
            tri: usize::MAX,
            lifted: false,
            interface: None,
            glass: None,
        }
        .punctual()
    };
    // f · E · cos for light arriving from `to` (unnormalised) with irradiance e.
    let arrive = |to: DVec3, e: DVec3| {
        let wi = to.normalize();
        bsdf.eval(DVec3::Y, DVec3::Y, wi) * e * wi.y
    };
    let point = |x: DVec3| {
        let to = DVec3::new(1.0, 2.5, 0.0) - x;
        arrive(to, DVec3::new(6.0, 5.4, 4.8) * (1.0 - (to.length() / 20.0).powi(4)) / to.length_squared())
    };
    let directional = arrive(DVec3::new(0.0, 60f64.to_radians().sin(), 60f64.to_radians().cos()), DVec3::splat(0.4));
    let want = point(DVec3::ZERO) + directional;
    let got = at(DVec3::ZERO);
    assert!((got - want).length() < 1e-5 * want.length(), "origin: {got} against {want}");
    let got = at(DVec3::X);
    let want = directional;
    assert!((got - want).length() < 1e-5 * want.length(), "under the occluder: {got} against {want}");
    // Right under the spot, inside its inner cone: 10 W/sr at 2 m.
    let x = DVec3::new(-1.5, 0.0, 0.0);
    let got = at(x);
    let want = point(x) + directional + arrive(DVec3::Y, DVec3::splat(10.0 / 4.0));
    assert!((got - want).length() < 1e-5 * want.length(), "under the spot: {got} against {want}");
}

/// With the same seed the GPU and the CPU reference agree per 4×4 block
/// (2 % + half the CPU's noise), punctual lights alone and beside an area
/// emitter and an environment, in every tracing path the adapter offers.
#[test]
fn gpu_matches_the_cpu_reference_with_punctual_lights() {
    let g = common::gpu();
    let alone = scene();
    let lit = common::with_light(alone.clone(), 2.0).with_punctual(alone.punctual.clone());
    let sky = omis::scene::Environment::uniform_white(0.2, 0.0).unwrap();
    let open = alone.clone().with_environment(sky);
    let mut tracings = vec![None, Some(omis::gpu::plan::Tracing::Bvh)];
    if g.ctx.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY) {
        tracings.push(Some(omis::gpu::plan::Tracing::RayQuery));
    }
    let two = vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1)];
    let env = vec![(Technique::Bsdf, 1), (Technique::Env, 1)];
    // Every method on the adapter's own choice of tracing; optimal in the
    // other paths (each renderer is a pipeline compile on lavapipe).
    type Case<'a> = (&'a Scene, Vec<(Method, Vec<(Technique, u32)>)>, Option<omis::gpu::plan::Tracing>);
    let mut cases: Vec<Case> = vec![
        (&alone, vec![(Method::Optimal, two.clone())], None),
        (&lit, vec![(Method::Optimal, two.clone()), (Method::Power, two.clone()), (Method::OptimalProgressive, two.clone())], None),
        (&open, vec![(Method::Optimal, env)], None),
    ];
    for tracing in tracings.into_iter().flatten() {
        cases.push((&lit, vec![(Method::Optimal, two.clone())], Some(tracing)));
    }
    for (case, (scene, methods, tracing)) in cases.into_iter().enumerate() {
        let r = omis::render::Renderer::with_tuning(&g.ctx, &g.pass, scene, &omis::gpu::plan::Tuning { tracing, ..Default::default() }).unwrap();
        for (m, samples) in methods {
            let m = &m;
            let s = Settings { seed: 6, samples: samples.clone(), ..Settings::new(32, 32, 8, *m) };
            let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
            let cpu = omis::reference::render(scene, &s).unwrap();
            let (worst, cm) = common::block_gap(&img, &cpu, 0.02, 0.5);
            let label = format!("case {case}, {} ({tracing:?})", m.name());
            assert!(worst <= 1.0, "{label}: GPU and CPU differ by {worst:.2}× the tolerance");
            assert!(img.pixels.iter().flatten().all(|c| c.is_finite()), "{label}");
            // The occluder's shadow and the spot's pool of light are there.
            assert!(case > 0 || cm.iter().cloned().fold(0.0, f64::max) > 2.0 * cm.iter().cloned().fold(f64::MAX, f64::min), "{label}: no contrast");
        }
    }
}

/// `omis info` lists the lights; `omis render` lights the scene with them
/// alone: no built-in environment (the background stays black).
#[test]
fn commands_render_with_punctual_lights_and_no_default_environment() {
    let p = common::tmp("punctual.gltf");
    std::fs::write(&p, three_lights()).unwrap();
    // The scene's part of `info` (no kernel compiled: the GPU part is tested elsewhere).
    let (c, out, e) = common::omis(&["info", "--no-gpu", p.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("punctual lights: 3 (1 point, 1 spot, 1 directional"), "{out}");
    assert!(out.contains("environment: none") && !e.contains("warning"), "{out}\n{e}");
    let exr = common::tmp("punctual.exr");
    let (c, _, e) = common::omis(&["render", p.to_str().unwrap(), "--spp", "2", "--width", "24", "--height", "24", "--out", exr.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let img = omis::output::read_exr(&exr).unwrap();
    let lum: Vec<f32> = img.pixels.iter().map(|p| p[0] + p[1] + p[2]).collect();
    assert!(lum.iter().all(|v| v.is_finite() && *v >= 0.0));
    // The corners look past the ground's edge at nothing; the centre is lit.
    assert_eq!(lum[0], 0.0, "no environment: the background is black");
    assert!(lum[12 * 24 + 12] > 0.05, "the ground under the lights: {}", lum[12 * 24 + 12]);
}

/// The default environment's rule: punctual lights and untextured emitters
/// light a scene; emission through a texture alone (glowing decals) does not.
#[test]
fn textured_glow_is_not_a_light() {
    use omis::scene::{Material, Texture};
    use omis::util::geometry::Triangle;
    assert!(Scene::cornell().has_lights() && scene().has_lights());
    let tri = Triangle { p: [Vec3::ZERO, Vec3::X, Vec3::Y], uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: None, tangents: None };
    let glow = Material { emissive: Vec3::ONE, emissive_tex: Some(0), ..Material::default() };
    let tex = Texture { width: 1, height: 1, texels: vec![[255, 128, 0, 255]], srgb: true };
    let decal = Scene::new("decal".into(), vec![tri], vec![glow], vec![tex], None, vec![]).unwrap();
    assert!(!decal.emitters.is_empty() && !decal.has_lights());
    let plain = Scene::new("lamp".into(), vec![tri], vec![Material { emissive_tex: None, ..glow }], vec![], None, vec![]).unwrap();
    assert!(plain.has_lights());
}

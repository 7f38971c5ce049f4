//! Ray-query tracing (wgpu's EXPERIMENTAL_RAY_QUERY; lavapipe from Mesa 25,
//! GPUs with ray-tracing hardware) against the BVH path and the CPU
//! reference: the same hits, so the same images up to float rounding.
//! Devices without ray queries (Mesa 22.3.6) have nothing to test; `.ci/run`
//! sets OMIS_REQUIRE_RAY_QUERY=1 with Mesa 25, and then their absence fails.

use crate::common;

use common::gpu;
use omis::gpu::plan::{Tracing, Tuning};
use omis::reference;
use omis::render::Renderer;
use omis::scene::{load_gltf_file, load_gltf_slice, Scene};
use omis::settings::{Method, Settings};

fn has_ray_query() -> bool {
    let has = gpu().ctx.features.contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY);
    if !has {
        assert!(std::env::var_os("OMIS_REQUIRE_RAY_QUERY").is_none(), "OMIS_REQUIRE_RAY_QUERY is set but '{}' has no ray queries", gpu().ctx.info.name);
        eprintln!("'{}' has no ray queries: nothing to compare", gpu().ctx.info.name);
    }
    has
}

fn scenes() -> Vec<Scene> {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let stress = omis::generate::stress::stress_scenes();
    let occluded = &stress.iter().find(|s| s.0 == "occluded-emitter").unwrap().1;
    vec![
        Scene::cornell(),
        Scene::many_lights(),
        load_gltf_slice(occluded.as_bytes(), "occluded-emitter").unwrap(),
        common::with_light(load_gltf_file(&data.join("NegativeScaleTest/NegativeScaleTest.glb")).unwrap(), 4.0),
        common::with_light(load_gltf_file(&data.join("SimpleInstancing/SimpleInstancing.glb")).unwrap(), 4.0),
    ]
}

/// Renders through ray queries and through the BVH agree pixel by pixel
/// (float rounding of the two intersection tests aside), and both with the
/// CPU reference in the mean.
#[test]
fn ray_queries_trace_what_the_bvh_traces() {
    if !has_ray_query() {
        return;
    }
    let g = gpu();
    for scene in scenes() {
        let rq = Renderer::with_tuning(&g.ctx, &g.pass, &scene, &Tuning { tracing: Some(Tracing::RayQuery), ..Tuning::default() }).unwrap();
        let bvh = Renderer::with_tuning(&g.ctx, &g.pass, &scene, &Tuning { tracing: Some(Tracing::Bvh), ..Tuning::default() }).unwrap();
        let s = Settings { seed: 9, ..Settings::new(32, 24, 8, Method::Optimal) };
        assert!(rq.variant(&s).ray_query && !bvh.variant(&s).ray_query, "{}: {}", scene.name, rq.variant(&s));
        assert!(rq.plan(&s).modules.contains(&"rq_trace.wgsl"));
        let (a, _) = rq.render(&s, &mut |_, _| {}).unwrap();
        let (b, _) = bvh.render(&s, &mut |_, _| {}).unwrap();
        let (mut differ, mut sa, mut sb) = (0, 0.0f64, 0.0f64);
        for (p, q) in a.pixels.iter().zip(&b.pixels) {
            for c in 0..3 {
                assert!(p[c].is_finite(), "{}: non-finite pixel", scene.name);
                differ += ((p[c] - q[c]).abs() > 1e-3 * q[c].abs().max(1e-2)) as usize;
                sa += p[c] as f64;
                sb += q[c] as f64;
            }
        }
        // A ray grazing a shared edge may hit the neighbour in one test and not the other.
        assert!(differ <= a.pixels.len() * 3 / 100, "{}: {differ} channels differ", scene.name);
        assert!((sa - sb).abs() <= 2e-3 * sb.abs().max(1e-6), "{}: means {sa} vs {sb}", scene.name);
        assert!(sb > 0.0, "{}: lit", scene.name);
    }
}

#[test]
fn ray_queries_match_the_cpu_reference() {
    if !has_ray_query() {
        return;
    }
    let g = gpu();
    let scene = Scene::many_lights();
    let rq = Renderer::with_tuning(&g.ctx, &g.pass, &scene, &Tuning { tracing: Some(Tracing::RayQuery), ..Tuning::default() }).unwrap();
    let s = Settings { seed: 21, ..Settings::new(24, 16, 256, Method::Power) };
    let (img, _) = rq.render(&s, &mut |_, _| {}).unwrap();
    let cpu = reference::Integrator::with_selection(&scene, rq.selection.clone()).render(&Settings { seed: 22, ..s.clone() }).unwrap();
    let gm: f64 = img.pixels.iter().map(|p| (p[0] + p[1] + p[2]) as f64).sum::<f64>();
    let cm: f64 = cpu.mean.iter().map(|p| p.x + p.y + p.z).sum::<f64>();
    let sd: f64 = cpu.var_of_mean.iter().map(|v| v.x + v.y + v.z).sum::<f64>().sqrt() * std::f64::consts::SQRT_2;
    assert!((gm - cm).abs() <= 4.0 * sd + 1e-3 * cm, "GPU {gm} vs CPU {cm} (σ {sd})");
}

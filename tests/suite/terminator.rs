//! The shadow terminator (issue 48, Deliver 4): on a coarse smooth mesh
//! the shading point is lifted as Hanika ("Hacking the shadow terminator",
//! Ray Tracing Gems II, 2021) lifts it (`util::normals::terminator_lift`),
//! and light the shading normal faces reaches it.

use glam::{Vec2, Vec3, Vec4};
use omis::reference::{camera_ray, FirstHit, Integrator, Shading};
use omis::scene::{Camera, Material, PunctualKind, PunctualLight, Scene};
use omis::util::geometry::Triangle;
use omis::util::normals::{lift_floor, terminator_lift};

use crate::normals::sphere;

/// Suns' directions of travel: light from +x (a little from above and
/// behind: the terminator crosses the rings), and from above and the front
/// (it crosses the segments).
const SUNS: [Vec3; 2] = [Vec3::new(-1.0, -0.3, -0.25), Vec3::new(0.35, -1.0, -0.6)];
const ALBEDO: f32 = 0.8;

/// An 8 × 5 UV sphere of radius 1, white Lambert, under a sun of
/// irradiance 1 seen from the front: the terminator crosses the view.
fn sun_sphere(offset: Vec3, sun: Vec3) -> Scene {
    let tris = sphere(offset, 1.0, 8, 5, 0);
    let m = Material { base_color: Vec4::new(ALBEDO, ALBEDO, ALBEDO, 1.0), metallic: 0.0, roughness: 1.0, ..Material::default() };
    let position = offset + Vec3::new(0.0, 0.3, 3.2);
    let forward = (offset - position).normalize();
    let up = forward.cross(Vec3::Y).cross(forward).normalize();
    let camera = Camera { position, forward, up: if up.y < 0.0 { -up } else { up }, yfov: 0.75, aspect: None };
    let sun = PunctualLight { kind: PunctualKind::Directional, position: Vec3::ZERO, direction: sun.normalize(), intensity: Vec3::ONE, range: None };
    Scene::new("sun sphere".into(), tris, vec![m], vec![], Some(camera), vec![]).unwrap().with_punctual(vec![sun])
}

/// Per pixel centre of a `w` × `w` view (row-major; None: no hit): the
/// shading normal's cosine with the sun and the sun's light at the hit
/// (`Shading::punctual`), from the shading as the renderer builds it, and
/// from the hit itself (unlifted).
fn sun_pixels(s: &Scene, w: u32) -> Vec<Option<(f64, f64, f64)>> {
    let sun = s.punctual[0].direction;
    let it = Integrator::new(s);
    let to_sun = -sun.as_dvec3();
    let mut out = Vec::new();
    for py in 0..w {
        for px in 0..w {
            let (o, d) = camera_ray(s, w, w, px, py, glam::DVec2::splat(0.5));
            let FirstHit::Surface(_, sh) = it.first_hit(o, d) else {
                out.push(None);
                continue;
            };
            let lifted = sh.punctual().x;
            let hit = s.intersect_skipping(o, d, f64::INFINITY, usize::MAX).unwrap();
            let lift = terminator_lift(&s.triangles[hit.tri], Vec2::new(hit.u as f32, hit.v as f32), sh.ng);
            let x = if sh.lifted { sh.x - lift } else { sh.x };
            let flat = Shading { x, lifted: false, ..sh }.punctual().x;
            out.push(Some((sh.n.dot(to_sun), lifted, flat)));
        }
    }
    out
}

/// Pixels that face the sun by more than `cos` (shading normal) but get
/// less than half a smooth sphere's light, ρ/π · cos.
fn dark_facing<'a>(px: impl IntoIterator<Item = &'a (f64, f64, f64)>, cos: f64, value: impl Fn(&(f64, f64, f64)) -> f64) -> usize {
    px.into_iter().filter(|p| p.0 > cos && value(p) < 0.5 * ALBEDO as f64 / std::f64::consts::PI * p.0).count()
}

#[test]
fn a_coarse_sphere_under_a_sun_has_a_round_terminator() {
    for (offset, sun) in [(Vec3::ZERO, SUNS[0]), (Vec3::ZERO, SUNS[1]), (Vec3::new(3.0e4, -2.0e4, 1.0e4), SUNS[0])] {
        let px: Vec<_> = sun_pixels(&sun_sphere(offset, sun), 64).into_iter().flatten().collect();
        let facing = px.iter().filter(|p| p.0 > 0.02).count();
        let (lifted, flat) = (dark_facing(&px, 0.02, |p| p.1), dark_facing(&px, 0.02, |p| p.2));
        eprintln!("offset {offset}, sun {sun}: {facing} facing pixels, dark {lifted} lifted, {flat} at the hit");
        assert!(facing > 500, "{facing}");
        // At the hit itself, facets turned from the sun are dark where the
        // shading normal faces it (the faceted terminator).
        assert!(flat > 40, "{flat} dark facing pixels without the lift");
        assert_eq!(lifted, 0, "dark facing pixels with the lift");
        // No light beyond the smooth terminator.
        assert!(px.iter().all(|p| p.0 > 0.0 || p.1 == 0.0));
    }
}

/// The lift moves a point of a coarse sphere's facet toward the sphere,
/// never beyond it by more than the facet's sag, along the normals' side;
/// it is none (below `lift_floor`) on a flat quad whose vertex normals are
/// its face normal up to rounding, near the origin and far from it, and in
/// a concave corner (normals leaning toward each other).
#[test]
fn the_lift_follows_the_smooth_surface_and_only_it() {
    // The poles' degenerate triangles are dropped, as Scene::new drops them.
    let tris: Vec<_> = sphere(Vec3::ZERO, 1.0, 8, 5, 0).into_iter().filter(|t| t.cross().length() > 1e-6).collect();
    let mut moved = 0;
    for t in &tris {
        let ng = t.cross().as_dvec3().normalize();
        for (u, v) in [(0.2, 0.3), (0.45, 0.45), (0.1, 0.1), (1.0 / 3.0, 1.0 / 3.0)] {
            let b = Vec2::new(u, v);
            let x = t.p[0].as_dvec3() + (t.p[1] - t.p[0]).as_dvec3() * u as f64 + (t.p[2] - t.p[0]).as_dvec3() * v as f64;
            let lift = terminator_lift(t, b, ng);
            let r = (x + lift).length();
            assert!(lift.dot(ng) >= 0.0 && r > x.length() - 1e-12 && r - 1.0 < 1.0 - x.length(), "{x} lifted by {lift} to radius {r}");
            moved += (lift.dot(ng) > lift_floor(t, ng)) as usize;
            // Seen from inside (a double-sided sphere), where it is concave: none.
            assert_eq!(terminator_lift(t, b, -ng), glam::DVec3::ZERO);
        }
    }
    assert!(moved > 3 * tris.len(), "{moved} of {} points lifted", 4 * tris.len());
    for far in [0.0, 1.0e5] {
        let o = Vec3::splat(far as f32);
        let p = [o, o + Vec3::new(1.0, 0.0, 0.3), o + Vec3::new(0.2, 0.0, 1.0)];
        let n = Triangle { p, uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: None, tangents: None }.cross().normalize();
        let t = Triangle { p, uv: [Vec2::ZERO; 3], material: 0, prim: 0, normals: Some([n; 3]), tangents: None };
        let ng = n.as_dvec3();
        for b in [Vec2::new(0.3, 0.3), Vec2::new(0.9, 0.05), Vec2::new(0.01, 0.02)] {
            assert!(terminator_lift(&t, b, ng).dot(ng) <= lift_floor(&t, ng), "flat at {far}: {}", terminator_lift(&t, b, ng));
        }
        // Each vertex normal tilted toward the triangle's inside.
        let leaning = [Vec3::new(0.3, n.y, 0.3), Vec3::new(-0.3, n.y, 0.1), Vec3::new(0.0, n.y, -0.3)].map(|v| v.normalize());
        let concave = Triangle { normals: Some(leaning), ..t };
        let lift = terminator_lift(&concave, Vec2::new(0.3, 0.3), ng);
        assert_eq!(lift, glam::DVec3::ZERO, "concave at {far}");
        let convex = Triangle { normals: Some(leaning.map(|v| Vec3::new(-v.x, v.y, -v.z))), ..t };
        assert!(terminator_lift(&convex, Vec2::new(0.3, 0.3), ng).dot(ng) > 1e-3, "convex at {far}");
    }
}

/// The GPU lifts as the CPU does: on the sphere under the sun alone no
/// pixel inside the sphere that faces the sun is dark (light from the sun
/// is no sample: the image is exact but for the pixel footprint); with a
/// floor and a dim sky GPU = CPU per 4×4 block at the same seed, direct
/// light and paths (the techniques draw below the facets, continuations
/// leave lifted points).
#[test]
fn gpu_matches_the_cpu_on_lifted_spheres() {
    use omis::settings::{Method, PathDepth, Settings};
    let g = crate::common::gpu();
    let sun = sun_sphere(Vec3::ZERO, SUNS[1]);
    let w = 64;
    let (img, _) = omis::render::Renderer::new(&g.ctx, &g.pass, &sun)
        .unwrap()
        .render(&Settings { seed: 4, ..Settings::new(w, w, 4, Method::Power) }, &mut |_, _| {})
        .unwrap();
    let centres = sun_pixels(&sun, w);
    let w = w as usize;
    let inside = |k: usize| {
        let (x, y) = (k % w, k / w);
        x > 0 && y > 0 && x + 1 < w && y + 1 < w && (0..9).all(|j| centres[(y + j / 3 - 1) * w + x + j % 3 - 1].is_some())
    };
    let gpu: Vec<_> = (0..w * w).filter(|&k| inside(k)).map(|k| (centres[k].unwrap().0, img.pixels[k][0] as f64, centres[k].unwrap().2)).collect();
    let (dark, flat) = (dark_facing(&gpu, 0.1, |p| p.1), dark_facing(&gpu, 0.1, |p| p.2));
    assert!(flat > 10, "{flat} dark facing pixels at the hit itself");
    assert_eq!(dark, 0, "dark facing pixels on the GPU ({} inside the sphere)", gpu.len());
    let mut tris = sun.triangles.clone();
    let f = [Vec3::new(-4.0, -1.0, -4.0), Vec3::new(-4.0, -1.0, 4.0), Vec3::new(4.0, -1.0, 4.0), Vec3::new(4.0, -1.0, -4.0)];
    for p in [[f[0], f[1], f[2]], [f[0], f[2], f[3]]] {
        tris.push(omis::util::geometry::Triangle { p, uv: [Vec2::ZERO; 3], material: 0, prim: 1, normals: None, tangents: None });
    }
    let sky = omis::scene::Environment::uniform_white(0.3, 0.0).unwrap();
    let lit = Scene::new("lifted".into(), tris, sun.materials.clone(), vec![], Some(sun.camera), vec![])
        .unwrap()
        .with_punctual(sun.punctual.clone())
        .with_environment(sky);
    let paths = PathDepth { max_depth: 4, rr_depth: 2, ..PathDepth::default() };
    crate::path::gpu_matches_cpu_per_block(&lit, [("optimal", PathDepth::default()), ("power", paths), ("optimal", paths)]);
}

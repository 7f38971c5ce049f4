//! Geometry compiled into the kernel: for small scenes on CPU adapters the
//! sample pass's `trace` tests every triangle, with its corner and edges as
//! WGSL literals, instead of walking the BVH.
//!
//! Software rasterisers (lavapipe) run SIMD lanes in lock step and execute
//! every branch under a mask: a BVH step costs ~550 x86 instructions per 8
//! lanes, most of them per-lane loads of the node (8 extracts and 8 inserts
//! per word), and a trace takes ~12 such steps on the 32-triangle Cornell box.
//! A ray–triangle test on constants has no loads at all (~60 vector
//! instructions per 8 lanes), so up to a few dozen triangles the brute force
//! is cheaper (docs/performance.md, "Geometry in the kernel"). GPUs keep the
//! BVH: their loads are cheap and their code size is not free.
//!
//! The triangles keep their indices (`Hit::tri`), so shading reads the same
//! scene arrays as with the BVH, and the test (each triangle's affine frame
//! as literals, `BakedGeometry::new`) gives the same (t, u, v) as the BVH's
//! Möller–Trumbore up to rounding.

use super::scene_arrays::{MaterialGpu, NONE};
use std::hash::{Hash, Hasher};

/// Most triangles compiled into a kernel (`plan::scene_memory`; `OMIS_KERNEL_GEOMETRY=1` lifts it):
/// baking won at every size measured on lavapipe, up to the 176-triangle
/// stress scene (docs/performance.md, "Geometry in the kernel"); beyond that it is not
/// measured, and code size (JIT time) grows with the triangles.
pub const MAX_BAKED_TRIANGLES: usize = 192;

/// Most emitter triangles whose records are compiled into a kernel with
/// baked geometry (`emitter_wgsl`): each call picks a triangle's 12 words
/// by one compare and blend per emitter triangle, where reading them costs
/// ~25 instructions per word and 8 lanes on lavapipe.
pub const MAX_BAKED_EMITTER_TRIANGLES: usize = 8;

/// Most materials whose fields are literals in a kernel with baked geometry
/// (`material_wgsl`): a field costs one compare and blend per material.
pub const MAX_BAKED_MATERIALS: usize = 8;

/// Which baked geometry a kernel variant holds: its triangle count and a hash
/// of the triangles' f32 data (so two scenes never share a pipeline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BakedKey {
    pub triangles: u32,
    /// Triangles the any-hit trace tests (the others are `hull_triangles`).
    pub occluders: u32,
    /// Emitter triangles whose records are literals (`emitter_wgsl`; 0:
    /// read from the scene arrays).
    pub emitters: u32,
    /// Materials whose fields are literals (`material_wgsl`; 0: read from
    /// the scene arrays).
    pub materials: u32,
    pub hash: u64,
}

/// The scene's triangles as WGSL (`fn trace`), with the key of its variant.
#[derive(Clone, Debug)]
pub struct BakedGeometry {
    pub key: BakedKey,
    pub wgsl: String,
}

impl BakedGeometry {
    /// `fn trace` over the triangles of `tris` (3 vec4 each: p0, e1, e2 in
    /// xyz). Each triangle's test is written out with its affine frame
    /// (`frame`): the ray meets the plane w = 0 at t = −m2·(o − p0) / (m2·d),
    /// where u = m0·(o − p0) + t m0·d and v likewise, the same barycentrics as
    /// Möller–Trumbore's; six dot products with literals, and terms whose
    /// coefficient is 0 are left out (walls parallel to the axes have many).
    /// The closest-hit and any-hit loops are two functions; `trace`'s `any`
    /// is a constant at every call site, so each keeps one. With few emitter
    /// triangles their records are literals too (`emitter_wgsl`).
    /// `open`: any-hit rays may leave the scene's hull
    /// (`Scene::has_lights_off_surfaces`), so hull triangles occlude too
    /// (`hull_triangles` holds for shadow rays between two points of the
    /// scene only).
    pub fn new(tris: &[[f32; 4]], materials: &[MaterialGpu], emitters: &[[f32; 4]], open: bool) -> BakedGeometry {
        let hull = if open { vec![false; tris.len() / 3] } else { hull_triangles(tris) };
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let lights = emitter_wgsl(tris, materials, emitters);
        lights.as_ref().inspect(|(w, _)| w.hash(&mut h));
        let mats = material_wgsl(materials);
        mats.hash(&mut h);
        let mut origin = String::new();
        let mut closest = String::new();
        let mut any = String::new();
        let mut n = 0;
        for (k, t) in tris.chunks_exact(3).enumerate() {
            for v in t {
                v[..3].iter().for_each(|x| x.to_bits().hash(&mut h));
            }
            // Degenerate triangles never reach the GPU (`Scene::new` drops them).
            let Some(m) = frame(t) else { continue };
            // The origin's terms (m2·o + m2.w, m0·o + m0.w, m1·o + m1.w), shared by
            // rays from one origin (`RayOrigin`), then the direction's.
            // Of q = o − p0, not m·o + m.w: far from the origin the sum of two
            // large terms loses the plane distance a near-contact ray needs
            // (3.9 % dark at 1 km, 1 mm from a light), while o − p0 of nearby
            // points is exact. The triangle the rays leave (`src`) gets
            // u = −3.4e38: then u ≥ 0 and u + v ≤ 1 with v ≥ 0 never hold
            // together (a miss).
            origin += &format!(
                "    let q{n} = o - {};\n    r.k[{}] = {};\n    r.k[{}] = select({}, -3.4e38, src == {k}u);\n    r.k[{}] = {};\n",
                vector(&t[0][..3]),
                3 * n,
                linear(&m[2], &format!("q{n}")),
                3 * n + 1,
                linear(&m[0], &format!("q{n}")),
                3 * n + 2,
                linear(&m[1], &format!("q{n}"))
            );
            let test = format!(
                "    t = -ro.k[{}] / ({});\n    u = ro.k[{}] + t * ({});\n    v = ro.k[{}] + t * ({});\n",
                3 * n,
                linear(&m[2], "d"),
                3 * n + 1,
                linear(&m[0], "d"),
                3 * n + 2,
                linear(&m[1], "d")
            );
            n += 1;
            // Inside the triangle, at t in (0, limit). A ray parallel to the
            // plane gives t = ±∞ or NaN: never in range.
            let inside = |limit: &str| format!("(u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > 0.0) & (t < {limit})");
            closest += &format!("{test}    if ({}) {{ hit = Hit(t, {k}u, vec2f(u, v)); }}\n", inside("hit.t"));
            // A hull triangle occludes no shadow ray (`hull_triangles`).
            if !hull[k] {
                any += &format!("{test}    if ({} & (dst != {k}u)) {{ tri = {k}u; }}\n", inside("tmax"));
            }
        }
        let terms = (3 * n).max(1);
        let wgsl = format!(
            "// Generated by src/gpu/baked.rs: every triangle of the scene, with its affine frame as literals.\n\
             // Rays from one origin share its terms (shaders/ray_origin.wgsl has the BVH's twin).\n\
             // Rays leaving triangle src never hit it (util::geometry::ray_offset).\n\
             const TRACE_SKIPS_SOURCE: bool = true;\n\
             struct RayOrigin {{\n    o: vec3f,\n    k: array<f32, {terms}>,\n}}\n\
             fn ray_origin(o: vec3f, src: u32) -> RayOrigin {{\n    var r: RayOrigin;\n    r.o = o;\n{origin}    return r;\n}}\n\n\
             fn trace_closest(ro: RayOrigin, d: vec3f, tmax: f32) -> Hit {{\n    var hit = Hit(tmax, NONE, vec2f(0.0));\n    var t: f32;\n    var u: f32;\n    var v: f32;\n{closest}    return hit;\n}}\n\n\
             // Any hit: the last triangle hit in (0, tmax) but dst, t and barycentrics not computed.\n\
             fn trace_any(ro: RayOrigin, d: vec3f, tmax: f32, dst: u32) -> Hit {{\n    var tri = NONE;\n    var t: f32;\n    var u: f32;\n    var v: f32;\n{any}    return Hit(tmax, tri, vec2f(0.0));\n}}\n\n\
             // Closest hit (any == false) or any hit (any == true) in (0, tmax).\n\
             fn trace_from(ro: RayOrigin, d: vec3f, tmax: f32, any: bool) -> Hit {{ return trace_through(ro, d, tmax, any, NONE); }}\n\
             // Never hitting triangle dst (a shadow ray's end) either.\n\
             fn trace_through(ro: RayOrigin, d: vec3f, tmax: f32, any: bool, dst: u32) -> Hit {{\n    if (any) {{ return trace_any(ro, d, tmax, dst); }}\n    return trace_closest(ro, d, tmax);\n}}\n\
             fn trace(o: vec3f, d: vec3f, tmax: f32, any: bool) -> Hit {{ return trace_from(ray_origin(o, NONE), d, tmax, any); }}\n{}{}",
            lights.as_ref().map_or(EMITTER_ARRAYS_WGSL, |(w, _)| w.as_str()),
            mats.as_deref().unwrap_or(MATERIAL_ARRAYS_WGSL)
        );
        let key = BakedKey {
            triangles: (tris.len() / 3) as u32,
            occluders: hull.iter().filter(|&&h| !h).count() as u32,
            emitters: lights.map_or(0, |(_, n)| n),
            materials: if mats.is_some() { materials.len() as u32 } else { 0 },
            hash: h.finish(),
        };
        BakedGeometry { key, wgsl }
    }
}

/// `emitter_entry`, `emitter_triangle`, `emitter_tri` and `emitter_radiance`
/// (shaders/emitter_tri.wgsl) with the emitter table (`emitters`: a header
/// per emitter and an alias entry per emitter triangle), the emitter
/// triangles' records and their radiance as literals, and the count of
/// those triangles; None (read the arrays) when there are more than
/// `MAX_BAKED_EMITTER_TRIANGLES`, or when some triangle emits without being
/// an emitter (no positive power, so no light technique samples it) or has
/// an emissive texture: the literals then cover every triangle that emits.
/// Any other triangle gets the empty record (`emitter` NONE) and no
/// radiance, as the arrays give it: a BSDF sample landing there is failed.
pub fn emitter_wgsl(tris: &[[f32; 4]], materials: &[MaterialGpu], emitters: &[[f32; 4]]) -> Option<(String, u32)> {
    let bits = |x: f32| x.to_bits();
    let (mut records, mut radiance) = (String::new(), String::new());
    let mut n = 0;
    for (k, t) in tris.chunks_exact(3).enumerate() {
        let m = materials.get(bits(t[0][3]) as usize)?;
        let emits = m.emissive[..3].iter().any(|&e| e != 0.0);
        let emitter = bits(t[2][3]);
        if emitter == NONE {
            if emits {
                return None;
            }
            continue;
        }
        if m.tex[2] != NONE {
            return None;
        }
        n += 1;
        if n > MAX_BAKED_EMITTER_TRIANGLES {
            return None;
        }
        records += &format!(
            "    if (t == {k}u) {{ g = Tri({}, {}, {}, {}u, {}, {emitter}u); }}\n",
            vector(&t[0][..3]),
            vector(&t[1][..3]),
            vector(&t[2][..3]),
            bits(t[0][3]),
            literal(t[1][3])
        );
        let side = if m.mrsd[3] != 0.0 { String::new() } else { " && front".to_string() };
        radiance += &format!("    if (t == {k}u{side}) {{ e = {}; }}\n", vector(&m.emissive[..3]));
    }
    // The emitter table (headers, then alias entries: light.wgsl): one entry
    // per emitter triangle and one header per emitter, so it is small too.
    let entries: Vec<String> = emitters.iter().map(|e| vector(e)).collect();
    let triangles: Vec<String> = emitters.iter().map(|e| format!("{}u", e[2].to_bits())).collect();
    let wgsl = format!(
        "// The emitter triangles' records and radiance, and the emitter table, as literals (src/gpu/baked.rs, `emitter_wgsl`).\n{}{}\
         fn emitter_tri(t: u32) -> Tri {{\n    var g = Tri(vec3f(0.0), vec3f(0.0), vec3f(0.0), NONE, 0.0, NONE);\n{records}    return g;\n}}\n\
         fn emitter_radiance(g: Tri, t: u32, bary: vec2f, front: bool) -> vec3f {{\n    var e = vec3f(0.0);\n{radiance}    return e;\n}}\n",
        select_chain("emitter_entry", "i", "vec4f", &entries),
        select_chain("emitter_triangle", "i", "u32", &triangles)
    );
    Some((wgsl, n as u32))
}

/// `fn NAME(ARG: u32) -> TY` returning `values[ARG]`: the first value,
/// replaced by one compare and blend per further one (indices past the end
/// give the first; no values give the zero value).
fn select_chain(name: &str, arg: &str, ty: &str, values: &[String]) -> String {
    let zero = format!("{ty}()");
    let mut w = format!("fn {name}({arg}: u32) -> {ty} {{\n    var v = {};\n", values.first().unwrap_or(&zero));
    for (k, v) in values.iter().enumerate().skip(1) {
        w += &format!("    if ({arg} == {k}u) {{ v = {v}; }}\n");
    }
    w + "    return v;\n}\n"
}

/// `vec3f(…)` or `vec4f(…)` of these components, each with exactly its bits.
fn vector(c: &[f32]) -> String {
    format!("vec{}f({})", c.len(), c.iter().map(|&x| literal(x)).collect::<Vec<_>>().join(", "))
}

/// `material_base`, `material_mrsd` and `material_emissive`
/// (shaders/material_arrays.wgsl) with every material's fields as
/// literals: the first material's, replaced by one compare and blend per
/// further material. None (read the arrays) for more than
/// `MAX_BAKED_MATERIALS`. Textures are still read from the arrays.
pub fn material_wgsl(materials: &[MaterialGpu]) -> Option<String> {
    if materials.is_empty() || materials.len() > MAX_BAKED_MATERIALS {
        return None;
    }
    let field = |name: &str, ty: &str, f: &dyn Fn(&MaterialGpu) -> String| select_chain(name, "mi", ty, &materials.iter().map(f).collect::<Vec<_>>());
    Some(format!(
        "// Every material's fields as literals (src/gpu/baked.rs, `material_wgsl`).\n{}{}{}",
        field("material_base", "vec3f", &|m| vector(&m.base_color[..3])),
        field("material_mrsd", "vec4f", &|m| vector(&m.mrsd)),
        field("material_emissive", "vec3f", &|m| vector(&m.emissive[..3]))
    ))
}

/// The scene arrays' material fields, for kernels whose materials are not
/// literals.
pub const MATERIAL_ARRAYS_WGSL: &str = include_str!("../../shaders/material_arrays.wgsl");

/// The scene arrays' `emitter_tri` and `emitter_radiance`, for kernels
/// whose emitters are not literals.
pub const EMITTER_ARRAYS_WGSL: &str = include_str!("../../shaders/emitter_tri.wgsl");

/// Triangles that occlude no shadow ray: those with every vertex of the scene
/// in one closed half-space of their plane (the walls, floor and ceiling of a
/// room, a ground plane under everything). A shadow ray runs between two
/// points of the scene's surfaces, x (the shading point) and y (on an
/// emitter), both in that half-space; a segment with both ends in a closed
/// half-space meets its boundary plane only if it lies in it, and a ray in a
/// triangle's plane never hits it. The any-hit trace leaves them out; closest
/// hits keep every triangle.
///
/// The ray starts at x + ε n, not at x: x within ε of such a plane, with n
/// pointing out of the half-space, can put the origin outside it. For x on a
/// surface in the plane itself facing out, y lies behind that surface and
/// the sample has failed before it is traced (n · ω ≤ 0); otherwise the
/// ray left out is one that only the offset made cross the plane, near a
/// contact edge, and the answer without the offset is "not occluded".
/// Vertices within `1e-6` of the scene's extent count as in the plane
/// (rounding of coplanar f32 corners). `tris`: 3 vec4 per triangle, p0, e1,
/// e2 in xyz.
pub fn hull_triangles(tris: &[[f32; 4]]) -> Vec<bool> {
    let v3 = |r: &[f32; 4]| glam::DVec3::new(r[0] as f64, r[1] as f64, r[2] as f64);
    let corners: Vec<glam::DVec3> = tris
        .chunks_exact(3)
        .flat_map(|t| {
            let p0 = v3(&t[0]);
            [p0, p0 + v3(&t[1]), p0 + v3(&t[2])]
        })
        .collect();
    let (lo, hi) = corners.iter().fold((glam::DVec3::splat(f64::MAX), glam::DVec3::splat(f64::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let tol = 1e-6 * (hi - lo).length();
    tris.chunks_exact(3)
        .map(|t| {
            let n = v3(&t[1]).cross(v3(&t[2]));
            let len = n.length();
            if !(len > 0.0) || !len.is_finite() {
                return false;
            }
            let (n, p0) = (n / len, v3(&t[0]));
            let (mut below, mut above) = (false, false);
            for c in &corners {
                let s = n.dot(*c - p0);
                below |= s < -tol;
                above |= s > tol;
            }
            !(below && above)
        })
        .collect()
}

/// Whether a scene of `triangles` is baked on an adapter of this type.
/// `m.x * v.x + m.y * v.y + m.z * v.z` without its zero terms (and without
/// the multiplications by 1).
fn linear(m: &[f32; 4], v: &str) -> String {
    let terms: Vec<String> = ["x", "y", "z"]
        .iter()
        .zip(m)
        .filter(|(_, &c)| c != 0.0)
        .map(|(axis, &c)| if c == 1.0 { format!("{v}.{axis}") } else { format!("{} * {v}.{axis}", literal(c)) })
        .collect();
    if terms.is_empty() {
        "0.0".to_string()
    } else {
        terms.join(" + ")
    }
}

/// Rows of [e1 e2 n]⁻¹ (n = e1 × e2) with offsets −row · p0, in f64 then
/// rounded: (u, v, w) = M (p, 1) for p = p0 + u e1 + v e2 + w n
/// (`BakedGeometry::new`). None for a degenerate triangle.
pub fn frame(t: &[[f32; 4]]) -> Option<[[f32; 4]; 3]> {
    let v = |i: usize| glam::DVec3::new(t[i][0] as f64, t[i][1] as f64, t[i][2] as f64);
    let (p0, e1, e2) = (v(0), v(1), v(2));
    let n = e1.cross(e2);
    let b = glam::DMat3::from_cols(e1, e2, n);
    let det = b.determinant();
    if !(det.abs() > 0.0) || !det.is_finite() {
        return None;
    }
    let inv = b.inverse();
    let mut m = [[0.0f32; 4]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        let w = inv.row(r);
        *row = [w.x as f32, w.y as f32, w.z as f32, -w.dot(p0) as f32];
    }
    Some(m)
}

/// An f32 as a WGSL expression with exactly its bits.
fn literal(x: f32) -> String {
    format!("bitcast<f32>({:#010x}u)", x.to_bits())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::scene_arrays::SceneArrays;
    use crate::mis::light_select::LightSelection;
    use crate::scene::Scene;

    #[test]
    fn literals_keep_every_bit() {
        for x in [0.0f32, -0.0, 1.0, -2.5e-38, 3.4e38, f32::MIN_POSITIVE, 1.0e-45] {
            let l = literal(x);
            let hex = l.trim_start_matches("bitcast<f32>(").trim_end_matches("u)");
            assert_eq!(u32::from_str_radix(hex.trim_start_matches("0x"), 16).unwrap(), x.to_bits(), "{l}");
        }
    }

    #[test]
    fn one_test_per_triangle_and_keys_differ_by_geometry() {
        let s = Scene::cornell();
        let a = SceneArrays::new(&s, &LightSelection::untrained(&s));
        let b = BakedGeometry::new(&a.tris, &a.materials, &a.emitters, false);
        assert_eq!(b.key.triangles as usize, s.triangles.len());
        let hull = hull_triangles(&a.tris).iter().filter(|&&h| h).count();
        assert_eq!(b.wgsl.matches("    t = -ro.k[").count(), 2 * s.triangles.len() - hull);
        assert!(b.wgsl.contains(&format!("hit = Hit(t, {}u, vec2f(u, v))", s.triangles.len() - 1)));
        assert!(b.wgsl.contains(&format!("tri = {}u;", s.triangles.len() - 1)));
        let mut moved = a.tris.clone();
        moved[0][0] += 1e-3;
        let c = BakedGeometry::new(&moved, &a.materials, &a.emitters, false);
        assert_eq!(c.key.triangles, b.key.triangles);
        assert_ne!(c.key.hash, b.key.hash);
        assert_eq!(BakedGeometry::new(&a.tris, &a.materials, &a.emitters, false).key, b.key);
    }

    /// The frame maps the corners to (0,0,0), (1,0,0), (0,1,0) and a ray
    /// through a point of the triangle to its t and barycentrics.
    #[test]
    fn frame_maps_corners_and_gives_moller_trumbore_hits() {
        let t = [[1.0f32, 2.0, 3.0, 0.0], [2.0, 0.5, -1.0, 0.0], [-0.5, 1.5, 0.25, 0.0]];
        let m = frame(&t).unwrap();
        let apply = |p: [f64; 3]| -> [f64; 3] {
            let r = |k: usize| m[k][0] as f64 * p[0] + m[k][1] as f64 * p[1] + m[k][2] as f64 * p[2] + m[k][3] as f64;
            [r(0), r(1), r(2)]
        };
        let p0 = [1.0, 2.0, 3.0];
        let p1 = [3.0, 2.5, 2.0];
        let p2 = [0.5, 3.5, 3.25];
        for (p, want) in [(p0, [0.0, 0.0, 0.0]), (p1, [1.0, 0.0, 0.0]), (p2, [0.0, 1.0, 0.0])] {
            let got = apply(p);
            for c in 0..3 {
                assert!((got[c] - want[c]).abs() < 1e-5, "{p:?} -> {got:?}");
            }
        }
        // A ray from o towards p0 + 0.25 e1 + 0.5 e2, at t = 2.
        let (u, v) = (0.25, 0.5);
        let x: Vec<f64> = (0..3).map(|c| t[0][c] as f64 + u * t[1][c] as f64 + v * t[2][c] as f64).collect();
        let o = [5.0, -1.0, 2.0];
        let d: Vec<f64> = (0..3).map(|c| (x[c] - o[c]) / 2.0).collect();
        let dot = |k: usize, a: &[f64]| m[k][0] as f64 * a[0] + m[k][1] as f64 * a[1] + m[k][2] as f64 * a[2];
        let tt = -(dot(2, &o) + m[2][3] as f64) / dot(2, &d);
        let uu = dot(0, &o) + m[0][3] as f64 + tt * dot(0, &d);
        let vv = dot(1, &o) + m[1][3] as f64 + tt * dot(1, &d);
        assert!((tt - 2.0).abs() < 1e-5 && (uu - u).abs() < 1e-5 && (vv - v).abs() < 1e-5, "{tt} {uu} {vv}");
        assert!(frame(&[[0.0; 4], [1.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0]]).is_none(), "collinear corners");
    }

    /// The Cornell box's floor, ceiling and three walls (10 triangles) have
    /// the whole scene on one side; the light (under the ceiling) and the
    /// blocks' faces do not. The any-hit trace tests only the 22 others.
    #[test]
    fn room_walls_are_hull_triangles_and_any_hit_skips_them() {
        let s = Scene::cornell();
        let a = SceneArrays::new(&s, &LightSelection::untrained(&s));
        let hull = hull_triangles(&a.tris);
        let walls: Vec<usize> = (0..hull.len()).filter(|&k| hull[k]).collect();
        assert_eq!(walls.len(), 10, "{walls:?}");
        for &k in &walls {
            let t = &a.tris[3 * k..3 * k + 3];
            let n = glam::Vec3::new(t[1][0], t[1][1], t[1][2]).cross(glam::Vec3::new(t[2][0], t[2][1], t[2][2]));
            // Axis-aligned planes at the room's bounds.
            assert_eq!((n.abs().cmpgt(glam::Vec3::ZERO)).bitmask().count_ones(), 1, "triangle {k}: {n}");
            let axis = n.abs().max_position();
            assert!([-1.0, 1.0, 0.0, 2.0].contains(&t[0][axis]), "triangle {k} at {}", t[0][axis]);
        }
        let b = BakedGeometry::new(&a.tris, &a.materials, &a.emitters, false);
        let any = b.wgsl.split("fn trace_any").nth(1).unwrap().split("fn trace_from").next().unwrap();
        assert_eq!(any.matches("    t = -ro.k[").count(), s.triangles.len() - 10);
        assert_eq!(b.key.occluders as usize, s.triangles.len() - 10);
        for &k in &walls {
            assert!(!any.contains(&format!("tri = {k}u;")), "wall {k} tested for shadow rays");
        }
        // Two faces of a tetrahedron: each has the other on one side.
        let faces = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]];
        assert_eq!(hull_triangles(&faces), [true, true]);
        // A triangle piercing another's plane makes that one not a hull triangle.
        let pierce = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [1.0, 0.2, -1.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.5, 0.0, 0.0]];
        assert_eq!(hull_triangles(&pierce), [false, true]);
    }

    /// The Cornell box's two light triangles become literals (radiance toward
    /// the front only, as its material is one-sided); a scene where some
    /// triangle emits without being an emitter, has an emissive texture, or
    /// has too many emitter triangles keeps reading the arrays.
    #[test]
    fn few_emitter_triangles_become_literals() {
        let s = Scene::cornell();
        let a = SceneArrays::new(&s, &LightSelection::untrained(&s));
        let lights: Vec<usize> = (0..s.triangles.len()).filter(|&k| s.emitters.of_triangle[k].is_some()).collect();
        assert_eq!(lights.len(), 2);
        let (w, n) = emitter_wgsl(&a.tris, &a.materials, &a.emitters).expect("two emitter triangles");
        assert_eq!(n, 2);
        for &k in &lights {
            assert!(w.contains(&format!("if (t == {k}u) {{ g = Tri(")), "{w}");
            assert!(w.contains(&format!("if (t == {k}u && front) {{ e = vec3f(")), "{w}");
        }
        assert_eq!(w.matches("g = Tri(").count(), 3, "the empty record and one per light triangle");
        // The emitter table: one header, then one alias entry per triangle.
        assert_eq!(a.emitters.len(), 3);
        assert!(w.contains("fn emitter_entry(i: u32)") && w.contains("if (i == 2u)") && !w.contains("if (i == 3u)"), "{w}");
        assert!(w.contains(&format!("if (i == 2u) {{ v = {}u; }}", a.emitters[2][2].to_bits())), "{w}");
        let b = BakedGeometry::new(&a.tris, &a.materials, &a.emitters, false);
        assert_eq!(b.key.emitters, 2);
        assert!(b.wgsl.contains(&w) && !b.wgsl.contains("return tri_at(t)"));
        // Double-sided: radiance toward both sides.
        let mut two = a.materials.clone();
        let mi = f32::to_bits(a.tris[3 * lights[0]][3]) as usize;
        two[mi].mrsd[3] = 1.0;
        let (w2, _) = emitter_wgsl(&a.tris, &two, &a.emitters).unwrap();
        assert!(w2.contains(&format!("if (t == {}u) {{ e = vec3f(", lights[0])), "{w2}");
        assert_ne!(BakedGeometry::new(&a.tris, &two, &a.emitters, false).key.hash, b.key.hash, "the radiance is part of the kernel");
        // An emissive texture, or an emitting triangle outside the emitters.
        let mut tex = a.materials.clone();
        tex[mi].tex[2] = 0;
        assert!(emitter_wgsl(&a.tris, &tex, &a.emitters).is_none());
        let mut glow = a.materials.clone();
        let wall = f32::to_bits(a.tris[0][3]) as usize;
        assert!(a.tris[2][3].to_bits() == NONE && wall != mi);
        glow[wall].emissive = [0.5, 0.0, 0.0, 0.0];
        assert!(emitter_wgsl(&a.tris, &glow, &a.emitters).is_none());
        let fallback = BakedGeometry::new(&a.tris, &glow, &a.emitters, false);
        assert!(fallback.key.emitters == 0 && fallback.wgsl.contains("return tri_at(t)"));
        // The many-light corridor has more emitter triangles than are baked.
        let ml = Scene::many_lights();
        let am = SceneArrays::new(&ml, &LightSelection::untrained(&ml));
        assert!(ml.emitters.triangle_count() > MAX_BAKED_EMITTER_TRIANGLES);
        assert!(emitter_wgsl(&am.tris, &am.materials, &am.emitters).is_none());
    }

    /// The Cornell box's 4 materials become literals (the first material's
    /// fields, then one replacement per further material); past
    /// `MAX_BAKED_MATERIALS` the arrays are read.
    #[test]
    fn few_materials_become_literals() {
        let c = Scene::cornell();
        let a = SceneArrays::new(&c, &LightSelection::untrained(&c));
        assert_eq!(a.materials.len(), 4);
        let w = material_wgsl(&a.materials).unwrap();
        for f in ["material_base", "material_mrsd", "material_emissive"] {
            assert!(w.contains(&format!("fn {f}(mi: u32)")), "{w}");
        }
        assert_eq!(w.matches("if (mi == 3u)").count(), 3);
        assert!(!w.contains("if (mi == 0u)") && !w.contains("if (mi == 4u)"));
        let light = &a.materials[3];
        assert!(
            w.contains(&format!(
                "v = vec3f({}, {}, {}); }}\n    return v;\n}}\n",
                literal(light.emissive[0]),
                literal(light.emissive[1]),
                literal(light.emissive[2])
            )),
            "{w}"
        );
        let b = BakedGeometry::new(&a.tris, &a.materials, &a.emitters, false);
        assert_eq!(b.key.materials, 4);
        assert!(b.wgsl.contains(&w) && !b.wgsl.contains("materials_at(mi).mrsd"));
        let many = vec![a.materials[0]; MAX_BAKED_MATERIALS + 1];
        assert!(material_wgsl(&many).is_none());
        let mut other = a.materials.clone();
        other[1].base_color[0] = 0.5;
        assert_ne!(BakedGeometry::new(&a.tris, &other, &a.emitters, false).key.hash, b.key.hash, "the materials are part of the kernel");
    }

    #[test]
    fn sparse_dot_products() {
        assert_eq!(linear(&[0.0, 1.0, 0.0, 7.0], "d"), "d.y");
        assert_eq!(linear(&[0.0, 0.0, 0.0, 7.0], "d"), "0.0");
        assert_eq!(linear(&[2.0, 0.0, 0.0, -3.0], "q"), format!("{} * q.x", literal(2.0)));
    }
}

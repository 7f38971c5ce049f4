//! The shading context at a path vertex (the CPU twin of the first hit in
//! shaders/sample_pass.wgsl's `camera_sample`), shared by the CPU reference
//! (the samples each technique draws there: `reference/sample_pass.rs`) and
//! the light-selection training (`camera_pass.rs`).

use crate::bvh::Hit;
use crate::mis::bsdf::Bsdf;
use crate::mis::light_select::LightSelection;
use crate::mis::transmission::{Interface, RoughInterface};
use crate::scene::Scene;
use crate::util::geometry::{interpolate_uv, ray_offset};
use crate::util::normals::{lift_floor, shading_normal, terminator_lift};
use glam::{DVec2, DVec3, Vec2};

/// Shading context at the first hit.
pub struct Shading<'a> {
    pub scene: &'a Scene,
    pub selection: &'a LightSelection,
    /// The shading point: the hit, or Hanika's point above it on a smooth
    /// coarse mesh (`lifted`).
    pub x: DVec3,
    /// The shading normal (`util::normals::shading_normal`): the BSDF's
    /// frame and cosine.
    pub n: DVec3,
    /// The geometric normal on wo's side: ray offsets, and a direction
    /// below it is a failed sample.
    pub ng: DVec3,
    pub wo: DVec3,
    pub bsdf: Bsdf,
    /// How far rays leaving x start along ng (`util::geometry::ray_offset`).
    pub eps: f64,
    /// The triangle x lies on: rays leaving x never hit it (a plane is
    /// crossed once; twin of `RayOrigin.src` in shaders/ray_origin.wgsl).
    pub tri: usize,
    /// x is the hit lifted by `util::normals::terminator_lift` (by more
    /// than `lift_floor`): directions below the facet the shading
    /// hemisphere admits carry light, traced from x without skipping `tri`
    /// (the shadow terminator of coarse smooth meshes).
    pub lifted: bool,
    /// A transmitting material's interface (`mis::transmission`): the
    /// vertex is it with probability `prob`, else `bsdf`.
    pub interface: Option<Interface>,
    /// The rough interface the vertex is instead of `bsdf` (chosen with
    /// the interface's probability: `reference::paths`): its lobes on both
    /// sides of the surface.
    pub glass: Option<RoughInterface>,
}

/// What a camera ray finds first. (Its `Surface` is large; boxing it would
/// allocate at every hit of every path.)
#[allow(clippy::large_enum_variant)]
pub enum FirstHit<'a> {
    /// No surface: the environment's radiance along the ray.
    Miss(DVec3),
    /// The back of a one-sided surface: its emission toward the ray (none
    /// unless double-sided emission), nothing to shade.
    Back(DVec3),
    /// A surface to shade, with the emission it sends along the ray.
    Surface(DVec3, Shading<'a>),
}

impl Shading<'_> {
    /// f(wo, wi) of the vertex: its BRDF, or the rough interface it is
    /// (twin of `bsdf_eval` in shaders/bsdf.wgsl).
    pub fn bsdf_eval(&self, wi: DVec3) -> DVec3 {
        match &self.glass {
            Some(g) => g.eval(self.n, self.wo, wi),
            None => self.bsdf.eval(self.n, self.wo, wi),
        }
    }

    /// The solid-angle pdf of `bsdf_sample` drawing wi.
    pub fn bsdf_pdf(&self, wi: DVec3) -> f64 {
        match &self.glass {
            Some(g) => g.pdf(self.n, self.wo, wi),
            None => self.bsdf.pdf(self.n, self.wo, wi),
        }
    }

    /// A direction from the vertex's BSDF (u0 picks the lobe, u the direction).
    pub fn bsdf_sample(&self, u0: f64, u: DVec2) -> Option<DVec3> {
        match &self.glass {
            Some(g) => g.sample(self.n, self.wo, u0, u),
            None => self.bsdf.sample(self.n, self.wo, u0, u),
        }
    }

    /// Whether a sample toward wi can carry light: above the shading and
    /// the geometric surface (at a lifted point above the shading surface
    /// only); at a rough interface (`Bsdf::glass`) on either side, but the
    /// same side of both. With shading normals a direction the shading
    /// hemisphere admits can still point into the surface (twin of
    /// `below_surface` and `rough_admits` in shaders/sample_pass.wgsl).
    pub(crate) fn admits(&self, wi: DVec3) -> bool {
        let (cn, cg) = (self.n.dot(wi), self.ng.dot(wi));
        if self.glass.is_some() {
            cn != 0.0 && cg != 0.0 && (cn > 0.0) == (cg > 0.0)
        } else {
            cn > 0.0 && (cg > 0.0 || self.lifted)
        }
    }

    /// The cosine of wi with the shading normal (its magnitude at a rough interface).
    pub(crate) fn cos(&self, wi: DVec3) -> f64 {
        let c = self.n.dot(wi);
        if self.glass.is_some() {
            c.abs()
        } else {
            c
        }
    }

    /// The normal light selection sees at x: none at a rough interface
    /// (light arrives from both sides).
    pub(crate) fn light_normal(&self) -> DVec3 {
        if self.glass.is_some() {
            DVec3::ZERO
        } else {
            self.n
        }
    }

    /// The origin of rays leaving x toward d: through the surface when d
    /// points below it (only a rough interface admits such directions).
    pub(crate) fn origin_toward(&self, d: DVec3) -> DVec3 {
        if self.glass.is_some() && self.ng.dot(d) < 0.0 {
            self.origin_through()
        } else {
            self.origin()
        }
    }

    /// The origin of rays leaving x: offset along the geometric normal.
    pub(crate) fn origin(&self) -> DVec3 {
        self.x + self.ng * self.eps
    }

    /// The origin of rays passing through the surface: offset the other way.
    pub(crate) fn origin_through(&self) -> DVec3 {
        self.x - self.ng * self.eps
    }

    /// The triangle rays toward d never hit: x's own, unless d points
    /// below it from a lifted x (twin of `origin_toward`'s source in
    /// shaders/sample_pass.wgsl).
    pub(crate) fn skip_toward(&self, d: DVec3) -> usize {
        if self.lifted && self.ng.dot(d) <= 0.0 {
            usize::MAX
        } else {
            self.tri
        }
    }

    /// The closest hit of the ray from `origin_toward(d)` along d, t ∈ (0, tmax),
    /// never on `skip_toward(d)`.
    pub(crate) fn intersect(&self, d: DVec3, tmax: f64) -> Option<Hit> {
        self.scene.intersect_skipping(self.origin_toward(d), d, tmax, self.skip_toward(d))
    }

    /// Whether the ray from `origin_toward(d)` along d hits anything in t ∈ (0,
    /// tmax) but `skip_toward(d)`.
    pub(crate) fn occluded(&self, d: DVec3, tmax: f64) -> bool {
        self.scene.occluded_skipping(self.origin_toward(d), d, tmax, self.skip_toward(d), usize::MAX)
    }

    /// `occluded` of a shadow ray toward a point of triangle `dst`, which
    /// never occludes it (the point, rounded to f32 on the GPU, lies up to
    /// an ulp off dst's plane; twin of `Draw.dst` in shaders/sample_pass.wgsl).
    pub(crate) fn occluded_through(&self, d: DVec3, tmax: f64, dst: usize) -> bool {
        self.scene.occluded_skipping(self.origin_toward(d), d, tmax, self.skip_toward(d), dst)
    }
}

/// Camera ray through pixel (px, py) with jitter j ∈ [0,1)²: origin, unit direction.
pub fn camera_ray(scene: &Scene, width: u32, height: u32, px: u32, py: u32, j: DVec2) -> (DVec3, DVec3) {
    let c = &scene.camera;
    let tan = (0.5 * c.yfov as f64).tan();
    let aspect = width as f64 / height as f64;
    let sx = ((px as f64 + j.x) / width as f64 * 2.0 - 1.0) * tan * aspect;
    let sy = (1.0 - (py as f64 + j.y) / height as f64 * 2.0) * tan;
    let d = c.forward.as_dvec3() + c.right().as_dvec3() * sx + c.up.as_dvec3() * sy;
    (c.position.as_dvec3(), d.normalize())
}

/// What the ray (o, d) from the camera finds first: the shading of
/// `Integrator::camera_sample` and of the light-selection training.
pub fn first_hit<'a>(scene: &'a Scene, selection: &'a LightSelection, o: DVec3, d: DVec3) -> FirstHit<'a> {
    first_hit_skipping(scene, selection, o, d, usize::MAX)
}

/// `first_hit` of a ray leaving triangle `skip` (a path's continuation),
/// which it never hits.
pub fn first_hit_skipping<'a>(scene: &'a Scene, selection: &'a LightSelection, o: DVec3, d: DVec3, skip: usize) -> FirstHit<'a> {
    let Some(hit) = scene.intersect_skipping(o, d, f64::INFINITY, skip) else {
        return FirstHit::Miss(scene.environment.as_ref().map_or(DVec3::ZERO, |e| e.radiance(d).as_dvec3()));
    };
    let tri = &scene.triangles[hit.tri];
    let ng = tri.cross().as_dvec3().normalize();
    let front = ng.dot(d) < 0.0;
    let bary = Vec2::new(hit.u as f32, hit.v as f32);
    let le = scene.emission(hit.tri, bary, front).as_dvec3();
    let mat = &scene.materials[tri.material as usize];
    // A transmitting surface has two sides: a volume's back faces are its
    // inside, a thin wall's its other side.
    if !front && !mat.double_sided && !mat.transmits() {
        return FirstHit::Back(le);
    }
    let p0 = tri.p[0].as_dvec3();
    let x = p0 + (tri.p[1].as_dvec3() - p0) * hit.u + (tri.p[2].as_dvec3() - p0) * hit.v;
    let ng = if front { ng } else { -ng };
    let uv = interpolate_uv(tri, bary);
    let map = mat.normal_tex.map(|t| (scene.textures[t as usize].sample(uv).truncate(), mat.normal_scale));
    let n = shading_normal(tri, bary, ng, -d, map);
    let mut params = mat.resolve(uv, &scene.textures);
    let interface = Interface::of(mat, &mut params, !front);
    let eps = ray_offset(tri, ng);
    // The shadow terminator (not at transmitting surfaces, whose rays
    // cross them): a lift within its own float error is none.
    let lift = if mat.transmits() { DVec3::ZERO } else { terminator_lift(tri, bary, ng) };
    let lifted = lift.dot(ng) > lift_floor(tri, ng);
    let x = if lifted { x + lift } else { x };
    let mut bsdf = Bsdf::new(&params);
    // A coat's own normal: its normal map, else the vertex normal (under a
    // normal-mapped base).
    if params.clearcoat > 0.0 && mat.has_coat_normal() {
        let coat_map = mat.clearcoat_normal_tex.map(|t| (scene.textures[t as usize].sample(uv).truncate(), mat.clearcoat_normal_scale));
        bsdf.coat_n = Some(shading_normal(tri, bary, ng, -d, coat_map));
    }
    FirstHit::Surface(le, Shading { scene, selection, x, n, ng, wo: -d, bsdf, eps, tri: hit.tri, lifted, interface, glass: None })
}

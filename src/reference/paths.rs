//! A camera sample's path on the CPU (twin of the vertex loop of
//! shaders/sample_pass.wgsl's `camera_sample` and of shaders/paths.wgsl):
//! at every shading vertex k = 1 … D − 1 each technique draws its n_i
//! samples of direct light as at the camera hit, with f multiplied by the
//! path throughput β_k; the path
//! continues from the BSDF technique's first sample (or a BSDF sample of
//! its own when the set has none), so emission a continuation reaches is
//! that record's f, never added on its own. Design: docs/gi-design.md.

use super::bsdf::BsdfSampling;
use super::unit::Unit;
use crate::mis::light_select::LightSelection;
use crate::mis::shading::{camera_ray, first_hit, first_hit_skipping, FirstHit, Shading};
use crate::mis::transmission::attenuation;
use crate::mis::{SampleRecord, Technique, TechniqueSet};
use crate::scene::Scene;
use crate::settings::Settings;
use crate::util::rng::{continuation_dim, interface_dim, rand, technique_sample_dim};
use glam::{DVec2, DVec3};

/// What a camera sample's path gives the optimal estimators, per system
/// (0-based: vertex k goes to `PathDepth::system_of(k) − 1`).
pub enum PathEvent<'r> {
    /// A vertex group of `system` begins, drawn with `counts`: shaded
    /// vertex k's records (`vertex` Some(k)), or the camera-miss records of
    /// a path that ended before the system's vertex (None; every system
    /// below the shared one counts each camera sample once).
    Group { system: usize, counts: &'r [u32], vertex: Option<u32> },
    /// One technique sample's record (f already multiplied by β_k).
    Record(usize, &'r SampleRecord),
}

/// The technique counts a camera sample's vertices draw: vertex 1's and
/// every deeper vertex's (adaptive allocation, issue 47; a fixed render's
/// are the set's at both), and the technique samples each vertex's random
/// dimensions leave room for (`util::rng::vertex_dim`: the most any vertex
/// may draw, so vertices never share dimensions whatever their counts).
#[derive(Clone, Debug, PartialEq)]
pub struct VertexCounts {
    pub first: Vec<u32>,
    pub deeper: Vec<u32>,
    pub dim_samples: u32,
}

impl VertexCounts {
    /// The set's counts at every vertex.
    pub fn fixed(set: &TechniqueSet) -> VertexCounts {
        VertexCounts { first: set.sample_counts(), deeper: set.sample_counts(), dim_samples: set.total_samples() }
    }

    /// The counts of vertex k (1-based).
    pub fn at(&self, k: u32) -> &[u32] {
        if k <= 1 {
            &self.first
        } else {
            &self.deeper
        }
    }
}

/// The scene a path samples and its light selection (`reference::Integrator`'s).
pub struct PathScene<'a> {
    pub scene: &'a Scene,
    pub selection: &'a LightSelection,
}

impl PathScene<'_> {
    fn first_hit(&self, o: DVec3, d: DVec3) -> FirstHit<'_> {
        first_hit(self.scene, self.selection, o, d)
    }

    /// One camera sample's path: (emission seen and what the delta lights
    /// add, weighted by β; the heuristic-weighted technique samples of every
    /// vertex), each vertex drawing its counts of `vc`. Every group and
    /// record goes to `sink`.
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &self,
        s: &Settings,
        set: &TechniqueSet,
        vc: &VertexCounts,
        px: u32,
        py: u32,
        sample: u32,
        sink: &mut dyn FnMut(PathEvent),
    ) -> (DVec3, DVec3) {
        let scene = self.scene;
        let pixel = py * s.width + px;
        let r = |dim: u32| rand(s.seed, pixel, sample, dim);
        let depth = s.path;
        let last = depth.last_vertex();
        let systems = depth.systems();
        let weighting = s.method.weighting();
        let n_samples = vc.dim_samples;
        let bsdf = set.techniques.iter().position(|t| t.0 == Technique::Bsdf);
        // Systems k..=systems a path ending before vertex k did not reach:
        // each gets the camera-miss group (N·n records with all p = 1),
        // drawn with the counts of the system's (first) vertex.
        let missed = |sys: usize, counts: &[u32], sink: &mut dyn FnMut(PathEvent)| {
            sink(PathEvent::Group { system: sys, counts, vertex: None });
            for (i, &n) in counts.iter().enumerate() {
                for _ in 0..n {
                    sink(PathEvent::Record(sys, &SampleRecord::camera_miss(i, set.len())));
                }
            }
        };
        let ended = |k: u32, sink: &mut dyn FnMut(PathEvent)| {
            for sys in k..=systems {
                missed(sys as usize - 1, vc.at(sys), sink);
            }
        };
        let (o, d) = camera_ray(scene, s.width, s.height, px, py, DVec2::new(r(0) as f64, r(1) as f64));
        let (mut le, mut sh) = match self.first_hit(o, d) {
            FirstHit::Miss(seen) | FirstHit::Back(seen) => {
                ended(1, sink);
                return (seen, DVec3::ZERO);
            }
            FirstHit::Surface(le, sh) => (le, sh),
        };
        let mut total = DVec3::ZERO;
        let mut beta = DVec3::ONE;
        // The product of η′² over the refractions so far: β carries their
        // 1/η′², which Russian roulette undoes (pbrt-v4's etaScale,
        // Mitsuba's η²), so paths inside glass are not killed for it.
        let mut eta2 = 1.0f64;
        let mut k = 1u32;
        loop {
            if k > last {
                // D = 1: the camera hit is not shaded.
                ended(k, sink);
                break;
            }
            let sys = depth.system_of(k) as usize - 1;
            let counts_k = vc.at(k);
            // A transmitting interface (mis::transmission): no technique
            // draws here; the system gets the camera-miss group and the
            // path goes on by the interface's sample, the emission it finds
            // added with its weight.
            // A rough one is the vertex's BSDF instead: an ordinary vertex.
            let id = interface_dim(k);
            let chosen = sh.interface.filter(|g| g.prob >= 1.0 || (r(id) as f64) < g.prob);
            sh.glass = chosen.and_then(|g| g.rough());
            if let Some(glass) = chosen.filter(|g| g.rough().is_none()) {
                missed(sys, counts_k, sink);
                let Some(g) = glass.sample(sh.n, sh.ng, sh.wo, r(id + 1) as f64) else {
                    ended(k + 1, sink);
                    break;
                };
                let o = if g.through { sh.origin_through() } else { sh.origin() };
                let (seen, next) = match first_hit_skipping(self.scene, self.selection, o, g.wi, sh.skip_toward(g.wi)) {
                    FirstHit::Miss(l) | FirstHit::Back(l) => (l, None),
                    FirstHit::Surface(l, next) => (l, Some(next)),
                };
                let w = g.weight * self.absorbed(next.as_ref(), o, g.wi);
                le += beta * w * seen;
                let Some(next) = next.filter(|_| k < last) else {
                    if k < last {
                        ended(k + 1, sink);
                    }
                    break;
                };
                beta *= w;
                eta2 *= g.eta2;
                if !roulette(&mut beta, eta2, k, depth.rr_depth, r(continuation_dim(k, n_samples) + 3)) {
                    ended(k + 1, sink);
                    break;
                }
                sh = next;
                k += 1;
                continue;
            }
            let counts: Vec<f64> = counts_k.iter().map(|&c| c as f64).collect();
            sink(PathEvent::Group { system: sys, counts: counts_k, vertex: Some(k) });
            le += beta * sh.punctual();
            let u4 = |slot: u32| {
                let dim = technique_sample_dim(k, n_samples, slot);
                [r(dim), r(dim + 1), r(dim + 2), r(dim + 3)]
            };
            let mut slot = 0;
            for (i, &count) in counts_k.iter().enumerate() {
                for _ in 0..count {
                    let mut rec = sh.sample(set, i, u4(slot));
                    rec.f *= beta;
                    total += rec.contribution(&counts, weighting);
                    sink(PathEvent::Record(sys, &rec));
                    slot += 1;
                }
            }
            if k == last {
                break;
            }
            // The continuation: the BSDF technique's first sample when the
            // vertex draws one, else one of its own.
            let cdim = continuation_dim(k, n_samples);
            let u = match bsdf.filter(|&b| counts_k[b] > 0) {
                Some(b) => u4(counts_k[..b].iter().sum()),
                None => [r(cdim), r(cdim + 1), r(cdim + 2), 0.0],
            };
            let Some((w, wi)) = continuation(&sh, u) else {
                ended(k + 1, sink);
                break;
            };
            let o = sh.origin_toward(wi);
            let FirstHit::Surface(_, next_sh) = first_hit_skipping(self.scene, self.selection, o, wi, sh.skip_toward(wi)) else {
                ended(k + 1, sink);
                break;
            };
            beta *= w * self.absorbed(Some(&next_sh), o, wi);
            if let Some(g) = sh.glass.filter(|g| !g.thin && sh.ng.dot(wi) < 0.0) {
                eta2 *= g.eta * g.eta;
            }
            if !roulette(&mut beta, eta2, k, depth.rr_depth, r(cdim + 3)) {
                ended(k + 1, sink);
                break;
            }
            sh = next_sh;
            k += 1;
        }
        (le, total)
    }
}

impl PathScene<'_> {
    /// Beer–Lambert on a segment from o along d to `next`: what a
    /// volume lets through when the segment ends on its inside (a back face).
    fn absorbed(&self, next: Option<&Shading>, o: DVec3, d: DVec3) -> DVec3 {
        let Some(nx) = next else { return DVec3::ONE };
        let tri = &self.scene.triangles[nx.tri];
        let mat = &self.scene.materials[tri.material as usize];
        if mat.has_volume() && tri.cross().as_dvec3().dot(d) > 0.0 {
            attenuation(mat.sigma().as_dvec3(), (nx.x - o).length())
        } else {
            DVec3::ONE
        }
    }
}

/// Russian roulette after vertex k (from `rr_depth` on): the path goes on
/// with probability q = min(max β · η′², 0.95) (uniform u; `eta2` the
/// product of η′² over the path's refractions), β divided by q.
fn roulette(beta: &mut DVec3, eta2: f64, k: u32, rr_depth: u32, u: f32) -> bool {
    if k < rr_depth {
        return true;
    }
    let q = (beta.max_element() * eta2).min(0.95);
    if !((u as f64) < q) {
        return false;
    }
    *beta /= q;
    true
}

/// The path's next direction from x by BSDF sampling with uniforms `u` and
/// its weight f cos / p (the BSDF's own pdf); `None` ends the path.
fn continuation(sh: &Shading, u: [f32; 4]) -> Option<(DVec3, DVec3)> {
    let dr = BsdfSampling.sample(sh, Technique::Bsdf, u)?;
    let pdf = sh.bsdf_pdf(dr.wi);
    let cos = sh.cos(dr.wi);
    if !(pdf > 0.0) || cos <= 0.0 {
        return None;
    }
    let w = sh.bsdf_eval(dr.wi) * (cos / pdf);
    w.is_finite().then_some((w, dr.wi))
}

//! Emitters and the tables that sample them. An emitter is the group of
//! emissive triangles of one mesh primitive instance; inside it a triangle is
//! chosen ∝ area × radiance (`util::sampling::AliasTable`).

use super::material::Material;
use super::texture::Texture;
use crate::util::color::luminance;
use crate::util::geometry::Triangle;
use crate::util::sampling::{uniform_triangle, AliasTable};
use glam::{DVec2, DVec3, Vec3};

/// An emissive-textured triangle's power is at least this fraction of what
/// the texture's mean would give it (`Emitters::build`).
pub const TEXTURE_FLOOR: f32 = 1e-3;

/// One emitter: its triangles and the table choosing among them.
#[derive(Clone, Debug)]
pub struct Emitter {
    pub triangles: Vec<u32>,
    /// ∝ area × radiance over `triangles`.
    pub table: AliasTable,
    /// Emitted power (luminance · area · π · sides).
    pub power: f64,
}

/// The emitters of a scene.
#[derive(Clone, Debug, Default)]
pub struct Emitters {
    pub list: Vec<Emitter>,
    /// Per scene triangle: its emitter (`None` for non-emitters).
    pub of_triangle: Vec<Option<u32>>,
    /// Per scene triangle: its PMF inside its emitter (0 for non-emitters).
    pub pmf_in_emitter: Vec<f32>,
}

impl Emitters {
    pub fn build(tris: &[Triangle], mats: &[Material], textures: &[Texture]) -> Emitters {
        let mut mean_tex: Vec<Option<Vec3>> = vec![None; textures.len()];
        // Group emissive triangles by primitive instance, in first-seen order.
        let mut groups: Vec<(u32, Vec<(u32, f64)>)> = Vec::new();
        let mut group_of_prim = std::collections::HashMap::new();
        for (i, t) in tris.iter().enumerate() {
            let m = &mats[t.material as usize];
            if !m.is_emissive() {
                continue;
            }
            let mut lum = luminance(m.emissive);
            if let Some(ti) = m.emissive_tex {
                let tex = &textures[ti as usize];
                let mt = *mean_tex[ti as usize].get_or_insert_with(|| tex.mean().truncate());
                // The texture's mean over the triangle's footprint, so black
                // texels get no samples; at least TEXTURE_FLOOR of the whole
                // texture's mean, so a triangle the quadrature saw as black
                // keeps some probability (light techniques alone stay unbiased).
                let over = luminance(m.emissive * tex.mean_over(t.uv).truncate());
                lum = over.max(TEXTURE_FLOOR * luminance(m.emissive * mt));
            }
            let sides = if m.double_sided { 2.0 } else { 1.0 };
            let p = lum as f64 * t.area() as f64 * sides * std::f64::consts::PI;
            if !(p > 0.0 && p.is_finite()) {
                continue;
            }
            let g = *group_of_prim.entry(t.prim).or_insert_with(|| {
                groups.push((t.prim, Vec::new()));
                groups.len() - 1
            });
            groups[g].1.push((i as u32, p));
        }
        let mut of_triangle = vec![None; tris.len()];
        let mut pmf_in_emitter = vec![0.0; tris.len()];
        let list = groups
            .into_iter()
            .enumerate()
            .map(|(e, (_, members))| {
                let w: Vec<f64> = members.iter().map(|m| m.1).collect();
                let table = AliasTable::new(&w);
                for (k, (t, _)) in members.iter().enumerate() {
                    of_triangle[*t as usize] = Some(e as u32);
                    pmf_in_emitter[*t as usize] = table.pmf[k];
                }
                Emitter { triangles: members.iter().map(|m| m.0).collect(), table, power: w.iter().sum() }
            })
            .collect();
        Emitters { list, of_triangle, pmf_in_emitter }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
    pub fn len(&self) -> usize {
        self.list.len()
    }
    /// Total emissive triangles.
    pub fn triangle_count(&self) -> usize {
        self.list.iter().map(|e| e.triangles.len()).sum()
    }
}

/// A point drawn on one emitter by its own table (`Emitters::point_on`).
#[derive(Clone, Copy, Debug)]
pub struct EmitterPoint {
    pub tri: usize,
    /// Barycentrics (of p1, p2).
    pub bary: DVec2,
    pub y: DVec3,
    /// Area density P(t | e) / A_t.
    pub pdf_area: f64,
    /// The triangle's unit geometric normal (its front side).
    pub normal: DVec3,
}

impl Emitters {
    /// A point on emitter `e`: a triangle ∝ area × radiance from `u_tri`
    /// (the emitter's table), a uniform point on it from `u_point`.
    pub fn point_on(&self, tris: &[Triangle], e: usize, u_tri: f32, u_point: [f32; 2]) -> EmitterPoint {
        let em = &self.list[e];
        let k = em.table.sample(u_tri);
        let tri = em.triangles[k] as usize;
        let t = &tris[tri];
        let bary = uniform_triangle(u_point[0] as f64, u_point[1] as f64);
        let q0 = t.p[0].as_dvec3();
        let y = q0 + (t.p[1].as_dvec3() - q0) * bary.x + (t.p[2].as_dvec3() - q0) * bary.y;
        let c = t.cross().as_dvec3();
        let area = 0.5 * c.length();
        EmitterPoint { tri, bary, y, pdf_area: em.table.pmf[k] as f64 / area, normal: c / (2.0 * area) }
    }
}

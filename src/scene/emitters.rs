//! Emitters and the tables that sample them. An emitter is the group of
//! emissive triangles of one mesh primitive instance; inside it a triangle is
//! chosen ∝ area × radiance (Walker's alias method: O(1), exact PMF).

use super::{interpolate_uv, Material, Texture, Triangle};
use glam::{Vec2, Vec3};

/// Walker/Vose alias table over `n` outcomes.
#[derive(Clone, Debug, Default)]
pub struct AliasTable {
    /// Probability of keeping bin i (else take `alias[i]`).
    pub q: Vec<f32>,
    pub alias: Vec<u32>,
    /// The exact PMF the table samples (all 0 for an empty distribution).
    pub pmf: Vec<f32>,
}

impl AliasTable {
    /// Table for weights `w` (non-negative). All-zero weights give an empty
    /// distribution: every outcome has PMF 0 (its samples fail).
    pub fn new(w: &[f64]) -> AliasTable {
        let n = w.len();
        let total: f64 = w.iter().filter(|x| x.is_finite() && **x > 0.0).sum();
        if n == 0 || total <= 0.0 {
            return AliasTable { q: vec![1.0; n], alias: (0..n as u32).collect(), pmf: vec![0.0; n] };
        }
        let pmf: Vec<f64> = w.iter().map(|x| if x.is_finite() && *x > 0.0 { x / total } else { 0.0 }).collect();
        let mut scaled: Vec<f64> = pmf.iter().map(|p| p * n as f64).collect();
        let mut q = vec![1.0f64; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(s), Some(&l)) = (small.pop(), large.last()) {
            q[s] = scaled[s];
            alias[s] = l as u32;
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // Leftovers are 1 up to rounding.
        AliasTable { q: q.iter().map(|&x| x as f32).collect(), alias, pmf: pmf.iter().map(|&x| x as f32).collect() }
    }

    /// Sample with one uniform number in [0,1).
    pub fn sample(&self, u: f32) -> usize {
        let n = self.q.len();
        let x = u * n as f32;
        let i = (x as usize).min(n - 1);
        let f = x - i as f32;
        if f < self.q[i] { i } else { self.alias[i] as usize }
    }

    pub fn len(&self) -> usize {
        self.q.len()
    }
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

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
    /// Per scene triangle: its emitter (u32::MAX for non-emitters).
    pub of_triangle: Vec<u32>,
    /// Per scene triangle: its PMF inside its emitter (0 for non-emitters).
    pub pmf_in_emitter: Vec<f32>,
}

pub const NO_EMITTER: u32 = u32::MAX;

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
            let mut e = m.emissive;
            if let Some(ti) = m.emissive_tex {
                let mt = *mean_tex[ti as usize].get_or_insert_with(|| textures[ti as usize].mean().truncate());
                // Mean of the texture and its value at the centroid: positive
                // wherever the texture is not black on average.
                let c = textures[ti as usize].sample(interpolate_uv(t, Vec2::splat(1.0 / 3.0))).truncate();
                e = 0.5 * m.emissive * mt + 0.5 * m.emissive * c;
            }
            let lum = 0.2126 * e.x + 0.7152 * e.y + 0.0722 * e.z;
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
        let mut of_triangle = vec![NO_EMITTER; tris.len()];
        let mut pmf_in_emitter = vec![0.0; tris.len()];
        let list = groups
            .into_iter()
            .enumerate()
            .map(|(e, (_, members))| {
                let w: Vec<f64> = members.iter().map(|m| m.1).collect();
                let table = AliasTable::new(&w);
                for (k, (t, _)) in members.iter().enumerate() {
                    of_triangle[*t as usize] = e as u32;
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

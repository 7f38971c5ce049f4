//! Emissive triangles and the power-proportional selection table used by the
//! `light` technique (Walker's alias method: O(1) sampling, exact PMF).

use super::{interpolate_uv, Material, Texture, Triangle};
use glam::{Vec2, Vec3};

/// Walker/Vose alias table over `n` outcomes.
#[derive(Clone, Debug, Default)]
pub struct AliasTable {
    /// Probability of keeping bin i (else take `alias[i]`).
    pub q: Vec<f32>,
    pub alias: Vec<u32>,
    /// The exact PMF the table samples.
    pub pmf: Vec<f32>,
}

impl AliasTable {
    /// Table for weights `w` (non-negative, not all zero).
    pub fn new(w: &[f64]) -> AliasTable {
        let n = w.len();
        let total: f64 = w.iter().sum();
        let pmf: Vec<f64> = w.iter().map(|x| x / total).collect();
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
        AliasTable {
            q: q.iter().map(|&x| x as f32).collect(),
            alias,
            pmf: pmf.iter().map(|&x| x as f32).collect(),
        }
    }

    /// Sample with one uniform number in [0,1).
    pub fn sample(&self, u: f32) -> usize {
        let n = self.q.len();
        let x = u * n as f32;
        let i = (x as usize).min(n - 1);
        let f = x - i as f32;
        if f < self.q[i] { i } else { self.alias[i] as usize }
    }
}

/// The emissive triangles of a scene.
#[derive(Clone, Debug, Default)]
pub struct Emitters {
    /// Triangle indices of the emitters.
    pub triangles: Vec<u32>,
    /// Power-proportional selection over `triangles`.
    pub table: AliasTable,
    /// Per scene triangle: the selection PMF (0 for non-emitters).
    pub pmf_of_triangle: Vec<f32>,
}

impl Emitters {
    pub fn build(tris: &[Triangle], mats: &[Material], textures: &[Texture]) -> Emitters {
        let mut mean_tex: Vec<Option<Vec3>> = vec![None; textures.len()];
        let mut ids = Vec::new();
        let mut power = Vec::new();
        for (i, t) in tris.iter().enumerate() {
            let m = &mats[t.material as usize];
            if !m.is_emissive() {
                continue;
            }
            let mut e = m.emissive;
            if let Some(ti) = m.emissive_tex {
                let mt = *mean_tex[ti as usize].get_or_insert_with(|| textures[ti as usize].mean().truncate());
                e *= mt;
                // Respect strong spatial variation a little: the centroid value.
                let c = textures[ti as usize].sample(interpolate_uv(t, Vec2::splat(1.0 / 3.0))).truncate();
                e = 0.5 * e + 0.5 * m.emissive * c;
            }
            let lum = 0.2126 * e.x + 0.7152 * e.y + 0.0722 * e.z;
            let sides = if m.double_sided { 2.0 } else { 1.0 };
            let p = lum as f64 * t.area() as f64 * sides * std::f64::consts::PI;
            if p > 0.0 && p.is_finite() {
                ids.push(i as u32);
                power.push(p);
            }
        }
        if ids.is_empty() {
            return Emitters { pmf_of_triangle: vec![0.0; tris.len()], ..Default::default() };
        }
        let table = AliasTable::new(&power);
        let mut pmf_of_triangle = vec![0.0; tris.len()];
        for (k, &i) in ids.iter().enumerate() {
            pmf_of_triangle[i as usize] = table.pmf[k];
        }
        Emitters { triangles: ids, table, pmf_of_triangle }
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }
    pub fn len(&self) -> usize {
        self.triangles.len()
    }
}

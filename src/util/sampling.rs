//! Sampling warps and discrete distributions: uniform points on triangles,
//! uniform directions in spherical triangles (Arvo 1995), solid angles, and
//! Walker's alias method. f64 references of `shaders/light.wgsl`'s warps.

use glam::{DVec2, DVec3};

/// Uniform barycentrics from two uniforms (square-root parameterisation).
pub fn uniform_triangle(u1: f64, u2: f64) -> DVec2 {
    let su = u1.sqrt();
    DVec2::new(su * (1.0 - u2), su * u2)
}

/// Solid angle of triangle (p0, p1, p2) seen from x (Van Oosterom & Strackee).
pub fn solid_angle(x: DVec3, p: [DVec3; 3]) -> f64 {
    let a = (p[0] - x).normalize();
    let b = (p[1] - x).normalize();
    let c = (p[2] - x).normalize();
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// Uniform direction in the spherical triangle (a, b, c) (unit vectors),
/// Arvo 1995 in pbrt-v4's formulation.
pub fn sample_spherical_triangle(a: DVec3, b: DVec3, c: DVec3, u: [f64; 2]) -> Option<DVec3> {
    let (nab, nbc, nca) = (a.cross(b), b.cross(c), c.cross(a));
    if nab.length_squared() == 0.0 || nbc.length_squared() == 0.0 || nca.length_squared() == 0.0 {
        return None;
    }
    let (nab, nbc, nca) = (nab.normalize(), nbc.normalize(), nca.normalize());
    let angle = |v: DVec3, w: DVec3| v.dot(w).clamp(-1.0, 1.0).acos();
    let alpha = angle(nab, -nca);
    let beta = angle(nbc, -nab);
    let gamma = angle(nca, -nbc);
    let a_pi = alpha + beta + gamma;
    let ap_pi = std::f64::consts::PI + u[0] * (a_pi - std::f64::consts::PI);
    let (sin_a, cos_a) = alpha.sin_cos();
    let sin_phi = ap_pi.sin() * cos_a - ap_pi.cos() * sin_a;
    let cos_phi = ap_pi.cos() * cos_a + ap_pi.sin() * sin_a;
    let k1 = cos_phi + cos_a;
    let k2 = sin_phi - sin_a * a.dot(b);
    let cos_bp = ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_a) / ((k2 * sin_phi + k1 * cos_phi) * sin_a)).clamp(-1.0, 1.0);
    let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
    let gs = |v: DVec3, w: DVec3| (v - w * v.dot(w)).normalize_or_zero();
    let cp = a * cos_bp + gs(c, a) * sin_bp;
    let cos_t = 1.0 - u[1] * (1.0 - cp.dot(b));
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let w = b * cos_t + gs(cp, b) * sin_t;
    if w.is_finite() && w != DVec3::ZERO {
        Some(w.normalize())
    } else {
        None
    }
}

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
        if f < self.q[i] {
            i
        } else {
            self.alias[i] as usize
        }
    }

    pub fn len(&self) -> usize {
        self.q.len()
    }
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

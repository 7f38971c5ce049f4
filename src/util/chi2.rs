//! Chi-square goodness of fit of a direction sampler against its density,
//! as Mitsuba 3's `chi2` tests do: directions binned on the sphere in
//! cells of equal θ and φ extent, each cell's expected count from the
//! density integrated over it (a midpoint grid in θ and φ, refined until it
//! settles: a glossy lobe at grazing incidence is a fraction of a degree
//! wide in φ), failed samples a
//! cell of their own (expected: the mass the density lacks), cells expecting
//! fewer than 5 samples pooled, and the p-value of Pearson's statistic
//! from the regularised upper incomplete gamma function.

use glam::DVec3;
use std::f64::consts::PI;

/// The outcome of one test.
#[derive(Clone, Debug)]
pub struct Chi2 {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// ∫ pdf over the sphere (≤ 1: failed samples are the rest).
    pub pdf_mass: f64,
    /// Failed samples drawn.
    pub failed: f64,
    /// Samples drawn.
    pub samples: u32,
}

impl Chi2 {
    /// The failed samples' share is the mass the density lacks, within
    /// `tol` (the density's quadrature error) and 4 σ of the binomial count.
    pub fn failures_agree(&self, tol: f64) -> bool {
        let (n, lost) = (self.samples as f64, 1.0 - self.pdf_mass);
        (self.failed / n - lost).abs() < tol + 4.0 * (lost.max(1e-6) / n).sqrt()
    }
}

/// Bin `samples` draws of `sample(k)` (None: a failed sample) on a
/// `theta_bins` × `phi_bins` grid of the sphere and test them against `pdf`
/// (solid angle, over the whole sphere).
pub fn test(samples: u32, theta_bins: usize, phi_bins: usize, mut sample: impl FnMut(u32) -> Option<DVec3>, pdf: impl Fn(DVec3) -> f64) -> Chi2 {
    let cells = theta_bins * phi_bins;
    let cell_of = |w: DVec3| {
        let theta = w.z.clamp(-1.0, 1.0).acos();
        let t = ((theta / PI * theta_bins as f64) as usize).min(theta_bins - 1);
        let phi = w.y.atan2(w.x).rem_euclid(2.0 * PI);
        let p = ((phi / (2.0 * PI) * phi_bins as f64) as usize).min(phi_bins - 1);
        t * phi_bins + p
    };
    let mut observed = vec![0.0f64; cells + 1];
    for k in 0..samples {
        match sample(k) {
            Some(w) if w.is_finite() && (w.length() - 1.0).abs() < 1e-6 => observed[cell_of(w)] += 1.0,
            Some(w) => panic!("sample {k} is not a unit direction: {w}"),
            None => observed[cells] += 1.0,
        }
    }
    // Expected: ∫ pdf sin θ dθ dφ over each cell by a midpoint grid, refined
    // (4× in φ, 2× in θ) until it changes by less than 5 % of the count's
    // standard deviation (its share of the statistic then < 0.25 %): lobes
    // near grazing are narrow in φ.
    let mut expected = vec![0.0f64; cells + 1];
    let (dtheta, dphi) = (PI / theta_bins as f64, 2.0 * PI / phi_bins as f64);
    let cell_mass = |t: usize, p: usize, (st_n, sp_n): (usize, usize)| {
        let mut sum = 0.0;
        for i in 0..st_n {
            let theta = dtheta * (t as f64 + (i as f64 + 0.5) / st_n as f64);
            let (st, ct) = theta.sin_cos();
            for j in 0..sp_n {
                let phi = dphi * (p as f64 + (j as f64 + 0.5) / sp_n as f64);
                sum += pdf(DVec3::new(st * phi.cos(), st * phi.sin(), ct)) * st;
            }
        }
        sum * dtheta * dphi / (st_n * sp_n) as f64
    };
    let mut mass = 0.0;
    for t in 0..theta_bins {
        for p in 0..phi_bins {
            let mut res = (16, 16);
            let mut m = cell_mass(t, p, res);
            while res.0 < 512 {
                res = (res.0 * 2, res.1 * 4);
                let finer = cell_mass(t, p, res);
                let e = finer * samples as f64;
                let done = (finer - m).abs() * samples as f64 <= 0.05 * e.max(1.0).sqrt();
                m = finer;
                if done {
                    break;
                }
            }
            mass += m;
            expected[t * phi_bins + p] = m;
        }
    }
    // The directions drawn against the density's shape (its mass scaled to
    // theirs); how many failed is `failed` against `1 − pdf_mass` (a narrow
    // lobe's mass is known to ~1e-4 only, as many failures as it lacks).
    let valid = samples as f64 - observed[cells];
    for e in &mut expected[..cells] {
        *e *= valid / mass.max(1e-300);
    }
    let failed = observed[cells];
    observed.truncate(cells);
    expected.truncate(cells);
    // Pool cells expecting fewer than 5 samples.
    let (mut stat, mut dof, mut pool_obs, mut pool_exp) = (0.0, 0usize, 0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pool_obs += o;
            pool_exp += e;
        } else {
            stat += (o - e) * (o - e) / e;
            dof += 1;
        }
    }
    if pool_exp > 0.0 {
        stat += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        dof += 1;
    } else if pool_obs > 0.0 {
        // Samples where the density says none can be.
        stat = f64::INFINITY;
    }
    let dof = dof.saturating_sub(1).max(1);
    Chi2 { statistic: stat, dof, p_value: gamma_q(dof as f64 / 2.0, stat / 2.0), pdf_mass: mass, failed, samples }
}

/// Q(a, x) = Γ(a, x) / Γ(a), the regularised upper incomplete gamma
/// function (series for x < a + 1, else Lentz's continued fraction).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    if x <= 0.0 {
        return 1.0;
    }
    let ln_front = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * ln_front.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        ln_front.exp() * h
    }
}

/// ln Γ(x), x > 0 (Lanczos, g = 7, 9 terms).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let s: f64 = C[0] + (1..9).map(|i| C[i] / (x + i as f64)).sum::<f64>();
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::rand;

    #[test]
    fn the_gamma_function_has_known_values() {
        // Q(1, x) = e^-x; Q(k + 1/2 ...) via chi-square quantiles: for 10 dof
        // the 0.05 critical value is 18.307.
        assert!((gamma_q(1.0, 2.0) - (-2.0f64).exp()).abs() < 1e-12);
        assert!((gamma_q(5.0, 18.307 / 2.0) - 0.05).abs() < 1e-4);
        // 100 dof: 5 % of the distribution lies below 77.929.
        assert!((gamma_q(50.0, 77.929 / 2.0) - 0.95).abs() < 1e-4, "{}", gamma_q(50.0, 77.929 / 2.0));
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
    }

    fn cosine(k: u32, key: u32) -> DVec3 {
        let (u, v) = (rand(key, k, 0, 0) as f64, rand(key, k, 0, 1) as f64);
        let r = u.sqrt();
        let phi = 2.0 * PI * v;
        DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u).max(0.0).sqrt())
    }

    /// Cosine sampling passes against its density and fails against the
    /// uniform hemisphere's; a sampler that loses half its samples has as
    /// many failures as half the density lacks.
    #[test]
    fn accepts_a_right_density_and_rejects_a_wrong_one() {
        let cos = |w: DVec3| w.z.max(0.0) / PI;
        let good = test(100_000, 10, 20, |k| Some(cosine(k, 3)), cos);
        assert!(good.p_value > 1e-3, "{good:?}");
        assert!((good.pdf_mass - 1.0).abs() < 1e-3);
        let bad = test(100_000, 10, 20, |k| Some(cosine(k, 3)), |w| if w.z > 0.0 { 0.5 / PI } else { 0.0 });
        assert!(bad.p_value < 1e-12, "{bad:?}");
        let half = test(100_000, 10, 20, |k| k.is_multiple_of(2).then(|| cosine(k, 5)), |w| 0.5 * cos(w));
        assert!(half.p_value > 1e-3 && half.failed == 50_000.0 && (half.pdf_mass - 0.5).abs() < 1e-3 && half.failures_agree(1e-3), "{half:?}");
        let wrong = Chi2 { failed: 40_000.0, ..half.clone() };
        assert!(!wrong.failures_agree(1e-3), "{wrong:?}");
    }
}

//! An environment map: radiance arriving from infinitely far away, from an
//! equirectangular linear-RGB image (`.exr` or `.hdr`), and the density that
//! importance-samples it.
//!
//! Convention (Mitsuba 3's `envmap` with an identity transform): glTF's
//! world, +Y up. A direction d toward the environment, in the map's frame,
//! has u = atan2(d.x, −d.z) / 2π mod 1 and v = acos(d.y) / π; row 0 of the
//! image is +Y. Radiance is bilinear between texel centres, wrapping in u and
//! clamped in v. `rotation` turns the map about +Y (right-handed): the world
//! direction d sees the map at R(−rotation) d.
//!
//! Sampling: a texel with probability ∝ sin θ_centre × the largest luminance
//! of its 3 × 3 neighbourhood (the bilinear radiance anywhere in a texel is a
//! convex combination of those texels, so every direction of non-zero
//! radiance has non-zero density), then a point uniform in the texel's (u, v)
//! rectangle. Since dω = 2π² sin θ du dv, the density per solid angle is
//! p(ω) = pmf(texel) · W · H / (2π² sin θ). The texel is drawn by inverting
//! a row CDF, then that row's column CDF (f32 tables, searched identically in
//! WGSL): each inversion chooses among at most 8192 bins with a 24-bit
//! uniform, so no bin's probability is off by more than 2⁻²⁴ (one table over
//! a million texels would leave bins unequal by up to ~6 %).

use crate::util::color::luminance;
use crate::util::image::{read_exr, read_hdr, Image};
use anyhow::{bail, Result};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use std::path::Path;

#[derive(Clone, Debug)]
pub struct Environment {
    pub width: u32,
    pub height: u32,
    /// Radiance per texel (strength applied), row-major, row 0 = +Y.
    pub texels: Vec<Vec3>,
    /// Rotation about +Y in radians.
    pub rotation: f32,
    /// pmf of each texel under the sampling density (row-major).
    pub pmf: Vec<f32>,
    /// CDF over rows, H + 1 entries from 0 to 1.
    pub row_cdf: Vec<f32>,
    /// Per row its CDF over columns, W + 1 entries from 0 to 1 (rows of zero
    /// weight keep a uniform one: they are never chosen).
    pub col_cdf: Vec<f32>,
}

/// The largest index k < n with cdf[k] ≤ u (cdf[0] = 0 ≤ u < cdf[n] = 1),
/// by the same bisection as shaders/env.wgsl.
pub fn invert_cdf(cdf: &[f32], n: usize, u: f32) -> usize {
    let (mut lo, mut hi) = (0usize, n);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if cdf[mid] <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// A CDF of `w` in f32 from 0 to exactly 1 (uniform when all are 0).
fn cdf_of(w: &[f64]) -> Vec<f32> {
    let total: f64 = w.iter().sum();
    let mut out = Vec::with_capacity(w.len() + 1);
    let mut acc = 0.0;
    out.push(0.0);
    for (k, x) in w.iter().enumerate() {
        acc += x;
        out.push(if total > 0.0 { (acc / total) as f32 } else { (k + 1) as f32 / w.len() as f32 });
    }
    *out.last_mut().unwrap() = 1.0;
    out
}

impl Environment {
    /// Read `path` (`.exr` or `.hdr`). Non-finite and negative texel
    /// components become 0, with a warning (the second value); a map that is
    /// then black, a non-image or an unreadable file is an error.
    pub fn load(path: &Path, strength: f32, rotation_deg: f32) -> Result<(Environment, Option<String>)> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if path.is_dir() {
            bail!("environment map {} is a directory, not an image file", path.display());
        }
        if !path.exists() {
            bail!("environment map {} does not exist", path.display());
        }
        if !path.is_file() {
            bail!("environment map {} is not a regular file", path.display());
        }
        let img = match ext.as_str() {
            "exr" => read_exr(path)?,
            "hdr" => read_hdr(path)?,
            _ => bail!("environment map {}: expected an .exr or .hdr file", path.display()),
        };
        Environment::from_image(&img, strength, rotation_deg).map_err(|e| anyhow::anyhow!("environment map {}: {e}", path.display()))
    }

    /// The built-in light of a scene without lights of its own
    /// (`Scene::has_lights`) when no map is given: uniform white, radiance
    /// `strength`.
    pub fn uniform_white(strength: f32, rotation_deg: f32) -> Result<Environment> {
        let (w, h) = (32, 16);
        let img = Image { width: w, height: h, pixels: vec![[1.0; 3]; (w * h) as usize] };
        Ok(Environment::from_image(&img, strength, rotation_deg)?.0)
    }

    /// The environment of an image (see `load` for what is refused).
    pub fn from_image(img: &Image, strength: f32, rotation_deg: f32) -> Result<(Environment, Option<String>)> {
        if !(strength.is_finite() && strength >= 0.0) {
            bail!("--env-strength {strength} is not a finite number ≥ 0");
        }
        if !rotation_deg.is_finite() {
            bail!("--env-rotation {rotation_deg} is not finite");
        }
        let (w, h) = (img.width, img.height);
        if w == 0 || h == 0 || img.pixels.len() != (w * h) as usize {
            bail!("empty image");
        }
        let mut bad = 0usize;
        let texels: Vec<Vec3> = img
            .pixels
            .iter()
            .map(|p| {
                let c = Vec3::from(*p);
                if c.is_finite() && c.min_element() >= 0.0 {
                    c * strength
                } else {
                    bad += 1;
                    Vec3::from(p.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 })) * strength
                }
            })
            .collect();
        if !texels.iter().any(|t| luminance(*t) > 0.0) {
            bail!("every texel is black (or --env-strength is 0): use --env none for no environment");
        }
        let warning = (bad > 0).then(|| format!("environment map: {bad} texels with NaN, infinite or negative components set to 0"));
        let lum: Vec<f32> = texels.iter().map(|t| luminance(*t).max(0.0)).collect();
        let mut weights = vec![0f64; lum.len()];
        for j in 0..h as i64 {
            let sin = (PI * (j as f64 + 0.5) / h as f64).sin();
            for i in 0..w as i64 {
                let mut m = 0f32;
                for dj in -1..=1 {
                    let jj = (j + dj).clamp(0, h as i64 - 1);
                    for di in -1..=1 {
                        let ii = (i + di).rem_euclid(w as i64);
                        m = m.max(lum[(jj * w as i64 + ii) as usize]);
                    }
                }
                weights[(j * w as i64 + i) as usize] = sin * m as f64;
            }
        }
        if w > 8192 || h > 8192 {
            bail!("{w}×{h} texels: at most 8192 per side");
        }
        let total: f64 = weights.iter().sum();
        let pmf = weights.iter().map(|x| (x / total) as f32).collect();
        let rows: Vec<f64> = weights.chunks(w as usize).map(|r| r.iter().sum()).collect();
        let row_cdf = cdf_of(&rows);
        let col_cdf = weights.chunks(w as usize).flat_map(cdf_of).collect();
        let env = Environment { width: w, height: h, texels, rotation: rotation_deg.to_radians(), pmf, row_cdf, col_cdf };
        Ok((env, warning))
    }

    fn texel(&self, i: i64, j: i64) -> Vec3 {
        let i = i.rem_euclid(self.width as i64);
        let j = j.clamp(0, self.height as i64 - 1);
        self.texels[(j * self.width as i64 + i) as usize]
    }

    /// World direction → the map's frame (R(−rotation) d).
    fn to_map(&self, d: DVec3) -> DVec3 {
        let (s, c) = (-(self.rotation as f64)).sin_cos();
        DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// The map's frame → world direction (R(rotation) d).
    fn to_world(&self, d: DVec3) -> DVec3 {
        let (s, c) = (self.rotation as f64).sin_cos();
        DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// (u, v) of a world direction (not necessarily unit).
    pub fn uv(&self, d: DVec3) -> (f64, f64) {
        let m = self.to_map(d.normalize());
        let u = (m.x.atan2(-m.z) / (2.0 * PI)).rem_euclid(1.0);
        let v = m.y.clamp(-1.0, 1.0).acos() / PI;
        (u, v)
    }

    /// Radiance arriving from world direction d.
    pub fn radiance(&self, d: DVec3) -> Vec3 {
        let (u, v) = self.uv(d);
        let x = u * self.width as f64 - 0.5;
        let y = v * self.height as f64 - 0.5;
        let (i, j) = (x.floor() as i64, y.floor() as i64);
        let (fx, fy) = ((x - i as f64) as f32, (y - j as f64) as f32);
        let top = self.texel(i, j) * (1.0 - fx) + self.texel(i + 1, j) * fx;
        let bottom = self.texel(i, j + 1) * (1.0 - fx) + self.texel(i + 1, j + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// A world direction with its density per solid angle, from a technique
    /// sample's four uniforms: the row, the column, the point in the texel.
    pub fn sample(&self, u: [f32; 4]) -> Option<(DVec3, f64)> {
        let (w, h) = (self.width as usize, self.height as usize);
        let j = invert_cdf(&self.row_cdf, h, u[0]);
        let i = invert_cdf(&self.col_cdf[j * (w + 1)..], w, u[1]);
        let pmf = self.pmf[j * w + i] as f64;
        if pmf <= 0.0 {
            return None;
        }
        let uu = (i as f64 + u[2] as f64) / w as f64;
        let vv = (j as f64 + u[3] as f64) / h as f64;
        let (theta, phi) = (PI * vv, 2.0 * PI * uu);
        let sin = theta.sin();
        if sin <= 0.0 {
            return None;
        }
        let m = DVec3::new(sin * phi.sin(), theta.cos(), -sin * phi.cos());
        Some((self.to_world(m), pmf * (w * h) as f64 / (2.0 * PI * PI * sin)))
    }

    /// One line on the map for `omis info`.
    pub fn summary(env: Option<&Environment>) -> String {
        match env {
            Some(e) => format!(
                "environment: {}x{} texels, mean radiance {:.4}, rotation {:.1}°",
                e.width,
                e.height,
                e.texels.iter().map(|t| luminance(*t) as f64).sum::<f64>() / e.texels.len() as f64,
                e.rotation.to_degrees()
            ),
            None => "environment: none".to_string(),
        }
    }

    /// The map as the GPU reads it (shaders/env.wgsl): (W, H, cos ρ, sin ρ),
    /// then per texel (r, g, b, pmf), row-major, then its CDFs four floats
    /// per vec4: over rows (H + 1), then per row over columns (W + 1 each).
    /// One zero vec4 without a map.
    pub fn records(env: Option<&Environment>) -> Vec<[f32; 4]> {
        let Some(e) = env else { return vec![[0.0; 4]] };
        let mut r = vec![[e.width as f32, e.height as f32, e.rotation.cos(), e.rotation.sin()]];
        r.extend(e.texels.iter().zip(&e.pmf).map(|(t, p)| [t.x, t.y, t.z, *p]));
        let cdf: Vec<f32> = e.row_cdf.iter().chain(&e.col_cdf).copied().collect();
        r.extend(cdf.chunks(4).map(|c| std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0))));
        r
    }

    /// The density per solid angle of `sample` toward world direction d.
    pub fn pdf(&self, d: DVec3) -> f64 {
        let (u, v) = self.uv(d);
        let (w, h) = (self.width as usize, self.height as usize);
        let i = ((u * w as f64) as usize).min(w - 1);
        let j = ((v * h as f64) as usize).min(h - 1);
        let sin = (PI * v).sin();
        if sin <= 0.0 {
            return 0.0;
        }
        self.pmf[j * w + i] as f64 * (w * h) as f64 / (2.0 * PI * PI * sin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sky with a bright sun texel, 32 × 16.
    fn sky(rotation: f32) -> Environment {
        let (w, h) = (32u32, 16u32);
        let pixels = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                if (i, j) == (5, 3) {
                    [500.0, 450.0, 400.0]
                } else {
                    let t = 1.0 - j as f32 / h as f32;
                    [0.2 + 0.3 * t, 0.3 + 0.4 * t, 0.6 + 0.4 * t]
                }
            })
            .collect();
        Environment::from_image(&Image { width: w, height: h, pixels }, 1.0, rotation).unwrap().0
    }

    fn uniforms(n: usize) -> impl Iterator<Item = [f32; 4]> {
        (0..n as u32).map(|k| std::array::from_fn(|d| crate::util::rng::rand(7, k, 0, d as u32)))
    }

    #[test]
    fn the_convention_is_mitsubas() {
        let e = sky(0.0);
        // −Z is u = 0 (the image's left edge), +X is u = 1/4, +Y is v = 0.
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs().min(1.0 - (a.0 - b.0).abs()) < 1e-6 && (a.1 - b.1).abs() < 1e-6;
        assert!(close(e.uv(DVec3::new(0.0, 0.0, -1.0)), (0.0, 0.5)));
        assert!(close(e.uv(DVec3::new(1.0, 0.0, 0.0)), (0.25, 0.5)));
        assert!(close(e.uv(DVec3::new(0.0, 0.0, 1.0)), (0.5, 0.5)));
        assert!(e.uv(DVec3::Y).1.abs() < 1e-9 && (e.uv(-DVec3::Y).1 - 1.0).abs() < 1e-9);
        // 90° about +Y carries the map's −Z to the world's −X.
        let r = sky(90.0);
        assert!(close(r.uv(DVec3::new(-1.0, 0.0, 0.0)), (0.0, 0.5)), "{:?}", r.uv(DVec3::new(-1.0, 0.0, 0.0)));
        // At a texel centre the bilinear radiance is the texel.
        let centre = |i: f64, j: f64| {
            let (u, v) = ((i + 0.5) / 32.0, (j + 0.5) / 16.0);
            let (t, p) = (PI * v, 2.0 * PI * u);
            DVec3::new(t.sin() * p.sin(), t.cos(), -t.sin() * p.cos())
        };
        assert!((e.radiance(centre(5.0, 3.0)) - Vec3::new(500.0, 450.0, 400.0)).length() < 1e-2);
        // Halfway between two texel centres in u: their mean, also across the seam.
        let mid = e.radiance(centre(31.5, 8.0));
        assert!((mid - (e.texel(31, 8) + e.texel(0, 8)) * 0.5).length() < 1e-4);
    }

    #[test]
    fn samples_and_pdf_agree_and_integrate() {
        for rot in [0.0, 37.0] {
            let e = sky(rot);
            let n = 200_000;
            // E[L / p] over the sampling density = ∫ L dω (estimated below
            // by a uniform-sphere estimate too); E[1/p · 1] = 4π.
            let (mut inv, mut lum) = (0.0, 0.0);
            for u in uniforms(n) {
                let (d, p) = e.sample(u).unwrap();
                assert!((d.length() - 1.0).abs() < 1e-9);
                let q = e.pdf(d);
                assert!((q - p).abs() <= 1e-6 * p, "sample pdf {p} against pdf() {q}");
                inv += 1.0 / p;
                lum += luminance(e.radiance(d)) as f64 / p;
            }
            let (inv, lum) = (inv / n as f64, lum / n as f64);
            assert!((inv - 4.0 * PI).abs() < 0.05 * 4.0 * PI, "∫ dω = {inv}");
            // ∫ L dω = ∫∫ L 2π² sin(πv) du dv by the midpoint rule on a fine grid.
            let (gu, gv) = (1024, 512);
            let mut uni = 0.0;
            for b in 0..gv {
                let v = (b as f64 + 0.5) / gv as f64;
                for a in 0..gu {
                    let u = (a as f64 + 0.5) / gu as f64;
                    let (t, p) = (PI * v, 2.0 * PI * u);
                    let m = DVec3::new(t.sin() * p.sin(), t.cos(), -t.sin() * p.cos());
                    uni += luminance(e.radiance(e.to_world(m))) as f64 * 2.0 * PI * PI * t.sin();
                }
            }
            let uni = uni / (gu * gv) as f64;
            assert!((lum - uni).abs() < 0.02 * uni, "importance {lum} against quadrature {uni}");
        }
    }

    #[test]
    fn bad_maps_are_refused_or_cleaned() {
        let img = |p: Vec<[f32; 3]>| Image { width: 2, height: 2, pixels: p };
        let e = Environment::from_image(&img(vec![[0.0; 3]; 4]), 1.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("black"), "{e}");
        let (env, w) = Environment::from_image(&img(vec![[f32::NAN, 1.0, 1.0], [-1.0, 2.0, 2.0], [f32::INFINITY, 0.0, 0.0], [1.0; 3]]), 2.0, 0.0).unwrap();
        assert!(w.unwrap().contains("3 texels"));
        assert!(env.texels.iter().all(|t| t.is_finite() && t.min_element() >= 0.0));
        assert_eq!(env.texels[3], Vec3::splat(2.0));
        assert!(Environment::from_image(&img(vec![[1.0; 3]; 4]), -1.0, 0.0).is_err());
        assert!(Environment::from_image(&img(vec![[1.0; 3]; 4]), 1.0, f32::NAN).is_err());
        let missing = Environment::load(Path::new("/nonexistent/sky.exr"), 1.0, 0.0).unwrap_err().to_string();
        assert!(missing.contains("does not exist") && !missing.contains('\n'));
        let dir = std::env::temp_dir().join(format!("omis-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let junk = dir.join("junk.hdr");
        std::fs::write(&junk, b"not an image").unwrap();
        let e = Environment::load(&junk, 1.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("cannot read") && !e.contains('\n'), "{e}");
        let png = dir.join("sky.png");
        std::fs::write(&png, b"x").unwrap();
        assert!(Environment::load(&png, 1.0, 0.0).unwrap_err().to_string().contains(".exr or .hdr"));
    }
}

//! Textures as 8-bit RGBA texels, sampled bilinearly with repeat wrapping.
//! The same lookup runs in WGSL (`shaders/texture.wgsl`).

use glam::{Vec2, Vec4};

#[derive(Clone, Debug)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, first row = v = 0.
    pub texels: Vec<[u8; 4]>,
    /// Colour data (base colour, emission) is sRGB-encoded; data maps are linear.
    pub srgb: bool,
}

pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

impl Texture {
    fn texel(&self, x: i64, y: i64) -> Vec4 {
        let w = self.width as i64;
        let h = self.height as i64;
        let t = self.texels[(y.rem_euclid(h) * w + x.rem_euclid(w)) as usize];
        let f = |v: u8| v as f32 / 255.0;
        let mut c = Vec4::new(f(t[0]), f(t[1]), f(t[2]), f(t[3]));
        if self.srgb {
            c = Vec4::new(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z), c.w);
        }
        c
    }

    /// Bilinear lookup at texture coordinate `uv` (linear values).
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let (xi, yi) = (x0 as i64, y0 as i64);
        let a = self.texel(xi, yi).lerp(self.texel(xi + 1, yi), fx);
        let b = self.texel(xi, yi + 1).lerp(self.texel(xi + 1, yi + 1), fx);
        a.lerp(b, fy)
    }

    /// Mean of `sample` over the triangle `uv` of texture space: the
    /// midpoint rule on its n² congruent sub-triangles, n so that each covers
    /// at most about one texel (n ∈ [2, 64]).
    pub fn mean_over(&self, uv: [Vec2; 3]) -> Vec4 {
        let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let texels = 0.5 * d1.perp_dot(d2).abs() * self.width as f32 * self.height as f32;
        let n = (texels.sqrt().ceil() as u32).clamp(2, 64);
        let mut s = Vec4::ZERO;
        let at = |b1: f32, b2: f32| self.sample(uv[0] + d1 * b1 + d2 * b2);
        for i in 0..n {
            for j in 0..n - i {
                s += at((i as f32 + 1.0 / 3.0) / n as f32, (j as f32 + 1.0 / 3.0) / n as f32);
                if i + j + 1 < n {
                    s += at((i as f32 + 2.0 / 3.0) / n as f32, (j as f32 + 2.0 / 3.0) / n as f32);
                }
            }
        }
        s / (n * n) as f32
    }

    /// Mean linear value.
    pub fn mean(&self) -> Vec4 {
        let mut s = Vec4::ZERO;
        for y in 0..self.height as i64 {
            for x in 0..self.width as i64 {
                s += self.texel(x, y);
            }
        }
        s / (self.width as f32 * self.height as f32).max(1.0)
    }
}

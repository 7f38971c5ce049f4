//! Colour: luminance of linear Rec. 709 RGB (`shaders/bsdf.wgsl` has the same
//! `luminance`) and the false-colour maps of error and signed images.

use glam::{DVec3, Vec3};

/// Rec. 709 / sRGB luminance weights of linear R, G, B.
pub const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// Luminance of linear RGB.
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Luminance of linear RGB in f64.
pub fn luminance_f64(c: DVec3) -> f64 {
    LUMINANCE[0] * c.x + LUMINANCE[1] * c.y + LUMINANCE[2] * c.z
}

/// Inferno-like colour map, t in [0, 1].
pub fn colour_map(t: f64) -> [u8; 3] {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [0.0, 0.0, 4.0]),
        (0.2, [40.0, 11.0, 84.0]),
        (0.4, [101.0, 21.0, 110.0]),
        (0.6, [188.0, 55.0, 84.0]),
        (0.8, [249.0, 142.0, 9.0]),
        (1.0, [252.0, 255.0, 164.0]),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let i = STOPS.iter().position(|s| s.0 >= t).unwrap_or(STOPS.len() - 1).max(1);
    let (a, b) = (STOPS[i - 1], STOPS[i]);
    let u = (t - a.0) / (b.0 - a.0);
    std::array::from_fn(|c| (a.1[c] + u * (b.1[c] - a.1[c])).round() as u8)
}

/// Blue (−) – white (0) – red (+) for v / range in [−1, 1].
pub fn diverging(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(-1.0, 1.0) } else { 0.0 };
    let (lo, mid, hi) = ([59.0, 76.0, 192.0], [245.0, 245.0, 245.0], [180.0, 4.0, 38.0]);
    let (a, b, u) = if t < 0.0 { (mid, lo, -t) } else { (mid, hi, t) };
    std::array::from_fn(|c| (a[c] + u * (b[c] - a[c])).round() as u8)
}

#[cfg(test)]
mod tests {
    #[test]
    fn f32_weights_are_the_f64_weights_rounded() {
        let w = super::luminance(glam::Vec3::X) as f64;
        assert_eq!(
            (w, super::luminance(glam::Vec3::Y) as f64, super::luminance(glam::Vec3::Z) as f64),
            (super::LUMINANCE[0] as f32 as f64, super::LUMINANCE[1] as f32 as f64, super::LUMINANCE[2] as f32 as f64)
        );
    }

    #[test]
    fn colour_map_ends_and_monotone_brightness() {
        assert_eq!(super::colour_map(0.0), [0, 0, 4]);
        assert_eq!(super::colour_map(1.0), [252, 255, 164]);
        assert_eq!(super::colour_map(f64::NAN), [252, 255, 164]);
        let lum = |c: [u8; 3]| c[0] as u32 * 3 + c[1] as u32 * 6 + c[2] as u32;
        for k in 0..20 {
            assert!(lum(super::colour_map(k as f64 / 20.0)) <= lum(super::colour_map((k + 1) as f64 / 20.0)));
        }
    }
}

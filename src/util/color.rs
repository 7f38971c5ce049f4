//! Colour: luminance of linear Rec. 709 RGB (`shaders/bsdf.wgsl` has the same `luminance`).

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
}

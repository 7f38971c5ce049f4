//! Punctual lights (glTF `KHR_lights_punctual`): point, spot and
//! directional, light from a point or a single direction.
//!
//! Units are radiometric: `intensity` (colour × the glTF intensity) is
//! radiant intensity in W/sr for point and spot lights and irradiance in
//! W/m² (measured perpendicular to the light) for directional ones; no
//! photometric factor (683 lm/W) is applied. The irradiance a point light
//! gives at x, perpendicular to the direction of arrival, is
//!   E = I · window(d) · cone(cd) / d²,
//! with the spec's range window `window(d) = clamp(1 − (d / range)⁴, 0, 1)`
//! (1 without a range) and the spot cone's smooth falloff
//!   cone = clamp(cd · scale + offset, 0, 1)²,
//!   scale = 1 / max(0.001, cos inner − cos outer), offset = −cos outer · scale,
//! where cd is the cosine between the spot's axis and the direction from the
//! light to x (a point light: cone = 1). A directional light gives E = I
//! from one direction, everywhere.
//!
//! Delta lights are reached by no other technique (BSDF sampling and area
//! light sampling have no density on a point or a single direction), so
//! each is sampled once per camera sample with a shadow ray and added
//! outside the MIS combination, like the emission the camera sees directly.

use glam::{DVec3, Vec3};

/// The shape of a punctual light's emission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PunctualKind {
    /// Light from `position` in every direction.
    Point,
    /// Light from `position` in a cone about `direction` (angles in radians,
    /// 0 ≤ inner < outer ≤ π/2).
    Spot { inner_cone: f32, outer_cone: f32 },
    /// Light travelling along `direction` from infinitely far away.
    Directional,
}

/// A punctual light in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct PunctualLight {
    pub kind: PunctualKind,
    /// World position (point and spot lights).
    pub position: Vec3,
    /// Unit direction the light travels (spot axis; the node's −Z).
    pub direction: Vec3,
    /// Colour × intensity: W/sr (point, spot) or W/m² (directional).
    pub intensity: Vec3,
    /// Distance beyond which the light has no effect (`None`: unbounded).
    pub range: Option<f32>,
}

/// The lights as the GPU reads them (shaders/punctual.wgsl): (count, -, -,
/// -), then per light (position, directional 0/1), (direction of travel,
/// range or 0), (intensity RGB, 0), (cone scale, cone offset, 0, 0).
pub fn records(lights: &[PunctualLight]) -> Vec<[f32; 4]> {
    let mut r = vec![[lights.len() as f32, 0.0, 0.0, 0.0]];
    for l in lights {
        let (scale, offset) = l.cone_scale_offset();
        let directional = (l.kind == PunctualKind::Directional) as u32 as f32;
        r.push([l.position.x, l.position.y, l.position.z, directional]);
        r.push([l.direction.x, l.direction.y, l.direction.z, l.range.unwrap_or(0.0)]);
        r.push([l.intensity.x, l.intensity.y, l.intensity.z, 0.0]);
        r.push([scale, offset, 0.0, 0.0]);
    }
    r
}

/// One line on the lights for `omis info`.
pub fn summary(lights: &[PunctualLight]) -> String {
    let counts: Vec<String> =
        ["point", "spot", "directional"].iter().map(|k| format!("{} {k}", lights.iter().filter(|l| l.kind_name() == *k).count())).collect();
    format!("punctual lights: {} ({}; one shadow ray each per camera sample)", lights.len(), counts.join(", "))
}

/// How a punctual light reaches a point: the unit direction toward the
/// light, its distance (∞ for directional lights) and the irradiance
/// perpendicular to that direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrival {
    pub wi: DVec3,
    pub distance: f64,
    pub irradiance: DVec3,
}

impl PunctualLight {
    /// The spot cone's (scale, offset) of the spec's smooth falloff; a point
    /// light's (0, 1) makes the cone factor 1.
    pub fn cone_scale_offset(&self) -> (f32, f32) {
        match self.kind {
            PunctualKind::Spot { inner_cone, outer_cone } => {
                let scale = 1.0 / (inner_cone.cos() - outer_cone.cos()).max(0.001);
                (scale, -outer_cone.cos() * scale)
            }
            _ => (0.0, 1.0),
        }
    }

    /// The light's arrival at x (f64, the CPU reference); `None` where it
    /// gives nothing (outside the cone or the range, at the light itself).
    pub fn arrival(&self, x: DVec3) -> Option<Arrival> {
        let intensity = self.intensity.as_dvec3();
        if self.kind == PunctualKind::Directional {
            return Some(Arrival { wi: -self.direction.as_dvec3(), distance: f64::INFINITY, irradiance: intensity });
        }
        let to_light = self.position.as_dvec3() - x;
        let d2 = to_light.length_squared();
        if !(d2 > 0.0) {
            return None;
        }
        let d = d2.sqrt();
        let wi = to_light / d;
        let window = self.range.map_or(1.0, |r| (1.0 - (d / r as f64).powi(4)).clamp(0.0, 1.0));
        let (scale, offset) = self.cone_scale_offset();
        let cd = self.direction.as_dvec3().dot(-wi);
        let cone = (cd * scale as f64 + offset as f64).clamp(0.0, 1.0).powi(2);
        let e = intensity * (window * cone / d2);
        (e != DVec3::ZERO).then_some(Arrival { wi, distance: d, irradiance: e })
    }

    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            PunctualKind::Point => "point",
            PunctualKind::Spot { .. } => "spot",
            PunctualKind::Directional => "directional",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spot(inner: f32, outer: f32) -> PunctualLight {
        PunctualLight {
            kind: PunctualKind::Spot { inner_cone: inner, outer_cone: outer },
            position: Vec3::new(0.0, 2.0, 0.0),
            direction: Vec3::NEG_Y,
            intensity: Vec3::splat(8.0),
            range: None,
        }
    }

    /// Inverse square law, the spec's range window and cone falloff.
    #[test]
    fn arrival_follows_the_spec() {
        let mut p = PunctualLight { kind: PunctualKind::Point, ..spot(0.0, 1.0) };
        let a = p.arrival(DVec3::ZERO).unwrap();
        assert!((a.wi - DVec3::Y).length() < 1e-12 && (a.distance - 2.0).abs() < 1e-12);
        assert!((a.irradiance.x - 2.0).abs() < 1e-6, "8 W/sr at 2 m: 2 W/m², got {}", a.irradiance.x);
        p.range = Some(4.0);
        let w = 1.0 - (2.0f64 / 4.0).powi(4);
        assert!((p.arrival(DVec3::ZERO).unwrap().irradiance.x - 2.0 * w).abs() < 1e-6);
        p.range = Some(1.5);
        assert!(p.arrival(DVec3::ZERO).is_none(), "beyond the range");

        // Inside the inner cone: full intensity; outside the outer: nothing;
        // halfway in cosine between them: a quarter.
        let s = spot(0.3, 0.6);
        assert!((s.arrival(DVec3::ZERO).unwrap().irradiance.x - 2.0).abs() < 1e-6);
        let at_angle = |a: f64| DVec3::new(2.0 * a.tan(), 0.0, 0.0);
        assert!(s.arrival(at_angle(0.61)).is_none());
        let mid = (0.5 * (0.3f64.cos() + 0.6f64.cos())).acos();
        let e = s.arrival(at_angle(mid)).unwrap();
        let d2 = 4.0 + (2.0 * mid.tan()).powi(2);
        assert!((e.irradiance.x * d2 / 8.0 - 0.25).abs() < 1e-4, "{}", e.irradiance.x * d2 / 8.0);

        let d = PunctualLight { kind: PunctualKind::Directional, ..spot(0.0, 1.0) };
        let a = d.arrival(DVec3::new(5.0, -3.0, 1.0)).unwrap();
        assert_eq!((a.wi, a.distance, a.irradiance), (DVec3::Y, f64::INFINITY, DVec3::splat(8.0)));
    }
}

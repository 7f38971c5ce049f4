//! The set of kernel features a variant has: one bit per `features::Feature`,
//! in `features::FEATURES`' order.

use super::features::{Feature, FEATURES};
use crate::scene::Scene;
use crate::settings::Settings;

/// The set of features a kernel has (one bit per `Feature`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Features(u32);

impl Features {
    /// Every feature.
    pub const ALL: Features = Features((1 << FEATURE_COUNT) - 1);
    pub const NONE: Features = Features(0);

    pub const fn has(self, f: Feature) -> bool {
        self.0 & (1 << f as u32) != 0
    }

    /// This set with `f` on or off.
    #[must_use]
    pub const fn with(self, f: Feature, on: bool) -> Features {
        if on {
            Features(self.0 | 1 << f as u32)
        } else {
            Features(self.0 & !(1 << f as u32))
        }
    }

    /// Every feature of `other` is in this set.
    pub const fn contains(self, other: Features) -> bool {
        other.0 & !self.0 == 0
    }

    /// The features a render of `scene` with `settings` needs, nothing more.
    pub fn needed(scene: &Scene, settings: &Settings) -> Features {
        FEATURES.iter().fold(Features::NONE, |s, r| s.with(r.feature, (r.needed)(scene, settings)))
    }
}

const FEATURE_COUNT: usize = FEATURES.len();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_hold_what_is_put_in() {
        assert!(Features::ALL.has(Feature::AovSums) && !Features::NONE.has(Feature::Ggx));
        let s = Features::NONE.with(Feature::Ggx, true);
        assert!(Features::ALL.contains(s) && !s.contains(Features::ALL) && !s.with(Feature::Ggx, false).has(Feature::Ggx));
    }
}

//! The light selections, one row each: how a light technique picks the
//! emitter triangle (its point on it is `PointSampling`'s). From this table
//! come the technique list and names (`Technique::ALL`: `light-{name}` and
//! `light-{name}:solid-angle` per row), the tags, the WGSL constants and
//! the WGSL dispatch (`select_triangle`, `triangle_pmf`:
//! `gpu::wgsl_prelude`), the CPU dispatch (`Selection::sample`,
//! `Selection::pmf`), the kernel features a render needs for it and what
//! its camera training trains (`Trains`).
//!
//! Adding a selection: a `Selection` variant and its row; its WGSL module
//! `shaders/{module}.wgsl` defining `{module}_sample(sel, x, n, u) -> u32`
//! and `{module}_pmf(sel, tri, g, x, n) -> f32`, and `HAS_{MODULE}` when it
//! is a kernel feature's module (its `_none` twin says false); its CPU twin
//! `src/mis/{module}.rs`, whose functions the row's `sample` and `pmf` call
//! (the test below checks the three are there). The module is composed into
//! the sample pass from the row, or by its kernel feature's row when its
//! data is a feature (`gpu::features`: then it also has a `_none` twin).

use super::light_select::LightSelection;
use crate::scene::Scene;
use glam::DVec3;

/// How a light technique chooses the emitter triangle (WGSL `SEL_*`; the
/// number is the row of `Selection::TABLE`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Selection {
    Power = 0,
    Uniform = 1,
    Trained = 2,
    NoMax = 3,
    Bvh = 4,
    BvhTrained = 5,
}

/// What a selection reads that the camera pre-pass trains (`mis::training`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Training {
    None,
    /// The per-cell distributions over emitters (`light_select`).
    Emitters,
    /// The per-cell distributions over the light BVH's cut (`light_bvh_trained`).
    Cut,
}

/// Which trained distributions a render reads (`TechniqueSet::trains`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Trains {
    /// The per-cell distributions over emitters (light-trained, light-nomax).
    pub emitters: bool,
    /// The per-cell distributions over the light BVH's cut (light-bvh-trained).
    pub cut: bool,
}

impl Trains {
    pub const ALL: Trains = Trains { emitters: true, cut: true };
    /// These and what `t` trains.
    #[must_use]
    pub fn with(self, t: Training) -> Trains {
        match t {
            Training::None => self,
            Training::Emitters => Trains { emitters: true, ..self },
            Training::Cut => Trains { cut: true, ..self },
        }
    }
}

/// One light selection.
pub struct SelectionRow {
    pub selection: Selection,
    /// Its name after `light-`.
    pub name: &'static str,
    /// Its technique names with area and solid-angle points.
    pub technique: &'static str,
    pub solid_angle: &'static str,
    /// The WGSL constant of its number (generated into the prelude).
    pub constant: &'static str,
    /// What it reads that training trains.
    pub training: Training,
    /// The preset (`--preset`) that names the trained selection with this
    /// one beside it, if any (the paper's applications: defensive sampling
    /// with uniform, a new technique with NoMax).
    pub preset: Option<&'static str>,
    /// Its WGSL module `shaders/{module}.wgsl` and CPU twin `src/mis/{module}.rs`.
    pub module: &'static str,
    /// The module's text: composed into every sample pass unless a kernel
    /// feature's row composes it (`gpu::compose`).
    pub wgsl: &'static str,
    /// The kernel features (`gpu::features` names) a render selecting by it
    /// needs when the scene has emitters.
    pub features: &'static [&'static str],
    /// The emitter triangle picked at (x, n) from u (emitter, triangle);
    /// None when the distribution is empty. Twin of `{module}_sample`.
    pub sample: fn(&LightSelection, &Scene, DVec3, DVec3, [f32; 2]) -> Option<usize>,
    /// P(t | x, n) of emitter triangle t. Twin of `{module}_pmf`.
    pub pmf: fn(&LightSelection, &Scene, DVec3, DVec3, usize) -> f64,
    pub doc: &'static str,
}

macro_rules! row {
    ($sel:ident, $name:literal, $constant:literal, $training:ident, $preset:expr, $module:literal, $features:expr, $sample:expr, $pmf:expr, $doc:literal) => {
        SelectionRow {
            selection: Selection::$sel,
            name: $name,
            technique: concat!("light-", $name),
            solid_angle: concat!("light-", $name, ":solid-angle"),
            constant: $constant,
            training: Training::$training,
            preset: $preset,
            module: $module,
            wgsl: include_str!(concat!("../../shaders/", $module, ".wgsl")),
            features: $features,
            sample: $sample,
            pmf: $pmf,
            doc: $doc,
        }
    };
}

impl Selection {
    /// Every selection, in `Selection`'s order.
    #[rustfmt::skip]
    pub const TABLE: [SelectionRow; 6] = [
        row!(Power, "power", "SEL_POWER", None, None, "light_select", &[],
            |s, sc, _, _, u| s.sample_triangle(sc, LightSelection::POWER, u),
            |s, sc, _, _, t| s.triangle_pmf(sc, LightSelection::POWER, t),
            "∝ emitted power"),
        row!(Uniform, "uniform", "SEL_UNIFORM", None, Some("defensive"), "light_select", &[],
            |s, sc, _, _, u| s.sample_triangle(sc, LightSelection::UNIFORM, u),
            |s, sc, _, _, t| s.triangle_pmf(sc, LightSelection::UNIFORM, t),
            "uniform over emitters"),
        row!(Trained, "trained", "SEL_TRAINED", Emitters, None, "light_select", &[],
            |s, sc, x, _, u| s.sample_triangle(sc, s.trained_at(x), u),
            |s, sc, x, _, t| s.triangle_pmf(sc, s.trained_at(x), t),
            "the trained distribution over emitters of the shading point's grid cell"),
        row!(NoMax, "nomax", "SEL_NOMAX", Emitters, Some("nomax"), "light_select", &[],
            |s, sc, x, _, u| s.sample_triangle(sc, s.nomax_at(x), u),
            |s, sc, x, _, t| s.triangle_pmf(sc, s.nomax_at(x), t),
            "the cell's trained distribution without its strongest emitter"),
        row!(Bvh, "bvh", "SEL_BVH", None, None, "light_bvh", &["light-bvh"],
            |s, _, x, n, u| s.bvh.sample(x, n, u[0]).map(|(t, _)| t),
            |s, _, x, n, t| s.bvh.pmf(x, n, t),
            "a triangle by a stochastic descent of the light BVH, by each node's importance at the shading point"),
        row!(BvhTrained, "bvh-trained", "SEL_BVH_TRAINED", Cut, None, "light_bvh_trained", &["light-bvh", "light-bvh-trained"],
            |s, _, x, n, u| s.cut.sample(&s.bvh, x, n, u).map(|(t, _)| t),
            |s, _, x, n, t| s.cut.pmf(&s.bvh, x, n, t),
            "a node of a trained cut of the light BVH by the cell's distribution, then a triangle below it by the BVH's importance"),
    ];
    /// Every selection, in table order.
    pub const ALL: [Selection; Self::TABLE.len()] = {
        let mut a = [Selection::Power; Self::TABLE.len()];
        let mut i = 0;
        while i < a.len() {
            a[i] = Self::TABLE[i].selection;
            i += 1;
        }
        a
    };

    /// Its row.
    pub fn row(self) -> &'static SelectionRow {
        &Self::TABLE[self as usize]
    }

    /// The emitter triangle this selection picks at (x, n) from `u`
    /// (emitter, triangle); None when the scene has no emitters or the
    /// distribution is empty.
    pub fn sample(self, ls: &LightSelection, scene: &Scene, x: DVec3, n: DVec3, u: [f32; 2]) -> Option<usize> {
        if scene.emitters.is_empty() {
            return None;
        }
        (self.row().sample)(ls, scene, x, n, u)
    }

    /// P(t | x, n): the probability this selection picks emitter triangle `tri`.
    pub fn pmf(self, ls: &LightSelection, scene: &Scene, x: DVec3, n: DVec3, tri: usize) -> f64 {
        (self.row().pmf)(ls, scene, x, n, tri)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows in `Selection`'s order, with distinct names and constants, and
    /// each row's module in shaders/ with its two entry points and its CPU
    /// twin in src/mis/ by the same name.
    #[test]
    fn every_selection_is_its_row_its_wgsl_module_and_its_twin() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for (k, r) in Selection::TABLE.iter().enumerate() {
            assert_eq!(r.selection as usize, k, "{}", r.name);
            assert_eq!(Selection::ALL[k], r.selection);
            assert_eq!(r.constant, format!("SEL_{}", r.name.replace('-', "_").to_uppercase()));
            let wgsl = std::fs::read_to_string(root.join(format!("shaders/{}.wgsl", r.module))).unwrap_or_else(|e| panic!("{}: {e}", r.module));
            // The module and its alternatives (`_none`: its feature off; `_single`: one emitter).
            let alternatives = ["_none", "_single"].map(|a| root.join(format!("shaders/{}{a}.wgsl", r.module)));
            let texts = std::iter::once(wgsl).chain(alternatives.iter().filter_map(|p| std::fs::read_to_string(p).ok()));
            for (i, w) in texts.enumerate() {
                for f in ["sample", "pmf"] {
                    assert!(w.contains(&format!("fn {}_{f}(sel: u32", r.module)), "shaders/{}* ({i}) has no {}_{f}(sel: u32, …)", r.module, r.module);
                }
            }
            assert!(root.join(format!("src/mis/{}.rs", r.module)).is_file(), "no CPU twin src/mis/{}.rs", r.module);
        }
        let mut names: Vec<_> = Selection::TABLE.iter().map(|r| r.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Selection::TABLE.len());
    }
}

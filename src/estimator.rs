//! The per-pixel estimators, one row each (issue 46): what an estimator
//! keeps per pixel, when it solves for α, how the kernel weights a new
//! sample and where the pixel's image comes from. The renderer's schedule,
//! the read-back, the accumulator files, the per-pixel layout, the kernel
//! features and the CPU reference read these properties, never an
//! estimator's name; the WGSL constants `EST_*` and the kernel's
//! predicates (`estimator_keeps_systems`, `estimator_weights_by_last_solve`)
//! are generated from the rows (src/gpu/wgsl_prelude.rs). A method
//! (`settings::Method`) picks its estimator.

/// Which per-pixel estimator a render runs (its value is WGSL's `EST_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Estimator {
    Heuristic = 0,
    Optimal = 1,
    Progressive = 2,
}

/// When α is solved from a pixel's sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solve {
    /// Never: no systems.
    Never,
    /// Once, before each image is read (the direct estimator: α from all
    /// samples so far).
    ForImage,
    /// After every `update_step` camera samples (`Settings::update_step`),
    /// between dispatches: later samples are weighted with it.
    EveryUpdateStep,
}

/// How the kernel weights a technique sample in the pixel's estimate sum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleWeights {
    /// The method's heuristic (balance or power). The direct estimator sums
    /// only what it sees directly there (its image is the solve's).
    Heuristic,
    /// The control variate of the last solve's α (Eq. 16 per sample).
    LastSolve,
}

/// Where a pixel's image comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFrom {
    /// The estimate sum over the sample count M.
    MeanOfSamples,
    /// The solve of the systems (Eq. 16 with α from all samples), plus the
    /// emission seen directly.
    Solve,
}

/// One estimator: its names, what it keeps and when it solves.
pub struct EstimatorRow {
    pub estimator: Estimator,
    /// Its name in variant keys and `omis info`.
    pub name: &'static str,
    /// The generated WGSL constant holding its number.
    pub wgsl: &'static str,
    /// The optimal-MIS systems A, b (and their AOV blocks) are accumulated
    /// per pixel: the `optimal` kernel feature, the solve pipeline and the
    /// systems' part of `PixelLayout`.
    pub systems: bool,
    pub solve: Solve,
    pub weights: SampleWeights,
    pub image: ImageFrom,
}

impl Estimator {
    #[rustfmt::skip]
    pub const TABLE: &'static [EstimatorRow] = &[
        EstimatorRow { estimator: Estimator::Heuristic, name: "heuristic", wgsl: "EST_HEURISTIC", systems: false,
            solve: Solve::Never, weights: SampleWeights::Heuristic, image: ImageFrom::MeanOfSamples },
        EstimatorRow { estimator: Estimator::Optimal, name: "optimal", wgsl: "EST_OPTIMAL", systems: true,
            solve: Solve::ForImage, weights: SampleWeights::Heuristic, image: ImageFrom::Solve },
        EstimatorRow { estimator: Estimator::Progressive, name: "progressive", wgsl: "EST_PROGRESSIVE", systems: true,
            solve: Solve::EveryUpdateStep, weights: SampleWeights::LastSolve, image: ImageFrom::MeanOfSamples },
    ];

    pub fn row(self) -> &'static EstimatorRow {
        Self::TABLE.iter().find(|r| r.estimator == self).expect("every estimator has its row")
    }
    pub fn name(self) -> &'static str {
        self.row().name
    }
    /// A and b are accumulated per pixel (and solved at some point).
    pub fn keeps_systems(self) -> bool {
        self.row().systems
    }
    /// α is solved at some point of the render (the solve pipeline runs).
    pub fn solves(self) -> bool {
        self.row().solve != Solve::Never
    }
    /// The image is the solve's (a solve runs before each image is read).
    pub fn image_from_solve(self) -> bool {
        self.row().image == ImageFrom::Solve
    }
    /// New samples are weighted with the last solve's α.
    pub fn weights_by_last_solve(self) -> bool {
        self.row().weights == SampleWeights::LastSolve
    }
    /// Its schedule reads `Settings::update_step` (`--update-step`, compare's
    /// `METHOD:K`): it solves between dispatches.
    pub fn uses_update_step(self) -> bool {
        matches!(self.row().solve, Solve::EveryUpdateStep)
    }
    /// After `spp_done` camera samples per pixel, whether α is solved
    /// between dispatches (`update_step`: `Settings::update_step`).
    pub fn solve_due(self, spp_done: u32, update_step: u32) -> bool {
        self.row().solve == Solve::EveryUpdateStep && spp_done > 0 && spp_done.is_multiple_of(update_step)
    }
    /// The most camera samples one dispatch may add from `spp_done` so that
    /// no dispatch spans a solve between dispatches (None: no limit).
    pub fn samples_before_solve(self, spp_done: u32, update_step: u32) -> Option<u32> {
        (self.row().solve == Solve::EveryUpdateStep).then(|| (spp_done / update_step + 1) * update_step - spp_done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_estimator_has_one_row_with_a_consistent_plan() {
        for r in Estimator::TABLE {
            let e = r.estimator;
            assert_eq!(Estimator::TABLE.iter().filter(|r| r.estimator == e).count(), 1, "{e:?}");
            assert_eq!(r.wgsl, format!("EST_{}", r.name.to_uppercase()));
            // What needs α needs the systems it is solved from.
            assert_eq!(r.systems, r.solve != Solve::Never, "{e:?}");
            assert!(r.systems || (r.weights == SampleWeights::Heuristic && r.image == ImageFrom::MeanOfSamples), "{e:?}");
            // Weighting with the last solve needs solves between dispatches.
            assert_eq!(r.weights == SampleWeights::LastSolve, e.uses_update_step(), "{e:?}");
        }
    }

    #[test]
    fn the_schedule_solves_at_every_update_step_and_no_dispatch_spans_one() {
        let p = Estimator::Progressive;
        assert!(!p.solve_due(0, 4) && !p.solve_due(3, 4) && p.solve_due(4, 4) && p.solve_due(8, 4));
        assert_eq!(p.samples_before_solve(0, 4), Some(4));
        assert_eq!(p.samples_before_solve(5, 4), Some(3));
        assert_eq!(p.samples_before_solve(8, 4), Some(4));
        for e in [Estimator::Heuristic, Estimator::Optimal] {
            assert!(!(0..20).any(|s| e.solve_due(s, 4)));
            assert_eq!(e.samples_before_solve(5, 4), None);
        }
    }
}

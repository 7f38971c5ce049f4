//! Sample allocation from pilot samples (issue 47, its prediction): how
//! good other technique counts n′ would be, judged from samples already
//! drawn with counts n, for the multi-sample balance heuristic
//!   F = Σ_i Σ_{j<n′_i} f(X_ij) / Σ_k n′_k p_k(X_ij),   X_ij ~ p_i.
//! Its variance per camera sample is
//!   Var F = Σ_i n′_i (∫ h² p_i − (∫ h p_i)²),   h = f / Σ_k n′_k p_k.
//! Every pilot sample records f and every technique's pdf, so each integral
//! is estimated from all the pilot's samples, importance-weighted by the
//! pilot's own mixture: ∫ g ≈ (1/M) Σ_x g(x) / Σ_k n_k p_k(x) over the
//! samples of M camera samples. A technique's own samples alone would miss
//! what it rarely finds: BSDF sampling of a small light predicted noiseless
//! because no BSDF pilot sample hit it (issue 47's first CPU renders: 100×
//! the fixed render's MSE). A count of 0 is only judged safe where the
//! pilot shows no sample with f ≠ 0 that the remaining techniques cannot
//! reach (Σ_k n′_k p_k = 0): such counts are refused, never predicted (they
//! would bias the image); so is a count > 0 of a technique the pilot did
//! not draw (where only it has density, the pilot saw nothing).
//! Efficiency is 1 / (variance × cost), cost = camera + Σ n′_i c_i.

use super::camera_share::{shared_squares, CameraMoments};
use super::optimal_gain::{cross_floats, cross_index, gain, MAX_CROSS};
use super::MAX_TECHNIQUES;

/// One pilot sample: the technique that drew it, its contribution f (a
/// scalar, e.g. the luminance of f / its pdf's numerator) and every
/// technique's pdf at its point.
#[derive(Clone, Copy, Debug)]
pub struct PilotSample<'a> {
    pub technique: usize,
    pub f: f64,
    pub p: &'a [f64],
}

/// The pilot: its samples, the counts they were drawn with and the camera
/// samples M they came from.
#[derive(Clone, Copy, Debug)]
pub struct Pilot<'a> {
    pub samples: &'a [PilotSample<'a>],
    pub counts: &'a [u32],
    pub camera_samples: f64,
}

/// What the prediction needs of the pilot for one candidate n′ (a menu
/// entry), summed over pilot samples x with f ≠ 0, each weighted by its
/// own mixture d(x) = Σ_k n_k p_k (S = 1/d) and m(x) = Σ_k n′_k p_k:
/// `second` Σ f² S / m (M ∫ f² / m = M Σ_i n′_i ∫ h² p_i), `first[i]`
/// Σ f p_i S / m (M ∫ h p_i) and `refused` the samples with m = 0 (a
/// contribution n′ would leave uncovered); over every sample with a
/// density, f = 0 included, `cross` Σ p_i p_j S / m for the pairs i < j
/// of techniques n′ draws (A's off-diagonal: `mis::optimal_gain`; none
/// beyond its `MAX_CROSS_TECHNIQUES`). The GPU's pilot kernel sums the
/// same per pixel (shaders/allocation.wgsl `accumulate_moments`); a
/// tile's moments are its pixels' summed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EntryMoments {
    pub refused: f64,
    pub second: f64,
    pub first: [f64; MAX_TECHNIQUES],
    pub cross: [f64; MAX_CROSS],
}

impl EntryMoments {
    /// Add one pilot sample of contribution f, pdfs p, drawn with `drawn`,
    /// for candidate `counts`.
    pub fn add(&mut self, f: f64, p: &[f64], drawn: &[u32], counts: &[u32]) {
        let d: f64 = drawn.iter().zip(p).map(|(&c, &p)| c as f64 * p).sum();
        let m: f64 = counts.iter().zip(p).map(|(&c, &p)| c as f64 * p).sum();
        if !(d > 0.0) {
            return;
        }
        if !(m > 0.0) {
            if f != 0.0 {
                self.refused += 1.0;
            }
            return;
        }
        let n = p.len();
        if cross_floats(n) > 0 {
            let h = 1.0 / (d * m);
            for i in (0..n).filter(|&i| counts[i] > 0) {
                for j in (i + 1..n).filter(|&j| counts[j] > 0) {
                    self.cross[cross_index(n, i, j)] += h * p[i] * p[j];
                }
            }
        }
        if f == 0.0 {
            return;
        }
        let g = f / (d * m);
        self.second += g * f;
        for (i, &pi) in p.iter().enumerate() {
            self.first[i] += g * pi;
        }
    }

    /// Sum of two sets of samples' moments.
    pub fn merge(&mut self, o: &EntryMoments) {
        self.refused += o.refused;
        self.second += o.second;
        for (a, b) in self.first.iter_mut().zip(&o.first) {
            *a += b;
        }
        for (a, b) in self.cross.iter_mut().zip(&o.cross) {
            *a += b;
        }
    }

    /// The variance per camera sample of the balance estimator with
    /// `counts` from moments of `camera_samples` camera samples drawn with
    /// `drawn`: Σ_i n′_i ∫ h² p_i − Σ_i n′_i (∫ h p_i)². None when the
    /// counts cannot be judged (a technique with n′_i > 0 not drawn), leave
    /// a contribution uncovered (`refused`), draw nothing, or there are no
    /// camera samples.
    pub fn variance(&self, counts: &[u32], drawn: &[u32], camera_samples: f64) -> Option<f64> {
        self.variance_sharing(counts, drawn, camera_samples, None, false)
    }

    /// `variance` with the camera sample's shading point shared by its
    /// technique samples (`camera`: E_x[L²] and the count-independent C of
    /// `CameraMoments::model`; mis::camera_share): E_x[∫ f²/m] −
    /// E_x[L²] Σ_i n′_i s_i² + C; with `optimal` the optimal estimators'
    /// (the control variate's gain less: `optimal_gain::gain`).
    pub fn variance_sharing(&self, counts: &[u32], drawn: &[u32], camera_samples: f64, camera: Option<(f64, f64)>, optimal: bool) -> Option<f64> {
        if counts.iter().all(|&c| c == 0) || !(camera_samples > 0.0) || self.refused > 0.0 || counts.iter().zip(drawn).any(|(&c, &d)| c > 0 && d == 0) {
            return None;
        }
        let m = camera_samples;
        let gain = if optimal { gain(&self.cross, &self.first[..counts.len()], counts, m) } else { 0.0 };
        let v = match camera {
            None => self.second / m - counts.iter().zip(&self.first).map(|(&c, &f)| c as f64 * (f / m).powi(2)).sum::<f64>() - gain,
            Some((light_squares, c)) => (self.second / m - shared_squares(counts, &self.first, light_squares) - gain).max(0.0) + c,
        };
        v.is_finite().then_some(v.max(0.0))
    }
}

/// The counts an adaptive render's tiles choose from for `n` techniques:
/// every vector with entries 0..=2 (n ≤ 2) or 0..=1 but all zero, so the
/// GPU's pilot sums (N + 2) floats per entry: 8 entries for two
/// techniques, 7 for three, 15 for four.
pub fn menu(n: usize) -> Vec<Vec<u32>> {
    full_menu(n, menu_max(n))
}

/// The largest count of `menu(n)`'s entries.
fn menu_max(n: usize) -> u32 {
    if n <= 2 {
        2
    } else {
        1
    }
}

/// `menu(n).len()` without building it, (max + 1)^n − 1: the layout asks
/// for it per pixel when it pools the pilot's moments.
pub fn menu_size(n: usize) -> usize {
    (menu_max(n) as usize + 1).pow(n as u32) - 1
}

/// The entries of `menu(n)` where the kernel's parameters hold them (at
/// most 15; else 0): a constant of every kernel with a fixed technique set
/// (`MENU_LEN`, shaders/allocation.wgsl), so the pilot's moments stay in
/// registers.
pub fn menu_len(n: usize) -> u32 {
    match n {
        1..=4 => menu_size(n) as u32,
        _ => 0,
    }
}

/// The counts an adaptive render's pilot draws at vertex 1 (deeper vertices
/// draw the set's): the set's, at least 2 of each technique, so each
/// camera sample has two independent estimates of its light from each
/// (`mis::camera_share`).
pub fn pilot_counts(set_counts: &[u32]) -> Vec<u32> {
    set_counts.iter().map(|&c| c.max(2)).collect()
}

/// The technique samples a vertex's random dimensions leave room for in an
/// adaptive render (`reference::VertexCounts::dim_samples`): the most any
/// entry of the menu or the set draws.
pub fn dim_samples(set_counts: &[u32], menu: &[Vec<u32>]) -> u32 {
    menu.iter().map(|m| m.iter().sum::<u32>()).chain(std::iter::once(set_counts.iter().sum())).max().unwrap_or(0)
}

/// Every count vector with entries in 0..=`max` but all zero, the first
/// technique counting fastest.
pub fn full_menu(n: usize, max: u32) -> Vec<Vec<u32>> {
    let mut menu = Vec::new();
    let mut c = vec![0u32; n];
    loop {
        let mut k = 0;
        while k < n {
            if c[k] < max {
                c[k] += 1;
                break;
            }
            c[k] = 0;
            k += 1;
        }
        if k == n {
            return menu;
        }
        menu.push(c.clone());
    }
}

/// The moments of every entry of `menu` from the pilot's samples.
pub fn moments(pilot: &Pilot, menu: &[Vec<u32>]) -> Vec<EntryMoments> {
    menu.iter()
        .map(|counts| {
            let mut m = EntryMoments::default();
            for s in pilot.samples {
                m.add(s.f, s.p, pilot.counts, counts);
            }
            m
        })
        .collect()
}

/// The variance per camera sample of the balance-heuristic estimator with
/// `counts`, predicted from the pilot (`EntryMoments::variance`).
pub fn predicted_variance(pilot: &Pilot, counts: &[u32]) -> Option<f64> {
    moments(pilot, std::slice::from_ref(&counts.to_vec()))[0].variance(counts, pilot.counts, pilot.camera_samples)
}

/// Cost of one camera sample with `counts`: `camera` plus Σ n′_i c_i.
pub fn cost(counts: &[u32], camera: f64, technique: &[f64]) -> f64 {
    camera + counts.iter().zip(technique).map(|(&c, &t)| c as f64 * t).sum::<f64>()
}

/// The entry of `menu` with the highest predicted efficiency 1 / (variance
/// × cost) (ties: the cheaper); None when no entry can be judged.
pub fn best(pilot: &Pilot, menu: &[Vec<u32>], camera: f64, technique: &[f64]) -> Option<usize> {
    best_of(&moments(pilot, menu), menu, pilot.counts, pilot.camera_samples, camera, technique)
}

/// `best` from each entry's moments (`moments`, or a GPU tile's sums) of
/// `camera_samples` camera samples drawn with `drawn`, every camera sample
/// shading one vertex.
pub fn best_of(moments: &[EntryMoments], menu: &[Vec<u32>], drawn: &[u32], camera_samples: f64, camera: f64, technique: &[f64]) -> Option<usize> {
    let system = SystemMoments { vertices: camera_samples, entries: moments.to_vec(), ..Default::default() };
    best_of_systems(&[system], menu, drawn, camera_samples, &Costs { camera, technique: technique.to_vec(), continuation: None })[0]
}

/// One vertex system's moments (issue 47, paths: vertex 1 and the deeper
/// vertices choose their own counts): its shaded vertices over the camera
/// samples so far and each menu entry's moments over their samples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SystemMoments {
    pub vertices: f64,
    pub entries: Vec<EntryMoments>,
    /// Its camera-sample moments (vertex 1's system; empty: the pooled
    /// variance, `EntryMoments::variance`).
    pub camera: CameraMoments,
    /// The system's estimator solves α (optimal, progressive): its entries
    /// are judged by the optimal variance (`EntryMoments::variance_sharing`).
    pub optimal: bool,
}

impl SystemMoments {
    /// The camera's share of the system's variance (`CameraMoments::model`)
    /// from the technique that alone estimates the light best: of those
    /// drawn twice in some pilot camera sample and covering every
    /// contribution the pilot saw (their one-sample entry not refused),
    /// the one whose one-sample entry predicts the least variance.
    pub fn camera_model(&self, menu: &[Vec<u32>], drawn: &[u32], camera_samples: f64) -> Option<(f64, f64)> {
        let alone = |t: usize| menu.iter().position(|c| c.iter().enumerate().all(|(i, &x)| x == u32::from(i == t)));
        (0..drawn.len())
            .filter(|&t| self.camera.pairs.get(t).is_some_and(|p| p.1 > 0.0))
            // (`variance` is None for a refused entry.)
            .filter_map(|t| alone(t).and_then(|e| Some((t, self.entries[e].variance(&menu[e], drawn, camera_samples)?))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .and_then(|(t, _)| self.camera.model(t))
    }
}

/// What a camera sample costs: its camera ray, each technique sample's ray
/// and, for paths, the continuation ray a vertex traces when its counts
/// draw no BSDF sample to continue from (`continuation`: that ray's cost
/// and the BSDF technique's index, if the set has one).
#[derive(Clone, Debug, PartialEq)]
pub struct Costs {
    pub camera: f64,
    pub technique: Vec<f64>,
    pub continuation: Option<(f64, Option<usize>)>,
}

impl Costs {
    /// The cost of one vertex drawing `counts`.
    pub fn vertex(&self, counts: &[u32]) -> f64 {
        let own = match self.continuation {
            Some((c, bsdf)) if bsdf.is_none_or(|b| counts[b] == 0) => c,
            _ => 0.0,
        };
        own + counts.iter().zip(&self.technique).map(|(&c, &t)| c as f64 * t).sum::<f64>()
    }
}

/// The entries of `menu`, one per system, of highest predicted efficiency
/// 1 / (variance × cost) of the whole camera sample: its variance the sum
/// of the systems' (`EntryMoments::variance`, the deeper system's over
/// all its vertices), its cost the camera ray's plus each system's
/// vertices per camera sample times a vertex's cost (`Costs::vertex`; the
/// last vertex of a path, which traces no continuation, is counted as one
/// that does). Ties: the cheaper. A system none of whose entries can be
/// judged gets None (the caller keeps the set's counts there, at their
/// cost, outside the variance).
pub fn best_of_systems(systems: &[SystemMoments], menu: &[Vec<u32>], drawn: &[u32], camera_samples: f64, costs: &Costs) -> Vec<Option<usize>> {
    let options = combinations(systems, menu, drawn, camera_samples, costs);
    let mut best: Option<&Combination> = None;
    for o in &options {
        let work = o.variance * o.cost;
        if best.is_none_or(|b| work < b.variance * b.cost || (work == b.variance * b.cost && o.cost < b.cost)) {
            best = Some(o);
        }
    }
    best.map_or_else(|| vec![None; systems.len()], |b| b.entries.clone())
}

/// One choice of entries for a camera sample's systems (`combinations`):
/// each system's entry (None: it keeps the set's counts), the predicted
/// variance per camera sample and its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Combination {
    pub entries: Vec<Option<usize>>,
    pub variance: f64,
    pub cost: f64,
}

/// Every combination of the systems' judged entries (`best_of_systems`
/// chooses among them): the systems that cannot judge any entry keep the
/// set's counts, at their cost, outside the variance; the systems after
/// the first (a path's deeper vertices) judge, without their shading
/// points' moments (`SystemMoments::camera_model` None), only entries of
/// at most the set's counts. Empty when no system can judge any.
pub fn combinations(systems: &[SystemMoments], menu: &[Vec<u32>], drawn: &[u32], camera_samples: f64, costs: &Costs) -> Vec<Combination> {
    let m = camera_samples.max(1.0);
    let judged: Vec<Vec<(usize, f64, f64)>> = systems
        .iter()
        .enumerate()
        .map(|(q, s)| {
            let camera = s.camera_model(menu, drawn, camera_samples);
            // The deeper vertices' system has no moments of its shared
            // shading points, and its pooled variance halves with twice the
            // samples a part no count lowers (where the path's vertices
            // land): it overrates every count, so it may draw fewer samples
            // than the set, never more.
            let capped = q > 0 && camera.is_none();
            menu.iter()
                .zip(&s.entries)
                .enumerate()
                .filter(|(_, (counts, _))| !capped || counts.iter().zip(drawn).all(|(c, d)| c <= d))
                .filter_map(|(k, (counts, e))| {
                    Some((k, e.variance_sharing(counts, drawn, camera_samples, camera, s.optimal)?, s.vertices / m * costs.vertex(counts)))
                })
                .collect()
        })
        .collect();
    let fixed: f64 = systems.iter().zip(&judged).filter(|(_, j)| j.is_empty()).map(|(s, _)| s.vertices / m * costs.vertex(drawn)).sum();
    let free: Vec<usize> = (0..systems.len()).filter(|&q| !judged[q].is_empty()).collect();
    let mut out = Vec::new();
    if free.is_empty() {
        return out;
    }
    // An odometer over the free systems' entries.
    let mut at = vec![0usize; free.len()];
    loop {
        let mut c = Combination { entries: vec![None; systems.len()], variance: 0.0, cost: costs.camera + fixed };
        for (&q, &i) in free.iter().zip(&at) {
            let (e, vq, cq) = judged[q][i];
            c.entries[q] = Some(e);
            c.variance += vq;
            c.cost += cq;
        }
        out.push(c);
        let mut d = 0;
        while d < free.len() {
            at[d] += 1;
            if at[d] < judged[free[d]].len() {
                break;
            }
            at[d] = 0;
            d += 1;
        }
        if d == free.len() {
            return out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernels' constant menu length is the menu's wherever the
    /// parameters hold it (16 words), and 0 (read at run time) elsewhere.
    #[test]
    fn menu_len_is_the_menus_where_the_kernel_holds_it() {
        for n in 0..=6 {
            assert_eq!(menu_size(n), menu(n).len(), "{n}");
        }
        for n in 1..=4 {
            assert_eq!(menu_len(n) as usize, menu(n).len());
            assert!(menu_len(n) <= 15, "{n}");
        }
        assert_eq!((menu_len(0), menu_len(5)), (0, 0));
    }

    /// A 1D problem on [0, 1] with tabulated densities (inverse CDFs by table).
    struct Problem {
        f: fn(f64) -> f64,
        p: Vec<fn(f64) -> f64>,
    }

    const GRID: usize = 200_000;

    fn grid(i: usize) -> f64 {
        (i as f64 + 0.5) / GRID as f64
    }

    /// Stratified samples of density p: x_j = CDF⁻¹((j + 0.5) / m).
    fn stratified(p: fn(f64) -> f64, m: usize) -> Vec<f64> {
        let mut cdf = Vec::with_capacity(GRID);
        let mut acc = 0.0;
        for i in 0..GRID {
            acc += p(grid(i)) / GRID as f64;
            cdf.push(acc);
        }
        (0..m).map(|j| (j as f64 + 0.5) / m as f64 * acc).map(|u| grid(cdf.partition_point(|&c| c < u).min(GRID - 1))).collect()
    }

    /// Var by quadrature: Σ_i n_i (∫ p_i h² − (∫ p_i h)²).
    fn exact(pr: &Problem, counts: &[u32]) -> f64 {
        let mut var = 0.0;
        for (i, &c) in counts.iter().enumerate() {
            if c == 0 {
                continue;
            }
            let (mut m1, mut m2) = (0.0, 0.0);
            for g in 0..GRID {
                let x = grid(g);
                let mix: f64 = counts.iter().zip(&pr.p).map(|(&c, p)| c as f64 * p(x)).sum();
                let h = (pr.f)(x) / mix;
                m1 += pr.p[i](x) * h / GRID as f64;
                m2 += pr.p[i](x) * h * h / GRID as f64;
            }
            var += c as f64 * (m2 - m1 * m1);
        }
        var
    }

    /// `m` stratified pilot samples of every technique: (technique, f, p_1..p_N).
    fn pilot(pr: &Problem, m: usize) -> Vec<(usize, f64, Vec<f64>)> {
        let mut out = Vec::new();
        for (i, &p) in pr.p.iter().enumerate() {
            for x in stratified(p, m) {
                out.push((i, (pr.f)(x), pr.p.iter().map(|q| q(x)).collect()));
            }
        }
        out
    }

    fn view(v: &[(usize, f64, Vec<f64>)]) -> Vec<PilotSample<'_>> {
        v.iter().map(|(t, f, p)| PilotSample { technique: *t, f: *f, p }).collect()
    }

    fn bump(x: f64) -> f64 {
        (-0.5 * ((x - 0.3) / 0.08).powi(2)).exp()
    }
    fn p_bump(x: f64) -> f64 {
        static N: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
        bump(x) / *N.get_or_init(|| (0..GRID).map(|i| bump(grid(i))).sum::<f64>() / GRID as f64)
    }

    /// The prediction from pilot samples of every technique matches the
    /// variance by quadrature for counts other than the pilot's.
    #[test]
    fn predicts_the_balance_variance_of_other_counts() {
        let pr = Problem { f: |x| bump(x) * (1.0 + x) + 0.2 + 0.3 * x * x, p: vec![p_bump, |_| 1.0, |x| 2.0 * x] };
        let samples = pilot(&pr, 20_000);
        let v = view(&samples);
        let s = Pilot { samples: &v, counts: &[1, 1, 1], camera_samples: 20_000.0 };
        for counts in [[1, 1, 1], [2, 1, 1], [1, 2, 0], [0, 1, 0], [1, 1, 3], [4, 1, 0]] {
            let want = exact(&pr, &counts);
            let got = predicted_variance(&s, &counts).unwrap();
            assert!((got - want).abs() <= 0.01 * want + 1e-9, "{counts:?}: predicted {got}, exact {want}");
        }
    }

    /// Light on [0, 0.5); technique 0 samples it, technique 1 samples [0.5, 1).
    fn half_lit() -> Problem {
        Problem { f: |x| if x < 0.5 { 1.0 + x } else { 0.0 }, p: vec![|x| if x < 0.5 { 2.0 } else { 0.0 }, |x| if x >= 0.5 { 2.0 } else { 0.0 }] }
    }

    /// A technique whose samples never find light is dropped where it costs
    /// rays; the technique that alone covers the light is never dropped.
    #[test]
    fn drops_a_useless_technique_and_keeps_the_one_that_covers_the_light() {
        let pr = half_lit();
        let samples = pilot(&pr, 5_000);
        let v = view(&samples);
        let s = Pilot { samples: &v, counts: &[1, 1], camera_samples: 5_000.0 };
        assert_eq!(predicted_variance(&s, &[0, 1]), None, "technique 1 alone leaves the light uncovered");
        assert_eq!(predicted_variance(&s, &[0, 0]), None);
        let menu = vec![vec![1, 1], vec![0, 1], vec![1, 0], vec![2, 1]];
        // Same variance with or without technique 1: the cheaper (1, 0) wins.
        assert!((predicted_variance(&s, &[1, 1]).unwrap() - predicted_variance(&s, &[1, 0]).unwrap()).abs() < 1e-12);
        assert_eq!(best(&s, &menu, 1.0, &[1.0, 1.0]), Some(2));
        // With rays cheap against the camera ray, two light samples pay.
        let menu = vec![vec![1, 0], vec![2, 0], vec![2, 1]];
        assert_eq!(best(&s, &menu, 10.0, &[0.1, 0.1]), Some(1));
    }

    /// The deeper vertices' system (any after the first) without its
    /// shading points' moments never draws more than the set: on the
    /// problem where two light samples pay at cheap rays, vertex 1 takes
    /// (2, 0) and the same moments as a deeper system keep at most (1, 1).
    #[test]
    fn the_deeper_system_draws_at_most_the_sets_counts() {
        let pr = half_lit();
        let samples = pilot(&pr, 5_000);
        let v = view(&samples);
        let s = Pilot { samples: &v, counts: &[1, 1], camera_samples: 5_000.0 };
        let menu = vec![vec![1, 0], vec![2, 0], vec![2, 1], vec![1, 1]];
        let system = SystemMoments { vertices: 5_000.0, entries: moments(&s, &menu), ..Default::default() };
        let costs = Costs { camera: 10.0, technique: vec![0.1, 0.1], continuation: None };
        let best = best_of_systems(&[system.clone(), system.clone()], &menu, s.counts, 5_000.0, &costs);
        assert_eq!(best[0], Some(1), "{best:?}");
        assert_eq!(best[1], Some(0), "{best:?}: (1, 0), the set's light sample without the useless one");
        for c in combinations(&[SystemMoments { vertices: 1.0, ..Default::default() }, system], &menu, s.counts, 5_000.0, &costs) {
            assert!(c.entries[1].is_none_or(|e| menu[e].iter().zip(s.counts).all(|(a, b)| a <= b)), "{c:?}");
        }
    }

    /// A technique the pilot never drew cannot be judged.
    #[test]
    fn counts_of_an_undrawn_technique_are_not_judged() {
        let p = [1.0, 1.0];
        let v = [PilotSample { technique: 0, f: 1.0, p: &p }];
        let s = Pilot { samples: &v, counts: &[1, 0], camera_samples: 1.0 };
        assert_eq!(predicted_variance(&s, &[1, 1]), None);
        assert_eq!(predicted_variance(&s, &[1, 0]), Some(0.0));
    }

    /// A technique that rarely finds the light is judged from the samples
    /// of the technique that does: on [0, 1] with light on [0, 0.02),
    /// technique 0 uniform (its pilot samples hit the light 2 % of the
    /// time, here never: 40 stratified samples miss [0, 0.02) but one),
    /// technique 1 on the light. Technique 0 alone is predicted as noisy as
    /// quadrature says, not noiseless.
    #[test]
    fn a_rarely_lucky_technique_is_judged_by_all_samples() {
        let pr = Problem { f: |x| if x < 0.02 { 50.0 } else { 0.0 }, p: vec![|_| 1.0, |x| if x < 0.02 { 50.0 } else { 0.0 }] };
        let samples = pilot(&pr, 40);
        let v = view(&samples);
        let s = Pilot { samples: &v, counts: &[1, 1], camera_samples: 40.0 };
        let (want, got) = (exact(&pr, &[1, 0]), predicted_variance(&s, &[1, 0]).unwrap());
        assert!(want > 40.0 && (got - want).abs() < 0.05 * want, "uniform alone: predicted {got}, exact {want}");
        assert_eq!(best(&s, &[vec![1, 0], vec![0, 1], vec![1, 1]], 1.0, &[1.0, 1.0]), Some(1));
    }

    /// Moments of variance `v` per camera sample over `m` camera samples.
    fn entry(v: f64, m: f64) -> EntryMoments {
        EntryMoments { second: v * m, ..Default::default() }
    }

    /// Paths: the deeper system's choice weighs its vertices per camera
    /// sample, and a vertex whose counts draw no BSDF sample pays for its
    /// own continuation ray; a system that cannot judge any entry keeps the
    /// set's counts (None) while the other still chooses.
    #[test]
    fn systems_choose_together_with_the_continuation_priced() {
        let m = 100.0;
        let menu = vec![vec![1, 0], vec![0, 1], vec![1, 1]];
        let first = SystemMoments { vertices: m, entries: vec![entry(1.0, m), entry(4.0, m), entry(0.9, m)], ..Default::default() };
        // Deeper: light sampling alone a little better than BSDF sampling alone.
        let deeper = SystemMoments { vertices: 3.0 * m, entries: vec![entry(1.0, m), entry(0.9, m), entry(0.85, m)], ..Default::default() };
        let free = Costs { camera: 1.0, technique: vec![1.0, 1.0], continuation: None };
        let priced = Costs { continuation: Some((1.0, Some(0))), ..free.clone() };
        let systems = [first.clone(), deeper.clone()];
        assert_eq!(best_of_systems(&systems, &menu, &[1, 1], m, &free), vec![Some(0), Some(1)]);
        // Light alone deeper now costs two rays per vertex: BSDF alone wins.
        assert_eq!(best_of_systems(&systems, &menu, &[1, 1], m, &priced), vec![Some(0), Some(0)]);
        // One system alone is `best_of`.
        assert_eq!(best_of_systems(std::slice::from_ref(&first), &menu, &[1, 1], m, &free)[0], best_of(&first.entries, &menu, &[1, 1], m, 1.0, &[1.0, 1.0]));
        let refused = SystemMoments { vertices: m, entries: vec![EntryMoments { refused: 1.0, ..Default::default() }; 3], ..Default::default() };
        assert_eq!(best_of_systems(&[first, refused], &menu, &[1, 1], m, &free), vec![Some(0), None]);
    }
}

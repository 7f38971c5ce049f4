//! The image's choice of every tile's counts (issue 47). Each tile taking
//! the counts of its own highest efficiency 1 / (V_t c_t) does not make
//! the image's efficiency highest: that is 1 / ((Σ_t w_t V_t)(Σ_t w_t
//! c_t)), w_t a tile's camera samples, and where some tiles' variance is
//! large whatever their counts (emission seen directly, light that varies
//! within a pixel: `mis::camera_share`) the other tiles' extra samples buy
//! little of the image's variance for their time. At the product's
//! minimum every tile is at the minimum of V_t + λ c_t with
//! λ = Σ w V / Σ w c (the first-order condition); `choose` iterates that
//! from the tiles' own choices and keeps the best product seen.

use super::allocation::Combination;

/// Most rounds of `choose` (it stops earlier once no tile changes).
const ROUNDS: usize = 32;

/// For each tile (its combinations, `allocation::combinations`, and its
/// camera samples w_t), the menu entry each of its `systems` takes (None:
/// that system keeps the set's counts; a tile with no combination keeps
/// them in every system, outside the sums): `choose_or_keep` taking every
/// choice.
pub fn choose(tiles: &[(Vec<Combination>, f64)], systems: usize) -> Vec<Vec<Option<usize>>> {
    choose_or_keep(tiles, systems, None, 0.0).entries
}

/// The image's choice and what it predicts (`choose_or_keep`).
#[derive(Clone, Debug, PartialEq)]
pub struct ImageChoice {
    /// Each tile's entry per system (None: the set's counts).
    pub entries: Vec<Vec<Option<usize>>>,
    /// The choice's predicted efficiency over the set's counts
    /// (`predicted_gain`; None when it cannot be judged).
    pub gain: Option<f64>,
    /// The gain fell short of the least asked for: every tile keeps the
    /// set's counts (`entries` all None).
    pub kept_set: bool,
}

/// `choose`, unless its predicted gain over every tile drawing the set's
/// counts (menu entry `set_entry`; None: the set's counts are not in the
/// menu, and the choice is taken) is below `min_gain`: then every tile
/// keeps the set's counts. The kernel that reads per-pixel counts costs
/// more per sample than one with the set's counts built in (lavapipe:
/// `settings::DEFAULT_ALLOCATION_MIN_GAIN`), so a choice that changes
/// little loses time.
pub fn choose_or_keep(tiles: &[(Vec<Combination>, f64)], systems: usize, set_entry: Option<usize>, min_gain: f64) -> ImageChoice {
    let indices = choose_indices(tiles);
    let gain = set_entry.and_then(|e| predicted_gain(tiles, &indices, e));
    if gain.is_some_and(|g| g < min_gain) {
        return ImageChoice { entries: vec![vec![None; systems]; tiles.len()], gain, kept_set: true };
    }
    let entries = tiles.iter().zip(indices).map(|((o, _), p)| p.map_or_else(|| vec![None; systems], |i| o[i].entries.clone())).collect();
    ImageChoice { entries, gain, kept_set: false }
}

/// `choose` as the index of each tile's combination.
fn choose_indices(tiles: &[(Vec<Combination>, f64)]) -> Vec<Option<usize>> {
    let pick = |score: &dyn Fn(&Combination) -> f64| -> Vec<Option<usize>> {
        tiles
            .iter()
            .map(|(options, _)| {
                let mut best: Option<(usize, f64, f64)> = None;
                for (i, o) in options.iter().enumerate() {
                    let s = score(o);
                    if best.is_none_or(|(_, bs, bc)| s < bs || (s == bs && o.cost < bc)) {
                        best = Some((i, s, o.cost));
                    }
                }
                best.map(|b| b.0)
            })
            .collect()
    };
    let sums = |choice: &[Option<usize>]| -> (f64, f64) {
        tiles
            .iter()
            .zip(choice)
            .filter_map(|((options, w), c)| c.map(|i| (w * options[i].variance, w * options[i].cost)))
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
    };
    let mut choice = pick(&|o: &Combination| o.variance * o.cost);
    let (v, c) = sums(&choice);
    let mut best = (choice.clone(), v * c);
    for _ in 0..ROUNDS {
        let (v, c) = sums(&choice);
        if !(c > 0.0) {
            break;
        }
        let lambda = v / c;
        let next = pick(&|o: &Combination| o.variance + lambda * o.cost);
        let (nv, nc) = sums(&next);
        if nv * nc < best.1 {
            best = (next.clone(), nv * nc);
        }
        if next == choice {
            break;
        }
        choice = next;
    }
    best.0
}

/// The image's predicted efficiency with `choice` (each tile's combination
/// index) over that with every tile's `set` combination (the one drawing
/// the set's counts in every system it judges): (Σ w V)(Σ w c) of the set
/// over the choice's, over the tiles that have both. None when no tile
/// has the set's combination (its counts outside the menu).
pub fn predicted_gain(tiles: &[(Vec<Combination>, f64)], choice: &[Option<usize>], set_entry: usize) -> Option<f64> {
    let (mut chosen, mut set) = ((0.0, 0.0), (0.0, 0.0));
    let mut any = false;
    for ((options, w), c) in tiles.iter().zip(choice) {
        let Some(c) = c else { continue };
        let Some(s) = options.iter().find(|o| o.entries.iter().all(|e| e.is_none_or(|e| e == set_entry))) else { continue };
        any = true;
        chosen = (chosen.0 + w * options[*c].variance, chosen.1 + w * options[*c].cost);
        set = (set.0 + w * s.variance, set.1 + w * s.cost);
    }
    let (pc, ps) = (chosen.0 * chosen.1, set.0 * set.1);
    (any && pc > 0.0).then(|| ps / pc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn option(entry: usize, variance: f64, cost: f64) -> Combination {
        Combination { entries: vec![Some(entry)], variance, cost }
    }

    /// Two tiles: one whose variance no count lowers much (10 or 9.5), one
    /// where twice the samples halve it (1 or 0.5). Alone each takes the
    /// counts of its own highest efficiency (the second its dearer one);
    /// for the image the second's extra samples buy 0.5 of 10.5 for a
    /// third more time, and the image's choice drops them.
    #[test]
    fn the_image_drops_samples_that_its_variance_does_not_need() {
        let noisy = vec![option(0, 10.0, 2.0), option(1, 9.5, 3.0)];
        let quiet = vec![option(0, 1.0, 2.0), option(1, 0.5, 3.0)];
        let tiles = vec![(noisy.clone(), 64.0), (quiet.clone(), 64.0)];
        let own: Vec<Option<usize>> =
            tiles.iter().map(|(o, _)| (0..o.len()).min_by(|&a, &b| (o[a].variance * o[a].cost).total_cmp(&(o[b].variance * o[b].cost)))).collect();
        assert_eq!(own, vec![Some(0), Some(1)]);
        let product = |c: &[Option<usize>]| {
            let (v, k) =
                tiles.iter().zip(c).map(|((o, w), i)| (w * o[i.unwrap()].variance, w * o[i.unwrap()].cost)).fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
            v * k
        };
        let chosen = choose_indices(&tiles);
        assert_eq!(chosen, vec![Some(0), Some(0)]);
        assert_eq!(choose(&tiles, 1), vec![vec![Some(0)], vec![Some(0)]]);
        assert!(product(&chosen) < product(&own));
        // Every one of the four choices: the chosen is the best.
        for a in 0..2 {
            for b in 0..2 {
                assert!(product(&chosen) <= product(&[Some(a), Some(b)]), "{a} {b}");
            }
        }
        // Tiles alike choose as alone; a tile without options keeps None.
        let alike = [(quiet.clone(), 1.0), (quiet, 1.0), (Vec::new(), 5.0)];
        assert_eq!(choose_indices(&alike), vec![Some(1), Some(1), None]);
        assert_eq!(choose(&alike, 1), vec![vec![Some(1)], vec![Some(1)], vec![None]]);
    }

    /// The predicted gain is the set's (Σ w V)(Σ w c) over the choice's;
    /// below the least asked for every tile keeps the set's counts, at or
    /// above it the choice is `choose`'s; a set outside the menu takes it.
    #[test]
    fn a_choice_that_gains_too_little_keeps_the_set() {
        // Entry 1 is the set's counts: variance 1, cost 3 per tile.
        let tile = |v: f64, c: f64| vec![option(0, v, c), option(1, 1.0, 3.0)];
        let tiles = vec![(tile(1.2, 2.0), 1.0), (tile(1.2, 2.0), 3.0)];
        // The choice (entry 0): (4 × 1.2)(4 × 2) against the set's (4)(12).
        let c = choose_or_keep(&tiles, 1, Some(1), 1.1);
        assert_eq!(c.gain.map(|g| (g * 1e12).round() / 1e12), Some(1.25));
        assert!(!c.kept_set);
        assert_eq!(c.entries, choose(&tiles, 1));
        let kept = choose_or_keep(&tiles, 1, Some(1), 1.3);
        assert!(kept.kept_set && kept.gain == c.gain);
        assert_eq!(kept.entries, vec![vec![None]; 2]);
        assert!(!choose_or_keep(&tiles, 1, None, 1.3).kept_set);
        assert!(!choose_or_keep(&tiles, 1, Some(1), 0.0).kept_set);
        // Tiles without options count in neither product.
        let with_empty = vec![(tile(1.2, 2.0), 1.0), (Vec::new(), 7.0), (tile(1.2, 2.0), 3.0)];
        assert_eq!(choose_or_keep(&with_empty, 1, Some(1), 1.1).gain, c.gain);
        // Two systems: the set's combination is the one with the set's entry
        // (or None) in each.
        let two = |e: [usize; 2], v: f64, cost: f64| Combination { entries: vec![Some(e[0]), Some(e[1])], variance: v, cost };
        let t2 = vec![(vec![two([0, 1], 0.5, 3.0), two([1, 1], 1.0, 3.0), two([1, 0], 2.0, 1.0)], 1.0)];
        let g = choose_or_keep(&t2, 2, Some(1), 1.0);
        assert_eq!(g.entries, vec![vec![Some(0), Some(1)]]);
        assert_eq!(g.gain, Some(2.0));
    }
}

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
/// them in every system, outside the sums).
pub fn choose(tiles: &[(Vec<Combination>, f64)], systems: usize) -> Vec<Vec<Option<usize>>> {
    tiles.iter().zip(choose_indices(tiles)).map(|((o, _), p)| p.map_or_else(|| vec![None; systems], |i| o[i].entries.clone())).collect()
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
}

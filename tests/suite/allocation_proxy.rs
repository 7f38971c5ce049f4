//! Issue 47, Deliver 2: adaptive allocation predicts each menu entry's
//! variance for the optimal estimators with the control variate's gain
//! (`EntryMoments::variance_sharing` with `optimal`: ∫ f²/m − bᵀ A⁻¹ b,
//! A's off-diagonal from the pilot's cross sums, its diagonal from
//! ∫ p_i = 1; `mis::optimal_gain`), the heuristics with the balance
//! variance ∫ f²/m − Σ_i n′_i b_i² (b_i = ∫ f p_i / m, m = Σ_k n′_k p_k).
//! Here, per 4 × 4 tile of a pilot with the set's counts, both against the
//! optimal variance computed by the test from the same records with the
//! whole sample A (A_ij = ∫ p_i p_j / m over the techniques drawn; every
//! sample counts in A): the optimal variance is not above the balance one
//! and equals it for one technique (within 5 %: the sample A's ∫ p_i = 1
//! holds only on average); the optimal prediction picks the entry of
//! highest efficiency 1 / (V × rays) or one within 5 % of it in every
//! tile, on the Cornell box (2 techniques) and the wall scene (BSDF,
//! environment, light). The balance proxy does so on the Cornell box
//! only: on the wall scene the optimal variance keeps more techniques
//! where the control variate pays, and the proxy's pick has 59–100 % of
//! the best optimal efficiency (printed; docs/allocation-design.md).

use omis::mis::allocation::{menu, EntryMoments};
use omis::reference::{Integrator, PathEvent, VertexCounts};
use omis::scene::Scene;
use omis::settings::{Method, Settings};
use omis::util::color::luminance_f64;

/// One pilot record: luminance f, the pdfs, under the set's counts.
struct Record {
    f: f64,
    p: Vec<f64>,
}

/// x of (A + εI) x = b by Gauss–Jordan (A symmetric positive semi-definite,
/// at most 4 × 4; ε a tiny multiple of its trace: a singular A's minimum
/// norm answer, as the robust solve takes).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let eps = 1e-10 * (0..n).map(|i| a[i][i]).sum::<f64>().max(1e-300);
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += eps;
    }
    for c in 0..n {
        let piv = (c..n).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs())).unwrap();
        a.swap(c, piv);
        b.swap(c, piv);
        let d = a[c][c];
        for r in 0..n {
            if r != c {
                let k = a[r][c] / d;
                for j in 0..n {
                    a[r][j] -= k * a[c][j];
                }
                b[r] -= k * b[c];
            }
        }
    }
    (0..n).map(|i| b[i] / a[i][i]).collect()
}

/// The optimal estimator's variance per camera sample with counts `c`,
/// from records drawn with `drawn` over `m` camera samples (None where the
/// entry is refused: a record with f > 0 no drawn technique covers).
fn optimal_variance(records: &[Record], drawn: &[u32], c: &[u32], m: f64) -> Option<f64> {
    let idx: Vec<usize> = (0..c.len()).filter(|&k| c[k] > 0).collect();
    let (mut second, mut b, mut a) = (0.0, vec![0.0; idx.len()], vec![vec![0.0; idx.len()]; idx.len()]);
    for r in records {
        let d: f64 = drawn.iter().zip(&r.p).map(|(&n, &p)| n as f64 * p).sum();
        let q: f64 = c.iter().zip(&r.p).map(|(&n, &p)| n as f64 * p).sum();
        if !(d > 0.0) {
            continue;
        }
        if !(q > 0.0) {
            if r.f > 0.0 {
                return None;
            }
            continue;
        }
        let w = 1.0 / (d * q * m);
        second += w * r.f * r.f;
        for (i, &ki) in idx.iter().enumerate() {
            b[i] += w * r.f * r.p[ki];
            for (j, &kj) in idx.iter().enumerate() {
                a[i][j] += w * r.p[ki] * r.p[kj];
            }
        }
    }
    let x = solve(a, b.clone());
    Some(second - b.iter().zip(&x).map(|(b, x)| b * x).sum::<f64>())
}

/// One tile's picks: the optimal efficiency (the test's) of the balance
/// proxy's pick and of the optimal prediction's, over the best entry's,
/// and whether the proxy picks the best.
#[derive(Debug)]
struct Pick {
    balance: f64,
    predicted: f64,
    same: bool,
}

/// Per 4 × 4 tile of a 16 × 16 direct-light pilot of 32 camera samples
/// with the set's counts: each prediction's pick against the optimal
/// variance's.
fn picks(scene: &Scene, samples: Option<Vec<(omis::mis::Technique, u32)>>) -> Vec<Pick> {
    let base = Settings { seed: 4, ..Settings::new(16, 16, 32, Method::Optimal) };
    let s = match samples {
        Some(samples) => Settings { samples, ..base },
        None => base,
    };
    let set = s.technique_set().unwrap();
    let (n, drawn) = (set.len(), set.sample_counts());
    let cpu = Integrator::new(scene);
    let entries = menu(n);
    let mut out = Vec::new();
    for (tx, ty) in (0..4).flat_map(|y| (0..4).map(move |x| (x, y))) {
        let mut records = Vec::new();
        let mut camera_samples = 0.0;
        for (px, py) in (0..4).flat_map(|y| (0..4).map(move |x| (4 * tx + x, 4 * ty + y))) {
            for smp in 0..s.spp {
                cpu.path_sample_with(&s, &set, &VertexCounts::fixed(&set), px, py, smp, &mut |e| {
                    if let PathEvent::Record(_, r) = e {
                        records.push(Record { f: luminance_f64(r.f), p: r.p[..n].to_vec() });
                    }
                });
                camera_samples += 1.0;
            }
        }
        let mut moments = vec![EntryMoments::default(); entries.len()];
        for r in &records {
            for (em, c) in moments.iter_mut().zip(&entries) {
                em.add(r.f, &r.p, &drawn, c);
            }
        }
        for (c, em) in entries.iter().zip(&moments) {
            let (vb, vo) = (em.variance(c, &drawn, camera_samples), optimal_variance(&records, &drawn, c, camera_samples));
            assert_eq!(vb.is_some(), vo.is_some(), "{c:?}: refused by one prediction only");
            if let (Some(vb), Some(vo)) = (vb, vo) {
                // (A from the samples: Σ_k n′_k A_ik = ∫ p_i = 1 holds
                // only on average, 2 % off here for light sampling alone.)
                assert!(vo <= vb * 1.05 + 1e-15, "{c:?}: optimal {vo} above balance {vb}");
                if c.iter().filter(|&&x| x > 0).count() == 1 {
                    assert!((vo - vb).abs() <= 0.05 * vb.abs() + 1e-12, "{c:?}: one technique, optimal {vo} against balance {vb}");
                }
            }
        }
        let cost = |c: &[u32]| 1.0 + c.iter().sum::<u32>() as f64;
        let eff = |v: Option<f64>, c: &[u32]| v.filter(|v| *v > 0.0).map_or(0.0, |v| 1.0 / (v * cost(c)));
        let balance: Vec<f64> = moments.iter().zip(&entries).map(|(em, c)| eff(em.variance(c, &drawn, camera_samples), c)).collect();
        let predicted: Vec<f64> = moments.iter().zip(&entries).map(|(em, c)| eff(em.variance_sharing(c, &drawn, camera_samples, None, true), c)).collect();
        let optimal: Vec<f64> = entries.iter().map(|c| eff(optimal_variance(&records, &drawn, c, camera_samples), c)).collect();
        let best = |v: &[f64]| (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
        let (pb, pp, po) = (best(&balance), best(&predicted), best(&optimal));
        if std::env::var("PROXY_DEBUG").is_ok() {
            let v = |e: &[f64]| e.iter().map(|x| if *x > 0.0 { format!("{:.3e}", 1.0 / x) } else { "-".into() }).collect::<Vec<_>>().join(" ");
            eprintln!("tile {tx},{ty}: {entries:?}\n  bal V*cost {}\n  prd V*cost {}\n  opt V*cost {}", v(&balance), v(&predicted), v(&optimal));
        }
        if optimal[po] > 0.0 {
            out.push(Pick { balance: optimal[pb] / optimal[po], predicted: optimal[pp] / optimal[po], same: pb == po });
        }
    }
    out
}

/// The Cornell box (BSDF and power light sampling, menu 0…2 each): every
/// tile's balance-predicted pick is the optimal variance's, and the
/// optimal prediction's is within 5 % of it. The wall scene under the sky
/// (BSDF, environment and light sampling, menu 0…1 each): the optimal
/// prediction's pick is within 5 % of the best in every tile; the balance
/// proxy's ranking is printed (it misranks there: the module's
/// documentation).
#[test]
fn the_predictions_against_the_optimal_variance() {
    use omis::mis::{Selection, Technique};
    let p = picks(&Scene::cornell(), None);
    assert!(p.len() == 16 && p.iter().all(|x| x.same && x.predicted >= 0.95), "cornell: {p:?}");
    let wall = vec![(Technique::Bsdf, 1), (Technique::Env, 1), (Technique::Light(Selection::Power), 1)];
    let p = picks(&omis::generate::wall::scene(), Some(wall));
    let worst = |f: fn(&Pick) -> f64| p.iter().map(f).fold(1.0, f64::min);
    let mean = |f: fn(&Pick) -> f64| p.iter().map(f).sum::<f64>() / p.len() as f64;
    eprintln!(
        "wall: {} tiles; the balance proxy: {} the same pick, worst {:.3}, mean {:.3} of the best optimal efficiency; the optimal prediction: worst {:.3}, mean {:.3}",
        p.len(),
        p.iter().filter(|x| x.same).count(),
        worst(|x| x.balance),
        mean(|x| x.balance),
        worst(|x| x.predicted),
        mean(|x| x.predicted)
    );
    assert_eq!(p.len(), 16);
    assert!(p.iter().all(|x| x.predicted >= 0.95), "wall: {p:?}");
}

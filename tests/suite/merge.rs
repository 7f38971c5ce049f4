//! Accumulator files and `omis merge`: an exact merge of renders with
//! different seeds, refusal of incompatible or damaged files.

use crate::common;

use common::{gpu, omis, tmp};
use glam::DVec3;
use omis::accum::Accumulators;
use omis::mis::optimal::OptimalSums;
use omis::reference;
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};

fn accumulate(r: &Renderer, s: &Settings) -> Accumulators {
    let mut p = r.start(s).unwrap();
    p.step(s.spp).unwrap();
    p.accumulators().unwrap()
}

/// k renders merged = the estimate of all k seeds' samples together: the
/// merged image equals the CPU f64 direct estimator over the same samples.
#[test]
fn merging_equals_one_estimate_of_all_samples() {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let (w, h, spp) = (16u32, 16u32, 8u32);
    let seeds = [10u32, 11, 12];
    let parts: Vec<Accumulators> = seeds.iter().map(|&seed| accumulate(&r, &Settings { seed, ..Settings::new(w, h, spp, Method::Optimal) })).collect();
    // Through the file format.
    let files: Vec<_> = parts
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let p = tmp(&format!("part{i}.omisacc"));
            a.write(&p).unwrap();
            p
        })
        .collect();
    let merged = Accumulators::merge(files.iter().map(|f| Accumulators::read(f).unwrap()).collect()).unwrap();
    assert_eq!(merged.header.spp, 3 * spp);
    let (img, _) = merged.solve().unwrap();
    // CPU: all samples of all seeds in one f64 accumulator per pixel.
    let set = Settings::new(w, h, spp, Method::Optimal).technique_set().unwrap();
    let counts = set.counts();
    let cpu_integrator = reference::Integrator::new(&scene);
    let mut worst = 0.0f64;
    for py in 0..h {
        for px in 0..w {
            let mut sums = OptimalSums::new(set.len());
            let mut le = DVec3::ZERO;
            for &seed in &seeds {
                let s = Settings { seed, ..Settings::new(w, h, spp, Method::Optimal) };
                for smp in 0..spp {
                    le += cpu_integrator.camera_sample(&s, &set, px, py, smp, &mut |rec| sums.add(rec, &counts)).0;
                }
            }
            sums.count = (3 * spp) as f64;
            let f = le / sums.count + sums.estimate(&sums.solve().alpha);
            let gpu = img.pixels[(py * w + px) as usize];
            for c in 0..3 {
                worst = worst.max((gpu[c] as f64 - f[c]).abs() / (0.01 * f[c].abs() + 1e-3));
            }
        }
    }
    assert!(worst <= 1.0, "merged image differs from the joint estimate by {worst:.2}× the tolerance");
}

/// MSE against a reference falls like 1/(k·s) when merging k renders.
#[test]
fn merged_mse_falls_like_one_over_total_samples() {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    let (w, h, spp) = (24u32, 24u32, 4u32);
    let reference = reference::render(&scene, &Settings { seed: 999, ..Settings::new(w, h, 2048, Method::Balance) }).unwrap();
    let parts: Vec<Accumulators> = (0..8).map(|seed| accumulate(&r, &Settings { seed, ..Settings::new(w, h, spp, Method::Optimal) })).collect();
    let mse = |k: usize, off: usize| {
        let m = Accumulators::merge(parts[off..off + k].to_vec()).unwrap();
        let (img, _) = m.solve().unwrap();
        // Pixels that see the light directly (reference > 1) are left out:
        // their partial coverage is a 0/15 coin flip, not a noise that averages down.
        img.pixels
            .iter()
            .zip(&reference.mean)
            .filter(|(_, q)| q.max_element() < 1.0)
            .map(|(p, q)| (0..3).map(|c| (p[c] as f64 - q[c]).powi(2)).sum::<f64>())
            .sum::<f64>()
    };
    // Average the k = 1 and k = 2 errors over disjoint groups to tame noise.
    let m1 = (0..8).map(|i| mse(1, i)).sum::<f64>() / 8.0;
    let m2 = (0..4).map(|i| mse(2, 2 * i)).sum::<f64>() / 4.0;
    let m8 = mse(8, 0);
    assert!(m1 / m2 > 1.4 && m1 / m2 < 3.0, "k=2: MSE ratio {}", m1 / m2);
    assert!(m1 / m8 > 4.0 && m1 / m8 < 16.0, "k=8: MSE ratio {}", m1 / m8);
}

fn render_acc(name: &str, extra: &[&str]) -> std::path::PathBuf {
    let acc = tmp(&format!("{name}.omisacc"));
    let (e, p) = (tmp(&format!("{name}.exr")), tmp(&format!("{name}.png")));
    let wide = extra.contains(&"--width");
    let mut args =
        vec!["render", "--spp", "2", "--height", "8", "--out", e.to_str().unwrap(), "--png", p.to_str().unwrap(), "--accumulators", acc.to_str().unwrap()];
    if !wide {
        args.extend(["--width", "8"]);
    }
    args.extend_from_slice(extra);
    let (c, _, err) = omis(&args);
    assert_eq!(c, 0, "{err}");
    acc
}

fn refused(files: &[&std::path::Path], needle: &str) {
    let out = tmp("refused.exr");
    let mut args = vec!["merge"];
    args.extend(files.iter().map(|f| f.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap()]);
    let (c, _, e) = omis(&args);
    assert_ne!(c, 0, "must refuse: {e}");
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(e.lines().filter(|l| l.starts_with("error:")).count(), 1, "{e}");
    assert!(e.contains(needle), "'{needle}' in {e}");
}

/// The CLI round trip, and refusals: mismatched settings, duplicate seeds,
/// the progressive estimator, corrupted and truncated files.
#[test]
fn merge_cli_round_trip_and_refusals() {
    let a = render_acc("a", &["--seed", "1"]);
    let b = render_acc("b", &["--seed", "2"]);
    let out = tmp("ab.exr");
    let merged = tmp("ab.omisacc");
    let (c, o, e) =
        omis(&["merge", a.to_str().unwrap(), b.to_str().unwrap(), "--out", out.to_str().unwrap(), "--aov", "--accumulators", merged.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    assert!(o.contains("spp=4"), "{o}");
    let ch = omis::output::read_exr_channels(&out).unwrap();
    assert!(ch.iter().any(|c| c.0 == "alpha.bsdf.R") && ch.iter().any(|c| c.0 == "cond.Y"));
    assert_eq!(Accumulators::read(&merged).unwrap().header.seeds, vec![1, 2]);
    refused(&[&a, &render_acc("a2", &["--seed", "1"])], "seed 1 appears twice");
    refused(&[&a, &render_acc("c", &["--seed", "3", "--method", "balance"])], "different method");
    refused(&[&a, &render_acc("d", &["--seed", "4", "--samples", "bsdf=2,light=1"])], "different techniques");
    refused(&[&a, &render_acc("e", &["--seed", "5", "--width", "4"])], "different sizes");
    let p1 = render_acc("p1", &["--seed", "6", "--method", "optimal-progressive"]);
    refused(&[&p1, &render_acc("p2", &["--seed", "7", "--method", "optimal-progressive"])], "cannot be merged");
    let bytes = std::fs::read(&a).unwrap();
    let bad = tmp("corrupt.omisacc");
    let mut c2 = bytes.clone();
    let k = c2.len() - 20;
    c2[k] ^= 0x40;
    std::fs::write(&bad, &c2).unwrap();
    refused(&[&bad, &b], "checksum");
    let short = tmp("short.omisacc");
    std::fs::write(&short, &bytes[..bytes.len() / 2]).unwrap();
    refused(&[&short, &b], "truncated");
    let junk = tmp("junk.omisacc");
    std::fs::write(&junk, b"hello").unwrap();
    refused(&[&junk], "magic");
}

//! Optimal MIS against power by wall time, in one process (pipelines built
//! once): PAIRS alternating renders of SIZE² at SPP, each timed as
//! `Renderer::render` is (sample passes, then the image: solve and readback).
//! The order alternates (P O, O P, …) so a drift in machine load hits both.
//! A 5th argument `power` compares power with itself instead (an A/A run:
//! what the machine's noise alone gives).
//! usage: overhead_probe SIZE SPP [cornell|ml|SCENE.gltf] [PAIRS] [optimal|power]
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Method, Settings};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let size: u32 = a.get(1).map_or(Ok(256), |s| s.parse())?;
    let spp: u32 = a.get(2).map_or(Ok(64), |s| s.parse())?;
    let scene = match a.get(3).map(|s| s.as_str()) {
        Some("ml") => Scene::many_lights(),
        Some(f) if f.ends_with(".gltf") => omis::scene::Scene::load(Some(std::path::Path::new(f)))?,
        _ => Scene::cornell(),
    };
    let pairs: usize = a.get(4).map_or(Ok(8), |s| s.parse())?;
    let other = if a.get(5).map(|s| s.as_str()) == Some("power") { Method::Power } else { Method::Optimal };
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    let r = Renderer::new(&gpu, &pl, &scene)?;
    let settings =
        |m: Method, seed: u32| Settings { seed, samples: omis::settings::default_samples(scene.emitters.len()), ..Settings::new(size, size, spp, m) };
    // (wall, CPU, wall of the image alone) seconds of one render.
    let time = |m: Method, seed: u32| -> anyhow::Result<(f64, f64, f64)> {
        let mut p = r.start(&settings(m, seed))?;
        let c0 = cpu_seconds();
        let t0 = Instant::now();
        p.finish(&mut |_, _| {})?;
        let t1 = Instant::now();
        p.image()?;
        let c2 = cpu_seconds();
        Ok((t0.elapsed().as_secs_f64(), c2 - c0, t1.elapsed().as_secs_f64()))
    };
    for m in [Method::Power, Method::Optimal] {
        time(m, 0)?; // warm-up: JIT, caches
    }
    // Index 1 of each pair is `other`.
    println!("{} {size}x{size} {spp} spp on {}; \"optimal\" below is {other:?}", scene.name, gpu.info.name);
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for k in 0..pairs {
        let order = if k % 2 == 0 { [0, 1] } else { [1, 0] };
        let mut t = [(0.0, 0.0, 0.0); 2];
        for i in order {
            t[i] = time([Method::Power, other][i], 1 + k as u32)?;
        }
        println!(
            "pair {k}: wall power {:.3} s, optimal {:.3} s, ratio {:.3}; cpu power {:.2} s, optimal {:.2} s, ratio {:.3}; image (wall) power {:.1} ms, optimal {:.1} ms",
            t[0].0, t[1].0, t[1].0 / t[0].0, t[0].1, t[1].1, t[1].1 / t[0].1, t[0].2 * 1e3, t[1].2 * 1e3
        );
        wall.push(t[1].0 / t[0].0);
        cpu.push(t[1].1 / t[0].1);
    }
    // Finer interleaving: one render per method, stepped alternately one
    // dispatch-sized batch at a time, so load swings of a shared machine
    // (seconds) fall on both; sample passes only.
    let (mut p, mut o) = (r.start(&settings(Method::Power, 99))?, r.start(&settings(other, 99))?);
    let step = p.dispatch_spp();
    let mut t = [[0.0; 2]; 2];
    // Wall seconds of each batch, per method: a shared machine's other
    // tenants only ever add time, so the fastest batches are the least
    // disturbed.
    let mut batches: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let rounds = (pairs as u32 * spp / step).max(1);
    for k in 0..rounds {
        for i in [k % 2, 1 - k % 2] {
            let pr = if i == 0 { &mut p } else { &mut o };
            let (c0, t0) = (cpu_seconds(), Instant::now());
            pr.step(step)?;
            let dt = t0.elapsed().as_secs_f64();
            t[i as usize][0] += dt;
            t[i as usize][1] += cpu_seconds() - c0;
            batches[i as usize].push(dt);
        }
    }
    println!("interleaved, {rounds} batches of {step} spp each: optimal/power by wall time {:.3}, by cpu time {:.3}", t[1][0] / t[0][0], t[1][1] / t[0][1]);
    for b in &mut batches {
        b.sort_by(f64::total_cmp);
    }
    // Mean of the fastest quarter of each method's batches.
    let fast = |b: &[f64]| {
        let q = (b.len() / 4).max(1);
        b[..q].iter().sum::<f64>() / q as f64
    };
    println!(
        "fastest batch: power {:.4} s, optimal {:.4} s, ratio {:.3}; mean of the fastest quarter: ratio {:.3}",
        batches[0][0],
        batches[1][0],
        batches[1][0] / batches[0][0],
        fast(&batches[1]) / fast(&batches[0])
    );
    for (name, mut v) in [("wall", wall), ("cpu", cpu)] {
        v.sort_by(f64::total_cmp);
        println!("optimal/power by {name} time: median {:.3}, min {:.3}, max {:.3}", v[v.len() / 2], v[0], v[v.len() - 1]);
    }
    Ok(())
}

/// User + system seconds of this process so far, all threads (Linux
/// /proc/self/stat, 100 ticks/s): a CPU adapter's work without the time a
/// shared machine's other tenants took (steal); 0 elsewhere.
fn cpu_seconds() -> f64 {
    let ticks = || -> Option<f64> {
        let s = std::fs::read_to_string("/proc/self/stat").ok()?;
        let f: Vec<&str> = s.rsplit_once(')')?.1.split_whitespace().collect();
        Some(f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?)
    };
    ticks().unwrap_or(0.0) / 100.0
}

//! Adaptive allocation against fixed by sampling time, in one process
//! (kernels built once): each round starts one render per allocation
//! (optimal, the scene's default set, one seed per round) and steps them
//! alternately one dispatch-sized batch at a time, the adaptive ones
//! through their pilot and choices, so a shared machine's load swings fall
//! on all of them. Prints per round and as the median over rounds each
//! adaptive render's sampling time over the fixed one's, and its last
//! choice's predicted gain.
//! usage: allocation_probe SIZE SPP [cornell|SCENE.gltf] [MAX_DEPTH] [ROUNDS] [MIN_GAIN ...]
//! (MIN_GAIN: one adaptive render per value, `--allocation-min-gain`; default 1.1 and 0)
use omis::gpu::{AdapterChoice, GpuContext, Pipelines};
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Allocation, AllocationCosts, Method, PathDepth, Settings};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let size: u32 = a.get(1).map_or(Ok(96), |s| s.parse())?;
    let spp: u32 = a.get(2).map_or(Ok(256), |s| s.parse())?;
    let scene = match a.get(3).map(|s| s.as_str()) {
        Some(f) if f.ends_with(".gltf") => Scene::load(Some(std::path::Path::new(f)))?,
        _ => Scene::cornell(),
    };
    let max_depth: i32 = a.get(4).map_or(Ok(2), |s| s.parse())?;
    let rounds: u32 = a.get(5).map_or(Ok(5), |s| s.parse())?;
    let gains: Vec<f64> =
        if a.len() > 6 { a[6..].iter().map(|s| s.parse()).collect::<Result<_, _>>()? } else { vec![omis::settings::DEFAULT_ALLOCATION_MIN_GAIN, 0.0] };
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let pl = Pipelines::new(&gpu)?;
    let r = Renderer::new(&gpu, &pl, &scene)?;
    let settings = |allocation: Allocation, seed: u32| Settings {
        seed,
        samples: omis::settings::default_samples(scene.emitters.len()),
        path: PathDepth { max_depth, ..PathDepth::default() },
        allocation,
        ..Settings::new(size, size, spp, Method::Optimal)
    };
    let mut allocations = vec![Allocation::Fixed];
    allocations.extend(gains.iter().map(|&min_gain| Allocation::Adaptive {
        tile: omis::settings::DEFAULT_ALLOCATION_TILE,
        pilot_spp: omis::settings::DEFAULT_PILOT_SPP,
        costs: AllocationCosts::Rays,
        min_gain,
    }));
    println!("{} {size}x{size} D={max_depth} {spp} spp, {rounds} rounds on {}; adaptive at least gains {gains:?}", scene.name, gpu.info.name);
    let mut ratios = vec![Vec::new(); gains.len()];
    for round in 0..rounds {
        let mut jobs = allocations.iter().map(|al| r.start(&settings(al.clone(), 100 + round))).collect::<anyhow::Result<Vec<_>>>()?;
        for j in &mut jobs {
            j.warm_up()?;
        }
        let step = jobs[0].dispatch_spp().min(16);
        let mut seconds = vec![0.0; jobs.len()];
        let mut k = 0usize;
        while jobs.iter().any(|j| j.spp_done < spp) {
            // Each batch in a rotating order.
            let n = jobs.len();
            for i in (0..n).map(|i| (i + k) % n) {
                let left = spp - jobs[i].spp_done;
                if left > 0 {
                    let t0 = Instant::now();
                    jobs[i].step(step.min(left))?;
                    seconds[i] += t0.elapsed().as_secs_f64();
                }
            }
            k += 1;
        }
        let mut line = format!("round {round}: fixed {:.3} s", seconds[0]);
        for (i, g) in gains.iter().enumerate() {
            let ratio = seconds[i + 1] / seconds[0];
            ratios[i].push(ratio);
            let (gain, kept) = jobs[i + 1].allocation_gain().unwrap_or((None, false));
            line += &format!("; min gain {g}: {:.3} s, {ratio:.3} of fixed (predicted {gain:.3?}, kept {kept})", seconds[i + 1]);
        }
        println!("{line}");
    }
    for (g, mut v) in gains.iter().zip(ratios) {
        v.sort_by(f64::total_cmp);
        println!("min gain {g}: adaptive/fixed sampling time, median {:.3} (min {:.3}, max {:.3})", v[v.len() / 2], v[0], v[v.len() - 1]);
    }
    Ok(())
}

//! Accumulation precision: f32 atomic sums after 1e5 camera samples per
//! pixel against f64 CPU sums of the same samples.

use crate::common;

use common::gpu;
use omis::pixel_layout::{a_index, b_index, optimal_sums, PixelLayout};
use omis::reference;
use omis::render::Renderer;
use omis::scene::Scene;
use omis::settings::{Estimator, Method, Settings};

#[test]
fn f32_sums_after_1e5_samples_stay_close_to_f64() {
    let g = gpu();
    let scene = Scene::cornell();
    let r = Renderer::new(&g.ctx, &g.pass, &scene).unwrap();
    // Four pixels on the lit floor and walls.
    let (w, h, spp) = (2u32, 2u32, 100_000u32);
    let mut s = Settings { seed: 31, ..Settings::new(w, h, spp, Method::Optimal) };
    s.width = w;
    let mut p = r.start(&s).unwrap();
    p.finish(&mut |_, _| {}).unwrap();
    let sums = p.sums().unwrap();
    let set = s.technique_set().unwrap();
    let n = set.len();
    let st = PixelLayout::direct(Estimator::Optimal, n).sums_stride();
    let cpu_integrator = reference::Integrator::new(&scene);
    let mut worst: f64 = 0.0;
    for px in 0..(w * h) as usize {
        let cpu = cpu_integrator.pixel(&s, &set, px as u32 % w, px as u32 / w).sums;
        let gpu_px = &sums[px * st..(px + 1) * st];
        let derived = optimal_sums(&gpu_px.iter().map(|&v| v as f64).collect::<Vec<_>>(), &set.counts());
        let mut pairs = vec![(gpu_px[3] as f64, cpu.count), (derived.sum_fs.y, cpu.sum_fs.y)];
        for j in 0..n {
            pairs.push((derived.sum_w[j], cpu.sum_w[j]));
            pairs.push((gpu_px[b_index(n, j) + 1] as f64, cpu.b[j].y));
            for k in j..n {
                pairs.push((gpu_px[a_index(n, j, k)] as f64, cpu.a[j][k]));
            }
        }
        for (g, c) in pairs {
            if c.abs() > 0.0 {
                worst = worst.max((g - c).abs() / c.abs());
            }
        }
    }
    println!("worst relative error of f32 sums after {spp} samples: {worst:.3e}");
    // Measured 9.1e-5 on lavapipe (README): direct f32 atomic adds round
    // randomly, so the error grows like √N·ε, far from the worst case N·ε/2.
    assert!(worst < 1e-3, "worst relative error {worst:.3e}");
}

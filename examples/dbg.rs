use omis::settings::{Method, Settings};
fn main() {
    let text = omis::scene::stress::stress_scenes().into_iter().find(|s| s.0 == "background").unwrap().1;
    let scene = omis::scene::load_gltf_slice(text.as_bytes(), "bg").unwrap();
    let gpu = omis::gpu::GpuContext::new(&Default::default()).unwrap();
    let pl = omis::gpu::Pipelines::new(&gpu).unwrap();
    let r = omis::render::Renderer::new(&gpu, &pl, &scene).unwrap();
    let s = Settings { seed: 5, ..Settings::new(32, 32, 64, Method::Balance) };
    let (img, _) = r.render(&s, &mut |_, _| {}).unwrap();
    let cpu = omis::reference::render(&scene, &s).unwrap();
    let mut rows = String::new();
    for y in 0..32 { for x in 0..32 { let i = y*32+x; let g = img.pixels[i][0] as f64; let c = cpu.mean[i].x; rows.push(if (g-c).abs() > 0.05*c.abs()+1e-3 { if g > c {'+'} else {'-'} } else if c > 0.0 {'.'} else {' '}); } rows.push('\n'); }
    println!("{rows}");
}

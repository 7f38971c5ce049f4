//! Render the embedded Cornell box with the CPU reference (debug aid).
use omis::settings::{Method, Settings};
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let size: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(128);
    let spp: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(16);
    let method = Method::parse(args.get(3).map(|s| s.as_str()).unwrap_or("power"))?;
    let scene = match args.get(4) {
        Some(p) => omis::scene::load_gltf_file(p.as_ref())?,
        None => omis::scene::Scene::cornell(),
    };
    let s = Settings::new(size, size, spp, method);
    let t = std::time::Instant::now();
    let r = omis::reference::render(&scene, &s)?;
    eprintln!("{:.2}s", t.elapsed().as_secs_f64());
    let img = omis::util::image::Image { width: size, height: size, pixels: r.mean.iter().map(|m| m.as_vec3().to_array()).collect() };
    omis::output::write_png(&img, "cpu.png".as_ref())?;
    omis::output::write_exr(&img, "cpu.exr".as_ref())
}

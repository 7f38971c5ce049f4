use omis::settings::{Method, Settings};
use omis::mis::{Technique, Selection};
fn main() {
    let s = omis::scene::Scene::many_lights();
    for (name, m, spp) in [("power", Method::Single(Technique::LIGHT_POWER), 2048), ("trained", Method::Single(Technique::Light(Selection::Trained)), 2048), ("trained8k", Method::Single(Technique::Light(Selection::Trained)), 8192), ("uniform", Method::Single(Technique::Light(Selection::Uniform)), 2048)] {
        let st = Settings { seed: 5, ..Settings::new(24, 16, spp, m) };
        let r = omis::reference::render(&s, &st).unwrap();
        let mut b0 = 0.0; let mut v0 = 0.0;
        for y in 0..4 { for x in 0..4 { let p = r.mean[y*24+x]; b0 += (p.x+p.y+p.z)/16.0; let v = r.var_of_mean[y*24+x]; v0 += (v.x.sqrt()+v.y.sqrt()+v.z.sqrt()).powi(2)/256.0; } }
        let tot: f64 = r.mean.iter().map(|p| p.x+p.y+p.z).sum::<f64>() / 384.0;
        println!("{name:10} block0 {b0:.5} ± {:.5}   image mean {tot:.5}", v0.sqrt());
    }
}

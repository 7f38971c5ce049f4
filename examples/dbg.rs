fn main() {
    let img = image::open("/tmp/cpu.png").unwrap().to_rgb8();
    for y in 34..46 { let mut l = String::new(); for x in 95..160 { let p = img.get_pixel(x, y); l.push(if p[0] > 200 { '#' } else if p[0] > 50 { '+' } else { '.' }); } println!("{l}"); }
    let img = omis::output::read_exr("/tmp/cpu.exr".as_ref()).unwrap();
    for y in 36..38 { for x in 120..126 { print!("{:?} ", img.pixels[y * 256 + x]); } println!(); }
}

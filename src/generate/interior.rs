//! Generators of the big scenes that real-scene speed is measured on
//! (`omis gen-scene NAME OUT.gltf`; not shipped: they are megabytes):
//!
//! - `staircase`: an interior like the paper's staircase scene — a two-storey
//!   hall with a flight of 24 steps, balustrades of turned balusters and
//!   handrails, a landing, a doorway into a dim side room, a wall of
//!   bookshelves, and 14 emitters from small ceiling spots to two large
//!   window panels (≈ 30k triangles).
//! - `million`: a hall whose floor is a bumpy height field of 1,008,200
//!   triangles under a window panel and two spots (occlusion from the bumps).
//!
//! Units are metres, +y is up; every emitter is one-sided.

use super::cornell::{lambert, Builder, V3};
use serde_json::{json, Value};

/// Triangles of one mesh: positions and u32 indices, counter-clockwise seen
/// from the front.
#[derive(Default)]
pub(super) struct Mesh {
    pub pos: Vec<V3>,
    pub idx: Vec<u32>,
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

impl Mesh {
    fn vertex(&mut self, p: V3) -> u32 {
        self.pos.push(p);
        (self.pos.len() - 1) as u32
    }

    /// A quad given by its corners in order; its front faces `n`.
    pub fn quad(&mut self, c: [V3; 4], n: V3) {
        let e1 = [c[1][0] - c[0][0], c[1][1] - c[0][1], c[1][2] - c[0][2]];
        let e2 = [c[2][0] - c[0][0], c[2][1] - c[0][1], c[2][2] - c[0][2]];
        let cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        let ccw = cr[0] * n[0] + cr[1] * n[1] + cr[2] * n[2] > 0.0;
        let v: Vec<u32> = c.iter().map(|&p| self.vertex(p)).collect();
        let order = if ccw { [0, 1, 2, 0, 2, 3] } else { [0, 2, 1, 0, 3, 2] };
        self.idx.extend(order.iter().map(|&o| v[o]));
    }

    /// A grid of `nu × nv` quads over the parallelogram o + s·u + t·v, front `n`.
    pub fn grid(&mut self, o: V3, u: V3, v: V3, nu: usize, nv: usize, n: V3) {
        for i in 0..nu {
            for j in 0..nv {
                let p = |a: usize, b: usize| add(o, add(scale(u, a as f32 / nu as f32), scale(v, b as f32 / nv as f32)));
                self.quad([p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)], n);
            }
        }
    }

    /// An axis-aligned box facing outwards (all six faces).
    pub fn cuboid(&mut self, lo: V3, hi: V3) {
        let [x0, y0, z0] = lo;
        let [x1, y1, z1] = hi;
        self.quad([[x0, y1, z0], [x1, y1, z0], [x1, y1, z1], [x0, y1, z1]], [0.0, 1.0, 0.0]);
        self.quad([[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]], [0.0, -1.0, 0.0]);
        self.quad([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0]], [0.0, 0.0, -1.0]);
        self.quad([[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], [0.0, 0.0, 1.0]);
        self.quad([[x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]], [-1.0, 0.0, 0.0]);
        self.quad([[x1, y0, z0], [x1, y0, z1], [x1, y1, z1], [x1, y1, z0]], [1.0, 0.0, 0.0]);
    }

    /// A sphere of radius `r` about `c`: `seg` sides, `rings` bands, the poles
    /// single vertices (no degenerate triangles); faces outward.
    pub fn sphere(&mut self, c: V3, r: f32, seg: usize, rings: usize) {
        let north = self.vertex([c[0], c[1] + r, c[2]]);
        let first = self.pos.len() as u32;
        for k in 1..rings {
            let th = std::f32::consts::PI * k as f32 / rings as f32;
            for s in 0..seg {
                let a = std::f32::consts::TAU * s as f32 / seg as f32;
                self.vertex([c[0] + r * th.sin() * a.cos(), c[1] + r * th.cos(), c[2] + r * th.sin() * a.sin()]);
            }
        }
        let south = self.vertex([c[0], c[1] - r, c[2]]);
        let at = |k: usize, s: usize| first + (k * seg + s % seg) as u32;
        for s in 0..seg {
            // Counter-clockwise seen from outside.
            self.idx.extend([north, at(0, s + 1), at(0, s)]);
            self.idx.extend([south, at(rings - 2, s), at(rings - 2, s + 1)]);
        }
        for k in 0..rings - 2 {
            for s in 0..seg {
                self.idx.extend([at(k, s), at(k, s + 1), at(k + 1, s + 1), at(k, s), at(k + 1, s + 1), at(k + 1, s)]);
            }
        }
    }

    /// A turned baluster: a surface of revolution about the vertical through
    /// `base`, radius `r(t)` for t ∈ [0, 1] over `height`, `seg` sides, `rings` bands.
    pub fn lathe(&mut self, base: V3, height: f32, seg: usize, rings: usize, r: impl Fn(f32) -> f32) {
        let first = self.pos.len() as u32;
        for k in 0..=rings {
            let t = k as f32 / rings as f32;
            for s in 0..seg {
                let a = std::f32::consts::TAU * s as f32 / seg as f32;
                self.vertex([base[0] + r(t) * a.cos(), base[1] + t * height, base[2] + r(t) * a.sin()]);
            }
        }
        let at = |k: usize, s: usize| first + (k * seg + s % seg) as u32;
        for k in 0..rings {
            for s in 0..seg {
                // Outward: counter-clockwise seen from outside.
                self.idx.extend([at(k, s), at(k + 1, s), at(k + 1, s + 1), at(k, s), at(k + 1, s + 1), at(k, s + 1)]);
            }
        }
    }

    /// A tube of radius `r` along the polyline `path`, `seg` sides.
    pub fn tube(&mut self, path: &[V3], r: f32, seg: usize) {
        let first = self.pos.len() as u32;
        for (k, &p) in path.iter().enumerate() {
            let d = if k + 1 < path.len() { sub(path[k + 1], p) } else { sub(p, path[k - 1]) };
            let d = normalize(d);
            let side = normalize(cross(d, [0.0, 1.0, 0.0]));
            let up = cross(side, d);
            for s in 0..seg {
                let a = std::f32::consts::TAU * s as f32 / seg as f32;
                self.vertex(add(p, add(scale(side, r * a.cos()), scale(up, r * a.sin()))));
            }
        }
        let at = |k: usize, s: usize| first + (k * seg + s % seg) as u32;
        for k in 0..path.len() - 1 {
            for s in 0..seg {
                self.idx.extend([at(k, s), at(k, s + 1), at(k + 1, s + 1), at(k, s), at(k + 1, s + 1), at(k + 1, s)]);
            }
        }
    }

    /// A downward-facing disc (a spot light's face) of `seg` triangles.
    pub fn disc_down(&mut self, c: V3, r: f32, seg: usize) {
        let centre = self.vertex(c);
        let first = self.pos.len() as u32;
        for s in 0..seg {
            let a = std::f32::consts::TAU * s as f32 / seg as f32;
            self.vertex([c[0] + r * a.cos(), c[1], c[2] + r * a.sin()]);
        }
        for s in 0..seg as u32 {
            // Seen from below (−y) counter-clockwise.
            self.idx.extend([centre, first + s, first + (s + 1) % seg as u32]);
        }
    }
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalize(a: V3) -> V3 {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt().max(1e-20);
    scale(a, 1.0 / l)
}

pub(super) fn emitter(name: &str, rgb: V3, strength: f32) -> Value {
    json!({
        "name": name,
        "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
        "emissiveFactor": rgb,
        "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": strength }, "KHR_materials_specular": { "specularFactor": 0.0 } }
    })
}

/// A camera node at `eye` looking at `at` (+y up).
pub(super) fn camera_node(eye: V3, at: V3) -> Value {
    let f = normalize(sub(at, eye));
    let r = normalize(cross(f, [0.0, 1.0, 0.0]));
    let u = cross(r, f);
    // Columns: right, up, −forward (the camera looks down its −z).
    let m = [r, u, scale(f, -1.0)];
    let (m00, m11, m22) = (m[0][0], m[1][1], m[2][2]);
    let tr = m00 + m11 + m22;
    let (x, y, z, w);
    if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        w = 0.25 * s;
        x = (m[1][2] - m[2][1]) / s;
        y = (m[2][0] - m[0][2]) / s;
        z = (m[0][1] - m[1][0]) / s;
    } else if m00 > m11 && m00 > m22 {
        let s = (1.0 + m00 - m11 - m22).sqrt() * 2.0;
        w = (m[1][2] - m[2][1]) / s;
        x = 0.25 * s;
        y = (m[1][0] + m[0][1]) / s;
        z = (m[2][0] + m[0][2]) / s;
    } else if m11 > m22 {
        let s = (1.0 + m11 - m00 - m22).sqrt() * 2.0;
        w = (m[2][0] - m[0][2]) / s;
        x = (m[1][0] + m[0][1]) / s;
        y = 0.25 * s;
        z = (m[2][1] + m[1][2]) / s;
    } else {
        let s = (1.0 + m22 - m00 - m11).sqrt() * 2.0;
        w = (m[0][1] - m[1][0]) / s;
        x = (m[2][0] + m[0][2]) / s;
        y = (m[2][1] + m[1][2]) / s;
        z = 0.25 * s;
    }
    json!({ "name": "camera", "camera": 0, "translation": eye, "rotation": [x, y, z, w] })
}

/// The staircase interior: (glTF text, its .bin buffer) with the buffer's
/// file name `bin_uri`.
pub fn staircase(bin_uri: &str) -> (String, Vec<u8>) {
    let mut b = Builder::new();
    let mut materials = vec![
        lambert("plaster", [0.72, 0.7, 0.66]),
        lambert("floorboards", [0.45, 0.32, 0.2]),
        lambert("stone", [0.6, 0.58, 0.55]),
        lambert("wood", [0.35, 0.2, 0.1]),
        lambert("books", [0.5, 0.15, 0.12]),
        lambert("side-room", [0.5, 0.55, 0.6]),
    ];
    let mut meshes: Vec<(String, Mesh, usize)> = Vec::new();
    let (x1, y1, z1) = (8.0f32, 6.0f32, 5.0f32);
    // The hall's shell, tessellated like a real model's walls.
    let mut shell = Mesh::default();
    shell.grid([0.0, y1, 0.0], [x1, 0.0, 0.0], [0.0, 0.0, z1], 16, 10, [0.0, -1.0, 0.0]);
    shell.grid([0.0, 0.0, 0.0], [x1, 0.0, 0.0], [0.0, y1, 0.0], 16, 12, [0.0, 0.0, 1.0]);
    shell.grid([0.0, 0.0, z1], [x1, 0.0, 0.0], [0.0, y1, 0.0], 16, 12, [0.0, 0.0, -1.0]);
    shell.grid([0.0, 0.0, 0.0], [0.0, 0.0, z1], [0.0, y1, 0.0], 10, 12, [1.0, 0.0, 0.0]);
    // The wall to the side room at x = 8, with a doorway z ∈ [3.6, 4.6], y < 2.2.
    for (lo, hi) in [([x1, 0.0, 0.0], [x1, y1, 3.6]), ([x1, 0.0, 4.6], [x1, y1, z1]), ([x1, 2.2, 3.6], [x1, y1, 4.6])] {
        let (o, u, v) = ([lo[0], lo[1], lo[2]], [0.0, 0.0, hi[2] - lo[2]], [0.0, hi[1] - lo[1], 0.0]);
        shell.grid(o, u, v, 6, 6, [-1.0, 0.0, 0.0]);
    }
    meshes.push(("shell".into(), shell, 0));
    let mut floor = Mesh::default();
    floor.grid([0.0, 0.0, 0.0], [x1, 0.0, 0.0], [0.0, 0.0, z1], 40, 25, [0.0, 1.0, 0.0]);
    meshes.push(("floor".into(), floor, 1));
    // The flight: 24 steps along +x from x = 1 to 5.8, rising to the landing at y = 3.
    let (steps, run, rise, z_lo, z_hi) = (24usize, 0.2f32, 0.125f32, 0.3f32, 1.5f32);
    let mut stair = Mesh::default();
    for k in 0..steps {
        let x = 1.0 + k as f32 * run;
        stair.cuboid([x, 0.0, z_lo], [x + run, (k + 1) as f32 * rise, z_hi]);
    }
    // The landing slab along the far wall, at the flight's top.
    let top = steps as f32 * rise;
    stair.cuboid([1.0 + steps as f32 * run, top - 0.15, 0.0], [x1, top, z1 * 0.55]);
    meshes.push(("stair".into(), stair, 2));
    // Balusters: two per step on the open side, and along the landing's edge.
    let mut rails = Mesh::default();
    let profile = |t: f32| 0.03 + 0.012 * (t * 9.0).sin().abs() + if !(0.08..=0.92).contains(&t) { 0.015 } else { 0.0 };
    let mut rail_path = Vec::new();
    for k in 0..steps {
        for h in 0..2 {
            let x = 1.0 + k as f32 * run + (h as f32 + 0.5) * run / 2.0;
            let y = (k + 1) as f32 * rise;
            rails.lathe([x, y, z_hi - 0.06], 0.9, 12, 10, profile);
        }
    }
    for k in 0..=steps {
        rail_path.push([1.0 + k as f32 * run, 0.95 + k as f32 * rise, z_hi - 0.06]);
    }
    rails.tube(&rail_path, 0.035, 12);
    let landing_z = z1 * 0.55;
    let mut landing_path = Vec::new();
    for k in 0..20 {
        let x = 1.0 + steps as f32 * run + 0.05 + k as f32 * 0.11;
        rails.lathe([x, top, landing_z - 0.06], 0.9, 12, 10, profile);
        landing_path.push([x, top + 0.95, landing_z - 0.06]);
    }
    rails.tube(&landing_path, 0.035, 12);
    // A wall rail on the other side of the flight.
    let wall_path: Vec<V3> = (0..=steps).map(|k| [1.0 + k as f32 * run, 0.9 + k as f32 * rise, 0.08]).collect();
    rails.tube(&wall_path, 0.03, 10);
    meshes.push(("balustrade".into(), rails, 3));
    // Bookshelves along z = 5 under the landing's far end: boards and books.
    let mut shelf = Mesh::default();
    let mut books = Mesh::default();
    for row in 0..6 {
        let y = 0.05 + row as f32 * 0.4;
        shelf.cuboid([0.3, y - 0.03, z1 - 0.35], [3.9, y, z1 - 0.02]);
        let mut x = 0.32;
        let mut k = 0u32;
        while x < 3.85 {
            let w = 0.025 + 0.02 * ((k * 7 + row * 3) % 5) as f32 / 4.0;
            let h = 0.22 + 0.1 * ((k * 5 + row) % 7) as f32 / 6.0;
            books.cuboid([x, y, z1 - 0.32 + 0.02 * (k % 3) as f32], [x + w - 0.003, y + h, z1 - 0.05]);
            x += w;
            k += 1;
        }
    }
    meshes.push(("shelves".into(), shelf, 3));
    meshes.push(("books".into(), books, 4));
    // The dim side room beyond the doorway: x ∈ [8, 11].
    let mut side = Mesh::default();
    side.grid([x1, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, z1], 12, 20, [0.0, 1.0, 0.0]);
    side.grid([x1, 3.0, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, z1], 12, 20, [0.0, -1.0, 0.0]);
    side.grid([x1, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 3.0, 0.0], 12, 12, [0.0, 0.0, 1.0]);
    side.grid([x1, 0.0, z1], [3.0, 0.0, 0.0], [0.0, 3.0, 0.0], 12, 12, [0.0, 0.0, -1.0]);
    side.grid([x1 + 3.0, 0.0, 0.0], [0.0, 0.0, z1], [0.0, 3.0, 0.0], 20, 12, [-1.0, 0.0, 0.0]);
    side.grid([x1 + 0.1, 0.0, 0.0], [0.0, 0.0, 3.6], [0.0, 3.0, 0.0], 12, 12, [1.0, 0.0, 0.0]);
    side.grid([x1 + 0.1, 0.0, 4.6], [0.0, 0.0, 0.4], [0.0, 3.0, 0.0], 2, 12, [1.0, 0.0, 0.0]);
    side.cuboid([x1 + 1.0, 0.0, 1.0], [x1 + 2.2, 0.8, 2.4]);
    meshes.push(("side room".into(), side, 5));
    let mut nodes = Vec::new();
    for (name, m, mat) in &meshes {
        let id = b.mesh_indexed(name, &m.pos, &m.idx, *mat);
        nodes.push(json!({ "name": name, "mesh": id }));
    }
    // Emitters: 8 ceiling spots (strengths 0.3 … 60), a chandelier of 3 small
    // discs, two window panels on the x = 0 wall (facing +x) and one dim lamp
    // in the side room.
    let mut lights: Vec<(String, Mesh, Value)> = Vec::new();
    for k in 0..8 {
        let mut m = Mesh::default();
        let (x, z) = (1.0 + (k % 4) as f32 * 1.9, 1.2 + (k / 4) as f32 * 2.6);
        m.disc_down([x, y1 - 0.01, z], 0.08, 16);
        let s = 0.3 * 200f32.powf(k as f32 / 7.0);
        lights.push((format!("spot{k}"), m, emitter(&format!("spot{k}"), [1.0, 0.9, 0.75], s)));
    }
    for k in 0..3 {
        let mut m = Mesh::default();
        let a = std::f32::consts::TAU * k as f32 / 3.0;
        m.disc_down([4.0 + 0.35 * a.cos(), 4.2, 2.5 + 0.35 * a.sin()], 0.05, 12);
        lights.push((format!("chandelier{k}"), m, emitter(&format!("chandelier{k}"), [1.0, 0.8, 0.55], 40.0)));
    }
    for (k, (z0, zz)) in [(0.6f32, 2.0f32), (2.8, 4.4)].into_iter().enumerate() {
        let mut m = Mesh::default();
        m.quad([[0.01, 1.0, z0], [0.01, 1.0, zz], [0.01, 4.5, zz], [0.01, 4.5, z0]], [1.0, 0.0, 0.0]);
        lights.push((format!("window{k}"), m, emitter(&format!("window{k}"), [0.75, 0.85, 1.0], 2.5)));
    }
    let mut dim = Mesh::default();
    dim.disc_down([x1 + 1.6, 2.99, 3.0], 0.1, 16);
    lights.push(("side-lamp".into(), dim, emitter("side-lamp", [1.0, 0.7, 0.4], 6.0)));
    for (name, m, mat) in lights {
        materials.push(mat);
        let id = b.mesh_indexed(&name, &m.pos, &m.idx, materials.len() - 1);
        nodes.push(json!({ "name": name, "mesh": id }));
    }
    nodes.push(camera_node([6.6, 4.2, 4.7], [2.6, 1.0, 1.4]));
    b.document_with_bin("omis staircase generator (src/generate/interior.rs)", nodes, materials, 0.9, 1.0, bin_uri)
}

/// The million-triangle hall: (glTF text, its .bin buffer).
pub fn million(bin_uri: &str) -> (String, Vec<u8>) {
    let mut b = Builder::new();
    let mut materials = vec![lambert("ground", [0.55, 0.5, 0.45]), lambert("walls", [0.7, 0.7, 0.7])];
    let n = 710usize; // 2 · 710² = 1,008,200 triangles
    let (w, d) = (20.0f32, 20.0f32);
    let height = |x: f32, z: f32| 0.25 * ((x * 1.7).sin() * (z * 1.3).cos()) + 0.08 * ((x * 7.1 + z * 3.3).sin());
    let mut ground = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (w * i as f32 / n as f32, d * j as f32 / n as f32);
            ground.pos.push([x, height(x, z), z]);
        }
    }
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            // Counter-clockwise seen from above (+y).
            ground.idx.extend([at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    let mut walls = Mesh::default();
    let h = 6.0;
    walls.quad([[0.0, h, 0.0], [w, h, 0.0], [w, h, d], [0.0, h, d]], [0.0, -1.0, 0.0]);
    walls.quad([[0.0, -1.0, 0.0], [w, -1.0, 0.0], [w, h, 0.0], [0.0, h, 0.0]], [0.0, 0.0, 1.0]);
    walls.quad([[0.0, -1.0, d], [w, -1.0, d], [w, h, d], [0.0, h, d]], [0.0, 0.0, -1.0]);
    walls.quad([[w, -1.0, 0.0], [w, -1.0, d], [w, h, d], [w, h, 0.0]], [-1.0, 0.0, 0.0]);
    let gi = b.mesh_indexed("ground", &ground.pos, &ground.idx, 0);
    let wi = b.mesh_indexed("walls", &walls.pos, &walls.idx, 1);
    let mut nodes = vec![json!({ "name": "ground", "mesh": gi }), json!({ "name": "walls", "mesh": wi })];
    let mut window = Mesh::default();
    window.quad([[0.01, 0.5, 4.0], [0.01, 0.5, 16.0], [0.01, 4.0, 16.0], [0.01, 4.0, 4.0]], [1.0, 0.0, 0.0]);
    let mut spots: Vec<(String, Mesh, Value)> = vec![("window".into(), window, emitter("window", [0.8, 0.9, 1.0], 3.0))];
    for (k, (x, z, s)) in [(6.0f32, 6.0f32, 200.0f32), (14.0, 13.0, 60.0)].into_iter().enumerate() {
        let mut m = Mesh::default();
        m.disc_down([x, h - 0.01, z], 0.1, 16);
        spots.push((format!("spot{k}"), m, emitter(&format!("spot{k}"), [1.0, 0.85, 0.7], s)));
    }
    for (name, m, mat) in spots {
        materials.push(mat);
        let id = b.mesh_indexed(&name, &m.pos, &m.idx, materials.len() - 1);
        nodes.push(json!({ "name": name, "mesh": id }));
    }
    nodes.push(camera_node([18.5, 2.2, 18.5], [6.0, 0.0, 7.0]));
    b.document_with_bin("omis million-triangle generator (src/generate/interior.rs)", nodes, materials, 0.9, 1.0, bin_uri)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_staircase_is_big_and_many_lit() {
        let (text, bin) = staircase("staircase.bin");
        let dir = std::env::temp_dir().join(format!("omis-staircase-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("staircase.gltf"), &text).unwrap();
        std::fs::write(dir.join("staircase.bin"), &bin).unwrap();
        let s = crate::scene::load_gltf_file(&dir.join("staircase.gltf")).unwrap();
        assert!(s.triangles.len() >= 25_000, "{} triangles", s.triangles.len());
        assert!(s.emitters.len() >= 10, "{} emitters", s.emitters.len());
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn the_million_scene_has_a_million_triangles() {
        let (text, bin) = million("million.bin");
        let doc: Value = serde_json::from_str(&text).unwrap();
        let tris: u64 = doc["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| doc["accessors"][m["primitives"][0]["indices"].as_u64().unwrap() as usize]["count"].as_u64().unwrap() / 3)
            .sum();
        assert!(tris >= 1_000_000, "{tris}");
        assert!(bin.len() > 12_000_000);
        assert_eq!(doc["buffers"][0]["uri"], "million.bin");
    }
}

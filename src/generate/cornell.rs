//! Generator of the Cornell boxes shipped in assets/ (`assets/cornell.gltf`,
//! `assets/cornell-glossy.gltf`). Regenerate with `omis gen-assets assets`;
//! a test checks that the shipped files equal this generator's output.
//!
//! Box interior: x ∈ [−1, 1], y ∈ [0, 2], z ∈ [−1, 1], open towards +z where
//! the camera stands. Walls face inwards; the light is a one-sided quad just
//! under the ceiling, facing down. The two blocks are unit cubes placed with
//! TRS node transforms, so loading them exercises the node hierarchy.

use serde_json::{json, Value};

pub(super) type V3 = [f32; 3];

/// A tiny glTF writer for the generated assets.
#[derive(Default)]
pub struct Builder {
    pub bin: Vec<u8>,
    pub accessors: Vec<Value>,
    pub views: Vec<Value>,
    pub meshes: Vec<Value>,
}

impl Builder {
    pub fn new() -> Builder {
        Builder { bin: Vec::new(), accessors: Vec::new(), views: Vec::new(), meshes: Vec::new() }
    }

    /// The finished glTF text: one scene of all `nodes`, one perspective
    /// camera, the buffer as a data URI.
    pub fn document(self, generator: &str, nodes: Vec<Value>, materials: Vec<Value>, yfov: f64, aspect: f64) -> String {
        let uri = format!("data:application/octet-stream;base64,{}", base64(&self.bin));
        self.document_with_bin(generator, nodes, materials, yfov, aspect, &uri).0
    }

    /// The finished glTF text with its buffer at `bin_uri` (a separate file
    /// for scenes of megabytes): (text, buffer bytes).
    pub fn document_with_bin(self, generator: &str, nodes: Vec<Value>, materials: Vec<Value>, yfov: f64, aspect: f64, bin_uri: &str) -> (String, Vec<u8>) {
        let (doc, bin) = self.document_value(generator, nodes, materials, yfov, aspect, bin_uri);
        (serde_json::to_string_pretty(&doc).expect("json") + "\n", bin)
    }

    /// The finished glTF document as JSON, with its buffer at `bin_uri`.
    pub fn document_value(self, generator: &str, nodes: Vec<Value>, materials: Vec<Value>, yfov: f64, aspect: f64, bin_uri: &str) -> (Value, Vec<u8>) {
        let doc = json!({
            "asset": { "version": "2.0", "generator": generator },
            "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_materials_specular"],
            "scene": 0,
            "scenes": [{ "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
            "nodes": nodes,
            "cameras": [{ "type": "perspective", "perspective": { "yfov": yfov, "aspectRatio": aspect, "znear": 0.01 } }],
            "meshes": self.meshes,
            "materials": materials,
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [{ "byteLength": self.bin.len(), "uri": bin_uri }],
        });
        (doc, self.bin)
    }

    /// Add an indexed triangle mesh (u32 indices, counter-clockwise = front).
    pub fn mesh_indexed(&mut self, name: &str, pos: &[V3], idx: &[u32], material: usize) -> usize {
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in pos {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let p_acc = self.view_accessor(bytemuck::cast_slice(pos), 5126, pos.len(), "VEC3", 34962, Some((lo, hi)));
        let i_acc = self.view_accessor(bytemuck::cast_slice(idx), 5125, idx.len(), "SCALAR", 34963, None);
        self.meshes.push(json!({ "name": name, "primitives": [{ "attributes": { "POSITION": p_acc }, "indices": i_acc, "material": material }] }));
        self.meshes.len() - 1
    }

    /// Add a mesh made of quads, each given as 4 corners in order around the
    /// quad and the normal its front face must have.
    pub fn mesh(&mut self, name: &str, quads: &[([V3; 4], V3)], material: usize) -> usize {
        let mut pos: Vec<V3> = Vec::new();
        let mut uv: Vec<[f32; 2]> = Vec::new();
        let mut idx: Vec<u16> = Vec::new();
        for (c, n) in quads {
            let e1 = sub(c[1], c[0]);
            let e2 = sub(c[2], c[0]);
            let cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
            let ccw = cr[0] * n[0] + cr[1] * n[1] + cr[2] * n[2] > 0.0;
            let base = pos.len() as u16;
            pos.extend_from_slice(c);
            uv.extend_from_slice(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
            let order: [u16; 6] = if ccw { [0, 1, 2, 0, 2, 3] } else { [0, 2, 1, 0, 3, 2] };
            idx.extend(order.iter().map(|o| base + o));
        }
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &pos {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let p_acc = self.view_accessor(bytemuck::cast_slice(&pos), 5126, pos.len(), "VEC3", 34962, Some((lo, hi)));
        let t_acc = self.view_accessor(bytemuck::cast_slice(&uv), 5126, uv.len(), "VEC2", 34962, None);
        let i_acc = self.view_accessor(bytemuck::cast_slice(&idx), 5123, idx.len(), "SCALAR", 34963, None);
        self.meshes.push(json!({
            "name": name,
            "primitives": [{ "attributes": { "POSITION": p_acc, "TEXCOORD_0": t_acc }, "indices": i_acc, "material": material }]
        }));
        self.meshes.len() - 1
    }

    fn view_accessor(&mut self, bytes: &[u8], ctype: u32, count: usize, ty: &str, target: u32, minmax: Option<(V3, V3)>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target }));
        let mut acc = json!({ "bufferView": self.views.len() - 1, "componentType": ctype, "count": count, "type": ty });
        if let Some((lo, hi)) = minmax {
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Standard base64 (for data-URI buffers).
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

pub(super) fn lambert(name: &str, rgb: V3) -> Value {
    json!({
        "name": name,
        "pbrMetallicRoughness": { "baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
        "extensions": { "KHR_materials_specular": { "specularFactor": 0.0 } }
    })
}

/// Objects added to a Cornell box: they push their materials and return their nodes.
pub type Objects = fn(&mut Builder, &mut Vec<Value>) -> Vec<Value>;

/// Parameters of a Cornell-box variant (the shipped boxes and the stress
/// scenes of `scene::stress`).
#[derive(Clone, Debug)]
pub struct CornellOptions {
    /// Half sizes of the light quad (x, z) and its emissive strength.
    pub light_half: [f32; 2],
    pub light_strength: f32,
    /// GGX metal blocks and a glossy back wall, with the blocks' roughness.
    pub glossy: Option<(f32, f32)>,
    /// Camera node translation, rotation (quaternion) and vertical fov.
    pub camera: ([f32; 3], [f32; 4], f32),
    /// An emitter enclosed by the tall block: it lights nothing.
    pub occluded_emitter: bool,
    /// Objects instead of the blocks: they add their materials and return
    /// their nodes (the box with glass: `generate::glass`).
    pub objects: Option<Objects>,
}

impl CornellOptions {
    pub fn standard(glossy: bool) -> CornellOptions {
        CornellOptions {
            light_half: if glossy { [0.0625, 0.05] } else { [0.25, 0.2] },
            light_strength: if glossy { 240.0 } else { 15.0 },
            glossy: if glossy { Some((0.25, 0.1)) } else { None },
            camera: ([0.0, 1.0, 3.9], [0.0, 0.0, 0.0, 1.0], 0.6911),
            occluded_emitter: false,
            objects: None,
        }
    }
}

/// The glTF text of the Cornell box (`glossy`: GGX metal blocks, a glossy back
/// wall and a light of a quarter of the side at the same power).
pub fn cornell_gltf(glossy: bool) -> String {
    cornell_with(&CornellOptions::standard(glossy))
}

/// A Cornell-box variant.
pub fn cornell_with(o: &CornellOptions) -> String {
    let mut b = Builder::new();
    let mut materials = vec![lambert("white", [0.73, 0.73, 0.73]), lambert("red", [0.63, 0.065, 0.05]), lambert("green", [0.14, 0.45, 0.091])];
    let (half, strength) = (o.light_half, o.light_strength);
    materials.push(json!({
        "name": "light",
        "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
        "emissiveFactor": [1.0, 0.85, 0.6],
        "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": strength }, "KHR_materials_specular": { "specularFactor": 0.0 } }
    }));
    let block_materials = if let Some((r_gold, r_steel)) = o.glossy {
        materials.push(
            json!({ "name": "gold", "pbrMetallicRoughness": { "baseColorFactor": [1.0, 0.78, 0.34, 1.0], "metallicFactor": 1.0, "roughnessFactor": r_gold } }),
        );
        materials.push(
            json!({ "name": "steel", "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.85, 1.0], "metallicFactor": 1.0, "roughnessFactor": r_steel } }),
        );
        materials.push(json!({ "name": "glossy-white", "pbrMetallicRoughness": { "baseColorFactor": [0.73, 0.73, 0.73, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.3 } }));
        (4, 5, 6)
    } else {
        (0, 0, 0)
    };
    let up = [0.0, 1.0, 0.0];
    let down = [0.0, -1.0, 0.0];
    let floor = b.mesh("floor", &[([[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]], up)], 0);
    let ceiling = b.mesh("ceiling", &[([[-1.0, 2.0, -1.0], [1.0, 2.0, -1.0], [1.0, 2.0, 1.0], [-1.0, 2.0, 1.0]], down)], 0);
    let back = b.mesh("back", &[([[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 2.0, -1.0], [-1.0, 2.0, -1.0]], [0.0, 0.0, 1.0])], block_materials.2);
    let left = b.mesh("left", &[([[-1.0, 0.0, -1.0], [-1.0, 0.0, 1.0], [-1.0, 2.0, 1.0], [-1.0, 2.0, -1.0]], [1.0, 0.0, 0.0])], 1);
    let right = b.mesh("right", &[([[1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [1.0, 2.0, 1.0], [1.0, 2.0, -1.0]], [-1.0, 0.0, 0.0])], 2);
    let (hx, hz) = (half[0], half[1]);
    let ly = 1.98;
    let light = b.mesh("light", &[([[-hx, ly, -hz], [hx, ly, -hz], [hx, ly, hz], [-hx, ly, hz]], down)], 3);
    // A unit cube without its bottom face, faces pointing outwards.
    let h = 0.5;
    let cube_quads = |_: ()| -> Vec<([V3; 4], V3)> {
        vec![
            ([[-h, h, -h], [h, h, -h], [h, h, h], [-h, h, h]], up),
            ([[-h, -h, h], [h, -h, h], [h, h, h], [-h, h, h]], [0.0, 0.0, 1.0]),
            ([[-h, -h, -h], [h, -h, -h], [h, h, -h], [-h, h, -h]], [0.0, 0.0, -1.0]),
            ([[h, -h, -h], [h, -h, h], [h, h, h], [h, h, -h]], [1.0, 0.0, 0.0]),
            ([[-h, -h, -h], [-h, -h, h], [-h, h, h], [-h, h, -h]], [-1.0, 0.0, 0.0]),
        ]
    };
    let short_block = b.mesh("short-block", &cube_quads(()), block_materials.0);
    let tall_block = b.mesh("tall-block", &cube_quads(()), block_materials.1);
    let rot_y = |deg: f32| {
        let a = deg.to_radians() * 0.5;
        [0.0, a.sin(), 0.0, a.cos()]
    };
    let mut nodes = vec![];
    for m in [floor, ceiling, back, left, right, light] {
        nodes.push(json!({ "mesh": m }));
    }
    if let Some(objects) = o.objects {
        nodes.extend(objects(&mut b, &mut materials));
    } else {
        nodes.push(json!({ "name": "short", "mesh": short_block, "translation": [0.33, 0.3, 0.3], "rotation": rot_y(-17.0), "scale": [0.6, 0.6, 0.6] }));
        nodes.push(json!({ "name": "tall", "mesh": tall_block, "translation": [-0.33, 0.6, -0.3], "rotation": rot_y(17.0), "scale": [0.6, 1.2, 0.6] }));
    }
    if o.occluded_emitter {
        // Under the tall block (which has no bottom face), facing up into it.
        materials.push(json!({
            "name": "hidden-light",
            "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
            "emissiveFactor": [1.0, 1.0, 1.0],
            "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": 50.0 }, "KHR_materials_specular": { "specularFactor": 0.0 } }
        }));
        let (cx, cz, e) = (-0.33f32, -0.3f32, 0.1f32);
        let m = b.mesh(
            "hidden-light",
            &[([[cx - e, 0.01, cz - e], [cx + e, 0.01, cz - e], [cx + e, 0.01, cz + e], [cx - e, 0.01, cz + e]], up)],
            materials.len() - 1,
        );
        nodes.push(json!({ "mesh": m }));
    }
    let (ct, cr, _) = o.camera;
    if cr == [0.0, 0.0, 0.0, 1.0] {
        nodes.push(json!({ "name": "camera", "camera": 0, "translation": ct }));
    } else {
        nodes.push(json!({ "name": "camera", "camera": 0, "translation": ct, "rotation": cr }));
    }
    b.document("omis cornell generator (src/generate/cornell.rs)", nodes, materials, o.camera.2 as f64, 1.0)
}
